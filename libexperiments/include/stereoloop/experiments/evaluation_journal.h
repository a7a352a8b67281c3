// A checkpoint journal: the finished evaluations of a run, appended one JSON line each as they
// finish, so that a run killed at any point (even by SIGKILL) resumes where it stopped.
//
// The file is JSON lines. The first line is a header naming the run: the command, a format
// version, and the run's fingerprint (a JSON object of everything that determines the results,
// and a 64-bit FNV-1a hash of its compact dump for people and tests to compare). Each later line
// is one record, written with a single write(2) of the whole line and its newline. No fsync:
// data written before a SIGKILL is in the kernel's page cache and survives the process; only a
// machine crash could lose the last lines, and those are then simply measured again.
//
// Loading trusts the longest valid prefix: the first line that does not parse (the torn last
// line of a killed writer, or one without its newline), is not a JSON object or fails the
// caller's check is dropped with everything after it, and the file is rewritten to that prefix
// before anything is appended. A header of another run (another fingerprint, version or command)
// is never reused: the journal starts over.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "stereoloop/experiments/hash.h"
#include "stereoloop/metric.h"

namespace stereoloop::experiments {

class EvaluationJournal {
 public:
  using Json = nlohmann::ordered_json;

  // What Open found.
  enum class Start {
    kNew,       // No journal: a new one was written.
    kResumed,   // A journal of this run: its records are loaded.
    kReplaced,  // A journal of another run, or no readable header: replaced by a new one.
  };

  // Opens the journal at `path` for a run of `command` ("sweep", "tune") whose results are
  // determined by `run` (a JSON object). Records for which `valid` (if given) returns false end
  // the valid prefix like a torn line. Throws IoError when the file cannot be read or written.
  EvaluationJournal(std::filesystem::path path, const std::string& command, const Json& run,
                    const std::function<bool(const Json&)>& valid = {});
  ~EvaluationJournal();
  EvaluationJournal(const EvaluationJournal&) = delete;
  EvaluationJournal& operator=(const EvaluationJournal&) = delete;

  Start start() const { return start_; }
  // The records of the earlier run(s), in the order they were appended (empty unless kResumed).
  const std::vector<Json>& records() const { return records_; }
  // The same, moved out (records() is empty afterwards): a long run's records need not stay in
  // memory once the caller has taken what it keeps of them.
  std::vector<Json> TakeRecords() { return std::move(records_); }
  // Lines dropped on loading: the torn or invalid line and every line after it.
  int dropped_lines() const { return dropped_; }
  // One line for stderr saying what Open did when it is worth saying (a journal replaced, lines
  // dropped); empty otherwise.
  const std::string& note() const { return note_; }
  // 16 hex digits: FNV-1a 64 of `run`'s compact dump.
  const std::string& fingerprint() const { return fingerprint_; }
  const std::filesystem::path& path() const { return path_; }

  // Appends one record as a single line with one write(2). Safe to call from several threads at
  // once (serialised by a mutex). Throws IoError naming the journal when the write fails; a line
  // written in part is cut off again, and every later Append throws the same error.
  void Append(const Json& record);

  // A double as JSON: a number when finite (nlohmann's dump round-trips doubles exactly), else
  // the string "nan", "inf" or "-inf" (JSON has no non-finite numbers; dump would write null).
  static Json Number(double value);
  // The inverse of Number; throws nlohmann::json::exception (type_error) for anything else.
  static double ToDouble(const Json& json);

 private:
  std::filesystem::path path_;
  Start start_ = Start::kNew;
  std::vector<Json> records_;
  int dropped_ = 0;
  std::string note_;
  std::string fingerprint_;
  int fd_ = -1;
  std::mutex mutex_;
  std::string write_error_;  // Set by the first failed Append.
};

// A metric value as a journal field, {"value": Number} plus "undefined": reason when it has one,
// and back (exactly; throws nlohmann::json::exception for a malformed field).
nlohmann::ordered_json MetricValueToJournal(const MetricValue& value);
MetricValue MetricValueFromJournal(const nlohmann::ordered_json& json);

}  // namespace stereoloop::experiments
