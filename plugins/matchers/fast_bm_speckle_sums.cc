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
  int stride = 0;
  std::vector<short> value;     // The search's 16-bit disparity.
  std::vector<ushort> texture;  // The texture sum.
  // [index][0]: 1 inside the region, else 0; [index][1 + j]: term j there (0 outside the
  // region), so that a pixel's contribution to a point's sums is one row, read without branches.
  std::vector<double> contribution;
  std::size_t width = 0;  // Of a contribution row: the terms + 1.
  // Pixel indices by rejecting-ratio cell, largest first: the order pixels join as the
  // uniquenessRatio falls. first_below[u]: where the pixels of cell <= u begin, so that the
  // pixels kept at u (ratio > u) are order[0, first_below[u]).
  std::vector<int> order;
  std::vector<int> first_below;
};

AreaPixels ReadArea(const SearchResult& search, const cv::Rect& area, const cv::Rect& region,
                    const std::vector<cv::Mat>& terms) {
  AreaPixels a;
  a.stride = area.width + 2;
  a.width = terms.size() + 1;
  const std::size_t n = static_cast<std::size_t>(a.stride) * (area.height + 2);
  a.value.assign(n, 0);
  a.texture.assign(n, 0);
  a.contribution.assign(n * a.width, 0.0);
  std::vector<uchar> cell(n, 0);
  std::vector<int> count(kRatioCells, 0);
  for (int y = 0; y < area.height; ++y) {
    const int iy = area.y + y;
    const short* v = search.disparity16.ptr<short>(iy) + area.x;
    const ushort* t = search.texture.ptr<ushort>(iy) + area.x;
    const uchar* r = search.rejecting_ratio.ptr<uchar>(iy) + area.x;
    for (int x = 0; x < area.width; ++x) {
      const std::size_t i = static_cast<std::size_t>(y + 1) * a.stride + x + 1;
      a.value[i] = v[x];
      a.texture[i] = t[x];
      cell[i] = static_cast<uchar>(std::min<int>(r[x], kRatioCells - 1));
      ++count[cell[i]];
      const int ix = area.x + x;
      if (!region.contains(cv::Point(ix, iy))) continue;
      double* c = a.contribution.data() + i * a.width;
      c[0] = 1.0;
      for (std::size_t j = 0; j < terms.size(); ++j) {
        const cv::Mat& term = terms[j];
        c[j + 1] = term.type() == CV_8UC1 ? (term.ptr<uchar>(iy)[ix] != 0 ? 1.0 : 0.0)
                                          : term.ptr<double>(iy)[ix];
      }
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

// One pass for one textureThreshold: the union-find over the pixels kept so far, with each
// root's size (what the filter counts, inside or outside the region) and its component's sums
// (count and terms over the region). A component of one pixel reads the pixel's contribution
// row; a larger one has a record of its own, from a pool, so that a pass writes sums only for
// the components that grow.
class SpecklePass {
 public:
  SpecklePass(const AreaPixels& a, int range, std::vector<int> windows)
      : a_(a), range_(range), windows_(std::move(windows)), width_(a.width) {
    const std::size_t n = a.value.size();
    parent_.assign(n, -1);
    size_.assign(n, 0);
    record_.assign(n, -1);
    total_.assign(width_, 0.0);
    large_.assign(windows_.size() * width_, 0.0);
  }

  // Adds the pixels order[next, end) whose texture reaches `threshold`.
  void AddUpTo(int end, int threshold) {
    for (; next_ < end; ++next_) {
      const int p = a_.order[static_cast<std::size_t>(next_)];
      if (a_.texture[static_cast<std::size_t>(p)] >= threshold) Add(p);
    }
  }

  // The kept pixels' sums (count first) at window W: those in components larger than W (all
  // of them for W = 0, no filter).
  std::vector<double> Kept(int window) const {
    if (window <= 0) return total_;
    const std::size_t w = static_cast<std::size_t>(
        std::lower_bound(windows_.begin(), windows_.end(), window) - windows_.begin());
    return std::vector<double>(large_.begin() + static_cast<std::ptrdiff_t>(w * width_),
                               large_.begin() + static_cast<std::ptrdiff_t>((w + 1) * width_));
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

  double* Record(int r) { return records_.data() + static_cast<std::size_t>(r) * width_; }
  const double* Sums(int root) {
    const int r = record_[static_cast<std::size_t>(root)];
    return r >= 0 ? Record(r) : a_.contribution.data() + static_cast<std::size_t>(root) * width_;
  }

  void Union(int p, int q) {
    int rp = Find(p), rq = Find(q);
    if (rp == rq) return;
    int sp = size_[static_cast<std::size_t>(rp)], sq = size_[static_cast<std::size_t>(rq)];
    if (sp < sq) {
      std::swap(rp, rq);
      std::swap(sp, sq);
    }
    // The merged component's record: rp's, or a new one holding rp's sums.
    if (record_[static_cast<std::size_t>(rp)] < 0) {
      int r;
      if (!free_.empty()) {
        r = free_.back();
        free_.pop_back();
      } else {
        r = static_cast<int>(records_.size() / width_);
        records_.resize(records_.size() + width_);
      }
      const double* own = a_.contribution.data() + static_cast<std::size_t>(rp) * width_;
      std::copy(own, own + width_, Record(r));
      record_[static_cast<std::size_t>(rp)] = r;
    }
    double* kp = Record(record_[static_cast<std::size_t>(rp)]);
    const double* kq = Sums(rq);
    // The windows the merged component is larger than: a part at most that large joins their
    // sums now (both parts when both were small; neither when both were already large).
    for (std::size_t w = 0; w < windows_.size(); ++w) {
      const int window = windows_[w];
      if (sp + sq <= window) break;  // Larger windows follow: the merged is small for them too.
      if (sq > window) continue;     // Both parts were larger already.
      double* out = large_.data() + w * width_;
      if (sp <= window) {
        for (std::size_t j = 0; j < width_; ++j) out[j] += kp[j] + kq[j];
      } else {
        for (std::size_t j = 0; j < width_; ++j) out[j] += kq[j];
      }
    }
    for (std::size_t j = 0; j < width_; ++j) kp[j] += kq[j];
    if (record_[static_cast<std::size_t>(rq)] >= 0) free_.push_back(record_[static_cast<std::size_t>(rq)]);
    parent_[static_cast<std::size_t>(rq)] = rp;
    size_[static_cast<std::size_t>(rp)] = sp + sq;
  }

  void Add(int p) {
    const std::size_t i = static_cast<std::size_t>(p);
    parent_[i] = p;
    size_[i] = 1;
    const double* own = a_.contribution.data() + i * width_;
    // A pixel alone is no larger than any window (each >= 1): it joins no window's sums yet.
    for (std::size_t j = 0; j < width_; ++j) total_[j] += own[j];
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
  const std::size_t width_;         // Of a sums row: count, then the terms.
  int next_ = 0;  // Position in a_.order of the next pixel to consider.
  std::vector<int> parent_;  // -1: not kept (yet).
  std::vector<int> size_;    // At roots.
  std::vector<int> record_;  // At roots: the component's record, -1 for a single pixel.
  std::vector<double> records_;  // [record][width_].
  std::vector<int> free_;        // Records of components merged into others.
  std::vector<double> total_;    // Every kept pixel's sums.
  std::vector<double> large_;    // [window][width_]: the kept pixels in components > window.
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

ValidSums SpeckleSums(const SearchResult& search, const std::vector<BmParams>& points,
                      const cv::Rect& area, const cv::Rect& region,
                      const std::vector<cv::Mat>& terms) {
  ValidSums out;
  out.count.assign(points.size(), 0.0);
  out.sums.assign(points.size(), std::vector<double>(terms.size(), 0.0));
  if (area.area() <= 0) return out;
  const AreaPixels pixels = ReadArea(search, area, region, terms);
  int range = 0;
  for (const BmParams& p : points) {
    if (Filters(p)) range = p.speckle_range;
  }
  // The points by textureThreshold: one pass each.
  std::map<int, std::vector<std::size_t>> by_threshold;
  for (std::size_t k = 0; k < points.size(); ++k) {
    by_threshold[points[k].texture_threshold].push_back(k);
  }
  std::vector<std::pair<int, std::vector<std::size_t>>> groups(by_threshold.begin(),
                                                               by_threshold.end());
  tbb::this_task_arena::isolate([&] {
    tbb::parallel_for(std::size_t{0}, groups.size(), [&](std::size_t g) {
      const int threshold = groups[g].first;
      std::vector<std::size_t> members = groups[g].second;
      // Strictest uniquenessRatio first: the kept pixels only grow.
      std::sort(members.begin(), members.end(), [&](std::size_t i, std::size_t j) {
        return points[i].uniqueness_ratio > points[j].uniqueness_ratio;
      });
      std::vector<int> windows;
      for (std::size_t k : members) {
        if (Filters(points[k])) windows.push_back(points[k].speckle_window_size);
      }
      std::sort(windows.begin(), windows.end());
      windows.erase(std::unique(windows.begin(), windows.end()), windows.end());
      SpecklePass pass(pixels, range, std::move(windows));
      for (std::size_t k : members) {
        const BmParams& p = points[k];
        pass.AddUpTo(pixels.first_below[static_cast<std::size_t>(
                         std::min(p.uniqueness_ratio, kRatioCells - 1))],
                     threshold);
        const std::vector<double> kept = pass.Kept(Filters(p) ? p.speckle_window_size : 0);
        out.count[k] = kept[0];
        out.sums[k].assign(kept.begin() + 1, kept.end());
      }
    });
  });
  return out;
}

}  // namespace stereoloop::matchers::fast_bm
