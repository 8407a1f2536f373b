#include "nfp/acquisition/capture.h"

#include <gtest/gtest.h>

#include "nfp/test_support/rig_text.h"

#include <filesystem>
#include <map>
#include <thread>
#include <OpenImageIO/imageio.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "nfp/acquisition/capture_manifest.h"
#include "nfp/acquisition/poses_yaml.h"
#include "nfp/acquisition/sensor.h"
#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "nfp/io/image.h"
#include "nfp/io/npy.h"
#include "nfp/io/yaml.h"
#include "capture_manifest_fuzz.h"

namespace nfp::acquisition {
namespace {

namespace fs = std::filesystem;

using test_support::Replace;

// The default rig, shrunk to test size: 3 positions, 2 views, a 320 x 240
// camera, one exposure; optionally a chessboard instead of the ChArUco board.
fs::path SmallRig(const fs::path& dir, bool chessboard) {
  std::string text = ReadFile(fs::path(NFP_SIM_RIGS_DIR) / "default.yaml", 1 << 20);
  text = Replace(text, "count: 80", "count: 3");
  text = Replace(text, "views: 12", "views: 2");
  text = test_support::ShrinkDefaultCamera(text, 2);
  text = Replace(text, "luminance_s: [0.0005, 0.004, 0.032]", "luminance_s: [0.004]");
  if (chessboard) {
    text = Replace(text, "type: charuco\n  squares_x: 10\n  squares_y: 8\n",
                   "type: chessboard\n  inner_corners_x: 9\n  inner_corners_y: 7\n");
    text = Replace(text, "  marker_length_m: 0.0375\n  dictionary: DICT_5X5_100\n", "");
    // The pattern's first inner corner is its origin: centre it on the axis.
    text = Replace(text, "tvec_m: [-0.25, -0.2, 0]", "tvec_m: [-0.2, -0.15, 0]");
  }
  const fs::path path = dir / (chessboard ? "rig_chess.yaml" : "rig.yaml");
  WriteFileAtomic(path, text);
  return path;
}

class Capture : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("nfp_capture_test_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    options_.truth_grid = GridShape{{4, 4, 8, 8}};
    options_.truth_first_samples = 2;  // the capture layout is under test, not the truth
    options_.truth_target_noise = 0;
  }
  void TearDown() override { fs::remove_all(dir_); }

  SimulateSummary Simulate(const fs::path& rig_file, const fs::path& out) {
    const fs::path scene_file = fs::path(NFP_SCENES_DIR) / "lamp.yaml";
    return SimulateCapture(LoadRigSpec(rig_file), LoadScene(scene_file), rig_file, scene_file, out, options_);
  }

  fs::path dir_;
  SimulateOptions options_;
};

TEST_F(Capture, WritesTheLayoutAndAManifestThatDescribesIt) {
  const fs::path out = dir_ / "cap";
  const SimulateSummary s = Simulate(SmallRig(dir_, false), out);
  EXPECT_EQ(s.positions, 3);
  EXPECT_EQ(s.intrinsics_views, 2);
  EXPECT_EQ(s.frames, 2 + 3 * 2);
  EXPECT_GT(s.rays, 0u);
  const io::YamlMap m = io::YamlMap::LoadFile(out / "capture.yaml");
  EXPECT_EQ(m.String("format"), "nearfield-capture");
  // Without a photometric section the simulator writes version 1, which older readers read.
  EXPECT_EQ(m.Integer("format_version"), 1);
  const auto positions = m.MapList("positions");
  ASSERT_EQ(positions.size(), 3u);
  for (const io::YamlMap& p : positions) {
    const io::Png16 target = io::ReadPng16(out / p.Map("target").String("file"));
    EXPECT_EQ(target.width, 320);
    EXPECT_EQ(target.height, 240);
    EXPECT_EQ(target.channels, 1);
    for (const io::YamlMap& f : p.MapList("luminance")) EXPECT_TRUE(fs::exists(out / f.String("file")));
  }
  for (const io::YamlMap& v : m.MapList("intrinsics")) EXPECT_TRUE(fs::exists(out / v.String("file")));
  const LightField truth = io::ReadLightFieldNpy(out / "truth" / "lightfield_opening.npy");
  EXPECT_EQ(truth.shape(), options_.truth_grid);
  const CameraPosesRecord poses = ReadCameraPosesYaml(out / "truth" / "camera_poses.yaml");
  EXPECT_EQ(poses.true_camera_from_luminaire.size(), 3u);
  // No temporary left beside the capture.
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir_)) entries += e.is_directory();
  EXPECT_EQ(entries, 1);
}

