// The real stage functions. The runner hands calibrate and resample to the
// stage units (calibrate_stage.h, resample_stage.h, reference_stage.h,
// held_out.h) through StageFunctions so that a test can put stand-ins in
// their place (pipeline_test's calibration from truth/ and cached
// resamplings). That spares no link: the library needs calibration and
// resample anyway (grid support, known calibrations, the held-out check's
// photometry), so pipeline_test links them too.
#include "nfp/calibration/calibrate.h"
#include "nfp/pipeline/pipeline.h"
#include "nfp/resample/resample.h"

namespace nfp::pipeline {

StageFunctions LibraryStages() { return {calibration::CalibrateCapture, resample::Resample}; }

}  // namespace nfp::pipeline
