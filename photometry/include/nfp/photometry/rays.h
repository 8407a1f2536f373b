// Ray files from a light field: `nfp export --tm25` (ANSI/IES TM-25-13) and
// `--zemax-ray` (the Zemax / Radiant ProSource binary source file), the same
// rays in both.
//
// Rays are drawn by importance sampling over the light field's cells
// (u, v, kappa, lambda) of every patch: a cell is picked with probability
// proportional to its flux, L_cell x (W H / (Nu Nv)) x (4 / (Nk Nl)) (the
// Nusselt measure is projected solid angle, docs/design.md), by Walker's
// alias table (O(1) a ray); then a point uniform in the cell's (u, v)
// rectangle and a direction uniform in the part of its (mu_x, mu_y) square
// inside the direction disk, which is the Haar basis's piecewise-constant
// radiance. Every ray carries the same flux, the .wlf's flux
// (codec::TotalFlux) over N, so their sum is the luminaire's flux. Negative
// cells (lossy coefficients) and cells outside the direction disk are never
// drawn; the summary says how much flux they hold.
//
// Rays come in chunks of kRaysPerChunk, chunk c from a generator seeded by
// (seed, c): the file is the same for a seed whatever the thread count, and
// memory is bounded by a few chunks per thread whatever N.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "nfp/codec/codec.h"
#include "nfp/photometry/illuminance.h"
#include "nfp/photometry/intensity.h"

namespace nfp::photometry {

inline constexpr uint64_t kRaysPerChunk = uint64_t{1} << 16;
// The ray counts `nfp export --rays` accepts. 10^9 rays are 28 GB: anything
// more is a typo, not a ray file a program could load (and it keeps within
// the Zemax header's 32-bit count).
inline constexpr uint64_t kMaxRays = 1'000'000'000;

class RaySampler {
 public:
  // Decodes each patch once (the cells' flux and, for RGB, their
  // chromaticity) and builds the alias table; throws nfp::Error (file
  // names[i]) for a .wlf without cd/m^2 or with other than 1 or 3 channels,
  // or a luminaire with no positive cell.
  RaySampler(std::span<const codec::CompressedLightField* const> patches, std::span<const std::string> names);

  // Floats per ray: x y z (mm) kx ky kz, luminous flux (lm), and for RGB
  // fields tristimulus X and Z (lm-weighted, IEC 61966-2-1 matrix).
  int columns() const { return tristimulus_ ? 9 : 7; }
  bool tristimulus() const { return tristimulus_; }
  double flux_lm() const { return flux_lm_; }           // the positive cells' flux: what the rays carry
  double wlf_flux_lm() const { return wlf_flux_lm_; }   // the .wlf files' own (codec::TotalFlux)
  double dropped_lm() const { return dropped_lm_; }     // negative cells and cells outside the disk
  size_t cells() const { return cell_patch_.size(); }
  // Flux of cell `i` (patch-major, then the grid's dense order), lm.
  double cell_flux_lm(size_t i) const { return cell_flux_[i]; }
  // The cell a ray of patch `patch` lies in, from its position (m) and
  // direction; -1 outside every cell of that patch.
  int64_t CellOf(size_t patch, const Eigen::Vector3d& position_m, const Eigen::Vector3d& direction) const;
  size_t patches() const { return patches_.size(); }

  // The first `count` (at most kRaysPerChunk) rays of chunk `chunk` of the
  // stream for `seed`, each carrying `ray_flux_lm`, into out[count * columns()].
  void SampleChunk(uint64_t seed, uint64_t chunk, size_t count, double ray_flux_lm, float* out) const;

