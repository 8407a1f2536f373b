#include "pipeline/reference_stage.h"

#include <filesystem>
#include <tuple>

#include "nfp/io/npy.h"
#include "pipeline/resample_stage.h"

namespace nfp::pipeline::internal {
namespace {

std::string ReferenceFile(const std::string& patch, const char* which) {
  return "reference/lightfield_" + patch + "_" + which + "_calibration.npy";
}

calibration::Calibration TrueCalibration(const acquisition::CameraPosesRecord& truth) {
  return calibration::KnownCalibration(truth.true_camera, truth.true_camera_from_luminaire, truth.angles);
}

// The nominal camera at manifest.NominalCameraFromLuminaire(i): what calibration buys.
calibration::Calibration NominalCalibration(const acquisition::CaptureManifest& manifest) {
  std::vector<acquisition::Pose> poses;
  std::vector<acquisition::GantryAngles> angles;
  for (size_t i = 0; i < manifest.positions.size(); ++i) {
    poses.push_back(manifest.NominalCameraFromLuminaire(i));
    angles.push_back(manifest.positions[i].nominal_angles);
  }
  return calibration::KnownCalibration(manifest.nominal_camera, poses, angles);
}

}  // namespace

StageKey ReferenceStageKey(const acquisition::CaptureManifest& manifest, const PipelineConfig& config) {
  StageKey key("reference");
  key.Add("version", kPipelineVersion);
  key.AddJson("config", config.SectionJson("resample"));
  key.AddFile("capture.yaml", manifest.directory / "capture.yaml");
  key.AddFile("truth/camera_poses.yaml", manifest.directory / "truth" / "camera_poses.yaml");
  AddLuminanceFrames(manifest, &key);
  return key;
}

void RunReferenceStage(const StageEnv& env, const decltype(StageFunctions::resample)& resample,
                       const acquisition::CameraPosesRecord& truth_poses, std::vector<PatchData>* patches,
                       StageRun* run) {
  std::filesystem::create_directories(env.dir / "reference");
  const calibration::Calibration truth = TrueCalibration(truth_poses), nominal = NominalCalibration(env.manifest);
  for (PatchData& p : *patches) {
    const std::string& n = p.patch.name;
    for (const auto& [which, cal, field] :
         {std::tuple{"true", &truth, &p.true_calibration}, std::tuple{"nominal", &nominal, &p.nominal_calibration}}) {
      // which = which: clang 14 (the fuzz build) cannot capture a structured binding.
      *field = resample(env.manifest, *cal, p.patch, ResampleOptionsFor(env.config, *cal),
                        [&env, &n, which = which](const std::string& stage, int64_t done, int64_t total) {
                          env.Progress(std::string("reference ") + n + " (" + which + "): " + stage, done, total);
                        })
                   .radiance;
      io::WriteLightFieldNpy(env.dir / ReferenceFile(n, which), *field);
      run->outputs.push_back(ReferenceFile(n, which));
    }
  }
  run->summary = {{"patches", patches->size()}};
}

void LoadReferenceStage(const StageEnv& env, std::vector<PatchData>* patches) {
  for (PatchData& p : *patches) {
    p.true_calibration = io::ReadLightFieldNpy(env.dir / ReferenceFile(p.patch.name, "true"));
    p.nominal_calibration = io::ReadLightFieldNpy(env.dir / ReferenceFile(p.patch.name, "nominal"));
  }
}

}  // namespace nfp::pipeline::internal
