#include "viewer/page_json.h"

#include "nfp/core/error.h"
#include "nfp/render/render.h"
#include "nfp/viewer/frames.h"

namespace nfp::viewer::internal {

using nlohmann::json;

namespace {

json VectorJson(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

}  // namespace

json FilesJson(const FileCatalog& catalog, bool wasm) {
  json files = json::array();
  json camera;
  for (size_t i = 0; i < catalog.size(); ++i) {
    const CatalogEntry e = catalog.entry(i);
    json f = {{"index", i}, {"path", e.path.string()}, {"ok", e.loaded != nullptr}};
    if (!e.loaded) {
      f["error"] = e.error;
    } else {
      const codec::CompressedLightField& field = e.loaded->field;
      const Patch& p = field.patch();
      f["shape"] = field.shape().size;
      f["channels"] = field.channels();
      f["units"] = field.units();
      f["levels"] = e.loaded->max_level();
      f["bytes"] = field.stats().file_bytes;
      f["kept_coefficients"] = field.stats().kept_coefficients;
      f["patch"] = {{"name", p.name},           {"origin", VectorJson(p.origin)},
                    {"tangent", VectorJson(p.tangent)}, {"normal", VectorJson(p.normal)},
                    {"bitangent", VectorJson(p.bitangent())}, {"width_m", p.width_m},
                    {"height_m", p.height_m}};
      if (camera.is_null()) {
        // `nfp render`'s default camera: the first patch head on, three diagonals away.
        const render::LookAtCamera base = render::MakePatchCamera(p, 0.0, 0.0, 40.0, 512, 512);
        camera = {{"from", VectorJson(base.camera_from_luminaire.Inverse().translation)},
                  {"at", VectorJson(p.PointAt(0.5, 0.5))}, {"up", VectorJson(p.bitangent())}, {"fov_deg", 40.0}};
      }
    }
    files.push_back(f);
  }
  return {{"files", files}, {"camera", camera}, {"wasm", wasm}};
}

json FarFieldJson(std::span<const std::shared_ptr<const LoadedField>> fields, std::span<const std::string> names) {
  photometry::IntensityTable table;
  try {
    table = FarField(fields, names);
  } catch (const Error& e) {
    // Files without photometric units have no far field: a fact about them
    // for the page to show, not a failure.
    return {{"available", false}, {"error", e.what()}};
  }
  json planes = json::object();
  for (size_t c = 0; c < table.c_deg.size(); ++c) {
    const double deg = table.c_deg[c];
    if (deg != 0 && deg != 90 && deg != 180 && deg != 270) continue;
    json values = json::array();
    for (size_t g = 0; g < table.gamma_deg.size(); ++g) values.push_back(table.at(c, g));
    planes[std::to_string(static_cast<int>(deg))] = values;
  }
  const photometry::PhotometricFrame frame;
  return {{"available", true},
          {"gamma_deg", table.gamma_deg},
          {"planes", planes},
          {"max_candela", table.MaxCandela()},
          {"table_flux_lm", photometry::TableFlux(table)},
          {"nadir", VectorJson(frame.nadir)},
          {"c0", VectorJson(frame.c0)}};
}

}  // namespace nfp::viewer::internal
