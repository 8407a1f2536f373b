#include "nfp/acquisition/tracer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <iostream>
#include <numbers>

#include "nfp/acquisition/light_field.h"
#include "nfp/acquisition/scene.h"
#include "nfp/core/error.h"

namespace nfp::acquisition {
namespace {

constexpr double kPi = std::numbers::pi;

double Y(const Eigen::Vector3d& rgb) {
  return kLuminanceWeights[0] * rgb.x() + kLuminanceWeights[1] * rgb.y() + kLuminanceWeights[2] * rgb.z();
}

// Mean luminance over all cells of an RGB light field, in double.
double MeanY(const LightField& f) {
  double sum = 0.0;
  for (int64_t i = 0; i < f.samples(); ++i) {
    sum += kLuminanceWeights[0] * f.channel(0)[static_cast<size_t>(i)] +
           kLuminanceWeights[1] * f.channel(1)[static_cast<size_t>(i)] +
           kLuminanceWeights[2] * f.channel(2)[static_cast<size_t>(i)];
  }
  return sum / static_cast<double>(f.samples());
}

Material Emitter(const Eigen::Vector3d& rgb) {
  Material m;
  m.name = "e";
  m.kind = MaterialKind::kEmitter;
  m.rgb = rgb;
  return m;
}

Object Disk(const Eigen::Vector3d& center, const Eigen::Vector3d& normal, double radius, int material) {
  Object o;
  o.shape = ShapeKind::kDisk;
  o.center_m = center;
  o.radius_m = radius;
  o.material = material;
  o.world_from_local = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), normal).toRotationMatrix();
  return o;
}

Object Sphere(const Eigen::Vector3d& center, double radius, int material) {
  Object o;
  o.shape = ShapeKind::kSphere;
  o.center_m = center;
  o.radius_m = radius;
  o.material = material;
  return o;
}

// ---------------------------------------------------------------------------
// Flux of a disk emitter: Phi = integral of L cos d(omega) dA = L A * 2 pi / (n + 2)
// for radiance L cos^n (pi L A for Lambertian, n = 0), and from the light field
// Phi = 4 W H mean(L) (docs/design.md).

// Stratified sampling of the disk's edge in (u, v) and of the direction disk's
// rim leaves a relative error near 1e-3 at this grid; 0.5% is about 4 times that.
constexpr double kFluxRelativeTolerance = 5e-3;

class DiskFlux : public ::testing::TestWithParam<double> {};

TEST_P(DiskFlux, EqualsClosedForm) {
  const double n = GetParam();
  const double radius_m = 0.1, luminance = 1000.0;
  Scene scene;
  scene.materials.push_back(Emitter(Eigen::Vector3d::Constant(luminance)));
  if (n > 0) {
    scene.materials[0].profile = EmissionProfile::kCosinePower;
    scene.materials[0].exponent = n;
  }
  // The disk lies 0.1 mm under the patch: light escaping past the patch edge
  // leaves at tan(theta) > 1e2, a flux fraction below cos^2 = 1e-4 (Lambertian)
  // and far less at the patch corners.
  scene.objects.push_back(Disk({0, 0, -1e-4}, Eigen::Vector3d::UnitZ(), radius_m, 0));
  Patch patch;
  patch.origin = {-0.11, -0.11, 0.0};
  patch.width_m = patch.height_m = 0.22;
  TruthOptions options;
  options.threads = 2;  // default sampling: 16 samples per cell, adaptive to 1 % noise
  const LightField f = TrueLightField(scene, patch, MakeGridShape(16, 16, 8, 8), options);
  const double flux = 4.0 * patch.area_m2() * MeanY(f);
  const double expected = luminance * kPi * radius_m * radius_m * 2.0 * kPi / (n + 2.0);
  EXPECT_NEAR(flux / expected, 1.0, kFluxRelativeTolerance) << "flux " << flux << " lm, expected " << expected;
}

INSTANTIATE_TEST_SUITE_P(Tracer, DiskFlux, ::testing::Values(0.0, 2.0),
                         [](const ::testing::TestParamInfo<double>& param_info) {
                           return param_info.param == 0.0 ? std::string("Lambertian") : std::string("Cosine2");
                         });

// ---------------------------------------------------------------------------
// Illuminance from a Lambertian sphere of radius r and luminance L whose
// centre is at distance d and angle theta from the receiver's normal:
// E = I cos(theta) / d^2 with I = pi r^2 L, exact while the sphere is wholly
// above the horizon. The receiver is a tiny patch facing away from the sphere
// (the light field traces -d, toward it); E = 4 mean(L) over the direction grid.