// Every number scalar of `node` (recursively) that is not an integer.
void CollectReals(const YAML::Node& node, std::vector<std::string>& out) {
  if (node.IsScalar()) {
    const std::string& s = node.Scalar();
    double x = 0;
    if (s.find_first_of(".e") != std::string::npos && YAML::convert<double>::decode(node, x)) out.push_back(s);
  } else if (node.IsSequence()) {
    for (const YAML::Node& item : node) CollectReals(item, out);
  } else if (node.IsMap()) {
    for (auto it = node.begin(); it != node.end(); ++it) CollectReals(it->second, out);
  }
}

// capture.yaml is read by people: numbers in their shortest exact form
// (0.025, not 0.025000000000000001), and each still reads back exactly.
TEST_F(Capture, ManifestNumbersAreInTheirShortestExactForm) {
  const fs::path out = dir_ / "cap";
  options_.write_truth_light_field = false;
  Simulate(SmallRig(dir_, true), out);
  const std::string text = ReadFile(out / "capture.yaml", 1 << 20);
  std::vector<std::string> reals;
  CollectReals(YAML::Load(text), reals);
  ASSERT_GT(reals.size(), 20u);  // lengths, angles, exposures, sensor, lens
  for (const std::string& s : reals) EXPECT_EQ(io::YamlNumber(std::stod(s)), s);
  EXPECT_NE(text.find("square_length_m: 0.05\n"), std::string::npos) << text;
  // The manifest written that way reads back to the same capture.
  EXPECT_EQ(ReadCaptureManifest(out).board.square_length_m(), 0.05);
}

TEST_F(Capture, SameSeedSameBytes) {
  const fs::path rig = SmallRig(dir_, false);
  options_.write_truth_light_field = false;
  Simulate(rig, dir_ / "a");
  options_.threads = 1;  // and the thread count does not matter
  Simulate(rig, dir_ / "b");
  for (const char* file : {"capture.yaml", "positions/0001/target.png", "positions/0002/luminance_0.png",
                           "intrinsics/view_0001.png", "truth/camera_poses.yaml"}) {
    EXPECT_EQ(ReadFile(dir_ / "a" / file, 1 << 24), ReadFile(dir_ / "b" / file, 1 << 24)) << file;
  }
}

// Every regular file under `dir`, by path relative to it, with its bytes.
std::map<std::string, std::string> Files(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) out[fs::relative(e.path(), dir).string()] = ReadFile(e.path(), 1 << 24);
  }
  return out;
}

TEST_F(Capture, ShardsMergeToTheOneProcessCaptureWhateverTheirNumber) {
  const fs::path rig = SmallRig(dir_, false);
  options_.write_truth_light_field = false;  // truth.yaml records seconds
  Simulate(rig, dir_ / "one");
  // Two workers at the same time, then three one after the other.
  std::vector<std::thread> workers;
  for (int k = 0; k < 2; ++k) {
    workers.emplace_back([this, rig, k] {
      SimulateOptions o = options_;
      o.shard = k;
      o.shards = 2;
      o.threads = 1;
      const fs::path scene_file = fs::path(NFP_SCENES_DIR) / "lamp.yaml";
      SimulateCapture(LoadRigSpec(rig), LoadScene(scene_file), rig, scene_file, dir_ / ("two_" + std::to_string(k)), o);
    });
  }
  for (std::thread& w : workers) w.join();
  MergeCaptureShards({dir_ / "two_1", dir_ / "two_0"}, dir_ / "merged_two");
  options_.shards = 3;
  std::vector<fs::path> three;
  for (int k = 0; k < 3; ++k) {
    options_.shard = k;
    three.push_back(dir_ / ("three_" + std::to_string(k)));
    Simulate(rig, three.back());
  }
  EXPECT_FALSE(fs::exists(three[1] / "intrinsics"));  // shard 0's
  EXPECT_TRUE(fs::exists(three[2] / "positions/0002/target.png"));
  EXPECT_FALSE(fs::exists(three[2] / "positions/0001"));
  MergeCaptureShards(three, dir_ / "merged_three");
  const std::map<std::string, std::string> one = Files(dir_ / "one");
  ASSERT_GT(one.size(), 8u);  // manifest, poses, rig and scene, 2 views, 3 positions' frames
  EXPECT_TRUE(one == Files(dir_ / "merged_two"));
  EXPECT_TRUE(one == Files(dir_ / "merged_three"));
}

