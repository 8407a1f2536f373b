#include "nfp/photometry/rays.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <ctime>
#include <fstream>
#include <memory>
#include <random>

#include "fail.h"
#include "nfp/codec/photometry.h"
#include "nfp/core/atomic_file.h"
#include "nfp/core/error.h"
#include "nfp/core/grid.h"
#include "nfp/photometry/tm25.h"
#include "nfp/photometry/zemax_source.h"
#include "parallel.h"

namespace nfp::photometry {
namespace {

using internal::Fail;

// Linear Rec. 709 / sRGB to CIE XYZ, rows X and Z (IEC 61966-2-1); Y is
// kLuminanceWeights, as everywhere in the project.
constexpr double kX[3] = {0.4124564, 0.3575761, 0.1804375};
constexpr double kZ[3] = {0.0193339, 0.1191920, 0.9503041};

constexpr double kMmPerM = 1000.0;

// Does the cell [k0, k1] x [l0, l1] of Nusselt coordinates reach inside the
// direction disk? (Its point nearest the disk's centre is inside.)
bool CellMeetsDisk(int k, int l, int nk, int nl) {
  auto nearest = [](int i, int n) {
    const double lo = MuFromKappa(double(i) / n), hi = MuFromKappa(double(i + 1) / n);
    return lo > 0 ? lo : hi < 0 ? hi : 0.0;
  };
  const double x = nearest(k, nk), y = nearest(l, nl);
  return x * x + y * y < 1.0;
}

// Vose's alias method: probability[i] and alias[i] such that picking i
// uniformly, then keeping it with probability[i] or taking alias[i], draws
// i with probability weight[i] / sum.
void BuildAliasTable(const std::vector<double>& weight, std::vector<float>* probability, std::vector<uint32_t>* alias) {
  const size_t n = weight.size();
  double sum = 0.0;
  for (double w : weight) sum += w;
  std::vector<double> scaled(n);
  std::vector<uint32_t> small, large;
  for (size_t i = 0; i < n; ++i) {
    scaled[i] = weight[i] * static_cast<double>(n) / sum;
    (scaled[i] < 1.0 ? small : large).push_back(static_cast<uint32_t>(i));
  }
  probability->assign(n, 1.0f);
  alias->resize(n);
  for (size_t i = 0; i < n; ++i) (*alias)[i] = static_cast<uint32_t>(i);
  while (!small.empty() && !large.empty()) {
    const uint32_t s = small.back(), l = large.back();
    small.pop_back();
    (*probability)[s] = static_cast<float>(scaled[s]);
    (*alias)[s] = l;
    scaled[l] -= 1.0 - scaled[s];
    if (scaled[l] < 1.0) {
      large.pop_back();
      small.push_back(l);
    }
  }
  // What is left is 1 up to rounding: kept with probability 1.
}

std::string NowIso8601() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

}  // namespace

RaySampler::RaySampler(std::span<const codec::CompressedLightField* const> patches, std::span<const std::string> names) {
  NFP_CHECK_EQ(patches.size(), names.size());
  if (patches.empty()) Fail("", "patches", "0", "a luminaire needs at least one .wlf");
  for (size_t p = 0; p < patches.size(); ++p) {
    const codec::CompressedLightField& field = *patches[p];
    if (field.units() != "cd/m^2")
      Fail(names[p], "units", field.units(), "ray files need luminance in cd/m^2 (this .wlf has no photometric units)");
    if (field.channels() != 1 && field.channels() != 3)
      Fail(names[p], "channels", std::to_string(field.channels()), "ray files need 1 channel (Y) or 3 (RGB)");
  }
  tristimulus_ = std::all_of(patches.begin(), patches.end(), [](const auto* f) { return f->channels() == 3; });
  for (size_t p = 0; p < patches.size(); ++p) {
    const codec::CompressedLightField& field = *patches[p];
    const LightField dense = field.Decode();
    PatchGrid g;
    g.patch = field.patch();
    g.nu = field.shape().nu();
    g.nv = field.shape().nv();
    g.nk = field.shape().nk();
    g.nl = field.shape().nl();
    g.first_cell = cell_flux_.size();
    const int64_t n = field.shape().samples();
    NFP_CHECK_LE(static_cast<uint64_t>(cell_flux_.size() + n), uint64_t{0xffffffff});
    const double cell_measure = g.patch.area_m2() / (double(g.nu) * g.nv) * 4.0 / (double(g.nk) * g.nl);
    for (int64_t i = 0; i < n; ++i) {
      const int k = static_cast<int>((i / (int64_t{g.nu} * g.nv)) % g.nk);
      const int l = static_cast<int>(i / (int64_t{g.nu} * g.nv * g.nk));
      double rgb[3] = {0, 0, 0}, y = 0.0;
      if (field.channels() == 1) {
        y = dense.data()[i];
      } else {
        for (int c = 0; c < 3; ++c) rgb[c] = dense.data()[c * n + i];
        y = Luminance(rgb[0], rgb[1], rgb[2]);
      }
      double flux = y * cell_measure;
      if (!(flux > 0.0) || !CellMeetsDisk(k, l, g.nk, g.nl)) {
        dropped_lm_ += std::abs(flux);
        flux = 0.0;
      }
      cell_flux_.push_back(flux);
      cell_patch_.push_back(static_cast<uint32_t>(p));
      flux_lm_ += flux;
      if (tristimulus_) {
        double x = 0.0, z = 0.0;
        for (int c = 0; c < 3; ++c) {
          x += kX[c] * rgb[c];
          z += kZ[c] * rgb[c];
        }
        // Negative X or Z (out-of-gamut noise of a lossy field) would be
        // rejected by readers; 0 is the nearest valid colour.
        x_over_y_.push_back(flux > 0.0 ? static_cast<float>(std::max(0.0, x / y)) : 0.0f);
        z_over_y_.push_back(flux > 0.0 ? static_cast<float>(std::max(0.0, z / y)) : 0.0f);
      }
    }
    wlf_flux_lm_ += codec::TotalFlux(field).luminous_lm;
    patches_.push_back(g);
  }
  if (!(flux_lm_ > 0.0)) Fail(names[0], "patches", "", "the luminaire emits no light: no ray to draw");
  BuildAliasTable(cell_flux_, &alias_probability_, &alias_);
}

int64_t RaySampler::CellOf(size_t patch, const Eigen::Vector3d& x, const Eigen::Vector3d& d) const {
  const PatchGrid& g = patches_[patch];
  const Eigen::Vector3d r = x - g.patch.origin;
  const double u = r.dot(g.patch.tangent) / g.patch.width_m, v = r.dot(g.patch.bitangent()) / g.patch.height_m;
  const double kappa = KappaFromMu(d.dot(g.patch.tangent)), lambda = KappaFromMu(d.dot(g.patch.bitangent()));
  const auto index = [](double t, int n) { return std::clamp(static_cast<int>(std::floor(t * n)), 0, n - 1); };
  if (u < 0 || u > 1 || v < 0 || v > 1 || d.dot(g.patch.normal) <= 0) return -1;
  return static_cast<int64_t>(g.first_cell) +
         MakeGridShape(g.nu, g.nv, g.nk, g.nl)
             .Index(index(u, g.nu), index(v, g.nv), index(kappa, g.nk), index(lambda, g.nl));
}

void RaySampler::SampleChunk(uint64_t seed, uint64_t chunk, size_t count, double ray_flux_lm, float* out) const {
  NFP_CHECK_LE(count, kRaysPerChunk);
  std::seed_seq seq{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32), static_cast<uint32_t>(chunk),
                    static_cast<uint32_t>(chunk >> 32)};
  std::mt19937_64 engine(seq);
  const auto uniform = [&engine] { return static_cast<double>(engine() >> 11) * 0x1p-53; };  // [0, 1)
  const uint64_t n = cell_flux_.size();
  const int columns = this->columns();
  for (size_t r = 0; r < count; ++r) {
    // One 64-bit draw picks the column (high half, multiply-shift) and
    // decides it against its alias (low half).
    const uint64_t bits = engine();
    uint64_t cell = ((bits >> 32) * n) >> 32;
    if (static_cast<double>(bits & 0xffffffffu) * 0x1p-32 >= alias_probability_[cell]) cell = alias_[cell];
    const PatchGrid& g = patches_[cell_patch_[cell]];
    const uint64_t local = cell - g.first_cell;
    const int u = static_cast<int>(local % g.nu), v = static_cast<int>((local / g.nu) % g.nv);
    const int k = static_cast<int>((local / (uint64_t(g.nu) * g.nv)) % g.nk);
    const int l = static_cast<int>(local / (uint64_t(g.nu) * g.nv * g.nk));
    const Eigen::Vector3d p = g.patch.PointAt((u + uniform()) / g.nu, (v + uniform()) / g.nv);
    double mx = 0.0, my = 0.0;
    do {  // uniform in the part of the cell inside the disk
      mx = MuFromKappa((k + uniform()) / g.nk);
      my = MuFromKappa((l + uniform()) / g.nl);
    } while (mx * mx + my * my >= 1.0);
    const Eigen::Vector3d d =
        mx * g.patch.tangent + my * g.patch.bitangent() + std::sqrt(1.0 - mx * mx - my * my) * g.patch.normal;
    float* ray = out + r * columns;
    for (int i = 0; i < 3; ++i) {
      ray[i] = static_cast<float>(kMmPerM * p[i]);
      ray[3 + i] = static_cast<float>(d[i]);
    }
    ray[6] = static_cast<float>(ray_flux_lm);
    if (tristimulus_) {
      ray[7] = static_cast<float>(ray_flux_lm * x_over_y_[cell]);
      ray[8] = static_cast<float>(ray_flux_lm * z_over_y_[cell]);
    }
  }
}

