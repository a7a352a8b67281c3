// The scene-source conformance suite: every registered scene source keeps the SceneSource
// contract (libcore/include/stereoloop/scene.h): bad folders are errors of the project's type
// that name the path, Detect() claims only the source's own layout, a GT scale override is
// checked and applied proportionally, and every pair it loads passes StereoPair::Validate().
// A new source fails IsKnownToThisSuite until it is given a folder layout below (Layouts()) or
// listed among the sources that read no folder, so it is tested the moment it registers.
//
// Folders are generated under a fresh temporary folder per test, which the test removes; the
// shared data ($STEREOLOOP_DATA) is only read. Missing shared data fails the tests (DataPath
// throws), it does not skip them.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "stereoloop/error.h"
#include "stereoloop/io.h"
#include "stereoloop/registry.h"
#include "stereoloop/scene.h"
#include "test_util.h"

namespace fs = std::filesystem;

namespace stereoloop {
namespace {

using ::testing::HasSubstr;

// ---- the layouts -----------------------------------------------------------------------------

// The size of every generated view: wide enough for Middlebury 2006's third-size band (350..500
// px wide, GT scale 3), small enough to write and read in a millisecond.
const cv::Size kSize(420, 40);
// The disparity every generated GT holds [px] (left of kGtColumn: unknown).
constexpr double kGtDisparity = 10.0;
constexpr int kGtColumn = 12;

// A minimal folder in one source's layout.
struct FolderLayout {
  std::string source;
  std::string left, right;  // The views' files, relative to the folder.
  // Writes what a complete folder needs besides the views (calibration, info.txt); may be null.
  std::function<void(const fs::path& dir)> extras;
  // Writes GT of kGtDisparity (0 = unknown in columns < kGtColumn), at the stored scale the
  // source assumes by default, so that the default load gives exactly kGtDisparity.
  std::function<void(const fs::path& dir)> write_gt;
  // Shared data folders in this layout (under $STEREOLOOP_DATA); the first is the one whose
  // default GT is checked.
  std::vector<std::string> shared;
};

void WriteImage(const fs::path& path, const cv::Mat& image) {
  fs::create_directories(path.parent_path());
  ASSERT_TRUE(cv::imwrite(path.string(), image)) << path;
}

void WriteText(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << text;
}

cv::Mat RandomImage(cv::Size size, uint64_t seed) {
  cv::Mat m(size, CV_8UC1);
  cv::RNG(seed).fill(m, cv::RNG::UNIFORM, 0, 256);
  return m;
}

// Integer-coded GT: stored value = kGtDisparity * scale, 0 (unknown) in the first columns.
cv::Mat CodedGt(int type, double scale) {
  cv::Mat gt(kSize, type, cv::Scalar(kGtDisparity * scale));
  gt.colRange(0, kGtColumn).setTo(0);
  return gt;
}

const std::vector<FolderLayout>& Layouts() {
  static const std::vector<FolderLayout> layouts = {
      {"middlebury2003",
       "imL.png",
       "imR.png",
       [](const fs::path& dir) { WriteText(dir / "info.txt", "4\n16\n"); },  // Scale 4.
       [](const fs::path& dir) { WriteImage(dir / "groundtruth.png", CodedGt(CV_8UC1, 4.0)); },
       {"middlebury2001_2003/tsukuba", "middlebury2001_2003/venus", "middlebury2001_2003/teddy",
        "middlebury2001_2003/cones"}},
      {"middlebury2006",
       "view1.png",
       "view5.png",
       nullptr,
       [](const fs::path& dir) {
         // Scale 3 from the width; the right-view GT as well, for the occlusion check.
         WriteImage(dir / "disp1.png", CodedGt(CV_8UC1, 3.0));
         WriteImage(dir / "disp5.png", CodedGt(CV_8UC1, 3.0));
       },
       {"middlebury2006/Aloe", "middlebury2006/Baby1", "middlebury2006/Bowling1",
        "middlebury2006/Cloth1", "middlebury2006/Cloth3", "middlebury2006/Flowerpots",
        "middlebury2006/Lampshade1", "middlebury2006/Midd1", "middlebury2006/Monopoly",
        "middlebury2006/Plastic", "middlebury2006/Rocks1"}},
      {"middeval3",
       "im0.png",
       "im1.png",
       [](const fs::path& dir) {
         WriteText(dir / "calib.txt",
                   "cam0=[300 0 210; 0 300 20; 0 0 1]\ncam1=[300 0 210; 0 300 20; 0 0 1]\n"
                   "doffs=0\nbaseline=100\nwidth=420\nheight=40\nndisp=32\nvmin=5\nvmax=20\n");
       },
       [](const fs::path& dir) {
         cv::Mat gt(kSize, CV_32FC1, cv::Scalar(kGtDisparity));  // Float pixels, scale 1.
         gt.colRange(0, kGtColumn).setTo(std::numeric_limits<float>::infinity());
         WritePfm(dir / "disp0GT.pfm", gt);
       },
       {"middlebury2014_Q/Motorcycle"}},
      {"kitti",
       "image_0/000001_10.png",
       "image_1/000001_10.png",
       [](const fs::path& dir) {
         WriteText(dir / "calib" / "000001.txt",
                   "P0: 300 0 210 0 0 300 20 0 0 0 1 0\nP1: 300 0 210 -30 0 300 20 0 0 0 1 0\n");
       },
       [](const fs::path& dir) {
         WriteImage(dir / "disp_occ" / "000001_10.png", CodedGt(CV_16UC1, 256.0));
       },
       {"kitti2012/000070"}},
      {"files",
       "sceneL.png",
       "sceneR.png",
       nullptr,
       [](const fs::path& dir) {
         WriteImage(dir / "sceneGT.png", CodedGt(CV_8UC1, 1.0));  // 8-bit: scale 1 assumed.
       },
       {"opencv_samples/aloe"}},
  };
  return layouts;
}

// Sources that read no folder; what they do with a request's path is their own affair.
const std::vector<std::string> kNoFolderSources = {"synthetic"};
// Sources whose GT is computed in pixels, not stored with a scale: a GT scale override is a
// mistake there and is refused whatever its value.
const std::vector<std::string> kComputedGtSources = {"synthetic"};

bool IsListed(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

const FolderLayout* LayoutOf(const std::string& source) {
  for (const FolderLayout& l : Layouts()) {
    if (l.source == source) return &l;
  }
  return nullptr;
}

std::vector<std::string> SourceNames() { return SceneRegistry::Instance().Names(); }

std::vector<std::string> FolderSourceNames() {
  std::vector<std::string> names;
  for (const std::string& n : SourceNames()) {
    if (LayoutOf(n) != nullptr) names.push_back(n);
  }
  return names;
}

std::string SourceTestName(const std::string& s) {
  std::string out;
  for (char ch : s) out += std::isalnum(static_cast<unsigned char>(ch)) ? ch : '_';
  return out;
}

std::unique_ptr<SceneSource> CreateSource(const std::string& name) {
  return SceneRegistry::Instance().Create(name);
}

SceneRequest FolderRequest(const fs::path& dir, std::optional<double> gt_scale = std::nullopt) {
  SceneRequest r;
  r.path = dir;
  r.gt_scale = gt_scale;
  return r;
}

// The what() of the exception `fn` throws, which must be of type E; fails the test otherwise.
template <class E>
std::string SourceMessageOf(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
    return "";
  }
  ADD_FAILURE() << "no exception";
  return "";
}

// Largest known GT disparity.
double MaxGt(const GroundTruth& gt) {
  double max_value = 0.0;
  cv::minMaxLoc(gt.disparity, nullptr, &max_value, nullptr, nullptr, gt.valid);
  return max_value;
}

double MinGt(const GroundTruth& gt) {
  double min_value = 0.0;
  cv::minMaxLoc(gt.disparity, &min_value, nullptr, nullptr, nullptr, gt.valid);
  return min_value;
}

// What the dataset itself states about its disparity range, when it does: line 2 of a
// Middlebury 2001/2003 info.txt (the evaluation's disparity count) or a MiddEval3 calib.txt's
// vmax (else ndisp).
std::optional<double> StatedRange(const fs::path& dir) {
  std::error_code ec;
  if (fs::is_regular_file(dir / "info.txt", ec)) {
    std::ifstream in(dir / "info.txt");
    double scale = 0.0, ndisp = 0.0;
    if (in >> scale >> ndisp && ndisp > 0.0) return ndisp;
  }
  if (fs::is_regular_file(dir / "calib.txt", ec)) {
    std::ifstream in(dir / "calib.txt");
    std::string line;
    std::optional<double> vmax, ndisp;
    while (std::getline(in, line)) {
      if (line.rfind("vmax=", 0) == 0) vmax = std::stod(line.substr(5));
      if (line.rfind("ndisp=", 0) == 0) ndisp = std::stod(line.substr(6));
    }
    return vmax ? vmax : ndisp;
  }
  return std::nullopt;
}

// ---- the fixtures ----------------------------------------------------------------------------

class SceneSourceTestBase {
 protected:
  void MakeRoot() { root_ = testing::MakeTempDir("scene-conformance"); }
  void RemoveRoot() {
    std::error_code ec;
    fs::remove_all(root_, ec);
  }

