#include "scenes/synthetic_render.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace stereoloop::scenes {
namespace {

// A small 3-vector: cv::Vec3d's generic operators are several times slower in this inner loop.
struct Vec3 {
  double x = 0.0, y = 0.0, z = 0.0;
  Vec3() = default;
  constexpr Vec3(double a, double b, double c) : x(a), y(b), z(c) {}
  double operator[](int k) const { return k == 0 ? x : (k == 1 ? y : z); }
  double& operator[](int k) { return k == 0 ? x : (k == 1 ? y : z); }
  double dot(const Vec3& o) const { return x * o.x + y * o.y + z * o.z; }
  Vec3 cross(const Vec3& o) const {
    return {y * o.z - z * o.y, z * o.x - x * o.z, x * o.y - y * o.x};
  }
};
inline Vec3 operator+(const Vec3& a, const Vec3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Vec3 operator-(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec3 operator-(const Vec3& a) { return {-a.x, -a.y, -a.z}; }
inline Vec3 operator*(const Vec3& a, double s) { return {a.x * s, a.y * s, a.z * s}; }
inline Vec3 operator*(double s, const Vec3& a) { return a * s; }
inline Vec3 Normalize(const Vec3& a) { return a * (1.0 / std::sqrt(a.dot(a))); }

constexpr double kInf = std::numeric_limits<double>::infinity();
// Rays start this far beyond their origin [m] so a surface never re-hits itself.
constexpr double kRayEpsilon = 1e-9;
// A point is hidden from the right camera if something is hit this much before it [m].
constexpr double kOcclusionEpsilon = 1e-6;

// ---- texture -----------------------------------------------------------------------------

// 2-D value noise over a 256 x 256 lattice of seeded random values in [-1, 1], bilinearly
// interpolated with a smoothstep fade. The lattice repeats every 256 cells (1.5 m on the objects,
// over 600 px), far beyond any disparity search range.
class ValueNoise {
 public:
  static constexpr int kBits = 8;
  static constexpr int kSize = 1 << kBits;
  static constexpr int kMask = kSize - 1;

  explicit ValueNoise(std::uint32_t seed) : table_(kSize * kSize) {
    std::mt19937 rng(seed);
    // Take the top 24 bits ourselves: std::uniform_real_distribution differs between standard
    // libraries, and the scene must be the same everywhere for a seed.
    for (float& v : table_) v = static_cast<float>((rng() >> 8) * (2.0 / 16777215.0) - 1.0);
  }

  // Coordinates in lattice cells; |x|, |y| < 2^31.
  float operator()(double x, double y) const {
    const int fx = Floor(x), fy = Floor(y);
    const float tx = Fade(static_cast<float>(x - fx));
    const float ty = Fade(static_cast<float>(y - fy));
    const int ix = fx & kMask, iy = fy & kMask;
    const int jx = (ix + 1) & kMask, jy = (iy + 1) & kMask;
    const float* row0 = &table_[iy << kBits];
    const float* row1 = &table_[jy << kBits];
    return Lerp(Lerp(row0[ix], row0[jx], tx), Lerp(row1[ix], row1[jx], tx), ty);
  }

 private:
  // std::floor is a library call on baseline x86-64; this is the hot loop.
  static int Floor(double v) {
    const int i = static_cast<int>(v);
    return v < i ? i - 1 : i;
  }
  static float Fade(float t) { return t * t * (3.0f - 2.0f * t); }
  static float Lerp(float a, float b, float t) { return a + (b - a) * t; }
  std::vector<float> table_;
};

// Octaves: spacing multipliers and amplitudes. The finest octave sets the feature size; coarser
// ones add the low-frequency variation real surfaces have.
constexpr int kOctaves = 3;
constexpr std::array<double, kOctaves> kOctaveFrequency = {1.0, 1.0 / 2.3, 1.0 / 5.3};
constexpr std::array<double, kOctaves> kOctaveAmplitude = {1.0, 0.7, 0.5};
constexpr double kNoiseNormalisation = 1.0 / (1.0 + 0.7 + 0.5);
// Relative texture contrast: intensity = albedo · shade · (1 + kContrast · noise).
constexpr double kContrast = 1.1;

// ---- geometry ----------------------------------------------------------------------------

enum class Shape { kPlane, kRect, kBox, kSphere, kCylinder };

struct Primitive {
  Shape shape = Shape::kPlane;
  // kPlane: n·P = c. kRect: p0 + a·e1 + b·e2, a, b in [0, 1], e1 ⟂ e2, normal n.
  Vec3 n, p0, e1, e2;
  double c = 0.0;
  Vec3 lo, hi;  // kBox: axis-aligned corners.
  Vec3 centre;  // kSphere; kCylinder uses centre.x, centre.z (axis along Y).
  double radius = 0.0;
  double y0 = 0.0, y1 = 0.0;  // kCylinder: extent along Y.
  // Surface: mean grey level and the finest texture spacing [m].
  double albedo = 128.0;
  double spacing_m = 0.006;
  Vec3 texture_offset;  // Decorrelates the texture of different objects.
};

struct Hit {
  double t = kInf;  // Ray parameter; with direction.z = 1 and origin.z = 0 it is the depth Z.
  Vec3 normal;      // Unit, facing the ray.
  int primitive = -1;
};

Vec3 Facing(const Vec3& n, const Vec3& dir) { return n.dot(dir) > 0.0 ? -n : n; }

void IntersectPlaneLike(const Primitive& p, const Vec3& o, const Vec3& d, int index, Hit* hit) {
  const double denom = p.n.dot(d);
  if (std::abs(denom) < 1e-15) return;
  const double t =
      p.shape == Shape::kPlane ? (p.c - p.n.dot(o)) / denom : p.n.dot(p.p0 - o) / denom;
  if (!(t > kRayEpsilon) || t >= hit->t) return;
  if (p.shape == Shape::kRect) {
    const Vec3 q = o + t * d - p.p0;
    const double a = q.dot(p.e1) / p.e1.dot(p.e1);
    const double b = q.dot(p.e2) / p.e2.dot(p.e2);
    if (a < 0.0 || a > 1.0 || b < 0.0 || b > 1.0) return;
  }
  *hit = {t, Facing(p.n, d), index};
}

void IntersectBox(const Primitive& p, const Vec3& o, const Vec3& d, int index, Hit* hit) {
  double t_near = -kInf, t_far = kInf;
  int axis = -1;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-15) {
      if (o[k] < p.lo[k] || o[k] > p.hi[k]) return;
      continue;
    }
    double t0 = (p.lo[k] - o[k]) / d[k], t1 = (p.hi[k] - o[k]) / d[k];
    if (t0 > t1) std::swap(t0, t1);
    if (t0 > t_near) {
      t_near = t0;
      axis = k;
    }
    t_far = std::min(t_far, t1);
    if (t_near > t_far) return;
  }
  if (axis < 0 || !(t_near > kRayEpsilon) || t_near >= hit->t) return;
  Vec3 n(0, 0, 0);
  n[axis] = d[axis] > 0.0 ? -1.0 : 1.0;
  *hit = {t_near, n, index};
}

void IntersectSphere(const Primitive& p, const Vec3& o, const Vec3& d, int index, Hit* hit) {
  const Vec3 oc = o - p.centre;
  const double a = d.dot(d), b = 2.0 * d.dot(oc), c = oc.dot(oc) - p.radius * p.radius;
  const double disc = b * b - 4.0 * a * c;
  if (disc < 0.0) return;
  const double t = (-b - std::sqrt(disc)) / (2.0 * a);
  if (!(t > kRayEpsilon) || t >= hit->t) return;
  const Vec3 n = (o + t * d - p.centre) * (1.0 / p.radius);
  *hit = {t, n, index};
}

void IntersectCylinder(const Primitive& p, const Vec3& o, const Vec3& d, int index, Hit* hit) {
  // Side: (x - cx)^2 + (z - cz)^2 = r^2 with y0 <= y <= y1.
  const double ox = o[0] - p.centre[0], oz = o[2] - p.centre[2];
  const double a = d[0] * d[0] + d[2] * d[2];
  const double b = 2.0 * (ox * d[0] + oz * d[2]);
  const double c = ox * ox + oz * oz - p.radius * p.radius;
  const double disc = b * b - 4.0 * a * c;
  if (a > 1e-15 && disc >= 0.0) {
    const double t = (-b - std::sqrt(disc)) / (2.0 * a);
    const double y = o[1] + t * d[1];
    if (t > kRayEpsilon && t < hit->t && y >= p.y0 && y <= p.y1) {
      const Vec3 n((ox + t * d[0]) / p.radius, 0.0, (oz + t * d[2]) / p.radius);
      *hit = {t, n, index};
    }
  }
  // Caps.
  if (std::abs(d[1]) < 1e-15) return;
  for (const double yc : {p.y0, p.y1}) {
    const double t = (yc - o[1]) / d[1];
    if (!(t > kRayEpsilon) || t >= hit->t) continue;
    const double x = ox + t * d[0], z = oz + t * d[2];
    if (x * x + z * z > p.radius * p.radius) continue;
    *hit = {t, Vec3(0.0, d[1] > 0.0 ? -1.0 : 1.0, 0.0), index};
  }
}

// Where a primitive can appear in a view [px], padded so that every sub-pixel ray of a pixel
// inside is covered. Rays outside skip the primitive: most rays meet only the background.
struct ScreenBounds {
  double x0 = -kInf, x1 = kInf, y0 = -kInf, y1 = kInf;
  bool Contains(double u, double v) const { return u >= x0 && u <= x1 && v >= y0 && v <= y1; }
};

// The pinhole both views share; the right view's centre is at (baseline, 0, 0).
struct Pinhole {
  double f, cx, cy, baseline;
};

class Scene {
 public:
  Scene(int objects, std::uint32_t seed, const Pinhole& camera) : noise_(seed) {
    std::mt19937 rng(seed ^ 0x9e3779b9u);
    const auto offset = [&] {
      const auto u = [&] { return (rng() >> 8) * (64.0 / 16777215.0); };
      // One draw per statement: the order in which a call's arguments are evaluated is
      // unspecified (GCC goes right to left, clang left to right), and Vec3(u(), u(), u()) made
      // the scene differ between compilers. This is GCC's order, so the scene stays as it was.
      const double z = u();
      const double y = u();
      const double x = u();
      return Vec3(x, y, z);
    };
    for (int k = 0; k < kOctaves; ++k) octave_offset_[k] = offset();

    // Background: Z = 2.25 + 0.10·X - 0.12·Y, i.e. 1.97..2.56 m over the default view.
    Primitive background;
    background.shape = Shape::kPlane;
    background.n = Normalize(Vec3(-0.10, 0.12, 1.0));
    background.c = 2.25 / std::sqrt(0.10 * 0.10 + 0.12 * 0.12 + 1.0);
    background.albedo = 118.0;
    background.spacing_m = 0.011;  // ~2.4 px at Z = 2.25 m, f = 500 px.
    primitives_.push_back(background);

    std::vector<Primitive> all;
    Primitive box;  // Front face at Z = 1.18 m; its left side face is seen too.
    box.shape = Shape::kBox;
    box.lo = Vec3(0.18, 0.02, 1.18);
    box.hi = Vec3(0.46, 0.30, 1.36);
    box.albedo = 138.0;
    all.push_back(box);

    Primitive sphere;  // Nearest point Z = 1.05 m: the largest disparity of the scene.
    sphere.shape = Shape::kSphere;
    sphere.centre = Vec3(-0.05, -0.12, 1.22);
    sphere.radius = 0.17;
    sphere.albedo = 130.0;
    all.push_back(sphere);

    Primitive patch;  // Fronto-parallel at Z = 1.45 m.
    patch.shape = Shape::kRect;
    patch.p0 = Vec3(-0.62, -0.38, 1.45);
    patch.e1 = Vec3(0.32, 0.0, 0.0);
    patch.e2 = Vec3(0.0, 0.33, 0.0);
    patch.n = Vec3(0.0, 0.0, -1.0);
    patch.albedo = 112.0;
    all.push_back(patch);

    Primitive cylinder;  // Vertical, front at Z = 1.05 m, with caps.
    cylinder.shape = Shape::kCylinder;
    cylinder.centre = Vec3(-0.38, 0.0, 1.12);
    cylinder.radius = 0.07;
    cylinder.y0 = 0.05;
    cylinder.y1 = 0.42;
    cylinder.albedo = 124.0;
    all.push_back(cylinder);

    Primitive slanted;  // Turned about the vertical axis: Z from 1.30 to 1.50 m across it.
    slanted.shape = Shape::kRect;
    slanted.p0 = Vec3(0.30, -0.40, 1.30);
    slanted.e1 = Vec3(0.32, 0.0, 0.20);
    slanted.e2 = Vec3(0.0, 0.28, 0.0);
    slanted.n = Normalize(slanted.e1.cross(slanted.e2));
    slanted.albedo = 134.0;
    all.push_back(slanted);

    for (int i = 0; i < objects && i < static_cast<int>(all.size()); ++i) {
      all[i].spacing_m = 0.006;  // ~2.5 px at Z = 1.2 m, f = 500 px.
      primitives_.push_back(all[i]);
    }
    for (auto& p : primitives_) p.texture_offset = offset();
    for (const auto& p : primitives_) bounds_.push_back(Bounds(p, camera));
  }

