// The counter table (core/render_stats.h): the merge adds every counter, and the table in
// docs/performance.md lists exactly the counters the code declares (docs that cannot drift).
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include "core/render_stats.h"

namespace mfrt::core {
namespace {

TEST(RenderStats, MergeAddsEveryCounter) {
  RenderStats a, b;
  std::uint64_t k = 1;
  for (const RenderStats::Counter& c : RenderStats::counters()) {
    a.*c.member = k;
    b.*c.member = 100 * k++;
  }
  a += b;
  k = 1;
  for (const RenderStats::Counter& c : RenderStats::counters()) {
    EXPECT_EQ(a.*c.member, 101 * k) << c.name;
    ++k;
  }
  // Every member is in the table: the struct is exactly the table's counters.
  EXPECT_EQ(sizeof(RenderStats), RenderStats::kCounterCount * sizeof(std::uint64_t));
}

TEST(RenderStats, CounterNamesAreUniqueAndExplained) {
  std::set<std::string> names;
  for (const RenderStats::Counter& c : RenderStats::counters()) {
    EXPECT_TRUE(names.insert(c.name).second) << c.name;
    EXPECT_GT(std::string(c.meaning).size(), 5u) << c.name;
  }
}

TEST(RenderStats, EveryCounterIsDocumented) {
  std::ifstream in(std::string(MFRT_SOURCE_DIR) + "/docs/performance.md");
  ASSERT_TRUE(in) << "docs/performance.md";
  std::stringstream text;
  text << in.rdbuf();
  const std::string doc = text.str();
  const std::size_t section = doc.find("## Work counters");
  ASSERT_NE(section, std::string::npos) << "docs/performance.md lacks the '## Work counters' section";
  const std::size_t end = doc.find("\n## ", section + 1);
  const std::string table = doc.substr(section, end == std::string::npos ? std::string::npos : end - section);
  std::set<std::string> documented;
  const std::regex row(R"(\n\| `(\w+)` \|)");
  for (std::sregex_iterator it(table.begin(), table.end(), row), e; it != e; ++it)
    documented.insert((*it)[1]);
  std::set<std::string> declared;
  for (const RenderStats::Counter& c : RenderStats::counters()) declared.insert(c.name);
  EXPECT_EQ(documented, declared);
}

}  // namespace
}  // namespace mfrt::core
