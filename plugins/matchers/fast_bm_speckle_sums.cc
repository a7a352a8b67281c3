#include "matchers/fast_bm_speckle_sums.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cstdlib>
#include <map>

namespace stereoloop::matchers::fast_bm {
namespace {

bool Filters(const BmParams& p) { return p.speckle_window_size > 0 && p.speckle_range >= 0; }

// The area's pixels with what a pass reads, in a layout with a border of one pixel that is never
// kept (index (y + 1) * stride + x + 1 for the area's (x, y), stride = width + 2), so that a
// pixel's four neighbours need no bounds checks.
struct AreaPixels {
  cv::Rect area;
  int stride = 0;
  std::vector<short> value;     // The search's 16-bit disparity.
  std::vector<ushort> texture;  // The texture sum.
  // Pixel indices by rejecting-ratio cell, largest first (raster order within a cell): the order
  // pixels join as the uniquenessRatio falls. first_below[u]: where the pixels of cell <= u
  // begin, so that the pixels kept at u (ratio > u) are order[0, first_below[u]).
  std::vector<int> order;
  std::vector<int> first_below;

  cv::Point ImagePoint(int p) const {
    return {area.x + p % stride - 1, area.y + p / stride - 1};
  }
};

AreaPixels ReadArea(const SearchResult& search, const cv::Rect& area) {
  AreaPixels a;
  a.area = area;
  a.stride = area.width + 2;
  const std::size_t n = static_cast<std::size_t>(a.stride) * (area.height + 2);
  a.value.assign(n, 0);
  a.texture.assign(n, 0);
  std::vector<uchar> cell(n, 0);
  std::vector<int> count(kRatioCells, 0);
  for (int y = 0; y < area.height; ++y) {
    const short* v = search.disparity16.ptr<short>(area.y + y) + area.x;
    const ushort* t = search.texture.ptr<ushort>(area.y + y) + area.x;
    const uchar* r = search.rejecting_ratio.ptr<uchar>(area.y + y) + area.x;
    for (int x = 0; x < area.width; ++x) {
      const std::size_t i = static_cast<std::size_t>(y + 1) * a.stride + x + 1;
      a.value[i] = v[x];
      a.texture[i] = t[x];
      cell[i] = static_cast<uchar>(std::min<int>(r[x], kRatioCells - 1));
      ++count[cell[i]];
    }
  }
  // Counting sort, cells from the largest down.
  std::vector<int> at(kRatioCells, 0);
  for (int c = kRatioCells - 2, pos = count[kRatioCells - 1]; c >= 0; --c) {
    at[static_cast<std::size_t>(c)] = pos;
    pos += count[static_cast<std::size_t>(c)];
  }
  a.first_below = at;
  a.order.resize(static_cast<std::size_t>(area.area()));
  for (int y = 0; y < area.height; ++y) {
    for (int x = 0; x < area.width; ++x) {
      const std::size_t i = static_cast<std::size_t>(y + 1) * a.stride + x + 1;
      a.order[static_cast<std::size_t>(at[cell[i]]++)] = static_cast<int>(i);
    }
  }
  return a;
}

// One pass for one textureThreshold: a union-find over the pixels kept so far, with each root's
// size (what the filter counts, inside the region or not) and its pixels (a list), and the list
// of the roots no larger than the largest window: the components some point's filter removes.
// Only those are summed, when asked, so a pass reads no term of a pixel that stays.
class SpecklePass {
 public:
  SpecklePass(const AreaPixels& a, int range, std::vector<int> windows)
      : a_(a), range_(range), windows_(std::move(windows)),
        largest_(windows_.empty() ? 0 : windows_.back()) {
    const std::size_t n = a.value.size();
    parent_.assign(n, -1);
    size_.assign(n, 0);
    last_.assign(n, -1);
    next_.assign(n, -1);
    small_prev_.assign(n, -1);
    small_next_.assign(n, -1);
  }

  // Adds the pixels order[next, end) whose texture reaches `threshold`.
  void AddUpTo(int end, int threshold) {
    for (; next_pixel_ < end; ++next_pixel_) {
      const int p = a_.order[static_cast<std::size_t>(next_pixel_)];
      if (a_.texture[static_cast<std::size_t>(p)] >= threshold) Add(p);
    }
  }