  // The nearest hit before t_max of the ray o + t·d, which is the ray of pixel (u, v) of `view`
  // (0 left, 1 right).
  Hit Cast(const Vec3& o, const Vec3& d, int view, double u, double v, double t_max = kInf) const {
    Hit hit;
    hit.t = t_max;
    for (int i = 0; i < static_cast<int>(primitives_.size()); ++i) {
      if (!bounds_[i][view].Contains(u, v)) continue;
      const Primitive& p = primitives_[i];
      switch (p.shape) {
        case Shape::kPlane:
        case Shape::kRect:
          IntersectPlaneLike(p, o, d, i, &hit);
          break;
        case Shape::kBox:
          IntersectBox(p, o, d, i, &hit);
          break;
        case Shape::kSphere:
          IntersectSphere(p, o, d, i, &hit);
          break;
        case Shape::kCylinder:
          IntersectCylinder(p, o, d, i, &hit);
          break;
      }
    }
    return hit;
  }

  // Grey level of the surface point, independent of the viewpoint (Lambertian). The texture is
  // 2-D noise on the point's projection along the normal's dominant axis ("triplanar"): it
  // depends only on the surface point, so both views see the same values.
  float Radiance(const Hit& hit, const Vec3& point) const {
    const Primitive& p = primitives_[hit.primitive];
    const Vec3 q = point * (1.0 / p.spacing_m) + p.texture_offset;
    const double ax = std::abs(hit.normal.x), ay = std::abs(hit.normal.y);
    const double az = std::abs(hit.normal.z);
    const double s = az >= ax && az >= ay ? q.x : q.z;
    const double t = az >= ax && az >= ay ? q.y : (ax >= ay ? q.y : q.x);
    double n = 0.0;
    for (int k = 0; k < kOctaves; ++k) {
      n += kOctaveAmplitude[k] * noise_(s * kOctaveFrequency[k] + octave_offset_[k].x,
                                        t * kOctaveFrequency[k] + octave_offset_[k].y);
    }
    n *= kNoiseNormalisation;
    const double shade = 0.7 + 0.3 * std::max(0.0, hit.normal.dot(light_));
    return static_cast<float>(std::clamp(p.albedo * shade * (1.0 + kContrast * n), 0.0, 255.0));
  }

