// Target "pfm": DecodePfm on arbitrary bytes. Oracle besides "no crash": what decodes re-encodes
// and decodes to the same bits (NaN payloads included).
#include <cstring>
#include <stdexcept>

#include <opencv2/core.hpp>

#include "fuzz_target.h"
#include "stereoloop/io.h"

namespace stereoloop::fuzz {

namespace {

bool SameBits(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  const std::size_t row = a.cols * a.elemSize();
  for (int r = 0; r < a.rows; ++r) {
    if (std::memcmp(a.ptr(r), b.ptr(r), row) != 0) return false;
  }
  return true;
}

cv::Mat Ramp(int width, int height, int channels) {
  cv::Mat m(height, width, CV_MAKETYPE(CV_32F, channels));
  float v = 0.5f;
  for (int r = 0; r < height; ++r) {
    auto* p = m.ptr<float>(r);
    for (int i = 0; i < width * channels; ++i) p[i] = (v += 1.25f);
  }
  return m;
}

}  // namespace

void FuzzPfm(std::string_view input) {
  const cv::Mat image = DecodePfm(input, "fuzz input");
  if (image.empty() || (image.type() != CV_32FC1 && image.type() != CV_32FC3)) {
    throw std::logic_error("DecodePfm returned an empty or wrongly typed image");
  }
  if (!SameBits(DecodePfm(EncodePfm(image), "re-encoded"), image)) {
    throw std::logic_error("a decoded PFM does not survive EncodePfm + DecodePfm");
  }
}

std::vector<Seed> PfmSeeds() {
  std::vector<Seed> seeds;
  cv::Mat grey = Ramp(5, 3, 1);
  grey.at<float>(1, 2) = std::numeric_limits<float>::infinity();  // Middlebury's "unknown".
  seeds.push_back({"grey-5x3.pfm", EncodePfm(grey)});
  seeds.push_back({"colour-4x2.pfm", EncodePfm(Ramp(4, 2, 3))});
  // Big endian (positive scale), the Middlebury 2014 scale and a CR LF header end.
  std::string big = "Pf\n2 1\n1.0\n";
  for (float f : {1.5f, -2.0f}) {
    std::uint32_t u;
    std::memcpy(&u, &f, 4);
    for (int s = 24; s >= 0; s -= 8) big += static_cast<char>((u >> s) & 0xff);
  }
  seeds.push_back({"big-endian.pfm", big});
  std::string middlebury = EncodePfm(grey);
  middlebury.replace(middlebury.find("\n-1\n"), 4, "\n-0.003922\n");
  seeds.push_back({"scale-1-255.pfm", middlebury});
  std::string crlf = EncodePfm(grey);
  crlf.replace(crlf.find("\n-1\n"), 4, "\r\n-1\r\n");
  seeds.push_back({"crlf.pfm", crlf});
  std::string truncated = EncodePfm(grey);
  truncated.resize(truncated.size() - 7);
  seeds.push_back({"truncated.pfm", truncated, false});
  seeds.push_back({"lying-header.pfm", "Pf\n100000 100000\n-1\n\x01\x02\x03\x04", false});
  return seeds;
}

}  // namespace stereoloop::fuzz
