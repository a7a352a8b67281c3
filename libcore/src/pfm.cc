// Portable float map (PFM) reader and writer.
//
// Format (netpbm / Debevec): a text header "Pf" (one channel) or "PF" (three, RGB), the width and
// height, and a scale field, each separated by white space, then exactly one white-space byte and
// width·height·channels IEEE floats, rows from the bottom of the image to the top. The scale's
// sign gives the byte order (negative: little endian). Its magnitude is informational: the
// values are stored as they are meant to be read. Middlebury 2014 writes -1/255 there and stores
// disparities in pixels, so applying the magnitude (as cv::imread does, dividing by it) would
// inflate them 255 times. We therefore return the stored values unchanged.
#include <bit>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <system_error>
#include <string>
#include <string_view>
#include <vector>

#include "stereoloop/error.h"
#include "stereoloop/io.h"

namespace fs = std::filesystem;

namespace stereoloop {

namespace {

// Largest width or height accepted. Far above any stereo data set; it only keeps the byte-count
// arithmetic below in range. The real bound is the file size, checked before allocating.
constexpr std::uint64_t kMaxPfmSide = 1u << 20;
// The header of a valid file ends well before this many bytes.
constexpr std::size_t kMaxHeaderBytes = 256;

bool IsSpace(char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; }

// Reads the header of `bytes`; throws IoError naming `path` when it is malformed.
struct PfmHeader {
  int channels = 0;
  std::uint64_t width = 0, height = 0;
  double scale = 0.0;
  std::size_t data_offset = 0;
};

PfmHeader ParseHeader(std::string_view bytes, const std::string& what) {
  const auto bad = [&](const std::string& why) {
    return IoError("cannot read PFM '" + what + "': " + why);
  };
  if (bytes.size() < 3 || bytes[0] != 'P' || (bytes[1] != 'f' && bytes[1] != 'F')) {
    throw bad("not a PFM file (it must start with \"Pf\" or \"PF\")");
  }
  PfmHeader header;
  header.channels = bytes[1] == 'F' ? 3 : 1;
  std::size_t pos = 2;
  const std::size_t limit = std::min(bytes.size(), kMaxHeaderBytes);

  // One white-space separated token; `pos` ends on the byte after it.
  const auto token = [&](const char* what) {
    if (pos >= limit || !IsSpace(bytes[pos]))
      throw bad(std::string("malformed header before ") + what);
    while (pos < limit && IsSpace(bytes[pos])) ++pos;
    const std::size_t start = pos;
    while (pos < limit && !IsSpace(bytes[pos])) ++pos;
    if (pos == start || pos >= limit) throw bad(std::string("header is truncated at ") + what);
    return std::string(bytes.data() + start, pos - start);
  };
  const auto side = [&](const char* what) {
    const std::string text = token(what);
    if (text.find_first_not_of("0123456789") != std::string::npos) {
      throw bad(std::string(what) + " '" + text + "' is not a positive integer");
    }
    // More than 12 digits cannot be in range and would overflow the conversion.
    const std::uint64_t value = text.size() > 12 ? kMaxPfmSide + 1 : std::stoull(text);
    if (value == 0 || value > kMaxPfmSide) {
      throw bad(std::string(what) + " " + text + " is out of range 1.." +
                std::to_string(kMaxPfmSide));
    }
    return value;
  };
  header.width = side("width");
  header.height = side("height");
  const std::string scale_text = token("scale");
  char* end = nullptr;
  header.scale = std::strtod(scale_text.c_str(), &end);
  if (end != scale_text.c_str() + scale_text.size() || !std::isfinite(header.scale) ||
      header.scale == 0.0) {
    throw bad("scale field '" + scale_text + "' must be a finite non-zero number");
  }
  // Exactly one white-space byte ends the header; tolerate a CR LF pair from text-mode writers.
  if (bytes[pos] == '\r' && pos + 1 < bytes.size() && bytes[pos + 1] == '\n') ++pos;
  header.data_offset = pos + 1;
  return header;
}

std::uint32_t ByteSwap(std::uint32_t v) {
  return (v >> 24) | ((v >> 8) & 0x0000ff00u) | ((v << 8) & 0x00ff0000u) | (v << 24);
}

}  // namespace

cv::Mat ReadPfm(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError("cannot read '" + path.string() + "': no such file");
  if (fs::is_directory(path, ec)) {
    throw IoError("cannot read '" + path.string() + "': it is a folder, not a PFM file");
  }
  const std::uintmax_t file_size = fs::file_size(path, ec);
  if (ec) throw IoError("cannot read '" + path.string() + "': " + ec.message());
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot read '" + path.string() + "': cannot open it");
  std::string bytes(static_cast<std::size_t>(file_size), '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (static_cast<std::uintmax_t>(in.gcount()) != file_size) {
    throw IoError("cannot read '" + path.string() + "': read error");
  }
  return DecodePfm(bytes, path.string());
}

cv::Mat DecodePfm(std::string_view bytes, const std::string& what) {
  const PfmHeader header = ParseHeader(bytes, what);
  const std::uint64_t count = header.width * header.height * header.channels;  // <= 3·2^40.
  const std::uint64_t needed = count * sizeof(float);
  const std::uint64_t available = bytes.size() - header.data_offset;
  if (needed > available) {
    throw IoError("cannot read PFM '" + what + "': the header says " +
                  std::to_string(header.width) + "x" + std::to_string(header.height) + "x" +
                  std::to_string(header.channels) + " floats (" + std::to_string(needed) +
                  " bytes) but only " + std::to_string(available) +
                  " bytes follow it; the file is truncated or its header is wrong");
  }
  // cv::Mat indexes with int: a side this large passes the size check only for a file of
  // gigabytes, but must not wrap around either.
  if (header.width * header.channels > static_cast<std::uint64_t>(INT32_MAX / sizeof(float))) {
    throw IoError("cannot read PFM '" + what + "': rows of " + std::to_string(header.width) +
                  " pixels are too wide");
  }

  const int rows = static_cast<int>(header.height);
  const int cols = static_cast<int>(header.width);
  cv::Mat image(rows, cols, CV_MAKETYPE(CV_32F, header.channels));
  const bool little = header.scale < 0.0;
  const bool swap = little != (std::endian::native == std::endian::little);
  const std::size_t row_bytes = static_cast<std::size_t>(cols) * header.channels * sizeof(float);
  for (int r = 0; r < rows; ++r) {
    // Stored bottom row first.
    const char* src =
        bytes.data() + header.data_offset + static_cast<std::size_t>(rows - 1 - r) * row_bytes;
    auto* dst = image.ptr<std::uint32_t>(r);
    std::memcpy(dst, src, row_bytes);
    if (swap) {
      for (std::size_t i = 0; i < row_bytes / sizeof(float); ++i) dst[i] = ByteSwap(dst[i]);
    }
  }
  // OpenCV's channel order is BGR; PFM stores RGB.
  if (header.channels == 3) cv::cvtColor(image, image, cv::COLOR_RGB2BGR);
  return image;
}

std::string EncodePfm(const cv::Mat& image) {
  if (image.empty() || (image.type() != CV_32FC1 && image.type() != CV_32FC3)) {
    throw InvalidArgument("cannot encode PFM: the image must be a non-empty CV_32FC1 (or CV_32FC3)");
  }
  cv::Mat data;  // Not a header of `image`: the conversion must not write into the caller's.
  if (image.channels() == 3) {
    cv::cvtColor(image, data, cv::COLOR_BGR2RGB);
  } else {
    data = image;
  }
  std::string bytes = std::string(data.channels() == 3 ? "PF" : "Pf") + "\n" +
                      std::to_string(data.cols) + " " + std::to_string(data.rows) + "\n-1\n";
  const std::size_t row_floats = static_cast<std::size_t>(data.cols) * data.channels();
  std::vector<std::uint32_t> row(row_floats);
  for (int r = data.rows - 1; r >= 0; --r) {
    std::memcpy(row.data(), data.ptr<float>(r), row_floats * sizeof(float));
    if constexpr (std::endian::native != std::endian::little) {
      for (auto& v : row) v = ByteSwap(v);
    }
    bytes.append(reinterpret_cast<const char*>(row.data()), row_floats * sizeof(float));
  }
  return bytes;
}

void WritePfm(const fs::path& path, const cv::Mat& image) {
  if (image.empty() || (image.type() != CV_32FC1 && image.type() != CV_32FC3)) {
    throw InvalidArgument("cannot write PFM '" + path.string() +
                          "': the image must be a non-empty CV_32FC1 (or CV_32FC3)");
  }
  const std::string bytes = EncodePfm(image);
  WriteAtomically(path, [&](const fs::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw IoError("cannot write '" + path.string() + "': cannot open a file there");
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) throw IoError("cannot write '" + path.string() + "' (disk full?)");
  });
}

}  // namespace stereoloop
