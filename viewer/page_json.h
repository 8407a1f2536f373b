// What the viewer page is told about its files, as JSON: the server's
// /api/files and /api/farfield answers, and the same data inlined in a
// standalone page (standalone.h), from one function each.
#pragma once

#include <memory>
#include <span>
#include <string>

#include <nlohmann/json.hpp>

#include "nfp/viewer/catalog.h"

namespace nfp::viewer::internal {

// {files: [{index, path, ok, error | shape, channels, units, levels, bytes,
// kept_coefficients, patch}], camera: nfp render's default view of the first
// file that read, wasm}. The catalog as last refreshed.
nlohmann::json FilesJson(const FileCatalog& catalog, bool wasm);

// {available: true, gamma_deg, planes {"0", "90", "180", "270"}, max_candela,
// table_flux_lm, nadir, c0}, or {available: false, error} for files without
// a far field (e.g. not in cd/m^2). `names` name the fields in errors.
nlohmann::json FarFieldJson(std::span<const std::shared_ptr<const LoadedField>> fields,
                            std::span<const std::string> names);

}  // namespace nfp::viewer::internal