// Stratified rim error over ~160 boundary strata of the sphere's image: about
// 1.3e-3 relative; 0.5% is about 4 times that.
constexpr double kIlluminanceRelativeTolerance = 5e-3;

class SphereIlluminance : public ::testing::TestWithParam<double> {};

TEST_P(SphereIlluminance, FollowsInverseSquareCosine) {
  const double theta = GetParam() * kPi / 180.0;
  const double r = 0.1, d = 1.0, luminance = 500.0;
  Scene scene;
  scene.materials.push_back(Emitter(Eigen::Vector3d::Constant(luminance)));
  scene.objects.push_back(Sphere(d * Eigen::Vector3d(std::sin(theta), 0.0, std::cos(theta)), r, 0));
  Patch patch;
  patch.origin = Eigen::Vector3d::Zero();
  patch.normal = -Eigen::Vector3d::UnitZ();  // receiver normal +z
  patch.width_m = patch.height_m = 1e-6;
  TruthOptions options;
  options.threads = 2;
  const LightField f = TrueLightField(scene, patch, MakeGridShape(1, 1, 256, 256), options);
  const double illuminance = 4.0 * MeanY(f);
  const double intensity = kPi * r * r * luminance;
  const double expected = intensity * std::cos(theta) / (d * d);
  EXPECT_NEAR(illuminance / expected, 1.0, kIlluminanceRelativeTolerance)
      << "E " << illuminance << " lx, expected " << expected;
}

INSTANTIATE_TEST_SUITE_P(Tracer, SphereIlluminance, ::testing::Values(0.0, 30.0, 60.0),
                         [](const ::testing::TestParamInfo<double>& param_info) {
                           return "Theta" + std::to_string(static_cast<int>(param_info.param));
                         });

// ---------------------------------------------------------------------------
// A plane mirror shows the emitter at its mirrored position, with radiance
// reflectance times luminance (no randomness: mirrors only, no NEE).

// Only rounding separates the traced value from the product.
constexpr double kMirrorRelativeTolerance = 1e-12;

TEST(Tracer, MirrorReflectsEmitterAtMirroredPosition) {
  Scene scene;
  const Eigen::Vector3d luminance(100, 200, 300), reflectance(0.8, 0.5, 0.3);
  scene.materials.push_back(Emitter(luminance));
  Material mirror;
  mirror.name = "m";
  mirror.kind = MaterialKind::kMirror;
  mirror.rgb = reflectance;
  scene.materials.push_back(mirror);
  scene.objects.push_back(Sphere({0.3, 0.0, 0.5}, 0.05, 0));
  Object plane;
  plane.shape = ShapeKind::kRectangle;
  plane.material = 1;
  plane.half_size_m = {2, 2, 0};
  scene.objects.push_back(plane);
  const Tracer tracer(scene);
  EXPECT_FALSE(tracer.uses_nee());
  EXPECT_GT(tracer.max_bounces(), 0);
  Rng rng(1, 0, 0);
  TraceStats stats;
  const Eigen::Vector3d eye(-0.3, 0.0, 0.5);
  const Eigen::Vector3d image(0.3, 0.0, -0.5);  // the sphere mirrored in z = 0
  const Eigen::Vector3d l = tracer.Radiance({eye, (image - eye).normalized()}, rng, &stats);
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(l[c], reflectance[c] * luminance[c], kMirrorRelativeTolerance * luminance[c]);
  }
  EXPECT_EQ(stats.rays, 2u);  // the eye ray and one reflection
  // Aimed 0.2 m beside the image, the ray finds nothing.
  const Eigen::Vector3d off = tracer.Radiance({eye, (image + Eigen::Vector3d(0, 0.2, 0) - eye).normalized()}, rng, &stats);
  EXPECT_EQ(off, Eigen::Vector3d::Zero());
}

