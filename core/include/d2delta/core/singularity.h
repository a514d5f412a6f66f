#ifndef D2DELTA_CORE_SINGULARITY_H_
#define D2DELTA_CORE_SINGULARITY_H_

/// @file
/// Singularity measures as distances (angles from collinearity) and their
/// classification against configurable margins.
///  - Type 1 (serial): an arm and its distal link are collinear (elbow
///    stretched or folded); det J_q = 0; the workspace boundary.
///  - Type 2 (parallel): the two distal links are collinear; det J_o = 0; the
///    tool is uncontrollable there.

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "d2delta/core/geometry.h"
#include "d2delta/core/kinematics.h"

namespace d2delta::core {

/// Minimum distances from each singularity type that motion must keep.
/// Defaults keep the whole paper workspace usable: with the default geometry
/// the least Type-1 distance inside the joint limits is 0.1026 rad (5.88 deg,
/// at point D) and the least Type-2 distance 0.2054 rad (11.77 deg, also at D).
struct SingularityMargins {
  double type1_rad = 0.05;  ///< About 2.9 deg.
  double type2_rad = 0.10;  ///< About 5.7 deg.

  /// Each margin finite and in [0, pi/2). @return INVALID_ARGUMENT otherwise.
  absl::Status Validate() const;
};

/// What a configuration is near.
enum class SingularityClass {
  kRegular,    ///< Outside both margins.
  kNearType1,  ///< Within the Type-1 margin only.
  kNearType2,  ///< Within the Type-2 margin only.
  kNearBoth,   ///< Within both margins.
};
const char* ToString(SingularityClass c);

/// Singularity measures of one configuration.
struct SingularityMeasures {
  /// Angle between arm and distal link from collinearity, in [0, pi/2].
  double type1_left_rad = 0.0;
  double type1_right_rad = 0.0;
  /// Angle between the two distal links from collinearity, in [0, pi/2].
  double type2_rad = 0.0;
  /// Condition number of the tool Jacobian (>= 1; +inf on a singularity).
  double condition_number = 0.0;
  SingularityClass classification = SingularityClass::kRegular;

  double type1_rad() const {
    return type1_left_rad < type1_right_rad ? type1_left_rad : type1_right_rad;
  }
};

/// Measures `pose` and classifies it with `margins` (near = strictly inside a
/// margin; a distance equal to the margin is usable). @pre margins valid.
SingularityMeasures MeasureSingularity(const RobotGeometry& geometry,
                                       const Configuration& pose,
                                       const SingularityMargins& margins);

/// FK in the geometry's assembly mode, then MeasureSingularity.
/// @return as ForwardKinematics; INVALID_ARGUMENT for invalid margins.
absl::StatusOr<SingularityMeasures> MeasureSingularity(
    const RobotGeometry& geometry, JointAngles joints,
    const SingularityMargins& margins);

/// Angle of two vectors from collinearity (parallel or antiparallel), in
/// [0, pi/2]. Zero if either vector is zero.
double AngleFromCollinear(Point2Mm u, Point2Mm v);

}  // namespace d2delta::core

#endif  // D2DELTA_CORE_SINGULARITY_H_
