// CLI glue for scenes/study.h plus the eq. (23) cell table, which needs no scene.
#include "tools/study_command.h"

#include "tools/resolution_option.h"

#include <CLI/CLI.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <sstream>

#include "core/cell_partition.h"
#include "core/errors.h"
#include "scenes/mfrt.h"
#include "tools/pareto.h"
#include "tools/study.h"
#ifdef MFRT_HAVE_MPI
#include "tools/mpi_render.h"  // mpirun -np N mfrt study: runs spread over the ranks
#endif

namespace mfrt::tools {
namespace {

struct StudyArgs {
  std::string scene;
  std::vector<std::string> vary, set;
  int repeat = 3;
  std::string resolution;
  int threads = 0;
  double tolerance = 1e-5;
  int referenceSamples = 1;
  std::string output = "study";
  bool cellTable = false;
  int gridPoints = 401;
  bool noPlot = false;
  bool pareto = false;
};

// SIGINT/SIGTERM during a study: the first asks the study to stop after dropping the frame
// in flight (finished rows are already flushed; no reference is written half-way); a
// second one kills the process as usual.
std::atomic<bool> g_interrupted{false};

extern "C" void onInterrupt(int sig) {
  g_interrupted.store(true);
  std::signal(sig, SIG_DFL);
}

/// The plotting script and the Python to run it: $MFRT_PLOT_SCRIPT, else the installed one
/// (PREFIX/bin/mfrt -> PREFIX/share/mfrt/plot_study.py, cmake/mfrtPackage.cmake) or the
/// source tree's next to a build tree (build*/tools/mfrt -> tools/plot_study.py).
std::string findPlotScript() {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("MFRT_PLOT_SCRIPT")) return env;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  for (const fs::path& candidate : {exe.parent_path() / "../share/mfrt/plot_study.py",
                                    exe.parent_path() / "../../tools/plot_study.py"})
    if (fs::exists(candidate, ec)) return fs::weakly_canonical(candidate, ec).string();
  return {};
}

std::string shellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

/// Runs plot_study.py on the CSV; says clearly why when it cannot (the CSV stays).
void plotStudy(const std::string& csvPath, const std::string& pngPath) {
  const std::string script = findPlotScript();
  if (script.empty()) {
    std::fprintf(stderr, "study: plot skipped: plot_study.py not found in share/mfrt or tools/ (set MFRT_PLOT_SCRIPT); %s is complete\n",
                 csvPath.c_str());
    return;
  }
  // Debian's python3-matplotlib is installed for /usr/bin/python3; a pyenv python3 earlier
  // on PATH usually lacks it. $MFRT_PYTHON overrides.
  std::string python = "python3";
  if (const char* env = std::getenv("MFRT_PYTHON")) python = env;
  else if (::access("/usr/bin/python3", X_OK) == 0) python = "/usr/bin/python3";
  const std::string command =
      shellQuote(python) + " " + shellQuote(script) + " " + shellQuote(csvPath) + " -o " + shellQuote(pngPath);
  const int rc = std::system(command.c_str());
  if (rc == 0) {
    std::printf("plot: %s\n", pngPath.c_str());
  } else {
    std::fprintf(stderr, "study: plot not written (%s exited with status %d; see above); %s is complete\n",
                 script.c_str(), WIFEXITED(rc) ? WEXITSTATUS(rc) : rc, csvPath.c_str());
  }
}

/// "key=v1,v2,..." (values split on commas outside brackets and quotes).
std::pair<std::string, std::vector<std::string>> splitAssignment(const std::string& text, bool list) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    throw SceneError("expected KEY=VALUE" + std::string(list ? "S" : "") + ", got '" + text + "'");
  std::vector<std::string> values;
  const std::string rest = text.substr(eq + 1);
  if (!list) return {text.substr(0, eq), {rest}};
  int depth = 0;
  bool quoted = false;
  std::string current;
  for (char c : rest) {
    if (c == '"') quoted = !quoted;
    if (!quoted && (c == '[' || c == '{')) ++depth;
    if (!quoted && (c == ']' || c == '}')) --depth;
    if (c == ',' && depth == 0 && !quoted) {
      values.push_back(current);
      current.clear();
    } else {
      current += c;
    }
  }
  values.push_back(current);
  for (const std::string& v : values)
    if (v.empty()) throw SceneError("empty value in '" + text + "'");
  return {text.substr(0, eq), values};
}

/// lim_{N->inf} T_cell(N) = exp(int_0^1 ln(x t1 + (1 - x) t2) dx), the continuum value of eq. (23)
/// (0 ln 0 = 0; zero only when both ends are opaque).
double cellContinuum(double t1, double t2) {
  if (t1 <= 0.0 && t2 <= 0.0) return 0.0;
  if (std::abs(t1 - t2) < 1e-9) return std::exp(std::log(0.5 * (t1 + t2)));
  const auto xlogx = [](double t) { return t > 0.0 ? t * std::log(t) : 0.0; };
  return std::exp((xlogx(t1) - xlogx(t2)) / (t1 - t2) - 1.0);
}