// ---------------------------------------------------------------------------
// BVH and brute force find the same closest hit on random rays.
TEST(Tracer, BvhMatchesBruteForce) {
  Scene scene;
  scene.materials.push_back(Emitter(Eigen::Vector3d::Ones()));
  Rng rng(7, 0, 0);
  auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * rng.Uniform(); };
  for (int i = 0; i < 300; ++i) {
    Object o;
    o.shape = static_cast<ShapeKind>(i % 5);
    o.material = 0;
    o.center_m = {uniform(-1, 1), uniform(-1, 1), uniform(-1, 1)};
    o.world_from_local = RotationFromEulerDeg({uniform(0, 360), uniform(0, 360), uniform(0, 360)});
    o.radius_m = uniform(0.01, 0.1);
    o.half_length_m = uniform(0.01, 0.2);
    o.half_size_m = {uniform(0.005, 0.1), uniform(0.005, 0.1), uniform(0.005, 0.1)};
    o.capped = (i % 2) == 0;
    scene.objects.push_back(o);
  }
  const Tracer tracer(scene);
  ASSERT_TRUE(tracer.uses_bvh());
  int hits = 0;
  for (int i = 0; i < 5000; ++i) {
    const Eigen::Vector3d origin(uniform(-1.5, 1.5), uniform(-1.5, 1.5), uniform(-1.5, 1.5));
    const Eigen::Vector3d dir = Eigen::Vector3d(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1)).normalized();
    Hit a, b;
    const bool ha = tracer.Intersect({origin, dir}, 1e30, &a, nullptr);
    const bool hb = tracer.IntersectBruteForce({origin, dir}, 1e30, &b);
    ASSERT_EQ(ha, hb) << "ray " << i;
    if (ha) {
      ++hits;
      EXPECT_EQ(a.t, b.t) << "ray " << i;
      EXPECT_EQ(a.object, b.object) << "ray " << i;
    }
  }
  EXPECT_GT(hits, 500);  // the test has teeth (844 of 5000 rays hit with this seed)
}

// Every primitive's reported hit lies on its surface, with a unit normal.
TEST(Tracer, HitsLieOnSurfaces) {
  Scene scene;
  scene.materials.push_back(Emitter(Eigen::Vector3d::Ones()));
  for (int s = 0; s < 5; ++s) {
    Object o;
    o.shape = static_cast<ShapeKind>(s);
    o.radius_m = 0.3;
    o.half_length_m = 0.4;
    o.half_size_m = {0.2, 0.3, 0.4};
    o.world_from_local = RotationFromEulerDeg({10, 20, 30});
    scene.objects = {o};
    const Tracer tracer(scene);
    Rng rng(3, static_cast<uint64_t>(s), 0);
    for (int i = 0; i < 200; ++i) {
      const Eigen::Vector3d origin = 2.0 * Eigen::Vector3d(rng.Uniform() - 0.5, rng.Uniform() - 0.5, 1.0);
      const Eigen::Vector3d target(0.4 * (rng.Uniform() - 0.5), 0.4 * (rng.Uniform() - 0.5), 0.4 * (rng.Uniform() - 0.5));
      Hit hit;
      if (!tracer.Intersect({origin, (target - origin).normalized()}, 1e30, &hit, nullptr)) continue;
      const Eigen::Vector3d p = o.world_from_local.transpose() * (origin + hit.t * (target - origin).normalized());
      EXPECT_NEAR(hit.normal.norm(), 1.0, 1e-12);
      double residual = 0.0;
      switch (o.shape) {
        case ShapeKind::kSphere: residual = p.norm() - o.radius_m; break;
        case ShapeKind::kBox: residual = p.cwiseAbs().cwiseQuotient(o.half_size_m).maxCoeff() - 1.0; break;
        case ShapeKind::kCylinder:
          residual = std::max(std::hypot(p.x(), p.y()) / o.radius_m, std::abs(p.z()) / o.half_length_m) - 1.0;
          break;
        case ShapeKind::kDisk:
        case ShapeKind::kRectangle: residual = p.z(); break;
      }
      EXPECT_NEAR(residual, 0.0, 1e-12) << "shape " << s;
    }
  }
}

// ---------------------------------------------------------------------------
// Next-event estimation: a diffuse plane (albedo rho) under a Lambertian disk
// of radius R and luminance L at height h, facing it. Irradiance under the
// centre E = pi L R^2 / (h^2 + R^2); the plane's radiance there is rho E / pi.

// Seeded, so the test is deterministic; 5 standard errors is where a correct
// estimator fails with probability ~6e-7, and the standard error must itself
// be under 1% for the check to mean anything.
constexpr double kNeeSigmas = 5.0;
constexpr double kNeeMaxRelativeStandardError = 0.01;

