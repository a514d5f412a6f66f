#include "d2delta/core/jog.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "d2delta/core/kinematics.h"
#include "d2delta/core/singularity.h"
#include "tests/core/test_util.h"

namespace d2delta::core {
namespace {

using testing::PaperGeometry;
using testing::SeededRandom;

constexpr double kDt = 0.001;

JogOptions Options(JogMode mode) {
  JogOptions o;
  o.mode = mode;
  o.geometry = std::make_shared<const RobotGeometry>(PaperGeometry());
  // 10 % of the default motion limits (docs/operating.md): 0.4 rad/s,
  // 6 rad/s^2, 150 rad/s^3 and 25 mm/s, 250 mm/s^2, 5000 mm/s^3.
  o.limits = mode == JogMode::kJoint ? AxisLimits{0.4, 6.0, 150.0}
                                     : AxisLimits{25.0, 250.0, 5000.0};
  return o;
}

JointAngles IkOf(ToolPoint p) {
  return InverseKinematics(PaperGeometry(), p).value();
}

// Independent truth for "inside": the public kinematics (FK assembles, the
// joint limits hold, IK of the tool point gives the joints back, both
// singularity distances at least their margins).
bool Inside(JointAngles q, std::string* why) {
  const RobotGeometry g = PaperGeometry();
  auto c = ForwardKinematics(g, q);
  if (!c.ok()) return *why = c.status().ToString(), false;
  if (absl::Status s = CheckJointLimits(g, q); !s.ok()) {
    return *why = s.ToString(), false;
  }
  auto back = InverseKinematics(g, c->tool);
  if (!back.ok() || std::fabs(back->theta1_rad - q.theta1_rad) > 1e-6 ||
      std::fabs(back->theta4_rad - q.theta4_rad) > 1e-6) {
    return *why = "another working mode", false;
  }
  const SingularityMargins m;
  const SingularityMeasures s = MeasureSingularity(g, *c, m);
  if (s.type1_rad() < m.type1_rad - 1e-9 || s.type2_rad < m.type2_rad - 1e-9) {
    return *why = "inside a singularity margin", false;
  }
  return true;
}

struct Samples {
  std::vector<double> a0, a1;  // axis positions
  std::vector<JointAngles> joints;
  int held_cycles = 0;
};

template <typename Fractions>
Samples Jog(JogMotion* jog, Fractions f, double seconds) {
  Samples out;
  JointSetpoint sp;
  for (double t = 0; t < seconds; t += kDt) {
    const auto [f1, f2] = f(t);
    jog->Step(f1, f2, &sp);
    out.a0.push_back(jog->position(0));
    out.a1.push_back(jog->position(1));
    out.joints.push_back(sp.position);
    out.held_cycles += jog->hold().held ? 1 : 0;
  }
  return out;
}

// Largest |v|, |a|, |j| of one axis by divided differences.
struct Peaks {
  double v = 0, a = 0, j = 0;
};
Peaks PeaksOf(const std::vector<double>& x) {
  Peaks p;
  for (size_t i = 3; i < x.size(); ++i) {
    p.v = std::max(p.v, std::fabs(x[i] - x[i - 1]) / kDt);
    p.a =
        std::max(p.a, std::fabs(x[i] - 2 * x[i - 1] + x[i - 2]) / (kDt * kDt));
    p.j =
        std::max(p.j, std::fabs(x[i] - 3 * x[i - 1] + 3 * x[i - 2] - x[i - 3]) /
                          (kDt * kDt * kDt));
  }
  return p;
}

TEST(JogTest, OptionsNameTheBadField) {
  JogOptions o = Options(JogMode::kJoint);
  EXPECT_TRUE(o.Validate().ok());
  o.timeout_ns = 0;
  EXPECT_NE(o.Validate().message().find("jog timeout = 0 ms"),
            std::string::npos);
  o = Options(JogMode::kJoint);
  o.limits.max_jerk = -1;
  EXPECT_NE(o.Validate().message().find("max_jerk"), std::string::npos);
}

TEST(JogTest, AJointJogReachesTheJogSpeedWithinItsLimitsAndBrakesToRest) {
  const JogOptions o = Options(JogMode::kJoint);
  JogMotion jog(o, kDt);
  const JointAngles start = IkOf({0, -150});
  ASSERT_TRUE(jog.Start(start));
  const Samples s = Jog(
      &jog,
      [](double t) {
        return std::pair{t < 0.3 ? 0.5 : 0.0, 0.0};
      },
      0.6);
  EXPECT_TRUE(jog.at_rest());
  EXPECT_FALSE(jog.hold().held);
  // Half the jog speed, reached exactly, while theta4 stays where it was.
  EXPECT_NEAR((s.a0[250] - s.a0[249]) / kDt, 0.2, 1e-9);
  for (const JointAngles& q : s.joints) {
    EXPECT_EQ(q.theta4_rad, start.theta4_rad);
  }
  const Peaks p = PeaksOf(s.a0);
  EXPECT_LE(p.v, 0.2 + 1e-9);
  EXPECT_LE(p.a, o.limits.max_acceleration * (1 + 1e-6));
  EXPECT_LE(p.j, o.limits.max_jerk * (1 + 1e-6));
  EXPECT_GT(p.j, 0.9 * o.limits.max_jerk);  // time-optimal: uses the jerk
  // Travel: 0.2 rad/s for about 0.3 s (the ramps are symmetric).
  EXPECT_NEAR(s.a0.back() - start.theta1_rad, 0.2 * 0.3, 0.01);
}

TEST(JogTest, ACartesianJogMovesTheToolInAStraightLine) {
  const JogOptions o = Options(JogMode::kCartesian);
  JogMotion jog(o, kDt);
  ASSERT_TRUE(jog.Start(IkOf({0, -150})));
  const Samples s = Jog(
      &jog,
      [](double t) {
        return std::pair{t < 0.4 ? 0.6 : 0.0, t < 0.4 ? 0.8 : 0.0};
      },
      0.8);
  EXPECT_TRUE(jog.at_rest());
  for (size_t i = 0; i < s.joints.size(); ++i) {
    const ToolPoint p =
        ForwardKinematics(PaperGeometry(), s.joints[i]).value().tool;
    // On the line through the start with direction (0.6, 0.8).
    EXPECT_NEAR(0.8 * p.x_mm - 0.6 * (p.y_mm + 150), 0.0, 1e-6) << i;
  }
  // 25 mm/s along the line at full command (|(0.6, 0.8)| = 1).
  const double v =
      std::hypot(s.a0[300] - s.a0[299], s.a1[300] - s.a1[299]) / kDt;
  EXPECT_NEAR(v, 25.0, 1e-6);
}

TEST(JogTest, AJogStopsAtTheJointLimitAndCanBeDrivenBack) {
  const JogOptions o = Options(JogMode::kJoint);
  JogMotion jog(o, kDt);
  ASSERT_TRUE(jog.Start(IkOf({0, -150})));
  // theta1 up for 10 s: far more than the room there is.
  const Samples s = Jog(
      &jog,
      [](double) {
        return std::pair{1.0, 0.0};
      },
      10);
  ASSERT_TRUE(jog.hold().held);
  std::string why;
  for (size_t i = 0; i < s.joints.size(); ++i) {
    ASSERT_TRUE(Inside(s.joints[i], &why)) << i << ": " << why;
  }
  // At rest at the edge: the last second barely moved.
  EXPECT_NEAR(s.a0.back(), s.a0[s.a0.size() - 1000], 1e-4);
  EXPECT_STRNE(jog.hold().constraint, "");
  // Held at a theta1 limit pushing theta1 up: the way out is theta1 down.
  EXPECT_STREQ(jog.hold().constraint, "theta1 upper limit");
  EXPECT_NEAR(jog.hold().inward[0], -1.0, 1e-6);
  EXPECT_NEAR(jog.hold().inward[1], 0.0, 1e-6);
  const double edge = s.a0.back();
  const Samples back = Jog(
      &jog,
      [](double) {
        return std::pair{-1.0, 0.0};
      },
      0.5);
  EXPECT_LT(back.a0.back(), edge - 0.05);
  EXPECT_FALSE(jog.hold().held);
}

// A jog that starts exactly on a joint limit (a joint move put it there)
// moves along it: the other joint is free, whatever the rounding of
// IK(FK(q)) says about the limit's margin; and it may leave the limit.
TEST(JogTest, AJogFromExactlyOnALimitMovesAlongItAndAwayFromIt) {
  const JogOptions o = Options(JogMode::kJoint);
  for (const double f4 : {1.0, -1.0}) {
    JogMotion jog(o, kDt);
    ASSERT_TRUE(jog.Start({-M_PI / 2, 0.3}));
    Jog(
        &jog,
        [f4](double) {
          return std::pair{0.0, f4};
        },
        0.5);
    EXPECT_GT(std::fabs(jog.position(1) - 0.3), 0.1) << f4;
    EXPECT_GE(jog.position(0), -M_PI / 2 - 1e-9);
  }
  JogMotion away(o, kDt);
  ASSERT_TRUE(away.Start({-M_PI / 2, 0.3}));
  Jog(
      &away,
      [](double) {
        return std::pair{1.0, 0.0};
      },
      0.5);
  EXPECT_GT(away.position(0), -M_PI / 2 + 0.1);
}

// The invariant: whatever the operator does, a jog never leaves the
// workspace or enters a singularity margin, and keeps its limits.
TEST(JogTest, RandomJogsNeverLeaveTheWorkspace) {
  int held_cycles = 0;
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    SeededRandom rng(seed);
    D2_TRACE_SEED(rng);
    const JogMode mode = seed % 2 ? JogMode::kJoint : JogMode::kCartesian;
    JogOptions o = Options(mode);
    // Faster than the defaults, to reach the edges within the test.
    o.limits.max_velocity *= 4;
    JogMotion jog(o, kDt);
    ASSERT_TRUE(
        jog.Start(IkOf({rng.Uniform(-30, 30), rng.Uniform(-170, -130)})));
    std::vector<std::tuple<double, double, double>> commands;
    for (double t = 0; t < 12; t += rng.Uniform(0.05, 1.5)) {
      commands.push_back({t, rng.Uniform(-1, 1), rng.Uniform(-1, 1)});
    }
    size_t next = 0;
    std::pair<double, double> f{0, 0};
    const Samples s = Jog(
        &jog,
        [&](double t) {
          while (next < commands.size() && std::get<0>(commands[next]) <= t) {
            f = {std::get<1>(commands[next]), std::get<2>(commands[next])};
            ++next;
          }
          return f;
        },
        12);
    held_cycles += s.held_cycles;
    std::string why;
    for (size_t i = 0; i < s.joints.size(); ++i) {
      ASSERT_TRUE(Inside(s.joints[i], &why)) << i << ": " << why;
    }
    const Peaks p0 = PeaksOf(s.a0), p1 = PeaksOf(s.a1);
    EXPECT_LE(std::max(p0.v, p1.v), o.limits.max_velocity * (1 + 1e-6));
    EXPECT_LE(std::max(p0.a, p1.a), o.limits.max_acceleration * (1 + 1e-6));
    EXPECT_LE(std::max(p0.j, p1.j), o.limits.max_jerk * (1 + 1e-6));
  }
  // The jogs did run into the edges (or the test would prove nothing).
  EXPECT_GT(held_cycles, 1000);
}

TEST(JogTest, AStartInsideAMarginMayOnlyImprove) {
  // Inside the joint limits the default margins always hold (the least
  // distances are 0.10 and 0.21 rad), so take a wider Type-1 margin and find
  // a point inside it by walking down from the centre with the public
  // singularity measure.
  const RobotGeometry g = PaperGeometry();
  SingularityMargins m;
  m.type1_rad = 0.3;
  ToolPoint inside_margin{0, 0};
  for (double y = -150; y > -260; y -= 0.05) {
    auto q = InverseKinematics(g, ToolPoint{0, y});
    if (!q.ok()) break;
    auto sm = MeasureSingularity(g, *q, m);
    if (sm.ok() && sm->type1_rad() < m.type1_rad &&
        CheckJointLimits(g, *q).ok()) {
      inside_margin = {0, y};
      break;
    }
  }
  ASSERT_LT(inside_margin.y_mm, -150) << "no start inside the margin found";
  JogOptions o = Options(JogMode::kCartesian);
  o.margins = m;
  JogMotion jog(o, kDt);
  ASSERT_TRUE(jog.Start(IkOf(inside_margin)));
  // Further out is refused; back in is allowed.
  Jog(
      &jog,
      [](double) {
        return std::pair{0.0, -1.0};
      },
      0.3);
  EXPECT_GE(jog.position(1), inside_margin.y_mm - 1e-9);
  Jog(
      &jog,
      [](double) {
        return std::pair{0.0, 1.0};
      },
      0.5);
  EXPECT_GT(jog.position(1), inside_margin.y_mm + 5);
}

TEST(JogSessionTest, CommandsAreClampedAndReArmTheDeadman) {
  JogSession s(7, Options(JogMode::kJoint), kDt, 3, 4);
  s.Command(2.0, std::nan(""), 1000);
  EXPECT_EQ(s.fraction(0), 1.0);
  EXPECT_EQ(s.fraction(1), 0.0);
  EXPECT_EQ(s.deadline_ns(), 1000 + 200'000'000);
  s.NoteHold({true, "theta1 upper limit", {-1.0, 0.0}});
  s.NoteHold({true, "theta1 upper limit", {-1.0, 0.0}});
  s.NoteHold({});
  s.NoteHold({true, "Type-2 margin / assembly mode", {0.6, 0.8}});
  EXPECT_EQ(s.hold_count(), 2);
  EXPECT_STREQ(s.last_hold(), "Type-2 margin / assembly mode");
  EXPECT_NEAR(s.last_hold_inward()[0], 0.6, 1e-7);
  EXPECT_NEAR(s.last_hold_inward()[1], 0.8, 1e-7);
  // Held on, at another edge (a corner): the name and its way out change
  // together; it is still one hold.
  s.NoteHold({true, "theta4 lower limit", {0.0, 1.0}});
  EXPECT_EQ(s.hold_count(), 2);
  EXPECT_STREQ(s.last_hold(), "theta4 lower limit");
  EXPECT_NEAR(s.last_hold_inward()[1], 1.0, 1e-7);
  s.Finish(JogEndReason::kDeadman);
  EXPECT_TRUE(s.finished());
  EXPECT_STREQ(ToString(s.end_reason()),
               "deadman: no jog command within the timeout");
}

}  // namespace
}  // namespace d2delta::core
