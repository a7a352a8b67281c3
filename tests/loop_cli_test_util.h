// Helpers for the end-to-end tests (and the unit tests that read files): the small scene and BM
// flags most CLI tests use, writing and reading files, journals, CSV tables.
#pragma once

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace stereoloop::testing {

inline std::string Quote(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

// A 160x120 synthetic scene and OpenCV BM on it: fast enough for a CLI test to run many times.
inline constexpr const char* kScene = "--scene synthetic:width=160,height=120";
inline constexpr const char* kBm = "--matcher opencv-bm --set numDisparities=32 --set blockSize=11";

// An experiment slow enough for a signal or a kill to land mid-run: about 20 jobs (two synthetic
// scenes, BM with one and two actuators, es and SBPLX, the gt-bad-2 oracle) of a few tenths of
// a second each, one at a time.
inline constexpr const char* kSlowExperiment = R"(name: slow
scenes:
  - synthetic:width=320,height=240,seed=1
  - synthetic:width=320,height=240,seed=2
matchers:
  - {name: opencv-bm, set: {numDisparities: 32, blockSize: 9}}
actuators:
  - [uniquenessRatio=0:30]
  - [uniquenessRatio=0:30, blockSize=5:15]
objectives:
  - {expression: "outlier-fraction+lr-consistency", label: mix}
controllers:
  - es
  - nlopt:LN_SBPLX
budget: 25
oracle: {metric: gt-bad-2, max_points: 30}
baselines: {ros: false}
)";

// Writes `text` to DIR/NAME (creating DIR) and returns the path.
inline std::filesystem::path WriteFile(const std::filesystem::path& dir, const std::string& name,
                                       const std::string& text) {
  std::filesystem::create_directories(dir);
  std::ofstream(dir / name) << text;
  return dir / name;
}

inline std::string ReadAll(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline nlohmann::json ReadJson(const std::filesystem::path& path) {
  return nlohmann::json::parse(ReadAll(path));
}

// The records of a checkpoint journal: its complete lines but the header (a torn last line has
// no newline and is not counted).
inline int JournalRecords(const std::filesystem::path& journal) {
  if (!std::filesystem::exists(journal)) return 0;
  const std::string text = ReadAll(journal);
  const auto lines = static_cast<int>(std::count(text.begin(), text.end(), '\n'));
  return lines > 0 ? lines - 1 : 0;
}

// A CSV file (RFC 4180: quoted fields may hold commas, doubled quotes and newlines) as rows of
// named fields; the first row is the header.
struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::map<std::string, std::string>> rows;
};

inline CsvTable ReadCsvTable(const std::filesystem::path& path) {
  const std::string text = ReadAll(path);
  std::vector<std::vector<std::string>> records(1);
  std::string field;
  bool quoted = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      records.back().push_back(field);
      field.clear();
    } else if (c == '\n') {
      records.back().push_back(field);
      field.clear();
      records.emplace_back();
    } else {
      field += c;
    }
  }
  if (records.back().empty()) records.pop_back();
  CsvTable table;
  if (records.empty()) return table;
  table.header = records.front();
  for (std::size_t r = 1; r < records.size(); ++r) {
    std::map<std::string, std::string> row;
    for (std::size_t k = 0; k < records[r].size() && k < table.header.size(); ++k) {
      row[table.header[k]] = records[r][k];
    }
    // A row with another field count is malformed: mark it so the tests notice.
    if (records[r].size() != table.header.size())
      row["#fields"] = std::to_string(records[r].size());
    table.rows.push_back(std::move(row));
  }
  return table;
}

}  // namespace stereoloop::testing
