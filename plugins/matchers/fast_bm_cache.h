// fast-bm's stage caches: pre-filtered pairs (stage 1) and search results (stage 2), keyed by the
// image content and the parameters each stage reads. Thread-safe: the clones of one fast-bm
// matcher share one cache, so a TBB sweep whose evaluations differ only in decision parameters
// computes stages 1 and 2 once, whichever thread gets there first; the others join that work.
#pragma once

#include <tbb/collaborative_call_once.h>

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <vector>

#include "matchers/fast_bm_params.h"
#include "matchers/fast_bm_search.h"

namespace stereoloop::matchers::fast_bm {

struct PrefilteredPair {
  cv::Mat left, right;  // CV_8UC1, values 0..2 * preFilterCap.
};

// A 64-bit content hash of both views and their size. A new frame (or an image edited in place)
// gets a new key, so no cached stage survives a change of the images.
uint64_t HashPair(const cv::Mat& left, const cv::Mat& right);

// A small least-recently-used map of computed values. Get() computes a missing value outside
// the lock, once: concurrent callers for the same key join that computation through
// tbb::collaborative_call_once and work on its parallel loops rather than block (so the first
// evaluation of a TBB sweep computes its stages with every thread). The computation runs isolated
// (tbb::this_task_arena::isolate), so a thread working on it never picks up another evaluation
// that would wait for this very value. An evicted value that nobody holds any more (neither the
// value nor a cv::Mat sharing its pixels, such as a Disparity's maps) is kept as a spare and handed
// to the next computation, which reuses its buffers (cv::Mat::create keeps memory of the right
// size): a new frame then costs no fresh pages.
template <typename Value>
class OnceCache {
 public:
  using Key = std::vector<int64_t>;
  using Ptr = std::shared_ptr<const Value>;
  // Computes the value; `spare` (may be null) is an unused old value whose buffers may be reused.
  using Compute = std::function<Value(const Value* spare)>;

  explicit OnceCache(std::size_t capacity) : capacity_(capacity) {}

  // `computed` (optional) tells whether this call ran `compute`. A throwing `compute` leaves no
  // entry; the exception reaches this caller (a joined caller then computes again itself).
  Ptr Get(const Key& key, const Compute& compute, bool* computed);

  void Clear();
  std::size_t size() const;

 private:
  struct Slot {
    tbb::collaborative_once_flag once;
    Ptr value;  // Written once, under the cache's mutex, inside `once`.
  };
  struct Entry {
    std::shared_ptr<Slot> slot;
    uint64_t last_use = 0;
  };
  // Removes `it`, keeping its value as the spare when nobody else holds it. Locked.
  void EraseLocked(typename std::map<Key, Entry>::iterator it);

  mutable std::mutex mutex_;
  std::map<Key, Entry> entries_;
  Ptr spare_;
  uint64_t clock_ = 0;
  std::size_t capacity_;
};

class StageCache {
 public:
  // Entries kept per stage: a tune over blockSize, say, revisits a handful of search keys.
  static constexpr std::size_t kPrefilterEntries = 6;
  static constexpr std::size_t kSearchEntries = 6;

  OnceCache<PrefilteredPair> prefiltered{kPrefilterEntries};
  OnceCache<SearchResult> searches{kSearchEntries};
};

}  // namespace stereoloop::matchers::fast_bm
