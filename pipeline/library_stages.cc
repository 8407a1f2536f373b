// The real stage libraries, kept in their own file so that tests of the
// runner can link without them.
#include "nfp/calibration/calibrate.h"
#include "nfp/pipeline/pipeline.h"
#include "nfp/resample/resample.h"

namespace nfp::pipeline {

StageFunctions LibraryStages() { return {calibration::CalibrateCapture, resample::Resample}; }

}  // namespace nfp::pipeline
