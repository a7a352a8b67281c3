#include "sweep_files.h"

#include <cstdio>
#include <fstream>

#include "stereoloop/error.h"
#include "stereoloop/experiments/csv.h"
#include "stereoloop/experiments/json_output.h"
#include "stereoloop/experiments/plot.h"
#include "stereoloop/io.h"

namespace fs = std::filesystem;

namespace stereoloop::experiments {

namespace {

// ---- sweep.csv ------------------------------------------------------------------------------

// Writes `path`, streamed row by row into the temporary file (the table is never held as one
// string); returns the number of failed points.
long WriteCsv(const fs::path& path, const Sweep& sweep, const SweepResults& results) {
  std::vector<std::string> header;
  for (const auto& axis : sweep.grid.actuators()) header.push_back(axis.name);
  for (const auto& m : sweep.metrics) header.push_back(m.name);
  header.push_back("status");
  long failed = 0;
  WriteAtomically(path, [&](const fs::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw IoError("cannot write '" + path.string() + "': cannot open a file there");
    out << CsvRow(header);
    std::vector<std::string> row;
    for (long i = 0; i < sweep.points; ++i) {
      row.clear();
      for (double v : sweep.grid.Point(i)) row.push_back(FormatNumber(v));
      for (std::size_t k = 0; k < sweep.metrics.size(); ++k) {
        // Undefined and non-finite values are empty cells; "status" says why.
        row.push_back(results.has_value(i, k) ? FormatNumber(results.value(i, k)) : "");
      }
      row.push_back(results.status(i));
      if (results.failed(i)) ++failed;
      out << CsvRow(row);
    }
    out.flush();
    if (!out) throw IoError("cannot write '" + path.string() + "' (disk full?)");
  });
  return failed;
}

// ---- the best point per metric --------------------------------------------------------------

bool Better(Direction direction, double a, double b) {
  return direction == Direction::kMaximize ? a > b : a < b;
}

SweepBest FindBest(const Sweep& sweep, const SweepResults& results, std::size_t k) {
  const SelectedMetric& metric = sweep.metrics[k];
  SweepBest best;
  best.metric = metric.name;
  best.unit = metric.info.unit;
  best.direction = metric.info.direction;
  long best_index = -1;
  for (long i = 0; i < sweep.points; ++i) {
    if (!results.has_value(i, k)) continue;
    if (best_index < 0 ||
        Better(metric.info.direction, results.value(i, k), results.value(best_index, k))) {
      best_index = i;
    }
  }
  if (best_index < 0) return best;
  best.found = true;
  best.value = results.value(best_index, k);
  best.row = best_index + 1;
  best.point = sweep.grid.Point(best_index);
  for (std::size_t a = 0; a < best.point.size(); ++a) {
    const Parameter& p = sweep.spec().Get(sweep.grid.actuator(static_cast<int>(a)).name);
    best.parameters +=
        (best.parameters.empty() ? "" : " ") + p.name + "=" + p.Format(best.point[a]);
  }
  return best;
}

// ---- sweep.json -----------------------------------------------------------------------------

Json ActuatorsJson(const Sweep& sweep) {
  Json actuators = Json::array();
  for (int i = 0; i < sweep.grid.dimension(); ++i) {
    const Actuator& axis = sweep.grid.actuator(i);
    const Parameter& p = sweep.spec().Get(axis.name);
    Json values = Json::array();
    for (double v : sweep.grid.AxisValues(i)) values.push_back(ParameterValueJson(p, v));
    actuators.push_back({{"name", axis.name},
                         {"lo", ParameterValueJson(p, axis.lo)},
                         {"hi", ParameterValueJson(p, axis.hi)},
                         {"step", sweep.grid.GridStep(i)},
                         {"values", values}});
  }
  return actuators;
}

Json BestJson(const Sweep& sweep, const std::vector<SweepBest>& bests) {
  Json json = Json::object();
  for (const SweepBest& best : bests) {
    if (!best.found) {
      json[best.metric] = nullptr;
      continue;
    }
    Json at = Json::object();
    for (std::size_t a = 0; a < best.point.size(); ++a) {
      const Parameter& p = sweep.spec().Get(sweep.grid.actuator(static_cast<int>(a)).name);
      at[p.name] = ParameterValueJson(p, best.point[a]);
    }
    json[best.metric] = {{"value", best.value},
                         {"direction", DirectionName(best.direction)},
                         {"row", best.row},
                         {"parameters", at}};
  }
  return json;
}

Json SummaryJson(const Sweep& sweep, const SweepSummary& summary) {
  Json metric_info = Json::array();
  for (const auto& m : sweep.metrics) {
    metric_info.push_back(
        {{"name", m.name}, {"unit", m.info.unit}, {"direction", DirectionName(m.info.direction)}});
  }
  const StereoPair& pair = sweep.pair();
  return {
      {"scene", pair.name},
      {"image_size", {pair.size().width, pair.size().height}},
      {"roi", RoiJson(sweep.setup.scene.roi)},
      {"horopter", HoropterJson(sweep.setup.scene)},
      {"matcher", sweep.setup.configured.name},
      {"fixed_parameters", ParametersJson(sweep.spec(), sweep.fixed)},
      {"actuators", ActuatorsJson(sweep)},
      {"metrics", metric_info},
      {"points", sweep.points},
      {"failed_points", summary.failed},
      {"threads", sweep.threads},
      {"seconds", summary.seconds},
      {"best", BestJson(sweep, summary.best)},
  };
}

// ---- sweep.png ------------------------------------------------------------------------------

// Draws sweep.png from sweep.csv; the reason when it could not, empty when it did.
std::string Plot(const Sweep& sweep) {
  SweepPlotRequest plot;
  plot.csv = sweep.out_dir / "sweep.csv";
  plot.png = sweep.out_dir / "sweep.png";
  plot.actuator_count = sweep.grid.dimension();
  for (const auto& m : sweep.metrics) {
    plot.metrics.push_back({m.name, m.info.unit, m.info.direction});
  }
  plot.title = sweep.pair().name + ", " + sweep.setup.configured.name;
  return PlotSweep(plot);
}

}  // namespace

void WriteSweepFiles(const Sweep& sweep, const SweepResults& results, bool plot,
                     SweepSummary* summary) {
  summary->failed = WriteCsv(sweep.out_dir / "sweep.csv", sweep, results);
  for (std::size_t k = 0; k < sweep.metrics.size(); ++k) {
    summary->best.push_back(FindBest(sweep, results, k));
  }
  WriteTextAtomically(sweep.out_dir / "sweep.json", DumpJson(SummaryJson(sweep, *summary)));
  summary->written = {"sweep.csv", "sweep.json"};
  if (!plot) return;
  const std::string why = Plot(sweep);
  if (why.empty()) {
    summary->written.push_back("sweep.png");
  } else {
    summary->warnings.push_back("no sweep.png: " + why + "; sweep.csv holds the results");
  }
}

}  // namespace stereoloop::experiments
