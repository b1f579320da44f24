// The CLI's progress line (tools/progress.h): percent, elapsed time and the time left,
// computed from given fractions and elapsed seconds (no clock).
#include <gtest/gtest.h>

#include "tools/progress.h"

namespace {

using mfrt::tools::formatDuration;
using mfrt::tools::progressLine;

TEST(Progress, Durations) {
  EXPECT_EQ(formatDuration(0.44), "0.4 s");
  EXPECT_EQ(formatDuration(12.4), "12 s");
  EXPECT_EQ(formatDuration(185.0), "3 min 05 s");
  EXPECT_EQ(formatDuration(7620.0), "2 h 07 min");
  EXPECT_EQ(formatDuration(-1.0), "?");
}

TEST(Progress, ElapsedAndTimeLeft) {
  // 40% in 2 s: 3 s left at the same rate.
  EXPECT_EQ(progressLine(0.4, 2.0), "rendering  40%, 2.0 s elapsed, about 3.0 s left");
  // 25% after 100 s: 300 s left.
  EXPECT_EQ(progressLine(0.25, 100.0), "rendering  25%, 1 min 40 s elapsed, about 5 min 00 s left");
  // Too early to estimate, and done.
  EXPECT_EQ(progressLine(0.01, 0.5), "rendering   1%, 0.5 s elapsed");
  EXPECT_EQ(progressLine(1.0, 4.0), "rendering 100%, 4.0 s elapsed");
}

}  // namespace
