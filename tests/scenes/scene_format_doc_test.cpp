// docs/scene-format.md cannot drift from the loader: every key the loader reads appears in
// the document, and every key a "| key | ..." table documents is one the loader reads. The
// loader's keys are the string literals it hands to JsonReader (has, require, object, number,
// ..., in scene_loader.cpp, volume_loader.cpp and decoder_reader.cpp), the slot/operator key arrays and the
// helpers that take a key (segments, readTerm); unknown keys are load errors, so these are
// exactly the keys a scene file may use.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>

namespace mfrt::scenes {
namespace {

std::string readSource(const std::string& relative) {
  std::ifstream in(std::string(MFRT_SOURCE_DIR) + "/" + relative);
  EXPECT_TRUE(in) << relative;
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::set<std::string> matches(const std::string& text, const std::regex& re, int group = 1) {
  std::set<std::string> out;
  for (std::sregex_iterator it(text.begin(), text.end(), re), e; it != e; ++it) out.insert((*it)[group]);
  return out;
}

/// Keys the loader reads.
std::set<std::string> loaderKeys() {
  const std::string src = readSource("scenes/scene_loader.cpp") + readSource("scenes/volume_loader.cpp") +
                          readSource("scenes/decoder_reader.cpp");
  std::set<std::string> keys = matches(
      src, std::regex(R"x(\b[a-z]\w*\.(?:has|require|object|number|positive|integer|boolean|string|choice|vec3|color|objectArray|value)\(\s*"(\w+)")x"));
  for (const std::string& k : matches(src, std::regex(R"x(\b(?:segments|readTerm\(\w+,)\s*\(?\s*"(\w+)")x")))
    keys.insert(k);
  // Key arrays: kSlotKeys = {"L0", ...}, opKeys[3] = {"op32", ...}.
  for (const std::string& list : matches(src, std::regex(R"x([kK]eys\[[^\]]*\]\s*=\s*\{([^}]*)\})x")))
    for (const std::string& k : matches(list, std::regex(R"x("(\w+)")x"))) keys.insert(k);
  return keys;
}

/// First-column keys of the document's "| key | ..." tables (`name`, `lower`, `upper`,
/// `L0` ... `L3`); quoted values such as `"ramp"` are not keys.
std::set<std::string> tableKeys(const std::string& doc) {
  std::set<std::string> keys;
  std::istringstream lines(doc);
  std::string line;
  bool inKeyTable = false;
  const std::regex tick(R"(`(\w+)`)");
  while (std::getline(lines, line)) {
    if (line.rfind("| key |", 0) == 0) {
      inKeyTable = true;
      continue;
    }
    if (line.empty() || line[0] != '|') {
      inKeyTable = false;
      continue;
    }
    if (!inKeyTable || line.rfind("|---", 0) == 0) continue;
    const std::string first = line.substr(1, line.find('|', 1) - 1);
    for (const std::string& k : matches(first, tick)) keys.insert(k);
    if (first.find("`L0` \xe2\x80\xa6 `L3`") != std::string::npos)  // "L0 ... L3"
      keys.insert({"L1", "L2"});
  }
  return keys;
}

TEST(SceneFormatDoc, EveryAcceptedKeyIsDocumented) {
  const std::string doc = readSource("docs/scene-format.md");
  const std::set<std::string> keys = loaderKeys();
  ASSERT_GT(keys.size(), 80u);  // the scan found the loader's keys
  // Documented: in a key table, or in backticks / as a JSON key of an example.
  std::set<std::string> mentioned = tableKeys(doc);
  for (const std::string& k : matches(doc, std::regex(R"(`(\w+)`)"))) mentioned.insert(k);
  for (const std::string& k : matches(doc, std::regex(R"x("(\w+)"\s*:)x"))) mentioned.insert(k);
  for (const std::string& k : matches(doc, std::regex(R"(\b(\w+)\s*:)"))) mentioned.insert(k);  // {field: ..}
  for (const std::string& k : keys) EXPECT_TRUE(mentioned.count(k)) << "scene key '" << k << "' is not in docs/scene-format.md";
}

TEST(SceneFormatDoc, EveryDocumentedKeyIsAccepted) {
  const std::set<std::string> documented = tableKeys(readSource("docs/scene-format.md"));
  ASSERT_GT(documented.size(), 60u);
  const std::set<std::string> keys = loaderKeys();
  for (const std::string& k : documented)
    EXPECT_TRUE(keys.count(k)) << "docs/scene-format.md documents '" << k << "', which the loader does not read";
}

}  // namespace
}  // namespace mfrt::scenes
