// fast-bm against opencv-bm (cv::StereoBM, OpenCV 4.6) on the same images in one run:
//   OpenCvBm       one full compute through the opencv-bm plugin;
//   ConfidenceFromMapsCosts  features and cost model of fast-bm's map (costs made once);
//   OpenCvBmWithCostConfidence  opencv-bm's map with its cost twin's run and the confidence of
//                  the cost model: one evaluation of the expected-error loop;
//   FastBmFull     one full compute of fast-bm with emptied caches (all three stages);
//   FastBmFullBaselineSimd  the same on the 128-bit search loops (CPUs with AVX2 only);
//   FastBmStage3   one compute after a uniquenessRatio change (stage 3 only);
//   FastBmSweepU   101 computes, uniquenessRatio 0..100, from emptied caches;
//   FastBmSweep2D  808 computes, uniquenessRatio 0..100 x 8 textureThreshold values;
//   FastBmHash     the content hash of both views that every compute takes to find its cache
//                  entries (part of the stage-3 recompute: the floor of a cached evaluation);
//   FloorSweep2D   808 times the hash and a fresh 1-byte valid mask: what any 808-evaluation
//                  sweep costs under the Matcher contract before deciding a single pixel;
//   FastBmBatchU / FastBmBatch2D  the 101 and 808 points as one batch (Matcher::DecideBatch)
//                  from emptied caches: the search, then every point's valid-pixel count and the
//                  sum of a per-pixel term over its valid pixels in one pass (SumValid);
//   FastBmBatchSpeckle  81 points, uniquenessRatio 0..50 x speckleWindowSize 0..200 (9 values
//                  each, speckleRange 4: bm-online's coarse grid), as one batch from emptied
//                  caches, summed by the union-find pass
//                  (fast_bm_speckle_sums.h); FastBmBatchSpeckleMaps the same batch summed map by
//                  map (DecisionBatch::SumValid's default: a map and a filter per point);
//   OpenLoopFrame  one AdaptiveMatcher::Compute per frame on fast-bm in fixed mode (the open
//                  loop), frames cycling through eight exposures of the scene (a new search
//                  each frame); OnlineFrameEverySearch the same adaptive with fast-bm's online
//                  preset (bm-online: a decision grid per search, a blockSize probe on every
//                  search) unbounded (adaptive.max_overhead 0: a search on every frame);
//   OnlineFrame    the open loop and the online loop under the default max_overhead (0.15),
//                  a frame on each per iteration, over three windows of 1200 frames: the
//                  counters open_ms and online_ms are the two loops' summed times;
//   PlantSweepU / PlantSweep2D  the 101 and 808 points through MatcherPlant::EvaluateBatch from
//                  emptied caches, with density and gt-bad-2 measured at each: what `sweep` runs,
//                  without its journal.
// Each at 1 thread and at all cores (OpenCV's threads and a TBB arena both limited), on teddy
// (64 disparities), a synthetic 640x480 pair (64) and KITTI 000070 (128). A sweep at all cores
// runs its evaluations on TBB with one clone per thread, as MatcherPlant does. scripts/bench
// turns the JSON output into the ratio table of docs/performance.md.
#include <benchmark/benchmark.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <thread>
#include <vector>

#include "matchers/fast_bm.h"
#include "matchers/fast_bm_cache.h"
#include "stereoloop/adaptive_matcher.h"
#include "stereoloop/matcher.h"
#include "stereoloop/sequence.h"
#include "stereoloop/matcher_plant.h"
#include "stereoloop/registry.h"
#include "stereoloop/simd.h"
#include "stereoloop/confidence_model.h"
#include "stereoloop/observation.h"
#include "stereoloop/scene.h"

