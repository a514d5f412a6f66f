#ifndef D2DELTA_CORE_SRC_SPEED_PROFILE_H_
#define D2DELTA_CORE_SRC_SPEED_PROFILE_H_

// Internal: the timing of one path section. The section is a chain of pieces
// (lines, arcs), each with its own speed cap; one acceleration and one jerk
// limit hold for the whole section. The profile starts and ends at rest, and
// between junction speeds it changes speed by jerk-limited S-curves (zero
// acceleration at both ends of a change), cruising at the highest speed each
// piece allows. Junction speeds come from a backward and a forward pass (a
// piece must be long enough to slow down for the next one, or to speed up
// from the previous one). With one piece this is exactly the time-optimal
// rest-to-rest profile (JerkProfile::RestToRest).
//
// Sharing one acceleration and jerk limit across the section is what makes
// stops safe: the time-optimal brake from any state of the profile, under
// the same limits, stays at or below the profile's speed at every s, hence
// below every piece's cap (docs/motion.md).

#include <vector>

#include "d2delta/core/jerk_profile.h"
#include "d2delta/core/trajectory.h"

namespace d2delta::core::internal {

class SpeedProfile {
 public:
  using Piece = SpeedPiece;  // length > 0, max_speed > 0

  /// From rest at `s0` to rest at s0 + sum of the lengths.
  /// @pre pieces non-empty, every length and cap > 0, limits > 0.
  static SpeedProfile Plan(double s0, const std::vector<Piece>& pieces,
                           double max_acceleration, double max_jerk);

  double duration_s() const { return duration_s_; }
  double start() const { return s0_; }
  double end() const { return s1_; }
  /// Junction speeds (one more than pieces), for tests.
  const std::vector<double>& junction_speeds() const { return junctions_; }

  /// The state at time t (clamped; exactly the end at rest from the end on).
  /// No allocation.
  AxisSample At(double t_s) const;

 private:
  void Append(double duration_s, double jerk);
  void Change(double from, double to);  // one S-curve speed change

  double s0_ = 0.0, s1_ = 0.0;
  double a_ = 0.0, j_ = 0.0;
  std::vector<double> t0_;         // start time of each segment
  std::vector<double> dt_;         // duration of each segment
  std::vector<double> jerk_;       // constant jerk of each segment
  std::vector<AxisSample> knots_;  // state at each segment's start
  std::vector<double> junctions_;
  double duration_s_ = 0.0;
};

/// Time and distance of one S-curve speed change from v1 to v2 (both >= 0)
/// with zero acceleration at both ends.
double SpeedChangeTime(double v1, double v2, double a, double j);
double SpeedChangeDistance(double v1, double v2, double a, double j);

}  // namespace d2delta::core::internal

#endif  // D2DELTA_CORE_SRC_SPEED_PROFILE_H_
