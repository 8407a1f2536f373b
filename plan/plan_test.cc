// The planner's mechanics on a small simulated lamp capture, and the
// positions.yaml it writes. Whether a plan beats a uniform layout is measured
// in docs/plan.md (scripts/plan_check.py), not asserted here.
#include "nfp/plan/plan.h"

#include <gtest/gtest.h>

#include <cmath>

#include "nfp/acquisition/positions_yaml.h"
#include "nfp/core/error.h"
#include "fuzz/positions_yaml_fuzz.h"
#include "resample/test_captures.h"

namespace nfp::plan {
namespace {

namespace fs = std::filesystem;
using resample::testing::SimulatedCapture;
using resample::testing::TestRoot;
using resample::testing::TrueCalibration;

fs::path LampCapture() { return SimulatedCapture({.name = "plan_lamp", .scene = "lamp"}, 20); }

Eigen::Vector2d MuOf(const Patch& patch, const acquisition::GantryGeometry& gantry, const acquisition::GantryAngles& a) {
  const acquisition::Pose pose = acquisition::NominalCameraFromLuminaire(gantry, a);
  const Eigen::Vector3d d = (-(pose.rotation.transpose() * pose.translation) - patch.PointAt(0.5, 0.5)).normalized();
  return {d.dot(patch.tangent), d.dot(patch.bitangent())};
}

TEST(Plan, KeepsTheFirstPassAndAddsWithinItsReach) {
  const fs::path dir = LampCapture();
  const acquisition::CaptureManifest m = acquisition::ReadCaptureManifest(dir);
  const calibration::Calibration cal = TrueCalibration(dir);
  PlanOptions o;
  o.add = 10;
  o.grid = GridShape{{8, 8, 8, 8}};
  o.threads = 2;
  PlanSummary s;
  const acquisition::PositionList list = PlanPositions(m, cal, m.patches[0], o, &s);
  ASSERT_EQ(s.kept, 20);
  ASSERT_EQ(s.added, 10);
  ASSERT_EQ(list.positions.size(), 30u);
  double reach = 0;
  for (int i = 0; i < 20; ++i) {
    EXPECT_FALSE(list.positions[i].planned);
    EXPECT_EQ(list.positions[i].angles.latitude_deg, m.positions[i].nominal_angles.latitude_deg);
    EXPECT_EQ(list.positions[i].angles.longitude_deg, m.positions[i].nominal_angles.longitude_deg);
    reach = std::max(reach, MuOf(m.patches[0], m.gantry, list.positions[i].angles).norm());
  }
  for (int i = 20; i < 30; ++i) {
    EXPECT_TRUE(list.positions[i].planned);
    EXPECT_GT(list.positions[i].score, 0.0);
    // Greedy on a measure that only falls as cameras are added: scores never rise.
    if (i > 20) {
      EXPECT_LE(list.positions[i].score, list.positions[i - 1].score);
    }
    // Nominal angles of the kept ones against the calibration's centres: a
    // few mm of rig error, far below the 1e-2 of a grazing camera's mu.
    EXPECT_LE(MuOf(m.patches[0], m.gantry, list.positions[i].angles).norm(), reach + 1e-2);
  }
  EXPECT_GT(s.predicted_remaining, 0.0);
  EXPECT_LT(s.predicted_remaining, 1.0);
}

// Without the detail weight the first pick is the candidate farthest (in mu)
// from every camera, found here by brute force over the same candidates.
TEST(Plan, GapsOnlyPicksTheLargestGapFirst) {
  const fs::path dir = LampCapture();
  const acquisition::CaptureManifest m = acquisition::ReadCaptureManifest(dir);
  const calibration::Calibration cal = TrueCalibration(dir);
  const Patch& patch = m.patches[0];
  PlanOptions o;
  o.add = 1;
  o.grid = GridShape{{4, 4, 8, 8}};
  o.weigh_by_detail = false;
  o.candidates = 600;
  o.threads = 2;
  const acquisition::PositionList list = PlanPositions(m, cal, patch, o);
  ASSERT_EQ(list.positions.size(), 21u);

  std::vector<Eigen::Vector2d> cameras;
  for (const auto& p : cal.positions) {
    const Eigen::Vector3d d = (-(p.camera_from_luminaire.rotation.transpose() * p.camera_from_luminaire.translation) -
                               patch.PointAt(0.5, 0.5)).normalized();
    if (d.dot(patch.normal) > 0) cameras.push_back({d.dot(patch.tangent), d.dot(patch.bitangent())});
  }
  double reach = 0;
  for (const auto& c : cameras) reach = std::max(reach, c.norm());
  double best = -1;
  for (const acquisition::GantryAngles& a : acquisition::EqualAreaPositions(acquisition::Hemisphere::kLower, 600)) {
    const Eigen::Vector2d mu = MuOf(patch, m.gantry, a);
    const acquisition::Pose pose = acquisition::NominalCameraFromLuminaire(m.gantry, a);
    const Eigen::Vector3d d = (-(pose.rotation.transpose() * pose.translation) - patch.PointAt(0.5, 0.5)).normalized();
    if (d.dot(patch.normal) <= 0 || mu.norm() > reach) continue;
    double nearest = 2;
    for (const auto& c : cameras) nearest = std::min(nearest, (mu - c).norm());
    best = std::max(best, nearest);
  }
  const Eigen::Vector2d picked = MuOf(patch, m.gantry, list.positions[20].angles);
  double nearest = 2;
  for (const auto& c : cameras) nearest = std::min(nearest, (picked - c).norm());
  EXPECT_DOUBLE_EQ(nearest, best);
}

TEST(Plan, BadOptionsNameTheField) {
  const fs::path dir = LampCapture();
  const acquisition::CaptureManifest m = acquisition::ReadCaptureManifest(dir);
  const calibration::Calibration cal = TrueCalibration(dir);
  PlanOptions o;
  try {
    PlanPositions(m, cal, m.patches[0], o);  // add = 0
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.info().field, "add");
  }
  calibration::Calibration two = cal;
  for (size_t i = 2; i < two.positions.size(); ++i) two.positions[i].used = false;
  o.add = 1;
  try {
    PlanPositions(m, two, m.patches[0], o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.info().field, "positions");
  }
}

TEST(PositionsYaml, RoundTripsExactly) {
  acquisition::PositionList list;
  list.source = "a \"quoted\" source";
  list.positions.push_back({.angles = {-90, 0}});
  list.positions.push_back({.angles = {-41.81031489577861, 67.5}, .planned = true, .score = 0.1 + 0.2});
  const fs::path path = TestRoot() / "positions.yaml";
  acquisition::WritePositionsYaml(path, list);
  const acquisition::PositionList back = acquisition::ReadPositionsYaml(path);
  EXPECT_EQ(back.source, list.source);
  ASSERT_EQ(back.positions.size(), 2u);
  EXPECT_EQ(back.positions[1].angles.latitude_deg, -41.81031489577861);  // shortest round-trip text
  EXPECT_EQ(back.positions[1].score, 0.1 + 0.2);
  EXPECT_TRUE(back.positions[1].planned);
  EXPECT_FALSE(back.positions[0].planned);
}

TEST(PositionsYaml, BadFilesNameTheField) {
  auto field = [](const std::string& text) {
    try {
      acquisition::ParsePositionsYaml(text, "p.yaml");
    } catch (const Error& e) {
      return e.info().field;
    }
    return std::string("(no error)");
  };
  const std::string head = "format: nfp-positions\nformat_version: 1\n";
  EXPECT_EQ(field("format: other\nformat_version: 1\npositions: [{latitude_deg: 0, longitude_deg: 0}]\n"), "format");
  EXPECT_EQ(field("format: nfp-positions\nformat_version: 2\npositions: [{latitude_deg: 0, longitude_deg: 0}]\n"),
            "format_version");
  EXPECT_EQ(field(head + "positions: []\n"), "positions");
  EXPECT_EQ(field(head + "positions: [{latitude_deg: -91, longitude_deg: 0}]\n"), "positions[0].latitude_deg");
  EXPECT_EQ(field(head + "positions: [{latitude_deg: 0, longitude_deg: .nan}]\n"), "positions[0].longitude_deg");
  EXPECT_EQ(field(head + "positions: [{latitude_deg: 0, longitude_deg: 0, roll_deg: 3}]\n"), "positions[0].roll_deg");
  EXPECT_EQ(field(head + "positions: [{latitude_deg: 0, longitude_deg: 0, score: -1}]\n"), "positions[0].score");
}

// The fuzzer's seeds parse and round-trip; its regressions (every input it
// ever crashed on, and hand-made bad files) end in nfp::Error or parse, as
// the harness demands, without aborting.
TEST(PositionsYaml, FuzzSeedsAndRegressions) {
  const fs::path scratch = TestRoot() / "fuzz_positions.yaml";
  int seeds = 0, regressions = 0;
  for (const auto& e : fs::directory_iterator(fs::path(NFP_SOURCE_DIR) / "fuzz/corpus_positions_yaml")) {
    EXPECT_TRUE(fuzz::FuzzPositionsYaml(ReadFile(e.path(), 1 << 20), scratch.string())) << e.path();
    ++seeds;
  }
  for (const auto& e : fs::directory_iterator(fs::path(NFP_SOURCE_DIR) / "fuzz/regressions_positions_yaml")) {
    fuzz::FuzzPositionsYaml(ReadFile(e.path(), 1 << 20), scratch.string());
    ++regressions;
  }
  EXPECT_GE(seeds, 2);
  EXPECT_GE(regressions, 1);
}

}  // namespace
}  // namespace nfp::plan
