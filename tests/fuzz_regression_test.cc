// The fuzz targets (fuzz/fuzz_target.h) in the normal suite: every generated seed behaves as
// declared (a valid one parses, a known rejection is a stereoloop::Error), and every input saved
// in fuzz/regressions/<target>/ (each one crashed a target once) is now parsed or rejected with
// a stereoloop::Error.
#include <fstream>
#include <set>
#include <sstream>

#include <gtest/gtest.h>

#include "fuzz_input.h"
#include "fuzz_target.h"

namespace stereoloop::fuzz {
namespace {

namespace fs = std::filesystem;

fs::path RegressionRoot() { return fs::path(STEREOLOOP_SOURCE_DIR) / "fuzz" / "regressions"; }

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

// Parameterised by target name (readable in test listings); FindTarget gives the target.
class FuzzTargetTest : public ::testing::TestWithParam<std::string> {
 protected:
  static void SetUpTestSuite() { Initialize(); }
};

TEST_P(FuzzTargetTest, SeedsBehaveAsDeclared) {
  const Target& target = *FindTarget(GetParam());
  const std::vector<Seed> seeds = target.seeds();
  ASSERT_GE(seeds.size(), 3u) << target.name;
  int valid = 0;
  std::set<std::string> names;
  for (const Seed& seed : seeds) {
    EXPECT_TRUE(names.insert(seed.name).second) << "seed name repeated: " << seed.name;
    std::string rejection;
    const std::string escaped = RunGuarded(target, seed.bytes, &rejection);
    EXPECT_EQ(escaped, "") << target.name << "/" << seed.name;
    if (seed.valid) {
      ++valid;
      EXPECT_EQ(rejection, "") << target.name << "/" << seed.name << " should parse";
    } else {
      EXPECT_NE(rejection, "") << target.name << "/" << seed.name << " should be rejected";
    }
  }
  EXPECT_GE(valid, 2) << target.name << ": the corpus needs inputs that parse";
}

TEST_P(FuzzTargetTest, SavedRegressionInputsAreParsedOrRejectedCleanly) {
  const Target& target = *FindTarget(GetParam());
  const fs::path folder = RegressionRoot() / target.name;
  if (!fs::is_directory(folder)) return;  // No crash has been found in this target.
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (!entry.is_regular_file() || entry.path().filename() == "README.md") continue;
    EXPECT_EQ(RunGuarded(target, ReadBytes(entry.path())), "") << entry.path();
  }
}

std::vector<std::string> AllTargets() {
  std::vector<std::string> all;
  for (const Target& t : Targets()) all.push_back(t.name);
  return all;
}

INSTANTIATE_TEST_SUITE_P(All, FuzzTargetTest, ::testing::ValuesIn(AllTargets()),
                         [](const auto& info) {
                           std::string name = info.param;
                           for (char& c : name) {
                             if (c == '-') c = '_';
                           }
                           return name;
                         });

TEST(FuzzRegressionsTest, EveryFolderNamesATarget) {
  ASSERT_TRUE(fs::is_directory(RegressionRoot()));
  for (const auto& entry : fs::directory_iterator(RegressionRoot())) {
    if (!entry.is_directory()) continue;
    EXPECT_NE(FindTarget(entry.path().filename().string()), nullptr) << entry.path();
  }
}

TEST(FuzzInputTest, SectionsRoundTrip) {
  const std::vector<Section> sections = {{"im0.png", "a\nb"}, {"calib.txt", ""}, {"x", "--"}};
  EXPECT_EQ(SplitSections(JoinSections(sections)), sections);
  EXPECT_EQ(SplitSections("junk\n--- a\n1\n--- b"),
            (std::vector<Section>{{"a", "1"}, {"b", ""}}));
  EXPECT_TRUE(SplitSections("no header\n-- x\n").empty());
  EXPECT_EQ(SplitFirstLine("set\nblockSize=9"),
            (std::pair<std::string_view, std::string_view>{"set", "blockSize=9"}));
}

}  // namespace
}  // namespace stereoloop::fuzz
