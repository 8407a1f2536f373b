// The real stage functions. The runner calls calibrate and resample through
// StageFunctions so that a test can put stand-ins in their place
// (pipeline_test's calibration from truth/ and cached resamplings); it does
// not spare the link: the library needs calibration and resample anyway (grid
// support, known calibrations, the held-out check's photometry).
#include "nfp/calibration/calibrate.h"
#include "nfp/pipeline/pipeline.h"
#include "nfp/resample/resample.h"

namespace nfp::pipeline {

StageFunctions LibraryStages() { return {calibration::CalibrateCapture, resample::Resample}; }

}  // namespace nfp::pipeline
