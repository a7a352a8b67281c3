#include "stereoloop/experiments/confidence_train.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <numeric>
#include <ostream>
#include <random>

#include <nlohmann/json.hpp>
#include <opencv2/ml.hpp>

#include "stereoloop/actuator_space.h"
#include "stereoloop/error.h"
#include "stereoloop/experiments/progress.h"
#include "stereoloop/io.h"
#include "stereoloop/matcher.h"
#include "stereoloop/observation.h"
#include "stereoloop/registry.h"
#include "stereoloop/scene.h"
#include "stereoloop/text.h"

namespace fs = std::filesystem;

namespace stereoloop::experiments {

namespace {

// A pixel is good when its disparity is within this of the ground truth [px] (gt-bad-2's rule).
constexpr float kGoodPx = 2.0f;

// Labelled, quantised pixels of a split.
struct Samples {
  std::vector<int> bins;  // features x pixels, row-major by pixel.
  std::vector<unsigned char> good;
  std::vector<int> scene;  // Index of the pixel's scene in its split.
  long size() const { return static_cast<long>(good.size()); }
};

// The parameter sets of one scene: the matcher's defaults, then random points of the box (each
// axis uniform over its lattice values), all over the scene's and the fixed parameters.
std::vector<ParameterSet> DrawParameterSets(const ConfidenceTrainOptions& o, const Matcher& matcher,
                                            const ConfidenceScene& scene, cv::Size size,
                                            std::mt19937_64* rng) {
  const ParameterSpec& spec = matcher.Spec();
  std::vector<Actuator> axes;
  for (const auto& text : o.box) axes.push_back(Actuator::Parse(text, spec));
  const ActuatorSpace space(spec, axes);
  ParameterSet base = o.fixed;
  for (const auto& [k, v] : scene.parameters) base[k] = v;
  std::vector<ParameterSet> sets = {base};
  for (int attempt = 0; static_cast<int>(sets.size()) < o.parameter_sets && attempt < 100 * o.parameter_sets;
       ++attempt) {
    ParameterSet p = base;
    for (int i = 0; i < space.dimension(); ++i) {
      const std::vector<double> values = space.AxisValues(i);
      std::uniform_int_distribution<std::size_t> pick(0, values.size() - 1);
      p[space.actuator(i).name] = values[pick(*rng)];
    }
    std::string why;
    if (spec.Validate(spec.Complete(p), size, &why)) sets.push_back(std::move(p));
  }
  return sets;
}

// Runs the matcher with each parameter set on the scene and samples labelled pixels.
void CollectScene(const ConfidenceTrainOptions& o, const ConfidenceScene& scene, int scene_index,
                  int pixels_per_map, Samples* samples, Progress* progress) {
  const StereoPair pair = LoadScene(scene.spec);
  if (!pair.ground_truth) {
    throw InvalidArgument("confidence training: scene '" + scene.name + "' (" + scene.spec +
                          ") has no ground truth");
  }
  const std::unique_ptr<Matcher> matcher = MatcherRegistry::Instance().Create(o.matcher);
  if (o.inputs == FeatureInputs::kDisparityAndCosts && !matcher->SetCostRightView(true)) {
    throw InvalidArgument("confidence training: the cost features need a matcher that keeps its "
                          "costs (fast-bm); '" + o.matcher + "' does not");
  }
  std::mt19937_64 rng(static_cast<std::uint64_t>(o.seed) * 1000003u +
                      static_cast<std::uint64_t>(scene_index) * 7919u + 17u);
  const auto sets = DrawParameterSets(o, *matcher, scene, pair.size(), &rng);
  const int features = static_cast<int>(ConfidenceFeatureNames(o.inputs).size());
  for (const ParameterSet& params : sets) {
    const Observation observation(pair, matcher->Compute(pair, params), std::nullopt,
                                  MatchSource{matcher.get(), params});
    const ConfidenceFeatures f(observation, o.inputs);
    const cv::Mat& valid = observation.ValidMask();
    const cv::Mat& gt_mask = observation.GroundTruthMask();
    const cv::Mat& gt = pair.ground_truth->disparity;
    const cv::Mat& d = observation.disparity().value;
    std::vector<cv::Point> pixels;
    for (int y = 0; y < valid.rows; ++y) {
      const uchar* v = valid.ptr<uchar>(y);
      const uchar* g = gt_mask.ptr<uchar>(y);
      for (int x = 0; x < valid.cols; ++x) {
        if (v[x] && g[x]) pixels.emplace_back(x, y);
      }
    }
    const std::size_t k = std::min<std::size_t>(pixels.size(), static_cast<std::size_t>(pixels_per_map));
    // The sampled pixels (a partial Fisher-Yates shuffle), by row, with their slots.
    std::vector<std::vector<std::pair<int, std::size_t>>> by_row(static_cast<std::size_t>(valid.rows));
    const std::size_t first = samples->good.size();
    for (std::size_t i = 0; i < k; ++i) {
      std::uniform_int_distribution<std::size_t> pick(i, pixels.size() - 1);
      std::swap(pixels[i], pixels[pick(rng)]);
      const cv::Point p = pixels[i];
      by_row[static_cast<std::size_t>(p.y)].emplace_back(p.x, first + i);
      samples->good.push_back(std::abs(d.at<float>(p) - gt.at<float>(p)) <= kGoodPx ? 1 : 0);
      samples->scene.push_back(scene_index);
    }
    samples->bins.resize(samples->good.size() * static_cast<std::size_t>(features));
    const std::vector<FeatureDefinition>& definitions = f.definitions();
    f.ForEachRow([&](const FeatureRow& row) {
      for (const auto& [x, slot] : by_row[static_cast<std::size_t>(row.y)]) {
        int* out = samples->bins.data() + slot * static_cast<std::size_t>(features);
        for (int j = 0; j < features; ++j) {
          out[j] = FeatureBin(definitions[static_cast<std::size_t>(j)],
                              row.values[static_cast<std::size_t>(j)][x]);
        }
      }
    });
    if (progress) progress->Advance();
  }
}

Samples Collect(const ConfidenceTrainOptions& o, const std::vector<ConfidenceScene>& scenes,
                Progress* progress) {
  Samples s;
  for (std::size_t i = 0; i < scenes.size(); ++i) {
    CollectScene(o, scenes[i], static_cast<int>(i), o.pixels_per_map, &s, progress);
  }
  return s;
}

// a's samples, then b's with their scene indices shifted by `offset`.
Samples Concatenate(const Samples& a, const Samples& b, int offset) {
  Samples out = a;
  out.bins.insert(out.bins.end(), b.bins.begin(), b.bins.end());
  out.good.insert(out.good.end(), b.good.begin(), b.good.end());
  for (int scene : b.scene) out.scene.push_back(scene + offset);
  return out;
}

// The samples whose scene index passes `keep`, in order.
template <class Keep>
Samples Select(const Samples& s, Keep keep) {
  Samples out;
  const std::size_t features = s.good.empty() ? 0 : s.bins.size() / s.good.size();
  for (std::size_t i = 0; i < s.good.size(); ++i) {
    if (!keep(s.scene[i])) continue;
    out.bins.insert(out.bins.end(), s.bins.begin() + static_cast<long>(i * features),
                    s.bins.begin() + static_cast<long>((i + 1) * features));
    out.good.push_back(s.good[i]);
    out.scene.push_back(s.scene[i]);
  }
  return out;
}

cv::Mat SampleMatrix(const Samples& s, int features) {
  cv::Mat m(static_cast<int>(s.size()), features, CV_32F);
  for (long i = 0; i < s.size(); ++i) {
    for (int j = 0; j < features; ++j) {
      m.at<float>(static_cast<int>(i), j) = static_cast<float>(s.bins[static_cast<std::size_t>(i * features + j)]);
    }
  }
  return m;
}

// Compiles boosted stumps into one table per feature. Every feature is ordered (TrainData's
// var_type), and OpenCV's prediction sends a sample left when value <= c for an ordered split
// (DTreesImpl::predictTrees); the raw output is the sum of the leaves reached. TrainConfidence
// checks the tables against Boost's own raw output.
void CompileStumps(const cv::ml::Boost& boost, int features, std::vector<float>* tables,
                   float* bias) {
  tables->assign(static_cast<std::size_t>(features * kFeatureBins), 0.0f);
  *bias = 0.0f;
  const auto& nodes = boost.getNodes();
  const auto& splits = boost.getSplits();
  for (int root : boost.getRoots()) {
    const cv::ml::DTrees::Node& node = nodes[static_cast<std::size_t>(root)];
    if (node.split < 0) {
      *bias += static_cast<float>(node.value);
      continue;
    }
    // The node's primary split (surrogates, in split.next, only serve missing values).
    const cv::ml::DTrees::Split& split = splits[static_cast<std::size_t>(node.split)];
    const cv::ml::DTrees::Node& left = nodes[static_cast<std::size_t>(node.left)];
    const cv::ml::DTrees::Node& right = nodes[static_cast<std::size_t>(node.right)];
    const int j = split.varIdx;
    if (j < 0 || j >= features || left.split >= 0 || right.split >= 0) {
      throw Error("confidence training: Boost returned a tree that is not a stump on a feature");
    }
    for (int b = 0; b < kFeatureBins; ++b) {
      const bool goes_left = static_cast<float>(b) <= split.c;
      (*tables)[static_cast<std::size_t>(j * kFeatureBins + b)] +=
          static_cast<float>(goes_left ? left.value : right.value);
    }
  }
}

// The cost model's last feature, block-size, is the same for every pixel of a map (per_map): its
// stumps alone fit each window size's handful of maps (24 per scene, spread over 16 sizes) and
// left steps that went up and down from one size to the next (at blockSize 17 and 27 a point of
// predicted-err-2 above their neighbours on teddy), which a loop moving blockSize would chase.
// Its table becomes one slope (FitTableToLine).
void SmoothWindowTable(const Samples& set, int features, std::vector<float>* tables) {
  const int j = features - 1;
  std::vector<long> counts(kFeatureBins, 0);
  for (long i = 0; i < set.size(); ++i) {
    ++counts[static_cast<std::size_t>(set.bins[static_cast<std::size_t>(i * features + j)])];
  }
  FitTableToLine(counts, tables->data() + static_cast<std::size_t>(j) * kFeatureBins);
}

std::vector<float> Scores(const ConfidenceModel& model, const Samples& s) {
  std::vector<float> out(static_cast<std::size_t>(s.size()));
  const int f = model.feature_count();
  for (long i = 0; i < s.size(); ++i) out[static_cast<std::size_t>(i)] = model.Score(s.bins.data() + i * f);
  return out;
}

std::vector<float> Probabilities(const ConfidenceModel& model, const Samples& s) {
  std::vector<float> p = Scores(model, s);
  for (float& v : p) v = model.Calibrate(v);
  return p;
}

nlohmann::json ScoreJson(const ConfidenceScore& s) {
  return {{"pixels", s.pixels},         {"error_rate", s.error_rate},
          {"auc", s.auc},               {"optimal_auc", s.optimal_auc},
          {"ece", s.ece},               {"bin_predicted", s.bin_predicted},
          {"bin_observed", s.bin_observed}, {"bin_count", s.bin_count}};
}

std::vector<std::string> Names(const std::vector<ConfidenceScene>& scenes) {
  std::vector<std::string> out;
  for (const auto& s : scenes) out.push_back(s.name);
  return out;
}

}  // namespace

bool ConfidenceTrainOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (family.empty()) return fail("a confidence model needs a family (e.g. \"bm\")");
  if (matcher.empty()) return fail("a confidence model needs the matcher that makes its maps");
  if (fit.empty()) return fail("no fit scenes");
  if (calibration.empty()) return fail("no calibration scenes (held back from the fit)");
  if (parameter_sets < 1) return fail("parameter_sets must be >= 1");
  if (pixels_per_map < 1) return fail("pixels_per_map must be >= 1");
  if (weak_count < 1) return fail("weak_count must be >= 1");
  if (out.empty()) return fail("no output model file");
  return true;
}

