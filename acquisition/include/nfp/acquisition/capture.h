// Simulating a capture: a rig file and a scene in, a capture directory out,
// laid out exactly as a real rig writes it (docs/design.md), plus truth/.
//
//   capture.yaml               the manifest (format nearfield-capture, version 1):
//                              rig, nominal camera, sensor, board and its mount,
//                              patches, intrinsics views, and per position the
//                              nominal gantry angles and frame files with exposures
//   intrinsics/view_NNNN.png   board views for intrinsic calibration
//   positions/NNNN/target.png  the board in place, lamp off, room lit
//   positions/NNNN/luminance_E.png   lamp on, one per exposure of the bracket
//                              (.exr with float_frames)
//   truth/camera_poses.yaml    true and nominal intrinsics and poses (poses_yaml.h)
//   truth/lightfield_PATCH.npy the true light field of each patch (RGB)
//   truth/lightfield_PATCH_noise_variance.npy  its estimated noise: per cell and
//                              channel, the variance of the value (light_field.h)
//   truth/truth.yaml           how each truth was sampled: samples, time and its
//                              estimated relative RMS noise
//   truth/rig.yaml, truth/scene.yaml   copies of the inputs
//
// Frames are 16-bit PNG holding DN left-justified (ToPngSample): monochrome
// luminance frames (the camera has a photopic filter: it sees Y) unless
// `rgb_frames`, then R, G, B. The directory is written under a temporary
// name and renamed into place at the end, so a failed simulation leaves
// nothing that looks like a capture.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "nfp/acquisition/rig.h"
#include "nfp/acquisition/scene.h"
#include "nfp/core/grid.h"

namespace nfp::acquisition {

// Version 2 added the optional `photometric` section; a capture without one
// is written as version 1, so older readers still read it.
inline constexpr int kCaptureFormatVersion = 2;
inline constexpr int kOldestCaptureFormatVersion = 1;

struct SimulateOptions {
  int luminance_subsamples_per_axis = 2;  // pixel area sampling of lamp-on frames
  int target_subsamples_per_axis = 4;     // board frames: sharp edges and corners
  double room_illuminance_lx = 500;       // lights the board in target and intrinsics frames
  double background_luminance_cd_m2 = 1;  // what a board ray that misses sees
  bool rgb_frames = false;
  // Lamp-on frames as float EXR (DN as real numbers: noise, no quantization
  // or clipping to the ADC range; ExposeToFloat) instead of 16-bit PNG.
  bool float_frames = false;
  GridShape truth_grid{{32, 32, 32, 32}};
  // The truth's sampling (TruthOptions in light_field.h): the first batch per
  // cell, the cap per cell, and the target relative RMS noise at truth_grid
  // (0: the first batch only).
  int truth_first_samples = 16;
  int truth_max_samples = 128;
  double truth_target_noise = 0.02;
  bool write_truth_light_field = true;
  int threads = 0;  // 0: all cores
  // Shard `shard` of `shards` (issue 16): renders positions shard, shard +
  // shards, ... (shard 0 also the intrinsics views and truth/) into a shard
  // directory holding those files and the whole manifest as
  // kShardManifestFile; MergeCaptureShards makes the capture. Every frame's
  // seeds depend only on the rig's seed and the frame's index, so the merged
  // capture is byte-identical to the one process's (shards = 1) for the same
  // seed, whatever the number of shards or threads (truth/truth.yaml records
  // the truth's seconds, so it is identical up to those).
  int shard = 0;
  int shards = 1;
  // Throws nfp::Error naming the field out of range.
  void Validate() const;
};

// A shard directory's manifest: capture.yaml as the whole capture will have it.
inline constexpr const char* kShardManifestFile = "capture.shard.yaml";

struct SimulateSummary {
  int positions = 0;
  int intrinsics_views = 0;
  int frames = 0;          // image files written
  uint64_t rays = 0;       // traced through the scene (frames and truth)
  double seconds = 0;      // wall time of the whole simulation
  double trace_seconds = 0;  // of which tracing the scene
  double rays_per_second = 0;
  double truth_seconds = 0;             // of which the true light fields
  double truth_noise_relative_rms = 0;  // the largest estimated noise of a patch's truth (light_field.h)
};

// stage: "intrinsics", "positions" or "truth"; done of total units.
using SimulateProgress = std::function<void(const std::string& stage, int64_t done, int64_t total)>;

// Simulates `rig` photographing `scene` into `output` (which must not exist,
// or be an empty directory). `rig_file` and `scene_file` are copied into
// truth/. Throws nfp::Error for invalid options, an existing non-empty
// output, or any failure to write (leaving no partial capture at `output`).
SimulateSummary SimulateCapture(const RigSpec& rig, const Scene& scene,
                                const std::filesystem::path& rig_file,
                                const std::filesystem::path& scene_file,
                                const std::filesystem::path& output, const SimulateOptions& options,
                                const SimulateProgress& progress = {});

// Merges the shard directories of one simulation (SimulateOptions::shards, in
// any order) into the capture directory `output` (which must not exist, or be
// empty): the manifest, which every shard must hold byte for byte, and each
// file it names, which exactly one shard must hold; truth/ from the shard
// that has it. Copies (the shards are left as they were); written under a
// temporary name and renamed into place. Throws nfp::Error naming the shard
// and file for a missing, duplicated or disagreeing shard.
void MergeCaptureShards(const std::vector<std::filesystem::path>& shards, const std::filesystem::path& output);

}  // namespace nfp::acquisition