void RayExportOptions::Validate() const {
  if (path.empty() && zemax_path.empty()) Fail("", "--tm25/--zemax-ray", "", "name the ray file to write");
  if (!path.empty() && path == zemax_path)
    Fail("", "--zemax-ray", zemax_path.string(), "must not be the --tm25 file");
  if (rays < 1 || rays > kMaxRays)
    Fail("", "--rays", std::to_string(rays), "must be 1 to " + std::to_string(kMaxRays));
  if (threads < 0) Fail("", "--threads", std::to_string(threads), "must be 0 (all cores) or more");
  if (created.size() > 28) Fail("", "created", created, "at most 28 characters (TM-25 4.7.1.7)");
}

RayExportSummary ExportRayFile(std::span<const codec::CompressedLightField* const> patches,
                               std::span<const std::string> names, const RayExportOptions& options) {
  options.Validate();
  const RaySampler sampler(patches, names);
  // The rays carry the .wlf's own flux (the root coefficient's; negative
  // cells subtract from it, as they do in the codec's flux): each the float
  // nearest flux / N, the header's total what they sum to.
  if (!(sampler.wlf_flux_lm() > 0.0)) Fail(names[0], "flux", std::to_string(sampler.wlf_flux_lm()), "the .wlf emits no light");
  const double ray_flux = static_cast<float>(sampler.wlf_flux_lm() / static_cast<double>(options.rays));
  const double total_flux = ray_flux * static_cast<double>(options.rays);
  Tm25Header h;
  h.creation_method = options.simulated ? 0 : 1;
  h.luminous_flux_lm = static_cast<float>(total_flux);
  h.rays = options.rays;
  h.created = options.created.empty() ? NowIso8601() : options.created;
  h.luminous_flux = true;
  h.tristimulus = sampler.tristimulus();
  h.description = {options.source_name.substr(0, 1000),
                   "unknown",
                   "nearfield (light field resampled from a near-field capture)",
                   "nfp export --tm25",
                   options.simulated ? "nearfield simulated gantry rig" : "nearfield near-field goniophotometer",
                   "unknown",
                   "unknown",
                   "rays importance-sampled from the .wlf light field, seed " + std::to_string(options.seed),
                   "positions in mm in the luminaire frame of the .wlf patches"};
  for (std::string& text : h.description)
    for (char& c : text)
      if (c < 32 || c > 126) c = '?';  // the description blocks are written as ASCII
  NFP_CHECK_EQ(static_cast<uint64_t>(sampler.columns()), static_cast<uint64_t>(h.columns()));

  // The Zemax file: the same rays' first 7 columns (x y z l m n flux), in
  // lumens and mm. The Zemax header's flux fields hold the total (its
  // angular-range, location and rotation fields are unused by OpticStudio
  // and left 0).
  ZemaxSourceHeader z;
  z.rays = static_cast<uint32_t>(options.rays);
  z.description = ("nearfield " + options.source_name + ", nfp export, seed " + std::to_string(options.seed)).substr(0, 99);
  for (char& c : z.description)
    if (c < 32 || c > 126) c = '?';
  z.source_flux = z.ray_set_flux = static_cast<float>(total_flux);
  z.units = ZemaxSourceHeader::Units::kMillimetres;
  z.format = ZemaxSourceHeader::Format::kFluxOnly;
  z.flux_type = ZemaxSourceHeader::FluxType::kLumens;

  std::unique_ptr<AtomicFileWriter> tm25, zemax;
  if (!options.path.empty()) {
    tm25 = std::make_unique<AtomicFileWriter>(options.path);
    tm25->Append(WriteTm25Header(h));
  }
  if (!options.zemax_path.empty()) {
    zemax = std::make_unique<AtomicFileWriter>(options.zemax_path);
    zemax->Append(WriteZemaxSourceHeader(z));
  }
  const uint64_t chunks = (options.rays + kRaysPerChunk - 1) / kRaysPerChunk;
  const int threads = options.threads > 0 ? options.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  // A batch of chunks is drawn in parallel, then written in order: memory
  // is the batch (4 chunks a thread, about 2.4 MB each for RGB).
  const uint64_t batch = 4 * static_cast<uint64_t>(threads);
  const int columns = sampler.columns();
  std::vector<std::vector<float>> buffers(batch);
  std::vector<float> zemax_records;
  for (uint64_t first = 0; first < chunks; first += batch) {
    const uint64_t in_batch = std::min(batch, chunks - first);
    internal::ParallelFor(in_batch, threads, [&](size_t b) {
      const uint64_t chunk = first + b;
      const size_t count = static_cast<size_t>(std::min(kRaysPerChunk, options.rays - chunk * kRaysPerChunk));
      buffers[b].resize(count * columns);
      sampler.SampleChunk(options.seed, chunk, count, ray_flux, buffers[b].data());
    });
    for (uint64_t b = 0; b < in_batch; ++b) {
      const std::vector<float>& rays = buffers[b];
      if (tm25) tm25->Append(std::span<const char>(reinterpret_cast<const char*>(rays.data()), rays.size() * 4));
      if (!zemax) continue;
      const size_t count = rays.size() / columns;
      zemax_records.resize(count * 7);
      for (size_t r = 0; r < count; ++r) std::copy_n(&rays[r * columns], 7, &zemax_records[r * 7]);
      zemax->Append(std::span<const char>(reinterpret_cast<const char*>(zemax_records.data()), zemax_records.size() * 4));
    }
    if (options.progress) options.progress(std::min(options.rays, (first + in_batch) * kRaysPerChunk), options.rays);
  }
  RayExportSummary summary;
  summary.rays = options.rays;
  if (tm25) {
    NFP_CHECK_EQ(tm25->bytes_written(), h.ray_offset + h.rays * h.record_bytes());
    summary.file_bytes = tm25->bytes_written();
  }
  if (zemax) {
    NFP_CHECK_EQ(zemax->bytes_written(), kZemaxHeaderBytes + options.rays * z.record_bytes());
    summary.zemax_file_bytes = zemax->bytes_written();
  }
  // Both complete before either is renamed into place.
  if (tm25) tm25->Commit();
  if (zemax) zemax->Commit();
  summary.ray_flux_lm = total_flux;
  summary.wlf_flux_lm = sampler.wlf_flux_lm();
  summary.dropped_lm = sampler.dropped_lm();
  summary.tristimulus = sampler.tristimulus();
  return summary;
}

