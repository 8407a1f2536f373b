// The camera's photometric calibration in the report (report.json's
// photometric_calibration block, docs/report-schema.json): what each step of
// resample::CameraResponse did with its uncertainty, the bracket's
// linearity check, and the absolute scale's uncertainty, which moves every
// value together and so goes straight into flux and intensity. Internal to
// the pipeline library; kept out of pipeline.cc so the report's
// construction can move without it.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "nfp/acquisition/camera.h"
#include "nfp/acquisition/capture_manifest.h"

namespace nfp::pipeline::internal {

// Reads the capture's calibration frames and a few positions' brackets
// (resample::CheckLinearity) under the calibrated lens `camera`.
nlohmann::json PhotometricCalibrationJson(const acquisition::CaptureManifest& capture,
                                          const acquisition::CameraIntrinsics& camera);
// The block's absolute_scale.relative_uncertainty.
double AbsoluteScaleUncertainty(const nlohmann::json& block);
// The far-field block's flux and peak intensity get their share of it:
// table_flux_scale_uncertainty_lm, max_candela_scale_uncertainty_cd.
void AddAbsoluteScaleToFarField(double scale_rel, nlohmann::json* photometry);

// report.html's section on the block (empty when the report has none).
std::string PhotometricCalibrationHtml(const nlohmann::json& report);

}  // namespace nfp::pipeline::internal
