#ifndef D2DELTA_CALIBRATION_CONFIG_H_
#define D2DELTA_CALIBRATION_CONFIG_H_

/// @file
/// The d2calib configuration file (YAML, or JSON which is read the same way).
/// Every key is optional; absent keys keep the defaults of
/// CalibrationOptions and SuggestOptions. docs/calibration.md shows a full
/// example. Top-level keys:
///
///   nominal:   geometry (GeometrySpec field names: l1_mm..l6_mm,
///              theta1_offset_rad, theta4_offset_rad, limits: {...},
///              assembly_mode: down|up, working_mode: {left, right})
///   frame:     {x_mm, y_mm, rotation_rad}   nominal device frame
///   free:      [names]   replaces the default free set; "frame" stands for
///              the three frame parameters
///   priors:    {name: {sigma: s, value: v}}   value defaults to nominal
///   sigma_mm, outlier_threshold, holdout_folds, holdout_seed,
///   max_iterations, solver_tolerance, rank_tolerance, weak_condition_number
///   loss:      {type: none|huber|cauchy, scale: s}
///   suggest:   {grid_steps, limit_margin_rad, min_spacing_rad,
///               type1_margin_rad, type2_margin_rad}

#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "d2delta/calibration/options.h"
#include "d2delta/calibration/suggest.h"

namespace d2delta::calibration {

struct CalibrationConfig {
  CalibrationOptions options;
  SuggestOptions suggest;
};

/// Parses a configuration; `source` names it in messages.
/// @return INVALID_ARGUMENT "source:line: ..." for a syntax error, an unknown
///   key, a bad value, or options that fail Validate().
absl::StatusOr<CalibrationConfig> ParseConfig(absl::string_view text,
                                              absl::string_view source);

/// Reads and parses a file. @return NOT_FOUND if it cannot be opened.
absl::StatusOr<CalibrationConfig> ReadConfigFile(const std::string& path);

}  // namespace d2delta::calibration

#endif  // D2DELTA_CALIBRATION_CONFIG_H_
