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
  // below[t]: the area's pixels with a texture sum < t, t in 0..65536.
  std::vector<int> below;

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
  a.below.assign(65537, 0);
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
      ++a.below[static_cast<std::size_t>(t[x]) + 1];
    }
  }
  for (std::size_t t = 1; t < a.below.size(); ++t) a.below[t] += a.below[t - 1];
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
// size (what the filter counts, inside the region or not), and for the components no larger than
// the largest window their sums (count and terms over the region), kept by size: by_size[s] is
// the sum over the components of s pixels. What window W removes is then by_size[1..W], however
// many components there are: a map where most pixels are speckles (a street scene at
// speckleRange 4) costs no more per uniquenessRatio than one with a few.
class SpecklePass {
 public:
  SpecklePass(const AreaPixels& a, const cv::Rect& region, const std::vector<cv::Mat>& terms,
              int range, std::vector<int> windows)
      : a_(a), region_(region), terms_(terms), range_(range), windows_(std::move(windows)),
        largest_(windows_.empty() ? 0 : windows_.back()), width_(terms.size() + 1) {
    const std::size_t n = a.value.size();
    parent_.assign(n, -1);
    size_.assign(n, 0);
    record_.assign(n, -1);
    by_size_.assign(static_cast<std::size_t>(largest_ + 1) * width_, 0.0);
    other_.resize(width_);
  }

  // Adds the pixels order[next, end) whose texture reaches `threshold`.
  void AddUpTo(int end, int threshold) {
    for (; next_pixel_ < end; ++next_pixel_) {
      const int p = a_.order[static_cast<std::size_t>(next_pixel_)];
      if (a_.texture[static_cast<std::size_t>(p)] >= threshold) Add(p);
    }
  }

