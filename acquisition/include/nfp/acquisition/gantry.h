// An Ashdown-style two-axis gantry: the camera rides on an arm of length R that
// turns about a horizontal (elevation) axis, which itself turns about the
// vertical (azimuth) axis; the camera looks at the gantry centre. This file
// gives the positions the gantry visits, the nominal camera pose of each (what
// capture.yaml states), the rig's errors drawn from stated distributions, and
// the true poses (what goes to truth/).
//
// Luminaire frame: right-handed, metres, z up. A ceiling lamp shines down:
// its reference patch normal is -z, so it is measured over the lower
// hemisphere. The gantry centre (the point the camera looks at) is
// `center_in_luminaire_m`, usually the origin.
//
// Gantry angles: latitude (elevation encoder) is the angle of the arm above
// the horizontal plane through the centre, -90 deg straight below (nadir),
// +90 straight above; longitude (azimuth encoder) is measured about +z from
// +x towards +y. The camera sits at centre + R d with
// d = (cos lat cos lon, cos lat sin lon, sin lat).
//
// Camera frame: OpenCV's (x right, y down, z forward). z = -d (looking at the
// centre); x = (-sin lon, cos lon, 0), the elevation axis ("east"); y = z x x,
// so image up (-y) points along the meridian towards +z ("north"). The roll is
// thereby fixed everywhere, poles included (there x is still the elevation
// axis at that longitude).
//
// Errors (all Gaussian, mean and sigma stated per parameter, drawn once per
// rig except the jitter): encoder offsets add to the nominal angles; the arm
// length error adds to R; the camera mount is a rigid arm_from_camera
// transform, a translation (metres) and a small rotation vector (degrees), both
// in the arm frame (the nominal camera frame at the arm's tip); the jitter
// adds independently to both angles at every position.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <vector>

#include "nfp/acquisition/camera.h"

namespace nfp::acquisition {

enum class Hemisphere { kLower, kUpper, kFull };

struct GantryGeometry {
  double arm_length_m = 1.0;
  Eigen::Vector3d center_in_luminaire_m = Eigen::Vector3d::Zero();
};

struct GantryAngles {
  double latitude_deg = 0;
  double longitude_deg = 0;
};

enum class PositionLayout { kLatLon, kEqualArea, kList };

struct PositionSpec {
  PositionLayout layout = PositionLayout::kEqualArea;
  Hemisphere hemisphere = Hemisphere::kLower;
  int count = 80;               // kEqualArea: the number of positions
  double lat_step_deg = 15;     // kLatLon: rings every lat_step_deg from the pole(s)
  double lon_step_deg = 30;     // kLatLon: positions every lon_step_deg on a ring
  std::vector<GantryAngles> list;  // kList: these, in order (nfp simulate --positions)
};

// One latitude band of an equal-area layout: `count` cells of equal solid
// angle, positions at the band's area-mean latitude.
struct EqualAreaRing {
  double latitude_lo_deg = 0, latitude_hi_deg = 0;
  int count = 0;
};

// Latitude-longitude steps: rings at the pole(s) plus every lat_step_deg
// towards the equator (the equator included when it falls on a step), each
// ring with round(360 / lon_step_deg) positions from longitude 0; a pole is
// one position. Throws nfp::Error for steps outside (0, 90] resp. (0, 360].
std::vector<GantryAngles> LatLonPositions(Hemisphere hemisphere, double lat_step_deg, double lon_step_deg);

// Equal-area latitude rings (after Leopardi's recursive zonal equal-area
// partition, one level): `count` cells of solid angle Omega / count each
// (Omega = 2 pi for a hemisphere, 4 pi for the sphere), a polar cap cell at
// each pole covered, bands about as tall as the cells are wide. Ring k's
// positions are at longitudes (m + (k odd ? 0.5 : 0)) 360 / count_k. Returns
// the rings through `rings` when not null. Throws nfp::Error for count < 1
// (count < 2 for the full sphere).
std::vector<GantryAngles> EqualAreaPositions(Hemisphere hemisphere, int count,
                                             std::vector<EqualAreaRing>* rings = nullptr);

std::vector<GantryAngles> GantryPositions(const PositionSpec& spec);

// The nominal pose: nominal angles on the nominal geometry.
Pose NominalCameraFromLuminaire(const GantryGeometry& geometry, const GantryAngles& angles);

struct NormalDistribution {
  double mean = 0;
  double sigma = 0;  // >= 0
};
struct NormalDistribution3 {  // independent per axis, the same sigma on each
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  double sigma = 0;
};

struct GantryErrorModel {
  NormalDistribution azimuth_offset_deg;
  NormalDistribution elevation_offset_deg;
  NormalDistribution arm_length_error_m;
  NormalDistribution3 mount_offset_m;    // arm frame
  NormalDistribution3 mount_tilt_deg;    // rotation vector, arm frame
  NormalDistribution jitter_deg;         // per position, per axis
};

// One draw of the rig's errors.
struct GantryErrors {
  double azimuth_offset_deg = 0;
  double elevation_offset_deg = 0;
  double arm_length_error_m = 0;
  Eigen::Vector3d mount_offset_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d mount_tilt_deg = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector2d> jitter_deg;  // per position: (azimuth, elevation)
};

// Draws the errors for `positions` positions from `model` with
// PortableNormal(seed, RigStream::kGantryErrors) (Mersenne Twister and
// Box-Muller, both exactly specified: a seed gives the same numbers on every
// platform), in the
// order: azimuth offset, elevation offset, arm length, mount offset x y z,
// mount tilt x y z, then (azimuth, elevation) jitter per position. A zero sigma
// gives exactly the mean. Throws nfp::Error for a negative or non-finite sigma.
GantryErrors DrawGantryErrors(const GantryErrorModel& model, int positions, uint64_t seed);

// The true pose of position `index` (< errors.jitter_deg.size()).
Pose TrueCameraFromLuminaire(const GantryGeometry& geometry, const GantryAngles& nominal,
                             const GantryErrors& errors, int index);

// Random streams of one rig seed: each kind of draw has its own, so adding
// draws of one kind never shifts another's.
enum class RigStream : uint64_t { kGantryErrors = 0, kIntrinsicsViews = 1, kCameraErrors = 2 };

// A uniform and standard normal sampler with a stated, portable algorithm
// (used for every random draw of the rig): std::mt19937_64 seeded with
// SplitMix64(seed + 0x9e3779b97f4a7c15 * (stream + 1)), so nearby seeds and
// streams give unrelated sequences.
class PortableNormal {
 public:
  explicit PortableNormal(uint64_t seed, RigStream stream = RigStream::kGantryErrors);
  double Uniform();  // in [0, 1), 53 bits
  double Normal();   // N(0, 1), Box-Muller, both values of each pair used

 private:
  std::mt19937_64 engine_;  // its output sequence is fixed by the C++ standard
  bool has_spare_ = false;
  double spare_ = 0;
};

}  // namespace nfp::acquisition