TEST_F(Capture, MergeRefusesAMissingRepeatedOrForeignShard) {
  const fs::path rig = SmallRig(dir_, false);
  options_.write_truth_light_field = false;
  options_.shards = 2;
  for (int k = 0; k < 2; ++k) {
    options_.shard = k;
    Simulate(rig, dir_ / ("s" + std::to_string(k)));
  }
  auto refused = [&](const std::vector<fs::path>& shards, const std::string& says) {
    const fs::path out = dir_ / "merged";
    try {
      MergeCaptureShards(shards, out);
      ADD_FAILURE() << "merged, expected: " << says;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(out));
  };
  refused({dir_ / "s0"}, "do not make a whole capture");
  refused({dir_ / "s0", dir_ / "s1", dir_ / "s1"}, "is in two shards");
  // A shard of another simulation (another rig) disagrees on the manifest.
  WriteFileAtomic(dir_ / "s1" / kShardManifestFile, ReadFile(dir_ / "s1" / kShardManifestFile, 1 << 24) + "# other\n");
  refused({dir_ / "s0", dir_ / "s1"}, "not of one simulation");
  refused({}, "no shard directories");
  options_.shard = 2;
  EXPECT_THROW(Simulate(rig, dir_ / "s2"), Error);  // shard >= shards
}

TEST_F(Capture, FloatFramesAreTheUnroundedDn) {
  // Same noise draws, no quantization: a PNG sample's DN and the EXR's value
  // agree to the rounding, 0.5 DN, wherever the ADC did not clip.
  constexpr double kRoundingDn = 0.5 + 1e-3;  // plus float32 storage of DN < 4096
  const fs::path rig_file = SmallRig(dir_, false);
  options_.write_truth_light_field = false;
  Simulate(rig_file, dir_ / "png");
  options_.float_frames = true;
  Simulate(rig_file, dir_ / "exr");
  EXPECT_FALSE(fs::exists(dir_ / "exr/positions/0000/luminance_0.png"));
  const int bits = LoadRigSpec(rig_file).sensor.bit_depth;
  const io::Png16 png = io::ReadPng16(dir_ / "png/positions/0000/luminance_0.png");
  auto in = OIIO::ImageInput::open((dir_ / "exr/positions/0000/luminance_0.exr").string());
  ASSERT_TRUE(in);
  ASSERT_EQ(in->spec().width, png.width);
  std::vector<float> exr(png.samples.size());
  ASSERT_TRUE(in->read_image(0, 0, 0, 1, OIIO::TypeDesc::FLOAT, exr.data()));
  int compared = 0;
  for (size_t i = 0; i < exr.size(); ++i) {
    const int dn = FromPngSample(png.samples[i], bits);
    if (dn <= 0 || dn >= (1 << bits) - 1) continue;
    ASSERT_NEAR(exr[i], dn, kRoundingDn) << "sample " << i;
    ++compared;
  }
  EXPECT_GT(compared, png.width * png.height / 2);
}

