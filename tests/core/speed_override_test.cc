#include "d2delta/core/speed_override.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "d2delta/core/kinematics.h"
#include "d2delta/core/tool_path.h"
#include "tests/core/test_util.h"

namespace d2delta::core {
namespace {

using testing::PaperGeometry;
using testing::SeededRandom;

constexpr double kDt = 0.001;

std::shared_ptr<const Trajectory> Plan(ToolPath path,
                                       MotionLimits limits = MotionLimits()) {
  auto geometry = std::make_shared<const RobotGeometry>(PaperGeometry());
  const JointAngles from =
      InverseKinematics(*geometry, path.At(0).position).value();
  auto t = Trajectory::PlanToolPath(geometry, from, std::move(path), limits,
                                    PlanOptions());
  EXPECT_TRUE(t.ok()) << t.status();
  return *t;
}

// 120 mm at 100 mm/s: 1.2 s of cruise between 0.06 s ramps.
std::shared_ptr<const Trajectory> Line() {
  MotionLimits limits;
  limits.tool_speed_mm_per_s = 100;
  return Plan(ToolPath::Line({-60, -150}, {60, -150}).value(), limits);
}

// The executed motion, one entry per control cycle.
struct Executed {
  std::vector<double> s;  // path parameter, mm
  std::vector<int> section;
  std::vector<double> k;
  bool finished = false;
};

// Runs `t` with the governor, asking for target(time) every cycle.
template <typename Target>
Executed Execute(const Trajectory& t, Target target, double max_s = 60.0) {
  SpeedOverrideGovernor g(SpeedOverrideOptions(), kDt);
  Executed run;
  double tau = 0.0;
  for (double time = 0.0; time < max_s; time += kDt) {
    const PathState st = t.StateAt(tau);
    run.s.push_back(st.s);
    run.section.push_back(st.section);
    run.k.push_back(g.scale());
    if (tau >= t.duration_s()) {
      run.finished = true;
      break;
    }
    tau = g.Step(t, tau, target(time), kDt);
  }
  return run;
}

// The worst ratio of |finite-difference velocity, acceleration, jerk| of the
// executed path parameter to the section's limits. Divided differences are
// averages of the derivative over their stencil (the executed s(t) is C2),
// so they cannot exceed a bound the motion keeps.
struct Worst {
  double v = 0, a = 0, j = 0;
};
Worst WorstRatios(const Trajectory& t, const Executed& r) {
  Worst w;
  const auto& s = r.s;
  for (size_t i = 3; i < s.size(); ++i) {
    // The strictest of the sections the stencil touches.
    AxisLimits lim = t.section_limits(r.section[i]);
    for (size_t m = i - 3; m < i; ++m) {
      const AxisLimits& o = t.section_limits(r.section[m]);
      lim.max_velocity = std::min(lim.max_velocity, o.max_velocity);
      lim.max_acceleration = std::min(lim.max_acceleration, o.max_acceleration);
      lim.max_jerk = std::min(lim.max_jerk, o.max_jerk);
    }
    const double v = (s[i] - s[i - 1]) / kDt;
    const double a = (s[i] - 2 * s[i - 1] + s[i - 2]) / (kDt * kDt);
    const double j =
        (s[i] - 3 * s[i - 1] + 3 * s[i - 2] - s[i - 3]) / (kDt * kDt * kDt);
    w.v = std::max(w.v, std::fabs(v) / lim.max_velocity);
    w.a = std::max(w.a, std::fabs(a) / lim.max_acceleration);
    w.j = std::max(w.j, std::fabs(j) / lim.max_jerk);
  }
  return w;
}

TEST(SpeedOverrideTest, OptionsNameTheBadField) {
  SpeedOverrideOptions o;
  EXPECT_TRUE(o.Validate().ok());
  o.max_rate_change_per_s2 = 0;
  EXPECT_NE(o.Validate().message().find("max_rate_change_per_s2 = 0"),
            std::string::npos);
  o = SpeedOverrideOptions();
  o.max_rate_per_s = std::nan("");
  EXPECT_NE(o.Validate().message().find("max_rate_per_s"), std::string::npos);
}

TEST(SpeedOverrideTest, ScaledStateIsTheChainRule) {
  // s(tau) = tau^3 with tau(t) = t^2 / 2 at t = 1: s(t) = t^6 / 8.
  // ds/dt = 6/8, d2s/dt2 = 30/8, d3s/dt3 = 120/8 at t = 1.
  const PathState plan{0, 1.0 / 8, 3.0 / 4, 3.0, 6.0};  // tau = 1/2
  const PathState run = ScaledPathState(plan, /*k=*/1.0, /*k_dot=*/1.0,
                                        /*k_ddot=*/0.0);
  EXPECT_NEAR(run.s_dot, 6.0 / 8, 1e-12);
  EXPECT_NEAR(run.s_ddot, 30.0 / 8, 1e-12);
  EXPECT_NEAR(run.s_dddot, 120.0 / 8, 1e-12);
}

// 120 mm at 250 mm/s: short, at its acceleration and jerk limits.
std::shared_ptr<const Trajectory> FastLine() {
  return Plan(ToolPath::Line({-60, -150}, {60, -150}).value());
}

TEST(SpeedOverrideTest, WithoutOverrideThePlanRunsUnchanged) {
  auto t = FastLine();
  const Executed r = Execute(*t, [](double) { return 1.0; });
  ASSERT_TRUE(r.finished);
  EXPECT_NEAR(static_cast<double>(r.s.size() - 1) * kDt, t->duration_s(), kDt);
  // The time-optimal plan reaches its limits, and the difference check
  // sees them (so the property test below is not vacuous).
  const Worst w = WorstRatios(*t, r);
  EXPECT_GT(w.v, 0.99);
  EXPECT_GT(w.a, 0.95);
  EXPECT_GT(w.j, 0.5);
  EXPECT_LE(w.a, 1.0 + 1e-6);
  EXPECT_LE(w.j, 1.0 + 1e-6);
}

// Why the governor exists: the same time scaling with k ramped down at the
// governor's own rate bounds, but blind to the plan, breaks the limits when
// the ramp meets the plan's braking.
TEST(SpeedOverrideTest, ABlindRampWouldBreakTheLimits) {
  auto t = FastLine();
  const SpeedOverrideOptions o;
  Executed r;
  double tau = 0, k = 1, k_dot = 0;
  const double ramp_start_s = t->duration_s() - 0.15;  // braking
  for (double time = 0; tau < t->duration_s(); time += kDt) {
    const PathState st = t->StateAt(tau);
    r.s.push_back(st.s);
    r.section.push_back(st.section);
    double kdd = 0;
    if (time >= ramp_start_s && k > 0.3) {
      kdd = k_dot > -o.max_rate_per_s ? -o.max_rate_change_per_s2 : 0.0;
    } else if (k <= 0.3 && k_dot < 0) {
      kdd = o.max_rate_change_per_s2;
    }
    tau += k * kDt + 0.5 * k_dot * kDt * kDt + kdd * kDt * kDt * kDt / 6;
    k = std::max(0.05, k + k_dot * kDt + 0.5 * kdd * kDt * kDt);
    k_dot = std::min(0.0, k_dot + kdd * kDt);
  }
  const Worst w = WorstRatios(*t, r);
  EXPECT_GT(std::max(w.a, w.j), 1.02);
}

TEST(SpeedOverrideTest, HalfOverrideAtCruiseHalvesTheSpeedAndLandsExactly) {
  auto t = Line();
  // Cruise at 100 mm/s begins after 0.06 s; ask for 50 % at 0.2 s.
  const Executed r =
      Execute(*t, [](double time) { return time < 0.2 ? 1.0 : 0.5; });
  ASSERT_TRUE(r.finished);
  const SpeedOverrideOptions o;
  // 0.5 of k at 5 /s and 50 /s^2: 0.1 s of rate plus 0.1 s of ramps.
  const size_t settled = static_cast<size_t>((0.2 + 0.2 + 0.01) / kDt);
  ASSERT_LT(settled + 20, r.k.size());
  EXPECT_EQ(r.k[settled], 0.5);
  for (size_t i = 1; i < r.k.size(); ++i) {
    EXPECT_LE(r.k[i], r.k[i - 1] + 1e-15) << i;  // monotone, no overshoot
    EXPECT_GE(r.k[i], 0.5);
    EXPECT_LE(std::fabs(r.k[i] - r.k[i - 1]), o.max_rate_per_s * kDt + 1e-12);
  }
  const double v = (r.s[settled + 10] - r.s[settled]) / (10 * kDt);
  EXPECT_NEAR(v, 50.0, 1e-6);
  // Slower, so longer: the 120 mm end exactly, later than at 100 %.
  EXPECT_GT(static_cast<double>(r.s.size()) * kDt, t->duration_s() + 0.2);
  EXPECT_NEAR(r.s.back(), t->length(), 1e-9);
}

TEST(SpeedOverrideTest, ZeroHoldsThePathAndResumes) {
  auto t = Line();
  const Executed r = Execute(
      *t, [](double time) { return time < 0.3 || time > 1.5 ? 1.0 : 0.0; });
  ASSERT_TRUE(r.finished);
  const size_t held = static_cast<size_t>(1.2 / kDt);
  ASSERT_LT(held + 200, r.s.size());
  EXPECT_EQ(r.k[held], 0.0);
  EXPECT_EQ(r.s[held], r.s[held + 200]);  // standing still on the path
  EXPECT_GT(r.s[held], 0.0);
  EXPECT_LT(r.s[held], t->length());
  EXPECT_NEAR(r.s.back(), t->length(), 1e-9);
}

// The property the issue asks for: whatever the operator does with the
// override, velocity, acceleration and jerk along the path stay within the
// limits, and the motion still ends exactly at its end.
TEST(SpeedOverrideTest, RandomOverrideSequencesKeepEveryLimit) {
  std::vector<std::shared_ptr<const Trajectory>> plans = {
      Line(), FastLine(), Plan(ToolPath::Circle({0, -155}, 20, 0, 1).value()),
      Plan(ToolPath::Waypoints({{-50, -140}, {0, -170}, {50, -140}}, 10.0)
               .value())};
  Worst worst;
  for (uint64_t seed = 1; seed <= 150; ++seed) {
    SeededRandom rng(seed);
    D2_TRACE_SEED(rng);
    const Trajectory& t = *plans[seed % plans.size()];
    // A new target every 20-300 ms: often 0 or 1, else anywhere.
    std::vector<std::pair<double, double>> changes;
    for (double time = 0; time < 20.0; time += rng.Uniform(0.02, 0.3)) {
      const double u = rng.Uniform(0, 1);
      changes.push_back({time, u < 0.2   ? 0.0
                               : u < 0.4 ? 1.0
                                         : rng.Uniform(0, 1)});
    }
    const Executed r = Execute(t, [&](double time) {
      if (time >= 20.0) return 1.0;  // then let it finish
      auto it = std::upper_bound(changes.begin(), changes.end(),
                                 std::make_pair(time, 2.0));
      return std::prev(it)->second;
    });
    ASSERT_TRUE(r.finished);
    EXPECT_NEAR(r.s.back(), t.length(), 1e-9);
    const Worst w = WorstRatios(t, r);
    EXPECT_LE(w.v, 1.0 + 1e-6);
    EXPECT_LE(w.a, 1.0 + 1e-3);
    EXPECT_LE(w.j, 1.0 + 1e-3);
    worst.v = std::max(worst.v, w.v);
    worst.a = std::max(worst.a, w.a);
    worst.j = std::max(worst.j, w.j);
  }
  RecordProperty("worst_velocity_ratio", std::to_string(worst.v));
  RecordProperty("worst_acceleration_ratio", std::to_string(worst.a));
  RecordProperty("worst_jerk_ratio", std::to_string(worst.j));
  std::printf("worst ratios to the limits: v %.6f a %.6f j %.6f\n", worst.v,
              worst.a, worst.j);
}

}  // namespace
}  // namespace d2delta::core
