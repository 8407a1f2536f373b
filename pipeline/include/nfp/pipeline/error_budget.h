// The error budget: how calibration, resampling, image noise and compression
// errors combine in the final light field.
//
// Every number is a relative RMS: an RMS over all samples and channels of the
// grid (cells outside the direction disk included, where both sides are 0)
// divided by the RMS of the reference (the true light field where truth/
// exists, the measured one otherwise), as the paper's Table 1 "% Err." is.
//
// With truth (a simulated capture), each part is measured:
//   resampling with the true calibration   -> the resampler and image noise alone
//   resampling with the estimated one      -> plus the calibration's error
//   resampling with the nominal rig        -> what calibration buys
//   compression, by equation 5 (EncodeStats, exact) and as measured (decode
//   and compare with the field that was encoded)
//   the total, measured (decoded against truth) and predicted: the parts in
//   quadrature, sqrt(estimated^2 + compression^2), which holds when the
//   compression error is uncorrelated with the measurement error.
// Without truth, the same budget is predicted from the resampler's per-cell
// variances (image noise and calibration draws) and equation 5, and checked
// by leave-one-position-out prediction of held-out images.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <string>
#include <limits>
#include <vector>

#include "nfp/core/grid.h"

namespace nfp::pipeline {

// sqrt(sum of squares).
double Quadrature(std::initializer_list<double> parts);

// The compression RMS that raises a total of measurement_rms by at most the
// fraction `total_increase` when added in quadrature:
// measurement_rms * sqrt((1 + total_increase)^2 - 1); for 5 % the factor is
// sqrt(0.1025) = 0.32, about a third (issue 6, item 4). Units of the input.
double AutoCompressionRms(double measurement_rms, double total_increase);

// The root mean of a variance field over all samples and channels: the RMS
// uncertainty it implies (units of L).
double RmsOfVariance(const LightField& variance);

// The true light field as the pipeline's grid and channels: channels of a
// truth file are R, G, B; a capture with one channel ("Y") sees luminance,
// Y = 0.2126 R + 0.7152 G + 0.0722 B. A finer truth grid is box-averaged
// down (exact: a sample is its cell's mean). Throws nfp::Error naming `what`
// if the truth is coarser than `grid` along some axis or has other channels.
LightField TruthOnGrid(const LightField& truth, const GridShape& grid, int channels, const std::string& what);

// The truth's noise on the pipeline's grid: `variance` is the per-cell,
// per-channel variance of the truth file's values
// (truth/lightfield_P_noise_variance.npy, acquisition/light_field.h). A
// pipeline cell is the mean of F truth cells whose noise is independent
// (each traced with its own scrambles), so its variance is the sum of theirs
// over F^2. For luminance, Var(Y) is taken as (sum_c w_c sigma_c)^2, exact
// when the channels' errors are proportional (grey or one-coloured emitters,
// the shipped scenes' tubes) and an upper bound otherwise (Cauchy-Schwarz).
// Same checks as TruthOnGrid.
LightField TruthNoiseOnGrid(const LightField& variance, const GridShape& grid, int channels, const std::string& what);

// Marginal RMS error maps of (a - b): over (u, v) an Nu x Nv image (RMS over
// kappa, lambda and channels), over (kappa, lambda) an Nk x Nl one; row-major,
// x = first axis.
struct ErrorMaps {
  int nu = 0, nv = 0, nk = 0, nl = 0;
  std::vector<double> uv;
  std::vector<double> kl;
};
ErrorMaps MarginalRmsMaps(const LightField& a, const LightField& b);

// The measured budget of one patch (see the header comment), relative RMS.
struct TruthBudget {
  double truth_rms = 0;                 // RMS of the true field (cd/m^2): the denominator
  double resample_true_calibration = 0;
  double resample_estimated_calibration = 0;
  double resample_nominal_calibration = 0;
  double calibration_part = 0;          // sqrt(max(0, estimated^2 - true^2))
  double compression_equation5 = 0;     // EncodeStats.predicted_rms / truth_rms
  double compression_measured = 0;      // RMS(decoded - encoded) / truth_rms
  double total_measured = 0;            // RMS(decoded - truth) / truth_rms
  double total_predicted = 0;           // Quadrature(estimated, compression_equation5)
  // The truth's own noise on this grid over truth_rms (TruthNoiseOnGrid): the
  // floor under every error above that is measured against truth (they are
  // raw, not floor-corrected: an error e against a noisy truth reads about
  // sqrt(e^2 + floor^2)). Negative: unknown (a capture without
  // truth/lightfield_P_noise_variance.npy), written as null.
  double truth_noise = -1;
  nlohmann::json ToJson() const;
};

// The predicted budget of one patch (no truth needed), relative RMS.
struct PredictedBudget {
  double data_rms = 0;                  // RMS of the measured field: the denominator
  double noise = 0;                     // RmsOfVariance(noise_variance) / data_rms
  double calibration = 0;               // RmsOfVariance(calibration_variance) / data_rms
  double measurement = 0;               // Quadrature(noise, calibration)
  // Angular sampling, from the held-out positions (NaN when none was held
  // out): their cell-level residual beyond image noise, less the residual left
  // with the position kept (detail within a cell that one pixel's direction
  // sees), scaled by the ratio of the grid's RMS angle to the nearest camera
  // to the held-out directions' (leaving a camera out doubles the spacing).
  double sampling = std::numeric_limits<double>::quiet_NaN();
  double compression_equation5 = 0;
  // The absolute scale's relative standard uncertainty (the luminance
  // reference's, or the stated responsivity's; 0 when unstated): it moves
  // every sample together, flux and intensity alike.
  double absolute_scale = 0;
  double total = 0;                     // Quadrature(measurement, sampling if known, compression_equation5, absolute_scale)
  nlohmann::json ToJson() const;
};

// One held-out position: its observed radiance image over the patch against
// the view rendered from a light field resampled and compressed without it.
struct HeldOutCheck {
  int position = 0;       // manifest index
  int64_t pixels = 0;     // pixels compared (where the patch is seen)
  double observed_rms = 0;   // RMS of the observed radiance over those pixels
  double relative_rms = 0;   // RMS(rendered - observed) / observed_rms
};

}  // namespace nfp::pipeline
