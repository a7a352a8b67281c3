#include "matchers/fast_bm_cache.h"

#include <tbb/task_arena.h>

#include <chrono>
#include <cstring>

namespace stereoloop::matchers::fast_bm {
namespace {

// FNV-1a over 64-bit words in four interleaved lanes (independent multiply chains, about four
// times the speed of one), row by row (views need not be continuous), lanes folded at the end.
uint64_t HashImage(const cv::Mat& m, uint64_t h) {
  constexpr uint64_t kPrime = 1099511628211ULL;
  uint64_t lane[4] = {h, h ^ 0x1111111111111111ULL, h ^ 0x2222222222222222ULL,
                      h ^ 0x3333333333333333ULL};
  const std::size_t row_bytes = static_cast<std::size_t>(m.cols) * m.elemSize();
  for (int y = 0; y < m.rows; ++y) {
    const uchar* row = m.ptr<uchar>(y);
    std::size_t i = 0;
    for (; i + 32 <= row_bytes; i += 32) {
      uint64_t word[4];
      std::memcpy(word, row + i, 32);
      for (int k = 0; k < 4; ++k) lane[k] = (lane[k] ^ word[k]) * kPrime;
    }
    for (; i < row_bytes; ++i) lane[0] = (lane[0] ^ row[i]) * kPrime;
    lane[1] = (lane[1] ^ static_cast<uint64_t>(y)) * kPrime;  // Row boundaries count.
  }
  for (int k = 1; k < 4; ++k) lane[0] = (lane[0] ^ lane[k]) * kPrime;
  return lane[0];
}

}  // namespace

uint64_t HashPair(const cv::Mat& left, const cv::Mat& right) {
  uint64_t h = 14695981039346656037ULL;
  h = (h ^ static_cast<uint64_t>(left.cols)) * 1099511628211ULL;
  h = (h ^ static_cast<uint64_t>(left.rows)) * 1099511628211ULL;
  h = (h ^ static_cast<uint64_t>(left.type())) * 1099511628211ULL;
  h = HashImage(left, h);
  h = HashImage(right, h ^ 0x9e3779b97f4a7c15ULL);
  return h;
}

template <typename Value>
void FutureCache<Value>::EraseLocked(typename std::map<Key, Entry>::iterator it) {
  Ptr value;
  const bool reusable =
      it->second.waiters == 0 &&
      it->second.value.wait_for(std::chrono::seconds(0)) == std::future_status::ready;
  if (reusable) {
    try {
      value = it->second.value.get();
    } catch (...) {
      value.reset();
    }
  }
  entries_.erase(it);
  // Held only here now: no caller can read it any more.
  if (value && value.use_count() == 1) spare_ = std::move(value);
}

template <typename Value>
typename FutureCache<Value>::Ptr FutureCache<Value>::Get(const Key& key, const Compute& compute,
                                                         bool* computed) {
  std::shared_future<Ptr> future;
  std::promise<Ptr> promise;
  Ptr spare;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = entries_.find(key);
    if (it != entries_.end()) {
      it->second.last_use = ++clock_;
      if (computed != nullptr) *computed = false;
      if (it->second.value.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
        return it->second.value.get();
      }
      ++it->second.waiters;
      future = it->second.value;
    } else {
      entries_[key] = Entry{promise.get_future().share(), ++clock_, 0};
      while (entries_.size() > capacity_) {
        auto oldest = entries_.begin();
        for (auto e = entries_.begin(); e != entries_.end(); ++e) {
          if (e->second.last_use < oldest->second.last_use) oldest = e;
        }
        EraseLocked(oldest);
      }
      spare = std::move(spare_);
    }
  }
  if (future.valid()) {
    // Another thread computes it: wait, then stop counting as a waiter.
    struct Done {
      FutureCache* cache;
      const Key& key;
      ~Done() {
        std::lock_guard<std::mutex> lock(cache->mutex_);
        auto it = cache->entries_.find(key);
        if (it != cache->entries_.end()) --it->second.waiters;
      }
    } done{this, key};
    return future.get();
  }
  if (computed != nullptr) *computed = true;
  try {
    Ptr value = tbb::this_task_arena::isolate(
        [&] { return std::make_shared<const Value>(compute(spare.get())); });
    spare.reset();
    promise.set_value(value);
    return value;
  } catch (...) {
    promise.set_exception(std::current_exception());
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = entries_.find(key);
    if (it != entries_.end()) entries_.erase(it);
    throw;
  }
}

template <typename Value>
void FutureCache<Value>::Clear() {
  std::lock_guard<std::mutex> lock(mutex_);
  while (!entries_.empty()) EraseLocked(entries_.begin());
}

template <typename Value>
std::size_t FutureCache<Value>::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return entries_.size();
}

template class FutureCache<PrefilteredPair>;
template class FutureCache<SearchResult>;

}  // namespace stereoloop::matchers::fast_bm
