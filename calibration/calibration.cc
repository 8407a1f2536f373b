#include "nfp/calibration/calibration.h"

#include <array>

#include "nfp/core/error.h"

namespace nfp::calibration {
namespace {

constexpr std::array<const char*, kLensModelCount> kLensNames = {"none",    "k1",       "k1k2",      "k1k2p",
                                                                  "k1k2pk3", "rational", "thin_prism"};
constexpr std::array<const char*, acquisition::kDistortionCoefficients> kDistortionNames = {
    "k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6", "s1", "s2", "s3", "s4"};

std::string Choices(const auto& names) {
  std::string out;
  for (const char* n : names) out += (out.empty() ? "" : ", ") + std::string(n);
  return out;
}

}  // namespace

std::vector<int> FreeDistortionCoefficients(LensModel model) {
  switch (model) {
    case LensModel::kNone: return {};
    case LensModel::kK1: return {0};
    case LensModel::kK1K2: return {0, 1};
    case LensModel::kK1K2P: return {0, 1, 2, 3};
    case LensModel::kK1K2PK3: return {0, 1, 2, 3, 4};
    case LensModel::kRational: return {0, 1, 2, 3, 4, 5, 6, 7};
    case LensModel::kThinPrism: return {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11};
  }
  NFP_CHECK(false);
  return {};
}

std::string LensModelName(LensModel model) { return kLensNames[static_cast<size_t>(model)]; }

LensModel ParseLensModel(const std::string& name) {
  for (size_t i = 0; i < kLensNames.size(); ++i) {
    if (name == kLensNames[i]) return static_cast<LensModel>(i);
  }
  throw Error({.field = "lens_model", .value = name, .rule = "must be one of " + Choices(kLensNames)});
}

const char* DistortionName(int i) {
  NFP_CHECK(i >= 0 && i < acquisition::kDistortionCoefficients);
  return kDistortionNames[static_cast<size_t>(i)];
}

std::string RigModelName(RigModel model) {
  return model == RigModel::kFreePoses ? "free_poses" : "parametric_gantry";
}

RigModel ParseRigModel(const std::string& name) {
  if (name == "free_poses") return RigModel::kFreePoses;
  if (name == "parametric_gantry") return RigModel::kParametricGantry;
  throw Error({.field = "rig_model", .value = name, .rule = "must be one of free_poses, parametric_gantry"});
}

}  // namespace nfp::calibration