 private:
  // Image bounds of a primitive in both views: the projection of its axis-aligned bounding box's
  // corners (all in front of the cameras), whose convex hull contains the primitive's image.
  static std::array<ScreenBounds, 2> Bounds(const Primitive& p, const Pinhole& camera) {
    Vec3 lo, hi;
    switch (p.shape) {
      case Shape::kPlane:
        return {};  // Unbounded: always tested.
      case Shape::kRect: {
        const Vec3 c[] = {p.p0, p.p0 + p.e1, p.p0 + p.e2, p.p0 + p.e1 + p.e2};
        lo = hi = c[0];
        for (const Vec3& q : c) {
          for (int k = 0; k < 3; ++k) {
            lo[k] = std::min(lo[k], q[k]);
            hi[k] = std::max(hi[k], q[k]);
          }
        }
        break;
      }
      case Shape::kBox:
        lo = p.lo;
        hi = p.hi;
        break;
      case Shape::kSphere:
        lo = p.centre - Vec3(p.radius, p.radius, p.radius);
        hi = p.centre + Vec3(p.radius, p.radius, p.radius);
        break;
      case Shape::kCylinder:
        lo = Vec3(p.centre.x - p.radius, p.y0, p.centre.z - p.radius);
        hi = Vec3(p.centre.x + p.radius, p.y1, p.centre.z + p.radius);
        break;
    }
    std::array<ScreenBounds, 2> result;
    for (int view = 0; view < 2; ++view) {
      const double ox = view == 0 ? 0.0 : camera.baseline;
      ScreenBounds b{kInf, -kInf, kInf, -kInf};
      for (int corner = 0; corner < 8; ++corner) {
        const Vec3 q((corner & 1) ? hi.x : lo.x, (corner & 2) ? hi.y : lo.y,
                     (corner & 4) ? hi.z : lo.z);
        const double u = camera.f * (q.x - ox) / q.z + camera.cx;
        const double v = camera.f * q.y / q.z + camera.cy;
        b = {std::min(b.x0, u), std::max(b.x1, u), std::min(b.y0, v), std::max(b.y1, v)};
      }
      constexpr double kPad = 1.0;  // [px] covers sub-pixel offsets of up to half a pixel.
      result[view] = {b.x0 - kPad, b.x1 + kPad, b.y0 - kPad, b.y1 + kPad};
    }
    return result;
  }