void FitTableToLine(const std::vector<long>& counts, float* table) {
  double n = 0, sb = 0, st = 0, sbb = 0, sbt = 0;
  for (int b = 0; b < kFeatureBins && b < static_cast<int>(counts.size()); ++b) {
    const double w = static_cast<double>(counts[static_cast<std::size_t>(b)]);
    n += w;
    sb += w * b;
    st += w * table[b];
    sbb += w * b * b;
    sbt += w * b * table[b];
  }
  if (n <= 0) return;
  const double mean_b = sb / n, mean_t = st / n;
  const double var = sbb / n - mean_b * mean_b;
  const double slope = var > 1e-12 ? (sbt / n - mean_b * mean_t) / var : 0.0;
  for (int b = 0; b < kFeatureBins; ++b) {
    table[b] = static_cast<float>(mean_t + slope * (b - mean_b));
  }
}

void FitIsotonic(std::vector<std::pair<float, float>> score_label, std::vector<float>* scores,
                 std::vector<float>* probabilities) {
  std::sort(score_label.begin(), score_label.end());
  struct Block {
    float lo;
    double sum, count;
  };
  std::vector<Block> blocks;
  for (std::size_t i = 0; i < score_label.size();) {
    // Equal scores form one block (a step function cannot split them).
    std::size_t j = i;
    double sum = 0.0;
    while (j < score_label.size() && score_label[j].first == score_label[i].first) sum += score_label[j++].second;
    blocks.push_back({score_label[i].first, sum, static_cast<double>(j - i)});
    i = j;
    while (blocks.size() > 1) {
      Block& b = blocks.back();
      Block& a = blocks[blocks.size() - 2];
      if (a.sum / a.count <= b.sum / b.count) break;
      a.sum += b.sum;
      a.count += b.count;
      blocks.pop_back();
    }
  }
  scores->clear();
  probabilities->clear();
  for (const auto& b : blocks) {
    scores->push_back(b.lo);
    probabilities->push_back(static_cast<float>(b.sum / b.count));
  }
  if (scores->empty()) {
    scores->push_back(0.0f);
    probabilities->push_back(0.5f);
  }
}