namespace stereoloop {
namespace {

struct BenchScene {
  std::string name;
  std::string spec;  // LoadScene argument; dataset folders relative to the data folder.
  bool in_data = false;
  int num_disparities = 64;
};

const std::vector<BenchScene>& BenchScenes() {
  static const std::vector<BenchScene> scenes = {
      {"teddy", "middlebury2001_2003/teddy", true, 64},
      {"synthetic640", "synthetic:width=640,height=480", false, 64},
      {"kitti000070", "kitti2012/000070", true, 128},
  };
  return scenes;
}

const StereoPair& Pair(const BenchScene& s) {
  static std::vector<std::unique_ptr<StereoPair>> cache(BenchScenes().size());
  const std::size_t i = static_cast<std::size_t>(&s - BenchScenes().data());
  if (!cache[i]) {
    std::string spec = s.spec;
    if (s.in_data) {
      const char* env = std::getenv("STEREOLOOP_DATA");
      const std::filesystem::path dir = env != nullptr ? env : STEREOLOOP_BENCH_DATA_DIR;
      spec = (dir / s.spec).string();
    }
    cache[i] = std::make_unique<StereoPair>(LoadScene(spec));
  }
  return *cache[i];
}

constexpr int kTextureValues[8] = {0, 5, 10, 20, 50, 100, 200, 500};

// Runs `body` with `threads` threads for OpenCV and TBB.
template <typename F>
void WithThreads(int threads, F&& body) {
  cv::setNumThreads(threads);
  tbb::task_arena arena(threads);
  arena.execute(body);
}

// Empties fast-bm's stage caches, so that every stage runs again (as on a new frame), in recycled
// memory (the evicted buffers are kept as spares), as cv::StereoBM keeps its buffers between
// computes.
void EmptyCaches(matchers::FastBm* m) {
  m->cache()->prefiltered.Clear();
  m->cache()->searches.Clear();
}

// The evaluations of a sweep: serial on one thread, on TBB with per-thread clones otherwise.
void Sweep(const Matcher& prototype, const StereoPair& pair,
           const std::vector<ParameterSet>& points, int threads) {
  if (threads == 1) {
    const auto m = prototype.Clone();
    for (const auto& p : points) benchmark::DoNotOptimize(m->Compute(pair, p));
    return;
  }
  tbb::enumerable_thread_specific<std::unique_ptr<Matcher>> clones(
      [&prototype] { return prototype.Clone(); });
  tbb::parallel_for(std::size_t{0}, points.size(), [&](std::size_t i) {
    benchmark::DoNotOptimize(clones.local()->Compute(pair, points[i]));
  });
}

// A sweep over `points` from emptied caches: every iteration computes stages 1-2 once and
// decides every point.
void RegisterSweep(const std::string& name, const BenchScene& s, int threads,
                   std::vector<ParameterSet> points) {
  benchmark::RegisterBenchmark(name.c_str(),
                               [&s, threads, points](benchmark::State& st) {
                                 const StereoPair& pair = Pair(s);
                                 matchers::FastBm prototype;
                                 WithThreads(threads, [&] {
                                   for (auto _ : st) {
                                     EmptyCaches(&prototype);
                                     Sweep(prototype, pair, points, threads);
                                   }
                                 });
                               })
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
}

void Register(const BenchScene& s, int threads) {
  const std::string suffix = "/" + s.name + "/threads:" + std::to_string(threads);
  const ParameterSet base = {{"numDisparities", s.num_disparities}};

  benchmark::RegisterBenchmark(("OpenCvBm" + suffix).c_str(),
                               [&s, threads, base](benchmark::State& st) {
                                 const StereoPair& pair = Pair(s);
                                 const auto bm = MatcherRegistry::Instance().Create("opencv-bm");
                                 WithThreads(threads, [&] {
                                   for (auto _ : st)
                                     benchmark::DoNotOptimize(bm->Compute(pair, base));
                                 });
                               })
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  // The learned confidence of OpenCV's default BM map (the budget: at most 0.5 of the
  // OpenCvBm row): features and model from the left and right maps (the right view's run is
  // made once, outside the loop), and the same with the right view's run, what a loop pays.
  // With the best kernels this CPU has (stereoloop/simd.h), and with the baseline ones.
  for (const SimdLevel level : {SupportedSimdLevel(), SimdLevel::kBaseline}) {
    const std::string name = level == SupportedSimdLevel()
                                 ? "ConfidenceFromMaps" + suffix
                                 : "ConfidenceFromMapsBaselineSimd" + suffix;
    if (level == SimdLevel::kBaseline && SupportedSimdLevel() == SimdLevel::kBaseline) break;
    benchmark::RegisterBenchmark(name.c_str(),
                                 [&s, threads, base, level](benchmark::State& st) {
                                   const StereoPair& pair = Pair(s);
                                   const auto bm = MatcherRegistry::Instance().Create("opencv-bm");
                                   const Observation o(pair, bm->Compute(pair, base), std::nullopt,
                                                       MatchSource{bm.get(), base});
                                   o.RightDisparity();
                                   const auto model =
                                       FindConfidenceModel("bm", FeatureInputs::kDisparity);
                                   const SimdLevel before = ActiveSimdLevel();
                                   SetSimdLevel(level);
                                   WithThreads(threads, [&] {
                                     for (auto _ : st) {
                                       const ConfidenceFeatures f(o, FeatureInputs::kDisparity);
                                       benchmark::DoNotOptimize(model->Predict(f));
                                     }
                                   });
                                   SetSimdLevel(before);
                                 })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
  // The same for the cost model on fast-bm's map (its costs and right view made once, outside
  // the loop): what the confidence of BM's default loop costs, features and model.
  benchmark::RegisterBenchmark(("ConfidenceFromMapsCosts" + suffix).c_str(),
                               [&s, threads, base](benchmark::State& st) {
                                 const StereoPair& pair = Pair(s);
                                 matchers::FastBm m;
                                 m.SetCostRightView(true);
                                 const Observation o(pair, m.Compute(pair, base), std::nullopt,
                                                     MatchSource{&m, base});
                                 const auto model = FindConfidenceModel(
                                     "bm", FeatureInputs::kDisparityAndCosts);
                                 WithThreads(threads, [&] {
                                   for (auto _ : st) {
                                     const ConfidenceFeatures f(o, FeatureInputs::kDisparityAndCosts);
                                     benchmark::DoNotOptimize(model->Predict(f));
                                   }
                                 });
                               })
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  // The same with one right-view matcher reused across evaluations, as MatcherPlant does.
  benchmark::RegisterBenchmark(("ConfidenceWithReusedRightRun" + suffix).c_str(),
                               [&s, threads, base](benchmark::State& st) {
                                 const StereoPair& pair = Pair(s);
                                 const auto bm = MatcherRegistry::Instance().Create("opencv-bm");
                                 const auto right = bm->Clone();
                                 const Disparity left = bm->Compute(pair, base);
                                 WithThreads(threads, [&] {
                                   for (auto _ : st) {
                                     const Observation o(pair, left, std::nullopt,
                                                         MatchSource{bm.get(), base, right.get()});
                                     benchmark::DoNotOptimize(o.Confidence());
                                   }
                                 });
                               })
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  benchmark::RegisterBenchmark(("ConfidenceWithRightRun" + suffix).c_str(),
                               [&s, threads, base](benchmark::State& st) {
                                 const StereoPair& pair = Pair(s);
                                 const auto bm = MatcherRegistry::Instance().Create("opencv-bm");
                                 const Disparity left = bm->Compute(pair, base);
                                 WithThreads(threads, [&] {
                                   for (auto _ : st) {
                                     const Observation o(pair, left, std::nullopt,
                                                         MatchSource{bm.get(), base});
                                     benchmark::DoNotOptimize(o.Confidence());
                                   }
                                 });
                               })
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  // fast-bm's map with its cost features: the right view comes from the same cost volume, so
  // the confidence needs no second run (against ConfidenceWithRightRun).
  benchmark::RegisterBenchmark(("ConfidenceFastBmCosts" + suffix).c_str(),
                               [&s, threads, base](benchmark::State& st) {
                                 const StereoPair& pair = Pair(s);
                                 matchers::FastBm m;
                                 m.SetCostRightView(true);
                                 const Disparity left = m.Compute(pair, base);
                                 WithThreads(threads, [&] {
                                   for (auto _ : st) {
                                     const Observation o(pair, left, std::nullopt,
                                                         MatchSource{&m, base});
                                     benchmark::DoNotOptimize(o.Confidence());
                                   }
                                 });
                               })
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  // A whole evaluation of opencv-bm with its confidence, as the expected-error loop runs it:
  // OpenCV's map, the cost twin's run (fast-bm with its cost right view, from an empty stage
  // cache: turning the view off and on makes a fresh twin) and the cost model's confidence.
  benchmark::RegisterBenchmark(("OpenCvBmWithCostConfidence" + suffix).c_str(),
                               [&s, threads, base](benchmark::State& st) {
                                 const StereoPair& pair = Pair(s);
                                 const auto bm = MatcherRegistry::Instance().Create("opencv-bm");
                                 WithThreads(threads, [&] {
                                   for (auto _ : st) {
                                     bm->SetCostRightView(false);
                                     bm->SetCostRightView(true);
                                     const Observation o(pair, bm->Compute(pair, base),
                                                         std::nullopt, MatchSource{bm.get(), base});
                                     benchmark::DoNotOptimize(o.Confidence());
                                   }
                                 });
                               })
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  benchmark::RegisterBenchmark(("FastBmFull" + suffix).c_str(),
                               [&s, threads, base](benchmark::State& st) {
                                 const StereoPair& pair = Pair(s);
                                 matchers::FastBm m;
                                 WithThreads(threads, [&] {
                                   for (auto _ : st) {
                                     EmptyCaches(&m);
                                     benchmark::DoNotOptimize(m.Compute(pair, base));
                                   }
                                 });
                               })
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  // The same on the 128-bit loops (STEREOLOOP_SIMD=baseline), where the CPU has AVX2: the
  // AVX2 search's gain in the same run.
  if (SupportedSimdLevel() == SimdLevel::kAvx2) {
    benchmark::RegisterBenchmark(("FastBmFullBaselineSimd" + suffix).c_str(),
                                 [&s, threads, base](benchmark::State& st) {
                                   const StereoPair& pair = Pair(s);
                                   matchers::FastBm m;
                                   const SimdLevel before = ActiveSimdLevel();
                                   SetSimdLevel(SimdLevel::kBaseline);
                                   WithThreads(threads, [&] {
                                     for (auto _ : st) {
                                       EmptyCaches(&m);
                                       benchmark::DoNotOptimize(m.Compute(pair, base));
                                     }
                                   });
                                   SetSimdLevel(before);
                                 })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
  benchmark::RegisterBenchmark(("FastBmStage3" + suffix).c_str(),
                               [&s, threads, base](benchmark::State& st) {
                                 const StereoPair& pair = Pair(s);
                                 matchers::FastBm m;
                                 WithThreads(threads, [&] {
                                   m.Compute(pair, base);
                                   int u = 0;
                                   for (auto _ : st) {
                                     ParameterSet p = base;
                                     p["uniquenessRatio"] = (u++ % 2 == 0) ? 10 : 20;
                                     benchmark::DoNotOptimize(m.Compute(pair, p));
                                   }
                                 });
                               })
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  benchmark::RegisterBenchmark(
      ("FastBmHash" + suffix).c_str(),
      [&s](benchmark::State& st) {
        const StereoPair& pair = Pair(s);
        for (auto _ : st) {
          benchmark::DoNotOptimize(matchers::fast_bm::HashPair(pair.left, pair.right));
        }
      })
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  std::vector<ParameterSet> sweep_u, sweep_2d;
  for (int u = 0; u <= 100; ++u) {
    ParameterSet p = base;
    p["uniquenessRatio"] = u;
    sweep_u.push_back(p);
  }
  for (int t : kTextureValues) {
    for (ParameterSet p : sweep_u) {
      p["textureThreshold"] = t;
      sweep_2d.push_back(p);
    }
  }
  std::vector<ParameterSet> speckle_grid;
  for (int i = 0; i < 9; ++i) {
    for (int k = 0; k < 9; ++k) {
      ParameterSet p = base;
      p["uniquenessRatio"] = (50 * i + 4) / 8;  // 0, 6, 13, ... 50, rounded.
      p["speckleWindowSize"] = 25 * k;
      p["speckleRange"] = 4;
      speckle_grid.push_back(p);
    }
  }
  struct BatchRow {
    const char* name;
    const std::vector<ParameterSet>* points;
    bool maps;  // Summed map by map (DecisionBatch::SumValid's default), not by the batch.
  };
  for (const BatchRow& row : {BatchRow{"FastBmBatchU", &sweep_u, false},
                              BatchRow{"FastBmBatch2D", &sweep_2d, false},
                              BatchRow{"FastBmBatchSpeckle", &speckle_grid, false},
                              BatchRow{"FastBmBatchSpeckleMaps", &speckle_grid, true}}) {
    benchmark::RegisterBenchmark(
        (row.name + suffix).c_str(),
        [&s, threads, maps = row.maps, points = *row.points](benchmark::State& st) {
          const StereoPair& pair = Pair(s);
          matchers::FastBm m;
          const cv::Mat term(pair.size(), CV_64FC1, cv::Scalar::all(1.0));
          const cv::Rect whole(0, 0, pair.size().width, pair.size().height);
          WithThreads(threads, [&] {
            for (auto _ : st) {
              EmptyCaches(&m);
              const auto batch = m.DecideBatch(pair, points);
              benchmark::DoNotOptimize(maps ? batch->DecisionBatch::SumValid(whole, {term})
                                            : batch->SumValid(whole, {term}));
            }
          });
        })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
  for (const auto& [name, points] :
       {std::pair{"PlantSweepU", sweep_u}, std::pair{"PlantSweep2D", sweep_2d}}) {
    benchmark::RegisterBenchmark(
        (name + suffix).c_str(),
        [&s, threads, base, points = points](benchmark::State& st) {
          const StereoPair& pair = Pair(s);
          auto matcher = MatcherRegistry::Instance().Create("fast-bm");
          std::vector<Actuator> actuators = {Actuator::Parse("uniquenessRatio", matcher->Spec()),
                                             Actuator::Parse("textureThreshold", matcher->Spec())};
          MatcherPlant::Options options;
          options.budget.max_evaluations = static_cast<int>(points.size());
          options.extra_metrics = {"gt-bad-2"};
          MatcherPlant plant(pair, std::move(matcher), base, std::move(actuators),
                             Objective::Parse("density"), options);
          plant.set_keep_trace(false);
          std::vector<std::vector<double>> xs;
          for (const ParameterSet& p : points) xs.push_back(plant.ToNormalized(p));
          // The plant's own fast-bm (its clones share its stage cache).
          auto* fast_bm = const_cast<matchers::FastBm*>(
              static_cast<const matchers::FastBm*>(&plant.matcher()));
          WithThreads(threads, [&] {
            for (auto _ : st) {
              EmptyCaches(fast_bm);
              plant.ResetBudget(options.budget);
              benchmark::DoNotOptimize(plant.EvaluateBatch(xs));
            }
          });
        })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
  // Frames cycling through eight exposures of the scene: more than fast-bm's stage cache keeps
  // (6 searches), so every frame is new to it.
  auto frames_of = [](const StereoPair& pair) {
    const PhotometricSchedule schedule = PhotometricSchedule::Parse("frames=8,exposure=1:0.86");
    std::vector<StereoPair> frames;
    for (int t = 0; t < schedule.frames; ++t) frames.push_back(ApplySchedule(pair, schedule, t));
    return frames;
  };
  auto config_of = [&s](AdaptiveConfig::Mode mode, double max_overhead) {
    RunConfig config;
    config.matcher = "fast-bm";
    config.parameters = {{"numDisparities", s.num_disparities}};
    config.adaptive.mode = mode;
    config.adaptive.max_overhead = max_overhead;
    return config;
  };
  // Steady state: the first frame (which measures the start to bound the objective) and the
  // running estimates are behind, as on a camera that has been running.
  constexpr int kWarmFrames = 32;
  struct FrameRow {
    const char* name;
    AdaptiveConfig::Mode mode;
    double max_overhead;  // adaptive.max_overhead.
  };
  for (const FrameRow& row :
       {FrameRow{"OpenLoopFrame", AdaptiveConfig::Mode::kFixed, 0.0},
        FrameRow{"OnlineFrameEverySearch", AdaptiveConfig::Mode::kAdaptive, 0.0}}) {
    benchmark::RegisterBenchmark(
        (row.name + suffix).c_str(),
        [&s, threads, row, frames_of, config_of](benchmark::State& st) {
          const std::vector<StereoPair> frames = frames_of(Pair(s));
          WithThreads(threads, [&] {
            AdaptiveMatcher matcher(config_of(row.mode, row.max_overhead));
            std::size_t t = 0;
            for (; t < kWarmFrames; ++t) {
              matcher.Compute(frames[t % frames.size()].left, frames[t % frames.size()].right);
            }
            for (auto _ : st) {
              const StereoPair& f = frames[t++ % frames.size()];
              benchmark::DoNotOptimize(matcher.Compute(f.left, f.right));
            }
          });
        })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
  // The online loop under the default bound against the open loop, paired: an iteration is one
  // frame on each (the order alternating), each call timed, so that a shared machine's bursts of
  // load fall on both alike; the counters are the two sums [ms] over the window. Under the bound
  // a search comes every few hundred frames (its cost over the tenth of a frame the account
  // grants): windows of 1200 frames hold several, where a short window would hold none or one.
  benchmark::RegisterBenchmark(
      ("OnlineFrame" + suffix).c_str(),
      [&s, threads, frames_of, config_of](benchmark::State& st) {
        using Clock = std::chrono::steady_clock;
        const std::vector<StereoPair> frames = frames_of(Pair(s));
        WithThreads(threads, [&] {
          AdaptiveMatcher open(config_of(AdaptiveConfig::Mode::kFixed, 0.0));
          AdaptiveMatcher online(
              config_of(AdaptiveConfig::Mode::kAdaptive, AdaptiveConfig().max_overhead));
          std::size_t t = 0;
          for (; t < kWarmFrames; ++t) {
            const StereoPair& f = frames[t % frames.size()];
            open.Compute(f.left, f.right);
            online.Compute(f.left, f.right);
          }
          const int warm_adapted = online.Stats().adapted;
          double open_ms = 0.0, online_ms = 0.0;
          int timed = 0;
          auto timed_compute = [](AdaptiveMatcher* m, const StereoPair& f) {
            const Clock::time_point t0 = Clock::now();
            benchmark::DoNotOptimize(m->Compute(f.left, f.right));
            return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
          };
          for (auto _ : st) {
            const StereoPair& f = frames[t % frames.size()];
            if (t++ % 2 == 0) {
              open_ms += timed_compute(&open, f);
              online_ms += timed_compute(&online, f);
            } else {
              online_ms += timed_compute(&online, f);
              open_ms += timed_compute(&open, f);
            }
            ++timed;
          }
          st.counters["open_ms"] = open_ms;
          st.counters["online_ms"] = online_ms;
          // The share of frames that searched.
          st.counters["searched"] =
              timed > 0 ? static_cast<double>(online.Stats().adapted - warm_adapted) / timed : 0.0;
        });
      })
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime()
      ->Iterations(1200)
      ->Repetitions(3);
  RegisterSweep("FastBmSweepU" + suffix, s, threads, sweep_u);
  RegisterSweep("FastBmSweep2D" + suffix, s, threads, sweep_2d);
  // The floor of any 808-evaluation sweep under the Matcher contract: each evaluation returns a
  // Disparity with a valid mask of its own (one byte per pixel, allocated and written) and finds
  // its cache entry by the content hash. No per-pixel decision at all.
  benchmark::RegisterBenchmark(
      ("FloorSweep2D" + suffix).c_str(),
      [&s, threads](benchmark::State& st) {
        const StereoPair& pair = Pair(s);
        WithThreads(threads, [&] {
          for (auto _ : st) {
            tbb::parallel_for(0, 808, [&](int) {
              benchmark::DoNotOptimize(matchers::fast_bm::HashPair(pair.left, pair.right));
              cv::Mat valid(pair.size(), CV_8UC1);
              valid.setTo(cv::Scalar::all(255));
              benchmark::DoNotOptimize(valid.data);
            });
          }
        });
      })
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
}

}  // namespace
}  // namespace stereoloop

int main(int argc, char** argv) {
  const int all = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  for (const auto& s : stereoloop::BenchScenes()) {
    stereoloop::Register(s, 1);
    if (all > 1) stereoloop::Register(s, all);
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
