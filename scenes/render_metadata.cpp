// See render_metadata.h. Names without a prefix are the ones other tools read: OpenEXR's
// standard worldToCamera and worldToNDC (m44f), pbrt-v4's renderTimeSeconds (float) and
// samplesPerPixel (int); everything of mfrt's own is under mfrt:.
#include "scenes/render_metadata.h"

#include <string>

#include "scenes/mfrt.h"

namespace mfrt::scenes {

core::ImageMetadata renderMetadata(const Scene& scene, const RenderResult& result) {
  const IntegratorSettings& in = scene.integrator;
  const FilterSettings& filter = scene.filter;
  const bool tensor = filter.type == FilterSettings::Type::Tensor;
  const char* filterType = filter.type == FilterSettings::Type::Box    ? "box"
                           : filter.type == FilterSettings::Type::Tent ? "tent"
                           : tensor                                     ? "tensor"
                                                                        : "gaussian";
  core::ImageMetadata m = {
      {"worldToCamera", core::metadataMatrix(scene.camera.worldToCamera())},
      {"worldToNDC", core::metadataMatrix(scene.camera.worldToNdc())},
      {"renderTimeSeconds", float(result.renderSeconds)},
      // Rays a pixel may take: N x N (the neighbour rule traces them where edges are).
      {"samplesPerPixel", tensor ? 1 : filter.samples * filter.samples},
      {"Software", std::string("mfrt ") + version()},
      {"mfrt:version", std::string(version())},
      {"mfrt:scene", scene.sourcePath},
      {"mfrt:resolution", std::to_string(scene.camera.width()) + "x" + std::to_string(scene.camera.height())},
      {"mfrt:buildSeconds", float(result.buildSeconds)},
      {"mfrt:stepVoxels", float(in.stepVoxels)},
      {"mfrt:stepWorld", float(scene.worldStep())},
      {"mfrt:opacityUnit", float(scene.worldOpacityUnit())},
      {"mfrt:opacityModel", std::string(in.opacityModel == volume::OpticalModel::Kind::Opacity ? "opacity" : "extinction")},
      {"mfrt:transparencyThreshold", float(in.transparencyThreshold)},
      {"mfrt:maxSubdivisionDepth", in.maxSubdivisionDepth},
      {"mfrt:adaptive", std::string(in.adaptiveRule == core::AdaptiveRule::ErrorEstimate ? "errorEstimate"
                                                                                        : "transparencyDifference")},
      {"mfrt:errorTolerance", float(in.errorTolerance)},
      {"mfrt:terminationTransparency", float(in.terminationTransparency)},
      {"mfrt:filter", std::string(filterType)},
      {"mfrt:filterSamples", filter.samples},
  };
  if (filter.neighbourThreshold) m.emplace_back("mfrt:neighbourThreshold", float(*filter.neighbourThreshold));
  if (!result.kernel.empty()) m.emplace_back("mfrt:kernel", result.kernel);
  return m;
}

}  // namespace mfrt::scenes