TEST(Tracer, NeeMatchesDiskIrradiance) {
  const double radius = 0.5, height = 1.0, luminance = 1000.0;
  const Eigen::Vector3d albedo(0.5, 0.6, 0.7);
  Scene scene;
  scene.materials.push_back(Emitter(Eigen::Vector3d::Constant(luminance)));
  Material diffuse;
  diffuse.name = "d";
  diffuse.kind = MaterialKind::kDiffuse;
  diffuse.rgb = albedo;
  scene.materials.push_back(diffuse);
  scene.objects.push_back(Disk({0, 0, height}, -Eigen::Vector3d::UnitZ(), radius, 0));
  Object plane;
  plane.shape = ShapeKind::kRectangle;
  plane.material = 1;
  plane.half_size_m = {5, 5, 0};
  scene.objects.push_back(plane);
  const Tracer tracer(scene);
  ASSERT_TRUE(tracer.uses_nee());
  const Eigen::Vector3d eye(2.0, 0.0, 0.5);
  const Ray ray{eye, (-eye).normalized()};
  constexpr int kSamples = 40000;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sum2 = Eigen::Vector3d::Zero();
  TraceStats stats;
  for (int i = 0; i < kSamples; ++i) {
    Rng rng(11, 0, static_cast<uint64_t>(i));
    const Eigen::Vector3d l = tracer.Radiance(ray, rng, &stats);
    sum += l;
    sum2 += l.cwiseProduct(l);
  }
  const Eigen::Vector3d mean = sum / kSamples;
  const double irradiance = kPi * luminance * radius * radius / (height * height + radius * radius);
  for (int c = 0; c < 3; ++c) {
    const double expected = albedo[c] * irradiance / kPi;
    const double sigma = std::sqrt(std::max(0.0, sum2[c] / kSamples - mean[c] * mean[c]) / kSamples);
    EXPECT_LT(sigma / expected, kNeeMaxRelativeStandardError);
    EXPECT_NEAR(mean[c], expected, kNeeSigmas * sigma) << "channel " << c;
  }
}

// Next-event estimation and BSDF sampling alone are independent estimators of
// the same radiance; they agree within their Monte Carlo errors for diffuse
// and glossy (Phong) surfaces. This checks the BRDF evaluation of NEE against
// the sampling weights of the path tracer.
class NeeAgreesWithBsdfSampling : public ::testing::TestWithParam<double> {};

TEST_P(NeeAgreesWithBsdfSampling, WithinMonteCarloError) {
  const double exponent = GetParam();  // < 0: diffuse
  Scene scene;
  scene.materials.push_back(Emitter(Eigen::Vector3d(800, 1000, 1200)));
  Material surface;
  surface.name = "s";
  surface.kind = exponent < 0 ? MaterialKind::kDiffuse : MaterialKind::kGlossy;
  surface.rgb = {0.6, 0.5, 0.4};
  surface.exponent = std::max(0.0, exponent);
  scene.materials.push_back(surface);
  scene.objects.push_back(Disk({0, 0, 1}, -Eigen::Vector3d::UnitZ(), 0.5, 0));
  Object plane;
  plane.shape = ShapeKind::kRectangle;
  plane.material = 1;
  plane.half_size_m = {5, 5, 0};
  scene.objects.push_back(plane);
  // The mirror direction of this view ray points at the disk's rim.
  const Eigen::Vector3d eye(-0.5, 0.0, 0.5);
  const Ray ray{eye, (-eye).normalized()};
  constexpr int kSamples = 80000;
  Eigen::Vector3d mean[2], variance[2];
  for (int nee = 0; nee < 2; ++nee) {
    TracerOptions options;
    options.next_event = nee == 1;
    const Tracer tracer(scene, options);
    ASSERT_EQ(tracer.uses_nee(), nee == 1);
    Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sum2 = Eigen::Vector3d::Zero();
    for (int i = 0; i < kSamples; ++i) {
      Rng rng(5, static_cast<uint64_t>(nee), static_cast<uint64_t>(i));
      const Eigen::Vector3d l = tracer.Radiance(ray, rng, nullptr);
      sum += l;
      sum2 += l.cwiseProduct(l);
    }
    mean[nee] = sum / kSamples;
    variance[nee] = (sum2 / kSamples - mean[nee].cwiseProduct(mean[nee])) / kSamples;
  }
  for (int c = 0; c < 3; ++c) {
    const double sigma = std::sqrt(variance[0][c] + variance[1][c]);
    EXPECT_LT(sigma / mean[1][c], 2.0 * kNeeMaxRelativeStandardError);
    EXPECT_NEAR(mean[0][c], mean[1][c], kNeeSigmas * sigma) << "channel " << c;
  }
}

