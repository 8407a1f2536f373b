#include "nfp/acquisition/scene.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "nfp/core/error.h"
#include "nfp/io/yaml.h"

namespace nfp::acquisition {
namespace {

using io::YamlMap;

// Largest value accepted for a length or a count: keeps a typo (1e30) from
// turning into an allocation or a meaningless scene.
constexpr double kMaxLength_m = 1e4;
constexpr int kMaxGeneratorCount = 10000;
constexpr double kMaxLuminance_cd_m2 = 1e12;  // well above the sun's 1.6e9
constexpr double kMaxExponent = 1e6;
// Tangent and normal read from a file need only be orthogonal to this after
// normalisation; they are then made exactly orthonormal.
constexpr double kOrthogonalityTolerance = 1e-6;

double Positive(const YamlMap& map, const std::string& key) {
  const double x = map.Number(key, -kMaxLength_m, kMaxLength_m);
  if (!(x > 0.0)) map.Fail(key, "must be positive");
  return x;
}

Eigen::Vector3d Rgb(const YamlMap& map, const std::string& key, double hi) {
  const Eigen::Vector3d c = map.Vector3(key);
  if ((c.array() < 0.0).any() || (c.array() > hi).any()) {
    map.Fail(key, "each channel must be in [0, " + std::to_string(hi) + "]");
  }
  return c;
}

Eigen::Vector3d Unit(const YamlMap& map, const std::string& key) {
  const Eigen::Vector3d v = map.Vector3(key);
  const double n = v.norm();
  if (!(n > 1e-12) || !std::isfinite(n)) map.Fail(key, "must be a non-zero vector");
  return v / n;
}

Eigen::Vector3d PositiveVector(const YamlMap& map, const std::string& key, int n) {
  const std::vector<double> v = map.Numbers(key, n);
  Eigen::Vector3d out = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    if (!(v[static_cast<size_t>(i)] > 0.0) || v[static_cast<size_t>(i)] > kMaxLength_m) {
      map.Fail(key, "each size must be in (0, " + std::to_string(kMaxLength_m) + "]");
    }
    out[i] = v[static_cast<size_t>(i)];
  }
  return out;
}

Eigen::Vector3d Point(const YamlMap& map, const std::string& key) {
  const Eigen::Vector3d p = map.Vector3(key);
  if ((p.array().abs() > kMaxLength_m).any()) {
    map.Fail(key, "coordinates must be within " + std::to_string(kMaxLength_m) + " m");
  }
  return p;
}

// A right-handed frame with local z = normal and local x = tangent.
Eigen::Matrix3d FrameFromNormalTangent(const YamlMap& map, const Eigen::Vector3d& normal,
                                       const Eigen::Vector3d& tangent, const std::string& key) {
  if (std::abs(normal.dot(tangent)) > kOrthogonalityTolerance) {
    map.Fail(key, "tangent and normal must be orthogonal");
  }
  const Eigen::Vector3d x = (tangent - normal.dot(tangent) * normal).normalized();
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = normal.cross(x);
  r.col(2) = normal;
  return r;
}

// Any right-handed frame with local z = axis.
Eigen::Matrix3d FrameFromAxis(const Eigen::Vector3d& axis) {
  const Eigen::Vector3d helper =
      std::abs(axis.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d x = (helper - axis.dot(helper) * axis).normalized();
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = axis.cross(x);
  r.col(2) = axis;
  return r;
}

Material ReadMaterial(const YamlMap& m) {
  Material mat;
  mat.name = m.String("name");
  const std::string kind = m.Choice("kind", {"emitter", "diffuse", "mirror", "glossy"});
  if (kind == "emitter") {
    mat.kind = MaterialKind::kEmitter;
    mat.rgb = Rgb(m, "luminance", kMaxLuminance_cd_m2);
    const std::string profile = m.Has("profile")
                                    ? m.Choice("profile", {"lambertian", "cosine", "table"})
                                    : std::string("lambertian");
    if (profile == "cosine") {
      mat.profile = EmissionProfile::kCosinePower;
      mat.exponent = m.Number("exponent", 0.0, kMaxExponent);
    } else if (profile == "table") {
      mat.profile = EmissionProfile::kTable;
      mat.table_theta_deg = m.Numbers("theta_deg");
      mat.table_factor = m.Numbers("factor");
      if (mat.table_theta_deg.size() < 2) m.Fail("theta_deg", "needs at least 2 angles");
      if (mat.table_factor.size() != mat.table_theta_deg.size()) {
        m.Fail("factor", "must have as many values as theta_deg");
      }
      for (size_t i = 0; i < mat.table_theta_deg.size(); ++i) {
        const double t = mat.table_theta_deg[i];
        if (t < 0.0 || t > 90.0) m.Fail("theta_deg", "angles must be in [0, 90] degrees");
        if (i > 0 && !(t > mat.table_theta_deg[i - 1])) {
          m.Fail("theta_deg", "angles must be strictly increasing");
        }
        if (mat.table_factor[i] < 0.0) m.Fail("factor", "factors must be non-negative");
      }
    }
  } else if (kind == "diffuse") {
    mat.kind = MaterialKind::kDiffuse;
    mat.rgb = Rgb(m, "albedo", 1.0);
  } else if (kind == "mirror") {
    mat.kind = MaterialKind::kMirror;
    mat.rgb = Rgb(m, "reflectance", 1.0);
  } else {
    mat.kind = MaterialKind::kGlossy;
    mat.rgb = Rgb(m, "reflectance", 1.0);
    mat.exponent = m.Number("exponent", 0.0, kMaxExponent);
  }
  return mat;
}

void ReadObject(const YamlMap& o, const Scene& scene, std::vector<Object>* out) {
  const std::string type = o.Choice(
      "type", {"sphere", "box", "cylinder", "tube", "disk", "rectangle", "louvers", "baffles"});
  Object obj;
  obj.name = o.String("name", type + std::to_string(out->size()));
  const std::string material = o.String("material");
  obj.material = scene.FindMaterial(material);
  if (obj.material < 0) o.Fail("material", "unknown material '" + material + "'");

  if (type == "sphere") {
    obj.shape = ShapeKind::kSphere;
    obj.center_m = Point(o, "center");
    obj.radius_m = Positive(o, "radius");
    out->push_back(obj);
  } else if (type == "box") {
    obj.shape = ShapeKind::kBox;
    obj.center_m = Point(o, "center");
    obj.half_size_m = 0.5 * PositiveVector(o, "size", 3);
    if (o.Has("rotation_deg")) obj.world_from_local = RotationFromEulerDeg(o.Vector3("rotation_deg"));
    out->push_back(obj);
  } else if (type == "cylinder" || type == "tube") {
    obj.shape = ShapeKind::kCylinder;
    obj.center_m = Point(o, "center");
    obj.world_from_local = FrameFromAxis(Unit(o, "axis"));
    obj.radius_m = Positive(o, "radius");
    obj.half_length_m = 0.5 * Positive(o, "length");
    obj.capped = o.Bool("capped", type == "cylinder");
    out->push_back(obj);
  } else if (type == "disk") {
    obj.shape = ShapeKind::kDisk;
    obj.center_m = Point(o, "center");
    obj.world_from_local = FrameFromAxis(Unit(o, "normal"));
    obj.radius_m = Positive(o, "radius");
    out->push_back(obj);
  } else if (type == "rectangle") {
    obj.shape = ShapeKind::kRectangle;
    obj.center_m = Point(o, "center");
    obj.world_from_local = FrameFromNormalTangent(o, Unit(o, "normal"), Unit(o, "tangent"), "tangent");
    const Eigen::Vector3d size = PositiveVector(o, "size", 2);
    obj.half_size_m = {0.5 * size.x(), 0.5 * size.y(), 0.0};
    out->push_back(obj);
  } else {
    // Generators: `count` copies of a box (louvers) or a rectangle (baffles),
    // the i-th centred at first_center + i * step.
    const int count = o.Integer("count", 1, kMaxGeneratorCount);
    const Eigen::Vector3d first = Point(o, "first_center");
    const Eigen::Vector3d step = Point(o, "step");
    if (type == "louvers") {
      obj.shape = ShapeKind::kBox;
      obj.half_size_m = 0.5 * PositiveVector(o, "size", 3);
      if (o.Has("rotation_deg")) obj.world_from_local = RotationFromEulerDeg(o.Vector3("rotation_deg"));
    } else {
      obj.shape = ShapeKind::kRectangle;
      obj.world_from_local = FrameFromNormalTangent(o, Unit(o, "normal"), Unit(o, "tangent"), "tangent");
      const Eigen::Vector3d size = PositiveVector(o, "size", 2);
      obj.half_size_m = {0.5 * size.x(), 0.5 * size.y(), 0.0};
    }
    const std::string base = obj.name;
    for (int i = 0; i < count; ++i) {
      obj.name = base + "[" + std::to_string(i) + "]";
      obj.center_m = first + i * step;
      out->push_back(obj);
    }
  }
}

Patch ReadPatch(const YamlMap& p) {
  Patch patch;
  patch.name = p.String("name");
  patch.origin = Point(p, "origin");
  const Eigen::Vector3d normal = Unit(p, "normal");
  const Eigen::Vector3d tangent = Unit(p, "tangent");
  const Eigen::Matrix3d frame = FrameFromNormalTangent(p, normal, tangent, "tangent");
  patch.tangent = frame.col(0);
  patch.normal = frame.col(2);
  patch.width_m = Positive(p, "width");
  patch.height_m = Positive(p, "height");
  ValidatePatch(patch, p.path());
  return patch;
}

Scene ReadScene(const YamlMap& top) {
  Scene scene;
  scene.name = top.String("name", "scene");
  for (const YamlMap& m : top.MapList("materials")) {
    Material mat = ReadMaterial(m);
    if (scene.FindMaterial(mat.name) >= 0) m.Fail("name", "duplicate material name '" + mat.name + "'");
    scene.materials.push_back(std::move(mat));
  }
  for (const YamlMap& o : top.MapList("objects")) ReadObject(o, scene, &scene.objects);
  for (const YamlMap& p : top.MapList("patches")) {
    Patch patch = ReadPatch(p);
    for (const Patch& q : scene.patches)
      if (q.name == patch.name) p.Fail("name", "duplicate patch name '" + patch.name + "'");
    scene.patches.push_back(std::move(patch));
  }
  top.CheckAllKeysUsed();
  if (scene.objects.empty()) top.Fail("objects", "a scene needs at least one object");
  if (scene.patches.empty()) top.Fail("patches", "a scene needs at least one patch");
  const bool has_emitter = std::any_of(scene.objects.begin(), scene.objects.end(), [&](const Object& o) {
    const Material& m = scene.materials[static_cast<size_t>(o.material)];
    return m.kind == MaterialKind::kEmitter && m.rgb.maxCoeff() > 0.0;
  });
  if (!has_emitter) top.Fail("objects", "a scene needs at least one object with an emitting material");
  return scene;
}

}  // namespace

double Material::ProfileFactor(double cos_theta) const {
  if (!(cos_theta > 0.0)) return 0.0;
  switch (profile) {
    case EmissionProfile::kLambertian:
      return 1.0;
    case EmissionProfile::kCosinePower:
      return std::pow(std::min(cos_theta, 1.0), exponent);
    case EmissionProfile::kTable: {
      const double theta_deg = std::acos(std::min(cos_theta, 1.0)) * 180.0 / std::numbers::pi;
      const auto& t = table_theta_deg;
      if (theta_deg <= t.front()) return table_factor.front();
      if (theta_deg >= t.back()) return table_factor.back();
      const size_t i = static_cast<size_t>(std::upper_bound(t.begin(), t.end(), theta_deg) - t.begin());
      const double w = (theta_deg - t[i - 1]) / (t[i] - t[i - 1]);
      return (1.0 - w) * table_factor[i - 1] + w * table_factor[i];
    }
  }
  return 0.0;
}

double Object::area_m2() const {
  constexpr double kPi = std::numbers::pi;
  switch (shape) {
    case ShapeKind::kSphere:
      return 4.0 * kPi * radius_m * radius_m;
    case ShapeKind::kBox: {
      const Eigen::Vector3d s = 2.0 * half_size_m;
      return 2.0 * (s.x() * s.y() + s.y() * s.z() + s.z() * s.x());
    }
    case ShapeKind::kCylinder:
      return 2.0 * kPi * radius_m * 2.0 * half_length_m + (capped ? 2.0 * kPi * radius_m * radius_m : 0.0);
    case ShapeKind::kDisk:
      return kPi * radius_m * radius_m;
    case ShapeKind::kRectangle:
      return 4.0 * half_size_m.x() * half_size_m.y();
  }
  return 0.0;
}

int Scene::FindMaterial(const std::string& material_name) const {
  for (size_t i = 0; i < materials.size(); ++i)
    if (materials[i].name == material_name) return static_cast<int>(i);
  return -1;
}

const Patch& Scene::FindPatch(const std::string& patch_name) const {
  for (const Patch& p : patches)
    if (p.name == patch_name) return p;
  throw Error({.field = "patches", .value = patch_name, .rule = "no patch of this name in scene '" + name + "'"});
}

Eigen::Matrix3d RotationFromEulerDeg(const Eigen::Vector3d& rotation_deg) {
  const Eigen::Vector3d r = rotation_deg * (std::numbers::pi / 180.0);
  return (Eigen::AngleAxisd(r.z(), Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(r.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(r.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Scene LoadScene(const std::filesystem::path& path) { return ReadScene(YamlMap::LoadFile(path)); }

Scene ParseScene(const std::string& text, const std::string& name) {
  return ReadScene(YamlMap::LoadString(text, name));
}

}  // namespace nfp::acquisition
