// The report's pictures and page: plots drawn by gnuplot (a subprocess,
// `set terminal svg`) and one self-contained HTML page that embeds them as
// inline SVG, so it opens offline with nothing else beside it.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace nfp::pipeline {

// Runs gnuplot on `script` (which must not set the terminal or output) with
// `set terminal svg` and returns the SVG. `workdir` holds the data files the
// script names and the temporary script. Throws nfp::Error if gnuplot is not
// installed (naming the package, gnuplot-nox) or fails (with its stderr).
std::string RunGnuplot(const std::string& script, const std::filesystem::path& workdir, int width_px = 480,
                       int height_px = 360);

// A heat map of `values` (row-major, width x height, x = first axis) with a
// colour bar. `diverging`: a blue-white-red palette centred on 0.
struct HeatMap {
  std::string title, xlabel, ylabel, cblabel;
  int width = 0, height = 0;
  std::vector<double> values;
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;  // axis ranges (cell edges)
  bool diverging = false;
};
std::string HeatMapSvg(const HeatMap& map, const std::filesystem::path& workdir, const std::string& name);

// Lines (or points) y against x, one series per entry.
struct Series {
  std::string title;
  std::vector<double> x, y;
};
struct LinePlot {
  std::string title, xlabel, ylabel;
  bool log_x = false, log_y = false;
  bool boxes = false;  // bars instead of lines (per-position residuals)
  std::vector<Series> series;
};
std::string LinePlotSvg(const LinePlot& plot, const std::filesystem::path& workdir, const std::string& name);

// A plot (SVG, inlined in the page) or a picture (PNG bytes, embedded as a
// data: URI); exactly one of svg and png is set.
struct Figure {
  std::string id;       // also the file name figures/ID.svg or figures/ID.png
  std::string title;
  std::string caption;  // what to look at, in words
  std::string svg;
  std::string png;
  std::string file_name() const { return id + (svg.empty() ? ".png" : ".svg"); }
};

// The far-field polar diagram of a luminaire, as photometric reports draw
// it: gamma 0 (the nadir) down, 180 up; the C0-C180 plane (C0 to the right,
// solid) and the C90-C270 plane (C90 to the right, dashed), candela on
// circles at quarters of the peak. `polar_cd` holds "gamma_deg" and
// "c0", "c90", "c180", "c270" (cd at each gamma), as the pipeline's
// report.json photometry.polar_cd does. Plain SVG, no gnuplot.
std::string PolarCurvesSvg(const nlohmann::json& polar_cd);

// The page: a summary table from `report` (report.json's content), the error
// budget per patch, then every figure with its caption. Atomic write.
void WriteReportHtml(const std::filesystem::path& path, const nlohmann::json& report,
                     const std::vector<Figure>& figures);

}  // namespace nfp::pipeline