ConfidenceScore ScoreConfidence(const std::vector<float>& probability,
                                const std::vector<unsigned char>& good) {
  ConfidenceScore s;
  const std::size_t n = probability.size();
  s.pixels = static_cast<long>(n);
  if (n == 0) return s;
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  // Most confident first; ties in index order so the curve is deterministic.
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return probability[a] > probability[b]; });
  const double bad_total = static_cast<double>(std::count(good.begin(), good.end(), 0));
  s.error_rate = bad_total / static_cast<double>(n);
  // AUC = mean over q = 1/n .. 1 of the error rate among the q most confident pixels.
  double bad = 0.0, area = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    if (!good[order[k]]) bad += 1.0;
    area += bad / static_cast<double>(k + 1);
  }
  s.auc = area / static_cast<double>(n);
  const double e = s.error_rate;
  s.optimal_auc = e >= 1.0 ? 1.0 : e + (1.0 - e) * std::log(1.0 - e);
  constexpr int kBins = 10;
  std::vector<double> sum_p(kBins, 0.0), sum_good(kBins, 0.0);
  s.bin_count.assign(kBins, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const int b = std::clamp(static_cast<int>(probability[i] * kBins), 0, kBins - 1);
    sum_p[b] += probability[i];
    sum_good[b] += good[i];
    ++s.bin_count[b];
  }
  s.bin_predicted.assign(kBins, 0.0);
  s.bin_observed.assign(kBins, 0.0);
  for (int b = 0; b < kBins; ++b) {
    if (s.bin_count[b] == 0) continue;
    s.bin_predicted[b] = sum_p[b] / s.bin_count[b];
    s.bin_observed[b] = sum_good[b] / s.bin_count[b];
    s.ece += static_cast<double>(s.bin_count[b]) / static_cast<double>(n) *
             std::abs(s.bin_predicted[b] - s.bin_observed[b]);
  }
  return s;
}