TEST_F(Capture, ManifestReadsBackWhatTheSimulatorWrote) {
  const fs::path rig_file = SmallRig(dir_, false);
  options_.write_truth_light_field = false;
  const fs::path out = dir_ / "cap";
  Simulate(rig_file, out);
  const RigSpec rig = LoadRigSpec(rig_file);
  const CaptureManifest m = ReadCaptureManifest(out);
  EXPECT_TRUE(m.simulated);
  EXPECT_EQ(m.rig_type, "two_axis_gantry");
  EXPECT_EQ(m.gantry.arm_length_m, rig.gantry.arm_length_m);
  EXPECT_EQ(m.nominal_camera.fx, rig.camera.fx);
  EXPECT_EQ(m.nominal_camera.distortion, rig.camera.distortion);
  EXPECT_EQ(m.sensor.bit_depth, rig.sensor.bit_depth);
  EXPECT_EQ(m.png_sample_shift, 16 - rig.sensor.bit_depth);
  EXPECT_EQ(m.channels, std::vector<std::string>{"Y"});
  EXPECT_EQ(m.board.type(), BoardType::kCharuco);
  EXPECT_EQ(m.board.squares_x(), rig.board.squares_x());
  EXPECT_LT((m.luminaire_from_board.translation - rig.luminaire_from_board.translation).norm(), 1e-15);
  ASSERT_EQ(m.patches.size(), 1u);
  EXPECT_EQ(m.patches[0].name, "opening");
  EXPECT_EQ(m.intrinsics.size(), 2u);
  ASSERT_EQ(m.positions.size(), 3u);
  const RigRealisation real = RealiseRig(rig);
  for (size_t i = 0; i < m.positions.size(); ++i) {
    EXPECT_EQ(m.positions[i].index, static_cast<int>(i));
    EXPECT_TRUE(fs::is_regular_file(m.positions[i].target.path));
    EXPECT_EQ(m.positions[i].luminance.size(), 1u);
    const Pose nominal = m.NominalCameraFromLuminaire(i);
    EXPECT_LT((nominal.translation - real.nominal_camera_from_luminaire[i].translation).norm(), 1e-12);
  }
  EXPECT_THROW(m.FindPatch("window"), Error);
}

