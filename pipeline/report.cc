#include "nfp/pipeline/report.h"

#include "pipeline/photometric_calibration.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "nfp/core/base64.h"
#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "nfp/core/format.h"
#include "nfp/viewer/standalone.h"

extern char** environ;

namespace nfp::pipeline {
namespace {

namespace fs = std::filesystem;

// The most bytes report.html inlines for its interactive view (the module,
// about 0.45 MB in base64, and the files uncompressed): a report stays a file
// to mail; larger luminaires get the nfp view command instead.
constexpr uint64_t kMaxInlinedViewerBytes = uint64_t{32} << 20;

constexpr uint64_t kMaxSvgBytes = 64 << 20;   // a plot; embedded images make it a few hundred kB at most
constexpr uint64_t kMaxStderrBytes = 1 << 20;

// gnuplot single-quoted string: only ' itself needs doubling.
std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += (c == '\'') ? std::string("''") : std::string(1, c);
  return out + "'";
}

// Text for gnuplot's enhanced mode: _ ^ { } @ & ~ are markup.
std::string Plain(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (std::strchr("_^{}@&~", c)) out += "\\\\";
    out += c;
  }
  return out;
}

std::string Html(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string Number(double x, int digits = 4) {
  if (!std::isfinite(x)) return "-";
  char text[64];
  std::snprintf(text, sizeof text, "%.*g", digits, x);
  return text;
}

// A number from `j`, NaN when absent or null.
double Num(const nlohmann::json& j, const char* key) {
  return j.contains(key) && j[key].is_number() ? j[key].get<double>() : NAN;
}

std::string Percent(const nlohmann::json& j, const char* key) {
  if (!j.contains(key) || !j[key].is_number()) return "-";
  return Number(100 * j[key].get<double>(), 3) + " %";
}

}  // namespace

std::string RunGnuplot(const std::string& script, const fs::path& workdir, int width_px, int height_px) {
  fs::create_directories(workdir);
  static int counter = 0;
  const std::string stem = "plot" + std::to_string(++counter);
  const fs::path script_path = workdir / (stem + ".gp");
  const fs::path svg_path = workdir / (stem + ".svg");
  const fs::path err_path = workdir / (stem + ".err");
  std::ostringstream full;
  full << "set terminal svg size " << width_px << "," << height_px << " dynamic enhanced font 'Helvetica,11' name "
       << Quote(stem) << "\nset output " << Quote(svg_path.string()) << "\n"
       << script << "\nunset output\n";
  WriteFileAtomic(script_path, full.str());

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  std::string program = "gnuplot", arg = script_path.string();
  char* argv[] = {program.data(), arg.data(), nullptr};
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, "gnuplot", &actions, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    throw Error({.field = "gnuplot",
                 .rule = rc == ENOENT ? "gnuplot is not installed: apt-get install gnuplot-nox (scripts/setup.sh)"
                                      : std::string("cannot start gnuplot: ") + std::strerror(rc)});
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  std::string err = fs::exists(err_path) ? ReadFile(err_path, kMaxStderrBytes) : "";
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || !fs::exists(svg_path)) {
    throw Error({.file = script_path.string(), .field = "gnuplot", .rule = "gnuplot failed: " + err});
  }
  std::string svg = ReadFile(svg_path, kMaxSvgBytes);
  // Inline SVG in HTML: drop the XML prologue and DOCTYPE.
  const size_t start = svg.find("<svg");
  if (start == std::string::npos) throw Error({.file = svg_path.string(), .rule = "gnuplot wrote no <svg> element"});
  fs::remove(script_path);
  fs::remove(svg_path);
  fs::remove(err_path);
  return svg.substr(start);
}