ConfidenceTrainSummary TrainConfidence(const ConfidenceTrainOptions& o, std::ostream* log) {
  std::string error;
  if (!o.IsValid(&error)) throw InvalidArgument("confidence training: " + error);
  // The output folders first, so that a bad path fails now, not after the training.
  for (const fs::path& file : {o.out, o.report}) {
    if (file.empty() || !file.has_parent_path()) continue;
    std::error_code ec;
    fs::create_directories(file.parent_path(), ec);
    if (ec || !fs::is_directory(file.parent_path())) {
      throw IoError("confidence training: cannot create the folder '" +
                    file.parent_path().string() + "' for '" + file.filename().string() +
                    "'" + (ec ? " (" + ec.message() + ")" : std::string()));
    }
  }
  const auto start = std::chrono::steady_clock::now();
  const int features = static_cast<int>(ConfidenceFeatureNames(o.inputs).size());
  const long maps = static_cast<long>(o.fit.size() + o.calibration.size() + o.test.size()) *
                    o.parameter_sets;
  Progress progress("confidence maps", maps, "maps");
  const Samples fit = Collect(o, o.fit, &progress);
  const Samples calibration = Collect(o, o.calibration, &progress);
  const Samples test = Collect(o, o.test, &progress);
  progress.Finish();
  if (log) {
    *log << "samples: " << fit.size() << " fit, " << calibration.size() << " calibration, "
         << test.size() << " test pixels\n";
  }

  // The stumps of a set of samples, compiled to tables, checked against Boost's own output.
  double compiled_max_difference = 0.0;
  const auto fit_tables = [&](const Samples& set, std::vector<float>* tables, float* bias) {
    const cv::Mat samples = SampleMatrix(set, features);
    cv::Mat labels(static_cast<int>(set.size()), 1, CV_32S);
    for (long i = 0; i < set.size(); ++i) labels.at<int>(static_cast<int>(i)) = set.good[static_cast<std::size_t>(i)];
    cv::Mat var_type(features + 1, 1, CV_8U, cv::Scalar(cv::ml::VAR_ORDERED));
    var_type.at<uchar>(features) = cv::ml::VAR_CATEGORICAL;
    const auto data = cv::ml::TrainData::create(samples, cv::ml::ROW_SAMPLE, labels, cv::noArray(),
                                                cv::noArray(), cv::noArray(), var_type);
    auto boost = cv::ml::Boost::create();
    boost->setBoostType(cv::ml::Boost::GENTLE);
    boost->setWeakCount(o.weak_count);
    boost->setMaxDepth(1);
    boost->setWeightTrimRate(0.0);  // Every sample in every round: deterministic, no pruning.
    boost->setUseSurrogates(false);
    boost->setCVFolds(0);
    boost->setMinSampleCount(2);
    if (!boost->train(data)) throw Error("confidence training: OpenCV's Boost did not train");
    CompileStumps(*boost, features, tables, bias);
    const ConfidenceModel uncalibrated(o.family, o.inputs, *tables, *bias, {0.0f}, {0.5f}, {});
    const std::vector<float> mine = Scores(uncalibrated, set);
    for (long i = 0; i < set.size(); i += std::max<long>(1, set.size() / 2000)) {
      // RAW_OUTPUT alone gives Boost's 0/1 decision; with PREDICT_SUM, the sum itself.
      const float theirs =
          boost->predict(samples.row(static_cast<int>(i)), cv::noArray(),
                         cv::ml::StatModel::RAW_OUTPUT | cv::ml::DTrees::PREDICT_SUM);
      compiled_max_difference = std::max(
          compiled_max_difference, static_cast<double>(std::abs(theirs - mine[static_cast<std::size_t>(i)])));
    }
    if (compiled_max_difference > 1e-3) {
      throw Error("confidence training: the compiled stump tables differ from Boost's output by " +
                  std::to_string(compiled_max_difference));
    }
    if (ConfidenceFeatureDefinitions(o.inputs).back().per_map) {
      SmoothWindowTable(set, features, tables);
    }
  };
  const auto uncalibrated_model = [&](const std::vector<float>& tables, float bias) {
    return ConfidenceModel(o.family, o.inputs, tables, bias, {0.0f}, {0.5f}, {});
  };

  ConfidenceTrainSummary summary;
  std::vector<float> tables;
  float bias = 0.0f;
  std::vector<std::pair<float, float>> pairs;  // (score, good) the calibration is fitted on.
  if (o.calibration_method == ConfidenceTrainOptions::Calibration::kHeldOut) {
    fit_tables(fit, &tables, &bias);
    const std::vector<float> scores = Scores(uncalibrated_model(tables, bias), calibration);
    for (long i = 0; i < calibration.size(); ++i) {
      pairs.emplace_back(scores[static_cast<std::size_t>(i)],
                         static_cast<float>(calibration.good[static_cast<std::size_t>(i)]));
    }
  } else {
    // Leave one scene out over fit and calibration scenes; then the stumps on all of them.
    const Samples pool = Concatenate(fit, calibration, static_cast<int>(o.fit.size()));
    const int scenes = static_cast<int>(o.fit.size() + o.calibration.size());
    for (int k = 0; k < scenes; ++k) {
      const Samples in = Select(pool, [k](int scene) { return scene != k; });
      const Samples out = Select(pool, [k](int scene) { return scene == k; });
      std::vector<float> fold_tables;
      float fold_bias = 0.0f;
      fit_tables(in, &fold_tables, &fold_bias);
      const std::vector<float> scores = Scores(uncalibrated_model(fold_tables, fold_bias), out);
      for (long i = 0; i < out.size(); ++i) {
        pairs.emplace_back(scores[static_cast<std::size_t>(i)],
                           static_cast<float>(out.good[static_cast<std::size_t>(i)]));
      }
      if (log) *log << "  fold " << k + 1 << "/" << scenes << " done\n";
    }
    fit_tables(pool, &tables, &bias);
  }
  summary.compiled_max_difference = compiled_max_difference;
  std::vector<float> oof_scores;
  std::vector<unsigned char> oof_good;
  for (const auto& [score, good] : pairs) {
    oof_scores.push_back(score);
    oof_good.push_back(good > 0.5f ? 1 : 0);
  }
  std::vector<float> steps, probabilities;
  FitIsotonic(pairs, &steps, &probabilities);

  ConfidenceModel::Provenance provenance;
  provenance.command = o.command;
  provenance.fit_scenes = Names(o.fit);
  provenance.calibration_scenes = Names(o.calibration);
  if (o.calibration_method == ConfidenceTrainOptions::Calibration::kCrossFitted) {
    // The final stumps saw every training scene; the calibration saw each out of fold.
    for (const auto& name : Names(o.calibration)) provenance.fit_scenes.push_back(name);
    provenance.calibration_scenes = provenance.fit_scenes;
  }
  provenance.seed = o.seed;
  provenance.parameter_sets = o.parameter_sets;
  provenance.samples = o.calibration_method == ConfidenceTrainOptions::Calibration::kHeldOut
                           ? fit.size()
                           : fit.size() + calibration.size();
  provenance.version = STEREOLOOP_VERSION;
  summary.model = ConfidenceModel(o.family, o.inputs, tables, bias, steps, probabilities, provenance);
  summary.fit_samples = fit.size();
  summary.calibration_samples = calibration.size();
  summary.fit = ScoreConfidence(Probabilities(summary.model, fit), fit.good);
  {
    // The calibration split: the held-out scores the calibration was fitted on (out of fold
    // when cross-fitted), through it.
    std::vector<float> p = oof_scores;
    for (float& v : p) v = summary.model.Calibrate(v);
    summary.calibration = ScoreConfidence(p, oof_good);
  }
  if (test.size() > 0) {
    const std::vector<float> p = Probabilities(summary.model, test);
    summary.test = ScoreConfidence(p, test.good);
    for (std::size_t s = 0; s < o.test.size(); ++s) {
      std::vector<float> ps;
      std::vector<unsigned char> gs;
      for (long i = 0; i < test.size(); ++i) {
        if (test.scene[static_cast<std::size_t>(i)] != static_cast<int>(s)) continue;
        ps.push_back(p[static_cast<std::size_t>(i)]);
        gs.push_back(test.good[static_cast<std::size_t>(i)]);
      }
      summary.test_scenes.emplace_back(o.test[s].name, ScoreConfidence(ps, gs));
    }
  }
  summary.model.Save(o.out);
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (log) {
    *log << "model: " << o.out.string() << " (" << o.weak_count << " stumps over " << features
         << " features; compiled tables differ from Boost by at most "
         << summary.compiled_max_difference << ")\n";
    auto line = [&](const char* name, const ConfidenceScore& s) {
      if (s.pixels == 0) return;
      *log << "  " << name << ": AUC " << s.auc << " (optimal " << s.optimal_auc << ", error rate "
           << s.error_rate << "), ECE " << s.ece << ", " << s.pixels << " pixels\n";
    };
    line("fit", summary.fit);
    line("calibration", summary.calibration);
    line("test", summary.test);
  }
  if (!o.report.empty()) {
    nlohmann::json r = {{"family", o.family},
                        {"matcher", o.matcher},
                        {"model", o.out.string()},
                        {"command", o.command},
                        {"seed", o.seed},
                        {"parameter_sets", o.parameter_sets},
                        {"pixels_per_map", o.pixels_per_map},
                        {"weak_count", o.weak_count},
                        {"calibration_method",
                         o.calibration_method == ConfidenceTrainOptions::Calibration::kHeldOut
                             ? "held-out"
                             : "cross-fitted"},
                        {"features", ConfidenceFeatureNames(o.inputs)},
                        {"fit_scenes", provenance.fit_scenes},
                        {"calibration_scenes", provenance.calibration_scenes},
                        {"test_scenes", Names(o.test)},
                        {"compiled_max_difference", summary.compiled_max_difference},
                        {"fit", ScoreJson(summary.fit)},
                        {"calibration", ScoreJson(summary.calibration)},
                        {"test", ScoreJson(summary.test)},
                        {"seconds", summary.seconds}};
    nlohmann::json per_scene = nlohmann::json::object();
    for (const auto& [name, s] : summary.test_scenes) per_scene[name] = ScoreJson(s);
    r["test_per_scene"] = per_scene;
    WriteTextAtomically(o.report, r.dump(1) + "\n");
  }
  return summary;
}