TEST_F(Capture, ManifestErrorsNameTheLineAndField) {
  const fs::path rig_file = SmallRig(dir_, false);
  options_.write_truth_light_field = false;
  const fs::path out = dir_ / "cap";
  Simulate(rig_file, out);
  const std::string good = ReadFile(out / "capture.yaml", 1 << 20);
  struct Case {
    std::string from, to, field;
  };
  const std::vector<Case> cases = {
      {"positions/0001/target.png", "positions/0001/missing.png", "positions[1].target.file"},
      {"positions/0001/target.png", "../outside.png", "positions[1].target.file"},
      {"positions/0001/target.png", "/etc/passwd", "positions[1].target.file"},
      {"index: 2", "index: 1", "positions[2].index"},
      {"format_version: 1", "format_version: 7", "format_version"},
      {"png_sample_shift: 4", "png_sample_shift: 3", "sensor.png_sample_shift"},
      {"channels: [Y]", "channels: [Y, Z]", "sensor.channels"},
      {"simulated: true", "simulated: true\nsimulatd: true", "simulatd"},
      {"arm_length_m: 1", "arm_length_m: .nan", "rig.arm_length_m"},
  };
  for (const Case& c : cases) {
    WriteFileAtomic(out / "capture.yaml", Replace(good, c.from, c.to));
    try {
      ReadCaptureManifest(out);
      ADD_FAILURE() << "accepted " << c.to;
    } catch (const Error& e) {
      EXPECT_EQ(e.info().field, c.field) << e.what();
      EXPECT_GT(e.info().line, 0) << e.what();
      EXPECT_NE(std::string(e.what()).find("capture.yaml"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(ReadCaptureManifest(dir_ / "nothing"), Error);
}

// nfp check's reading: every broken section and entry at once, each with the
// field and line the strict reader would name for it alone.
TEST_F(Capture, ManifestProblemsAreListedAllAtOnce) {
  options_.write_truth_light_field = false;
  const fs::path out = dir_ / "cap";
  Simulate(SmallRig(dir_, false), out);
  const std::string good = ReadFile(out / "capture.yaml", 1 << 20);
  std::vector<Error> none;
  ReadCaptureManifest(out, &none);
  EXPECT_TRUE(none.empty()) << none.front().what();

  std::string bad = Replace(good, "arm_length_m: 1", "arm_length_m: -1");
  bad = Replace(bad, "png_sample_shift: 4", "png_sample_shift: 3");
  bad = Replace(bad, "positions/0001/target.png", "positions/0001/missing.png");
  bad = Replace(bad, "positions/0002/luminance_0.png", "../outside.png");
  bad = Replace(bad, "simulated: true", "simulated: true\nsimulatd: true");
  WriteFileAtomic(out / "capture.yaml", bad);
  std::vector<Error> problems;
  const CaptureManifest partial = ReadCaptureManifest(out, &problems);
  std::vector<std::string> fields;
  for (const Error& e : problems) {
    fields.push_back(e.info().field);
    EXPECT_GT(e.info().line, 0) << e.what();
    EXPECT_NE(std::string(e.what()).find("capture.yaml"), std::string::npos) << e.what();
  }
  const std::vector<std::string> expected{"rig.arm_length_m", "sensor.png_sample_shift", "positions[1].target.file",
                                          "positions[2].luminance[0].file", "simulatd"};
  EXPECT_EQ(fields, expected);
  EXPECT_EQ(partial.positions.size(), 1u);  // the two broken positions are left out
  EXPECT_THROW(ReadCaptureManifest(out), Error);  // and the strict reader refuses the file
}

// docs/capture-format.md's hand-written example is a valid capture: the
// block after its marker, with the frame files it names, reads back as written.
TEST_F(Capture, DocumentedMinimalExampleReads) {
  const std::string doc = ReadFile(fs::path(NFP_DOCS_DIR) / "capture-format.md", 1 << 20);
  const size_t marker = doc.find("Capture.DocumentedMinimalExampleReads");
  ASSERT_NE(marker, std::string::npos);
  const size_t begin = doc.find("```yaml\n", marker);
  ASSERT_NE(begin, std::string::npos);
  const size_t end = doc.find("```", begin + 8);
  ASSERT_NE(end, std::string::npos);
  const fs::path cap = dir_ / "by_hand";
  for (const char* file : {"intrinsics/view_01.png", "positions/0000/target.png", "positions/0000/lamp_1ms.png",
                           "positions/0000/lamp_8ms.png"}) {
    fs::create_directories((cap / file).parent_path());
    WriteFileAtomic(cap / file, std::string());  // the manifest reader checks that frames exist
  }
  WriteFileAtomic(cap / "capture.yaml", doc.substr(begin + 8, end - begin - 8));
  const CaptureManifest m = ReadCaptureManifest(cap);
  EXPECT_EQ(m.nominal_camera.width_px, 1920);
  EXPECT_EQ(m.board.type(), BoardType::kChessboard);
  EXPECT_EQ(m.board.inner_corners_x(), 9);
  ASSERT_EQ(m.positions.size(), 1u);
  EXPECT_EQ(m.positions[0].luminance.size(), 2u);
  EXPECT_EQ(m.positions[0].nominal_angles.latitude_deg, -60);
  EXPECT_FALSE(m.simulated);
}

// A rig with calibration_frames writes version 2 with the photometric
// section naming the frames it wrote; the reader's rules on the section.
TEST_F(Capture, PhotometricCalibrationFramesAndTheirSection) {
  std::string rig = ReadFile(SmallRig(dir_, false), 1 << 20);
  rig = Replace(rig, "exposures:",
                "defects: {dark_current_e_per_s: 100, nonlinearity: 0.05}\n"
                "calibration_frames: {darks_per_exposure: 3, dark_exposures_s: [0.004, 0.01], response_curve: true,"
                " responsivity_uncertainty_rel: 0.03, flat: {luminance_cd_m2: 500, exposure_s: 0.02, frames_averaged: 4},"
                " reference: {luminance_cd_m2: 200, uncertainty_rel: 0.01, exposure_s: 0.02, size_px: 20}}\n"
                "exposures:");
  WriteFileAtomic(dir_ / "rig_photometric.yaml", rig);
  options_.write_truth_light_field = false;
  const fs::path out = dir_ / "cap";
  const SimulateSummary s = Simulate(dir_ / "rig_photometric.yaml", out);
  EXPECT_EQ(s.frames, 2 + 3 * 2 + 6 + 2);  // views, positions, darks, flat and reference
  const CaptureManifest m = ReadCaptureManifest(out);
  EXPECT_EQ(m.format_version, 2);
  const PhotometricCalibrationFrames& ph = m.photometric;
  ASSERT_EQ(ph.darks.size(), 6u);
  EXPECT_EQ(ph.darks[0].file, "calibration/dark_0000.png");
  EXPECT_EQ(ph.darks[5].exposure_s, 0.01);
  ASSERT_TRUE(ph.flat && ph.reference && ph.response);
  EXPECT_EQ(ph.flat->frames_averaged, 4);
  EXPECT_EQ(ph.flat->frame.exposure_s, 0.02);
  // A 20 px square at the centre of 320 x 240, less a 2 px rim.
  EXPECT_EQ(ph.reference->x_px, 152);
  EXPECT_EQ(ph.reference->y_px, 112);
  EXPECT_EQ(ph.reference->width_px, 16);
  EXPECT_EQ(ph.reference->luminance_cd_m2, 200);
  EXPECT_EQ(ph.response->raw_dn.size(), 257u);
  EXPECT_EQ(ph.response->linear_dn.back(), 1.25 * 4095);
  EXPECT_EQ(ph.responsivity_uncertainty_rel, 0.03);
  const io::Png16 dark = io::ReadPng16(ph.darks[0].path);
  EXPECT_EQ(dark.width, 320);

  // What the reader refuses in the section, naming the field.
  const std::string manifest = ReadFile(out / "capture.yaml", 1 << 24);
  auto refuses = [&](const std::string& from, const std::string& to, const std::string& field) {
    WriteFileAtomic(out / "capture.yaml", Replace(manifest, from, to));
    try {
      ReadCaptureManifest(out);
      ADD_FAILURE() << "accepted " << to;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("capture.yaml:"), std::string::npos) << e.what();
    }
  };
  refuses("format_version: 2", "format_version: 1", "photometric");
  refuses("responsivity_uncertainty_rel: 0.03", "responsivity_uncertainty: 0.03", "responsivity_uncertainty");
  refuses("region_px: [152, 112, 16, 16]", "region_px: [310, 112, 16, 16]", "region_px");
  refuses("region_px: [152, 112, 16, 16]", "region_px: [152.5, 112, 16, 16]", "region_px");
  refuses("linear_dn: [0, ", "linear_dn: [1e9, ", "linear_dn");
  refuses("frames_averaged: 4", "frames_averaged: 0", "frames_averaged");
  refuses("calibration/flat.png", "calibration/none.png", "no such file");
  refuses("luminance_cd_m2: 200", "luminance_cd_m2: -1", "luminance_cd_m2");
  WriteFileAtomic(out / "capture.yaml", manifest);
}

// The photometric example of docs/capture-format.md, on the minimal example.
TEST_F(Capture, DocumentedPhotometricExampleReads) {
  const std::string doc = ReadFile(fs::path(NFP_DOCS_DIR) / "capture-format.md", 1 << 20);
  auto block_after = [&](const std::string& marker) {
    const size_t at = doc.find(marker);
    EXPECT_NE(at, std::string::npos) << marker;
    const size_t begin = doc.find("```yaml\n", at) + 8;
    return doc.substr(begin, doc.find("```", begin) - begin);
  };
  std::string minimal = block_after("Capture.DocumentedMinimalExampleReads");
  const std::string photometric = block_after("Capture.DocumentedPhotometricExampleReads");
  minimal = Replace(minimal, "format_version: 1\n", "");
  const fs::path cap = dir_ / "by_hand";
  for (const char* file : {"intrinsics/view_01.png", "positions/0000/target.png", "positions/0000/lamp_1ms.png",
                           "positions/0000/lamp_8ms.png", "calibration/dark_0000.png", "calibration/dark_0001.png",
                           "calibration/flat.png", "calibration/reference.png"}) {
    fs::create_directories((cap / file).parent_path());
    WriteFileAtomic(cap / file, std::string());
  }
  WriteFileAtomic(cap / "capture.yaml", minimal + photometric);
  const CaptureManifest m = ReadCaptureManifest(cap);
  EXPECT_EQ(m.format_version, 2);
  EXPECT_EQ(m.photometric.darks.size(), 2u);
  ASSERT_TRUE(m.photometric.flat && m.photometric.response && m.photometric.reference);
  EXPECT_EQ(m.photometric.flat->frames_averaged, 16);
  EXPECT_EQ(m.photometric.reference->width_px, 20);
  EXPECT_EQ(m.photometric.response->linear_dn.back(), 4400);
}

TEST_F(Capture, RefusesToOverwriteACapture) {
  const fs::path rig = SmallRig(dir_, false);
  options_.write_truth_light_field = false;
  fs::create_directories(dir_ / "busy");
  WriteFileAtomic(dir_ / "busy" / "keep.txt", std::string("mine"));
  EXPECT_THROW(Simulate(rig, dir_ / "busy"), Error);
  EXPECT_EQ(ReadFile(dir_ / "busy" / "keep.txt", 100), "mine");
}

TEST_F(Capture, ChessboardCornersInTargetFramesAreWhereTheTruthProjectsThem) {
  // findChessboardCornersSB on a supersampled, noisy 12-bit frame: the
  // detector's own error is a few hundredths of a pixel (board_test measures
  // it on noise-free renders); sensor noise adds about as much again.
  constexpr double kCornerRmsTolerance_px = 0.05;
  options_.write_truth_light_field = false;
  const fs::path rig_file = SmallRig(dir_, true);
  const fs::path out = dir_ / "chess";
  Simulate(rig_file, out);
  const RigSpec rig = LoadRigSpec(rig_file);
  const CameraPosesRecord truth = ReadCameraPosesYaml(out / "truth" / "camera_poses.yaml");
  const io::Png16 png = io::ReadPng16(out / "positions/0000/target.png");
  cv::Mat image(png.height, png.width, CV_16UC1, const_cast<uint16_t*>(png.samples.data()));
  cv::Mat image8;
  double lo = 0, hi = 0;
  cv::minMaxLoc(image, &lo, &hi);
  image.convertTo(image8, CV_8U, 255.0 / (hi - lo), -lo * 255.0 / (hi - lo));
  std::vector<cv::Point2f> found;
  const cv::Size pattern(rig.board.inner_corners_x(), rig.board.inner_corners_y());
  ASSERT_TRUE(cv::findChessboardCornersSB(image8, pattern, found, cv::CALIB_CB_ACCURACY));
  const Pose camera_from_board = truth.true_camera_from_luminaire[0] * rig.luminaire_from_board;
  double sum2 = 0;
  for (size_t k = 0; k < found.size(); ++k) {
    const Eigen::Vector2d expected = truth.true_camera.Project(camera_from_board * rig.board.corners_in_board()[k]);
    sum2 += (Eigen::Vector2d(found[k].x, found[k].y) - expected).squaredNorm();
  }
  const double rms = std::sqrt(sum2 / static_cast<double>(found.size()));
  RecordProperty("corner_rms_px", std::to_string(rms));
  EXPECT_LE(rms, kCornerRmsTolerance_px);
}

// The fuzzer's seeds must parse (a seed the reader refuses only tests the
// refusal), and every input it once crashed on (fuzz/regressions_capture_manifest/,
// committed with the fix) must now parse or be an nfp::Error, never another
// exception or a broken promise (the harness's own checks, capture_manifest_fuzz.h).
TEST(ManifestFuzz, SeedsParseAndRegressionsParseOrThrow) {
  const fs::path dir = fs::temp_directory_path() / ("nfp_manifest_fuzz_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  fuzz::MakeFuzzCaptureDir(dir);
  int seeds = 0, regressions = 0;
  for (const auto& entry : fs::directory_iterator(fs::path(NFP_FUZZ_DIR) / "corpus_capture_manifest")) {
    SCOPED_TRACE(entry.path().string());
    EXPECT_TRUE(fuzz::FuzzCaptureManifest(dir, ReadFile(entry.path(), io::kMaxYamlBytes)));
    ++seeds;
  }
  for (const auto& entry : fs::directory_iterator(fs::path(NFP_FUZZ_DIR) / "regressions_capture_manifest")) {
    if (entry.path().filename() == ".gitkeep") continue;
    SCOPED_TRACE(entry.path().string());
    EXPECT_NO_THROW(fuzz::FuzzCaptureManifest(dir, ReadFile(entry.path(), io::kMaxYamlBytes)));
    ++regressions;
  }
  EXPECT_GE(seeds, 2);
  RecordProperty("regressions", regressions);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace nfp::acquisition
