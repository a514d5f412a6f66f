#include "speed_profile.h"

#include <algorithm>
#include <cmath>

namespace d2delta::core::internal {
namespace {

AxisSample Advance(const AxisSample& s, double jerk, double tau) {
  return {s.position + s.velocity * tau + s.acceleration * tau * tau / 2 +
              jerk * tau * tau * tau / 6,
          s.velocity + s.acceleration * tau + jerk * tau * tau / 2,
          s.acceleration + jerk * tau, jerk};
}

// The largest w >= v such that a change between v and w fits in `length`
// (the distance grows with w), capped by `cap`.
double Reachable(double v, double length, double cap, double a, double j) {
  if (SpeedChangeDistance(v, cap, a, j) <= length) return cap;
  double lo = v, hi = cap;
  for (int i = 0; i < 100 && hi - lo > 1e-15 * (1.0 + hi); ++i) {
    const double mid = 0.5 * (lo + hi);
    (SpeedChangeDistance(v, mid, a, j) <= length ? lo : hi) = mid;
  }
  return lo;
}

}  // namespace

double SpeedChangeTime(double v1, double v2, double a, double j) {
  const double dv = std::fabs(v2 - v1);
  return dv <= a * a / j ? 2.0 * std::sqrt(dv / j) : dv / a + a / j;
}

double SpeedChangeDistance(double v1, double v2, double a, double j) {
  // The S-curve is point-symmetric about its midpoint: mean speed (v1+v2)/2.
  return 0.5 * (v1 + v2) * SpeedChangeTime(v1, v2, a, j);
}

void SpeedProfile::Append(double duration_s, double jerk) {
  if (!(duration_s > 0.0)) return;
  const AxisSample start =
      knots_.empty() ? AxisSample{s0_, 0.0, 0.0, 0.0}
                     : Advance(knots_.back(), jerk_.back(), dt_.back());
  t0_.push_back(duration_s_);
  dt_.push_back(duration_s);
  jerk_.push_back(jerk);
  knots_.push_back({start.position, start.velocity, start.acceleration, jerk});
  duration_s_ += duration_s;
}

void SpeedProfile::Change(double from, double to) {
  const double dv = std::fabs(to - from);
  if (dv == 0.0) return;
  const double sign = to > from ? 1.0 : -1.0;
  if (dv <= a_ * a_ / j_) {
    const double t = std::sqrt(dv / j_);
    Append(t, sign * j_);
    Append(t, -sign * j_);
  } else {
    const double t = a_ / j_;
    Append(t, sign * j_);
    Append(dv / a_ - t, 0.0);
    Append(t, -sign * j_);
  }
}

SpeedProfile SpeedProfile::Plan(double s0, const std::vector<Piece>& pieces,
                                double max_acceleration, double max_jerk) {
  SpeedProfile p;
  p.s0_ = s0;
  p.a_ = max_acceleration;
  p.j_ = max_jerk;
  const size_t m = pieces.size();
  std::vector<double>& u = p.junctions_;
  u.assign(m + 1, 0.0);
  for (size_t i = 1; i < m; ++i) {
    u[i] = std::min(pieces[i - 1].max_speed, pieces[i].max_speed);
  }
  const double a = max_acceleration, j = max_jerk;
  // Backward: each piece must be long enough to slow to the next junction.
  for (size_t i = m; i-- > 0;) {
    u[i] = std::min(u[i], Reachable(u[i + 1], pieces[i].length, u[i], a, j));
  }
  // Forward: ... and to speed up from the previous one.
  for (size_t i = 0; i < m; ++i) {
    u[i + 1] =
        std::min(u[i + 1], Reachable(u[i], pieces[i].length, u[i + 1], a, j));
  }
  double s = s0;
  for (size_t i = 0; i < m; ++i) {
    const double len = pieces[i].length;
    const double lo = std::max(u[i], u[i + 1]);
    auto fits = [&](double vp) {
      return SpeedChangeDistance(u[i], vp, a, j) +
                 SpeedChangeDistance(vp, u[i + 1], a, j) <=
             len;
    };
    double vp = pieces[i].max_speed;
    if (!fits(vp)) {
      double l = lo, h = vp;
      for (int k = 0; k < 100 && h - l > 1e-15 * (1.0 + h); ++k) {
        const double mid = 0.5 * (l + h);
        (fits(mid) ? l : h) = mid;
      }
      vp = l;
    }
    const double d_in = SpeedChangeDistance(u[i], vp, a, j);
    const double d_out = SpeedChangeDistance(vp, u[i + 1], a, j);
    p.Change(u[i], vp);
    if (vp > 0.0) p.Append(std::max(0.0, len - d_in - d_out) / vp, 0.0);
    p.Change(vp, u[i + 1]);
    s += len;
  }
  p.s1_ = s;
  return p;
}

AxisSample SpeedProfile::At(double t_s) const {
  if (t_s >= duration_s_ || knots_.empty()) return {s1_, 0.0, 0.0, 0.0};
  if (t_s <= 0.0) return {s0_, 0.0, 0.0, 0.0};
  // The last segment that starts at or before t.
  const size_t i = static_cast<size_t>(
      std::upper_bound(t0_.begin(), t0_.end(), t_s) - t0_.begin() - 1);
  AxisSample s = Advance(knots_[i], jerk_[i], std::min(t_s - t0_[i], dt_[i]));
  s.position = std::clamp(s.position, s0_, s1_);
  s.velocity = std::max(s.velocity, 0.0);
  return s;
}

}  // namespace d2delta::core::internal
