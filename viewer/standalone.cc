#include "nfp/viewer/standalone.h"

#include <nlohmann/json.hpp>

#include "nfp/core/base64.h"
#include "nfp/core/error.h"
#include "nfp/viewer/assets.h"
#include "nfp/viewer/catalog.h"
#include "nfp/viewer/frames.h"
#include "viewer/page_json.h"

namespace nfp::viewer {
namespace {

using nlohmann::json;

std::string_view Asset(std::string_view path) {
  for (const WebAsset& asset : WebAssets())
    if (asset.path == path) return asset.body;
  throw Error({.field = "viewer page", .value = std::string(path),
               .rule = "is not in this build (viewer/wasm needs emscripten: scripts/setup.sh)"});
}

// Text inside <script>: "</" would end the element early.
std::string ScriptSafe(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (size_t i = 0; i < text.size(); ++i) {
    out += text[i];
    if (text[i] == '<' && i + 1 < text.size() && text[i + 1] == '/') out += "\\";  // "<\/": the same string in JS and JSON
  }
  return out;
}

void Replace(std::string& page, std::string_view from, const std::string& to) {
  const size_t at = page.find(from);
  NFP_CHECK(at != std::string::npos);  // viewer/web/index.html's own lines
  page.replace(at, from.size(), to);
}

}  // namespace

bool HasStandalonePage() {
  for (const WebAsset& asset : WebAssets())
    if (asset.path == "/nfp_wasm.wasm") return true;
  return false;
}

std::string StandalonePage(const std::vector<std::filesystem::path>& files, uint64_t max_file_bytes,
                           const std::vector<std::string>& names) {
  NFP_CHECK(names.empty() || names.size() == files.size());
  const std::string_view module = Asset("/nfp_wasm.wasm");
  // The catalog reads them as the server does; no decodes here (the page's workers make their own).
  FileCatalog catalog(files, max_file_bytes, 0);
  catalog.Refresh();
  std::vector<std::shared_ptr<const LoadedField>> fields;
  std::vector<std::string> paths;
  json wlf = json::array();
  for (size_t i = 0; i < catalog.size(); ++i) {
    const CatalogEntry e = catalog.entry(i);
    if (!e.loaded) throw Error({.rule = e.error});
    fields.push_back(e.loaded);
    paths.push_back(e.path.string());
    wlf.push_back(Base64(e.loaded->uncompressed_wlf));
  }
  json colour_map = json::array();
  for (const auto& c : InfernoTable()) colour_map.push_back(json::array({c[0], c[1], c[2]}));
  json list = internal::FilesJson(catalog, true);
  for (size_t i = 0; i < names.size(); ++i) list["files"][i]["path"] = names[i];
  const json data = {{"files", list},
                     {"colormap", colour_map},
                     {"farfield", internal::FarFieldJson(fields, paths)},
                     {"wlf", wlf},
                     {"module", Base64(module)},
                     {"worker", std::string(Asset("/nfp_wasm.js")) + "\n" + std::string(Asset("/render_worker.js"))}};
  std::string page(Asset("/"));
  Replace(page, "<link rel=\"stylesheet\" href=\"/viewer.css\">", "<style>\n" + std::string(Asset("/viewer.css")) + "</style>");
  Replace(page, "<script src=\"/viewer.js\"></script>",
          "<script id=\"nfp-embedded\" type=\"application/json\">" + ScriptSafe(data.dump()) + "</script>\n<script>\n" +
              ScriptSafe(Asset("/viewer.js")) + "</script>");
  return page;
}

}  // namespace nfp::viewer