std::string HeatMapSvg(const HeatMap& map, const fs::path& workdir, const std::string& name) {
  NFP_CHECK_EQ(map.values.size(), size_t(map.width) * map.height);
  fs::create_directories(workdir);
  const fs::path data = workdir / (name + ".dat");
  std::ostringstream text;
  double lo = INFINITY, hi = -INFINITY, absmax = 0;
  for (int y = 0; y < map.height; ++y) {
    for (int x = 0; x < map.width; ++x) {
      const double v = map.values[size_t(y) * map.width + x];
      text << (x ? " " : "") << Number(v, 7);
      lo = std::min(lo, v);
      hi = std::max(hi, v);
      absmax = std::max(absmax, std::fabs(v));
    }
    text << "\n";
  }
  WriteFileAtomic(data, text.str());
  const double dx = (map.x1 - map.x0) / map.width, dy = (map.y1 - map.y0) / map.height;
  std::ostringstream s;
  s << "set title " << Quote(Plain(map.title)) << "\nset xlabel " << Quote(Plain(map.xlabel)) << "\nset ylabel "
    << Quote(Plain(map.ylabel)) << "\nset cblabel " << Quote(Plain(map.cblabel)) << "\n"
    << "set xrange [" << map.x0 << ":" << map.x1 << "]\nset yrange [" << map.y0 << ":" << map.y1 << "]\n"
    << "set size ratio -1\nset tics out\n";
  if (map.diverging) {
    const double m = absmax > 0 ? absmax : 1;
    s << "set palette defined (-1 '#2166ac', 0 '#f7f7f7', 1 '#b2182b')\nset cbrange [" << -m << ":" << m << "]\n";
  } else {
    s << "set palette defined (0 '#440154', 0.25 '#3b528b', 0.5 '#21918c', 0.75 '#5ec962', 1 '#fde725')\n";
    if (hi > lo) s << "set cbrange [" << lo << ":" << hi << "]\n";
  }
  s << "plot " << Quote(data.string()) << " matrix using (" << map.x0 << " + ($1 + 0.5) * " << dx << "):("
    << map.y0 << " + ($2 + 0.5) * " << dy << "):3 with image notitle\n";
  std::string svg = RunGnuplot(s.str(), workdir, 420, 360);
  fs::remove(data);
  return svg;
}

std::string LinePlotSvg(const LinePlot& plot, const fs::path& workdir, const std::string& name) {
  fs::create_directories(workdir);
  const fs::path data = workdir / (name + ".dat");
  std::ostringstream text;
  // Points gnuplot cannot place (NaN, or not positive on a log axis) are left
  // out; a series left empty is not plotted, and a plot with no point at all
  // becomes an empty frame that says so (gnuplot refuses to plot nothing).
  std::vector<size_t> plotted;
  for (size_t k = 0; k < plot.series.size(); ++k) {
    const Series& series = plot.series[k];
    NFP_CHECK_EQ(series.x.size(), series.y.size());
    int points = 0;
    for (size_t i = 0; i < series.x.size(); ++i) {
      const double x = series.x[i], y = series.y[i];
      if (!std::isfinite(x) || !std::isfinite(y) || (plot.log_x && !(x > 0)) || (plot.log_y && !(y > 0))) continue;
      text << Number(x, 9) << " " << Number(y, 9) << "\n";
      ++points;
    }
    if (points == 0) continue;
    plotted.push_back(k);
    text << "\n\n";  // gnuplot's index separator
  }
  WriteFileAtomic(data, text.str());
  std::ostringstream s;
  s << "set title " << Quote(Plain(plot.title)) << "\nset xlabel " << Quote(Plain(plot.xlabel)) << "\nset ylabel "
    << Quote(Plain(plot.ylabel)) << "\nset grid\nset key top right\n";
  if (plot.log_x) s << "set logscale x\n";
  if (plot.log_y) s << "set logscale y\n";
  if (plot.boxes) s << "set style fill solid 0.6\nset boxwidth 0.8\nset yrange [0:*]\n";
  if (plotted.empty()) {
    s << "unset logscale\nset label 1 \"no finite values to plot\" at graph 0.5, 0.5 center\nplot [0:1] [0:1] NaN notitle\n";
  } else {
    s << "plot ";
    for (size_t i = 0; i < plotted.size(); ++i) {
      s << (i ? ", " : "") << Quote(data.string()) << " index " << i << " using 1:2 "
        << (plot.boxes ? "with boxes" : "with linespoints pt 7 ps 0.6 lw 1.5") << " title "
        << Quote(Plain(plot.series[plotted[i]].title));
    }
    s << "\n";
  }
  std::string svg = RunGnuplot(s.str(), workdir, 560, 360);
  fs::remove(data);
  return svg;
}