 private:
  struct PatchGrid {
    Patch patch;
    int nu = 0, nv = 0, nk = 0, nl = 0;
    size_t first_cell = 0;
  };
  std::vector<PatchGrid> patches_;
  std::vector<uint32_t> cell_patch_;  // patch of each cell
  std::vector<double> cell_flux_;
  std::vector<float> x_over_y_, z_over_y_;  // per cell, RGB fields only
  std::vector<float> alias_probability_;
  std::vector<uint32_t> alias_;
  bool tristimulus_ = false;
  double flux_lm_ = 0.0, wlf_flux_lm_ = 0.0, dropped_lm_ = 0.0;
};

struct RayExportOptions {
  std::filesystem::path path;        // the TM-25 file; empty: none
  std::filesystem::path zemax_path;  // the Zemax binary source file (same rays); empty: none
  uint64_t rays = 1'000'000;   // 1 to kMaxRays
  uint64_t seed = 1;
  int threads = 0;             // 0: hardware concurrency; the file does not depend on it
  bool simulated = true;       // TM-25 creation method 0 (simulation) or 1 (measurement)
  std::string source_name = "luminaire";  // 4.7.3.1
  std::string created;         // 4.7.1.7; empty: now, UTC, ISO 8601
  std::function<void(uint64_t done, uint64_t total)> progress;  // after each batch of chunks
  void Validate() const;  // throws nfp::Error naming the option (--tm25, --zemax-ray, --rays)
};

struct RayExportSummary {
  uint64_t rays = 0;
  uint64_t file_bytes = 0;        // the TM-25 file's (0 without one)
  uint64_t zemax_file_bytes = 0;  // the Zemax file's (0 without one)
  double ray_flux_lm = 0.0;  // N times each ray's flux (the header's total): the .wlf's flux
  double wlf_flux_lm = 0.0;
  double dropped_lm = 0.0;   // |flux| of the cells never drawn (negative or outside the disk)
  bool tristimulus = false;
};

// Writes the ray file(s) atomically, streaming: nothing is left at
// options.path or options.zemax_path if anything fails. Both files, when
// both are asked for, hold the same rays in the same order.
RayExportSummary ExportRayFile(std::span<const codec::CompressedLightField* const> patches,
                               std::span<const std::string> names, const RayExportOptions& options);

class Tm25Reader;
class ZemaxSourceReader;

// The rays of a TM-25 or a Zemax binary source file, whichever the file is
// (told by its first bytes), as x y z (mm) kx ky kz and luminous flux (lm):
// what binning into lux and candela needs. Throws nfp::Error naming the
// file for any other file, and for rays without luminous flux (a TM-25 file
// without the luminous flux flag, a Zemax file in watts).
class LuminousRayReader {
 public:
  static constexpr int kColumns = 7;
  explicit LuminousRayReader(const std::filesystem::path& path);
  ~LuminousRayReader();
  const char* format() const { return tm25_ ? "TM-25" : "Zemax"; }
  uint64_t rays() const;
  // Replaces *rays with up to `max_rays` checked records of kColumns floats
  // and returns how many; 0 at the end.
  size_t Read(size_t max_rays, std::vector<float>* rays);

 private:
  std::unique_ptr<Tm25Reader> tm25_;
  std::unique_ptr<ZemaxSourceReader> zemax_;
  int flux_column_ = 6, columns_ = 7;
  double mm_per_unit_ = 1.0;
  std::vector<float> buffer_;
};

// Illuminance on the receivers of `plane` from a ray file (LuminousRayReader)
// by binning: the luminous flux of every ray that crosses the plane's
// rectangle from its front (against the normal) goes to the receiver cell
// it crosses, and E = flux / cell area, in the order of
// ReceiverPlane::Points(). What a ray-tracing program computes from the
// file; its error is the rays' noise plus the cell's average against the
// value at its centre.
std::vector<double> RayFileIlluminance(const std::filesystem::path& path, const ReceiverPlane& plane);

// Far-field intensity of a ray file (LuminousRayReader) on the C-gamma grid
// of `grid` (a full table, symmetry none), what a far-field detector of a
// ray-tracing program reads: every ray's flux goes to the grid node nearest
// its direction, gamma within half a gamma step and C within half a C step,
// and I = flux / the solid angle of that cell. The cells at gamma 0 and 180
// are caps of half a step, shared by every C plane. Positions are not used:
// the far field is the luminaire seen as a point. Its error is the rays'
// noise plus the cell's average against the value at its node.
IntensityTable RayFileIntensity(const std::filesystem::path& path, const AngleGrid& grid,
                                const PhotometricFrame& frame);

}  // namespace nfp::photometry
