#include "matchers/fast_bm_cache.h"

#include <tbb/task_arena.h>

#include <atomic>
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

// True when no cv::Mat outside the cached value refers to the pixels of `m`. OpenCV updates the
// count atomically (CV_XADD) from whichever thread copies or releases a header; read it so too.
bool OnlyHolder(const cv::Mat& m) {
  return m.u == nullptr || std::atomic_ref<int>(m.u->refcount).load() <= 1;
}

// Whether a value's buffers may be reused. Results hand out views of stage 2's maps
// (Disparity::value and uniqueness_margin are SearchResult::value and margin), which outlive the
// cache entry: such a buffer must not be written again while a caller holds it.
bool BuffersUnshared(const PrefilteredPair& p) { return OnlyHolder(p.left) && OnlyHolder(p.right); }
bool BuffersUnshared(const SearchResult& r) {
  return OnlyHolder(r.disparity16) && OnlyHolder(r.value) && OnlyHolder(r.best) &&
         OnlyHolder(r.texture) && OnlyHolder(r.rejecting_ratio) && OnlyHolder(r.margin);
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
void OnceCache<Value>::EraseLocked(typename std::map<Key, Entry>::iterator it) {
  // Only the map holds the slot (no caller is computing or reading it), only the slot holds the
  // value, and no map handed out shares its pixels: its buffers can be reused.
  const std::shared_ptr<Slot> slot = std::move(it->second.slot);
  entries_.erase(it);
  if (slot.use_count() == 1 && slot->value && slot->value.use_count() == 1 &&
      BuffersUnshared(*slot->value)) {
    spare_ = std::move(slot->value);
  }
}

template <typename Value>
typename OnceCache<Value>::Ptr OnceCache<Value>::Get(const Key& key, const Compute& compute,
                                                     bool* computed) {
  std::shared_ptr<Slot> slot;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = entries_.find(key);
    if (it == entries_.end()) {
      it = entries_.emplace(key, Entry{std::make_shared<Slot>(), ++clock_}).first;
      while (entries_.size() > capacity_) {
        auto oldest = entries_.begin();
        for (auto e = entries_.begin(); e != entries_.end(); ++e) {
          if (e->second.last_use < oldest->second.last_use) oldest = e;
        }
        EraseLocked(oldest);
      }
    }
    it->second.last_use = ++clock_;
    slot = it->second.slot;
    if (slot->value) {
      if (computed != nullptr) *computed = false;
      return slot->value;
    }
  }
  bool ran = false;
  try {
    tbb::collaborative_call_once(slot->once, [&] {
      ran = true;
      Ptr spare;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        spare = std::move(spare_);
      }
      Ptr value = tbb::this_task_arena::isolate(
          [&] { return std::make_shared<const Value>(compute(spare.get())); });
      std::lock_guard<std::mutex> lock(mutex_);
      slot->value = std::move(value);
    });
  } catch (...) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = entries_.find(key);
    if (it != entries_.end() && it->second.slot == slot) entries_.erase(it);
    throw;
  }
  if (computed != nullptr) *computed = ran;
  return slot->value;
}

template <typename Value>
void OnceCache<Value>::Clear() {
  std::lock_guard<std::mutex> lock(mutex_);
  while (!entries_.empty()) EraseLocked(entries_.begin());
}

template <typename Value>
std::size_t OnceCache<Value>::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return entries_.size();
}

template class OnceCache<PrefilteredPair>;
template class OnceCache<SearchResult>;

}  // namespace stereoloop::matchers::fast_bm
