// One set of counters everywhere: the keys of `mfrt render --stats` `counts` are the library's
// statsToJson() keys and the counter table's names (the Python module's are checked by
// tests/python/test_mfrt.py against the same CLI output).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "scenes/mfrt.h"
#include "tests/tools/run_mfrt.h"

namespace mfrt {
namespace {

std::set<std::string> keysOf(const nlohmann::json& j) {
  std::set<std::string> keys;
  for (const auto& [k, v] : j.items()) keys.insert(k);
  return keys;
}

TEST(StatsKeys, CliLibraryAndCounterTableAreTheSameSet) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("mfrt-stats-keys-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string stats = (dir / "stats.json").string();
  const testing::RunResult r =
      testing::runMfrt("render " + std::string(MFRT_SOURCE_DIR) + "/scenes/default.json --resolution 16x12 -q -o " +
                       (dir / "out.exr").string() + " --stats " + stats);
  ASSERT_EQ(r.exitCode, 0) << r.output;
  std::ifstream in(stats);
  const nlohmann::json cli = nlohmann::json::parse(in);
  fs::remove_all(dir);
  std::set<std::string> table;
  for (const RenderStats::Counter& c : RenderStats::counters()) table.insert(c.name);
  EXPECT_EQ(keysOf(cli.at("counts")), table);
  EXPECT_EQ(keysOf(statsToJson(RenderStats{})), table);
}

}  // namespace
}  // namespace mfrt