  // A complete folder of `layout` under root_/name: the views (of `right_size` for the right
  // one), the extras, and GT when `with_gt`.
  fs::path MakeFolder(const FolderLayout& layout, const std::string& name, bool with_gt = true,
                      cv::Size right_size = kSize) {
    const fs::path dir = root_ / name;
    fs::create_directories(dir);
    WriteImage(dir / layout.left, RandomImage(kSize, 1));
    WriteImage(dir / layout.right, RandomImage(right_size, 2));
    if (layout.extras) layout.extras(dir);
    if (with_gt && layout.write_gt) layout.write_gt(dir);
    return dir;
  }

  fs::path root_;
};

class SceneSourceContract : public ::testing::TestWithParam<std::string>,
                            public SceneSourceTestBase {
 protected:
  void SetUp() override { MakeRoot(); }
  void TearDown() override { RemoveRoot(); }
};

class FolderSourceContract : public ::testing::TestWithParam<std::string>,
                             public SceneSourceTestBase {
 protected:
  void SetUp() override {
    MakeRoot();
    layout_ = LayoutOf(GetParam());
    ASSERT_NE(layout_, nullptr);
    source_ = CreateSource(GetParam());
  }
  void TearDown() override { RemoveRoot(); }

  // Load must throw the project's error naming `named` (a path), directly and through
  // LoadScene("NAME:dir").
  void ExpectRejected(const fs::path& dir, const fs::path& named, const std::string& what) {
    SCOPED_TRACE(what);
    const std::string direct = SourceMessageOf<Error>([&] { source_->Load(FolderRequest(dir)); });
    EXPECT_THAT(direct, HasSubstr(named.string()));
    const std::string spec = GetParam() + ":" + dir.string();
    const std::string through = SourceMessageOf<Error>([&] { LoadScene(spec); });
    EXPECT_THAT(through, HasSubstr(named.string()));
  }

  const FolderLayout* layout_ = nullptr;
  std::unique_ptr<SceneSource> source_;
};

// ---- every source ----------------------------------------------------------------------------

TEST_P(SceneSourceContract, IsKnownToThisSuite) {
  EXPECT_TRUE(LayoutOf(GetParam()) != nullptr || IsListed(kNoFolderSources, GetParam()))
      << "scene source '" << GetParam()
      << "' is registered but the conformance suite has no folder layout for it: add one to "
         "Layouts() in tests/scene_source_conformance_test.cc, or list it in kNoFolderSources";
}

TEST_P(SceneSourceContract, DetectIsFalseOnEmptyAndMissingFolders) {
  const auto source = CreateSource(GetParam());
  fs::create_directories(root_ / "empty");
  EXPECT_FALSE(source->Detect(root_ / "empty"));
  EXPECT_FALSE(source->Detect(root_ / "nowhere"));
  // A folder of unrelated files.
  WriteImage(root_ / "other" / "picture.png", RandomImage(kSize, 3));
  WriteText(root_ / "other" / "notes.txt", "hello\n");
  EXPECT_FALSE(source->Detect(root_ / "other"));
}

TEST_P(SceneSourceContract, ClaimsOnlyItsOwnSharedDataFolders) {
  const auto source = CreateSource(GetParam());
  int owned = 0;
  for (const FolderLayout& layout : Layouts()) {
    for (const std::string& folder : layout.shared) {
      const bool mine = layout.source == GetParam();
      EXPECT_EQ(source->Detect(testing::DataPath(folder)), mine) << folder;
      owned += mine;
    }
  }
  EXPECT_EQ(owned > 0, LayoutOf(GetParam()) != nullptr);
}

TEST_P(SceneSourceContract, OtherSourcesLayoutsAreNotDetected) {
  const auto source = CreateSource(GetParam());
  for (const FolderLayout& layout : Layouts()) {
    const fs::path dir = MakeFolder(layout, "layout-" + layout.source);
    EXPECT_EQ(source->Detect(dir), layout.source == GetParam()) << layout.source << " layout";
  }
}

TEST_P(SceneSourceContract, LoadedPairsPassValidate) {
  const auto source = CreateSource(GetParam());
  std::vector<std::pair<std::string, StereoPair>> pairs;
  if (const FolderLayout* layout = LayoutOf(GetParam())) {
    pairs.emplace_back("generated, no GT",
                       source->Load(FolderRequest(MakeFolder(*layout, "plain", false))));
    pairs.emplace_back("generated, GT", source->Load(FolderRequest(MakeFolder(*layout, "gt"))));
    EXPECT_FALSE(pairs[0].second.ground_truth.has_value());
    ASSERT_TRUE(pairs[1].second.ground_truth.has_value());
    for (const std::string& folder : layout->shared) {
      pairs.emplace_back(folder, source->Load(FolderRequest(testing::DataPath(folder))));
    }
  } else {
    // Small sizes: the default 640x480 rendering costs about a second.
    for (const char* args : {"width=96,height=64", "width=160,height=120,seed=3,noise=2"}) {
      SceneRequest request;
      request.args = args;
      pairs.emplace_back(args, source->Load(request));
    }
  }
  for (const auto& [what, pair] : pairs) {
    SCOPED_TRACE(what);
    EXPECT_NO_THROW(pair.Validate());
    EXPECT_FALSE(pair.name.empty());
    EXPECT_FALSE(pair.left.empty());
    if (pair.ground_truth) {
      // Where there is GT, the hint is known and covers it.
      ASSERT_TRUE(pair.max_disparity_hint.has_value());
      EXPECT_GE(*pair.max_disparity_hint + 1e-6, MaxGt(*pair.ground_truth));
    }
  }
}

TEST_P(SceneSourceContract, BadGtScaleOverridesAreRejected) {
  const auto source = CreateSource(GetParam());
  const FolderLayout* layout = LayoutOf(GetParam());
  const fs::path dir = layout != nullptr ? MakeFolder(*layout, "gt") : fs::path();
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> bad = {0.0, -0.0, -1.0, -4.0, std::nan(""), inf, -inf};
  if (IsListed(kComputedGtSources, GetParam())) bad.push_back(4.0);  // Any override.
  for (double scale : bad) {
    SCOPED_TRACE("gt_scale = " + std::to_string(scale));
    const std::string m =
        SourceMessageOf<InvalidArgument>([&] { source->Load(FolderRequest(dir, scale)); });
    EXPECT_THAT(m, HasSubstr("gt-scale"));
  }
}

INSTANTIATE_TEST_SUITE_P(Every, SceneSourceContract, ::testing::ValuesIn(SourceNames()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           return SourceTestName(info.param);
                         });

// ---- every source that reads folders ---------------------------------------------------------

TEST_P(FolderSourceContract, AMissingFolderIsRejectedNamingIt) {
  const fs::path dir = root_ / "nowhere";
  ExpectRejected(dir, dir, "missing folder");
  EXPECT_THAT(SourceMessageOf<IoError>([&] { source_->Load(FolderRequest(dir)); }),
              HasSubstr("no such folder"));
}

TEST_P(FolderSourceContract, AnEmptyFolderIsRejectedAndNotDetected) {
  const fs::path dir = root_ / "empty";
  fs::create_directories(dir);
  EXPECT_FALSE(source_->Detect(dir));
  ExpectRejected(dir, dir, "empty folder");
}

TEST_P(FolderSourceContract, AFolderWithOnlyOneViewIsRejected) {
  for (const bool keep_left : {true, false}) {
    const std::string which = keep_left ? "left" : "right";
    const fs::path dir = MakeFolder(*layout_, "only-" + which);
    fs::remove(dir / (keep_left ? layout_->right : layout_->left));
    ExpectRejected(dir, dir, "only the " + which + " view");
  }
}

TEST_P(FolderSourceContract, AViewThatIsNotAnImageIsRejectedNamingTheFile) {
  for (const bool left : {true, false}) {
    const fs::path dir = MakeFolder(*layout_, left ? "garbage-left" : "garbage-right");
    const fs::path file = dir / (left ? layout_->left : layout_->right);
    std::ofstream(file, std::ios::binary | std::ios::trunc)
        << "\x89PNG but not really: " << std::string(200, '\x17');
    ExpectRejected(dir, file, left ? "garbage left view" : "garbage right view");
    EXPECT_THROW(source_->Load(FolderRequest(dir)), IoError);
  }
}

TEST_P(FolderSourceContract, ViewsOfDifferentSizesAreRejectedNamingAFileAndTheSizes) {
  const fs::path dir = MakeFolder(*layout_, "sizes", true, cv::Size(400, 40));
  ExpectRejected(dir, dir, "views of different sizes");
  const std::string m = SourceMessageOf<IoError>([&] { source_->Load(FolderRequest(dir)); });
  EXPECT_THAT(m, HasSubstr("400x40"));
  EXPECT_THAT(m, HasSubstr("420x40"));
  EXPECT_TRUE(m.find((dir / layout_->right).string()) != std::string::npos ||
              m.find((dir / layout_->left).string()) != std::string::npos)
      << m;
}

TEST_P(FolderSourceContract, ItsOwnLayoutIsDetectedAndLoadedByDetection) {
  const fs::path dir = MakeFolder(*layout_, "own");
  EXPECT_TRUE(source_->Detect(dir));
  // Only this source claims it, so a bare folder resolves to it.
  StereoPair pair;
  ASSERT_NO_THROW(pair = LoadScene(dir.string()));
  const StereoPair direct = source_->Load(FolderRequest(dir));
  EXPECT_EQ(pair.name, direct.name);
  EXPECT_EQ(cv::countNonZero(pair.left != direct.left), 0);
}

TEST_P(FolderSourceContract, TheDefaultGtScaleGivesTheStoredDisparities) {
  const StereoPair pair = source_->Load(FolderRequest(MakeFolder(*layout_, "gt")));
  ASSERT_TRUE(pair.ground_truth.has_value());
  const GroundTruth& gt = *pair.ground_truth;
  EXPECT_EQ(cv::countNonZero(gt.valid), (kSize.width - kGtColumn) * kSize.height);
  EXPECT_EQ(cv::countNonZero(gt.valid.colRange(0, kGtColumn)), 0);
  EXPECT_NEAR(MinGt(gt), kGtDisparity, 1e-5);
  EXPECT_NEAR(MaxGt(gt), kGtDisparity, 1e-5);
}

// With overrides s1 and s2, d(s1)·s1 = d(s2)·s2 everywhere (both are the stored value), and the
// validity does not depend on the scale: on a generated folder and on the shared scene.
TEST_P(FolderSourceContract, AGtScaleOverrideScalesTheDisparitiesProportionally) {
  const double s1 = 1.5, s2 = 6.0;  // Neither is any source's default.
  for (const fs::path& dir : {MakeFolder(*layout_, "gt"), testing::DataPath(layout_->shared[0])}) {
    SCOPED_TRACE(dir.string());
    const StereoPair base = source_->Load(FolderRequest(dir));
    const StereoPair a = source_->Load(FolderRequest(dir, s1));
    const StereoPair b = source_->Load(FolderRequest(dir, s2));
    ASSERT_TRUE(base.ground_truth && a.ground_truth && b.ground_truth);
    EXPECT_EQ(cv::countNonZero(a.ground_truth->valid != base.ground_truth->valid), 0);
    EXPECT_EQ(cv::countNonZero(b.ground_truth->valid != base.ground_truth->valid), 0);
    const cv::Mat& valid = base.ground_truth->valid;
    ASSERT_GT(cv::countNonZero(valid), 0);
    cv::Mat stored_a = a.ground_truth->disparity * s1, stored_b = b.ground_truth->disparity * s2;
    cv::Mat diff;
    cv::absdiff(stored_a, stored_b, diff);
    double worst = 0.0, largest = 0.0;
    cv::minMaxLoc(diff, nullptr, &worst, nullptr, nullptr, valid);
    cv::minMaxLoc(stored_a, nullptr, &largest, nullptr, nullptr, valid);
    EXPECT_LE(worst, 1e-5 * largest);
    // And the override is not the default in disguise.
    EXPECT_NEAR(MaxGt(*a.ground_truth) / MaxGt(*b.ground_truth), s2 / s1, 1e-5);
    EXPECT_GT(std::abs(MaxGt(*a.ground_truth) - MaxGt(*base.ground_truth)), 1e-3);
    // Pairs loaded with an override pass Validate and keep the hint in step with the GT.
    EXPECT_NO_THROW(a.Validate());
    ASSERT_TRUE(a.max_disparity_hint.has_value());
    EXPECT_NEAR(*a.max_disparity_hint, MaxGt(*a.ground_truth), 1e-5);
  }
}

// The default GT of the shared scene has a range a rectified pair can have: positive, below the
// hint the loader gives, well inside the image width, and (where the dataset states one) inside
// the dataset's own disparity range. A wrong default scale (KITTI's 256 applied to 8-bit data,
// or none applied to 16-bit) lands far outside.
TEST_P(FolderSourceContract, TheSharedScenesDefaultGtHasAPlausibleRange) {
  const fs::path dir = testing::DataPath(layout_->shared[0]);
  const StereoPair pair = source_->Load(FolderRequest(dir));
  ASSERT_TRUE(pair.ground_truth.has_value()) << dir;
  const GroundTruth& gt = *pair.ground_truth;
  ASSERT_GT(cv::countNonZero(gt.valid), static_cast<int>(gt.valid.total() / 10));
  const double min_d = MinGt(gt), max_d = MaxGt(gt);
  EXPECT_GT(min_d, 0.0);
  EXPECT_GE(max_d, 4.0);
  EXPECT_LT(max_d, pair.size().width / 4.0);
  ASSERT_TRUE(pair.max_disparity_hint.has_value());
  EXPECT_LE(max_d, *pair.max_disparity_hint + 1e-6);
  if (const std::optional<double> stated = StatedRange(dir)) {
    EXPECT_LE(max_d, *stated + 1.0) << "the dataset states a range of " << *stated << " px";
    EXPECT_GT(max_d, 0.5 * *stated) << "the dataset states a range of " << *stated << " px";
  }
}

INSTANTIATE_TEST_SUITE_P(Every, FolderSourceContract, ::testing::ValuesIn(FolderSourceNames()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           return SourceTestName(info.param);
                         });

TEST(SceneSourceConformanceTest, EveryBuiltInSourceIsRegistered) {
  const std::vector<std::string> names = SourceNames();
  for (const char* expected :
       {"files", "kitti", "middeval3", "middlebury2003", "middlebury2006", "synthetic"}) {
    EXPECT_THAT(names, ::testing::Contains(expected));
  }
}

}  // namespace
}  // namespace stereoloop
