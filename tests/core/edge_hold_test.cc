// Issue 20: a robot the service itself parked at an edge can always be moved
// back inside, and never further out. The property, on a stepped clock with
// the controller and a noise-free simulated robot: for seeded random starts
// and jog directions (joint and Cartesian), after the jog holds at an edge
//  - the hold point is inside every edge by the hold margin (checked with the
//    public kinematics and singularity measures, not the constraint model),
//  - a move from there to a random interior point is planned and completes,
//  - a move further out along the jog's direction is refused, naming the
//    edge the hold is at and the way back in.
// Some cases end the jog with a stop at its first hold instead (the brake of
// a stopped jog at an edge). A second test does the same for moves that end
// on an edge, or are held there by a 0 % speed override and stopped.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>
#include <set>
#include <string>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "d2delta/core/controller.h"
#include "d2delta/core/edges.h"
#include "d2delta/core/jog.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/core/sim_backend.h"
#include "d2delta/core/singularity.h"
#include "d2delta/core/trajectory.h"
#include "d2delta/util/error_info.h"
#include "tests/core/test_util.h"

namespace d2delta::core {
namespace {

using ::testing::HasSubstr;
using testing::PaperGeometry;
using testing::SeededRandom;

constexpr int64_t kPeriodNs = 1'000'000;

double MaxAbsDiff(JointAngles a, JointAngles b) {
  return std::max(std::fabs(a.theta1_rad - b.theta1_rad),
                  std::fabs(a.theta4_rad - b.theta4_rad));
}

// Independent truth for "inside by at least `joint_margin_rad` from the
// joint limits and `type2_margin_rad` beyond the Type-2 margin, and outside
// the Type-1 margin": public FK, limits and singularity measures.
bool InsideBy(const RobotGeometry& g, const SingularityMargins& m,
              JointAngles q, double joint_margin_rad, double type2_margin_rad,
              std::string* why) {
  const JointLimits& l = g.limits();
  const double least_joint = std::min(
      {q.theta1_rad - l.theta1_min_rad, l.theta1_max_rad - q.theta1_rad,
       q.theta4_rad - l.theta4_min_rad, l.theta4_max_rad - q.theta4_rad});
  if (least_joint < joint_margin_rad) {
    *why = absl::StrCat("joint ", least_joint, " rad from a limit");
    return false;
  }
  absl::StatusOr<Configuration> c = ForwardKinematics(g, q);
  if (!c.ok()) return *why = c.status().ToString(), false;
  const SingularityMeasures s = MeasureSingularity(g, *c, m);
  if (!(s.type1_rad() > m.type1_rad)) {
    *why = absl::StrCat("Type-1 ", s.type1_rad());
    return false;
  }
  if (s.type2_rad - m.type2_rad < type2_margin_rad) {
    *why = absl::StrCat("Type-2 ", s.type2_rad);
    return false;
  }
  return true;
}

class EdgeHoldTest : public ::testing::Test {
 protected:
  void SetUp() override {
    SimOptions o;
    o.counts_per_revolution = 0;
    o.initial_position = IkOf({0, -150});
    sim_ = std::make_unique<SimBackend>(o, &clock_);
    ASSERT_TRUE(sim_->Open().ok());
    controller_ =
        std::make_unique<Controller>(ControllerOptions(), sim_.get(), &clock_);
    Cycle();
    ASSERT_TRUE(controller_->Enable().ok());
    Cycle();
    ASSERT_EQ(controller_->Snapshot().state, ControllerState::kIdle);
  }

  static JointAngles IkOf(ToolPoint p) {
    return InverseKinematics(PaperGeometry(), p).value();
  }
  ToolPoint Tool(JointAngles q) const {
    return ForwardKinematics(*geometry_, q).value().tool;
  }
  void Cycle(int n = 1) {
    for (int i = 0; i < n; ++i) {
      clock_.AdvanceNs(kPeriodNs);
      controller_->RunCycle();
    }
  }
  JointAngles Commanded() const { return controller_->Snapshot().commanded; }

