// nfp illuminance: illuminance on a plane of receivers from .wlf files
// (nfp::photometry::NearFieldIlluminance), optionally beside the far-field
// answer (inverse-square law from the patches' centre) and the simulator's
// truth for the same receivers, and the same receivers from ray files, TM-25
// or Zemax (binned: nfp::photometry::RayFileIlluminance).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <unistd.h>
#include <utility>
#include <vector>

#include "cli/commands.h"
#include "cli/data_lookup.h"
#include "nfp/codec/wlf.h"
#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "nfp/io/image.h"
#include "nfp/photometry/illuminance.h"
#include "nfp/photometry/luminaire_files.h"
#include "nfp/photometry/rays.h"
#include "nfp/photometry/tm25.h"
#include "nfp/photometry/truth.h"
#include "nfp/pipeline/report.h"

namespace nfp::cli {
namespace {

struct IlluminanceArgs {
  std::vector<std::string> inputs, tm25;
  std::string plane = "-0.5,-0.5,-1,1,0,0,0,1,0", size = "1x1", resolution = "64x64", output, truth_scene, ies, plot;
  int subsamples = 2, truth_strata = 32, truth_paths = 1, threads = 0;
  bool json = false;
};

[[noreturn]] void Bad(const std::string& option, const std::string& value, const std::string& rule) {
  ErrorInfo info;
  info.field = option;
  info.value = value;
  info.rule = rule;
  throw Error(info);
}

std::vector<double> Numbers(const std::string& text, char separator, size_t count, const std::string& option) {
  std::vector<double> out;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, separator);) {
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (item.empty() || *end != '\0' || !std::isfinite(v)) Bad(option, text, "not a list of numbers");
    out.push_back(v);
  }
  if (out.size() != count) Bad(option, text, "expected " + std::to_string(count) + " numbers");
  return out;
}

// A false-colour map of the receivers with isolux lines and the patches'
// outlines projected onto the plane (gnuplot), written to `path` as SVG.
void WritePlot(const std::string& path, const photometry::ReceiverPlane& plane, const std::vector<double>& lux,
               const std::vector<Patch>& patches) {
  const std::filesystem::path work =
      std::filesystem::temp_directory_path() / ("nfp_illuminance_plot_" + std::to_string(::getpid()));
  std::filesystem::create_directories(work);
  std::string data;
  char line[128];
  for (int j = 0; j < plane.ny; ++j) {
    for (int i = 0; i < plane.nx; ++i) {
      std::snprintf(line, sizeof line, "%.6g %.6g %.7g\n", (i + 0.5) / plane.nx * plane.width_m,
                    (j + 0.5) / plane.ny * plane.height_m, lux[static_cast<size_t>(j) * plane.nx + i]);
      data += line;
    }
    data += "\n";
  }
  WriteFileAtomic(work / "e.dat", data);
  std::string outline;
  for (const Patch& p : patches) {
    for (const auto& [u, v] : {std::pair{0.0, 0.0}, {1.0, 0.0}, {1.0, 1.0}, {0.0, 1.0}, {0.0, 0.0}}) {
      const Eigen::Vector3d r = p.PointAt(u, v) - plane.origin;
      std::snprintf(line, sizeof line, "%.6g %.6g 0\n", r.dot(plane.u_axis), r.dot(plane.v_axis));
      outline += line;
    }
    outline += "\n";
  }
  WriteFileAtomic(work / "outline.dat", outline);
  const std::string script =
      "set view map\nset size ratio -1\nset xrange [0:" + std::to_string(plane.width_m) + "]\nset yrange [0:" +
      std::to_string(plane.height_m) + "]\n"
      "set palette rgbformulae 33,13,10\nset contour base\n"
      "set cntrparam levels auto 10\nunset clabel\nunset key\nset xlabel 'U (m)'\nset ylabel 'V (m)'\n"
      "set cblabel 'E (lx)'\nset title 'illuminance, isolux lines (white), luminaire outline (black)'\n"
      "splot '" + (work / "e.dat").string() + "' using 1:2:3 with pm3d, '" + (work / "e.dat").string() +
      "' using 1:2:3 with lines nosurface lc rgb 'white', '" + (work / "outline.dat").string() +
      "' using 1:2:3 with lines lc rgb 'black' lw 2 nocontours\n";
  const std::string svg = pipeline::RunGnuplot(script, work, 720, 640);
  std::filesystem::remove_all(work);
  WriteFileAtomic(path, svg);
}

