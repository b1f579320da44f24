// Reads a JSON scene file (comments allowed) into a validated Scene: every volume and
// mesh is loaded here, so all bad input fails before rendering with a message naming
// the file, the JSON pointer and what was expected. Keys are documented in
// docs/scene-format.md; unknown keys are errors.
#pragma once

#include <string>

#include "scenes/scene.h"

namespace mfrt::scenes {

/// Loads `path`; relative paths inside resolve from the scene file's folder.
/// Throws IoError or SceneError (or UnsupportedError) on bad input.
Scene loadScene(const std::string& path);

/// Parses scene text as if it were the file `path` (for tests and embedding).
Scene parseScene(const std::string& text, const std::string& path);

}  // namespace mfrt::scenes
