// Luminaire scenes: materials, analytic primitives and reference patches.
//
// A scene is what the simulated rig photographs and what the true light field
// is computed from: emitters (RGB luminance in cd/m^2 with an angular
// profile), diffuse, mirror and glossy surfaces on spheres, boxes, cylinders,
// disks and rectangles, and the luminaire's reference patches. Scenes are read
// from YAML (schema in docs/scenes.md); every bad value is an nfp::Error
// naming the file, line and column. Units are metres throughout; colours are
// linear Rec. 709 RGB whose luminance Y = 0.2126 R + 0.7152 G + 0.0722 B.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "nfp/core/patch.h"

namespace nfp::acquisition {

enum class MaterialKind { kEmitter, kDiffuse, kMirror, kGlossy };
enum class EmissionProfile { kLambertian, kCosinePower, kTable };

struct Material {
  std::string name;
  MaterialKind kind = MaterialKind::kDiffuse;
  // Emitter: radiance along the surface normal, cd/m^2 per channel (Y is the
  // luminance). Diffuse: albedo. Mirror: reflectance. Glossy: specular
  // reflectance of the normalised Phong lobe. Reflectances are in [0, 1].
  Eigen::Vector3d rgb = Eigen::Vector3d::Zero();
  EmissionProfile profile = EmissionProfile::kLambertian;
  // Emitter kCosinePower: radiance factor cos(theta)^exponent (0 is
  // Lambertian). Glossy: Phong exponent of the lobe about the mirror direction.
  double exponent = 0.0;
  // Emitter kTable: radiance factor at theta (degrees, ascending, from 0 to at
  // most 90), linear in between, constant past the ends.
  std::vector<double> table_theta_deg;
  std::vector<double> table_factor;

  // Radiance factor of an emitter at cos(theta) to its normal; 0 for
  // cos_theta <= 0 (emitters radiate from their front side only).
  double ProfileFactor(double cos_theta) const;
};

enum class ShapeKind { kSphere, kBox, kCylinder, kDisk, kRectangle };

// One primitive. Every shape but the sphere lives in a local frame:
// p_in_world = world_from_local * p_in_local + center_m.
//   sphere:    radius_m about center_m.
//   box:       |x_local| <= half_size_m, solid; normals point out.
//   cylinder:  axis local z, radius_m, |z| <= half_length_m; caps when capped.
//   disk:      local z = 0, radius_m; front side (emission side) is local +z.
//   rectangle: local z = 0, |x| <= half_size_m.x(), |y| <= half_size_m.y();
//              front side is local +z.
struct Object {
  std::string name;
  ShapeKind shape = ShapeKind::kSphere;
  int material = 0;  // index into Scene::materials
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d world_from_local = Eigen::Matrix3d::Identity();
  double radius_m = 0.0;
  double half_length_m = 0.0;
  Eigen::Vector3d half_size_m = Eigen::Vector3d::Zero();
  bool capped = true;

  double area_m2() const;
};

struct Scene {
  std::string name;
  std::vector<Material> materials;
  std::vector<Object> objects;  // generators already expanded
  std::vector<Patch> patches;

  // Index of the material called `name`, or -1.
  int FindMaterial(const std::string& name) const;
  // Index of the patch called `name`; throws nfp::Error if there is none.
  const Patch& FindPatch(const std::string& name) const;
};

// Reads a scene file. Throws nfp::Error (file, line, column, field) on
// unknown keys, wrong types, NaN or Inf, out-of-range values, unknown
// material names, degenerate geometry, or a scene with no emitter or no patch.
Scene LoadScene(const std::filesystem::path& path);
// The same, from text that is reported as coming from file `name`.
Scene ParseScene(const std::string& text, const std::string& name);

// Rotation matrix for `rotation_deg: [rx, ry, rz]`: about x, then y, then z
// (world_from_local = Rz * Ry * Rx), degrees.
Eigen::Matrix3d RotationFromEulerDeg(const Eigen::Vector3d& rotation_deg);

}  // namespace nfp::acquisition
