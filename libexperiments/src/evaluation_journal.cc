#include "stereoloop/experiments/evaluation_journal.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <system_error>

#include "stereoloop/error.h"
#include "stereoloop/io.h"

namespace fs = std::filesystem;

namespace stereoloop::experiments {

namespace {

// Bump when the record format changes: journals of another version start over.
constexpr int kJournalVersion = 1;

// The lines of `text`; `complete` is false when the last one has no newline (a torn write).
std::vector<std::string> SplitLines(const std::string& text, bool* complete) {
  std::vector<std::string> lines;
  std::size_t begin = 0;
  while (begin < text.size()) {
    const std::size_t end = text.find('\n', begin);
    if (end == std::string::npos) {
      lines.push_back(text.substr(begin));
      *complete = false;
      return lines;
    }
    lines.push_back(text.substr(begin, end - begin));
    begin = end + 1;
  }
  *complete = true;
  return lines;
}

}  // namespace

EvaluationJournal::Json EvaluationJournal::Number(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  return value;
}

double EvaluationJournal::ToDouble(const Json& json) {
  if (json.is_string()) {
    const std::string& s = json.get_ref<const std::string&>();
    if (s == "nan") return std::numeric_limits<double>::quiet_NaN();
    if (s == "inf") return std::numeric_limits<double>::infinity();
    if (s == "-inf") return -std::numeric_limits<double>::infinity();
  }
  if (!json.is_number()) {
    throw Json::type_error::create(302, "not a number or \"nan\"/\"inf\"/\"-inf\"", &json);
  }
  return json.get<double>();
}

nlohmann::ordered_json MetricValueToJournal(const MetricValue& value) {
  nlohmann::ordered_json out = {{"value", EvaluationJournal::Number(value.value)}};
  if (!value.defined()) out["undefined"] = value.undefined_reason;
  return out;
}

MetricValue MetricValueFromJournal(const nlohmann::ordered_json& json) {
  MetricValue out;
  out.value = EvaluationJournal::ToDouble(json.at("value"));
  if (json.contains("undefined")) out.undefined_reason = json.at("undefined").get<std::string>();
  return out;
}

EvaluationJournal::EvaluationJournal(fs::path path, const std::string& command, const Json& run,
                                     const std::function<bool(const Json&)>& valid)
    : path_(std::move(path)) {
  const std::string run_dump = run.dump();
  fingerprint_ = Hex64(Fnv1a(run_dump.data(), run_dump.size()));
  const Json header = {{"journal", "stereoloop " + command},
                       {"version", kJournalVersion},
                       {"fingerprint", fingerprint_},
                       {"run", run}};
  const std::string header_line = header.dump() + "\n";

  // The valid prefix of an existing journal of this run, as text to keep.
  std::string keep;
  std::error_code ec;
  if (fs::exists(path_, ec)) {
    const std::string text = ReadTextFile(path_, "journal");
    bool complete = true;
    const std::vector<std::string> lines = SplitLines(text, &complete);
    bool ours = false;
    bool readable = false;
    if (!lines.empty() && (complete || lines.size() > 1)) {
      const Json old = Json::parse(lines.front(), nullptr, /*allow_exceptions=*/false);
      readable = old.is_object();
      ours = readable && old.value("journal", "") == header["journal"] &&
             old.value("version", -1) == kJournalVersion && old.contains("run") &&
             old["run"].dump() == run_dump;
    }
    if (ours) {
      start_ = Start::kResumed;
      keep = lines.front() + "\n";
      for (std::size_t i = 1; i < lines.size(); ++i) {
        const bool last_torn = !complete && i + 1 == lines.size();
        Json record = last_torn ? Json(Json::value_t::discarded)
                                : Json::parse(lines[i], nullptr, /*allow_exceptions=*/false);
        bool ok = record.is_object();
        if (ok && valid) {
          try {
            ok = valid(record);
          } catch (const std::exception&) {
            ok = false;
          }
        }
        if (!ok) {
          dropped_ = static_cast<int>(lines.size() - i);
          break;
        }
        keep += lines[i] + "\n";
        records_.push_back(std::move(record));
      }
      if (dropped_ > 0) {
        note_ = "dropped the last " + std::to_string(dropped_) + " line(s) of " + path_.string() +
                " (torn or unreadable: the writer was killed mid-line?); " +
                std::to_string(records_.size()) + " record(s) kept";
      }
    } else {
      start_ = Start::kReplaced;
      note_ = path_.string() +
              (readable ? " belongs to another run (its settings differ from this one's)"
                        : " has no readable header") +
              ", so it is not reused: starting over and replacing it";
    }
  }
  if (start_ != Start::kResumed) keep = header_line;
  // Rewrite when the file is new, replaced or had lines dropped: appends must follow the last
  // valid line. The rewrite is atomic, so a kill now leaves the old journal or the new one.
  if (start_ != Start::kResumed || dropped_ > 0) WriteTextAtomically(path_, keep);

  fd_ = ::open(path_.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd_ < 0) {
    throw IoError("cannot open journal '" + path_.string() + "' to append: " +
                  std::strerror(errno));
  }
}

EvaluationJournal::~EvaluationJournal() {
  if (fd_ >= 0) ::close(fd_);
}

void EvaluationJournal::Append(const Json& record) {
  const std::string line = record.dump() + "\n";
  std::lock_guard<std::mutex> lock(mutex_);
  if (!write_error_.empty()) throw IoError(write_error_);
  // Where this line starts: a write that fails half-way is cut back to here, so that the journal
  // stays a sequence of whole lines even when the disk fills up (or RLIMIT_FSIZE is reached).
  struct stat before {};
  const bool sized = ::fstat(fd_, &before) == 0;
  // One write(2) for the whole line; loop only for the (rare) short write or EINTR.
  std::size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = ::write(fd_, line.data() + done, line.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = n < 0 ? std::strerror(errno) : "nothing written (disk full?)";
      const bool cut = done == 0 || (sized && ::ftruncate(fd_, before.st_size) == 0);
      // Later appends fail the same way: the run is ending, and a line after a hole would be lost.
      write_error_ = "cannot append to journal '" + path_.string() + "': " + why +
                     (cut ? "; the journal keeps every record before this one"
                          : "; its last line is torn and is dropped when the run resumes");
      throw IoError(write_error_);
    }
    done += static_cast<std::size_t>(n);
  }
}

}  // namespace stereoloop::experiments
