#include "nfp/acquisition/tracer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "nfp/core/error.h"
#include "nfp/core/grid.h"

namespace nfp::acquisition {
namespace {

constexpr double kPi = std::numbers::pi;
// Hits closer than this are the surface the ray left: scenes are in metres
// with features (louver blades) no thinner than a tenth of a millimetre.
constexpr double kRayEpsilon_m = 1e-9;
// New rays start this far off the surface on the side they leave by, well
// above double rounding at scene scale (1e-16 * 10 m) and well below 0.1 mm.
constexpr double kSurfaceOffset_m = 1e-7;
// Shadow rays stop this short of the light sample so the light itself never
// occludes its own sample.
constexpr double kShadowMargin_m = 1e-6;
constexpr int kMaxBounces = 64;
constexpr int kBvhLeafSize = 2;
// Russian roulette never keeps a path with probability above this, so every
// path ends even in a closed white room.
constexpr double kMaxSurvival = 0.95;

uint64_t SplitMix(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

double Luminance(const Eigen::Vector3d& rgb) { return nfp::Luminance(rgb.x(), rgb.y(), rgb.z()); }

// Orthonormal basis (x, y) around unit n (Duff et al., JCGT 2017).
void Basis(const Eigen::Vector3d& n, Eigen::Vector3d* x, Eigen::Vector3d* y) {
  const double sign = std::copysign(1.0, n.z());
  const double a = -1.0 / (sign + n.z());
  const double b = n.x() * n.y() * a;
  *x = {1.0 + sign * n.x() * n.x() * a, sign * b, -sign * n.x()};
  *y = {b, sign + n.y() * n.y() * a, -n.y()};
}

Eigen::Vector3d Around(const Eigen::Vector3d& n, double cos_t, double phi) {
  Eigen::Vector3d x, y;
  Basis(n, &x, &y);
  const double sin_t = std::sqrt(std::max(0.0, 1.0 - cos_t * cos_t));
  return (sin_t * std::cos(phi)) * x + (sin_t * std::sin(phi)) * y + cos_t * n;
}

Eigen::Vector3d Reflect(const Eigen::Vector3d& d, const Eigen::Vector3d& n) { return d - 2.0 * d.dot(n) * n; }

// Smallest root of a t^2 + 2 b t + c = 0 above kRayEpsilon_m and at most
// t_max, through both roots.
bool QuadraticHit(double a, double b, double c, double t_max, double* t, double* t_other) {
  const double disc = b * b - a * c;
  if (disc < 0.0 || a == 0.0) return false;
  const double s = std::sqrt(disc);
  // Numerically stable pair of roots.
  const double q = -(b + std::copysign(s, b));
  double t0 = q / a, t1 = (q != 0.0) ? c / q : t0;
  if (t0 > t1) std::swap(t0, t1);
  *t_other = t1;
  if (t0 > kRayEpsilon_m && t0 <= t_max) {
    *t = t0;
    return true;
  }
  *t_other = -1.0;
  if (t1 > kRayEpsilon_m && t1 <= t_max) {
    *t = t1;
    return true;
  }
  return false;
}

Eigen::AlignedBox3d Bounds(const Object& o) {
  Eigen::AlignedBox3d box;
  if (o.shape == ShapeKind::kSphere) {
    box.extend(o.center_m - Eigen::Vector3d::Constant(o.radius_m));
    box.extend(o.center_m + Eigen::Vector3d::Constant(o.radius_m));
    return box;
  }
  Eigen::Vector3d h;
  switch (o.shape) {
    case ShapeKind::kBox: h = o.half_size_m; break;
    case ShapeKind::kCylinder: h = {o.radius_m, o.radius_m, o.half_length_m}; break;
    case ShapeKind::kDisk: h = {o.radius_m, o.radius_m, 0.0}; break;
    default: h = {o.half_size_m.x(), o.half_size_m.y(), 0.0}; break;
  }
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d corner((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(), (i & 4) ? h.z() : -h.z());
    box.extend(o.center_m + o.world_from_local * corner);
  }
  // Flat shapes get a sliver of thickness so slab tests stay well defined.
  box.min().array() -= 1e-9;
  box.max().array() += 1e-9;
  return box;
}

bool RayHitsBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const Eigen::Vector3d& o,
                const Eigen::Vector3d& inv, double t_max) {
  double t0 = 0.0, t1 = t_max;
  for (int a = 0; a < 3; ++a) {
    double n = (lo[a] - o[a]) * inv[a];
    double f = (hi[a] - o[a]) * inv[a];
    if (std::isnan(n) || std::isnan(f)) continue;  // parallel and on a slab plane
    if (n > f) std::swap(n, f);
    t0 = std::max(t0, n);
    t1 = std::min(t1, f);
    if (t0 > t1) return false;
  }
  return true;
}

// What of a cylinder can face a point `from`: on the side, the arc of
// half-width acos(r / d) about the point's azimuth phi0 (d: its distance from
// the axis; a side point q faces it iff n(q).(from - q) > 0, i.e.
// d cos(phi - phi0) > r), and a cap iff the point is beyond its plane. Areas
// in m^2; all of it when nothing faces the point (inside the cylinder).
//
// Along the axis the side is sampled with density proportional to
// (h^2 + (z - z0)^2)^(-3/2), z0 the point's own axial coordinate and h its
// distance to the tangent lines, sqrt(d^2 - r^2): a diffuse point's
// irradiance from a long tube falls as the fourth power of that distance (the
// lamp's back plate, 17 mm above a 0.56 m tube), which uniform sampling
// along the tube turns into fireflies. G(t) = t / sqrt(h^2 + t^2) is the
// law's integral, so z = z0 + h g / sqrt(1 - g^2) with g uniform in
// [G(-L - z0), G(L - z0)].
struct CylinderView {
  double half_arc = 0.0, phi0 = 0.0;
  bool cap_low = false, cap_high = false;
  double side_area = 0.0, cap_area = 0.0, area = 0.0;
  bool axial = false;  // false: uniform along the axis
  double z0 = 0.0, h = 0.0, g_lo = -1.0, g_hi = 1.0, half_length = 0.0;

