// See test_scenes.h.
#include "tests/support/test_scenes.h"

#include "scenes/scene_loader.h"

namespace mfrt::testing {

std::string twoBlobsProcedural() {
  return R"({"type": "blobs", "name": "density", "voxelSize": 0.05, "cutoff": 0.01,
      "blobs": [{"center": [-0.3, 0, 0], "radius": 0.4}, {"center": [0.35, 0.1, 0.1], "radius": 0.3, "density": 0.8}]})";
}

std::string slabScene(double alpha, double stepVoxels, const std::string& integratorExtra,
                      const std::string& sceneExtra) {
  return R"({"camera": {"projection": "orthographic", "position": [0, 0, -0.5], "lookAt": [0, 0, 1],
               "frameWidth": 0.2, "resolution": [4, 4]},
    "volume": {"procedural": {"type": "box", "voxelSize": 0.05, "lower": [-1, -1, -1], "upper": [1, 1, 1]},
               "transferFunction": {"range": [0, 1], "color": [[0, 1, 0, 0]],
                                    "opacity": [[0, )" + std::to_string(alpha) + "], [1, " +
         std::to_string(alpha) + R"(]]}},
    "integrator": {"step": )" + std::to_string(stepVoxels) + R"(, "terminationTransparency": 0)" +
         integratorExtra + "}" + sceneExtra + "}";
}

scenes::RenderResult renderSceneText(const std::string& json, const std::string& name) {
  const scenes::Scene scene = scenes::parseScene(json, name);
  const scenes::Renderer renderer(scene);
  return renderer.render(scenes::RenderOptions{1, 16, {}, 0.0});
}

}  // namespace mfrt::testing
