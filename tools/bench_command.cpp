// See bench_command.h. The scene is loaded and its acceleration structures built once;
// only render() is repeated, and its work counters are checked to be the same each time.
#include "tools/bench_command.h"

#include "tools/resolution_option.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/errors.h"
#include "scenes/mfrt.h"

namespace mfrt::tools {

void registerBenchCommand(CLI::App& app) {
  struct Args {
    std::string scene;
    std::vector<std::string> settings;
    int repeat = 5;
    int threads = 0;
    std::string resolution;
    bool json = false;
    long long spp = 0;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("bench", "Render a scene repeatedly and print median and spread of the frame time");
  cmd->add_option("scene", args->scene, "Scene file")->required();
  cmd->add_option("--set", args->settings, "KEY=VALUE scene override (repeatable)")->default_str("");
  cmd->add_option("--repeat", args->repeat, "Renders to time (after one warm-up)")->check(CLI::Range(1, 1000));
  cmd->add_option("--threads", args->threads, "Worker threads (0 = all cores)")->check(CLI::Range(0, 1024));
  cmd->add_option("--resolution", args->resolution, "Override the camera resolution, WxH");
  cmd->add_option("--spp", args->spp, "N rays per pixel on every pixel, as mfrt render --spp (0 = the scene's filter)")
      ->check(CLI::Range(0, 4096));
  cmd->add_flag("--json", args->json,
                "Print one JSON object (scene, resolution, threads, runs, per-run seconds, median, "
                "min, max, build, rays, samples) instead of the summary line");
  cmd->callback([args] {
    Scene scene = loadScene(args->scene, args->settings, args->spp);
    if (!args->resolution.empty()) {
      const IVec2 r = parseResolutionOption(args->resolution);
      scene.camera = scene.camera.withResolution(r.x, r.y);
    }
    const SceneRenderer renderer(std::move(scene));
    const core::Camera& camera = renderer.scene().camera;
    RenderOptions options;
    options.threads = args->threads;
    const RenderResult warm = renderer.render(options);  // page in, spin up threads
    std::vector<double> seconds;
    for (int i = 0; i < args->repeat; ++i) {
      const RenderResult r = renderer.render(options);
      if (r.stats.samples != warm.stats.samples) throw Error("bench: sample counts differ between runs");
      seconds.push_back(r.renderSeconds);
    }
    const std::vector<double> inOrder = seconds;
    std::sort(seconds.begin(), seconds.end());
    const double median = seconds[seconds.size() / 2];
    const double rays = double(std::max<std::uint64_t>(1, warm.stats.rays));
    if (args->json) {
      const nlohmann::json j = {
          {"scene", args->scene},
          {"settings", args->settings},
          {"resolution", {camera.width(), camera.height()}},
          {"threads", args->threads},
          {"runs", args->repeat},
          {"seconds",
           {{"median", median}, {"min", seconds.front()}, {"max", seconds.back()},
            {"spread", (seconds.back() - seconds.front()) / median}, {"runs", inOrder},
            {"build", renderer.buildSeconds()}}},
          {"rays", warm.stats.rays},
          {"samples", warm.stats.samples},
          {"samplesPerRay", double(warm.stats.samples) / rays},
          {"samplesPerSecond", double(warm.stats.samples) / median},
      };
      std::printf("%s\n", j.dump(2).c_str());
      return;
    }
    std::printf("%s %dx%d, %d threads, %d runs: render median %.4f s (min %.4f, max %.4f, spread %.1f%%), "
                "build %.4f s; %.1f samples/ray, %.2f M samples/s\n",
                args->scene.c_str(), camera.width(), camera.height(), args->threads, args->repeat,
                median, seconds.front(), seconds.back(), 100.0 * (seconds.back() - seconds.front()) / median,
                renderer.buildSeconds(), double(warm.stats.samples) / rays, double(warm.stats.samples) / median * 1e-6);
  });
}

}  // namespace mfrt::tools
