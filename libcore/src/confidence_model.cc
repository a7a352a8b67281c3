#include "stereoloop/confidence_model.h"

#include <dlfcn.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <mutex>

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/core/utility.hpp>
#include <yaml-cpp/yaml.h>

#include "stereoloop/error.h"
#include "stereoloop/io.h"
#include "stereoloop/matcher.h"
#include "stereoloop/observation.h"

// The source tree's models/ (a compile definition of the build; empty when installed).
#ifndef STEREOLOOP_SOURCE_MODELS_DIR
#define STEREOLOOP_SOURCE_MODELS_DIR ""
#endif

namespace fs = std::filesystem;

namespace stereoloop {

namespace {

constexpr const char* kFormat = "stereoloop-confidence-model";
constexpr int kFormatVersion = 1;

const char* InputsName(FeatureInputs inputs) {
  return inputs == FeatureInputs::kDisparityAndCosts ? "disparity+costs" : "disparity";
}

[[noreturn]] void Refuse(const fs::path& path, const std::string& what) {
  throw IoError("confidence model '" + path.string() + "': " + what +
                "; retrain it with " + kConfidenceTrainCommand +
                " (or point STEREOLOOP_MODEL_DIR at a folder with current models)");
}

void WriteStrings(cv::FileStorage& fs, const char* key, const std::vector<std::string>& values) {
  fs << key << "[";
  for (const auto& v : values) fs << v;
  fs << "]";
}

}  // namespace

ConfidenceModel::ConfidenceModel(std::string family, FeatureInputs inputs,
                                 std::vector<float> tables, float bias,
                                 std::vector<float> calibration_scores,
                                 std::vector<float> calibration_probabilities,
                                 Provenance provenance)
    : family_(std::move(family)),
      inputs_(inputs),
      feature_count_(static_cast<int>(ConfidenceFeatureNames(inputs).size())),
      tables_(std::move(tables)),
      bias_(bias),
      scores_(std::move(calibration_scores)),
      probabilities_(std::move(calibration_probabilities)),
      provenance_(std::move(provenance)) {
  if (tables_.size() != static_cast<std::size_t>(feature_count() * kFeatureBins)) {
    throw InvalidArgument("a confidence model needs " +
                          std::to_string(feature_count() * kFeatureBins) + " table entries, got " +
                          std::to_string(tables_.size()));
  }
  // Finite and moderate (|v| < 1e6), so that the score range and its look-up are well defined.
  const auto moderate = [](float v) { return std::isfinite(v) && std::abs(v) < 1e6f; };
  if (!moderate(bias_) || !std::all_of(tables_.begin(), tables_.end(), moderate) ||
      !std::all_of(scores_.begin(), scores_.end(), moderate)) {
    throw InvalidArgument("a confidence model's tables, bias and calibration scores must be finite");
  }
  if (!std::all_of(probabilities_.begin(), probabilities_.end(),
                   [](float p) { return p >= 0.0f && p <= 1.0f; })) {
    throw InvalidArgument("a confidence model's calibrated probabilities must lie in [0, 1]");
  }
  if (scores_.empty() || scores_.size() != probabilities_.size() ||
      !std::is_sorted(scores_.begin(), scores_.end()) ||
      !std::is_sorted(probabilities_.begin(), probabilities_.end())) {
    throw InvalidArgument(
        "a confidence model's calibration needs ascending scores with as many ascending "
        "probabilities");
  }
  BuildLookUp();
}

void ConfidenceModel::BuildLookUp() {
  // The score's range: the bias plus every table's extremes.
  float lo = bias_, hi = bias_;
  for (int j = 0; j < feature_count(); ++j) {
    const auto first = tables_.begin() + j * kFeatureBins;
    lo += *std::min_element(first, first + kFeatureBins);
    hi += *std::max_element(first, first + kFeatureBins);
  }
  if (!(hi > lo)) hi = lo + 1.0f;
  lookup_lo_ = lo;
  lookup_scale_ = (kLookUpSize - 1) / (hi - lo);
  lookup_.resize(kLookUpSize);
  for (int k = 0; k < kLookUpSize; ++k) {
    const float s = lo + static_cast<float>(k) / lookup_scale_;
    // The block whose lower score bound is the last one <= s (the first block below it).
    const auto it = std::upper_bound(scores_.begin(), scores_.end(), s);
    const std::size_t i = it == scores_.begin() ? 0 : static_cast<std::size_t>(it - scores_.begin() - 1);
    lookup_[static_cast<std::size_t>(k)] = probabilities_[i];
  }
}

float ConfidenceModel::Score(const int* bins) const {
  float s = bias_;
  for (int j = 0; j < feature_count(); ++j) s += tables_[static_cast<std::size_t>(j * kFeatureBins + bins[j])];
  return s;
}

cv::Mat ConfidenceModel::Predict(const ConfidenceFeatures& features) const {
  if (features.inputs() != inputs_) {
    throw InvalidArgument(std::string("a confidence model for ") + InputsName(inputs_) +
                          " features was given " + InputsName(features.inputs()) + " features");
  }
  const cv::Mat& valid = features.valid();
  cv::Mat out(valid.size(), CV_32FC1);
  const std::vector<FeatureDefinition>& definitions = features.definitions();
  // A last feature with one value per map (the cost model's block-size) is looked up once per
  // row and added last, where Score adds it: the same bits, one look-up less per pixel.
  const bool per_map_last = feature_count_ > 0 && definitions.back().per_map;
  const int n = per_map_last ? feature_count_ - 1 : feature_count_;  // Looked up per pixel.
  const float* tables = tables_.data();
  features.ForEachRow([&](const FeatureRow& row) {
    const int w = row.width;
    const float last =
        per_map_last && w > 0
            ? tables[n * kFeatureBins +
                     FeatureBin(definitions.back(), row.values[static_cast<std::size_t>(n)][0])]
            : 0.0f;
    // Each feature's bins for the whole row, as offsets into `tables` (j * kFeatureBins + bin):
    // FeatureBin's arithmetic, by vectors.
    thread_local std::vector<int> offsets;
    offsets.resize(static_cast<std::size_t>(n) * static_cast<std::size_t>(w));
    for (int j = 0; j < n; ++j) {
      const FeatureDefinition& f = definitions[static_cast<std::size_t>(j)];
      const float* v = row.values[static_cast<std::size_t>(j)];
      int* o = offsets.data() + static_cast<std::size_t>(j) * static_cast<std::size_t>(w);
      const cv::v_float32x4 lo = cv::v_setall_f32(f.lo),
                            scale = cv::v_setall_f32(kFeatureBins / (f.hi - f.lo)),
                            zero = cv::v_setzero_f32(),
                            last = cv::v_setall_f32(kFeatureBins - 1.0f);
      const cv::v_int32x4 base = cv::v_setall_s32(j * kFeatureBins);
      int x = 0;
      for (; x + 4 <= w; x += 4) {
        // max(t, 0) first: on x86 (maxps returns its second operand for a NaN) a NaN, never
        // expected, lands in bin 0 as FeatureBin puts it, not at a negative offset.
        const cv::v_float32x4 t =
            cv::v_min(cv::v_max((cv::v_load(v + x) - lo) * scale, zero), last);
        cv::v_store(o + x, cv::v_trunc(t) + base);  // t >= 0: truncation is floor.
      }
      for (; x < w; ++x) o[x] = j * kFeatureBins + FeatureBin(f, v[x]);
    }
    float* p = out.ptr<float>(row.y);
    const std::size_t stride = static_cast<std::size_t>(w);
    const auto one = [&](int x) {
      if (!row.valid[x]) {
        p[x] = 0.0f;
        return;
      }
      float score = bias_;
      const int* o = offsets.data() + x;
      for (int j = 0; j < n; ++j) score += tables[o[static_cast<std::size_t>(j) * stride]];
      if (per_map_last) score += last;
      p[x] = Calibrate(score);
    };
    int x = 0;
    // Four valid pixels at a time: four independent sums, each in the features' order (the same
    // bits as Score), so the additions of different pixels overlap instead of waiting on one
    // another.
    for (; x + 4 <= w; x += 4) {
      if (!(row.valid[x] & row.valid[x + 1] & row.valid[x + 2] & row.valid[x + 3])) {
        for (int i = 0; i < 4; ++i) one(x + i);
        continue;
      }
      float s0 = bias_, s1 = bias_, s2 = bias_, s3 = bias_;
      const int* o = offsets.data() + x;
      for (int j = 0; j < n; ++j, o += stride) {
        s0 += tables[o[0]];
        s1 += tables[o[1]];
        s2 += tables[o[2]];
        s3 += tables[o[3]];
      }
      if (per_map_last) {
        s0 += last;
        s1 += last;
        s2 += last;
        s3 += last;
      }
      p[x] = Calibrate(s0);
      p[x + 1] = Calibrate(s1);
      p[x + 2] = Calibrate(s2);
      p[x + 3] = Calibrate(s3);
    }
    for (; x < w; ++x) one(x);
  });
  return out;
}

namespace {

// The checks and fields of Load on the parsed file.
ConfidenceModel ModelFromYaml(const fs::path& path, const YAML::Node& root) {
  const auto text_of = [](const YAML::Node& n) {
    return n && n.IsScalar() ? n.as<std::string>() : std::string();
  };
  const auto int_of = [](const YAML::Node& n) { return n && n.IsScalar() ? n.as<int>() : -1; };
  const auto strings = [](const YAML::Node& n) {
    std::vector<std::string> out;
    if (n && n.IsSequence()) {
      for (const auto& v : n) out.push_back(v.as<std::string>());
    }
    return out;
  };
  const auto floats = [](const YAML::Node& n) {
    std::vector<float> out;
    if (n && n.IsSequence()) {
      for (const auto& v : n) out.push_back(v.as<float>());
    }
    return out;
  };
  if (text_of(root["format"]) != kFormat) {
    Refuse(path, std::string("not a confidence model (no 'format: ") + kFormat + "')");
  }
  if (int_of(root["format_version"]) != kFormatVersion) {
    Refuse(path, "format version " + std::to_string(int_of(root["format_version"])) +
                     ", this stereoloop reads " + std::to_string(kFormatVersion));
  }
  const int feature_version = int_of(root["feature_version"]);
  if (feature_version != kConfidenceFeatureVersion) {
    Refuse(path, "trained on feature version " + std::to_string(feature_version) +
                     ", this stereoloop computes version " +
                     std::to_string(kConfidenceFeatureVersion));
  }
  const std::string inputs_name = text_of(root["inputs"]);
  FeatureInputs inputs;
  if (inputs_name == InputsName(FeatureInputs::kDisparity)) {
    inputs = FeatureInputs::kDisparity;
  } else if (inputs_name == InputsName(FeatureInputs::kDisparityAndCosts)) {
    inputs = FeatureInputs::kDisparityAndCosts;
  } else {
    Refuse(path, "unknown inputs '" + inputs_name + "'");
  }
  if (strings(root["features"]) != ConfidenceFeatureNames(inputs)) {
    Refuse(path, "its feature list differs from this stereoloop's");
  }
  if (int_of(root["bins"]) != kFeatureBins) {
    Refuse(path, "its features have " + std::to_string(int_of(root["bins"])) +
                     " bins, this stereoloop uses " + std::to_string(kFeatureBins));
  }
  ConfidenceModel::Provenance provenance;
  const YAML::Node training = root["training"];
  if (training && training.IsMap()) {
    provenance.command = text_of(training["command"]);
    provenance.fit_scenes = strings(training["fit_scenes"]);
    provenance.calibration_scenes = strings(training["calibration_scenes"]);
    provenance.seed = int_of(training["seed"]);
    provenance.parameter_sets = int_of(training["parameter_sets"]);
    provenance.samples = int_of(training["samples"]);
    provenance.version = text_of(training["version"]);
  }
  const YAML::Node calibration = root["calibration"];
  if (!root["bias"] || !root["bias"].IsScalar() || !calibration || !calibration.IsMap()) {
    Refuse(path, "truncated or damaged: no bias or calibration");
  }
  try {
    return ConfidenceModel(text_of(root["family"]), inputs, floats(root["tables"]),
                           root["bias"].as<float>(), floats(calibration["scores"]),
                           floats(calibration["probabilities"]), provenance);
  } catch (const InvalidArgument& e) {
    Refuse(path, std::string("truncated or damaged: ") + e.what());
  }
}

}  // namespace

ConfidenceModel ConfidenceModel::Load(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) Refuse(path, "no such file");
  std::string text;
  try {
    text = ReadTextFile(path, "confidence model");
  } catch (const IoError&) {
    Refuse(path, "cannot read it");
  }
  // Parsed with yaml-cpp, as every YAML file stereoloop reads (OpenCV's FileStorage parser can
  // hang on malformed input); Save writes FileStorage's "%YAML:1.0" directive, which yaml-cpp
  // does not know.
  if (text.rfind("%YAML:", 0) == 0) {
    const std::size_t eol = text.find('\n');
    text.erase(0, eol == std::string::npos ? text.size() : eol + 1);
  }
  try {
    const YAML::Node root = YAML::Load(text);
    if (!root.IsMap()) Refuse(path, "not a confidence model (not a YAML map)");
    return ModelFromYaml(path, root);
  } catch (const YAML::Exception& e) {
    Refuse(path, std::string("not a readable model file (") + e.what() + ")");
  }
}