/// x cut (not rounded) to `digits` decimals, as the paper's bounds appear to be.
double truncated(double x, int digits) {
  const double scale = std::pow(10.0, digits);
  return std::floor(x * scale + 1e-9) / scale;
}

void printCellTable(int gridPoints) {
  // The rough upper bounds printed in section 5 (after eq. 24), for T(N)/T(N+1); 0 = none,
  // and the number of decimals printed.
  const double paperBounds[13] = {0, 1.06, 1.03, 1.02, 1.01, 0, 0, 0, 0, 0, 0, 0, 1.004};
  const int paperDigits[13] = {0, 2, 2, 2, 2, 0, 0, 0, 0, 0, 0, 0, 3};
  const double h = 1.0 / (gridPoints - 1);
  std::printf("Section 5, eq. (23): T(N) = prod_k t(k,N)^(1/N) for N samples between voxels of transparency\n"
              "t1, t2. Worst ratio T(N)/T(N+1) over a %dx%d grid of (t1, t2) in [0, 1]^2 (spacing %.4g; (0, 0)\n"
              "excluded, every T is 0 there); T(N) is symmetric in (t1, t2), so the worst point is given with\n"
              "t1 >= t2 (its mirror is as bad), and homogeneous of degree 1, so a ratio depends on t2/t1 only\n"
              "and is the same along the whole edge t2 = 0 (ties go to the largest t1). T(inf) is the\n"
              "continuum limit of the cell (eq. 18), the cell's share of T when sampled without limit,\n"
              "exp((t1 ln t1 - t2 ln t2)/(t1 - t2) - 1).\n\n",
              gridPoints, gridPoints, h);
  std::printf("%3s %10s %13s %7s %8s %8s %8s %8s %9s  %s\n", "N", "T(N)/T(N+1)", "at (t1, t2)", "paper",
              "cut", "rounded", "T(N)", "T(inf)", "max T(N)/T(inf)", "paper vs this table");
  int truncAgree = 0, roundAgree = 0, printed = 0;
  for (int n = 1; n <= 12; ++n) {
    double worst = 0.0, at1 = 0.0, at2 = 0.0, worstToLimit = 0.0;
    // From t1 = 1 down, replacing only on a clear gain: T(N) is homogeneous of degree 1
    // (T(c t1, c t2) = c T(t1, t2)), so ratios tie along rays t2/t1 = const up to rounding,
    // and the tie goes to the largest t1.
    for (int i = gridPoints - 1; i >= 1; --i)
      for (int j = 0; j <= i; ++j) {  // symmetric: t1 >= t2
        const double t1 = i * h, t2 = j * h;
        const double a = core::cellTransparency(t1, t2, n), b = core::cellTransparency(t1, t2, n + 1);
        if (b > 0.0 && a / b > worst * (1.0 + 1e-12)) {
          worst = a / b;
          at1 = t1;
          at2 = t2;
        }
        const double limit = cellContinuum(t1, t2);
        if (limit > 0.0) worstToLimit = std::max(worstToLimit, a / limit);
      }
    const double bound = paperBounds[n];
    const int digits = bound > 0.0 ? paperDigits[n] : 3;
    const double cut = truncated(worst, digits);
    const double rounded = std::round(worst * std::pow(10.0, digits)) / std::pow(10.0, digits);
    char at[32], paper[16] = "-", cutText[16], roundText[16], verdict[160];
    std::snprintf(at, sizeof at, "(%.3g, %.3g)", at1, at2);
    std::snprintf(cutText, sizeof cutText, "%.*f", digits, cut);
    std::snprintf(roundText, sizeof roundText, "%.*f", digits, rounded);
    if (bound > 0.0) {
      ++printed;
      std::snprintf(paper, sizeof paper, "%.*f", digits, bound);
      const bool cutOk = std::abs(cut - bound) < 1e-9, roundOk = std::abs(rounded - bound) < 1e-9;
      truncAgree += cutOk;
      roundAgree += roundOk;
      if (worst <= bound)
        std::snprintf(verdict, sizeof verdict, "agree: bound holds");
      else
        std::snprintf(verdict, sizeof verdict, "bound exceeded by %.2g; %s", worst - bound,
                      cutOk ? (roundOk ? "agrees cut and rounded" : "agrees cut, not rounded")
                            : "disagrees even cut");
    } else {
      std::snprintf(verdict, sizeof verdict, "no bound printed");
    }
    std::printf("%3d %10.6f %13s %7s %8s %8s %8.5f %8.5f %9.5f  %s\n", n, worst, at, paper, cutText, roundText,
                core::cellTransparency(at1, at2, n), cellContinuum(at1, at2), worstToLimit, verdict);
  }
  std::printf("\nOf the paper's %d bounds, %d equal this table's worst ratio cut to the printed digits and %d\n"
              "equal it rounded: the paper's numbers are truncations, so each is slightly exceeded (by less\n"
              "than one unit of its last digit) at |t1 - t2| = 1, where the paper says they are approached.\n"
              "Theorem 2's ordering T(N+1) <= T(N) holds everywhere (every ratio >= 1).\n",
              printed, truncAgree, roundAgree);
}

