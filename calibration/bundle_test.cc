// Bundle's covariance (bundle.h): the pose blocks it derives from the global
// ones by block elimination against Ceres asked for the same blocks directly
// on the same problem (one back-substitution per pose column: the quadratic
// way the calibration no longer takes).
#include "bundle.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "nfp/acquisition/rig.h"
#include "synthetic_views.h"

namespace nfp::calibration::internal {
namespace {

namespace fs = std::filesystem;

// The same normal equations inverted two ways (Ceres's sparse QR against the
// Schur complement): they agree to rounding, far below a millionth of the
// largest entry of each block.
constexpr double kSameAlgebraRelTolerance = 1e-6;

double RelativeDifference(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / b.cwiseAbs().maxCoeff();
}

TEST(Bundle, PoseCovarianceEqualsCeresAskedForThePoseBlocks) {
  const acquisition::RigSpec rig = acquisition::LoadRigSpec(fs::path(NFP_SIM_RIGS_DIR) / "default.yaml");
  const Synthetic s = MakeSynthetic(rig, 0.1, 7, 12);
  CalibrateOptions options;
  options.lens = LensModel::kK1K2P;
  options.rig = RigModel::kFreePoses;
  CalibrateSummary summary;
  const CheckedViews checked = CheckViews(s.views, &s.capture, rig.board, summary);
  std::vector<ViewData> data = UsableViews(s.views, &s.capture, rig.board, options, summary);
  const InitialCamera start = StartCamera(data, &s.capture, options, checked.width, checked.height, summary);
  bool fix_pp = false;
  Params p = StartParams(start, &s.capture, options, checked.width, checked.height, data, fix_pp, summary);
  Context ctx{data, &s.capture, options, 1};
  const Model model{LensModel::kK1K2P, RigModel::kFreePoses, false};
  std::vector<int> all(data.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  Bundle bundle(ctx, model, p, all, false);
  ASSERT_TRUE(bundle.Solve().converged);
  const Covariance mine = bundle.ComputeCovariance(1.0);
  ASSERT_TRUE(mine.ok);

  // The same problem at the same point, and Ceres's covariance of every block.
  Params q = p;
  ceres::Problem problem;
  ceres::LossFunction* loss = new ceres::HuberLoss(options.robust_loss_scale_px);
  for (size_t v = 0; v < data.size(); ++v) {
    for (size_t k = 0; k < data[v].points.size(); ++k) {
      problem.AddResidualBlock(PoseReprojection::Create(data[v].pixels[k], data[v].points[k]), loss,
                               q.intrinsics.data(), q.distortion.data(), q.pose[v].data());
    }
  }
  const std::vector<int> free = FreeDistortionCoefficients(LensModel::kK1K2P);
  std::vector<int> held;
  for (int i = 0; i < kDistortionSize; ++i) {
    if (std::find(free.begin(), free.end(), i) == free.end()) held.push_back(i);
  }
  problem.SetManifold(q.distortion.data(), new ceres::SubsetManifold(kDistortionSize, held));
  ceres::Covariance::Options o;
  o.algorithm_type = ceres::SPARSE_QR;
  ceres::Covariance cov(o);
  std::vector<std::pair<const double*, const double*>> pairs = {{q.intrinsics.data(), q.intrinsics.data()}};
  int positions = 0;
  for (size_t v = 0; v < data.size(); ++v) {
    if (!data[v].position) continue;
    ++positions;
    pairs.insert(pairs.end(), {{q.pose[v].data(), q.pose[v].data()},
                               {q.pose[v].data(), q.intrinsics.data()},
                               {q.pose[v].data(), q.distortion.data()}});
  }
  ASSERT_GE(positions, 8);
  ASSERT_TRUE(cov.Compute(pairs, &problem));
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  for (size_t v = 0; v < data.size(); ++v) {
    if (!data[v].position) continue;
    RowMajor pose(6, 6), pose_intrinsics(6, 4), pose_distortion(6, kDistortionSize);
    ASSERT_TRUE(cov.GetCovarianceBlock(q.pose[v].data(), q.pose[v].data(), pose.data()));
    ASSERT_TRUE(cov.GetCovarianceBlock(q.pose[v].data(), q.intrinsics.data(), pose_intrinsics.data()));
    ASSERT_TRUE(cov.GetCovarianceBlock(q.pose[v].data(), q.distortion.data(), pose_distortion.data()));
    EXPECT_LT(RelativeDifference(mine.pose[v], pose), kSameAlgebraRelTolerance) << "view " << v;
    EXPECT_LT(RelativeDifference(mine.pose_global[v].leftCols(4), pose_intrinsics), kSameAlgebraRelTolerance)
        << "view " << v;
    EXPECT_LT(RelativeDifference(mine.pose_global[v].block(0, kDistortionOffset, 6, kDistortionSize), pose_distortion),
              kSameAlgebraRelTolerance)
        << "view " << v;
  }
}

}  // namespace
}  // namespace nfp::calibration::internal
