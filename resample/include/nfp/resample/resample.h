// Resampling: calibrated camera pixels onto the light-field grid
// L(u, v, kappa, lambda) of a reference patch (docs/design.md), with the
// per-cell uncertainty and a coverage mask, ready for the codec.
//
// The radiance a camera pixel records is that of the ray from the patch
// point it sees towards the camera centre. For a patch point P and camera j,
// the light direction is d_j(P) = (c_j - P) / |c_j - P| and the radiance is
// the camera's image at Project(camera_from_luminaire * P): the lookup
// depends on P only, not on the direction wanted. Three resamplers:
//   nearest:     per (P, d), the camera of the Delaunay triangle containing d
//                (below) whose direction is nearest to d in Nusselt space;
//   interpolate: the cameras that see P, their directions d_j(P) in Nusselt
//                coordinates of the patch, triangulated (a 2D Delaunay per
//                sample point P, OpenCV's Subdiv2D); barycentric weights of
//                the triangle containing d, bilinear lookup in each image;
//   splat:       every pixel's ray (camera.Unproject, into the luminaire
//                frame, intersected with the patch plane) pushed into the 4D
//                grid with a quadrilinear (tent) kernel, then pull-push hole
//                filling (Gortler et al., "The Lumigraph", SIGGRAPH 1996,
//                section 3.2), halving the direction axes before the spatial
//                ones by default (the cameras sample space densely and
//                direction sparsely).
// Visibility: camera j sees P if P projects inside its image, in front of it,
// and d_j(P) . N > 0. Occlusion by the luminaire itself is not modelled: a
// planar emitting patch cannot hide its own points from a camera in front of
// it; a real luminaire part in front of the patch plane would need a model.
//
// Cell averages: every cell is averaged over subsamples_per_axis^4 stratified
// sub-samples (midpoints of the strata). A direction sub-sample outside the
// disk carries L = 0; cells cut by the rim are the mean over their inside
// sub-samples times the inside fraction (DiskCoverage), so a cell holds the
// box-filter average of L with L = 0 outside the disk (the quantity the Haar
// scaling function measures and flux integrates). A rim sliver with no
// sub-sample inside gets the centroid of its inside part.
//
// Coverage: a direction sub-sample is covered at P if it lies inside the
// convex hull of the directions of the cameras that see P (inside a Delaunay
// triangle). A cell inside the disk is covered (1) if at least
// kMinCoveredFraction of its inside sub-samples are; otherwise it is flagged
// 0, left zero, and counted as uncovered. The hull rule applies to all three
// methods: interpolation and pull-push fill holes between cameras, never
// beyond the outermost ones (the gantry's reach, grazing directions).
//
// Uncertainty: image noise is propagated through the weights, assuming the
// pixels of different sub-samples and cameras independent (sub-samples are
// farther apart than a pixel's footprint at the working distance); the
// calibration's share is the per-cell variance of the radiance over
// calibration_draws re-resamplings under calibrations drawn from its
// covariance (calibration::SampleCalibrations), the images read once for all.
//
// Memory: the grid (a few planes of it), one camera's geometry (pixel rays
// for splatting), and per used position one radiance and one variance per
// spatial sample point and channel (interpolate, nearest); the images are
// read one position at a time, the next one prefetched while the current one
// is resampled. Results do not depend on the thread count: every output cell
// is written by one thread in a fixed order.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "nfp/acquisition/capture_manifest.h"
#include "nfp/calibration/calibration.h"
#include "nfp/core/grid.h"
#include "nfp/core/patch.h"
#include "nfp/resample/camera_response.h"

