// Scene builders shared by the test suites (as OSPRay's ospray_testing builders serve its
// tests and examples): the same analytic scenes, written once, as scene-file JSON text so
// they go through the loader's validation like a file.
#pragma once

#include <string>

#include "scenes/renderer.h"

namespace mfrt::testing {

/// The two-blob procedural field: blobs at (-0.3, 0, 0) radius 0.4 density 1 and at
/// (0.35, 0.1, 0.1) radius 0.3 density 0.8, voxel 0.05, cutoff 0.01; field name "density".
std::string twoBlobsProcedural();

/// Camera inside a homogeneous red box [-1, 1]^3 of table opacity `alpha` per voxel (voxel
/// 0.05), orthographic 0.2 wide, 4 x 4 pixels, looking +z from z = -0.5; integrator step
/// `stepVoxels`, no early termination. `integratorExtra` goes inside "integrator" (starting
/// with a comma), `sceneExtra` at the top level (starting with a comma).
std::string slabScene(double alpha, double stepVoxels, const std::string& integratorExtra = "",
                      const std::string& sceneExtra = "");

/// Parses `json` as the file `name` and renders it with one thread and 16-pixel tiles.
scenes::RenderResult renderSceneText(const std::string& json, const std::string& name);

}  // namespace mfrt::testing
