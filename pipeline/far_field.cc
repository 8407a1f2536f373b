#include "pipeline/far_field.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "nfp/codec/codec.h"
#include "nfp/core/format.h"
#include "nfp/photometry/export.h"
#include "nfp/photometry/illuminance.h"
#include "nfp/photometry/rays.h"

namespace nfp::pipeline::internal {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Why near-field photometry exists, in the report: illuminance on planes
// in front of the luminaire (along its patches' mean normal, facing it; the
// nadir if they cancel) at 0.25 to 10 times its
// size (the patches' largest side), from the light field and from the
// table with the inverse-square law (a point source at the patches'
// centre), 16 x 16 receivers over (size + 2 distance)^2 as in
// docs/photometry.md. Against each other, not against truth: the tracer's
// truth costs minutes (scripts/photometry_table.py measures it).
json NearAgainstFarField(const PipelineConfig& config, const std::vector<const codec::CompressedLightField*>& fields,
                         const std::vector<std::string>& names, const photometry::IntensityTable& table,
                         const photometry::PhotometricFrame& frame) {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero(), normal = Eigen::Vector3d::Zero();
  double size = 0.0;
  for (const auto* f : fields) {
    centre += f->patch().PointAt(0.5, 0.5) / static_cast<double>(fields.size());
    normal += f->patch().area_m2() * f->patch().normal;
    size = std::max({size, f->patch().width_m, f->patch().height_m});
  }
  normal = normal.norm() > 1e-9 ? normal.normalized() : frame.nadir;
  photometry::IlluminanceOptions options;
  options.threads = config.threads;
  const photometry::NearFieldIlluminance near_field(fields, names, options);
  // Receivers face the luminaire: U x V = -normal.
  const Eigen::Vector3d v_axis = normal.unitOrthogonal(), u_axis = normal.cross(v_axis);
  json out = json::array();
  for (double multiple : {0.25, 0.5, 1.0, 2.0, 5.0, 10.0}) {
    const double d = multiple * size, side = size + 2 * d;
    photometry::ReceiverPlane plane;
    plane.u_axis = u_axis;
    plane.v_axis = v_axis;
    plane.origin = centre + d * normal - side / 2 * (u_axis + v_axis);
    plane.width_m = plane.height_m = side;
    plane.nx = plane.ny = 16;
    const std::vector<Eigen::Vector3d> points = plane.Points();
    const std::vector<double> near = near_field.At(points, plane.normal());
    double sq = 0.0, diff = 0.0, mean = 0.0;
    for (size_t i = 0; i < points.size(); ++i) {
      const double far = photometry::InverseSquareIlluminance(table, frame, centre, points[i], plane.normal());
      sq += near[i] * near[i];
      diff += (far - near[i]) * (far - near[i]);
      mean += near[i] / static_cast<double>(points.size());
    }
    out.push_back({{"multiple", multiple},
                   {"distance_m", d},
                   {"near_mean_lx", mean},
                   {"far_relative_rms_difference", sq > 0.0 ? std::sqrt(diff / sq) : 0.0}});
  }
  return out;
}

}  // namespace

json ExportFarField(const FarFieldInputs& in, std::vector<std::string>* outputs) {
  const PipelineConfig& config = in.config;
  if (!config.export_ies && !config.export_ldt && !config.export_tm25) return nullptr;
  photometry::ExportOptions ex;
  const std::string stem = in.patches.size() == 1 ? in.patches[0].patch.name : "luminaire";
  if (config.export_ies) ex.ies_path = in.dir / (stem + ".ies");
  if (config.export_ldt) ex.ldt_path = in.dir / (stem + ".ldt");
  ex.ies_version = config.ies_version == 2002 ? photometry::IesVersion::k2002 : photometry::IesVersion::k2019;
  ex.angles = {config.export_c_step_deg, config.export_gamma_step_deg};
  ex.symmetry = config.export_symmetry;
  ex.simulated = in.simulated;
  ex.info.luminaire = stem;
  ex.info.issue_date.clear();  // today's
  std::vector<const codec::CompressedLightField*> fields;
  std::vector<std::string> names;
  for (const PatchData& p : in.patches) {
    fields.push_back(&p.compressed);
    names.push_back(p.patch.name + ".wlf");
  }
  // The table is made for the summary and the report's polar curves even
  // when no table file is asked for (then ExportLuminaire writes nothing).
  const photometry::ExportSummary s = photometry::ExportLuminaire(fields, names, ex);
  json files = json::array();
  for (const fs::path& f : s.written) {
    files.push_back(f.filename().string());
    outputs->push_back(f.filename().string());
  }
  json rays = nullptr;
  if (config.export_tm25) {
    photometry::RayExportOptions ro;
    ro.path = in.dir / (stem + ".ray");
    ro.rays = static_cast<uint64_t>(config.export_tm25_rays);
    ro.seed = config.seed;
    ro.threads = config.threads;
    ro.simulated = in.simulated;
    ro.source_name = stem;
    const photometry::RayExportSummary r = photometry::ExportRayFile(fields, names, ro);
    files.push_back(ro.path.filename().string());
    outputs->push_back(ro.path.filename().string());
    rays = {{"file", ro.path.filename().string()}, {"rays", r.rays},           {"bytes", r.file_bytes},
            {"ray_flux_lm", r.ray_flux_lm},       {"dropped_lm", r.dropped_lm}, {"tristimulus", r.tristimulus}};
    in.log("  ray file: " + std::to_string(r.rays) + " rays, " + Fixed(r.ray_flux_lm, 1) + " lm; wrote " +
         ro.path.filename().string() + " (" + std::to_string(r.file_bytes) + " bytes)");
  }
  in.log("  far field: " + std::string(photometry::SymmetryName(s.symmetry.symmetry)) + " symmetry, " +
       Fixed(s.table_flux_lm, 1) + " lm in the table, " + Fixed(s.wlf_flux_lm, 1) + " lm in the .wlf, peak " +
       Fixed(s.max_candela, 1) + " cd; wrote " + files.dump());
  // The polar curves of report.html: the two main planes of the table as
  // written (what a reader of the IES file sees), at its gamma angles.
  json polar = {{"gamma_deg", s.table.gamma_deg}};
  for (int c : {0, 90, 180, 270}) {
    std::vector<double> cd;
    for (double g : s.table.gamma_deg) cd.push_back(s.table.Interpolate(c, g));
    polar["c" + std::to_string(c)] = cd;
  }
  return {{"files", files},
          {"tm25", rays},
          {"polar_cd", polar},
          {"near_far", NearAgainstFarField(config, fields, names, s.table, ex.frame)},
          {"symmetry", photometry::SymmetryName(s.symmetry.symmetry)},
          {"angles_deg", {config.export_c_step_deg, config.export_gamma_step_deg}},
          {"table_flux_lm", s.table_flux_lm},
          {"wlf_flux_lm", s.wlf_flux_lm},
          {"quadrature_estimate_lm", std::abs(s.table_flux_lm - s.fine_table_flux_lm)},
          {"max_candela", s.max_candela}};
}

}  // namespace nfp::pipeline::internal