std::string PolarCurvesSvg(const nlohmann::json& polar) {
  constexpr double kPi = 3.14159265358979323846;
  constexpr double kCx = 200, kCy = 200, kRadius = 160;  // px; the picture is 400 x 420
  const std::vector<double> gamma = polar.at("gamma_deg").get<std::vector<double>>();
  double peak = 0.0;
  for (const char* c : {"c0", "c90", "c180", "c270"})
    for (const auto& v : polar.at(c)) peak = std::max(peak, v.get<double>());
  if (!(peak > 0.0)) peak = 1.0;
  // A round scale: the peak's ring is 1, 2 or 5 times a power of ten.
  const double step = std::pow(10.0, std::floor(std::log10(peak)));
  const double top = step * (peak <= step ? 1 : peak <= 2 * step ? 2 : peak <= 5 * step ? 5 : 10);
  auto point = [&](double g_deg, double cd, double side) {
    const double g = g_deg * kPi / 180.0, r = kRadius * cd / top;
    char xy[64];
    std::snprintf(xy, sizeof xy, "%.1f,%.1f", kCx + side * r * std::sin(g), kCy + r * std::cos(g));
    return std::string(xy);
  };
  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"400\" height=\"420\" viewBox=\"0 0 400 420\" "
    << "font-family=\"Helvetica,Arial,sans-serif\" font-size=\"11\">\n<rect width=\"400\" height=\"420\" fill=\"white\"/>\n";
  for (int ring = 1; ring <= 4; ++ring) {
    const double r = kRadius * ring / 4;
    // Labelled at gamma 175 on the right, clear of the axis labels and of
    // a downlight's curves.
    char label[96];
    std::snprintf(label, sizeof label, "<text x=\"%.1f\" y=\"%.1f\" fill=\"#666\">%.4g cd</text>\n",
                  kCx + r * std::sin(5 * kPi / 180) + 2, kCy - r * std::cos(5 * kPi / 180), top * ring / 4);
    s << "<circle cx=\"" << kCx << "\" cy=\"" << kCy << "\" r=\"" << r << "\" fill=\"none\" stroke=\"#ccc\"/>\n"
      << label;
  }
  for (int g = 0; g <= 180; g += 30)
    for (double side : {-1.0, 1.0}) {
      if (side < 0 && (g == 0 || g == 180)) continue;
      s << "<line x1=\"" << kCx << "\" y1=\"" << kCy << "\" x2=\"" << kCx + side * kRadius * std::sin(g * kPi / 180)
        << "\" y2=\"" << kCy + kRadius * std::cos(g * kPi / 180) << "\" stroke=\"#ddd\"/>\n<text x=\""
        << kCx + side * (kRadius + 14) * std::sin(g * kPi / 180) - 8 << "\" y=\""
        << kCy + (kRadius + 14) * std::cos(g * kPi / 180) + 4 << "\" fill=\"#666\">" << g << "&#176;</text>\n";
    }
  // One path per plane: the left half (C180 or C270) from gamma 180 down to
  // 0, then the right half (C0 or C90) back up to 180.
  auto curve = [&](const char* right, const char* left, const char* colour, const char* dash) {
    std::string d;
    const auto& l = polar.at(left);
    const auto& r = polar.at(right);
    for (size_t i = gamma.size(); i-- > 0;) d += (d.empty() ? "M" : " L") + point(gamma[i], l[i].get<double>(), -1);
    for (size_t i = 0; i < gamma.size(); ++i) d += " L" + point(gamma[i], r[i].get<double>(), 1);
    s << "<path d=\"" << d << "\" fill=\"none\" stroke=\"" << colour << "\" stroke-width=\"2\" stroke-dasharray=\""
      << dash << "\"/>\n";
  };
  curve("c0", "c180", "#c0392b", "none");
  curve("c90", "c270", "#2563eb", "6,4");
  s << "<text x=\"8\" y=\"14\" fill=\"#666\">C180 / C270</text><text x=\"330\" y=\"14\" fill=\"#666\">C0 / C90</text>\n"
    << "<line x1=\"20\" y1=\"404\" x2=\"50\" y2=\"404\" stroke=\"#c0392b\" stroke-width=\"2\"/>"
    << "<text x=\"56\" y=\"408\">C0-C180</text>"
    << "<line x1=\"140\" y1=\"404\" x2=\"170\" y2=\"404\" stroke=\"#2563eb\" stroke-width=\"2\" "
    << "stroke-dasharray=\"6,4\"/><text x=\"176\" y=\"408\">C90-C270</text>"
    << "<text x=\"262\" y=\"408\" fill=\"#666\">gamma 0 = nadir</text>\n</svg>";
  return s.str();
}

