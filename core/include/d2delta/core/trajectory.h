#ifndef D2DELTA_CORE_TRAJECTORY_H_
#define D2DELTA_CORE_TRAJECTORY_H_

/// @file
/// Planned motions: a geometric path (a straight line in joint space, or a
/// ToolPath of the tool point) timed by jerk-limited profiles of its path
/// parameter s, validated before it may run.
///
/// Time parameterisation. A path is split into sections at sharp corners
/// (where the motion must stop); each section gets one rest-to-rest
/// jerk-limited profile s(t). Its limits come from the tool limits and from
/// the joint limits through the Jacobian: with q' = dq/ds and q'' = d2q/ds2,
///   q_dot = q' s_dot,   q_ddot = q' s_ddot + q'' s_dot^2,
/// so the section's speed v obeys |q'_i| v <= qd_max_i and the curvature
/// bound v^2 |kappa| <= a_tool * sqrt(3)/2, and its path acceleration a obeys
/// |q'_i| a + |q''_i| v^2 <= qdd_max_i and a^2 + (v^2 kappa)^2 <= a_tool^2,
/// everywhere on the section (the joint limits bind near the workspace edge,
/// where |q'| grows). The timed trajectory is then verified at the control
/// period against the true limits; if a sample exceeds one, the section is
/// slowed and verified again.
///
/// Validation before any motion: the whole path certified inside the
/// joint-limited workspace with the singularity margins and without a mode
/// change (CheckPath: guaranteed, not sampled), start at the current
/// position. Joint-space lines are checked in joint space: limits are a box
/// (end points inside => line inside); assembly mode and the Type-2 margin
/// are checked by FK on a 1e-3 rad grid (documented in docs/motion.md).

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "d2delta/core/differential.h"
#include "d2delta/core/geometry.h"
#include "d2delta/core/jerk_profile.h"
#include "d2delta/core/singularity.h"
#include "d2delta/core/tool_path.h"
#include "d2delta/core/types.h"

namespace d2delta::core {

namespace internal {
class SpeedProfile;
/// One piece of a path section (a line or an arc): its length and speed cap.
struct SpeedPiece {
  double length = 0.0;
  double max_speed = 0.0;
};
}  // namespace internal

/// Kinematic limits of motions. Tool limits act on the path (speed,
/// tangential-and-normal acceleration, path jerk); joint limits on each joint.
struct MotionLimits {
  double tool_speed_mm_per_s = 250.0;
  double tool_acceleration_mm_per_s2 = 2500.0;
  double tool_jerk_mm_per_s3 = 50000.0;
  double joint_velocity_rad_per_s = 4.0;
  double joint_acceleration_rad_per_s2 = 60.0;
  double joint_jerk_rad_per_s3 = 1500.0;

  /// Each finite and > 0. @return INVALID_ARGUMENT naming the field.
  absl::Status Validate() const;
  /// Checks that every field of `request` is within this (the configured
  /// ceiling). @return OUT_OF_RANGE naming the field, value and limit.
  absl::Status Contains(const MotionLimits& request) const;
};

struct PlanOptions {
  SingularityMargins margins;
  /// Control period: the trajectory is verified at this spacing.
  double period_s = 0.001;
  /// Interval of the samples returned in PlanReport (dry runs); 0: none.
  double report_interval_s = 0.0;
  /// Upper bound on PlanReport::samples.
  int max_report_samples = 20000;
  /// Farthest the current position may be from the path's start.
  double start_tolerance_mm = 1e-3;

  absl::Status Validate() const;
};

/// The planned motion at one time.
struct TrajectorySample {
  double t_s = 0.0;
  double s = 0.0;  ///< Path parameter (mm of tool path; rad for joint lines).
  double s_dot = 0.0;
  double s_ddot = 0.0;
  JointAngles joints;
  JointRates joint_velocity;
  JointAccelerations joint_acceleration;  ///< Only when asked for.
  ToolPoint tool;
  ToolVelocity tool_velocity;
  ToolAcceleration tool_acceleration;
};

/// The state of the path parameter (section, s, s_dot, s_ddot, and the
/// jerk s_dddot of the time-optimal profile, which the speed override needs).
struct PathState {
  int section = 0;
  double s = 0.0, s_dot = 0.0, s_ddot = 0.0;
  double s_dddot = 0.0;
};

/// What a dry run tells before moving.
struct PlanReport {
  double duration_s = 0.0;
  double length = 0.0;  ///< mm for tool paths, rad (max-norm) for joint lines.
  double peak_joint_velocity_rad_per_s[2] = {0.0, 0.0};
  double peak_joint_acceleration_rad_per_s2[2] = {0.0, 0.0};
  double peak_tool_speed_mm_per_s = 0.0;
  double peak_tool_acceleration_mm_per_s2 = 0.0;
  double min_type1_margin_rad = 0.0;  ///< Smallest distance seen (samples).
  double min_type2_margin_rad = 0.0;
  int sections = 0;
  /// Which limit set each section's cruise speed ("tool speed", "joint
  /// velocity theta1", "curvature").
  std::vector<std::string> binding_limits;
  std::vector<TrajectorySample> samples;
};

class Trajectory {
 public:
  enum class Kind { kJointLine, kToolPath };

