// The `--resolution WxH` option shared by render, study and bench: one parser, one message.
#pragma once

#include <sstream>
#include <string>

#include "core/errors.h"
#include "core/math.h"

namespace mfrt::tools {

/// Parses "WxH" (positive integers up to 16384). Throws SceneError naming the option.
inline IVec2 parseResolutionOption(const std::string& text) {
  int w = 0, h = 0;
  char x = 0, extra = 0;
  std::istringstream in(text);
  if (!((in >> w >> x >> h) && (x == 'x' || x == 'X') && !(in >> extra) && w > 0 && h > 0 &&
        w <= 16384 && h <= 16384))
    throw SceneError("--resolution: expected WxH with positive integers up to 16384, got '" + text + "'");
  return IVec2(w, h);
}

}  // namespace mfrt::tools
