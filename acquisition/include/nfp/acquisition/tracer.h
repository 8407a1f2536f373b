// A small, deterministic ray tracer for luminaire scenes.
//
// Analytic intersections for every primitive of scene.h, a flat bounding
// volume hierarchy (median split) when the scene has more than a handful of
// objects, and radiance along a ray: emitters return their profile-weighted
// luminance, mirrors reflect, and diffuse and glossy surfaces are path traced
// with next-event estimation toward the emitters (uniform area sampling) and
// Russian roulette. The tracer models only what its scene needs: no
// reflective surface means no bounces, no diffuse or glossy surface means no
// next-event estimation. Random numbers come from a counter-based generator
// seeded per sample, so results never depend on thread scheduling.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "nfp/acquisition/scene.h"

namespace nfp::acquisition {

// The revision of the tracer's output. Bump it whenever a change to the tracer
// changes the radiance it returns for the same scene, options and seed, so
// that caches of traced results (render's Table 1 truth cache) are rebuilt
// instead of silently reused. Revision 1: the first tracer (NEE by uniform
// area sampling); revision 2: MIS between light sampling and the diffuse
// bounce (session 2, no fireflies next to emitters); revision 3: cylinders
// sampled over the part of their surface that faces the shading point, along
// the axis by the inverse cube of the distance (tracer.cc, CylinderView), the
// light pick folded into the light sample's first uniform, and the first
// scattering vertex's uniforms optionally given by the caller (the truth's
// Sobol dimensions 5-8).
inline constexpr int kTracerRevision = 3;

// splitmix64 stream: seeded from (seed, stream, index) so every sample has its
// own reproducible sequence.
class Rng {
 public:
  Rng(uint64_t seed, uint64_t stream, uint64_t index);
  uint64_t NextU64();
  double Uniform();  // in [0, 1)

 private:
  uint64_t state_;
};

struct Ray {
  Eigen::Vector3d origin;
  Eigen::Vector3d direction;  // unit
};

// The uniforms of a path's first diffuse or glossy vertex, when the caller
// stratifies them (the truth: Sobol dimensions 5-8): `light` picks the light
// and the point on it, `bounce` the scattered direction. Each in [0, 1).
struct VertexUniforms {
  double light[2];
  double bounce[2];
};

struct Hit {
  double t = 0.0;             // metres along the ray
  int object = -1;            // index into Scene::objects
  Eigen::Vector3d normal;     // unit, geometric, outward (front side for disks and rectangles)
};

struct TracerOptions {
  int max_bounces = 8;          // reflections after the first hit, in [0, 64]
  int roulette_after = 3;       // Russian roulette from this bounce on, in [0, 64]
  int bvh_min_objects = 8;      // brute force below this many objects
  // false: diffuse and glossy surfaces find emitters by BSDF sampling alone
  // (unbiased, noisier; for tests and comparisons).
  bool next_event = true;
  // Throws nfp::Error naming the field out of range.
  void Validate() const;
};

// Counters of one thread's work; sum them across threads.
struct TraceStats {
  uint64_t rays = 0;  // every intersection query (camera, bounce and shadow rays)
};

class Tracer {
 public:
  // `scene` must outlive the tracer. Throws nfp::Error on invalid options.
  Tracer(const Scene& scene, const TracerOptions& options = {});

  // Closest hit with t in (kRayEpsilon_m, t_max]; false if none.
  bool Intersect(const Ray& ray, double t_max, Hit* hit, TraceStats* stats) const;
  // The same without the BVH (for tests).
  bool IntersectBruteForce(const Ray& ray, double t_max, Hit* hit) const;

  // Radiance (per RGB channel; Y in cd/m^2) arriving at ray.origin from
  // direction -ray.direction, i.e. found along the ray. Zero when the ray
  // leaves the scene. `first`, if given, drives the first diffuse or glossy
  // vertex's light sample and bounce; everything else draws from `rng`.
  Eigen::Vector3d Radiance(const Ray& ray, Rng& rng, TraceStats* stats, const VertexUniforms* first = nullptr) const;

  bool uses_bvh() const { return !nodes_.empty(); }
  bool uses_nee() const { return use_nee_; }
  int max_bounces() const { return max_bounces_; }
  const Scene& scene() const { return scene_; }

 private:
  struct Node {  // flat BVH node; a leaf when count > 0
    Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
    int32_t first_or_right = 0;  // leaf: first index into order_; inner: right child
    int32_t count = 0;
  };
  struct LightSample {
    Eigen::Vector3d point;
    Eigen::Vector3d normal;
    double pdf_area;  // per m^2, including the choice of light
    int object;
  };

  bool IntersectObject(int index, const Ray& ray, double t_max, Hit* hit) const;
  void BuildBvh();
  int BuildNode(int begin, int end, const std::vector<Eigen::AlignedBox3d>& boxes,
                const std::vector<Eigen::Vector3d>& centroids);
  // A point on a light for shading point `from`, from uniforms u0 (the light
  // and the first coordinate) and u1; other choices draw from rng.
  LightSample SampleLight(const Eigen::Vector3d& from, double u0, double u1, Rng& rng) const;
  // The area density (light choice included) with which SampleLight for
  // shading point `from` reaches `point` (surface normal `normal`) on light
  // `object`.
  double LightPdfArea(int object, const Eigen::Vector3d& from, const Eigen::Vector3d& point,
                      const Eigen::Vector3d& normal) const;
  // The same per solid angle, `point` at distance^2 `dist2` and cosine
  // `cos_y` (its normal against the ray back).
  double LightPdfSolidAngle(int object, const Eigen::Vector3d& from, const Eigen::Vector3d& point,
                            const Eigen::Vector3d& normal, double dist2, double cos_y) const;
  Eigen::Vector3d Emitted(const Hit& hit, const Eigen::Vector3d& direction) const;
  Eigen::Vector3d DirectLight(const Eigen::Vector3d& p, const Eigen::Vector3d& n, const Eigen::Vector3d& wo,
                              const Material& m, double u0, double u1, Rng& rng, TraceStats* stats) const;

  const Scene& scene_;
  TracerOptions options_;
  int max_bounces_ = 0;
  bool use_nee_ = false;
  std::vector<Node> nodes_;
  std::vector<int> order_;            // object indices in BVH leaf order
  std::vector<int> lights_;           // emitting objects
  std::vector<double> light_cdf_;     // by area times luminance
  std::vector<double> light_pick_;    // per object: the chance of picking it (0: not a light)
};

}  // namespace nfp::acquisition