  std::shared_ptr<Motion> Submit(std::shared_ptr<const Trajectory> t) {
    auto m = std::make_shared<Motion>(++id_, std::move(t),
                                      clock_.NowNs() + 1'000'000'000, 1000, 50,
                                      controller_->stop_epoch());
    EXPECT_TRUE(controller_->Submit(m).ok());
    return m;
  }
  // Runs a motion to its end (and 100 cycles to settle).
  MotionOutcome Run(std::shared_ptr<const Trajectory> t) {
    const int cycles = static_cast<int>(t->duration_s() * 1000) + 2000;
    auto m = Submit(std::move(t));
    for (int i = 0; i < cycles && !IsFinal(m->outcome()); ++i) Cycle();
    Cycle(100);
    return m->outcome();
  }

  struct Hold {
    std::string constraint;  // "" if the jog never held
    JointAngles joints;
  };
  // Jogs from where the robot is, at full command in direction (f1, f2),
  // until it has been held at rest for 0.3 s (or, with `stop_at_hold`, until
  // a category-2 stop at its first hold brought it to rest).
  Hold JogToEdge(JogMode mode, const SingularityMargins& margins, double f1,
                 double f2, bool stop_at_hold) {
    JogOptions o;
    o.mode = mode;
    o.margins = margins;
    o.geometry = geometry_;
    o.limits = mode == JogMode::kJoint ? AxisLimits{0.8, 6.0, 150.0}
                                       : AxisLimits{50.0, 250.0, 5000.0};
    auto jog = std::make_shared<JogSession>(++id_, o, 1e-3,
                                            controller_->stop_epoch(), 0);
    jog->Command(f1, f2, clock_.NowNs());
    EXPECT_TRUE(controller_->SubmitJog(jog).ok());
    JointAngles last = Commanded();
    int still = 0;
    bool stopped = false;
    for (int i = 0; i < 30000 && !jog->finished() && still < 300; ++i) {
      jog->Command(f1, f2, clock_.NowNs());
      Cycle();
      if (stop_at_hold && !stopped && jog->hold_count() > 0) {
        controller_->RequestStop(StopCategory::kCategory2);
        stopped = true;
      }
      const JointAngles q = Commanded();
      still =
          jog->hold_count() > 0 && MaxAbsDiff(q, last) < 1e-12 ? still + 1 : 0;
      last = q;
    }
    jog->End();
    for (int i = 0; i < 10000 && !jog->finished(); ++i) Cycle();
    EXPECT_TRUE(jog->finished());
    Cycle(100);
    if (stopped) {
      EXPECT_EQ(jog->end_reason(), JogEndReason::kStopRequested);
    }
    return {jog->last_hold(), Commanded()};
  }

