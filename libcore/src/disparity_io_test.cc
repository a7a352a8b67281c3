#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "stereoloop/error.h"
#include "stereoloop/io.h"
#include "stereoloop/observation.h"
#include "test_util.h"
#include "loop_cli_test_util.h"

namespace fs = std::filesystem;

namespace stereoloop {
namespace {

// A 40x30 map: a ramp of disparities 1..~60 px with quarter-pixel steps, invalid in a band of
// columns and on a checkerboard of single pixels, so validity is not one simple block.
Disparity MakeDisparity() {
  Disparity d;
  d.value.create(30, 40, CV_32FC1);
  d.valid.create(30, 40, CV_8UC1);
  for (int y = 0; y < 30; ++y) {
    for (int x = 0; x < 40; ++x) {
      d.value.at<float>(y, x) = 1.0f + 0.25f * static_cast<float>(x + 5 * y % 7 + y);
      const bool invalid = (x >= 10 && x < 14) || ((x + y) % 9 == 0);
      d.valid.at<uchar>(y, x) = invalid ? 0 : 255;
    }
  }
  d.roi = cv::Rect(0, 0, 40, 30);
  return d;
}

using ::stereoloop::testing::ReadAll;

TEST(DisparityIoTest, Png16RoundTripsAs256TimesDisparity) {
  const fs::path dir = testing::MakeTempDir("disp-png");
  Disparity d = MakeDisparity();
  // Values the format cannot hold: 0 px (would read as "none") and 300 px (above 65535/256).
  d.value.at<float>(0, 1) = 0.0f;
  d.value.at<float>(0, 2) = 300.0f;
  d.valid.at<uchar>(0, 1) = d.valid.at<uchar>(0, 2) = 255;
  // A value off the 1/256 lattice rounds to the nearest step.
  d.value.at<float>(0, 3) = 17.3f;
  d.valid.at<uchar>(0, 3) = 255;

  const int unrepresentable = WriteDisparityPng16(dir / "d.png", d);
  EXPECT_EQ(unrepresentable, 2);

  const cv::Mat png = cv::imread((dir / "d.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(png.type(), CV_16UC1);
  ASSERT_EQ(png.size(), d.size());
  for (int y = 0; y < png.rows; ++y) {
    for (int x = 0; x < png.cols; ++x) {
      const int stored = png.at<std::uint16_t>(y, x);
      const float value = d.value.at<float>(y, x);
      if (!d.valid.at<uchar>(y, x) || value <= 0.0f) {
        EXPECT_EQ(stored, 0) << "at " << x << "," << y;
      } else if (value >= 256.0f) {
        EXPECT_EQ(stored, 65535);
      } else {
        EXPECT_NEAR(stored / 256.0, value, 0.5 / 256.0 + 1e-9) << "at " << x << "," << y;
      }
    }
  }
  EXPECT_EQ(png.at<std::uint16_t>(0, 3), static_cast<int>(std::lround(17.3 * 256.0)));
  // No temporary left behind by the atomic write.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

TEST(DisparityIoTest, PfmHasInfinityWhereInvalid) {
  const fs::path dir = testing::MakeTempDir("disp-pfm");
  const Disparity d = MakeDisparity();
  WriteDisparityPfm(dir / "d.pfm", d);
  const cv::Mat pfm = ReadPfm(dir / "d.pfm");
  ASSERT_EQ(pfm.type(), CV_32FC1);
  ASSERT_EQ(pfm.size(), d.size());
  int invalid = 0;
  for (int y = 0; y < pfm.rows; ++y) {
    for (int x = 0; x < pfm.cols; ++x) {
      const float v = pfm.at<float>(y, x);
      if (d.valid.at<uchar>(y, x)) {
        EXPECT_EQ(v, d.value.at<float>(y, x)) << "at " << x << "," << y;
      } else {
        EXPECT_TRUE(std::isinf(v) && v > 0) << "at " << x << "," << y << ": " << v;
        ++invalid;
      }
    }
  }
  EXPECT_GT(invalid, 4 * 30);  // The band alone has 120 invalid pixels.
}

TEST(DisparityIoTest, ColourMapIsBlackExactlyWhereInvalid) {
  const fs::path dir = testing::MakeTempDir("disp-colour");
  const Disparity d = MakeDisparity();
  WriteDisparityColor(dir / "c.png", d);
  const cv::Mat colour = cv::imread((dir / "c.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(colour.type(), CV_8UC3);
  ASSERT_EQ(colour.size(), d.size());
  for (int y = 0; y < colour.rows; ++y) {
    for (int x = 0; x < colour.cols; ++x) {
      const cv::Vec3b c = colour.at<cv::Vec3b>(y, x);
      const bool black = c == cv::Vec3b(0, 0, 0);
      // TURBO has no black entry, so a valid pixel is never black.
      EXPECT_EQ(black, d.valid.at<uchar>(y, x) == 0) << "at " << x << "," << y;
    }
  }
  // Different disparities get different colours across the valid range.
  EXPECT_NE(colour.at<cv::Vec3b>(0, 0), colour.at<cv::Vec3b>(29, 39));
}

class PlyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    pair_.name = "ply-test";
    pair_.left = cv::Mat(30, 40, CV_8UC1);
    cv::randu(pair_.left, 0, 256);
    pair_.right = pair_.left.clone();
    Camera camera;
    camera.focal_px = 100.0;
    camera.baseline_m = 0.2;
    camera.cx = 20.0;
    camera.cy = 15.0;
    pair_.camera = camera;
  }

  StereoPair pair_;
};

// Parses "element vertex N" and returns N and the header length, or -1.
std::pair<long, std::size_t> PlyVertexCount(const std::string& file) {
  const std::size_t end = file.find("end_header\n");
  if (end == std::string::npos) return {-1, 0};
  const std::string header = file.substr(0, end);
  const std::size_t at = header.find("element vertex ");
  if (at == std::string::npos) return {-1, 0};
  return {std::stol(header.substr(at + 15)), end + std::strlen("end_header\n")};
}

TEST_F(PlyTest, HeaderCountAndPointsMatchTheValidPixels) {
  const fs::path dir = testing::MakeTempDir("ply");
  const Disparity d = MakeDisparity();
  const Observation observation(pair_, d, Horopter::FromPixels(5.0, 10.0));

  const long all = WritePly(dir / "all.ply", observation, /*horopter_only=*/false);
  const long in_band = WritePly(dir / "band.ply", observation, /*horopter_only=*/true);
  EXPECT_EQ(all, cv::countNonZero(d.valid));  // Every disparity is > 0: every point is finite.
  EXPECT_EQ(in_band, cv::countNonZero(observation.HoropterMask()));
  EXPECT_GT(in_band, 0);
  EXPECT_LT(in_band, all);

  const std::string file = ReadAll(dir / "all.ply");
  EXPECT_EQ(file.rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u);
  for (const char* property : {"property float x\n", "property float y\n", "property float z\n",
                               "property uchar red\n", "property uchar green\n",
                               "property uchar blue\n"}) {
    EXPECT_NE(file.find(property), std::string::npos) << property;
  }
  const auto [count, header_size] = PlyVertexCount(file);
  EXPECT_EQ(count, all);
  ASSERT_EQ(file.size(), header_size + static_cast<std::size_t>(all) * 15);

  // The first vertex is the first valid pixel in row-major order, (0, 0): depth f·B/d and grey.
  ASSERT_TRUE(d.valid.at<uchar>(0, 1));
  ASSERT_FALSE(d.valid.at<uchar>(0, 0));  // (0 + 0) % 9 == 0: the first valid pixel is (1, 0).
  float xyz[3];
  std::memcpy(xyz, file.data() + header_size, sizeof xyz);
  const double disparity = d.value.at<float>(0, 1);
  const double z = 100.0 * 0.2 / disparity;
  EXPECT_NEAR(xyz[2], z, 1e-4 * z);
  EXPECT_NEAR(xyz[0], (1 - 20.0) * z / 100.0, 1e-4);
  EXPECT_NEAR(xyz[1], (0 - 15.0) * z / 100.0, 1e-4);
  const auto* rgb = reinterpret_cast<const unsigned char*>(file.data() + header_size + 12);
  EXPECT_EQ(rgb[0], pair_.left.at<uchar>(0, 1));
  EXPECT_EQ(rgb[1], rgb[0]);
  EXPECT_EQ(rgb[2], rgb[0]);

  const auto [band_count, band_header] = PlyVertexCount(ReadAll(dir / "band.ply"));
  EXPECT_EQ(band_count, in_band);
  EXPECT_GT(band_header, 0u);
}

TEST_F(PlyTest, NeedsACamera) {
  const fs::path dir = testing::MakeTempDir("ply-nocam");
  pair_.camera.reset();
  const Observation observation(pair_, MakeDisparity());
  try {
    WritePly(dir / "c.ply", observation, false);
    FAIL() << "WritePly without a camera must throw";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("camera"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "c.ply"));
}

}  // namespace
}  // namespace stereoloop
