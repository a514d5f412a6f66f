// The section timing (core/src/speed_profile.h): against the independently
// tested rest-to-rest profile, the pieces' caps, the limits, and the safety
// claim that a brake from any state stays under every cap.

#include "speed_profile.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "d2delta/core/jerk_profile.h"
#include "tests/core/test_util.h"

namespace d2delta::core::internal {
namespace {

using testing::SeededRandom;

// The cap of the piece containing s.
double CapAt(const std::vector<SpeedPiece>& pieces, double s0, double s) {
  double begin = s0;
  for (const SpeedPiece& p : pieces) {
    if (s <= begin + p.length) return p.max_speed;
    begin += p.length;
  }
  return pieces.back().max_speed;
}

TEST(SpeedProfileTest, OnePieceIsTheTimeOptimalRestToRestProfile) {
  SeededRandom rng(11);
  D2_TRACE_SEED(rng);
  for (int trial = 0; trial < 500; ++trial) {
    const AxisLimits l{rng.Uniform(1, 300), rng.Uniform(10, 5000),
                       rng.Uniform(100, 1e5)};
    const double d = rng.Uniform(0.001, 500);
    const SpeedProfile p = SpeedProfile::Plan(3.0, {{d, l.max_velocity}},
                                              l.max_acceleration, l.max_jerk);
    const JerkProfile r = JerkProfile::RestToRest(3.0, 3.0 + d, l).value();
    ASSERT_NEAR(p.duration_s(), r.duration_s(), 1e-9 * (1 + r.duration_s()))
        << "trial " << trial;
    for (int k = 0; k <= 20; ++k) {
      const double t = r.duration_s() * k / 20;
      ASSERT_NEAR(p.At(t).position, r.At(t).position, 1e-7 * (1 + d));
    }
  }
}

// The closed-form time and distance of an S-curve speed change against a
// plain Euler integration of its jerk phases (+j, 0, -j: durations from the
// textbook construction, not from the code under test).
TEST(SpeedProfileTest, DistanceOfASpeedChangeMatchesIntegration) {
  const double a = 500.0, j = 20000.0;
  for (const auto& [v1, v2] :
       {std::pair<double, double>{0, 100}, {100, 20}, {3, 4}, {50, 0}}) {
    const double dv = std::fabs(v2 - v1), sign = v2 > v1 ? 1.0 : -1.0;
    const bool trapezoid = dv > a * a / j;
    const double tj = trapezoid ? a / j : std::sqrt(dv / j);
    const double plateau = trapezoid ? dv / a - a / j : 0.0;
    double s = 0.0, v = v1, acc = 0.0;
    for (const auto& [duration, jerk] :
         {std::pair<double, double>{tj, sign * j},
          {plateau, 0.0},
          {tj, -sign * j}}) {
      const int n = 100000;
      const double h = duration / n;
      for (int k = 0; k < n; ++k) {
        s += v * h + acc * h * h / 2 + jerk * h * h * h / 6;
        v += acc * h + jerk * h * h / 2;
        acc += jerk * h;
      }
    }
    EXPECT_NEAR(v, v2, 1e-9);
    EXPECT_NEAR(acc, 0.0, 1e-9);
    EXPECT_NEAR(SpeedChangeTime(v1, v2, a, j), 2 * tj + plateau, 1e-15);
    EXPECT_NEAR(SpeedChangeDistance(v1, v2, a, j), s, 1e-9);
  }
}

// Random chains of pieces: speed under each piece's cap everywhere, limits
// held, continuous, at rest at both ends, and a stop from any time (the
// time-optimal brake under the section's limits) never exceeds a cap either.
TEST(SpeedProfileTest, RandomChainsRespectCapsAndBrakesStayUnderThem) {
  SeededRandom rng(12);
  D2_TRACE_SEED(rng);
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<SpeedPiece> pieces;
    const int m = 1 + static_cast<int>(rng.Uniform(0, 8));
    double total = 0.0;
    for (int i = 0; i < m; ++i) {
      pieces.push_back({rng.Uniform(0.05, 60), rng.Uniform(5, 250)});
      total += pieces.back().length;
    }
    const double a = rng.Uniform(200, 5000), j = rng.Uniform(5000, 1e5);
    const SpeedProfile p = SpeedProfile::Plan(10.0, pieces, a, j);
    ASSERT_NEAR(p.end(), 10.0 + total, 1e-9);
    const int n = 3000;
    AxisSample prev = p.At(0.0);
    for (int k = 1; k <= n; ++k) {
      const double t = p.duration_s() * k / n;
      const AxisSample x = p.At(t);
      ASSERT_LE(x.velocity, CapAt(pieces, 10.0, x.position) * (1 + 1e-9) + 1e-9)
          << "trial " << trial << " s " << x.position;
      ASSERT_LE(std::fabs(x.acceleration), a * (1 + 1e-9));
      ASSERT_LE(std::fabs(x.jerk), j * (1 + 1e-9));
      ASSERT_GE(x.position, prev.position - 1e-12);
      prev = x;
      if (k % 50 == 0) {
        const JerkProfile b = JerkProfile::Brake(x.position, x.velocity,
                                                 x.acceleration, {1.0, a, j});
        for (int q = 0; q <= 50; ++q) {
          const AxisSample y = b.At(b.duration_s() * q / 50);
          ASSERT_LE(y.velocity,
                    CapAt(pieces, 10.0, y.position) * (1 + 1e-6) + 1e-6)
              << "trial " << trial << " brake from t " << t;
          ASSERT_LE(y.position, p.end() + 1e-6);
        }
      }
    }
    const AxisSample end = p.At(p.duration_s());
    ASSERT_EQ(end.velocity, 0.0);
    ASSERT_EQ(end.position, p.end());
  }
}

TEST(SpeedProfileTest, ATightPieceSlowsOnlyItsNeighbourhood) {
  // 100 mm at up to 200, a 2 mm piece capped at 20, 100 mm at up to 200.
  const SpeedProfile p = SpeedProfile::Plan(
      0.0, {{100, 200}, {2, 20}, {100, 200}}, 2000.0, 50000.0);
  EXPECT_DOUBLE_EQ(p.junction_speeds()[1], 20.0);
  EXPECT_DOUBLE_EQ(p.junction_speeds()[2], 20.0);
  double peak = 0.0;
  for (int k = 0; k <= 1000; ++k) {
    peak = std::max(peak, p.At(p.duration_s() * k / 1000).velocity);
  }
  EXPECT_NEAR(peak, 200.0, 1e-9);  // the long pieces still reach their cap
  // Much faster than crawling the whole way at 20.
  EXPECT_LT(p.duration_s(), 202.0 / 20.0 / 3.0);
}

}  // namespace
}  // namespace d2delta::core::internal