  ValueNoise noise_;
  const Vec3 light_ = Normalize(Vec3(-0.3, -0.5, -1.0));  // Towards the light: up, left, behind.
  std::vector<std::array<ScreenBounds, 2>> bounds_;
  std::array<Vec3, kOctaves> octave_offset_;
  std::vector<Primitive> primitives_;
};

}  // namespace

SyntheticRendering RenderSyntheticScene(const SyntheticOptions& options) {
  const int w = options.width, h = options.height;
  SyntheticRendering out;
  out.camera.focal_px = options.Focal();
  out.camera.baseline_m = options.baseline_m;
  out.camera.cx = (w - 1) / 2.0;
  out.camera.cy = (h - 1) / 2.0;
  const double f = out.camera.focal_px, b = out.camera.baseline_m;
  const double cx = out.camera.cx, cy = out.camera.cy;

  const Scene scene(options.objects, options.seed, Pinhole{f, cx, cy, b});
  out.left_radiance.create(h, w, CV_32FC1);
  out.right_radiance.create(h, w, CV_32FC1);
  out.disparity.create(h, w, CV_32FC1);
  out.valid.create(h, w, CV_8UC1);
  out.nonoccluded.create(h, w, CV_8UC1);

  const int n = options.supersample;
  const Vec3 left_origin(0.0, 0.0, 0.0), right_origin(b, 0.0, 0.0);
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 8), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y < rows.end(); ++y) {
      float* left = out.left_radiance.ptr<float>(y);
      float* right = out.right_radiance.ptr<float>(y);
      float* disparity = out.disparity.ptr<float>(y);
      uchar* valid = out.valid.ptr<uchar>(y);
      uchar* nonocc = out.nonoccluded.ptr<uchar>(y);
      for (int x = 0; x < w; ++x) {
        // Both views: n x n rays spread evenly over the pixel, averaged.
        for (int view = 0; view < 2; ++view) {
          const Vec3& origin = view == 0 ? left_origin : right_origin;
          double sum = 0.0;
          for (int sy = 0; sy < n; ++sy) {
            for (int sx = 0; sx < n; ++sx) {
              const double u = x + (sx + 0.5) / n - 0.5, v = y + (sy + 0.5) / n - 0.5;
              // The right camera's pixel u looks along ((u - cx) / f, ...) from its own centre.
              const Vec3 dir((u - cx) / f, (v - cy) / f, 1.0);
              const Hit hit = scene.Cast(origin, dir, view, u, v);
              if (hit.primitive >= 0) sum += scene.Radiance(hit, origin + hit.t * dir);
            }
          }
          (view == 0 ? left : right)[x] = static_cast<float>(sum / (n * n));
        }

        // Exact GT at the pixel centre: d = f·B / Z, non-occluded if the right camera sees the
        // same point first and it falls inside the right image.
        const Vec3 dir((x - cx) / f, (y - cy) / f, 1.0);
        const Hit hit = scene.Cast(left_origin, dir, 0, x, y);
        if (hit.primitive < 0) {
          disparity[x] = 0.0f;
          valid[x] = 0;
          nonocc[x] = 0;
          continue;
        }
        const double z = hit.t;
        const double d = f * b / z;
        disparity[x] = static_cast<float>(d);
        valid[x] = 255;
        const Vec3 point = hit.t * dir;
        const Vec3 to_point = (point - right_origin) * (1.0 / z);  // z-component 1: t = Z.
        const double xr = x - d;
        const Hit blocker = scene.Cast(right_origin, to_point, 1, xr, y, z - kOcclusionEpsilon);
        nonocc[x] = (blocker.primitive < 0 && xr >= 0.0 && xr <= w - 1) ? 255 : 0;
      }
    }
  });
  return out;
}

cv::Mat ApplyPhotometry(const cv::Mat& radiance, double gain, double gamma, double extra_gain,
                        double offset, double noise_sigma, std::uint64_t noise_seed) {
  cv::Mat v;
  radiance.convertTo(v, CV_32F, 1.0 / 255.0);
  if (gamma != 1.0) cv::pow(v, gamma, v);
  v.convertTo(v, CV_32F, 255.0 * gain * extra_gain, offset);
  if (noise_sigma > 0.0) {
    cv::Mat noise(v.size(), CV_32F);
    cv::RNG rng(noise_seed);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, noise_sigma);
    v += noise;
  }
  cv::Mat out;
  v.convertTo(out, CV_8U);  // Rounds and saturates to 0..255.
  return out;
}

}  // namespace stereoloop::scenes