ConfidenceTrainOptions ReadConfidenceSpec(const fs::path& path, const fs::path& data_dir) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ReadTextFile(path, "confidence spec"));
  } catch (const nlohmann::json::exception& e) {
    throw InvalidArgument("confidence spec '" + path.string() + "': not JSON (" + e.what() + ")");
  }
  ConfidenceTrainOptions o;
  try {
    o.family = j.at("family").get<std::string>();
    o.matcher = j.at("matcher").get<std::string>();
    const std::string inputs = j.value("inputs", std::string("disparity"));
    if (inputs == "disparity") {
      o.inputs = FeatureInputs::kDisparity;
    } else if (inputs == "disparity+costs") {
      o.inputs = FeatureInputs::kDisparityAndCosts;
    } else {
      throw InvalidArgument("inputs must be \"disparity\" or \"disparity+costs\", not '" + inputs + "'");
    }
    o.box = j.value("box", std::vector<std::string>{});
    const nlohmann::json fixed = j.value("fixed", nlohmann::json::object());
    for (const auto& [k, v] : fixed.items()) o.fixed[k] = v.get<double>();
    o.parameter_sets = j.value("parameter_sets", o.parameter_sets);
    o.pixels_per_map = j.value("pixels_per_map", o.pixels_per_map);
    o.weak_count = j.value("weak_count", o.weak_count);
    const std::string calibration = j.value("calibration_method", std::string("held-out"));
    if (calibration == "held-out") {
      o.calibration_method = ConfidenceTrainOptions::Calibration::kHeldOut;
    } else if (calibration == "cross-fitted") {
      o.calibration_method = ConfidenceTrainOptions::Calibration::kCrossFitted;
    } else {
      throw InvalidArgument("calibration_method must be \"held-out\" or \"cross-fitted\", not '" +
                            calibration + "'");
    }
    o.seed = j.value("seed", o.seed);
    o.command = j.value("command", std::string());
    auto scenes = [&](const char* split) {
      std::vector<ConfidenceScene> out;
      const nlohmann::json list = j.at("scenes").value(split, nlohmann::json::array());
      for (const auto& s : list) {
        ConfidenceScene scene;
        scene.name = s.at("name").get<std::string>();
        const fs::path p = s.at("path").get<std::string>();
        scene.spec = (p.is_absolute() ? p : data_dir / p).string();
        const nlohmann::json parameters = s.value("parameters", nlohmann::json::object());
        for (const auto& [k, v] : parameters.items()) {
          scene.parameters[k] = v.get<double>();
        }
        out.push_back(std::move(scene));
      }
      return out;
    };
    o.fit = scenes("fit");
    o.calibration = scenes("calibration");
    o.test = scenes("test");
  } catch (const nlohmann::json::exception& e) {
    throw InvalidArgument("confidence spec '" + path.string() + "': " + e.what());
  }
  return o;
}

}  // namespace stereoloop::experiments