  SteppedClock clock_;
  std::shared_ptr<const RobotGeometry> geometry_ =
      std::make_shared<const RobotGeometry>(PaperGeometry());
  std::unique_ptr<SimBackend> sim_;
  std::unique_ptr<Controller> controller_;
  uint64_t id_ = 0;
};

// A random point of the central region that the move from `from` reaches
// inside (dense sampling, clear of every edge beyond its first millimetre or
// milliradian): a tool line for Cartesian jogs, a joint-space line for joint
// jogs. The planner must accept that move.
std::optional<ToolPoint> InteriorTarget(const RobotGeometry& g,
                                        const SingularityMargins& m,
                                        JogMode mode, JointAngles from,
                                        SeededRandom& rng) {
  const ToolPoint p0 = ForwardKinematics(g, from).value().tool;
  for (int attempt = 0; attempt < 50; ++attempt) {
    const ToolPoint to{rng.Uniform(-30, 30), rng.Uniform(-170, -130)};
    const JointAngles q1 = InverseKinematics(g, to).value();
    const double length =
        mode == JogMode::kCartesian ? Norm(to - p0) : MaxAbsDiff(q1, from);
    const int n = static_cast<int>(std::ceil(length / 0.01)) + 1;
    bool inside = true;
    std::string why;
    for (int k = 1; k <= n && inside; ++k) {
      const double u = static_cast<double>(k) / n;
      absl::StatusOr<JointAngles> q =
          mode == JogMode::kCartesian
              ? InverseKinematics(g, p0 + u * (to - p0))
              : absl::StatusOr<JointAngles>(JointAngles{
                    from.theta1_rad + u * (q1.theta1_rad - from.theta1_rad),
                    from.theta4_rad + u * (q1.theta4_rad - from.theta4_rad)});
      const double clear = u * length < 1.0 ? 0.0 : 1e-3;
      inside = q.ok() && InsideBy(g, m, *q, clear, clear, &why);
    }
    if (inside) return to;
  }
  return std::nullopt;
}

TEST_F(EdgeHoldTest, AHoldAtAnyEdgeIsInsideAndCanAlwaysBeLeftInward) {
  int lines_back = 0, joint_moves_back = 0;
  std::set<std::string> edges_held;
  // Within the default joint limits the default singularity margins always
  // hold (jog_test), so two thirds of the seeds take a wider Type-2 or
  // Type-1 margin: there those edges are reached as well.
  SingularityMargins wide_type2, wide_type1;
  wide_type2.type2_rad = 0.45;
  wide_type1.type1_rad = 0.6;
  constexpr int kSeeds = 48;
  for (uint64_t seed = 1; seed <= kSeeds; ++seed) {
    SeededRandom rng(seed);
    D2_TRACE_SEED(rng);
    const JogMode mode = seed % 2 ? JogMode::kCartesian : JogMode::kJoint;
    const bool stop_at_hold = seed % 3 == 0;
    const SingularityMargins margins = seed > 2 * kSeeds / 3 ? wide_type1
                                       : seed > kSeeds / 3
                                           ? wide_type2
                                           : SingularityMargins();
    PlanOptions plan;
    plan.margins = margins;
    // A random start in the centre.
    const ToolPoint start{rng.Uniform(-20, 20), rng.Uniform(-160, -140)};
    auto to_start = Trajectory::PlanToolPath(
        geometry_, Commanded(),
        ToolPath::Line(Tool(Commanded()), start).value(), MotionLimits(), plan);
    ASSERT_TRUE(to_start.ok()) << to_start.status();
    ASSERT_EQ(Run(*to_start), MotionOutcome::kSucceeded);

    const double a = rng.Uniform(-M_PI, M_PI);
    const Hold hold =
        JogToEdge(mode, margins, std::cos(a), std::sin(a), stop_at_hold);
    ASSERT_NE(hold.constraint, "") << "the jog never reached an edge";
    edges_held.insert(hold.constraint);
    SCOPED_TRACE(absl::StrCat(
        mode == JogMode::kJoint ? "joint" : "cartesian", " jog held at ",
        hold.constraint, stop_at_hold ? ", stopped at its first hold" : ""));

    // Inside by the hold margin (the stopped jog's brake too).
    std::string why;
    EXPECT_TRUE(InsideBy(*geometry_, margins, hold.joints,
                         kEdgeHoldMarginRad * (1 - 1e-9),
                         kEdgeHoldMarginRad * (1 - 1e-6), &why))
        << why;
    const ToolPoint at = Tool(hold.joints);

    // Further out, in the direction the jog was going: refused, naming the
    // edge (a stopped jog rests short of the edge, so only a held one is
    // "at" it and gets the way back named).
    Point2Mm out_dir{std::cos(a), std::sin(a)};
    if (mode == JogMode::kJoint) {
      // The tool's direction for that joint direction (FK differences).
      const JointAngles ahead{hold.joints.theta1_rad + 1e-6 * std::cos(a),
                              hold.joints.theta4_rad + 1e-6 * std::sin(a)};
      absl::StatusOr<Configuration> c = ForwardKinematics(*geometry_, ahead);
      if (c.ok()) out_dir = (1.0 / Norm(c->tool - at)) * (c->tool - at);
    }
    auto further = Trajectory::PlanToolPath(
        geometry_, hold.joints, ToolPath::Line(at, at + 5.0 * out_dir).value(),
        MotionLimits(), plan);
    ASSERT_FALSE(further.ok()) << "a line further out was accepted";
    EXPECT_EQ(further.status().code(), absl::StatusCode::kOutOfRange);
    const std::string message(further.status().message());
    if (!stop_at_hold) {
      EXPECT_THAT(message, HasSubstr("the path starts at the"));
      EXPECT_THAT(message, HasSubstr("leaving it is free inward"));
      EXPECT_EQ(util::ErrorMetadata(further.status())["edge"], hold.constraint);
      EXPECT_NE(util::ErrorMetadata(further.status())["inward"], "");
    }
    if (mode == JogMode::kJoint &&
        absl::StrContains(hold.constraint, "limit")) {
      // A joint move further out past the joint limit is refused too.
      const JointAngles past{hold.joints.theta1_rad + 0.05 * std::cos(a),
                             hold.joints.theta4_rad + 0.05 * std::sin(a)};
      auto beyond = Trajectory::PlanJointMove(geometry_, hold.joints, past,
                                              MotionLimits(), plan);
      ASSERT_FALSE(beyond.ok());
      EXPECT_EQ(beyond.status().code(), absl::StatusCode::kOutOfRange);
      if (!stop_at_hold) {
        EXPECT_THAT(
            std::string(beyond.status().message()),
            HasSubstr(absl::StrCat("the start is at the ", hold.constraint)));
      }
    }

    // Back inside to a random interior point: accepted, and it completes
    // (a line for Cartesian jogs, a joint move for joint jogs).
    std::optional<ToolPoint> target =
        InteriorTarget(*geometry_, margins, mode, hold.joints, rng);
    ASSERT_TRUE(target.has_value()) << "no interior target found";
    absl::StatusOr<std::shared_ptr<const Trajectory>> back;
    if (mode == JogMode::kCartesian) {
      back = Trajectory::PlanToolPath(geometry_, hold.joints,
                                      ToolPath::Line(at, *target).value(),
                                      MotionLimits(), plan);
      ++lines_back;
    } else {
      back = Trajectory::PlanJointMove(geometry_, hold.joints, IkOf(*target),
                                       MotionLimits(), plan);
      ++joint_moves_back;
    }
    ASSERT_TRUE(back.ok()) << back.status();
    ASSERT_EQ(Run(*back), MotionOutcome::kSucceeded);
    EXPECT_LT(Norm(Tool(Commanded()) - *target), 1e-6);
  }
  EXPECT_GT(lines_back, 0);
  EXPECT_GT(joint_moves_back, 0);
  // The random directions found every kind of edge: joint limits, reach with
  // the Type-1 margin, and the Type-2 margin.
  const std::string held = ::testing::PrintToString(edges_held);
  EXPECT_THAT(held, HasSubstr("limit")) << held;
  EXPECT_THAT(held, HasSubstr("reach")) << held;
  EXPECT_THAT(held, HasSubstr("Type-2")) << held;
}

// A move to a point on the theta1 lower limit (the user's own target, on the
// edge), run to its end, or held by a 0 % speed override on its way and then
// stopped: the rest point is on the certified path, and from there a move
// back inside is accepted and completes; one on through the edge point and
// 5 mm past it is refused.
TEST_F(EdgeHoldTest, AMoveEndedOrHeldAtAnEdgeCanBeLeftInward) {
  const JointLimits& lim = geometry_->limits();
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    SeededRandom rng(seed);
    D2_TRACE_SEED(rng);
    const bool override_hold = seed % 2 == 0;
    const JointAngles on_edge{lim.theta1_min_rad, rng.Uniform(0.05, 0.55)};
    const ToolPoint edge_point = Tool(on_edge);
    const ToolPoint from = Tool(Commanded());
    auto to_edge = Trajectory::PlanToolPath(
        geometry_, Commanded(), ToolPath::Line(from, edge_point).value(),
        MotionLimits(), PlanOptions());
    ASSERT_TRUE(to_edge.ok()) << to_edge.status();
    if (override_hold) {
      const int hold_at = static_cast<int>((*to_edge)->duration_s() * 1000 *
                                           rng.Uniform(0.97, 0.995));
      auto m = Submit(*to_edge);
      Cycle(hold_at);
      ASSERT_TRUE(controller_->SetSpeedOverride(0.0).ok());
      Cycle(1000);
      controller_->RequestStop(StopCategory::kCategory2);
      for (int i = 0; i < 5000 && !IsFinal(m->outcome()); ++i) Cycle();
      // Stopped on its way, or (a short move) already at its end.
      ASSERT_TRUE(m->outcome() == MotionOutcome::kStopped ||
                  m->outcome() == MotionOutcome::kSucceeded)
          << ToString(m->outcome());
      ASSERT_TRUE(controller_->SetSpeedOverride(1.0).ok());
      Cycle(100);
    } else {
      ASSERT_EQ(Run(*to_edge), MotionOutcome::kSucceeded);
    }
    const JointAngles rest = Commanded();
    const ToolPoint at = Tool(rest);
    // On the path: between its start and the edge point.
    const Point2Mm along = edge_point - from;
    const double u = Dot(at - from, along) / Dot(along, along);
    EXPECT_LT(Norm(from + u * along - at), 1e-6);
    EXPECT_GE(rest.theta1_rad - lim.theta1_min_rad, -kEdgePathToleranceRad);
    SCOPED_TRACE(absl::StrCat("rest ", rest.theta1_rad - lim.theta1_min_rad,
                              " rad from the theta1 lower limit"));

    auto further = Trajectory::PlanToolPath(
        geometry_, rest,
        ToolPath::Line(at, edge_point + (5.0 / Norm(along)) * along).value(),
        MotionLimits(), PlanOptions());
    ASSERT_FALSE(further.ok());
    EXPECT_EQ(further.status().code(), absl::StatusCode::kOutOfRange);
    if (rest.theta1_rad - lim.theta1_min_rad < kEdgeZoneRad) {
      EXPECT_EQ(util::ErrorMetadata(further.status())["edge"],
                "theta1 lower limit");
    }

    std::optional<ToolPoint> target = InteriorTarget(
        *geometry_, SingularityMargins(), JogMode::kCartesian, rest, rng);
    ASSERT_TRUE(target.has_value());
    auto back = Trajectory::PlanToolPath(geometry_, rest,
                                         ToolPath::Line(at, *target).value(),
                                         MotionLimits(), PlanOptions());
    ASSERT_TRUE(back.ok()) << back.status();
    ASSERT_EQ(Run(*back), MotionOutcome::kSucceeded);
  }
}

// Paths that leave the theta1 lower limit along its tangent for a few
// micrometres (on the side where the tangent runs outside the limit curve),
// then turn inward: certified with the path tolerance, and every setpoint
// the trajectory gives is at or inside the limit (the joint is held at the
// limit where the path dips beyond it), while the path itself does dip.
TEST_F(EdgeHoldTest, NoSetpointLiesBeyondAJointLimit) {
  const RobotGeometry& g = *geometry_;
  const double lo = g.limits().theta1_min_rad;
  auto theta1 = [&](ToolPoint p) {  // reach-only IK: limits not applied
    return InverseKinematics(g, p, g.working_mode()).value().theta1_rad;
  };
  int planned = 0, dipping_samples = 0;
  SeededRandom rng(7);
  D2_TRACE_SEED(rng);
  for (int i = 0; i < 40; ++i) {
    const double t4 = rng.Uniform(0.05, 0.55);
    const ToolPoint start = Tool({lo, t4});
    const Point2Mm along = Tool({lo, t4 + 1e-6}) - Tool({lo, t4 - 1e-6});
    Point2Mm tangent = (1.0 / Norm(along)) * along;
    // The side where the tangent leaves the limit curve outward.
    if (theta1(start + 0.1 * tangent) > lo) tangent = -1.0 * tangent;
    const ToolPoint mid = start + rng.Uniform(0.005, 0.03) * tangent;
    const ToolPoint end{rng.Uniform(-20, 20), rng.Uniform(-160, -140)};
    auto t = Trajectory::PlanToolPath(
        geometry_, {lo, t4}, ToolPath::Waypoints({start, mid, end}, 0).value(),
        MotionLimits(), PlanOptions());
    if (!t.ok()) continue;  // the dip was deeper than the path tolerance
    ++planned;
    for (double ts = 0; ts <= (*t)->duration_s(); ts += 1e-3) {
      TrajectorySample sample;
      ASSERT_TRUE((*t)->SampleAt(ts, false, &sample)) << i << " at " << ts;
      // At or inside the limit, up to its documented 1e-12 rad tolerance
      // (docs/kinematics.md), far below the dips the clamp removes.
      ASSERT_GE(sample.joints.theta1_rad, lo - 1e-12) << i << " at " << ts;
      if (theta1(sample.tool) < lo - 1e-9) ++dipping_samples;
    }
  }
  EXPECT_GT(planned, 10);
  EXPECT_GT(dipping_samples, 0) << "no path dipped: the test proves nothing";
}

}  // namespace
}  // namespace d2delta::core