int RunIlluminance(const IlluminanceArgs& a) {
  photometry::ReceiverPlane plane;
  const std::vector<double> p = Numbers(a.plane, ',', 9, "--plane");
  plane.origin = {p[0], p[1], p[2]};
  plane.u_axis = Eigen::Vector3d(p[3], p[4], p[5]);
  plane.v_axis = Eigen::Vector3d(p[6], p[7], p[8]);
  const std::vector<double> size = Numbers(a.size, 'x', 2, "--size");
  plane.width_m = size[0];
  plane.height_m = size[1];
  const std::vector<double> res = Numbers(a.resolution, 'x', 2, "--resolution");
  if (res[0] != std::floor(res[0]) || res[1] != std::floor(res[1])) Bad("--resolution", a.resolution, "whole numbers");
  plane.nx = static_cast<int>(res[0]);
  plane.ny = static_cast<int>(res[1]);
  plane.Validate("--plane");
  const std::string ext = std::filesystem::path(a.output).extension().string();
  if (!a.output.empty() && ext != ".csv" && ext != ".exr") Bad("-o", a.output, "must end in .csv or .exr");
  if (!a.plot.empty() && std::filesystem::path(a.plot).extension() != ".svg") Bad("--plot", a.plot, "must end in .svg");
  photometry::IlluminanceOptions options;
  options.subsamples = a.subsamples;
  options.threads = a.threads;
  options.Validate();

  std::vector<codec::CompressedLightField> fields;
  for (const std::string& path : a.inputs) fields.push_back(codec::ReadWlf(path));
  std::vector<const codec::CompressedLightField*> patches;
  std::vector<Patch> geometry;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& f : fields) {
    patches.push_back(&f);
    geometry.push_back(f.patch());
    centre += f.patch().PointAt(0.5, 0.5) / static_cast<double>(fields.size());
  }
  const auto start = std::chrono::steady_clock::now();
  const photometry::NearFieldIlluminance near_field(patches, a.inputs, options);
  const std::vector<Eigen::Vector3d> points = plane.Points();
  const std::vector<double> lux = near_field.At(points, plane.normal());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // The far-field answer: from an IES file if given (as a lighting program
  // would use it, default photometric frame), else from the .wlf's own far
  // field; a point source at the patches' centre either way.
  std::vector<double> far(points.size());
  if (!a.ies.empty()) {
    const photometry::IesFile ies = photometry::ParseIes(ReadFile(a.ies, uint64_t{64} << 20), a.ies);
    for (size_t i = 0; i < points.size(); ++i)
      far[i] = photometry::InverseSquareIlluminance(ies.table, photometry::PhotometricFrame{}, centre, points[i],
                                                    plane.normal());
  } else {
    const photometry::FarFieldIntensity far_field(patches, a.inputs);
    for (size_t i = 0; i < points.size(); ++i)
      far[i] = photometry::InverseSquareIlluminance(far_field, centre, points[i], plane.normal());
  }

  nlohmann::json j;
  j["receivers"] = points.size();
  j["seconds"] = seconds;
  double mean = 0.0, peak = 0.0;
  for (double e : lux) {
    mean += e / static_cast<double>(lux.size());
    peak = std::max(peak, e);
  }
  j["mean_lx"] = mean;
  j["max_lx"] = peak;
  std::vector<double> truth;
  if (!a.truth_scene.empty()) {
    const acquisition::Scene scene = acquisition::LoadScene(SceneFile(a.truth_scene, "--truth-scene"));
    photometry::TruthSampling sampling;
    sampling.strata_per_axis = a.truth_strata;
    sampling.paths_per_point = a.truth_paths;
    sampling.threads = a.threads;
    const std::vector<Eigen::Vector3d> normals(points.size(), plane.normal());
    truth = photometry::TrueIlluminance(scene, geometry, points, normals, sampling);
    j["wlf_relative_rms"] = photometry::RelativeRms(lux, truth);
    j["inverse_square_relative_rms"] = photometry::RelativeRms(far, truth);
  }
  // Ray files: the receivers binned as a ray tracer would, beside the rest.
  nlohmann::json ray_files = nlohmann::json::array();
  for (const std::string& path : a.tm25) {
    const auto ray_start = std::chrono::steady_clock::now();
    const std::vector<double> binned = photometry::RayFileIlluminance(path, plane);
    nlohmann::json r;
    r["file"] = path;
    const photometry::LuminousRayReader reader(path);
    r["format"] = reader.format();
    r["rays"] = reader.rays();
    r["bytes"] = std::filesystem::file_size(path);
    r["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - ray_start).count();
    double ray_mean = 0.0;
    for (double e : binned) ray_mean += e / static_cast<double>(binned.size());
    r["mean_lx"] = ray_mean;
    if (!truth.empty()) r["relative_rms"] = photometry::RelativeRms(binned, truth);
    r["wlf_relative_difference_rms"] = photometry::RelativeRms(binned, lux);
    ray_files.push_back(r);
  }
  if (!a.tm25.empty()) j["tm25"] = ray_files;
  if (!a.output.empty()) {
    if (ext == ".csv") {
      std::string csv = truth.empty() ? "x_m,y_m,z_m,E_lx,E_inverse_square_lx\n"
                                      : "x_m,y_m,z_m,E_lx,E_inverse_square_lx,E_truth_lx\n";
      char line[256];
      for (size_t i = 0; i < points.size(); ++i) {
        std::snprintf(line, sizeof line, "%.6g,%.6g,%.6g,%.7g,%.7g", points[i].x(), points[i].y(), points[i].z(),
                      lux[i], far[i]);
        csv += line;
        if (!truth.empty()) {
          std::snprintf(line, sizeof line, ",%.7g", truth[i]);
          csv += line;
        }
        csv += "\n";
      }
      WriteFileAtomic(a.output, csv);
    } else {
      // Row 0 at the top: receivers j = ny - 1 first, so the image shows the
      // plane as seen from its front (its normal towards the viewer).
      std::vector<float> image(points.size());
      for (int jj = 0; jj < plane.ny; ++jj)
        for (int i = 0; i < plane.nx; ++i)
          image[static_cast<size_t>(plane.ny - 1 - jj) * plane.nx + i] =
              static_cast<float>(lux[static_cast<size_t>(jj) * plane.nx + i]);
      io::WriteImage(a.output, image.data(), plane.nx, plane.ny, 1, false);
    }
  }
  if (!a.plot.empty()) WritePlot(a.plot, plane, lux, geometry);
  if (a.json) {
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("nfp illuminance: %zu receivers in %.2f s, mean %.4g lx, max %.4g lx\n", points.size(), seconds, mean,
                peak);
    if (!truth.empty())
      std::printf("  against the tracer's truth: .wlf %.2f %% RMS, inverse-square law %.2f %% RMS\n",
                  100 * j["wlf_relative_rms"].get<double>(), 100 * j["inverse_square_relative_rms"].get<double>());
    for (const auto& r : ray_files) {
      std::printf("  %s (%llu rays, binned): mean %.4g lx, %.2f %% RMS from the .wlf's", r["file"].get<std::string>().c_str(),
                  static_cast<unsigned long long>(r["rays"].get<uint64_t>()), r["mean_lx"].get<double>(),
                  100 * r["wlf_relative_difference_rms"].get<double>());
      if (r.contains("relative_rms")) std::printf(", %.2f %% RMS against the truth", 100 * r["relative_rms"].get<double>());
      std::printf("\n");
    }
    if (!a.output.empty()) std::printf("  wrote %s\n", a.output.c_str());
    if (!a.plot.empty()) std::printf("  wrote %s\n", a.plot.c_str());
  }
  return 0;
}

}  // namespace