INSTANTIATE_TEST_SUITE_P(Tracer, NeeAgreesWithBsdfSampling, ::testing::Values(-1.0, 0.0, 8.0),
                         [](const ::testing::TestParamInfo<double>& param_info) {
                           return param_info.param < 0 ? std::string("Diffuse")
                                                       : "Phong" + std::to_string(static_cast<int>(param_info.param));
                         });

// A diffuse surface right next to an emitter (the lamp's back plate 17 mm
// above a tube): light sampling alone weighs a sample cos cos / (dist^2 pdf),
// so rare samples near the closest light point reach 10^2..10^3 times the
// mean; a simulated sensor clips them and the captured flux comes out low.
// With MIS against the cosine-weighted bounce, one direct-light sample (NEE
// plus the bounce's emitter hit) is at most 2 albedo Le, and the mean is
// still that of BSDF sampling alone.
TEST(Tracer, DirectLightNextToEmitterIsBounded) {
  constexpr double kLe = 1000.0, kAlbedo = 0.8;
  // NEE term <= albedo Le, bounce term <= albedo Le (balance heuristic).
  constexpr double kMaxSample = 2.0 * kAlbedo * kLe;
  Scene scene;
  scene.materials.push_back(Emitter(Eigen::Vector3d::Constant(kLe)));
  Material surface;
  surface.name = "s";
  surface.kind = MaterialKind::kDiffuse;
  surface.rgb = Eigen::Vector3d::Constant(kAlbedo);
  scene.materials.push_back(surface);
  scene.objects.push_back(Sphere({0, 0, -0.015}, 0.013, 0));  // 2 mm below the plane
  Object plane;
  plane.shape = ShapeKind::kRectangle;
  plane.material = 1;
  plane.half_size_m = {1, 1, 0};
  plane.world_from_local = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitZ())
                               .toRotationMatrix();
  scene.objects.push_back(plane);
  constexpr int kSamples = 40000;
  double mean[2], variance[2], max_sample[2];
  for (int nee = 0; nee < 2; ++nee) {
    TracerOptions options;
    options.next_event = nee == 1;
    options.max_bounces = 1;  // direct light only
    const Tracer tracer(scene, options);
    double sum = 0, sum2 = 0, top = 0;
    for (int i = 0; i < kSamples; ++i) {
      Rng rng(9, static_cast<uint64_t>(nee), static_cast<uint64_t>(i));
      // A view ray from below, past the sphere, onto the plane within 12 mm of
      // its closest point.
      const double r = 0.012 * std::sqrt((i + 0.5) / kSamples), phi = 2.3999632 * i;
      const Eigen::Vector3d target(r * std::cos(phi), r * std::sin(phi), 0.0);
      const Eigen::Vector3d eye = target + Eigen::Vector3d(0.3, 0.0, -0.05);
      const double y = Y(tracer.Radiance({eye, (target - eye).normalized()}, rng, nullptr));
      sum += y;
      sum2 += y * y;
      top = std::max(top, y);
    }
    mean[nee] = sum / kSamples;
    variance[nee] = (sum2 / kSamples - mean[nee] * mean[nee]) / kSamples;
    max_sample[nee] = top;
  }
  EXPECT_LE(max_sample[1], kMaxSample * (1 + 1e-9));
  EXPECT_NEAR(mean[0], mean[1], kNeeSigmas * std::sqrt(variance[0] + variance[1]));
}

// The same agreement for every emitter shape, which checks the area sampling
// and pdf of each shape's light sampler.
class LightSamplingAgrees : public ::testing::TestWithParam<int> {};