namespace nfp::resample {

enum class Method {
  kNearestCamera,           // the camera whose direction is closest; a fast baseline
  kDirectionInterpolation,  // barycentric between cameras in Nusselt space, bilinear in each image
  kSplat,                   // every pixel ray splatted into the grid, then pull-push hole filling
  kDepthInterpolation,      // as interpolate, but each camera looked up where the ray meets the depth the images agree on
};
std::string MethodName(Method m);  // "nearest", "interpolate", "splat", "depth"
Method ParseMethod(const std::string& name);  // throws nfp::Error naming the choices

inline constexpr double kDefaultLayerParallaxPx = 0.2588;  // cos(75 deg)
inline constexpr int kDefaultGrazingSubsamples = 8;
inline constexpr double kMinLayerParallaxPx = 0.05, kMaxLayerParallaxPx = 4.0;

struct ResampleOptions {
  Method method = Method::kDirectionInterpolation;
  GridShape grid{{32, 32, 32, 32}};
  int subsamples_per_axis = 2;     // stratified sub-samples per cell and axis (a speed/accuracy knob)
  // Spatial (u, v) sub-samples per cell and axis, if not as many (0): the
  // cameras resolve the patch far finer than the grid, so a cell's spatial
  // average can take more points than its directions need.
  int spatial_subsamples_per_axis = 0;
  // Direction sub-samples per axis, at most, in a cell that spans more angle
  // than a cell on the normal (subsamples_per_axis: the same in every cell).
  // A direction cell of width dmu spans about dmu / cos(theta) radians, 3.9
  // times more at 75 degrees than on the normal, so with a fixed count the
  // rim cells' averages rest on directions several degrees apart, as far
  // apart as the cameras. Such a cell takes subsamples_per_axis times its
  // span over dmu sub-samples per axis, up to this cap. docs/resample.md:
  // "Cell averages, rim cells, coverage"; measured in the depth sweep's
  // table, column "2 x 2 directions everywhere" (the cap at 2).
  int grazing_subsamples_per_axis = kDefaultGrazingSubsamples;
  int calibration_draws = 0;       // > 0: also the calibration's share of the uncertainty, by this many re-resamplings
  uint64_t seed = 1;
  int threads = 0;                 // 0: all cores
  // Splatting's pull-push: halve the direction axes first (true) or all four
  // together as the Lumigraph did (false).
  bool pull_push_angular_first = true;
  // Triangulate camera directions in azimuthal equidistant coordinates (true)
  // or in the Nusselt mu_x, mu_y (false: linear weights in mu underestimate a
  // radiance that falls off with theta near the rim; kept for comparison).
  bool angular_triangulation = true;
  // Depth-aware interpolation (Method::kDepthInterpolation): the sweep's
  // deepest layer behind the patch plane, metres (0: from the images, by a
  // pilot sweep from half the patch's longer side, deeper where the scene
  // is), and the most layers (their spacing is one pixel of parallax
  // between neighbouring cameras on rays 75 degrees from the normal, coarser
  // if this cap needs it).
  double depth_max_m = 0.0;
  int depth_max_layers = 64;
  // The layers' spacing, in pixels of parallax between neighbouring cameras
  // on rays along the normal: a speed/accuracy knob. A layer's depth moves
  // the point 1 / cos(theta) farther along a ray theta from the normal, so
  // the default, cos(75 deg), is one pixel at 75 degrees, where the lamp's
  // error is. Measured in docs/resample.md ("Cameras per depth sweep")
  // against 1 (one pixel on the normal, the spacing before).
  double depth_layer_parallax_px = kDefaultLayerParallaxPx;
  // The patch is an aperture (a housing's opening, through which alone light
  // leaves): a camera whose view of a point behind it crosses the plane
  // outside the patch does not see that point and is left out. false for an
  // open source above a reference plane (a cluster of lamps), where such
  // views do see it. Measured on the default rig: lamp 13.0 % with it, 16.2 %
  // without; spheres 14.5 % with it, 11.2 % without.
  bool depth_aperture = true;
  // A (point, direction cell) whose window no two cameras see at any layer
  // takes the depth of the nearest direction cell at the same point that has
  // one; false: the patch plane. Measured with 4^2 spatial points (true
  // calibration, 320 x 240): lamp at 320 positions 6.06 % against 6.07 %,
  // spheres at 80 12.31 % against 12.33 %, the room at 160 37.57 % against
  // 37.80 %: a little, never worse.
  bool depth_fill = true;
  // Cameras whose agreement decides a depth: the direction triangle's three
  // and the next nearest, this many in all (3 to kMaxDepthSweepCameras), or 0:
  // the automatic choice, kAutomaticSweepCameras. Measured (true calibration,
  // 320 x 240, 4^2 spatial points, 256-sample truth, docs/resample.md), 3
  // cameras against 6: the lamp at 80 positions (16 degrees apart) 9.75 % /
  // 8.79 %, at 320 (8 degrees) 5.91 % / 5.98 %; the spheres at 80 11.95 % /
  // 8.95 %, at 320 5.10 % / 4.30 %; the room at 160 22.94 % / 12.65 %: three
  // cameras let false depths agree, six reject them, at about 1.5 times the
  // resampling time. (With layers one pixel apart on the normal, three won
  // at 8 degrees, and the choice depended on the spacing.)
  int depth_sweep_cameras = 0;
  // Which steps of the capture's photometric calibration to apply
  // (camera_response.h): all; off only to measure what a defect costs.
  ResponseCorrections response_corrections;
  // Resample only a block of the grid (issue 16: shards, bounded memory):
  // the spatial cells v * Nu + u in [uv_begin, uv_end) (uv_end 0: to the
  // last), every direction cell of each. A cell depends only on the cameras
  // that see its own spatial points (the depth pilot, which spans the whole
  // patch, is run whole by every block), so each cell of a block is
  // bit-for-bit that of the whole resampling; the others are left zero and
  // uncovered, and the summary's cell and depth counts are the block's. Not
  // for splat, whose pull-push fills every cell from the whole grid.
  int64_t uv_begin = 0, uv_end = 0;
  // Resample only the cells marked here, one byte per grid cell in the grid's
  // order (GridShape::Index; empty: every cell). The others are left zero and
  // uncovered (and counted so), and no depth is swept for them: a check that
  // reads a few cells (the pipeline's held-out views, a few percent of the
  // grid) pays for those alone. A marked cell is the whole resampling's, bit
  // for bit, but where the depth fill (depth_fill) took its layer from a
  // direction cell left out: the fill then takes the nearest marked one.
  // Not for splat.
  std::vector<uint8_t> cell_mask;
  void Validate() const;           // throws nfp::Error naming the field
};

// A cell inside the disk needs at least this fraction of its inside
// sub-samples inside the cameras' hull to count as covered: a cell mostly
// beyond the outermost camera would otherwise be extrapolated from its edge.
inline constexpr double kMinCoveredFraction = 0.5;

// Depth sweeps (ResampleOptions::depth_sweep_cameras): the most cameras one
// sweep compares, and the automatic choice.
inline constexpr int kMaxDepthSweepCameras = 8;
inline constexpr int kAutomaticSweepCameras = 6;

// The cameras a depth sweep compares when `requested`
// (ResampleOptions::depth_sweep_cameras).
int DepthSweepCameras(int requested);

struct ResampleSummary {
  double seconds = 0;
  double read_seconds = 0;         // of which reading and converting images
  int64_t cells = 0;
  int64_t covered_cells = 0;       // inside the direction disk and seen by some camera
  int64_t uncovered_cells = 0;     // inside the disk, seen by none (flagged, left zero)
  int positions_used = 0;
  int64_t outside_disk_cells = 0;  // wholly outside the direction disk (zero by definition)
  int64_t saturated_px = 0;        // pixel-channels with no usable exposure, over all positions
  int calibration_draws = 0;
  int threads = 0;
  // Depth-aware interpolation only (zero otherwise): the sweep's layers and
  // the depths the images chose, over the (spatial point, direction cell)
  // pairs searched.
  int depth_layers = 0;
  double depth_step_m = 0;          // spacing of the layers at the patch plane
  double depth_max_m = 0;           // the deepest layer
  double depth_median_m = 0;        // median chosen depth
  double depth_at_patch_plane = 0;  // fraction choosing layer 0 (the patch plane)
  double depth_at_deepest = 0;      // fraction choosing the deepest layer: the range may be too short
  double depth_undecided = 0;       // fraction no two cameras decided: filled (depth_fill) or the patch plane
  int depth_sweep_cameras = 0;      // cameras each sweep compared (ResampleOptions::depth_sweep_cameras, as used)
  double camera_spacing_deg = 0;    // median angle between neighbouring cameras, from the patch centre
  bool depth_range_from_data = false;  // depth_max_m chosen by the pilot sweep (options.depth_max_m = 0)
  bool depth_aperture = false;      // ResampleOptions::depth_aperture, as used
  // What the depth fractions and median above are computed from
  // (SummarizeDepthCounts), kept so that the summaries of blocks add up:
  // per layer its depth and the (point, direction cell) pairs that chose it
  // (filled ones included), and how many of those were undecided.
  std::vector<double> depth_layer_m;
  std::vector<int64_t> depth_layer_counts;
  int64_t depth_undecided_pairs = 0;
};

// Sets the depth figures of `summary` (layers, step, deepest, median, the
// fractions) from its depth_layer_m, depth_layer_counts and
// depth_undecided_pairs; nothing without layers.
void SummarizeDepthCounts(ResampleSummary& summary);

struct ResampledLightField {
  LightField radiance;             // channels as the capture's frames: Y, or R G B
  LightField noise_variance;       // per cell and channel: from image noise
  LightField calibration_variance; // per cell and channel: from calibration draws (zero if none)
  std::vector<uint8_t> coverage;   // per cell (grid order): 1 covered, 0 not (outside the disk or unseen)
  ResampleSummary summary;
};

// The cells of the spatial cells [uv_begin, uv_end) only, every direction
// cell of each (ResampleBlock: a shard's share, resample/shard.h), in the
// shard files' order: channel, then lambda, kappa, then the block's spatial
// cells, (C, Nl, Nk, B) with B = uv_end - uv_begin. Over the whole grid this
// is the light field's own order.
struct ResampledBlock {
  GridShape grid;
  int channels = 1;
  int64_t uv_begin = 0, uv_end = 0;
  std::vector<float> radiance, noise_variance, calibration_variance;  // channels x cells()
  std::vector<uint8_t> coverage;                                     // cells()
  ResampleSummary summary;

