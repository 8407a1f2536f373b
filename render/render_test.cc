#include "nfp/render/render.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "nfp/acquisition/light_field.h"
#include "nfp/acquisition/poses_yaml.h"
#include "nfp/acquisition/scene.h"
#include "nfp/acquisition/tracer.h"
#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "nfp/core/synthetic.h"

namespace nfp::render {
namespace {

namespace fs = std::filesystem;
using codec::CompressedLightField;
using codec::Interpolation;

// Lossless coding stores float32 coefficients of a double-precision transform:
// a reconstructed sample is within a few float ulps of the original, relative.
constexpr double kLosslessRelative = 1e-5;
// Points reach EvalBatch as float: the test's independently computed (u, v,
// kappa, lambda) agree with the renderer's to double rounding, and both are
// rounded to float before evaluation, so values agree to float rounding of
// the interpolation weights.
constexpr double kFloatRelative = 1e-5;
// With distortion the reference ray comes from cv::undistortPoints (20
// iterations) and the renderer's from Newton's method: the two (u, v, kappa,
// lambda) differ by about 1e-9 and may round to adjacent floats (6e-8 apart
// near 1). The random field changes by at most 1 per cell (1/8) on each of 4
// axes: 6e-8 * 8 * 4 = 1.9e-6, absolute.
constexpr double kDistortedAbsolute = 2e-6;

Patch LampLikePatch() {
  Patch p;  // the lamp scene's opening: normal down, B = N x T = -y
  p.name = "opening";
  p.origin = {-0.3, 0.15, 0.0};
  p.tangent = {1, 0, 0};
  p.normal = {0, 0, -1};
  p.width_m = 0.6;
  p.height_m = 0.3;
  return p;
}

CompressedLightField Lossless(const LightField& field, const Patch& patch) {
  codec::EncodeOptions options;
  options.budget = codec::Budget::Lossless();
  options.patch = patch;
  return CompressedLightField::Encode(field, options);
}

// The ray through a pixel in the luminaire frame, computed without the
// library: OpenCV undistorts, the pose is inverted by hand.
Eigen::Vector3d ReferenceRay(const CameraIntrinsics& k, const Pose& camera_from_luminaire, double x, double y) {
  const cv::Matx33d K(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  std::vector<double> d(k.distortion.begin(), k.distortion.end());
  std::vector<cv::Point2d> in = {{x, y}}, out;
  cv::undistortPoints(in, out, K, d, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT, 20, 0));
  const Eigen::Vector3d ray_in_camera = Eigen::Vector3d(out[0].x, out[0].y, 1.0).normalized();
  return camera_from_luminaire.rotation.transpose() * ray_in_camera;
}

struct GeometryCase {
  const char* name;
  Interpolation interpolation;
  bool distorted;
};

void PrintTo(const GeometryCase& c, std::ostream* os) { *os << c.name; }

class RenderGeometry : public ::testing::TestWithParam<GeometryCase> {};

// The rendered value at a pixel equals Eval at the (u, v, kappa, lambda) of
// that pixel's ray, found independently: OpenCV undistortion, a 3x3 solve
// for the plane hit, direction cosines by hand.
TEST_P(RenderGeometry, PixelEqualsPointEvaluation) {
  const GeometryCase& c = GetParam();
  const Patch patch = LampLikePatch();
  const LightField field = RandomLightField(MakeGridShape(8, 8, 8, 8), 3, 42, 1.0f, 2.0f);
  const CompressedLightField compressed = Lossless(field, patch);
  LookAtCamera cam = MakeLookAtCamera({0.2, -0.1, -0.9}, {0.0, 0.0, 0.0}, {0, 1, 0}, 50.0, 64, 48);
  if (c.distorted) cam.intrinsics.distortion = {-0.12, 0.03, 0.001, -0.002, 0.0};
  RenderOptions options;
  options.interpolation = c.interpolation;
  options.background = {-1.0f, -2.0f, -3.0f, 0.0f};
  const View view = RenderLightFieldView(compressed, cam.intrinsics, cam.camera_from_luminaire, options);
  ASSERT_EQ(view.width(), 64);
  ASSERT_EQ(view.height(), 48);
  ASSERT_EQ(view.channels(), 3);

  const Pose luminaire_from_camera = cam.camera_from_luminaire.Inverse();
  const Eigen::Vector3d eye = luminaire_from_camera.translation;
  int hits = 0, misses = 0;
  for (int y = 0; y < view.height(); ++y) {
    for (int x = 0; x < view.width(); ++x) {
      const Eigen::Vector3d ray = ReferenceRay(cam.intrinsics, cam.camera_from_luminaire, x, y);
      // eye + t ray = O + u W T + v H B.
      Eigen::Matrix3d a;
      a.col(0) = patch.width_m * patch.tangent;
      a.col(1) = patch.height_m * patch.bitangent();
      a.col(2) = -ray;
      const Eigen::Vector3d uvt = a.lu().solve(eye - patch.origin);
      const float* pixel = &view.radiance.data[(static_cast<size_t>(y) * view.width() + x) * 3];
      const float coverage = view.coverage[static_cast<size_t>(y) * view.width() + x];
      const bool inside = uvt[0] >= 0 && uvt[0] <= 1 && uvt[1] >= 0 && uvt[1] <= 1 && uvt[2] > 0;
      // Skip rays that graze the rectangle's border, where rounding decides.
      constexpr double kBorderMargin = 1e-9;
      if (std::min({std::abs(uvt[0]), std::abs(uvt[0] - 1), std::abs(uvt[1]), std::abs(uvt[1] - 1)}) < kBorderMargin) continue;
      if (!inside) {
        ++misses;
        EXPECT_EQ(coverage, 0.0f);
        EXPECT_EQ(pixel[0], -1.0f);
        EXPECT_EQ(pixel[2], -3.0f);
        continue;
      }
      ++hits;
      EXPECT_EQ(coverage, 1.0f);
      const Eigen::Vector3d d = -ray;
      const std::array<double, 4> q = {uvt[0], uvt[1], 0.5 * (d.dot(patch.tangent) + 1),
                                       0.5 * (d.dot(patch.bitangent()) + 1)};
      std::array<double, 4> qf;
      for (int i = 0; i < 4; ++i) qf[i] = static_cast<float>(q[i]);
      float expected[3];
      compressed.Eval(c.distorted ? q : qf, c.interpolation, expected);
      for (int ch = 0; ch < 3; ++ch)
        EXPECT_NEAR(pixel[ch], expected[ch], c.distorted ? kDistortedAbsolute : kFloatRelative * std::abs(expected[ch]))
            << "pixel " << x << "," << y << " channel " << ch;
      // And the hit point projects back to the pixel centre.
      const Eigen::Vector2d back = cam.intrinsics.Project(cam.camera_from_luminaire * patch.PointAt(q[0], q[1]));
      EXPECT_NEAR(back.x(), x, 1e-6);
      EXPECT_NEAR(back.y(), y, 1e-6);
    }
  }
  // The view is framed so that both kinds of pixel occur in numbers.
  EXPECT_GT(hits, 500);
  EXPECT_GT(misses, 200);
}

INSTANTIATE_TEST_SUITE_P(Cases, RenderGeometry,
                         ::testing::Values(GeometryCase{"Nearest", Interpolation::kNearest, false},
                                           GeometryCase{"Quadrilinear", Interpolation::kQuadrilinear, false},
                                           GeometryCase{"QuadrilinearDistorted", Interpolation::kQuadrilinear, true}),
                         [](const auto& test_case) { return std::string(test_case.param.name); });

// A Lambertian panel has one radiance in every direction: every view shows
// it constant over the patch. The panel's cells cut by the direction disk's
// rim hold less (cell averages), so views stay within |mu| < 0.6 of the
// normal, where every cell an evaluation touches lies wholly inside the disk.
TEST(Render, LambertianPanelIsUniformFromAnyView) {
  constexpr double kLuminance = 1234.0;
  const Patch patch = LampLikePatch();
  const LightField panel = LambertianPanelLightField(MakeGridShape(4, 4, 16, 16), 3, kLuminance);
  const CompressedLightField compressed = Lossless(panel, patch);
  const Eigen::Vector3d centre = patch.PointAt(0.5, 0.5);
  const Eigen::Vector3d froms[] = {{0, 0, -2.0}, {0.8, 0.3, -2.0}, {-0.9, -0.6, -1.8}, {0.2, 0.9, -2.5}};
  for (const Eigen::Vector3d& from : froms) {
    const LookAtCamera cam = MakeLookAtCamera(from, centre, {0, 1, 0}, 30.0, 48, 36);
    for (Interpolation interpolation : {Interpolation::kNearest, Interpolation::kQuadrilinear}) {
      RenderOptions options;
      options.interpolation = interpolation;
      options.samples_per_axis = 2;
      for (const View& view : {RenderLightFieldView(compressed, cam.intrinsics, cam.camera_from_luminaire, options),
                               RenderLightFieldView(panel, patch, cam.intrinsics, cam.camera_from_luminaire, options)}) {
        int full = 0;
        for (size_t p = 0; p < view.coverage.size(); ++p) {
          for (int c = 0; c < 3; ++c) {
            // Partly covered pixels mix the panel with the zero background.
            EXPECT_NEAR(view.radiance.data[p * 3 + c], kLuminance * view.coverage[p], kLosslessRelative * kLuminance)
                << "pixel " << p << " from " << from.transpose();
          }
          full += view.coverage[p] == 1.0f;
        }
        EXPECT_GT(full, 100) << from.transpose();
      }
    }
  }
}

TEST(Render, ViewFromBehindShowsBackground) {
  const Patch patch = LampLikePatch();
  const LightField panel = LambertianPanelLightField(MakeGridShape(4, 4, 8, 8), 1, 100.0);
  const CompressedLightField compressed = Lossless(panel, patch);
  // Above the lamp (the patch's back side, +z), looking down at it.
  const LookAtCamera cam = MakeLookAtCamera({0.1, 0.0, 1.5}, {0, 0, 0}, {0, 1, 0}, 40.0, 32, 24);
  RenderOptions options;
  options.background = {7.0f, 0, 0, 0};
  const View view = RenderLightFieldView(compressed, cam.intrinsics, cam.camera_from_luminaire, options);
  for (size_t p = 0; p < view.coverage.size(); ++p) {
    EXPECT_EQ(view.coverage[p], 0.0f);
    EXPECT_EQ(view.radiance.data[p], 7.0f);
  }
  // The same patch, seen from the front with the same framing, is hit: the
  // camera does see it, so the empty view above is the back face's doing.
  const LookAtCamera front = MakeLookAtCamera({0.1, 0.0, -1.5}, {0, 0, 0}, {0, 1, 0}, 40.0, 32, 24);
  const View seen = RenderLightFieldView(compressed, front.intrinsics, front.camera_from_luminaire, options);
  EXPECT_GT(*std::max_element(seen.coverage.begin(), seen.coverage.end()), 0.0f);
}

// The dense and the compressed renderer apply the same point-evaluation rule.
TEST(Render, DenseAndLosslessCompressedAgree) {
  const Patch patch = BaffledLampPatch();
  const LightField lamp = BaffledLampLightField(MakeGridShape(16, 8, 16, 16), 3);
  const CompressedLightField compressed = Lossless(lamp, patch);
  const Eigen::Vector3d centre = patch.PointAt(0.5, 0.5);
  const LookAtCamera cam = MakeLookAtCamera(centre + 1.2 * patch.normal + 0.5 * patch.tangent, centre,
                                            patch.bitangent(), 45.0, 40, 30);
  for (Interpolation interpolation : {Interpolation::kNearest, Interpolation::kQuadrilinear}) {
    RenderOptions options;
    options.interpolation = interpolation;
    options.threads = 3;  // the result does not depend on it
    const View a = RenderLightFieldView(compressed, cam.intrinsics, cam.camera_from_luminaire, options);
    options.threads = 1;
    const View b = RenderLightFieldView(lamp, patch, cam.intrinsics, cam.camera_from_luminaire, options);
    ASSERT_EQ(a.radiance.data.size(), b.radiance.data.size());
    EXPECT_EQ(a.coverage, b.coverage);
    const float top = *std::max_element(b.radiance.data.begin(), b.radiance.data.end());
    ASSERT_GT(top, 0.0f);
    for (size_t i = 0; i < a.radiance.data.size(); ++i)
      EXPECT_NEAR(a.radiance.data[i], b.radiance.data[i], kLosslessRelative * top) << i;
  }
}

// A compressed field is rendered from its decode when it is small against
// the view (DecodePays), else by walking the tree; the two give the same
// pixels within float rounding, on a lossy, quantized, opponent-colour
// encoding as on a lossless one.
TEST(Render, DecodedAndWalkedTreeAgree) {
  const Patch patch = BaffledLampPatch();
  codec::EncodeOptions encode;
  encode.patch = patch;
  encode.budget = codec::Budget::RelativeRms(0.05);
  encode.quantization.kind = codec::Quantization::Kind::kBitsPerLevel;
  encode.colour = codec::ColourMode::kLumaOpponent;
  const CompressedLightField field =
      CompressedLightField::Encode(BaffledLampLightField(MakeGridShape(16, 8, 16, 16), 3), encode);
  const Eigen::Vector3d centre = patch.PointAt(0.5, 0.5);
  const LookAtCamera cam = MakeLookAtCamera(centre + 1.1 * patch.normal - 0.4 * patch.tangent, centre,
                                            patch.bitangent(), 45.0, 48, 40);
  for (Interpolation interpolation : {Interpolation::kNearest, Interpolation::kQuadrilinear}) {
    RenderOptions walk;
    walk.interpolation = interpolation;
    walk.max_decode_bytes = 0;
    RenderOptions decode = walk;
    decode.max_decode_bytes = RenderOptions{}.max_decode_bytes;
    decode.samples_per_axis = walk.samples_per_axis = 5;  // 48 * 40 * 25 rays: more than the 32768 samples
    ASSERT_FALSE(DecodePays(field, int64_t{48} * 40 * 25, walk));
    ASSERT_TRUE(DecodePays(field, int64_t{48} * 40 * 25, decode));
    const View a = RenderLightFieldView(field, cam.intrinsics, cam.camera_from_luminaire, walk);
    const View b = RenderLightFieldView(field, cam.intrinsics, cam.camera_from_luminaire, decode);
    EXPECT_EQ(a.coverage, b.coverage);
    const float top = *std::max_element(a.radiance.data.begin(), a.radiance.data.end());
    ASSERT_GT(top, 0.0f);
    // The decode's float Haar steps against the walk's double sums: both
    // round a value of magnitude <= top a few times at float precision.
    constexpr double kDecodeRelative = 1e-5;
    for (size_t i = 0; i < a.radiance.data.size(); ++i)
      ASSERT_NEAR(a.radiance.data[i], b.radiance.data[i], kDecodeRelative * top) << i;
  }
  // Too few rays to pay for a decode, or a decode over the memory limit: walk.
  const int64_t samples = field.shape().samples();
  EXPECT_FALSE(DecodePays(field, samples / 16 - 1, RenderOptions{}));
  EXPECT_TRUE(DecodePays(field, samples / 16, RenderOptions{}));
  RenderOptions nearest;
  nearest.interpolation = Interpolation::kNearest;
  EXPECT_FALSE(DecodePays(field, samples - 1, nearest));
  RenderOptions small;
  small.max_decode_bytes = static_cast<uint64_t>(samples) * 3 * sizeof(float) - 1;
  EXPECT_FALSE(DecodePays(field, samples, small));
}

// Two patches, one in front of the other: the nearer front face is seen.
TEST(Render, NearestFrontFaceWins) {
  Patch near_patch = LampLikePatch();
  Patch far_patch = near_patch;
  far_patch.origin.z() = 0.2;  // behind the first, seen from below
  far_patch.origin.x() -= 0.3;
  far_patch.width_m = 1.2;
  const LightField a = LambertianPanelLightField(MakeGridShape(2, 2, 8, 8), 1, 10.0);
  const LightField b = LambertianPanelLightField(MakeGridShape(2, 2, 8, 8), 1, 20.0);
  const PatchField fields[] = {{.patch = &far_patch, .dense = &b}, {.patch = &near_patch, .dense = &a}};
  const LookAtCamera cam = MakeLookAtCamera({0, 0, -3}, {0, 0, 0}, {0, 1, 0}, 20.0, 31, 21);
  RenderOptions options;
  options.interpolation = Interpolation::kNearest;
  const View view = RenderView(fields, cam.intrinsics, cam.camera_from_luminaire, options);
  // The image centre looks through the near patch's centre; the far patch is
  // wider, so the left and right edges of the patch band see it alone.
  const int cx = 15, cy = 10;
  EXPECT_FLOAT_EQ(view.radiance.data[static_cast<size_t>(cy) * 31 + cx], 10.0f);
  const Eigen::Vector2d side = cam.intrinsics.Project(cam.camera_from_luminaire * far_patch.PointAt(0.05, 0.5));
  const int sx = static_cast<int>(std::lround(side.x())), sy = static_cast<int>(std::lround(side.y()));
  ASSERT_GE(sx, 0);
  EXPECT_FLOAT_EQ(view.radiance.data[static_cast<size_t>(sy) * 31 + sx], 20.0f);
}

TEST(Render, IntersectPatchRules) {
  const Patch patch = LampLikePatch();
  // Straight up from below through the centre: a front hit.
  PatchHit hit = IntersectPatch(patch, {0, 0, -1}, {0, 0, 1});
  EXPECT_TRUE(hit.hit && hit.front);
  EXPECT_DOUBLE_EQ(hit.distance_m, 1.0);
  EXPECT_DOUBLE_EQ(hit.q[0], 0.5);
  EXPECT_DOUBLE_EQ(hit.q[1], 0.5);
  EXPECT_DOUBLE_EQ(hit.q[2], 0.5);  // d = -ray = N: mu = 0
  EXPECT_DOUBLE_EQ(hit.q[3], 0.5);
  // From above: a back hit.
  hit = IntersectPatch(patch, {0, 0, 1}, {0, 0, -1});
  EXPECT_TRUE(hit.hit);
  EXPECT_FALSE(hit.front);
  // Pointing away, parallel, outside.
  EXPECT_FALSE(IntersectPatch(patch, {0, 0, -1}, {0, 0, -1}).hit);
  EXPECT_FALSE(IntersectPatch(patch, {0, 0, -1}, {1, 0, 0}).hit);
  EXPECT_FALSE(IntersectPatch(patch, {0.4, 0, -1}, {0, 0, 1}).hit);
  // u along T, v along B = -y: the corner (u, v) = (1, 1) is at (0.3, -0.15).
  hit = IntersectPatch(patch, {0.29, -0.14, -1}, {0, 0, 1});
  EXPECT_NEAR(hit.q[0], 0.59 / 0.6, 1e-12);
  EXPECT_NEAR(hit.q[1], 0.29 / 0.3, 1e-12);
}

TEST(Render, LookAtCameraLooksAtItsTarget) {
  const LookAtCamera cam = MakeLookAtCamera({1, 2, 3}, {0.5, -1, 0}, {0, 0, 1}, 60.0, 101, 51);
  const Eigen::Vector2d p = cam.intrinsics.Project(cam.camera_from_luminaire * Eigen::Vector3d(0.5, -1, 0));
  EXPECT_NEAR(p.x(), 50.0, 1e-9);
  EXPECT_NEAR(p.y(), 25.0, 1e-9);
  // "Up" is up in the image (smaller y), and the horizontal field of view is 60 degrees.
  const Eigen::Vector2d above = cam.intrinsics.Project(cam.camera_from_luminaire * Eigen::Vector3d(0.5, -1, 0.1));
  EXPECT_LT(above.y(), 25.0);
  EXPECT_NEAR(cam.intrinsics.fx, 50.5 / std::tan(M_PI / 6), 1e-9);
  EXPECT_NEAR(cam.camera_from_luminaire.rotation.determinant(), 1.0, 1e-12);
}

// Ground truth for the whole chain: the view rendered from the spheres
// scene's true light field against the scene ray-traced directly from the
// same camera (the spheres glow and nothing reflects, so a traced ray is
// exact). They differ only by the light field's cell averaging.
TEST(Render, TrueLightFieldViewMatchesTheRayTracedScene) {
  const acquisition::Scene scene = acquisition::LoadScene(fs::path(NFP_SCENES_DIR) / "spheres.yaml");
  const Patch& patch = scene.patches[0];
  acquisition::TruthOptions truth;
  truth.first_samples = 2;  // one sample per half and cell: the views compare pixel means, not cells
  truth.target_relative_noise = 0;
  const LightField field = acquisition::TrueLightField(scene, patch, MakeGridShape(32, 32, 32, 32), truth);
  const acquisition::Tracer tracer(scene);
  // Compares luminance, the quantity a picture shows.
  for (double azimuth : {30.0, 200.0}) {
    const LookAtCamera cam = MakePatchCamera(patch, 35.0, azimuth, 30.0, 48, 48, 0.8);
    RenderOptions options;
    options.interpolation = Interpolation::kNearest;
    const View view = RenderLightFieldView(field, patch, cam.intrinsics, cam.camera_from_luminaire, options);
    const Pose luminaire_from_camera = cam.camera_from_luminaire.Inverse();
    double sum_ab = 0, sum_aa = 0, sum_bb = 0, sum_a = 0, sum_b = 0, sum_d2 = 0;
    int n = 0;
    for (int y = 0; y < 48; ++y)
      for (int x = 0; x < 48; ++x) {
        const size_t p = static_cast<size_t>(y) * 48 + x;
        if (view.coverage[p] != 1.0f) continue;
        acquisition::Ray ray{luminaire_from_camera.translation,
                             (luminaire_from_camera.rotation * cam.intrinsics.Unproject({double(x), double(y)})).normalized()};
        acquisition::Rng rng(1, 0, p);
        const Eigen::Vector3d rgb = tracer.Radiance(ray, rng, nullptr);
        const std::array<float, 3> traced_rgb = {float(rgb[0]), float(rgb[1]), float(rgb[2])};
        const double traced = DisplayLuminance(traced_rgb.data(), 3);
        const double rendered = DisplayLuminance(&view.radiance.data[p * 3], 3);
        sum_a += rendered;
        sum_b += traced;
        sum_ab += rendered * traced;
        sum_aa += rendered * rendered;
        sum_bb += traced * traced;
        sum_d2 += (rendered - traced) * (rendered - traced);
        ++n;
      }
    ASSERT_GT(n, 300);
    const double cov = sum_ab / n - sum_a / n * sum_b / n;
    const double correlation = cov / std::sqrt((sum_aa / n - sum_a / n * sum_a / n) * (sum_bb / n - sum_b / n * sum_b / n));
    const double relative_rms = std::sqrt(sum_d2 / n) / std::sqrt(sum_bb / n);
    // Cell averaging over 1/32 of the patch and of mu blurs the sharp sphere
    // rims: measured correlation 0.90 and 0.91, relative RMS 0.42 and 0.38
    // for these two views. A sign error in kappa or lambda (a mirrored
    // direction) gives correlation below 0.5 and relative RMS above 0.94.
    constexpr double kMinCorrelation = 0.85;
    constexpr double kMaxRelativeRms = 0.5;
    EXPECT_GT(correlation, kMinCorrelation) << "azimuth " << azimuth;
    EXPECT_LT(relative_rms, kMaxRelativeRms) << "azimuth " << azimuth;
  }
}

TEST(Render, PatchCameraLooksAtThePatchCentre) {
  const Patch patch = LampLikePatch();
  for (double off : {0.0, 30.0, 80.0}) {
    for (double azimuth : {0.0, 90.0, 200.0}) {
      const LookAtCamera cam = MakePatchCamera(patch, off, azimuth, 40.0, 64, 48, 2.0);
      const Eigen::Vector3d eye = cam.camera_from_luminaire.Inverse().translation;
      const Eigen::Vector3d centre = patch.PointAt(0.5, 0.5);
      EXPECT_NEAR((eye - centre).norm(), 2.0, 1e-12);
      EXPECT_NEAR(std::acos((eye - centre).normalized().dot(patch.normal)) * 180 / M_PI, off, 1e-6);
      const Eigen::Vector2d p = cam.intrinsics.Project(cam.camera_from_luminaire * centre);
      EXPECT_NEAR(p.x(), 31.5, 1e-9);
      EXPECT_NEAR(p.y(), 23.5, 1e-9);
      // Seen from the front: the centre pixel shows the patch.
      const LightField panel = LambertianPanelLightField(MakeGridShape(2, 2, 4, 4), 1, 1.0);
      const View view = RenderLightFieldView(panel, patch, cam.intrinsics, cam.camera_from_luminaire);
      EXPECT_EQ(view.coverage[24 * 64 + 32], 1.0f) << off << " " << azimuth;
    }
  }
  EXPECT_THROW(MakePatchCamera(patch, 90.0, 0.0, 40.0, 8, 8), Error);
}

TEST(Render, BadArgumentsAreErrors) {
  const Patch patch = LampLikePatch();
  const LightField panel = LambertianPanelLightField(MakeGridShape(2, 2, 4, 4), 1, 1.0);
  const LookAtCamera cam = MakeLookAtCamera({0, 0, -1}, {0, 0, 0}, {0, 1, 0}, 40.0, 8, 8);
  RenderOptions options;
  options.samples_per_axis = 0;
  EXPECT_THROW(RenderLightFieldView(panel, patch, cam.intrinsics, cam.camera_from_luminaire, options), Error);
  CameraIntrinsics bad = cam.intrinsics;
  bad.fx = 0;
  EXPECT_THROW(RenderLightFieldView(panel, patch, bad, cam.camera_from_luminaire), Error);
  Patch skew = patch;
  skew.tangent = {1, 0, 0.1};
  EXPECT_THROW(RenderLightFieldView(panel, skew, cam.intrinsics, cam.camera_from_luminaire), Error);
  const LightField rgb = LambertianPanelLightField(MakeGridShape(2, 2, 4, 4), 3, 1.0);
  const PatchField mixed[] = {{.patch = &patch, .dense = &panel}, {.patch = &patch, .dense = &rgb}};
  EXPECT_THROW(RenderView(mixed, cam.intrinsics, cam.camera_from_luminaire), Error);
  const PatchField neither[] = {{.patch = &patch}};
  EXPECT_THROW(RenderView(neither, cam.intrinsics, cam.camera_from_luminaire), Error);

  EXPECT_THROW(MakeLookAtCamera({0, 0, 1}, {0, 0, 0}, {0, 0, 1}, 40, 8, 8), Error);  // up along the view
  EXPECT_THROW(MakeLookAtCamera({0, 0, 0}, {0, 0, 0}, {0, 1, 0}, 40, 8, 8), Error);  // no direction
  EXPECT_THROW(MakeLookAtCamera({0, 0, 1}, {0, 0, 0}, {0, 1, 0}, 180, 8, 8), Error);
  EXPECT_THROW(MakeLookAtCamera({0, 0, 1}, {0, 0, 0}, {0, 1, 0}, 40, 0, 8), Error);

  EXPECT_EQ(ParseVector3("1,-2.5, 3e-1", "--from"), Eigen::Vector3d(1, -2.5, 0.3));
  EXPECT_THROW(ParseVector3("1,2", "--from"), Error);
  EXPECT_THROW(ParseVector3("1,2,x", "--from"), Error);
  EXPECT_THROW(ParseVector3("1,2,nan", "--from"), Error);
  EXPECT_THROW(ParseVector3("1,2,3,", "--from"), Error);
  EXPECT_EQ(ParseImageSize("640x480", "--size"), (std::array<int, 2>{640, 480}));
  EXPECT_THROW(ParseImageSize("640", "--size"), Error);
  EXPECT_THROW(ParseImageSize("0x480", "--size"), Error);
  EXPECT_THROW(ParseImageSize("64.5x48", "--size"), Error);
  const Pose pose = ParseRvecTvec("0,0,1.5,0.1,0.2,2", "--pose");
  EXPECT_NEAR(pose.rvec().z(), 1.5, 1e-12);
  EXPECT_EQ(pose.tvec(), Eigen::Vector3d(0.1, 0.2, 2));
  EXPECT_THROW(ParseRvecTvec("0,0,7,0,0,1", "--pose"), Error);
  try {
    ParseVector3("1,2", "--at");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.info().field, "--at");
    EXPECT_EQ(e.info().value, "1,2");
  }
}

TEST(Render, CameraFilesInBothLayouts) {
  const fs::path dir = fs::temp_directory_path() / ("nfp_render_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  acquisition::CameraPosesRecord record;
  record.true_camera = MakeLookAtCamera({0, 0, -1}, {0, 0, 0}, {0, 1, 0}, 40.0, 320, 240).intrinsics;
  record.true_camera.distortion[0] = -0.05;
  record.true_camera.distortion[4] = 0.01;
  record.nominal_camera = record.true_camera;
  acquisition::WriteCameraPosesYaml(dir / "camera_poses.yaml", record);
  const CameraIntrinsics read = ReadCameraIntrinsicsFile(dir / "camera_poses.yaml");
  EXPECT_EQ(read.width_px, 320);
  EXPECT_EQ(read.fx, record.true_camera.fx);
  EXPECT_EQ(read.cy, record.true_camera.cy);
  EXPECT_EQ(read.distortion, record.true_camera.distortion);

  WriteFileAtomic(dir / "rig.yaml", std::string("camera: {width_px: 64, height_px: 48, fx: 50, fy: 51, cx: 31.5, cy: 23.5}\n"));
  const CameraIntrinsics rig = ReadCameraIntrinsicsFile(dir / "rig.yaml");
  EXPECT_EQ(rig.fy, 51);

  WriteFileAtomic(dir / "bad.yaml",
                  std::string("image_width: 64\nimage_height: 48\ncamera_matrix: {rows: 3, cols: 3, dt: d, data: [50, 1, 31, 0, 50, 23, 0, 0, 1]}\n"));
  try {
    ReadCameraIntrinsicsFile(dir / "bad.yaml");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.yaml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("camera_matrix"), std::string::npos) << e.what();
  }
  WriteFileAtomic(dir / "none.yaml", std::string("width: 3\n"));
  EXPECT_THROW(ReadCameraIntrinsicsFile(dir / "none.yaml"), Error);
  fs::remove_all(dir);
}

View ConstantView(int w, int h, float value, float coverage) {
  View v;
  v.radiance = {w, h, 3, std::vector<float>(static_cast<size_t>(w) * h * 3, value)};
  v.coverage.assign(static_cast<size_t>(w) * h, coverage);
  return v;
}

TEST(Pictures, ToneMapIsSrgb) {
  View v = ConstantView(3, 1, 0.0f, 1.0f);
  const float values[3] = {2.0f, 1.0f, 0.00155f};  // exposure 0.5: 1, 0.5, 0.000775 (linear segment)
  for (int p = 0; p < 3; ++p)
    for (int c = 0; c < 3; ++c) v.radiance.data[p * 3 + c] = values[p];
  const Rgb8Image img = ToneMap(v, 0.5);
  EXPECT_EQ(img.rgb[0], 255);
  // IEC 61966-2-1: 1.055 * 0.5^(1/2.4) - 0.055 = 0.73536, times 255 = 187.5.
  EXPECT_EQ(img.rgb[3], 188);
  EXPECT_EQ(img.rgb[6], static_cast<uint8_t>(std::lround(12.92 * 0.000775 * 255)));
  EXPECT_THROW(ToneMap(v, 0.0), Error);
  EXPECT_THROW(ToneMap(v, std::nan("")), Error);
}

TEST(Pictures, AutoExposureUsesCoveredPixels) {
  View v = ConstantView(100, 1, 0.0f, 1.0f);
  for (int p = 0; p < 100; ++p)
    for (int c = 0; c < 3; ++c) v.radiance.data[p * 3 + c] = static_cast<float>(p + 1);
  v.coverage[99] = 0.0f;  // the brightest pixel is background: ignored
  EXPECT_DOUBLE_EQ(AutoExposure(v, 1.0), 1.0 / 99.0);
  // 99 covered values 1..99: the 0.5 quantile is the 50th smallest.
  EXPECT_NEAR(AutoExposure(v, 0.5), 1.0 / 50.0, 1e-12);
  EXPECT_DOUBLE_EQ(AutoExposure(ConstantView(4, 4, 0.0f, 1.0f)), 1.0);
  EXPECT_THROW(AutoExposure(v, 0.0), Error);
}

TEST(Pictures, ComparisonAndPngRoundTrip) {
  const View truth = ConstantView(10, 6, 100.0f, 1.0f);
  View compressed = truth;
  for (int c = 0; c < 3; ++c) compressed.radiance.data[(2 * 10 + 3) * 3 + c] = 110.0f;  // one pixel off by 10
  ComparisonOptions options;
  options.gap_px = 2;
  const Comparison cmp = MakeComparison(truth, compressed, options);
  EXPECT_EQ(cmp.picture.width, 34);
  EXPECT_EQ(cmp.picture.height, 6);
  EXPECT_DOUBLE_EQ(cmp.exposure, 1.0 / 100.0);
  EXPECT_NEAR(cmp.max_abs_difference, 10.0, 1e-4);
  EXPECT_NEAR(cmp.rms_difference, std::sqrt(100.0 / 60.0), 1e-6);
  EXPECT_NEAR(cmp.rms_truth, 100.0, 1e-6);
  EXPECT_DOUBLE_EQ(cmp.difference_scale, cmp.max_abs_difference);
  // The truth panel is white at this exposure; the odd pixel is the top of
  // the colour map in the third panel, brighter than its neighbours.
  EXPECT_EQ(cmp.picture.rgb[0], 255);
  auto at = [&](int x, int y, int c) { return cmp.picture.rgb[(static_cast<size_t>(y) * 34 + x) * 3 + c]; };
  const int third = 2 * (10 + 2);
  EXPECT_GT(at(third + 3, 2, 0) + at(third + 3, 2, 1), at(third + 4, 2, 0) + at(third + 4, 2, 1));
  EXPECT_EQ(at(10, 0, 0), 0);  // the gap

  const fs::path path = fs::temp_directory_path() / ("nfp_render_cmp_" + std::to_string(::getpid()) + ".png");
  WritePng8(path, cmp.picture);
  const cv::Mat back = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(back.type(), CV_8UC3);
  ASSERT_EQ(back.cols, 34);
  for (int y = 0; y < 6; ++y)
    for (int x = 0; x < 34; ++x)
      for (int c = 0; c < 3; ++c) ASSERT_EQ(back.at<cv::Vec3b>(y, x)[2 - c], at(x, y, c));
  fs::remove(path);
  EXPECT_THROW(MakeComparison(truth, ConstantView(10, 5, 1.0f, 1.0f)), Error);
  EXPECT_THROW(WriteView(path.string() + ".bmp", truth), Error);
}

}  // namespace
}  // namespace nfp::render
