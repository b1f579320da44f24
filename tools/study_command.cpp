// CLI glue for scenes/study.h plus the eq. (23) cell table, which needs no scene.
#include "tools/study_command.h"

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>

#include "core/cell_partition.h"
#include "core/errors.h"
#include "scenes/scene_patch.h"
#include "scenes/study.h"

namespace mfrt::tools {
namespace {

struct StudyArgs {
  std::string scene;
  std::vector<std::string> vary, set;
  int repeat = 3;
  std::string resolution;
  int threads = 0;
  double tolerance = 1e-5;
  std::string output = "study";
  bool cellTable = false;
  int gridPoints = 201;
};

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

/// lim_{N->inf} T_cell(N) = exp(int_0^1 ln(x t1 + (1 - x) t2) dx), the continuum value of eq. (23).
double cellContinuum(double t1, double t2) {
  if (t1 <= 0.0 || t2 <= 0.0) return 0.0;
  if (std::abs(t1 - t2) < 1e-12) return 0.5 * (t1 + t2);
  return std::exp((t1 * std::log(t1) - t2 * std::log(t2)) / (t1 - t2) - 1.0);
}

void printCellTable(int gridPoints) {
  // The bounds the paper prints (section 5), for N -> N+1 where given.
  const double paperBounds[13] = {0, 1.06, 1.03, 1.02, 1.01, 0, 0, 0, 0, 0, 0, 0, 1.004};
  std::printf("Section 5, eq. (23): worst T(N)/T(N+1) over a %dx%d grid of (t1, t2) in (0, 1]\n",
              gridPoints, gridPoints);
  std::printf("%4s %12s %8s %8s %10s %14s  %s\n", "N", "max ratio", "t1", "t2", "paper", "T(N)/T(inf)", "agreement");
  for (int n = 1; n <= 12; ++n) {
    double worst = 0.0, at1 = 0.0, at2 = 0.0, worstToLimit = 0.0;
    for (int i = 0; i < gridPoints; ++i)
      for (int j = 0; j < gridPoints; ++j) {
        // Include t = 1 and approach t = 0 (t = 0 itself makes every T zero).
        const double t1 = std::max(1e-9, double(i) / (gridPoints - 1));
        const double t2 = std::max(1e-9, double(j) / (gridPoints - 1));
        const double a = core::cellTransparency(t1, t2, n), b = core::cellTransparency(t1, t2, n + 1);
        if (b > 0.0 && a / b > worst) {
          worst = a / b;
          at1 = t1;
          at2 = t2;
        }
        const double limit = cellContinuum(t1, t2);
        if (limit > 0.0) worstToLimit = std::max(worstToLimit, a / limit);
      }
    const double bound = paperBounds[n];
    const char* verdict = bound == 0.0 ? "(no bound printed)"
                          : worst <= bound ? "within the paper's bound"
                          : worst <= bound * 1.01 ? "just above the paper's rough bound"
                                                  : "above the paper's bound";
    char paper[16] = "-";
    if (bound > 0.0) std::snprintf(paper, sizeof paper, "%.3f", bound);
    std::printf("%4d %12.6f %8.3f %8.3f %10s %14.6f  %s\n", n, worst, at1, at2, paper, worstToLimit, verdict);
  }
  std::printf("T(inf) = exp((t1 ln t1 - t2 ln t2)/(t1 - t2) - 1), the continuum limit of the cell.\n");
}

}  // namespace

void registerStudyCommand(CLI::App& app) {
  auto args = std::make_shared<StudyArgs>();
  CLI::App* cmd = app.add_subcommand(
      "study", "Sweep scene settings and measure time and error against the continuum-limit reference");
  cmd->add_option("scene", args->scene, "Scene file");
  cmd->add_option("--vary", args->vary,
                  "KEY=V1,V2,...: a dotted scene key and its values (repeatable; each is one series)");
  cmd->add_option("--set", args->set, "KEY=VALUE applied to every run and to the reference (repeatable)");
  cmd->add_option("--repeat", args->repeat, "Renders per setting; the median time is kept")->check(CLI::Range(1, 100));
  cmd->add_option("--resolution", args->resolution, "Override the camera resolution, WxH");
  cmd->add_option("--threads", args->threads, "Worker threads (0 = all cores)")->check(CLI::Range(0, 1024));
  cmd->add_option("--reference-tolerance", args->tolerance,
                  "Tolerance of the reference integrator on T and C (eq. 18)")->check(CLI::PositiveNumber);
  cmd->add_option("-o,--output", args->output, "Output folder for study.csv and the cached reference");
  cmd->add_flag("--cell-table", args->cellTable, "Print the paper's section-5 cell table (eq. 23) and exit");
  cmd->add_option("--cell-grid", args->gridPoints, "Grid points per axis for --cell-table")->check(CLI::Range(3, 5001));
  cmd->callback([args] {
    if (args->cellTable) {
      printCellTable(args->gridPoints);
      return;
    }
    if (args->scene.empty()) throw SceneError("study: a scene file is required (or --cell-table)");
    scenes::StudySpec spec;
    spec.scenePath = args->scene;
    spec.repeat = args->repeat;
    spec.threads = args->threads;
    spec.referenceTolerance = args->tolerance;
    spec.outputDir = args->output;
    if (!args->resolution.empty()) {
      int w = 0, h = 0;
      char x = 0;
      std::istringstream in(args->resolution);
      if (!(in >> w >> x >> h) || x != 'x' || w <= 0 || h <= 0 || w > 16384 || h > 16384)
        throw SceneError("--resolution: expected WxH, got '" + args->resolution + "'");
      spec.resolution = IVec2(w, h);
    }
    for (const std::string& s : args->set) {
      const auto [key, values] = splitAssignment(s, false);
      spec.settings.emplace_back(key, scenes::parseSettingValue(values.front()));
    }
    for (const std::string& v : args->vary) {
      const auto [key, values] = splitAssignment(v, true);
      scenes::StudySeries series{key, {}};
      for (const std::string& value : values) series.values.push_back(scenes::parseSettingValue(value));
      spec.series.push_back(series);
    }
    std::fprintf(stderr, "study: %s -> %s/study.csv\n", spec.scenePath.c_str(), spec.outputDir.c_str());
    scenes::runStudy(spec, [](const std::string& line) { std::printf("%s\n", line.c_str()); std::fflush(stdout); });
  });
}

}  // namespace mfrt::tools
