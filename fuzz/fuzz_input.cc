#include "fuzz_input.h"

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <random>
#include <system_error>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "stereoloop/error.h"

namespace fs = std::filesystem;

namespace stereoloop::fuzz {

namespace {

const fs::path& ScratchRoot() {
  static const fs::path root = [] {
    fs::path p = fs::temp_directory_path() / ("stereoloop-fuzz-" + std::to_string(::getpid()));
    fs::create_directories(p);
    std::atexit([] {
      std::error_code ec;
      fs::remove_all(ScratchRoot(), ec);
    });
    return p;
  }();
  return root;
}

constexpr std::string_view kSectionMark = "--- ";

}  // namespace

fs::path FreshScratchFolder() {
  const fs::path folder = ScratchRoot() / "input";
  std::error_code ec;
  fs::remove_all(folder, ec);
  fs::create_directories(folder);
  return folder;
}

fs::path WriteFile(const fs::path& folder, const std::string& name, std::string_view bytes) {
  const fs::path path = folder / name;
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw IoError("fuzz: cannot write scratch file '" + path.string() + "'");
  return path;
}

std::vector<Section> SplitSections(std::string_view input) {
  // Where the headers start: the input's first byte or a byte after a newline.
  std::vector<std::size_t> headers;
  for (std::size_t at = 0; at < input.size(); at = input.find('\n', at) + 1) {
    if (input.substr(at, kSectionMark.size()) == kSectionMark) headers.push_back(at);
    if (input.find('\n', at) == std::string_view::npos) break;
  }
  std::vector<Section> sections;
  for (std::size_t k = 0; k < headers.size(); ++k) {
    const std::size_t name_start = headers[k] + kSectionMark.size();
    // The section ends before the newline that precedes the next header.
    const std::size_t end = k + 1 < headers.size() ? headers[k + 1] - 1 : input.size();
    const std::size_t name_end = std::min(input.find('\n', name_start), end);
    const std::size_t body_start = std::min(name_end + 1, end);
    sections.emplace_back(std::string(input.substr(name_start, name_end - name_start)),
                          std::string(input.substr(body_start, end - body_start)));
  }
  return sections;
}

std::string JoinSections(const std::vector<Section>& sections) {
  std::string out;
  for (const auto& [name, body] : sections) {
    if (!out.empty()) out += '\n';
    out += std::string(kSectionMark) + name + "\n" + body;
  }
  return out;
}

std::pair<std::string_view, std::string_view> SplitFirstLine(std::string_view input) {
  const std::size_t nl = input.find('\n');
  if (nl == std::string_view::npos) return {input, {}};
  return {input.substr(0, nl), input.substr(nl + 1)};
}

std::string TexturePng(int width, int height, int seed) {
  cv::Mat image(height, width, CV_8UC1);
  cv::RNG rng(static_cast<std::uint64_t>(seed) + 1);
  rng.fill(image, cv::RNG::UNIFORM, 0, 256);
  std::vector<uchar> png;
  cv::imencode(".png", image, png);
  return std::string(png.begin(), png.end());
}

}  // namespace stereoloop::fuzz