/// `mfrt study SCENE --pareto`: the joint search (tools/pareto.h), its front printed.
void runParetoCommand(const StudyArgs& args, const StudySpec& spec) {
  if (spec.referenceSamples != 1) throw SceneError("study: --pareto measures along rays; drop --reference-samples");
#ifdef MFRT_HAVE_MPI
  if (mpi::active()) throw UnsupportedError("study --pareto under mpirun: run it as one process");
#endif
  std::fprintf(stderr, "study: %s, %zu settings searched jointly -> %s/pareto.csv\n", spec.scenePath.c_str(),
               paretoCandidates().size(), spec.outputDir.c_str());
  const ParetoOutcome out = runPareto(spec, [](const std::string& line) {
    std::printf("%s\n", line.c_str());
    std::fflush(stdout);
  });
  if (out.cancelled) throw Error("study --pareto: interrupted; nothing cached");
  std::printf("Pareto front (%dx%d, error RMSE of premultiplied RGBA against the continuum limit):\n",
              out.resolution.x, out.resolution.y);
  std::printf("%10s %11s %11s %12s  %s\n", "seconds", "rmse", "max", "samples/ray", "settings");
  for (std::size_t i : out.front) {
    const StudyRow& r = out.rows[i];
    std::printf("%10.4f %11.4g %11.4g %12.2f  %s\n", r.medianSeconds, r.error.rmseRgba, r.error.maxRgba,
                r.samplesPerRay, r.value.c_str());
  }
  if (!args.noPlot && !out.cached)
    plotStudy((std::filesystem::path(spec.outputDir) / "study.csv").string(),
              (std::filesystem::path(spec.outputDir) / "study.png").string());
}

}  // namespace