LuminousRayReader::LuminousRayReader(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(path.string(), "", "", "cannot open for reading");
  char magic[4] = {0, 0, 0, 0};
  in.read(magic, 4);
  const std::string_view first(magic, static_cast<size_t>(in.gcount()));
  int32_t identifier = 0;
  if (first.size() == 4) std::memcpy(&identifier, magic, 4);
  if (first == "TM25") {
    tm25_ = std::make_unique<Tm25Reader>(path);
    const Tm25Header& h = tm25_->header();
    flux_column_ = h.luminous_flux_column();
    columns_ = h.columns();
    if (flux_column_ < 0)
      Fail(path.string(), "luminous flux flag", "0", "binning in lx and cd needs each ray's luminous flux");
  } else if (identifier == kZemaxIdentifier || identifier == kZemaxOldIdentifier) {
    zemax_ = std::make_unique<ZemaxSourceReader>(path);
    const ZemaxSourceHeader& h = zemax_->header();
    if (h.flux_type != ZemaxSourceHeader::FluxType::kLumens)
      Fail(path.string(), "flux type", "0 (watts)", "binning in lx and cd needs rays in lumens (flux type 1)");
    columns_ = h.columns();
    mm_per_unit_ = h.millimetres_per_unit();
  } else {
    Fail(path.string(), "file type", "",
         "neither a TM-25 ray file (starts with TM25) nor a Zemax binary source file (identifier 1010 or 8675309)");
  }
}