  // [window][1 + terms]: the count and the term sums, over `region`, of the kept pixels in
  // components of at most each window's size: what that window's filter removes.
  std::vector<std::vector<double>> Removed(const cv::Rect& region,
                                           const std::vector<cv::Mat>& terms) const {
    std::vector<std::vector<double>> out(windows_.size(),
                                         std::vector<double>(terms.size() + 1, 0.0));
    for (int r = small_head_; r >= 0; r = small_next_[static_cast<std::size_t>(r)]) {
      // The first window the component is no larger than; the larger ones follow by the prefix
      // sum below.
      std::vector<double>& sums = out[static_cast<std::size_t>(
          std::lower_bound(windows_.begin(), windows_.end(), size_[static_cast<std::size_t>(r)]) -
          windows_.begin())];
      for (int p = r; p >= 0; p = next_[static_cast<std::size_t>(p)]) {
        const cv::Point at = a_.ImagePoint(p);
        if (!region.contains(at)) continue;
        sums[0] += 1.0;
        for (std::size_t j = 0; j < terms.size(); ++j) {
          const cv::Mat& t = terms[j];
          sums[j + 1] += t.type() == CV_8UC1 ? (t.ptr<uchar>(at.y)[at.x] != 0 ? 1.0 : 0.0)
                                             : t.ptr<double>(at.y)[at.x];
        }
      }
    }
    for (std::size_t w = 1; w < out.size(); ++w) {
      for (std::size_t j = 0; j < out[w].size(); ++j) out[w][j] += out[w - 1][j];
    }
    return out;
  }

  // The index of `window` among the pass's windows (it must be one of them).
  std::size_t WindowIndex(int window) const {
    return static_cast<std::size_t>(std::lower_bound(windows_.begin(), windows_.end(), window) -
                                    windows_.begin());
  }

 private:
  int Find(int x) {
    while (parent_[static_cast<std::size_t>(x)] != x) {
      const int up = parent_[static_cast<std::size_t>(parent_[static_cast<std::size_t>(x)])];
      parent_[static_cast<std::size_t>(x)] = up;
      x = up;
    }
    return x;
  }

  void InsertSmall(int r) {
    small_prev_[static_cast<std::size_t>(r)] = -1;
    small_next_[static_cast<std::size_t>(r)] = small_head_;
    if (small_head_ >= 0) small_prev_[static_cast<std::size_t>(small_head_)] = r;
    small_head_ = r;
  }
  void RemoveSmall(int r) {
    const int prev = small_prev_[static_cast<std::size_t>(r)];
    const int next = small_next_[static_cast<std::size_t>(r)];
    if (prev >= 0) {
      small_next_[static_cast<std::size_t>(prev)] = next;
    } else {
      small_head_ = next;
    }
    if (next >= 0) small_prev_[static_cast<std::size_t>(next)] = prev;
  }

  // The root's pixel list starts at the root itself: a root is the first pixel of its list
  // (union by size keeps the larger list's head, which is its root).
  void Union(int p, int q) {
    int rp = Find(p), rq = Find(q);
    if (rp == rq) return;
    int sp = size_[static_cast<std::size_t>(rp)], sq = size_[static_cast<std::size_t>(rq)];
    if (sp < sq) {
      std::swap(rp, rq);
      std::swap(sp, sq);
    }
    if (sq <= largest_) RemoveSmall(rq);
    if (sp <= largest_ && sp + sq > largest_) RemoveSmall(rp);
    parent_[static_cast<std::size_t>(rq)] = rp;
    size_[static_cast<std::size_t>(rp)] = sp + sq;
    next_[static_cast<std::size_t>(last_[static_cast<std::size_t>(rp)])] = rq;
    last_[static_cast<std::size_t>(rp)] = last_[static_cast<std::size_t>(rq)];
  }

  void Add(int p) {
    const std::size_t i = static_cast<std::size_t>(p);
    parent_[i] = p;
    size_[i] = 1;
    last_[i] = p;
    if (largest_ >= 1) InsertSmall(p);
    // filterSpeckles' edges: 4-neighbours, both kept, values within speckleRange. The border
    // of the layout is never kept.
    const short v = a_.value[i];
    for (const int q : {p - 1, p + 1, p - a_.stride, p + a_.stride}) {
      if (parent_[static_cast<std::size_t>(q)] >= 0 &&
          std::abs(v - a_.value[static_cast<std::size_t>(q)]) <= range_) {
        Union(p, q);
      }
    }
  }