namespace {

// The interactive view: `nfp view`'s page with the patches' files inlined
// (viewer/standalone.h), in an iframe so that its styles and ids stay apart
// from the report's; it orbits from file:// with no server. Without the
// WebAssembly renderer in this build, or for files too large to inline, the
// command that serves them. docs/viewer.md says why the report embeds it.
std::string ViewerSection(const fs::path& dir, const nlohmann::json& report) {
  std::vector<fs::path> files;
  std::vector<std::string> names;
  std::string command = "nfp view";
  for (const nlohmann::json& p : report["patches"]) {
    names.push_back(p["encode"].value("file", ""));
    files.push_back(dir / names.back());
    command += " " + names.back();
  }
  std::ostringstream h;
  h << "<h2>Interactive view</h2>\n";
  const std::string served = "<code>" + Html(command) + "</code> in this folder serves the full viewer (docs/viewer.md)";
  std::string why;
  if (!viewer::HasStandalonePage()) {
    why = "this build has no WebAssembly renderer (viewer/wasm needs emscripten)";
  } else {
    try {
      const std::string page = viewer::StandalonePage(files, kMaxInlinedViewerBytes, names);
      if (page.size() <= kMaxInlinedViewerBytes) {
        h << "<p>Drag to orbit, shift-drag to pan, wheel to zoom: the luminaire rendered in this page from the "
          << ".wlf files inlined here (" << page.size() << " bytes with the renderer), the same pixels as "
          << "<code>nfp render</code>. Slices and the receiver map need the server: " << served << ".</p>\n"
          << "<iframe id=\"viewer\" title=\"interactive view\" style=\"width:100%;height:1180px;border:1px solid #ddd\" "
          << "srcdoc=\"" << Html(page) << "\"></iframe>\n";
        return h.str();
      }
      why = "the files inlined would make a " + std::to_string(page.size()) + "-byte page, above the report's " +
            std::to_string(kMaxInlinedViewerBytes) + "-byte limit";
    } catch (const Error& e) {
      why = e.what();
    }
  }
  h << "<p>To look around the luminaire interactively: " << served << ". (Not embedded here: " << Html(why) << ".)</p>\n";
  return h.str();
}

}  // namespace