  // [window][1 + terms]: the count and the term sums, over the region, of the kept pixels in
  // components of at most each window's size: what that window's filter removes.
  std::vector<std::vector<double>> Removed() const {
    std::vector<std::vector<double>> out;
    std::vector<double> running(width_, 0.0);
    int size = 0;
    for (const int window : windows_) {
      for (; size < window; ++size) {
        const double* b = by_size_.data() + static_cast<std::size_t>(size + 1) * width_;
        for (std::size_t j = 0; j < width_; ++j) running[j] += b[j];
      }
      out.push_back(running);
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

  // Pixel p's contribution (1 and its terms inside the region, zeros outside) into `out`.
  void PixelSums(int p, double* out) const {
    const cv::Point at = a_.ImagePoint(p);
    if (!region_.contains(at)) {
      std::fill(out, out + width_, 0.0);
      return;
    }
    out[0] = 1.0;
    for (std::size_t j = 0; j < terms_.size(); ++j) {
      const cv::Mat& t = terms_[j];
      out[j + 1] = t.type() == CV_8UC1 ? (t.ptr<uchar>(at.y)[at.x] != 0 ? 1.0 : 0.0)
                                       : t.ptr<double>(at.y)[at.x];
    }
  }

  // A small root's sums into `out`: its record's, or for a single pixel its contribution.
  void CopySums(int root, double* out) const {
    const int r = record_[static_cast<std::size_t>(root)];
    if (r < 0) {
      PixelSums(root, out);
      return;
    }
    const double* k = records_.data() + static_cast<std::size_t>(r) * width_;
    std::copy(k, k + width_, out);
  }

  // The root's record, made (holding its pixel's contribution) if it is a single pixel. Valid
  // until the next record is made.
  double* EnsureRecord(int root) {
    int& r = record_[static_cast<std::size_t>(root)];
    if (r < 0) {
      if (!free_.empty()) {
        r = free_.back();
        free_.pop_back();
      } else {
        r = static_cast<int>(records_.size() / width_);
        records_.resize(records_.size() + width_);
      }
      PixelSums(root, records_.data() + static_cast<std::size_t>(r) * width_);
    }
    return records_.data() + static_cast<std::size_t>(r) * width_;
  }

  void FreeRecord(int root) {
    int& r = record_[static_cast<std::size_t>(root)];
    if (r >= 0) free_.push_back(r);
    r = -1;
  }

  // by_size_[size] += sign * sums.
  void Bucket(int size, const double* sums, double sign) {
    double* b = by_size_.data() + static_cast<std::size_t>(size) * width_;
    for (std::size_t j = 0; j < width_; ++j) b[j] += sign * sums[j];
  }

  // Adds pixel p and joins it with its neighbours' components in one step, so that a pixel that
  // lands in a component larger than every window (most pixels of a textured scene) costs no
  // sums at all: only the small components it absorbs leave their sizes' sums.
  void Add(int p) {
    const std::size_t i = static_cast<std::size_t>(p);
    parent_[i] = p;
    size_[i] = 1;
    // filterSpeckles' edges: 4-neighbours, both kept, values within speckleRange. The border
    // of the layout is never kept.
    int roots[4];
    int n = 0;
    const short v = a_.value[i];
    for (const int q : {p - 1, p + 1, p - a_.stride, p + a_.stride}) {
      if (parent_[static_cast<std::size_t>(q)] < 0 ||
          std::abs(v - a_.value[static_cast<std::size_t>(q)]) > range_) {
        continue;
      }
      const int r = Find(q);
      if (std::find(roots, roots + n, r) == roots + n) roots[n++] = r;
    }
    int total = 1;
    int big = p;  // The new root: the largest component's (union by size).
    for (int k = 0; k < n; ++k) {
      total += size_[static_cast<std::size_t>(roots[k])];
      if (big == p || size_[static_cast<std::size_t>(roots[k])] > size_[static_cast<std::size_t>(big)]) {
        big = roots[k];
      }
    }
    if (total <= largest_) {
      // Still small: one record holds the merged sums, in the bucket of its new size.
      double* merged = EnsureRecord(big);  // No record is made below: it stays valid.
      if (big != p) {
        Bucket(size_[static_cast<std::size_t>(big)], merged, -1.0);
        for (int k = 0; k < n; ++k) {
          if (roots[k] == big) continue;
          CopySums(roots[k], other_.data());
          Bucket(size_[static_cast<std::size_t>(roots[k])], other_.data(), -1.0);
          for (std::size_t j = 0; j < width_; ++j) merged[j] += other_[j];
          FreeRecord(roots[k]);
        }
        PixelSums(p, other_.data());
        for (std::size_t j = 0; j < width_; ++j) merged[j] += other_[j];
      }
      Bucket(total, merged, 1.0);
    } else {
      // Larger than every window: the small parts leave their sizes' sums; nothing is kept.
      for (int k = 0; k < n; ++k) {
        const int r = roots[k];
        if (size_[static_cast<std::size_t>(r)] <= largest_) {
          CopySums(r, other_.data());
          Bucket(size_[static_cast<std::size_t>(r)], other_.data(), -1.0);
        }
        FreeRecord(r);
      }
    }
    for (int k = 0; k < n; ++k) {
      if (roots[k] != big) parent_[static_cast<std::size_t>(roots[k])] = big;
    }
    if (big != p) parent_[i] = big;
    size_[static_cast<std::size_t>(big)] = total;
  }

  const AreaPixels& a_;
  const cv::Rect region_;
  const std::vector<cv::Mat>& terms_;
  const int range_;
  const std::vector<int> windows_;  // Increasing, each >= 1.
  const int largest_;               // The largest window, 0 for none.
  const std::size_t width_;         // Of a sums row: count, then the terms.
  int next_pixel_ = 0;              // Position in a_.order of the next pixel to consider.
  std::vector<int> parent_;         // -1: not kept (yet).
  std::vector<int> size_;           // At roots.
  // At roots of components of 2..largest_ pixels: their sums' record; -1 otherwise.
  std::vector<int> record_;
  std::vector<double> records_;  // [record][width_].
  std::vector<int> free_;        // Records no longer used.
  std::vector<double> by_size_;  // [size 0..largest_][width_]: the small components' sums.
  std::vector<double> other_;  // A scratch row: a component's sums on their way into another's.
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
  std::map<int, std::vector<std::size_t>> by_threshold;  // Keyed by the rejected pixels' count.
  for (std::size_t k = 0; k < points.size(); ++k) {
    if (!Filters(points[k])) continue;
    by_threshold[pixels.below[static_cast<std::size_t>(points[k].texture_threshold)]].push_back(k);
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
      SpecklePass pass(pixels, region, terms, range, std::move(windows));
      std::vector<std::vector<double>> removed;
      int removed_at = -1;  // The uniquenessRatio `removed` was summed at.
      for (std::size_t k : members) {
        const BmParams& p = points[k];
        if (p.uniqueness_ratio != removed_at) {
          pass.AddUpTo(pixels.first_below[static_cast<std::size_t>(
                           std::min(p.uniqueness_ratio, kRatioCells - 1))],
                       threshold);
          removed = pass.Removed();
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