void registerStudyCommand(CLI::App& app) {
  auto args = std::make_shared<StudyArgs>();
  CLI::App* cmd = app.add_subcommand(
      "study", "Sweep scene settings and measure time and error against the continuum-limit reference");
  cmd->add_option("scene", args->scene, "Scene file");
  cmd->add_option("--vary", args->vary,
                  "KEY=V1,V2,...: a dotted scene key and its values (repeatable; each is one series; every "
                  "value is loaded and validated before the reference render)")->default_str("");
  cmd->add_option("--set", args->set, "KEY=VALUE applied to every run and to the reference (repeatable)")->default_str("");
  cmd->add_option("--repeat", args->repeat, "Renders per setting; the median time is kept")->check(CLI::Range(1, 100));
  cmd->add_option("--resolution", args->resolution, "Override the camera resolution, WxH");
  cmd->add_option("--threads", args->threads, "Worker threads (0 = all cores)")->check(CLI::Range(0, 1024));
  cmd->add_option("--reference-tolerance", args->tolerance,
                  "Tolerance of the reference integrator on T and C (eq. 18)")->check(CLI::PositiveNumber);
  cmd->add_option("--reference-samples", args->referenceSamples,
                  "N: the reference takes N x N rays per pixel with the scene's pixel filter (fine "
                  "image-plane sampling; 1 = pixel centres, isolating the error along rays)")
      ->check(CLI::Range(1, 64));
  cmd->add_option("-o,--output", args->output, "Output folder for study.csv and the cached reference");
  cmd->add_flag("--cell-table", args->cellTable, "Print the paper's section-5 cell table (eq. 23) and exit");
  cmd->add_option("--cell-grid", args->gridPoints, "Grid points per axis for --cell-table")->check(CLI::Range(3, 5001));
  cmd->add_flag("--no-plot", args->noPlot, "Do not run tools/plot_study.py (DIR/study.png) at the end");
  cmd->add_flag("--pareto", args->pareto,
                "Search the sampling settings jointly (fixed steps, the error-controlled rule's base step x depth x "
                "tolerance x featureVoxels, the paper's rule) instead of --vary; writes DIR/study.csv, the Pareto "
                "front of error against time DIR/pareto.csv and DIR/pareto.json, which `mfrt render --max-error "
                "--pilot-dir DIR` reuses at the same resolution");
  cmd->callback([args] {
    if (args->cellTable) {
      printCellTable(args->gridPoints);
      return;
    }
    if (args->scene.empty()) throw SceneError("study: a scene file is required (or --cell-table)");
    StudySpec spec;
    spec.scenePath = args->scene;
    spec.repeat = args->repeat;
    spec.threads = args->threads;
    spec.referenceTolerance = args->tolerance;
    spec.referenceSamples = args->referenceSamples;
    spec.outputDir = args->output;
    if (!args->resolution.empty()) spec.resolution = parseResolutionOption(args->resolution);
    for (const std::string& s : args->set) {
      const auto [key, values] = splitAssignment(s, false);
      spec.settings.emplace_back(key, parseSettingValue(values.front()));
    }
    if (args->pareto) {
      if (!args->vary.empty()) throw SceneError("study: --pareto chooses the settings itself; drop --vary");
      runParetoCommand(*args, spec);
      return;
    }
    for (const std::string& v : args->vary) {
      const auto [key, values] = splitAssignment(v, true);
      StudySeries series{key, {}};
      for (const std::string& value : values) series.values.push_back(parseSettingValue(value));
      spec.series.push_back(series);
    }
    bool root = true;
#ifdef MFRT_HAVE_MPI
    if (mpi::active()) {
      // Run i on rank i mod N, the reference image-parallel; rank 0 writes and reports. No
      // cancellation by signal (mpirun ends every rank on SIGINT), no status lines.
      spec.processes = mpi::studyProcesses();
      root = mpi::rank() == 0;
    }
#endif
    if (root)
      std::fprintf(stderr, "study: %s -> %s/study.csv%s\n", spec.scenePath.c_str(), spec.outputDir.c_str(),
                   spec.processes ? (" (" + std::to_string(spec.processes->size) + " ranks)").c_str() : "");
    // Status: rewritten in place on a terminal, else a line at most every 20 s.
    const bool tty = ::isatty(STDERR_FILENO);
    auto lastLine = std::make_shared<std::chrono::steady_clock::time_point>();
    auto statusShown = std::make_shared<bool>(false);
    spec.status = [tty, lastLine, statusShown](const std::string& text) {
      if (tty) {
        std::fprintf(stderr, "\r%-78.78s", text.c_str());
        *statusShown = true;
      } else {
        const auto now = std::chrono::steady_clock::now();
        if (now - *lastLine < std::chrono::seconds(20)) return;
        *lastLine = now;
        std::fprintf(stderr, "%s\n", text.c_str());
      }
      std::fflush(stderr);
    };
    StudyOutcome outcome;
    if (spec.processes) {
      spec.status = {};
      if (!root) {  // rank 0 alone reports and plots
        runStudyOutcome(spec, [](const std::string&) {});
        return;
      }
      outcome = runStudyOutcome(spec, [](const std::string& line) {
        std::printf("%s\n", line.c_str());
        std::fflush(stdout);
      });
      if (!args->noPlot) plotStudy(outcome.csvPath, (std::filesystem::path(spec.outputDir) / "study.png").string());
      return;
    }
    const auto log = [tty, statusShown](const std::string& line) {
      if (tty && *statusShown) std::fprintf(stderr, "\r%78s\r", "");
      *statusShown = false;
      std::printf("%s\n", line.c_str());
      std::fflush(stdout);
    };
    g_interrupted.store(false);
    spec.cancel = [] { return g_interrupted.load(); };
    struct sigaction action {}, oldInt {}, oldTerm {};
    action.sa_handler = onInterrupt;
    sigemptyset(&action.sa_mask);
    sigaction(SIGINT, &action, &oldInt);
    sigaction(SIGTERM, &action, &oldTerm);
    try {
      outcome = runStudyOutcome(spec, log);
    } catch (...) {
      sigaction(SIGINT, &oldInt, nullptr);
      sigaction(SIGTERM, &oldTerm, nullptr);
      throw;
    }
    sigaction(SIGINT, &oldInt, nullptr);
    sigaction(SIGTERM, &oldTerm, nullptr);
    if (tty && *statusShown) std::fprintf(stderr, "\r%78s\r", "");
    const std::string png = (std::filesystem::path(spec.outputDir) / "study.png").string();
    if (outcome.cancelled) {
      std::fprintf(stderr, "study: interrupted; %zu new row(s) kept in %s%s\n", outcome.rows.size(),
                   outcome.csvPath.empty() ? (spec.outputDir + "/study.csv").c_str() : outcome.csvPath.c_str(),
                   outcome.csvPath.empty() ? " (none: stopped during the reference, which was not written)" : "");
      if (!args->noPlot && !outcome.csvPath.empty() && std::filesystem::exists(outcome.csvPath))
        plotStudy(outcome.csvPath, png);
      throw CLI::RuntimeError(130);
    }
    if (!args->noPlot) plotStudy(outcome.csvPath, png);
  });
}

}  // namespace mfrt::tools