void ConfidenceModel::Save(const fs::path& path) const {
  WriteAtomically(path, [&](const fs::path& tmp) {
    cv::FileStorage file(tmp.string(), cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
    if (!file.isOpened()) throw IoError("cannot write confidence model '" + path.string() + "'");
    file << "format" << kFormat << "format_version" << kFormatVersion;
    file << "feature_version" << kConfidenceFeatureVersion;
    file << "family" << family_ << "inputs" << InputsName(inputs_);
    WriteStrings(file, "features", ConfidenceFeatureNames(inputs_));
    file << "bins" << kFeatureBins;
    file << "training" << "{";
    file << "command" << provenance_.command;
    WriteStrings(file, "fit_scenes", provenance_.fit_scenes);
    WriteStrings(file, "calibration_scenes", provenance_.calibration_scenes);
    file << "seed" << static_cast<int>(provenance_.seed);
    file << "parameter_sets" << static_cast<int>(provenance_.parameter_sets);
    file << "samples" << static_cast<int>(provenance_.samples);
    file << "version" << provenance_.version;
    file << "}";
    file << "bias" << bias_;
    file << "tables" << tables_;
    file << "calibration" << "{" << "scores" << scores_ << "probabilities" << probabilities_
         << "}";
    file.release();
  });
}

std::string ConfidenceModelFileName(const std::string& family, FeatureInputs inputs) {
  return "confidence-" + family +
         (inputs == FeatureInputs::kDisparityAndCosts ? "-costs" : "") + ".yml";
}

fs::path ConfidenceModelFolder() {
  if (const char* env = std::getenv("STEREOLOOP_MODEL_DIR"); env != nullptr && *env != '\0') {
    return env;
  }
  std::error_code ec;
  const fs::path source = STEREOLOOP_SOURCE_MODELS_DIR;
  if (!source.empty() && fs::is_directory(source, ec)) return source;
  Dl_info info;
  if (dladdr(reinterpret_cast<void*>(&ConfidenceModelFolder), &info) != 0 &&
      info.dli_fname != nullptr) {
    fs::path library = fs::weakly_canonical(fs::path(info.dli_fname), ec);
    if (ec) library = fs::path(info.dli_fname);
    return library.parent_path().parent_path() / "share" / "stereoloop" / "models";
  }
  return {};
}

std::shared_ptr<const ConfidenceModel> FindConfidenceModel(const std::string& family,
                                                           FeatureInputs inputs) {
  static std::mutex mutex;
  static std::map<fs::path, std::shared_ptr<const ConfidenceModel>> cache;
  if (family.empty()) throw NotFound("the matcher has no confidence model family");
  const fs::path path = ConfidenceModelFolder() / ConfidenceModelFileName(family, inputs);
  std::lock_guard<std::mutex> lock(mutex);
  auto it = cache.find(path);
  if (it != cache.end()) return it->second;
  auto model = std::make_shared<const ConfidenceModel>(ConfidenceModel::Load(path));
  cache.emplace(path, model);
  return model;
}

namespace {

// The model inputs for an observation: costs when the disparity has them and a cost model file
// exists for the family, else the disparity-only model.
FeatureInputs InputsFor(const Observation& observation, const std::string& family) {
  if (!observation.disparity().HasCostMaps()) return FeatureInputs::kDisparity;
  std::error_code ec;
  const fs::path costs =
      ConfidenceModelFolder() / ConfidenceModelFileName(family, FeatureInputs::kDisparityAndCosts);
  return fs::is_regular_file(costs, ec) ? FeatureInputs::kDisparityAndCosts
                                        : FeatureInputs::kDisparity;
}

}  // namespace

bool ConfidenceApplicable(const Observation& observation, std::string* why) {
  if (!observation.has_source()) {
    if (why) {
      *why =
          "needs the matcher that produced the disparity (its features include a right-view "
          "match), and this observation has none";
    }
    return false;
  }
  if (observation.source()->matcher->ConfidenceFamily().empty()) {
    if (why) {
      *why = "this matcher has no confidence model family (opencv-bm, fast-bm and opencv-sgbm "
             "have; train one with " + std::string(kConfidenceTrainCommand) + ")";
    }
    return false;
  }
  return true;
}

ConfidenceMap EstimateConfidence(const Observation& observation) {
  std::string why;
  if (!ConfidenceApplicable(observation, &why)) throw InvalidArgument("confidence " + why);
  const std::string family = observation.source()->matcher->ConfidenceFamily();
  const FeatureInputs inputs = InputsFor(observation, family);
  const auto model = FindConfidenceModel(family, inputs);
  const ConfidenceFeatures features(observation, inputs);
  return {model->Predict(features), ConfidenceModelFileName(family, inputs), inputs};
}

}  // namespace stereoloop