void WriteReportHtml(const fs::path& path, const nlohmann::json& report, const std::vector<Figure>& figures) {
  using nlohmann::json;
  std::ostringstream h;
  const json& capture = report.value("capture", json::object());
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>nfp report: "
    << Html(capture.value("directory", "")) << "</title>\n<style>\n"
    << "body{font-family:Helvetica,Arial,sans-serif;max-width:1200px;margin:1em auto;padding:0 1em;color:#222}\n"
    << "table{border-collapse:collapse;margin:0.5em 0 1em}td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}"
    << "th{background:#f0f0f0}td:first-child,th:first-child{text-align:left}\n"
    << ".figs{display:flex;flex-wrap:wrap;gap:12px}.fig{border:1px solid #ddd;padding:6px;max-width:580px}"
    << ".fig p{font-size:0.9em;color:#444;margin:4px}\ntable.text td{text-align:left}\n</style></head><body>\n";
  h << "<h1>Near-field photometry report</h1>\n<p>Capture <code>" << Html(capture.value("directory", ""))
    << "</code>, rig <b>" << Html(capture.value("rig", "")) << "</b>, " << capture.value("positions", 0)
    << " positions, channels " << Html(capture.value("channels", json::array()).dump()) << ", "
    << (capture.value("has_truth", false) ? "with truth (simulated)" : "no truth") << "; configuration <b>"
    << Html(report.value("config", json::object()).value("name", "")) << "</b>.</p>\n";

  h << "<h2>Stages</h2>\n<table><tr><th>stage</th><th>ran / reused</th><th>seconds</th><th>key</th></tr>\n";
  for (const json& s : report.value("stages", json::array())) {
    h << "<tr><td>" << Html(s.value("name", "")) << "</td><td>" << (s.value("reused", false) ? "reused" : "ran")
      << "</td><td>" << Number(s.value("seconds", 0.0), 3) << "</td><td><code>" << Html(s.value("key", ""))
      << "</code></td></tr>\n";
  }
  h << "</table>\n";

  const json& cal = report.value("calibration", json::object());
  h << "<h2>Calibration</h2>\n<table><tr><th>lens model</th><th>rig model</th><th>views used</th><th>dropped</th>"
    << "<th>residual RMS (px)</th><th>residual sigma (px)</th><th>projection sigma (px)</th><th>ray sigma (mm)</th></tr>"
    << "<tr><td>" << Html(cal.value("lens_model", "")) << "</td><td>" << Html(cal.value("rig_model", "")) << "</td><td>"
    << cal.value("views_used", 0) << "</td><td>" << cal.value("views_dropped", 0) << "</td><td>"
    << Number(Num(cal, "residual_rms_px")) << "</td><td>" << Number(Num(cal, "residual_sigma_px"))
    << "</td><td>" << Number(Num(cal, "projection_sigma_px")) << "</td><td>"
    << Number(Num(cal, "ray_sigma_mm")) << "</td></tr></table>\n<p>" << Html(cal.value("message", "")) << " "
    << Html(cal.value("choice", "")) << "</p>\n";
  if (cal.contains("opencv_default")) {
    h << "<p>vs OpenCV: " << Html(cal["opencv_default"].value("text", "")) << "</p>\n";
  }

  for (const json& p : report.value("patches", json::array())) {
    h << "<h2>Patch <code>" << Html(p.value("name", "")) << "</code></h2>\n";
    const json& enc = p.value("encode", json::object());
    const json& stats = enc.value("stats", json::object());
    h << "<p>Grid " << Html(p.value("grid", "")) << "; " << Html(enc.value("file", "")) << ": "
      << stats.value("file_bytes", 0) << " bytes, " << stats.value("kept_coefficients", 0) << " of "
      << stats.value("coefficients", 0) << " coefficients kept (budget " << Html(enc.value("budget", json::object()).dump())
      << ").</p>\n";
    const json& support = p.value("resample", json::object()).value("grid_support", json::object());
    if (support.contains("finest")) {
      std::string finest;
      for (const json& n : support["finest"]) finest += (finest.empty() ? "" : "x") + std::to_string(n.get<int>());
      h << "<p>The capture supports up to " << finest << " (one pixel ray per cell: "
        << Number(support.value("pixel_rays", 0.0), 3) << " rays from " << support.value("cameras", 0) << " cameras "
        << Number(support.value("camera_spacing_deg", 0.0), 3) << " deg apart, pixels "
        << Number(support.value("pixel_footprint_mm", 0.0), 3) << " mm on the patch; docs/resample.md)"
        << (support["finer_than_supported"].is_string()
                ? "; this grid is finer: " + Html(support["finer_than_supported"].get<std::string>())
                : std::string())
        << ".</p>\n";
    }
    const json& b = p.value("budget", json::object());
    h << "<table><tr><th>error (relative RMS)</th><th>value</th></tr>\n";
    if (b.contains("truth") && b["truth"].is_object()) {
      const json& t = b["truth"];
      h << "<tr><td>resampling, true calibration</td><td>" << Percent(t, "resample_true_calibration") << "</td></tr>"
        << "<tr><td>resampling, estimated calibration</td><td>" << Percent(t, "resample_estimated_calibration") << "</td></tr>"
        << "<tr><td>resampling, nominal rig (uncalibrated)</td><td>" << Percent(t, "resample_nominal_calibration") << "</td></tr>"
        << "<tr><td>of which calibration (quadrature difference)</td><td>" << Percent(t, "calibration_part") << "</td></tr>"
        << "<tr><td>compression, equation 5</td><td>" << Percent(t, "compression_equation5") << "</td></tr>"
        << "<tr><td>compression, measured</td><td>" << Percent(t, "compression_measured") << "</td></tr>"
        << "<tr><th>total, measured against truth</th><th>" << Percent(t, "total_measured") << "</th></tr>"
        << "<tr><th>total, predicted (parts in quadrature)</th><th>" << Percent(t, "total_predicted") << "</th></tr>"
        << "<tr><td>the truth's own noise: the floor under every error against truth</td><td>"
        << (t.contains("truth_noise_relative_rms") && t["truth_noise_relative_rms"].is_number()
                ? Percent(t, "truth_noise_relative_rms")
                : std::string("unknown"))
        << "</td></tr>\n";
    }
    if (b.contains("predicted") && b["predicted"].is_object()) {
      const json& t = b["predicted"];
      h << "<tr><td>predicted: image noise</td><td>" << Percent(t, "noise") << "</td></tr>"
        << "<tr><td>predicted: calibration (covariance draws)</td><td>" << Percent(t, "calibration") << "</td></tr>"
        << "<tr><td>predicted: angular sampling (held-out positions, cell level)</td><td>"
        << (t.contains("sampling") && t["sampling"].is_number() ? Percent(t, "sampling") : std::string("not measured"))
        << "</td></tr>"
        << "<tr><td>predicted: compression, equation 5</td><td>" << Percent(t, "compression_equation5") << "</td></tr>"
        << "<tr><td>predicted: absolute scale (photometric calibration)</td><td>"
        << (t.contains("absolute_scale") ? Percent(t, "absolute_scale") : std::string("not stated")) << "</td></tr>"
        << "<tr><th>predicted total</th><th>" << Percent(t, "total") << "</th></tr>\n";
    }
    h << "</table>\n";
    const json& flux = p.value("flux", json::object());
    h << "<p>Luminous flux from the .wlf: " << Number(Num(flux, "compressed_lm"), 6) << " lm";
    if (flux.contains("scale_uncertainty_lm") && Num(flux, "scale_uncertainty_lm") > 0) {
      h << " &plusmn; " << Number(Num(flux, "scale_uncertainty_lm"), 3) << " lm (absolute scale)";
    }
    if (flux.contains("truth_lm") && flux["truth_lm"].is_number()) {
      h << "; true " << Number(flux["truth_lm"].get<double>(), 6) << " lm ("
        << Number(100 * Num(flux, "relative_difference"), 3) << " %)";
    }
    h << ".</p>\n";
  }

  h << internal::PhotometricCalibrationHtml(report);

  const json& held = report.value("held_out", json::object());
  if (!held.value("positions", json::array()).empty()) {
    h << "<h2>Held-out positions</h2>\n<p>" << Html(held.value("note", "")) << ".</p>\n<table><tr><th>position</th>"
      << "<th>pixels</th><th>relative RMS</th><th>image noise</th><th>excess over noise</th></tr>\n";
    for (const json& p : held["positions"]) {
      h << "<tr><td>" << p.value("position", 0) << "</td><td>" << p.value("pixels", 0) << "</td><td>"
        << Percent(p, "relative_rms") << "</td><td>" << Percent(p, "noise_relative_rms") << "</td><td>"
        << Percent(p, "excess_relative_rms") << "</td></tr>\n";
    }
    h << "</table>\n";
  }
  if (report.contains("photometry")) {
    const json& ph = report["photometry"];
    h << "<h2>Far field</h2>\n<p>" << Html(ph.value("symmetry", "")) << " symmetry (from the data); "
      << Number(ph.value("table_flux_lm", 0.0)) << " lm in the table against " << Number(ph.value("wlf_flux_lm", 0.0))
      << " lm in the .wlf; peak " << Number(ph.value("max_candela", 0.0)) << " cd";
    if (ph.value("scale_relative_uncertainty", 0.0) > 0) {
      h << " (&plusmn; " << Number(ph.value("table_flux_scale_uncertainty_lm", 0.0), 3) << " lm, &plusmn; "
        << Number(ph.value("max_candela_scale_uncertainty_cd", 0.0), 3) << " cd from the absolute scale)";
    }
    h << ". Files beside this report:";
    for (const json& f : ph["files"]) h << " <code>" << Html(f.get<std::string>()) << "</code>";
    h << " (docs/photometry.md).</p>\n";
    if (ph.contains("tm25") && ph["tm25"].is_object()) {
      const json& t = ph["tm25"];
      h << "<p>TM-25-13 ray file <code>" << Html(t.value("file", "")) << "</code>: " << t.value("rays", 0)
        << " rays of equal flux drawn from the light field, " << Number(t.value("ray_flux_lm", 0.0))
        << " lm in all, " << t.value("bytes", 0) << " bytes.</p>\n";
    }
    if (ph.contains("polar_cd")) {
      h << "<div class=\"fig\" id=\"polar\"><h3>Far-field intensity, polar curves</h3>\n" << PolarCurvesSvg(ph["polar_cd"])
        << "\n<p>Luminous intensity in the C0-C180 (solid) and C90-C270 (dashed) planes of the exported table, as "
        << "an IES reader interpolates it; gamma 0 is the nadir (down). A symmetric luminaire's two halves "
        << "mirror each other.</p></div>\n";
    }
    if (ph.contains("near_far") && !ph["near_far"].empty()) {
      h << "<p>Illuminance on planes in front of the luminaire (along its normal, 16 x 16 receivers over (size + 2 "
        << "distance)<sup>2</sup>): from the light field, and the far-field table with the inverse-square law "
        << "(a point source at the centre), which fails near the luminaire (docs/photometry.md measures both "
        << "against the tracer).</p>\n<table><tr><th>distance</th><th>mean illuminance, near field</th>"
        << "<th>far field against near field (relative RMS)</th></tr>\n";
      for (const json& row : ph["near_far"]) {
        h << "<tr><td>" << Number(row.value("multiple", 0.0), 3) << "x size (" << Number(row.value("distance_m", 0.0), 3)
          << " m)</td><td>" << Number(row.value("near_mean_lx", 0.0)) << " lx</td><td>"
          << Percent(row, "far_relative_rms_difference") << "</td></tr>\n";
      }
      h << "</table>\n";
    }
  }
  h << ViewerSection(path.parent_path(), report);
  h << "<h2>Figures</h2>\n<div class=\"figs\">\n";
  for (const Figure& f : figures) {
    h << "<div class=\"fig\" id=\"" << Html(f.id) << "\"><h3>" << Html(f.title) << "</h3>\n";
    if (!f.svg.empty()) {
      h << f.svg;
    } else {
      h << "<img alt=\"" << Html(f.title) << "\" style=\"max-width:100%\" src=\"data:image/png;base64," << Base64(f.png)
        << "\">";
    }
    h << "\n<p>" << Html(f.caption) << "</p></div>\n";
  }
  h << "</div>\n<h2>Every number</h2>\n<p>All of the above and more is in <code>report.json</code> "
    << "(schema: docs/report-schema.json).</p>\n</body></html>\n";
  WriteFileAtomic(path, h.str());
}

}  // namespace nfp::pipeline