  double AxialZ(double u) const {
    if (!axial) return (2.0 * u - 1.0) * half_length;
    const double g = g_lo + u * (g_hi - g_lo);
    return std::clamp(z0 + h * g / std::sqrt(std::max(1e-300, 1.0 - g * g)), -half_length, half_length);
  }
  // The axial density at z relative to uniform (2 L times the density).
  double AxialFactor(double z) const {
    if (!axial) return 1.0;
    const double t2 = (z - z0) * (z - z0), q = h * h + t2;
    return 2.0 * half_length * h * h / (q * std::sqrt(q) * (g_hi - g_lo));
  }
};

CylinderView ViewCylinder(const Object& o, const Eigen::Vector3d& from) {
  const Eigen::Vector3d q = o.world_from_local.transpose() * (from - o.center_m);
  const double r = o.radius_m, d = std::hypot(q.x(), q.y()), length = 2.0 * o.half_length_m;
  CylinderView v;
  v.half_length = o.half_length_m;
  v.phi0 = std::atan2(q.y(), q.x());
  v.half_arc = d > r ? std::acos(r / d) : 0.0;
  v.cap_area = o.capped ? kPi * r * r : 0.0;
  v.cap_low = o.capped && q.z() < -o.half_length_m;
  v.cap_high = o.capped && q.z() > o.half_length_m;
  if (!(v.half_arc > 0.0) && !v.cap_low && !v.cap_high) {
    v.half_arc = kPi;
    v.cap_low = v.cap_high = o.capped;
  } else if (v.half_arc > 0.0) {
    v.h = std::sqrt(std::max(0.0, d * d - r * r));
    v.z0 = q.z();
    const auto big_g = [&](double t) { return t / std::sqrt(v.h * v.h + t * t); };
    v.g_lo = big_g(-o.half_length_m - v.z0);
    v.g_hi = big_g(o.half_length_m - v.z0);
    v.axial = v.h > 0.0 && v.g_hi - v.g_lo > 1e-12;
  }
  v.side_area = 2.0 * v.half_arc * r * length;
  v.area = v.side_area + v.cap_area * (int(v.cap_low) + int(v.cap_high));
  return v;
}

}  // namespace

Rng::Rng(uint64_t seed, uint64_t stream, uint64_t index)
    : state_(SplitMix(SplitMix(SplitMix(seed) ^ stream) ^ index)) {}

uint64_t Rng::NextU64() {
  state_ += 0x9e3779b97f4a7c15ULL;
  uint64_t z = state_;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

double Rng::Uniform() { return static_cast<double>(NextU64() >> 11) * 0x1.0p-53; }

void TracerOptions::Validate() const {
  auto check = [](int x, int lo, int hi, const char* field) {
    if (x < lo || x > hi) {
      throw Error({.field = field, .value = std::to_string(x),
                   .rule = "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]"});
    }
  };
  check(max_bounces, 0, kMaxBounces, "tracer.max_bounces");
  check(roulette_after, 0, kMaxBounces, "tracer.roulette_after");
  check(bvh_min_objects, 0, 1 << 30, "tracer.bvh_min_objects");
}

Tracer::Tracer(const Scene& scene, const TracerOptions& options) : scene_(scene), options_(options) {
  options_.Validate();
  bool reflective = false, scattering = false;
  std::vector<double> weights;
  for (size_t i = 0; i < scene_.objects.size(); ++i) {
    const Object& o = scene_.objects[i];
    NFP_CHECK(o.material >= 0 && o.material < static_cast<int>(scene_.materials.size()));
    const Material& m = scene_.materials[static_cast<size_t>(o.material)];
    if (m.kind == MaterialKind::kEmitter) {
      if (m.rgb.maxCoeff() > 0.0) {
        lights_.push_back(static_cast<int>(i));
        weights.push_back(o.area_m2() * std::max(Luminance(m.rgb), 1e-12));
      }
    } else if (m.rgb.maxCoeff() > 0.0) {
      reflective = true;
      scattering |= (m.kind != MaterialKind::kMirror);
    }
  }
  // Model only what the scene needs.
  max_bounces_ = reflective ? options_.max_bounces : 0;
  use_nee_ = options_.next_event && scattering && !lights_.empty() && max_bounces_ > 0;
  double total = 0.0;
  for (double w : weights) light_cdf_.push_back(total += w);
  for (double& c : light_cdf_) c /= total;
  light_pick_.assign(scene_.objects.size(), 0.0);
  for (size_t li = 0; li < lights_.size(); ++li) {
    light_pick_[static_cast<size_t>(lights_[li])] = light_cdf_[li] - (li > 0 ? light_cdf_[li - 1] : 0.0);
  }
  if (static_cast<int>(scene_.objects.size()) > options_.bvh_min_objects) BuildBvh();
}

void Tracer::BuildBvh() {
  const size_t n = scene_.objects.size();
  std::vector<Eigen::AlignedBox3d> boxes(n);
  std::vector<Eigen::Vector3d> centroids(n);
  order_.resize(n);
  for (size_t i = 0; i < n; ++i) {
    boxes[i] = Bounds(scene_.objects[i]);
    centroids[i] = boxes[i].center();
    order_[i] = static_cast<int>(i);
  }
  nodes_.reserve(2 * n);
  BuildNode(0, static_cast<int>(n), boxes, centroids);
}

int Tracer::BuildNode(int begin, int end, const std::vector<Eigen::AlignedBox3d>& boxes,
                      const std::vector<Eigen::Vector3d>& centroids) {
  const int index = static_cast<int>(nodes_.size());
  nodes_.push_back({});
  Eigen::AlignedBox3d box, cbox;
  for (int i = begin; i < end; ++i) {
    box.extend(boxes[static_cast<size_t>(order_[static_cast<size_t>(i)])]);
    cbox.extend(centroids[static_cast<size_t>(order_[static_cast<size_t>(i)])]);
  }
  nodes_[static_cast<size_t>(index)].lo = box.min();
  nodes_[static_cast<size_t>(index)].hi = box.max();
  if (end - begin <= kBvhLeafSize) {
    nodes_[static_cast<size_t>(index)].first_or_right = begin;
    nodes_[static_cast<size_t>(index)].count = end - begin;
    return index;
  }
  int axis = 0;
  cbox.sizes().maxCoeff(&axis);
  const int mid = (begin + end) / 2;
  std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end, [&](int a, int b) {
    return centroids[static_cast<size_t>(a)][axis] < centroids[static_cast<size_t>(b)][axis];
  });
  BuildNode(begin, mid, boxes, centroids);  // left child is index + 1
  const int right = BuildNode(mid, end, boxes, centroids);
  nodes_[static_cast<size_t>(index)].first_or_right = right;
  nodes_[static_cast<size_t>(index)].count = 0;
  return index;
}

bool Tracer::IntersectObject(int index, const Ray& ray, double t_max, Hit* hit) const {
  const Object& o = scene_.objects[static_cast<size_t>(index)];
  double t = 0.0, t_other = 0.0;
  if (o.shape == ShapeKind::kSphere) {
    const Eigen::Vector3d oc = ray.origin - o.center_m;
    if (!QuadraticHit(1.0, oc.dot(ray.direction), oc.squaredNorm() - o.radius_m * o.radius_m, t_max, &t, &t_other))
      return false;
    hit->t = t;
    hit->object = index;
    hit->normal = (ray.origin + t * ray.direction - o.center_m) / o.radius_m;
    return true;
  }
  const Eigen::Vector3d p = o.world_from_local.transpose() * (ray.origin - o.center_m);
  const Eigen::Vector3d d = o.world_from_local.transpose() * ray.direction;
  Eigen::Vector3d n_local = Eigen::Vector3d::UnitZ();
  double best = t_max;
  bool found = false;
  switch (o.shape) {
    case ShapeKind::kBox: {
      double t0 = -std::numeric_limits<double>::infinity(), t1 = std::numeric_limits<double>::infinity();
      for (int a = 0; a < 3; ++a) {
        if (d[a] == 0.0) {
          if (std::abs(p[a]) > o.half_size_m[a]) return false;
          continue;
        }
        double n = (-o.half_size_m[a] - p[a]) / d[a];
        double f = (o.half_size_m[a] - p[a]) / d[a];
        if (n > f) std::swap(n, f);
        t0 = std::max(t0, n);
        t1 = std::min(t1, f);
      }
      if (t0 > t1) return false;
      t = t0 > kRayEpsilon_m ? t0 : t1;
      if (!(t > kRayEpsilon_m) || t > t_max) return false;
      const Eigen::Vector3d q = p + t * d;
      int axis = 0;
      (q.cwiseAbs().cwiseQuotient(o.half_size_m)).maxCoeff(&axis);
      n_local = Eigen::Vector3d::Zero();
      n_local[axis] = std::copysign(1.0, q[axis]);
      best = t;
      found = true;
      break;
    }
    case ShapeKind::kCylinder: {
      const double r2 = o.radius_m * o.radius_m;
      const double a = d.x() * d.x() + d.y() * d.y();
      if (a > 0.0) {
        const double b = p.x() * d.x() + p.y() * d.y();
        const double c = p.x() * p.x() + p.y() * p.y() - r2;
        double t_far = 0.0;
        if (QuadraticHit(a, b, c, best, &t, &t_far)) {
          if (std::abs(p.z() + t * d.z()) <= o.half_length_m) {
            best = t;
            found = true;
            n_local = {(p.x() + t * d.x()) / o.radius_m, (p.y() + t * d.y()) / o.radius_m, 0.0};
          } else if (t_far > 0.0 && t_far <= best && std::abs(p.z() + t_far * d.z()) <= o.half_length_m) {
            best = t_far;
            found = true;
            n_local = {(p.x() + t_far * d.x()) / o.radius_m, (p.y() + t_far * d.y()) / o.radius_m, 0.0};
          }
        }
      }
      if (o.capped && d.z() != 0.0) {
        for (double zc : {-o.half_length_m, o.half_length_m}) {
          const double tc = (zc - p.z()) / d.z();
          if (tc > kRayEpsilon_m && tc <= best) {
            const double x = p.x() + tc * d.x(), y = p.y() + tc * d.y();
            if (x * x + y * y <= r2) {
              best = tc;
              found = true;
              n_local = {0.0, 0.0, std::copysign(1.0, zc)};
            }
          }
        }
      }
      break;
    }
    case ShapeKind::kDisk:
    case ShapeKind::kRectangle: {
      if (d.z() == 0.0) return false;
      t = -p.z() / d.z();
      if (!(t > kRayEpsilon_m) || t > t_max) return false;
      const double x = p.x() + t * d.x(), y = p.y() + t * d.y();
      const bool inside = o.shape == ShapeKind::kDisk
                              ? x * x + y * y <= o.radius_m * o.radius_m
                              : std::abs(x) <= o.half_size_m.x() && std::abs(y) <= o.half_size_m.y();
      if (!inside) return false;
      best = t;
      found = true;
      n_local = Eigen::Vector3d::UnitZ();
      break;
    }
    case ShapeKind::kSphere:
      break;
  }
  if (!found) return false;
  hit->t = best;
  hit->object = index;
  hit->normal = o.world_from_local * n_local;
  return true;
}

bool Tracer::IntersectBruteForce(const Ray& ray, double t_max, Hit* hit) const {
  bool found = false;
  for (int i = 0; i < static_cast<int>(scene_.objects.size()); ++i) {
    if (IntersectObject(i, ray, t_max, hit)) {
      found = true;
      t_max = hit->t;
    }
  }
  return found;
}

bool Tracer::Intersect(const Ray& ray, double t_max, Hit* hit, TraceStats* stats) const {
  if (stats) ++stats->rays;
  if (nodes_.empty()) return IntersectBruteForce(ray, t_max, hit);
  const Eigen::Vector3d inv = ray.direction.cwiseInverse();
  int stack[64];
  int top = 0;
  stack[top++] = 0;
  bool found = false;
  while (top > 0) {
    const Node& node = nodes_[static_cast<size_t>(stack[--top])];
    if (!RayHitsBox(node.lo, node.hi, ray.origin, inv, t_max)) continue;
    if (node.count > 0) {
      for (int i = node.first_or_right; i < node.first_or_right + node.count; ++i) {
        if (IntersectObject(order_[static_cast<size_t>(i)], ray, t_max, hit)) {
          found = true;
          t_max = hit->t;
        }
      }
    } else {
      NFP_CHECK(top + 2 <= 64);
      const int self = static_cast<int>(&node - nodes_.data());
      stack[top++] = node.first_or_right;
      stack[top++] = self + 1;
    }
  }
  return found;
}

Eigen::Vector3d Tracer::Emitted(const Hit& hit, const Eigen::Vector3d& direction) const {
  const Material& m = scene_.materials[static_cast<size_t>(scene_.objects[static_cast<size_t>(hit.object)].material)];
  return m.rgb * m.ProfileFactor(-hit.normal.dot(direction));
}

Tracer::LightSample Tracer::SampleLight(const Eigen::Vector3d& from, double u0, double u1, Rng& rng) const {
  size_t li = static_cast<size_t>(std::upper_bound(light_cdf_.begin(), light_cdf_.end(), u0) - light_cdf_.begin());
  li = std::min(li, lights_.size() - 1);
  const double lo = li > 0 ? light_cdf_[li - 1] : 0.0, p_pick = light_cdf_[li] - lo;
  // u0 rescaled within the chosen light's share: uniform again, and its
  // stratification carries over to the point on the light.
  u0 = std::clamp((u0 - lo) / p_pick, 0.0, std::nextafter(1.0, 0.0));
  const Object& o = scene_.objects[static_cast<size_t>(lights_[li])];
  LightSample s;
  s.object = lights_[li];
  s.pdf_area = p_pick / o.area_m2();
  Eigen::Vector3d p_local = Eigen::Vector3d::Zero(), n_local = Eigen::Vector3d::UnitZ();
  switch (o.shape) {
    case ShapeKind::kSphere: {
      const double z = 1.0 - 2.0 * u0, r = std::sqrt(std::max(0.0, 1.0 - z * z)), phi = 2.0 * kPi * u1;
      s.normal = {r * std::cos(phi), r * std::sin(phi), z};
      s.point = o.center_m + o.radius_m * s.normal;
      return s;
    }
    case ShapeKind::kBox: {
      const Eigen::Vector3d h = o.half_size_m;
      const double face_area[3] = {h.y() * h.z(), h.z() * h.x(), h.x() * h.y()};
      double x = rng.Uniform() * (face_area[0] + face_area[1] + face_area[2]);
      int axis = 0;
      while (axis < 2 && x >= face_area[axis]) x -= face_area[axis++];
      const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
      const double sign = rng.Uniform() < 0.5 ? -1.0 : 1.0;
      p_local = Eigen::Vector3d::Zero();
      p_local[axis] = sign * h[axis];
      p_local[a1] = (2.0 * u0 - 1.0) * h[a1];
      p_local[a2] = (2.0 * u1 - 1.0) * h[a2];
      n_local = Eigen::Vector3d::Zero();
      n_local[axis] = sign;
      break;
    }
    case ShapeKind::kCylinder: {
      // Over the part that can face `from` only (ViewCylinder's arc and caps;
      // the rest contributes nothing), along the axis by its inverse-cube law.
      const CylinderView view = ViewCylinder(o, from);
      s.pdf_area = p_pick / view.area;
      const double x = rng.Uniform() * view.area;
      if (x < view.side_area) {
        const double phi = view.phi0 + (2.0 * u1 - 1.0) * view.half_arc, z = view.AxialZ(u0);
        s.pdf_area *= view.AxialFactor(z);
        p_local = {o.radius_m * std::cos(phi), o.radius_m * std::sin(phi), z};
        n_local = {std::cos(phi), std::sin(phi), 0.0};
      } else {
        const bool low = view.cap_low && (!view.cap_high || x < view.side_area + view.cap_area);
        const double sign = low ? -1.0 : 1.0, r = o.radius_m * std::sqrt(u0), phi = 2.0 * kPi * u1;
        p_local = {r * std::cos(phi), r * std::sin(phi), sign * o.half_length_m};
        n_local = {0.0, 0.0, sign};
      }
      break;
    }
    case ShapeKind::kDisk: {
      const double r = o.radius_m * std::sqrt(u0), phi = 2.0 * kPi * u1;
      p_local = {r * std::cos(phi), r * std::sin(phi), 0.0};
      n_local = Eigen::Vector3d::UnitZ();
      break;
    }
    case ShapeKind::kRectangle:
      p_local = {(2.0 * u0 - 1.0) * o.half_size_m.x(), (2.0 * u1 - 1.0) * o.half_size_m.y(), 0.0};
      n_local = Eigen::Vector3d::UnitZ();
      break;
  }
  s.point = o.center_m + o.world_from_local * p_local;
  s.normal = o.world_from_local * n_local;
  return s;
}

double Tracer::LightPdfArea(int object, const Eigen::Vector3d& from, const Eigen::Vector3d& point,
                            const Eigen::Vector3d& normal) const {
  const Object& o = scene_.objects[static_cast<size_t>(object)];
  const double p_pick = light_pick_[static_cast<size_t>(object)];
  if (o.shape != ShapeKind::kCylinder) return p_pick / o.area_m2();
  const CylinderView view = ViewCylinder(o, from);
  const Eigen::Vector3d axis = o.world_from_local.col(2);
  const bool on_cap = std::abs(normal.dot(axis)) > 0.5;
  return p_pick / view.area * (on_cap ? 1.0 : view.AxialFactor(axis.dot(point - o.center_m)));
}

double Tracer::LightPdfSolidAngle(int object, const Eigen::Vector3d& from, const Eigen::Vector3d& point,
                                  const Eigen::Vector3d& normal, double dist2, double cos_y) const {
  if (!(cos_y > 0.0) || light_pick_[static_cast<size_t>(object)] == 0.0) return 0.0;
  return LightPdfArea(object, from, point, normal) * dist2 / cos_y;
}

Eigen::Vector3d Tracer::DirectLight(const Eigen::Vector3d& p, const Eigen::Vector3d& n, const Eigen::Vector3d& wo,
                                    const Material& m, double u0, double u1, Rng& rng, TraceStats* stats) const {
  const Eigen::Vector3d origin = p + kSurfaceOffset_m * n;
  const LightSample s = SampleLight(origin, u0, u1, rng);
  Eigen::Vector3d wi = s.point - origin;
  const double dist2 = wi.squaredNorm();
  const double dist = std::sqrt(dist2);
  if (!(dist > kShadowMargin_m)) return Eigen::Vector3d::Zero();
  wi /= dist;
  const double cos_x = n.dot(wi);
  const double cos_y = -s.normal.dot(wi);
  if (cos_x <= 0.0 || cos_y <= 0.0) return Eigen::Vector3d::Zero();
  const Material& light = scene_.materials[static_cast<size_t>(scene_.objects[static_cast<size_t>(s.object)].material)];
  const double profile = light.ProfileFactor(cos_y);
  if (profile <= 0.0) return Eigen::Vector3d::Zero();
  Eigen::Vector3d f;
  if (m.kind == MaterialKind::kDiffuse) {
    // Multiple importance sampling with the cosine-weighted bounce (balance
    // heuristic; Veach 1997, ch. 9): light sampling alone has weight
    // cos cos / (dist^2 pdf), unbounded next to an emitter (the lamp's back
    // plate 17 mm above a tube: single samples of 10^6 cd/m^2, which the
    // simulated sensor clips). With the weight the sample is at most
    // rgb * Le; the bounce's emitter hits carry the complement (Radiance).
    const double p_light = s.pdf_area * dist2 / cos_y, p_bsdf = cos_x / kPi;
    f = m.rgb / kPi * (p_light / (p_light + p_bsdf));
  } else {
    const double c = std::max(0.0, Reflect(-wo, n).dot(wi));
    f = m.rgb * ((m.exponent + 2.0) / (2.0 * kPi) * std::pow(c, m.exponent));
  }
  Hit blocker;
  if (Intersect({origin, wi}, dist - kShadowMargin_m, &blocker, stats)) return Eigen::Vector3d::Zero();
  return light.rgb.cwiseProduct(f) * (profile * cos_x * cos_y / (dist2 * s.pdf_area));
}

Eigen::Vector3d Tracer::Radiance(const Ray& first, Rng& rng, TraceStats* stats,
                                 const VertexUniforms* first_vertex) const {
  Eigen::Vector3d radiance = Eigen::Vector3d::Zero();
  Eigen::Vector3d throughput = Eigen::Vector3d::Ones();
  Ray ray = first;
  bool count_emission = true;
  // After a diffuse bounce with NEE: its direction's solid-angle density, for
  // the MIS weight of an emitter the bounce hits (0: full weight).
  double bsdf_pdf = 0.0;
  for (int bounce = 0;; ++bounce) {
    Hit hit;
    if (!Intersect(ray, std::numeric_limits<double>::infinity(), &hit, stats)) break;
    const Material& m = scene_.materials[static_cast<size_t>(scene_.objects[static_cast<size_t>(hit.object)].material)];
    if (m.kind == MaterialKind::kEmitter) {  // emitters are opaque and do not reflect
      if (count_emission) {
        double w = 1.0;
        if (bsdf_pdf > 0.0) {
          const double p_light =
              LightPdfSolidAngle(hit.object, ray.origin, ray.origin + hit.t * ray.direction, hit.normal,
                                 hit.t * hit.t, -hit.normal.dot(ray.direction));
          w = bsdf_pdf / (bsdf_pdf + p_light);
        }
        radiance += throughput.cwiseProduct(Emitted(hit, ray.direction)) * w;
      }
      break;
    }
    if (bounce >= max_bounces_) break;
    const Eigen::Vector3d p = ray.origin + hit.t * ray.direction;
    const Eigen::Vector3d n = hit.normal.dot(ray.direction) > 0.0 ? Eigen::Vector3d(-hit.normal) : hit.normal;
    const Eigen::Vector3d wo = -ray.direction;
    Eigen::Vector3d next;
    if (m.kind == MaterialKind::kMirror) {
      next = Reflect(ray.direction, n);
      throughput = throughput.cwiseProduct(m.rgb);
      count_emission = true;
      bsdf_pdf = 0.0;
    } else {
      VertexUniforms v;
      if (first_vertex) {
        v = *first_vertex;
        first_vertex = nullptr;
      } else {
        v = {{rng.Uniform(), rng.Uniform()}, {rng.Uniform(), rng.Uniform()}};
      }
      if (use_nee_) radiance += throughput.cwiseProduct(DirectLight(p, n, wo, m, v.light[0], v.light[1], rng, stats));
      count_emission = !use_nee_;
      bsdf_pdf = 0.0;
      const double u1 = v.bounce[0], u2 = v.bounce[1];
      if (m.kind == MaterialKind::kDiffuse) {
        next = Around(n, std::sqrt(1.0 - u1), 2.0 * kPi * u2);  // cosine-weighted
        throughput = throughput.cwiseProduct(m.rgb);
        if (use_nee_) {  // the MIS partner of DirectLight's diffuse weight
          count_emission = true;
          bsdf_pdf = std::max(next.dot(n), 1e-300) / kPi;
        }
      } else {
        // Phong lobe about the mirror direction, pdf (e + 1) / (2 pi) cos^e(alpha);
        // f cos / pdf = rgb (e + 2) / (e + 1) cos(theta_i).
        next = Around(Reflect(ray.direction, n), std::pow(u1, 1.0 / (m.exponent + 1.0)), 2.0 * kPi * u2);
        const double cos_i = next.dot(n);
        if (cos_i <= 0.0) break;
        throughput = throughput.cwiseProduct(m.rgb) * ((m.exponent + 2.0) / (m.exponent + 1.0) * cos_i);
      }
    }
    if (bounce >= options_.roulette_after) {
      const double q = std::min(kMaxSurvival, throughput.maxCoeff());
      if (!(q > 0.0) || rng.Uniform() >= q) break;
      throughput /= q;
    }
    if (!(throughput.maxCoeff() > 0.0)) break;
    ray = {p + kSurfaceOffset_m * n, next};
  }
  return radiance;
}

}  // namespace nfp::acquisition
