// The checkpoint journal of a closed-loop run (tune): a MeasurementStore over an
// EvaluationJournal. It serves the measurements an earlier, killed run of the same settings
// recorded and appends every new one, so that the resumed run replays the controller's path
// (controllers are deterministic given their seed) without measuring those points again.
#pragma once

#include <atomic>
#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "stereoloop/experiments/evaluation_journal.h"
#include "stereoloop/plant.h"

namespace stereoloop::experiments {

class PlantJournal : public MeasurementStore {
 public:
  // Opens the journal at `path` (see EvaluationJournal for `command` and `run`) and indexes its
  // records by frame and snapped point.
  PlantJournal(std::filesystem::path path, const std::string& command,
               const EvaluationJournal::Json& run);

  bool Find(int frame, const std::vector<double>& snapped, PlantMeasurement* measurement,
            double* seconds) override;
  void Record(int frame, const std::vector<double>& snapped, const PlantMeasurement& measurement,
              double seconds) override;

  const EvaluationJournal& journal() const { return journal_; }
  int recorded() const { return static_cast<int>(recorded_.size()); }  // Loaded at the start.
  int replayed() const { return replayed_; }  // Served from the journal so far.
  int measured() const { return measured_; }  // Measured and appended so far.

  // One measurement as a journal record and back (exactly; the inverse throws
  // nlohmann::json::exception for a malformed record).
  static EvaluationJournal::Json ToRecord(int frame, const std::vector<double>& snapped,
                                          const PlantMeasurement& measurement, double seconds);
  static void FromRecord(const EvaluationJournal::Json& record, int* frame,
                         std::vector<double>* snapped, PlantMeasurement* measurement,
                         double* seconds);

 private:
  EvaluationJournal journal_;
  // Read-only after construction, so Find needs no lock.
  std::map<std::pair<int, std::vector<double>>, std::pair<PlantMeasurement, double>> recorded_;
  std::atomic<int> replayed_{0};
  std::atomic<int> measured_{0};
};

}  // namespace stereoloop::experiments
