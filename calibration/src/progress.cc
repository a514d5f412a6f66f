#include "d2delta/calibration/progress.h"

namespace d2delta::calibration {

const char* ToString(CalibrationStage stage) {
  switch (stage) {
    case CalibrationStage::kFit:
      return "fit";
    case CalibrationStage::kUncertainty:
      return "uncertainty";
    case CalibrationStage::kHoldout:
      return "holdout";
  }
  return "unknown";
}

}  // namespace d2delta::calibration