TEST_P(LightSamplingAgrees, ForEachShape) {
  Scene scene;
  scene.materials.push_back(Emitter(Eigen::Vector3d(1000, 1000, 1000)));
  Material diffuse;
  diffuse.name = "d";
  diffuse.kind = MaterialKind::kDiffuse;
  diffuse.rgb = {0.5, 0.5, 0.5};
  scene.materials.push_back(diffuse);
  Object light;
  light.material = 0;
  light.center_m = {0.1, 0.05, 1.0};
  light.world_from_local = RotationFromEulerDeg({20, 30, 40});
  light.radius_m = 0.15;
  light.half_length_m = 0.25;
  light.half_size_m = {0.2, 0.15, 0.1};
  switch (GetParam()) {
    case 0: light.shape = ShapeKind::kSphere; break;
    case 1: light.shape = ShapeKind::kBox; break;
    case 2: light.shape = ShapeKind::kCylinder; break;
    case 3: light.shape = ShapeKind::kCylinder; light.capped = false; break;
    case 4: light.shape = ShapeKind::kDisk; light.world_from_local = RotationFromEulerDeg({160, 10, 0}); break;
    case 6:  // axis through the shading point: only the low cap faces it, none of the side
      light.shape = ShapeKind::kCylinder;
      light.center_m = {0.0, 0.0, 1.0};
      light.world_from_local = Eigen::Matrix3d::Identity();
      break;
    case 7:  // the side only, seen across its axis (the lamp's tubes over the housing)
      light.shape = ShapeKind::kCylinder;
      light.capped = false;
      light.center_m = {0.0, 0.25, 0.2};
      light.world_from_local = Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
      break;
    case 8:  // a long thin tube close above the point, as the lamp's over its back plate (the axial law)
      light.shape = ShapeKind::kCylinder;
      light.radius_m = 0.013;
      light.half_length_m = 0.28;
      light.center_m = {0.03, 0.0, 0.025};
      light.world_from_local = Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
      break;
    default: light.shape = ShapeKind::kRectangle; light.world_from_local = RotationFromEulerDeg({170, 0, 30}); break;
  }
  scene.objects.push_back(light);
  Object plane;
  plane.shape = ShapeKind::kRectangle;
  plane.material = 1;
  plane.half_size_m = {5, 5, 0};
  scene.objects.push_back(plane);
  const Eigen::Vector3d eye(-0.5, 0.0, 0.5);
  const Ray ray{eye, (-eye).normalized()};
  constexpr int kSamples = 200000;
  double mean[2], variance[2];
  for (int nee = 0; nee < 2; ++nee) {
    TracerOptions options;
    options.next_event = nee == 1;
    options.max_bounces = 1;
    const Tracer tracer(scene, options);
    double sum = 0.0, sum2 = 0.0;
    for (int i = 0; i < kSamples; ++i) {
      Rng rng(9, static_cast<uint64_t>(nee), static_cast<uint64_t>(i));
      const double y = Y(tracer.Radiance(ray, rng, nullptr));
      sum += y;
      sum2 += y * y;
    }
    mean[nee] = sum / kSamples;
    variance[nee] = (sum2 / kSamples - mean[nee] * mean[nee]) / kSamples;
  }
  const double sigma = std::sqrt(variance[0] + variance[1]);
  EXPECT_GT(mean[1], 0.0);
  EXPECT_LT(sigma / mean[1], 2.0 * kNeeMaxRelativeStandardError);
  EXPECT_NEAR(mean[0], mean[1], kNeeSigmas * sigma);
}

std::string LightShapeName(const ::testing::TestParamInfo<int>& param_info) {
  static const char* const kNames[] = {"Sphere", "Box", "Cylinder", "Tube", "Disk", "Rectangle", "CylinderEndOn",
                                       "TubeClose", "LongTubeClose"};
  return kNames[param_info.param];
}

INSTANTIATE_TEST_SUITE_P(Tracer, LightSamplingAgrees, ::testing::Range(0, 9), LightShapeName);

// ---------------------------------------------------------------------------
// Model only what a scene needs.
TEST(Tracer, ScenesPayOnlyForWhatTheyNeed) {
  const Scene spheres = LoadScene(std::string(NFP_SCENES_DIR) + "/spheres.yaml");
  const Tracer t_spheres(spheres);
  EXPECT_EQ(t_spheres.max_bounces(), 0);
  EXPECT_FALSE(t_spheres.uses_nee());
  EXPECT_FALSE(t_spheres.uses_bvh());
  const Scene lamp = LoadScene(std::string(NFP_SCENES_DIR) + "/lamp.yaml");
  const Tracer t_lamp(lamp);
  EXPECT_GT(t_lamp.max_bounces(), 0);
  EXPECT_TRUE(t_lamp.uses_nee());
  EXPECT_TRUE(t_lamp.uses_bvh());
}