void SetupIlluminance(CLI::App& app, Run& run) {
  auto a = std::make_shared<IlluminanceArgs>();
  app.add_option("inputs", a->inputs, ".wlf file(s): the luminaire's patches, summed")->required();
  app.add_option("--plane", a->plane, "OX,OY,OZ,UX,UY,UZ,VX,VY,VZ: corner and unit axes; receivers face U x V");
  app.add_option("--size", a->size, "WxH metres along U and V");
  app.add_option("--resolution", a->resolution, "NxM receivers");
  app.add_option("-o,--output", a->output, "E.csv (x, y, z, lx per receiver) or E.exr (one channel, lx)");
  app.add_option("--plot", a->plot, "E.svg: false-colour map with isolux lines and the luminaire's outline (gnuplot)");
  app.add_option("--ies", a->ies, "far-field comparison from this IES file (default: the .wlf's own far field)");
  app.add_option("--tm25", a->tm25,
                 "also bin the rays of these ray files (TM-25 or Zemax binary source files) on the receivers (repeat for several)");
  app.add_option("--subsamples", a->subsamples, "quadrature points per (u, v) cell and axis (default 2)");
  app.add_option("--truth-scene", a->truth_scene, "also trace the scene's own illuminance (lamp, spheres, room, FILE.yaml)");
  app.add_option("--truth-strata", a->truth_strata, "truth: n^2 points per patch and receiver (default 32)");
  app.add_option("--truth-paths", a->truth_paths, "truth: paths per point (default 1)");
  app.add_option("--threads", a->threads, "0: all cores");
  app.add_flag("--json", a->json, "print the summary as JSON");
  app.callback([&run, a] { run = [a] { return RunIlluminance(*a); }; });
}

}  // namespace nfp::cli