  int64_t spatial_cells() const { return uv_end - uv_begin; }
  int64_t cells() const { return spatial_cells() * grid.nk() * grid.nl(); }
  // Where spatial cell uv (in [uv_begin, uv_end)) and direction cell
  // kl = l * Nk + k are.
  int64_t Index(int64_t uv, int64_t kl) const { return kl * spatial_cells() + (uv - uv_begin); }
};

// (stage, done, total).
using ResampleProgress = std::function<void(const std::string& stage, int64_t done, int64_t total)>;

// Resamples `capture`'s luminance frames onto `patch` with `calibration` (one
// pose per manifest position; unused positions are skipped). Memory is bounded
// by the grid and a few images. Throws nfp::Error for bad options, missing or
// unreadable frames, NaN / Inf pixels or wrong image sizes, naming the file.
ResampledLightField Resample(const acquisition::CaptureManifest& capture, const calibration::Calibration& calibration,
                             const Patch& patch, const ResampleOptions& options,
                             const ResampleProgress& progress = {});

// Resample's cells of options.uv_begin to uv_end alone, holding only their
// outputs (a shard's memory is its block's, not the grid's). Throws as Resample.
ResampledBlock ResampleBlock(const acquisition::CaptureManifest& capture, const calibration::Calibration& calibration,
                             const Patch& patch, const ResampleOptions& options,
                             const ResampleProgress& progress = {});

// Reads and converts every used position's frames as Resample does (the same
// photometry, the same prefetch) and discards them: the baseline its time is
// compared with. Returns the wall time in seconds.
double ReadAllPositions(const acquisition::CaptureManifest& capture, const calibration::Calibration& calibration);

}  // namespace nfp::resample