// Same seed, same bytes, whatever the thread count; another seed differs.
TEST(TrueLightField, DeterministicForSeed) {
  const Scene lamp = LoadScene(std::string(NFP_SCENES_DIR) + "/lamp.yaml");
  TruthOptions options;
  options.first_samples = 4;
  options.target_relative_noise = 0.05;  // so that the refinement pass runs too
  options.seed = 42;
  const GridShape shape = MakeGridShape(4, 4, 4, 4);
  options.threads = 1;
  const LightField a = TrueLightField(lamp, lamp.patches[0], shape, options);
  options.threads = 2;
  const LightField b = TrueLightField(lamp, lamp.patches[0], shape, options);
  ASSERT_EQ(a.data().size(), b.data().size());
  EXPECT_EQ(std::memcmp(a.data().data(), b.data().data(), a.data().size() * sizeof(float)), 0);
  options.seed = 43;
  const LightField c = TrueLightField(lamp, lamp.patches[0], shape, options);
  EXPECT_NE(std::memcmp(a.data().data(), c.data().data(), a.data().size() * sizeof(float)), 0);
}

// The lamp at 16^4 with 16 samples per cell (1M samples) on 2 threads in an
// optimised build; sanitizer builds (about 20 times slower) trace 8^4. How
// long it takes is measured in bench/ (acquisition_bench's BM_LampTruth
// beside BM_Radiance), not here: ctest runs tests in parallel.
#if defined(NDEBUG) && !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
constexpr bool kOptimisedBuild = true;
#else
constexpr bool kOptimisedBuild = false;
#endif

double TubeFlux(const Scene& scene) {
  double flux = 0.0;  // Lambertian: pi L A per emitter
  for (const Object& o : scene.objects) {
    const Material& m = scene.materials[static_cast<size_t>(o.material)];
    if (m.kind == MaterialKind::kEmitter) flux += kPi * Y(m.rgb) * o.area_m2();
  }
  return flux;
}

void RunLampTruth(int n) {
  const Scene lamp = LoadScene(std::string(NFP_SCENES_DIR) + "/lamp.yaml");
  TruthOptions options;
  options.threads = 2;
  options.target_relative_noise = 0;  // the first batch, 16 samples per cell: the budget's meaning
  TruthSummary summary;
  int calls = 0;
  double last = 0.0;
  const LightField f = TrueLightField(lamp, lamp.FindPatch("opening"), MakeGridShape(n, n, n, n), options,
                                      [&](double fraction) {
                                        EXPECT_GE(fraction, last);
                                        last = fraction;
                                        ++calls;
                                      },
                                      &summary);
  const Patch& p = lamp.FindPatch("opening");
  const double flux = 4.0 * p.area_m2() * MeanY(f);
  std::cout << "lamp truth " << n << "^4, " << double(summary.samples) / double(f.samples()) << " samples/cell, "
            << summary.threads << " threads: "
            << summary.seconds << " s, " << summary.rays << " rays, " << summary.rays_per_second / 1e6
            << " Mrays/s; flux " << flux << " lm of " << TubeFlux(lamp) << " lm emitted\n";
  EXPECT_GE(calls, n * n);  // once per (kappa, lambda) column and pass
  EXPECT_EQ(last, 1.0);
  // Energy: the opening passes some but not all of the tubes' flux.
  EXPECT_GT(flux, 0.2 * TubeFlux(lamp));
  EXPECT_LT(flux, TubeFlux(lamp));
}

TEST(TrueLightField, LampAt16PassesPartOfTheTubesFlux) { RunLampTruth(kOptimisedBuild ? 16 : 8); }

// 32^4 takes 16 times longer; run with --gtest_also_run_disabled_tests.
TEST(TrueLightField, DISABLED_LampAt32) { RunLampTruth(32); }

TEST(TrueLightField, RoomWindowSeesLitRoom) {
  const Scene room = LoadScene(std::string(NFP_SCENES_DIR) + "/room.yaml");
  TruthOptions options;
  options.first_samples = 2;
  options.target_relative_noise = 0;
  options.threads = 2;
  TruthSummary summary;
  const LightField f = TrueLightField(room, room.FindPatch("window"), MakeGridShape(4, 4, 8, 8), options, {}, &summary);
  EXPECT_TRUE(summary.used_bvh);
  EXPECT_TRUE(summary.used_nee);
  EXPECT_GT(MeanY(f), 1.0);  // a lit room: tens of cd/m^2 on its walls
  TruthOptions bad;
  bad.first_samples = 0;
  EXPECT_THROW(TrueLightField(room, room.patches[0], MakeGridShape(4, 4, 8, 8), bad), Error);
  bad.first_samples = 12;  // not a power of two: no Sobol net
  EXPECT_THROW(TrueLightField(room, room.patches[0], MakeGridShape(4, 4, 8, 8), bad), Error);
  bad = TruthOptions{};
  bad.max_samples = bad.first_samples / 2;
  EXPECT_THROW(TrueLightField(room, room.patches[0], MakeGridShape(4, 4, 8, 8), bad), Error);
  bad = TruthOptions{};
  bad.target_relative_noise = -0.1;
  EXPECT_THROW(TrueLightField(room, room.patches[0], MakeGridShape(4, 4, 8, 8), bad), Error);
}

}  // namespace
}  // namespace nfp::acquisition

