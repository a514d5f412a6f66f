#include "d2delta/core/jerk_profile.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "tests/core/test_util.h"

namespace d2delta::core {
namespace {

using ::testing::HasSubstr;
using testing::SeededRandom;

#if defined(__SANITIZE_ADDRESS__)
constexpr int kBruteForceCases = 0;  // minutes unoptimised; run in build/
#else
constexpr int kBruteForceCases = 8;  // about 3 s each
#endif

TEST(JerkProfileTest, LongMoveHasTheClosedFormDuration) {
  // All three limits bind: T = D/V + V/A + A/J.
  const AxisLimits lim{2.0, 10.0, 100.0};
  const JerkProfile p = JerkProfile::RestToRest(0.5, 5.5, lim).value();
  EXPECT_NEAR(p.duration_s(), 5.0 / 2.0 + 2.0 / 10.0 + 10.0 / 100.0, 1e-12);
  EXPECT_NEAR(p.At(p.duration_s() / 2).velocity, 2.0, 1e-12);
}

TEST(JerkProfileTest, ShortMoveIsPureJerkBangBang) {
  // Neither velocity nor acceleration binds: T = 4 (D / 2J)^(1/3).
  const AxisLimits lim{10.0, 100.0, 50.0};
  const double d = 0.01;
  const JerkProfile p = JerkProfile::RestToRest(0.0, -d, lim).value();
  EXPECT_NEAR(p.duration_s(), 4.0 * std::cbrt(d / (2 * 50.0)), 1e-12);
  EXPECT_NEAR(p.At(p.duration_s()).position, -d, 1e-15);
}

TEST(JerkProfileTest, ZeroDistanceTakesNoTime) {
  const JerkProfile p =
      JerkProfile::RestToRest(1.0, 1.0, {1.0, 1.0, 1.0}).value();
  EXPECT_EQ(p.duration_s(), 0.0);
  EXPECT_EQ(p.At(0.0).position, 1.0);
}

// Sampled finely: limits hold, rest at both ends, continuity, monotone.
TEST(JerkProfileTest, RandomProfilesRespectLimitsAndBoundaryConditions) {
  SeededRandom rng(21);
  D2_TRACE_SEED(rng);
  for (int c = 0; c < 2000; ++c) {
    const AxisLimits lim{rng.Uniform(0.1, 5), rng.Uniform(0.5, 50),
                         rng.Uniform(5, 500)};
    const double a = rng.Uniform(-3, 3), b = rng.Uniform(-3, 3);
    const JerkProfile p = JerkProfile::RestToRest(a, b, lim).value();
    const double T = p.duration_s();
    const AxisSample s0 = p.At(0.0), s1 = p.At(T);
    ASSERT_EQ(s0.position, a);
    ASSERT_EQ(s1.position, b);
    ASSERT_NEAR(s0.velocity, 0.0, 1e-12);
    ASSERT_NEAR(s1.velocity, 0.0, 1e-9 * lim.max_velocity);
    ASSERT_NEAR(s1.acceleration, 0.0, 1e-9 * lim.max_acceleration);
    double prev = a;
    const int n = 400;
    for (int k = 1; k <= n; ++k) {
      const AxisSample s = p.At(T * k / n);
      ASSERT_LE(std::fabs(s.velocity), lim.max_velocity * (1 + 1e-9));
      ASSERT_LE(std::fabs(s.acceleration), lim.max_acceleration * (1 + 1e-9));
      ASSERT_LE(std::fabs(s.jerk), lim.max_jerk * (1 + 1e-9));
      ASSERT_GE((s.position - prev) * (b >= a ? 1 : -1), -1e-12);
      // Continuity: a step of T/n moves at most v_max T/n.
      ASSERT_LE(std::fabs(s.position - prev),
                lim.max_velocity * T / n * (1 + 1e-9) + 1e-12);
      prev = s.position;
    }
  }
}

// Independent truth: the least number of steps dt in which a jerk in
// {-J, 0, +J} per step, starting and ending at rest, covers at least D
// (dynamic programming over the exactly representable (a, v) lattice,
// maximising the distance). The continuous optimum lies within a few dt of
// it; dt is chosen so that is well under 1%.
double BruteForceMinimumDuration(double d, const AxisLimits& lim, double dt) {
  const double j = lim.max_jerk;
  const int m_max =
      static_cast<int>(std::floor(lim.max_acceleration / (j * dt)));
  const double u = j * dt * dt / 2;  // velocity lattice unit
  const int v_max = static_cast<int>(std::floor(lim.max_velocity / u));
  const int na = 2 * m_max + 1;
  const double neg = -std::numeric_limits<double>::infinity();
  std::vector<double> best(static_cast<size_t>(na) * (v_max + 1), neg), next;
  auto at = [&](std::vector<double>& b, int m, int v) -> double& {
    return b[static_cast<size_t>(m + m_max) * (v_max + 1) + v];
  };
  at(best, 0, 0) = 0.0;
  for (int step = 1; step < 200000; ++step) {
    next.assign(best.size(), neg);
    for (int m = -m_max; m <= m_max; ++m) {
      for (int v = 0; v <= v_max; ++v) {
        const double p = at(best, m, v);
        if (p == neg) continue;
        for (int s = -1; s <= 1; ++s) {
          const int m2 = m + s, v2 = v + 2 * m + s;
          if (m2 < -m_max || m2 > m_max || v2 < 0 || v2 > v_max) continue;
          const double p2 = p + v * u * dt + m * j * dt * dt * dt / 2 +
                            s * j * dt * dt * dt / 6;
          double& slot = at(next, m2, v2);
          slot = std::max(slot, p2);
        }
      }
    }
    best.swap(next);
    if (at(best, 0, 0) >= d) return step * dt;
  }
  return std::numeric_limits<double>::infinity();
}

TEST(JerkProfileTest, DurationIsWithinOnePercentOfABruteForceMinimum) {
  if (kBruteForceCases == 0) GTEST_SKIP() << "brute force skipped under ASan";
  SeededRandom rng(22);
  D2_TRACE_SEED(rng);
  for (int c = 0; c < kBruteForceCases; ++c) {
    // Ranges that exercise every regime (velocity, acceleration or only
    // jerk binding) while keeping the lattice small.
    const AxisLimits lim{rng.Uniform(0.5, 2.0), rng.Uniform(2.0, 10.0),
                         rng.Uniform(20.0, 100.0)};
    const double d = rng.Uniform(0.01, 3.0);
    const JerkProfile p = JerkProfile::RestToRest(0.0, d, lim).value();
    // A step that divides A/J exactly, so the lattice reaches +-A.
    const double tj = lim.max_acceleration / lim.max_jerk;
    const double dt = tj / std::ceil(tj / (p.duration_s() / 400));
    const double brute = BruteForceMinimumDuration(d, lim, dt);
    SCOPED_TRACE(::testing::Message() << "case " << c << ": d = " << d
                                      << ", v = " << lim.max_velocity
                                      << ", a = " << lim.max_acceleration
                                      << ", j = " << lim.max_jerk);
    // Time-optimal: never more than 1% slower than the lattice's best
    // (which is feasible); and not faster than it by more than rounding each
    // of the seven switching instants and the end onto the grid explains.
    EXPECT_LE(p.duration_s(), brute * 1.01);
    EXPECT_GE(p.duration_s(), brute - 8 * dt);
  }
}

TEST(JerkProfileTest, StretchingScalesTheDerivatives) {
  const AxisLimits lim{1.0, 4.0, 40.0};
  const JerkProfile p = JerkProfile::RestToRest(0.0, 2.0, lim).value();
  const JerkProfile s = p.StretchedTo(2.0 * p.duration_s()).value();
  EXPECT_NEAR(s.duration_s(), 2.0 * p.duration_s(), 1e-12);
  const double t = 0.3 * p.duration_s();
  EXPECT_NEAR(s.At(2 * t).position, p.At(t).position, 1e-12);
  EXPECT_NEAR(s.At(2 * t).velocity, p.At(t).velocity / 2, 1e-12);
  EXPECT_NEAR(s.At(2 * t).acceleration, p.At(t).acceleration / 4, 1e-12);
  EXPECT_NEAR(s.At(2 * t).jerk, p.At(t).jerk / 8, 1e-12);
  const absl::Status shorter = p.StretchedTo(0.5 * p.duration_s()).status();
  EXPECT_EQ(shorter.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(shorter.message()), HasSubstr("time-optimal"));
}

TEST(JerkProfileTest, JointMovesStartAndEndTogether) {
  const AxisLimits fast{3.0, 30.0, 300.0}, slow{1.0, 5.0, 50.0};
  const SynchronisedMove m =
      SynchroniseRestToRest(0.0, 0.2, fast, 1.0, -0.5, slow).value();
  const double t_slow =
      JerkProfile::RestToRest(1.0, -0.5, slow).value().duration_s();
  EXPECT_NEAR(m.duration_s(), t_slow, 1e-12);
  EXPECT_NEAR(m.theta4.duration_s(), m.theta1.duration_s(), 1e-12);
  EXPECT_EQ(m.theta1.At(m.duration_s()).position, 0.2);
  EXPECT_EQ(m.theta4.At(m.duration_s()).position, -0.5);
}

TEST(JerkProfileTest, InvalidInputIsRejectedWithTheField) {
  absl::Status s = JerkProfile::RestToRest(0, 1, {1.0, 0.0, 1.0}).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(s.message()), HasSubstr("max_acceleration"));
  s = JerkProfile::RestToRest(0, NAN, {1, 1, 1}).status();
  EXPECT_THAT(std::string(s.message()), HasSubstr("end"));
}

// Brake from cruise: -j ramp, plateau at -a, +j ramp. Closed forms:
// T = v/a + a/j, distance = v T / 2 (the deceleration is symmetric).
TEST(JerkProfileBrakeTest, FromCruiseHasTheClosedFormDurationAndDistance) {
  const AxisLimits l{100.0, 1000.0, 20000.0};
  const double v = 100.0;
  const JerkProfile b = JerkProfile::Brake(5.0, v, 0.0, l);
  const double t = v / l.max_acceleration + l.max_acceleration / l.max_jerk;
  EXPECT_NEAR(b.duration_s(), t, 1e-12);
  EXPECT_NEAR(b.end() - 5.0, v * t / 2.0, 1e-9);
  EXPECT_NEAR(b.At(t).velocity, 0.0, 1e-9);
}

// Slow: no plateau, T = 2 sqrt(v / j), distance = v sqrt(v / j).
TEST(JerkProfileBrakeTest, SlowStopIsTriangular) {
  const AxisLimits l{100.0, 1000.0, 20000.0};
  const double v = 10.0;  // < a^2 / j = 50
  const JerkProfile b = JerkProfile::Brake(0.0, v, 0.0, l);
  EXPECT_NEAR(b.duration_s(), 2.0 * std::sqrt(v / l.max_jerk), 1e-12);
  EXPECT_NEAR(b.end(), v * std::sqrt(v / l.max_jerk), 1e-12);
}

TEST(JerkProfileBrakeTest, NegativeVelocityIsMirrored) {
  const AxisLimits l{100.0, 1000.0, 20000.0};
  const JerkProfile f = JerkProfile::Brake(0.0, 40.0, 300.0, l);
  const JerkProfile r = JerkProfile::Brake(0.0, -40.0, -300.0, l);
  EXPECT_NEAR(r.duration_s(), f.duration_s(), 1e-15);
  EXPECT_NEAR(r.end(), -f.end(), 1e-12);
}

// From random states on random rest-to-rest profiles: the stop respects the
// limits, never reverses, slows down monotonically once the acceleration is
// brought to <= 0 (before that the speed may still grow by a0^2 / 2j), ends
// at rest, and never needs more distance or time than the profile's own
// remaining deceleration.
TEST(JerkProfileBrakeTest, FromAnyStateOfAProfileItStopsWithinLimitsAndSooner) {
  SeededRandom rng(4242);
  D2_TRACE_SEED(rng);
  for (int trial = 0; trial < 2000; ++trial) {
    const AxisLimits l{rng.Uniform(1, 300), rng.Uniform(10, 5000),
                       rng.Uniform(100, 1e5)};
    const double d = rng.Uniform(0.01, 500);
    const JerkProfile p = JerkProfile::RestToRest(0.0, d, l).value();
    const double t0 = rng.Uniform(0.0, p.duration_s());
    const AxisSample s = p.At(t0);
    const JerkProfile b =
        JerkProfile::Brake(s.position, s.velocity, s.acceleration, l);
    ASSERT_LE(b.end(), d + 1e-9 * (1 + d)) << "trial " << trial;
    ASSERT_LE(b.duration_s(), p.duration_s() - t0 + 1e-9) << "trial " << trial;
    double prev_v = s.velocity, prev_a = s.acceleration;
    const int n = 400;
    for (int k = 0; k <= n; ++k) {
      const AxisSample x = b.At(b.duration_s() * k / n);
      ASSERT_LE(std::fabs(x.acceleration), l.max_acceleration * (1 + 1e-9));
      ASSERT_LE(std::fabs(x.jerk), l.max_jerk * (1 + 1e-9));
      ASSERT_GE(x.velocity, -1e-9 * (1 + l.max_velocity));
      if (x.acceleration <= 0.0 && prev_a <= 0.0) {
        ASSERT_LE(x.velocity, prev_v + 1e-9 * (1 + l.max_velocity));
      }
      ASSERT_LE(x.velocity, s.velocity +
                                std::max(0.0, s.acceleration) * s.acceleration /
                                    (2 * l.max_jerk) +
                                1e-9 * (1 + l.max_velocity));
      prev_v = x.velocity;
      prev_a = x.acceleration;
    }
    const AxisSample end = b.At(b.duration_s());
    ASSERT_NEAR(end.velocity, 0.0, 1e-7 * (1 + l.max_velocity));
    ASSERT_NEAR(end.acceleration, 0.0, 1e-7 * (1 + l.max_acceleration));
  }
}

}  // namespace
}  // namespace d2delta::core