LuminousRayReader::~LuminousRayReader() = default;

uint64_t LuminousRayReader::rays() const { return tm25_ ? tm25_->header().rays : zemax_->header().rays; }

size_t LuminousRayReader::Read(size_t max_rays, std::vector<float>* rays) {
  const size_t n = tm25_ ? tm25_->Read(max_rays, &buffer_) : zemax_->Read(max_rays, &buffer_);
  rays->resize(n * kColumns);
  for (size_t r = 0; r < n; ++r) {
    const float* in = &buffer_[r * columns_];
    float* out = &(*rays)[r * kColumns];
    for (int i = 0; i < 3; ++i) {
      out[i] = static_cast<float>(in[i] * mm_per_unit_);
      out[3 + i] = in[3 + i];
    }
    out[6] = in[flux_column_];
  }
  return n;
}

std::vector<double> RayFileIlluminance(const std::filesystem::path& path, const ReceiverPlane& plane) {
  plane.Validate();
  LuminousRayReader reader(path);
  const Eigen::Vector3d n = plane.normal();
  std::vector<double> flux(static_cast<size_t>(plane.nx) * plane.ny, 0.0);
  std::vector<float> rays;
  while (const size_t count = reader.Read(kRaysPerChunk, &rays)) {
    for (size_t r = 0; r < count; ++r) {
      const float* ray = &rays[r * LuminousRayReader::kColumns];
      const Eigen::Vector3d x(ray[0] / kMmPerM, ray[1] / kMmPerM, ray[2] / kMmPerM);
      const Eigen::Vector3d d(ray[3], ray[4], ray[5]);
      const double towards = d.dot(n);
      if (towards >= 0.0) continue;  // parallel to the plane or arriving from behind
      const double t = (plane.origin - x).dot(n) / towards;
      if (t <= 0.0) continue;  // the plane is behind the ray's start
      const Eigen::Vector3d hit = x + t * d - plane.origin;
      const double s = hit.dot(plane.u_axis) / plane.width_m, q = hit.dot(plane.v_axis) / plane.height_m;
      if (s < 0 || s >= 1 || q < 0 || q >= 1) continue;
      const int i = std::min(plane.nx - 1, static_cast<int>(s * plane.nx));
      const int j = std::min(plane.ny - 1, static_cast<int>(q * plane.ny));
      flux[static_cast<size_t>(j) * plane.nx + i] += ray[6];
    }
  }
  const double cell_area = plane.width_m / plane.nx * plane.height_m / plane.ny;
  for (double& e : flux) e /= cell_area;
  return flux;
}

