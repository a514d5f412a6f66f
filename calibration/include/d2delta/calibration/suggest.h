#ifndef D2DELTA_CALIBRATION_SUGGEST_H_
#define D2DELTA_CALIBRATION_SUGGEST_H_

/// @file
/// Where to measure: a greedy D-optimal choice of poses that makes the free
/// parameters best identifiable. Candidates form a grid in joint space inside
/// the joint limits; only poses that assemble in the configured assembly and
/// working modes, keep the singularity margins and keep the hold margin of
/// d2delta/core/edges.h inside every edge are kept. Each step adds
/// the candidate that most increases log det of the information matrix
/// M = sum J_i^T J_i / sigma^2 (+ the priors' 1 / prior_sigma^2), where J_i
/// is the 2 x p Jacobian of the predicted measurement at pose i with respect
/// to the free parameters. A candidate is used at most once.

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "d2delta/calibration/parameters.h"
#include "d2delta/core/geometry.h"
#include "d2delta/core/singularity.h"
#include "d2delta/core/types.h"

namespace d2delta::calibration {

struct SuggestOptions {
  /// Grid points per joint axis (>= 2), evenly spaced over each joint's
  /// range shrunk by limit_margin_rad at both ends.
  int grid_steps = 41;
  /// Distance kept from the joint limits (>= 0, less than half a range).
  double limit_margin_rad = 0.02;
  /// Distance kept from singularities (core's defaults).
  core::SingularityMargins margins;
  /// D-optimal designs pile up near-replicates at the workspace's extremes;
  /// a candidate closer than this (max of |d theta1|, |d theta4|) to a pose
  /// already chosen is skipped while others remain (>= 0; 0 turns it off).
  double min_spacing_rad = 0.1;
  /// Measurement sigma for the information matrix (> 0; it scales log det
  /// by a constant and does not change the choice without priors).
  double sigma_mm = 0.05;

  /// @return INVALID_ARGUMENT naming field, value and rule.
  absl::Status Validate() const;
};

struct SuggestedPose {
  core::JointAngles joints;   ///< Joint coordinates (limits apply to them).
  core::ToolPoint predicted;  ///< Tool point with the estimate (robot frame).
  double log_det_gain = 0.0;  ///< Increase of log det M when added.
};

struct PoseSuggestion {
  std::vector<SuggestedPose> poses;   ///< In the order they were picked.
  std::vector<Parameter> parameters;  ///< The free parameters (columns).
  int candidates = 0;                 ///< Valid grid poses considered.
  /// Picks made after no candidate at min_spacing_rad was left (then the
  /// spacing was dropped).
  int unspaced_picks = 0;
  /// log det M of the chosen poses (with priors; -inf while singular).
  double log_det = 0.0;
  /// Condition number of the column-scaled Jacobian of the chosen poses.
  double condition_number = 0.0;
};

/// Proposes `count` poses for the estimate (`geometry`, `frame`) and the
/// free parameters of `settings`.
/// @return INVALID_ARGUMENT for count < 1, invalid options, settings or
///   geometry; FAILED_PRECONDITION when fewer than `count` valid candidates
///   exist (the message says how many).
absl::StatusOr<PoseSuggestion> SuggestPoses(const core::GeometrySpec& geometry,
                                            const DeviceFrame& frame,
                                            const ParameterSettings& settings,
                                            int count,
                                            const SuggestOptions& options);

/// The valid candidate poses of SuggestPoses (grid, modes, margins), in
/// grid order.
absl::StatusOr<std::vector<core::JointAngles>> CandidatePoses(
    const core::GeometrySpec& geometry, const SuggestOptions& options);

/// CSV for measuring: header theta1_rad,theta4_rad,x_mm,y_mm and one row
/// per pose with the position columns empty (ParseSamplesCsv reads it with
/// allow_unmeasured; fill in x_mm and y_mm as measured).
std::string SuggestionToCsv(const PoseSuggestion& suggestion);

}  // namespace d2delta::calibration

#endif  // D2DELTA_CALIBRATION_SUGGEST_H_