namespace nfp::acquisition {
namespace {

// The noise estimate (A - B)^2 / 4 against what it estimates: the RMS
// difference to a truth with 64 times the samples, less that reference's own
// (estimated) noise in quadrature, on the lamp's opening (tube and blade
// edges, and the diffuse reflector's path tracing). 1024 cells give the RMS
// about 3 % relative spread (each cell's estimate has one degree of freedom,
// pooled over the ~800 inside the disk); the factor 1.25 leaves room for it
// and for the reference's own noise.
constexpr double kNoiseEstimateFactor = 1.25;

TEST(TrueLightField, NoiseEstimateMatchesAMoreSampledReference) {
  const Scene lamp = LoadScene(std::string(NFP_SCENES_DIR) + "/lamp.yaml");
  const Patch& patch = lamp.FindPatch("opening");
  const GridShape shape = MakeGridShape(4, 4, 8, 8);
  TruthOptions reference_options;
  reference_options.first_samples = 1024;
  reference_options.max_samples = 1024;
  reference_options.target_relative_noise = 0;
  reference_options.seed = 99;
  reference_options.threads = 2;
  TruthSummary rs;
  const TruthField reference = TrueLightFieldWithNoise(lamp, patch, shape, reference_options, {}, &rs);
  for (double target : {0.0, 0.03}) {
    TruthOptions options;
    options.first_samples = 16;
    options.max_samples = 256;
    options.target_relative_noise = target;
    options.seed = 5;
    options.threads = 2;
    TruthSummary s;
    const TruthField f = TrueLightFieldWithNoise(lamp, patch, shape, options, {}, &s);
    const double measured2 = std::pow(RmsDifference(f.radiance, reference.radiance) / rs.field_rms, 2) -
                             std::pow(rs.noise_relative_rms, 2);
    ASSERT_GT(measured2, 0.0);
    const double measured = std::sqrt(measured2);
    std::cout << "target " << target << ": estimated noise " << s.noise_relative_rms << ", measured " << measured
              << " (reference's own " << rs.noise_relative_rms << "), " << double(s.samples) / double(f.radiance.samples())
              << " samples per cell, " << s.cells_refined << " cells refined\n";
    EXPECT_LT(s.noise_relative_rms, kNoiseEstimateFactor * measured);
    EXPECT_GT(s.noise_relative_rms, measured / kNoiseEstimateFactor);
    if (target > 0) {
      // Refinement pays: measured 0.217 with the first 16 samples, 0.052
      // with ~200 per cell. It does not reach the target here: the 256 cap
      // binds, as the reflector's path tracing makes nearly every cell noisy.
      EXPECT_GT(s.cells_refined, 0);
      EXPECT_LT(s.noise_relative_rms, 0.4 * 0.217);
    }
  }
}

// Cells whose first samples all agree get no more, and a field of such cells
// has no noise: a patch facing away from the only emitter sees black.
TEST(TrueLightField, UniformCellsAreNotRefined) {
  Scene scene;
  scene.materials.push_back(Emitter(Eigen::Vector3d::Constant(100.0)));
  scene.objects.push_back(Sphere({0, 0, 1}, 0.1, 0));  // on the side light does not leave from
  Patch patch;
  patch.origin = {-0.05, -0.05, 0};
  patch.normal = Eigen::Vector3d::UnitZ();  // light leaves towards +z: rays are traced to -z, away from the sphere
  patch.width_m = patch.height_m = 0.1;
  TruthOptions options;
  options.threads = 2;
  TruthSummary s;
  const TruthField f = TrueLightFieldWithNoise(scene, patch, MakeGridShape(4, 4, 8, 8), options, {}, &s);
  EXPECT_EQ(s.cells_refined, 0);
  EXPECT_EQ(f.radiance.Rms(), 0.0);
  EXPECT_EQ(f.noise_variance.Rms(), 0.0);
}

}  // namespace
}  // namespace nfp::acquisition