IntensityTable RayFileIntensity(const std::filesystem::path& path, const AngleGrid& grid, const PhotometricFrame& frame) {
  grid.Validate();
  frame.Validate();
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  IntensityTable table;
  const int nc = static_cast<int>(std::lround(360.0 / grid.c_step_deg));
  const int ng = static_cast<int>(std::lround(180.0 / grid.gamma_step_deg)) + 1;
  for (int c = 0; c < nc; ++c) table.c_deg.push_back(c * grid.c_step_deg);
  for (int g = 0; g < ng; ++g) table.gamma_deg.push_back(g * grid.gamma_step_deg);
  std::vector<double> flux(static_cast<size_t>(nc) * ng, 0.0);
  const Eigen::Vector3d c90 = frame.c90();
  LuminousRayReader reader(path);
  std::vector<float> rays;
  while (const size_t count = reader.Read(kRaysPerChunk, &rays)) {
    for (size_t r = 0; r < count; ++r) {
      const float* ray = &rays[r * LuminousRayReader::kColumns];
      const Eigen::Vector3d d = Eigen::Vector3d(ray[3], ray[4], ray[5]).normalized();
      const double gamma = std::acos(std::clamp(d.dot(frame.nadir), -1.0, 1.0)) / kDeg;
      double c = std::atan2(d.dot(c90), d.dot(frame.c0)) / kDeg;
      if (c < 0) c += 360.0;
      const int g = std::clamp(static_cast<int>(std::lround(gamma / grid.gamma_step_deg)), 0, ng - 1);
      const int ci = static_cast<int>(std::lround(c / grid.c_step_deg)) % nc;
      // The caps hold every azimuth: binned in plane 0, shared below.
      flux[static_cast<size_t>(g == 0 || g == ng - 1 ? 0 : ci) * ng + g] += ray[6];
    }
  }
  table.candela.assign(flux.size(), 0.0);
  const double half = 0.5 * grid.gamma_step_deg * kDeg, dc = grid.c_step_deg * kDeg;
  const double cap = 2.0 * 3.14159265358979323846 * (1.0 - std::cos(half));
  for (int g = 0; g < ng; ++g) {
    const double gamma = table.gamma_deg[g] * kDeg;
    const double band = dc * (std::cos(gamma - half) - std::cos(gamma + half));
    for (int c = 0; c < nc; ++c) {
      const size_t i = static_cast<size_t>(c) * ng + g;
      table.candela[i] = g == 0 || g == ng - 1 ? flux[g] / cap : flux[i] / band;
    }
  }
  return table;
}

}  // namespace nfp::photometry
