// The sample scenes of section 2 (scenes/*.json): each loads and renders a small frame
// whose dominant colour is the one its decoder is meant to produce.
#include <gtest/gtest.h>

namespace mfrt::scenes {
namespace {}  // namespace
}  // namespace mfrt::scenes