  /// A synchronised joint move along the straight line from `from` to `to`
  /// (both joints start and stop together; the one with the longer travel
  /// moves time-optimally). @return INVALID_ARGUMENT for non-finite input
  /// or invalid limits; OUT_OF_RANGE for a target beyond a joint limit, a
  /// line that leaves the assembly mode or enters the Type-2 margin.
  static absl::StatusOr<std::shared_ptr<const Trajectory>> PlanJointMove(
      std::shared_ptr<const RobotGeometry> geometry, JointAngles from,
      JointAngles to, const MotionLimits& limits, const PlanOptions& options,
      PlanReport* report = nullptr);

  /// A tool path from the current joints `from`. @return INVALID_ARGUMENT as
  /// above; FAILED_PRECONDITION when `from` is not at the path's start
  /// (message gives the distance); OUT_OF_RANGE when the path leaves the
  /// workspace or a margin (message: where along the path and why).
  static absl::StatusOr<std::shared_ptr<const Trajectory>> PlanToolPath(
      std::shared_ptr<const RobotGeometry> geometry, JointAngles from,
      ToolPath path, const MotionLimits& limits, const PlanOptions& options,
      PlanReport* report = nullptr);

  Kind kind() const { return kind_; }
  double duration_s() const { return duration_s_; }
  const RobotGeometry& geometry() const { return *geometry_; }
  JointAngles start_joints() const { return start_joints_; }
  JointAngles end_joints() const { return end_joints_; }
  int section_count() const { return static_cast<int>(sections_.size()); }
  /// The tool path (kToolPath), else null.
  const ToolPath* tool_path() const { return path_ ? &*path_ : nullptr; }
  /// Total length of the path parameter (mm, or rad for joint lines).
  double length() const { return length_; }
  /// The section's limits on s (for stops).
  const AxisLimits& section_limits(int section) const {
    return sections_[static_cast<size_t>(section)].limits;
  }
  /// Where section `section` ends (s).
  double section_end(int section) const {
    return sections_[static_cast<size_t>(section)].s_end;
  }

  /// The path parameter at time t (clamped to [0, duration]). No
  /// allocation.
  PathState StateAt(double t_s) const;
  /// The motion at a path state: joints by checked IK, joint velocity from
  /// the constraint Jacobians; joint acceleration only when
  /// `with_acceleration` (may allocate: off the control loop). No allocation
  /// otherwise. @return false if IK fails there (never on a validated path
  /// with its own states; possible for a state beyond it).
  bool Evaluate(const PathState& state, bool with_acceleration,
                TrajectorySample* out) const;
  /// StateAt then Evaluate.
  bool SampleAt(double t_s, bool with_acceleration,
                TrajectorySample* out) const;

 private:
  struct Section {
    double s_begin = 0.0, s_end = 0.0;
    double t_begin_s = 0.0;
    std::vector<internal::SpeedPiece> pieces;  // lines/arcs between breakpoints
    double accel = 0.0, jerk = 0.0;
    AxisLimits limits;  // fastest cap, accel, jerk: what a stop brakes with
    std::shared_ptr<const internal::SpeedProfile> profile;  // null: length 0
    std::string binding;
  };
  Trajectory() = default;
  absl::Status TimeSections(const MotionLimits& limits,
                            const PlanOptions& options);
  absl::Status Verify(const MotionLimits& limits, const PlanOptions& options,
                      PlanReport* report, std::vector<int>* over) const;

  Kind kind_ = Kind::kJointLine;
  std::shared_ptr<const RobotGeometry> geometry_;
  JointAngles start_joints_, end_joints_;
  std::optional<ToolPath> path_;
  std::vector<Section> sections_;
  double length_ = 0.0;
  double duration_s_ = 0.0;
};

}  // namespace d2delta::core

#endif  // D2DELTA_CORE_TRAJECTORY_H_
