// DirectionTriangulation (internal.h): the Delaunay triangulation of camera
// directions seen from one patch point and its point location, shared by
// the resamplers in engines.cc.
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "nfp/core/error.h"
#include "resample/internal.h"

namespace nfp::resample::internal {
namespace {

// Subdiv2D works in float inside an integer rectangle: directions (|mu| <= 1)
// are scaled into +-kSubdivScale, well inside the rectangle so that its
// virtual outer vertices (3 rectangle widths away) cannot cut off hull
// triangles.
constexpr float kSubdivScale = 1000.0f;
constexpr int kSubdivHalfWidth = 20000;
// Barycentric tolerance: a query on a shared edge belongs to either triangle.
constexpr double kBarycentricTolerance = 1e-9;
// Triangles thinner than this (twice the area in mu^2) carry no weight.
constexpr double kMinTriangleDet = 1e-14;

}  // namespace

Eigen::Vector2d DirectionTriangulation::Coordinates(const Eigen::Vector2d& mu) const {
  const double r = mu.norm();
  if (!angular_ || !(r > 0)) return mu;
  return mu * (std::asin(std::min(r, 1.0)) / (r * (std::numbers::pi / 2)));
}

void DirectionTriangulation::Build(const std::vector<Eigen::Vector2d>& mu, const std::vector<int>& ids) {
  NFP_CHECK_EQ(mu.size(), ids.size());
  mu_.resize(mu.size());
  for (size_t i = 0; i < mu.size(); ++i) mu_[i] = Coordinates(mu[i]);
  ids_ = ids;
  tris_.clear();
  bucket_start_.assign(kBuckets * kBuckets + 1, 0);
  bucket_tris_.clear();
  if (mu.size() < 3) return;
  cv::Subdiv2D subdiv(cv::Rect(-kSubdivHalfWidth, -kSubdivHalfWidth, 2 * kSubdivHalfWidth, 2 * kSubdivHalfWidth));
  struct Key {
    float x, y;
    int index;
  };
  std::vector<Key> keys;
  keys.reserve(mu.size());
  for (size_t i = 0; i < mu.size(); ++i) {
    const cv::Point2f pt(static_cast<float>(mu[i].x()) * kSubdivScale, static_cast<float>(mu[i].y()) * kSubdivScale);
    subdiv.insert(pt);
    keys.push_back({pt.x, pt.y, static_cast<int>(i)});
  }
  auto less = [](const Key& a, const Key& b) { return a.x < b.x || (a.x == b.x && (a.y < b.y || (a.y == b.y && a.index < b.index))); };
  std::sort(keys.begin(), keys.end(), less);
  auto find = [&](float x, float y) {
    const auto it = std::lower_bound(keys.begin(), keys.end(), Key{x, y, -1}, less);
    return (it != keys.end() && it->x == x && it->y == y) ? it->index : -1;
  };
  std::vector<cv::Vec6f> list;
  subdiv.getTriangleList(list);
  for (const cv::Vec6f& t : list) {
    Tri tri;
    bool ok = true;
    for (int j = 0; j < 3 && ok; ++j) {
      tri.v[j] = find(t[2 * j], t[2 * j + 1]);
      ok = tri.v[j] >= 0;
    }
    if (!ok) continue;
    const Eigen::Vector2d a = mu_[tri.v[0]], b = mu_[tri.v[1]], c = mu_[tri.v[2]];
    Eigen::Matrix2d m;
    m.col(0) = b - a;
    m.col(1) = c - a;
    if (std::abs(m.determinant()) < kMinTriangleDet) continue;
    tri.origin = a;
    tri.inverse = m.inverse();
    tris_.push_back(tri);
  }
  // Buckets over [-1, 1]^2: the triangles whose bounding box meets each.
  auto bucket = [](double m) { return std::clamp(static_cast<int>((m + 1.0) * 0.5 * kBuckets), 0, kBuckets - 1); };
  std::vector<std::array<int, 4>> range(tris_.size());
  for (size_t i = 0; i < tris_.size(); ++i) {
    double x0 = 2, x1 = -2, y0 = 2, y1 = -2;
    for (int j : tris_[i].v) {
      x0 = std::min(x0, mu_[j].x());
      x1 = std::max(x1, mu_[j].x());
      y0 = std::min(y0, mu_[j].y());
      y1 = std::max(y1, mu_[j].y());
    }
    range[i] = {bucket(x0), bucket(x1), bucket(y0), bucket(y1)};
    for (int by = range[i][2]; by <= range[i][3]; ++by) {
      for (int bx = range[i][0]; bx <= range[i][1]; ++bx) ++bucket_start_[static_cast<size_t>(by * kBuckets + bx) + 1];
    }
  }
  for (int i = 0; i < kBuckets * kBuckets; ++i) bucket_start_[static_cast<size_t>(i) + 1] += bucket_start_[static_cast<size_t>(i)];
  bucket_tris_.resize(static_cast<size_t>(bucket_start_.back()));
  std::vector<int> fill(bucket_start_.begin(), bucket_start_.end() - 1);
  for (size_t i = 0; i < tris_.size(); ++i) {
    for (int by = range[i][2]; by <= range[i][3]; ++by) {
      for (int bx = range[i][0]; bx <= range[i][1]; ++bx) {
        bucket_tris_[static_cast<size_t>(fill[static_cast<size_t>(by * kBuckets + bx)]++)] = static_cast<int>(i);
      }
    }
  }
}

bool DirectionTriangulation::Locate(const Eigen::Vector2d& q_mu, std::array<int, 3>& ids, std::array<double, 3>& weights,
                                    std::array<Eigen::Vector2d, 3>* corners) const {
  if (tris_.empty()) return false;
  const Eigen::Vector2d q = Coordinates(q_mu);
  const int bx = std::clamp(static_cast<int>((q.x() + 1.0) * 0.5 * kBuckets), 0, kBuckets - 1);
  const int by = std::clamp(static_cast<int>((q.y() + 1.0) * 0.5 * kBuckets), 0, kBuckets - 1);
  const size_t b = static_cast<size_t>(by * kBuckets + bx);
  for (int j = bucket_start_[b]; j < bucket_start_[b + 1]; ++j) {
    const Tri& t = tris_[static_cast<size_t>(bucket_tris_[static_cast<size_t>(j)])];
    const Eigen::Vector2d w = t.inverse * (q - t.origin);
    const double w0 = 1.0 - w.x() - w.y();
    if (w.x() < -kBarycentricTolerance || w.y() < -kBarycentricTolerance || w0 < -kBarycentricTolerance) continue;
    weights = {std::max(w0, 0.0), std::max(w.x(), 0.0), std::max(w.y(), 0.0)};
    const double sum = weights[0] + weights[1] + weights[2];
    for (double& x : weights) x /= sum;
    for (int i = 0; i < 3; ++i) {
      ids[i] = ids_[static_cast<size_t>(t.v[i])];
      if (corners) (*corners)[i] = mu_[static_cast<size_t>(t.v[i])];
    }
    return true;
  }
  return false;
}

}  // namespace nfp::resample::internal