  const AreaPixels& a_;
  const int range_;
  const std::vector<int> windows_;  // Increasing, each >= 1.
  const int largest_;               // The largest window, 0 for none.
  int next_pixel_ = 0;              // Position in a_.order of the next pixel to consider.
  std::vector<int> parent_;         // -1: not kept (yet).
  std::vector<int> size_;           // At roots.
  std::vector<int> last_;           // At roots: the last pixel of the component's list.
  std::vector<int> next_;           // The next pixel of the list, -1 at the end.
  // The roots of at most `largest_` pixels, a doubly linked list.
  int small_head_ = -1;
  std::vector<int> small_prev_, small_next_;
};

}  // namespace

bool SpeckleSummable(const std::vector<BmParams>& points) {
  int range = -1;
  for (const BmParams& p : points) {
    if (p.disp12_max_diff >= 0) return false;
    if (!Filters(p)) continue;
    if (range >= 0 && p.speckle_range != range) return false;
    range = p.speckle_range;
  }
  return true;
}

ValidSums SpeckleRemovedSums(const SearchResult& search, const std::vector<BmParams>& points,
                             const cv::Rect& area, const cv::Rect& region,
                             const std::vector<cv::Mat>& terms) {
  ValidSums out;
  out.count.assign(points.size(), 0.0);
  out.sums.assign(points.size(), std::vector<double>(terms.size(), 0.0));
  int range = -1;
  for (const BmParams& p : points) {
    if (Filters(p)) range = p.speckle_range;
  }
  if (area.area() <= 0 || range < 0) return out;  // No pixel, or no point filters.
  const AreaPixels pixels = ReadArea(search, area);
  // The filtering points by the pixels their textureThreshold rejects: one pass each. Two
  // thresholds with no texture sum of the area between them reject the same pixels (on most
  // scenes every textureThreshold of a grid over 0..20 does: the passes of a grid are one).
  std::vector<int> below(65537, 0);  // below[t]: the area's pixels with a texture sum < t.
  for (int y = 0; y < area.height; ++y) {
    const ushort* t = search.texture.ptr<ushort>(area.y + y) + area.x;
    for (int x = 0; x < area.width; ++x) ++below[static_cast<std::size_t>(t[x]) + 1];
  }
  for (std::size_t t = 1; t < below.size(); ++t) below[t] += below[t - 1];
  std::map<int, std::vector<std::size_t>> by_threshold;  // Keyed by the rejected pixels' count.
  for (std::size_t k = 0; k < points.size(); ++k) {
    if (!Filters(points[k])) continue;
    by_threshold[below[static_cast<std::size_t>(points[k].texture_threshold)]].push_back(k);
  }
  std::vector<std::pair<int, std::vector<std::size_t>>> groups(by_threshold.begin(),
                                                               by_threshold.end());
  tbb::this_task_arena::isolate([&] {
    tbb::parallel_for(std::size_t{0}, groups.size(), [&](std::size_t g) {
      std::vector<std::size_t> members = groups[g].second;
      // Any of the group's thresholds rejects the same pixels.
      const int threshold = points[members.front()].texture_threshold;
      // Strictest uniquenessRatio first: the kept pixels only grow.
      std::sort(members.begin(), members.end(), [&](std::size_t i, std::size_t j) {
        return points[i].uniqueness_ratio > points[j].uniqueness_ratio;
      });
      std::vector<int> windows;
      for (std::size_t k : members) windows.push_back(points[k].speckle_window_size);
      std::sort(windows.begin(), windows.end());
      windows.erase(std::unique(windows.begin(), windows.end()), windows.end());
      SpecklePass pass(pixels, range, std::move(windows));
      std::vector<std::vector<double>> removed;
      int removed_at = -1;  // The uniquenessRatio `removed` was summed at.
      for (std::size_t k : members) {
        const BmParams& p = points[k];
        if (p.uniqueness_ratio != removed_at) {
          pass.AddUpTo(pixels.first_below[static_cast<std::size_t>(
                           std::min(p.uniqueness_ratio, kRatioCells - 1))],
                       threshold);
          removed = pass.Removed(region, terms);
          removed_at = p.uniqueness_ratio;
        }
        const std::vector<double>& mine = removed[pass.WindowIndex(p.speckle_window_size)];
        out.count[k] = mine[0];
        out.sums[k].assign(mine.begin() + 1, mine.end());
      }
    });
  });
  return out;
}

}  // namespace stereoloop::matchers::fast_bm
