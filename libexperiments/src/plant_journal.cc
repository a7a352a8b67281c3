#include "stereoloop/experiments/plant_journal.h"

namespace stereoloop::experiments {

using Json = EvaluationJournal::Json;

Json PlantJournal::ToRecord(int frame, const std::vector<double>& snapped,
                            const PlantMeasurement& measurement, double seconds) {
  Json x = Json::array();
  for (double v : snapped) x.push_back(EvaluationJournal::Number(v));
  Json metrics = Json::object();
  for (const auto& [name, value] : measurement.metrics) metrics[name] = MetricValueToJournal(value);
  const Objective::Cost& c = measurement.cost;
  Json record = {{"frame", frame},
                 {"x", x},
                 {"metrics", metrics},
                 {"cost",
                  {{"value", EvaluationJournal::Number(c.value)},
                   {"degenerate", c.degenerate},
                   {"feasible", c.feasible},
                   {"note", c.note}}},
                 {"seconds", seconds}};
  // Only for a point without a measurement, so that the records of measured points stay as
  // they were before the field existed.
  if (!measurement.failure.empty()) record["failure"] = measurement.failure;
  return record;
}

void PlantJournal::FromRecord(const Json& record, int* frame, std::vector<double>* snapped,
                              PlantMeasurement* measurement, double* seconds) {
  *frame = record.at("frame").get<int>();
  snapped->clear();
  for (const auto& v : record.at("x")) snapped->push_back(EvaluationJournal::ToDouble(v));
  measurement->metrics.clear();
  for (const auto& [name, value] : record.at("metrics").items()) {
    measurement->metrics[name] = MetricValueFromJournal(value);
  }
  const Json& c = record.at("cost");
  measurement->cost.value = EvaluationJournal::ToDouble(c.at("value"));
  measurement->cost.degenerate = c.at("degenerate").get<bool>();
  measurement->cost.feasible = c.at("feasible").get<bool>();
  measurement->cost.note = c.at("note").get<std::string>();
  measurement->failure = record.value("failure", std::string());
  *seconds = record.at("seconds").get<double>();
}

PlantJournal::PlantJournal(std::filesystem::path path, const std::string& command, const Json& run)
    : journal_(std::move(path), command, run, [](const Json& record) {
        int frame = 0;
        std::vector<double> x;
        PlantMeasurement m;
        double seconds = 0.0;
        FromRecord(record, &frame, &x, &m, &seconds);
        return !x.empty();
      }) {
  for (const Json& record : journal_.records()) {
    int frame = 0;
    std::vector<double> x;
    PlantMeasurement m;
    double seconds = 0.0;
    FromRecord(record, &frame, &x, &m, &seconds);
    recorded_.emplace(std::make_pair(frame, std::move(x)), std::make_pair(std::move(m), seconds));
  }
}

bool PlantJournal::Find(int frame, const std::vector<double>& snapped,
                        PlantMeasurement* measurement, double* seconds) {
  const auto it = recorded_.find({frame, snapped});
  if (it == recorded_.end()) return false;
  *measurement = it->second.first;
  *seconds = it->second.second;
  ++replayed_;
  return true;
}

void PlantJournal::Record(int frame, const std::vector<double>& snapped,
                          const PlantMeasurement& measurement, double seconds) {
  journal_.Append(ToRecord(frame, snapped, measurement, seconds));
  ++measured_;
}

}  // namespace stereoloop::experiments
