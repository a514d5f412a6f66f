// Planning time (issue 4), with a baseline in the same run (ratios by
// scripts/bench.sh, figures in docs/dev/performance.md):
//  - BM_PlanCircle: the paper circle (centre (0, -155), radius 20 mm, from
//    (20, -155), two turns) at 100 mm/s, default limits and options, as
//    tests/core/trajectory_test.cc plans it; one item = one plan;
//  - BM_PlanWaypoints1000: a blended (2 mm) path through 1,000 waypoints,
//    from (0, -155) (where the simulated tool starts) out along an
//    Archimedean spiral from r = 10 mm to r = 30 mm around it (inside
//    x in [-40, 40], y in [-190, -120]), waypoints 2.5 mm apart, default
//    limits; one item = one waypoint;
//  - BM_IkBaseline: one checked InverseKinematics call (on the path's
//    waypoints in turn); one item = one call.
// Both plans include building the ToolPath, as the server does per request.
//
// Per-cycle costs on the control loop (issue 7), in units of
// BM_CycleSample (what one cycle of a running motion computes: the plan's
// state and its joints by checked IK):
//  - BM_OverrideStepSteady: the speed override governor at its target (the
//    common case: no look-ahead);
//  - BM_OverrideStepChanging: while the override changes (the look-ahead
//    that proves the step safe, up to 100 cycles of the plan);
//  - BM_JogStep: one cycle of a Cartesian jog at full jog speed (its
//    braking look-ahead against every workspace constraint).

#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "d2delta/core/jog.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/core/speed_override.h"
#include "d2delta/core/tool_path.h"
#include "d2delta/core/trajectory.h"

namespace d2delta::core {
namespace {

constexpr int kWaypoints = 1000;

std::shared_ptr<const RobotGeometry> Geometry() {
  static const auto* g = new std::shared_ptr<const RobotGeometry>(
      std::make_shared<const RobotGeometry>(RobotGeometry::Default()));
  return *g;
}

std::vector<ToolPoint> SpiralWaypoints() {
  constexpr double kCentreX = 0.0, kCentreY = -155.0;
  constexpr double kStartRadiusMm = 10.0, kEndRadiusMm = 30.0;
  constexpr double kSpacingMm = 2.5;
  constexpr int kOnSpiral = kWaypoints - 1;
  // r = r0 + b theta has length (r1^2 - r0^2) / (2 b) from r0 to r1.
  const double b =
      (kEndRadiusMm * kEndRadiusMm - kStartRadiusMm * kStartRadiusMm) /
      (2.0 * kSpacingMm * (kOnSpiral - 1));
  std::vector<ToolPoint> pts{{kCentreX, kCentreY}};
  double theta_rad = 0.0;
  for (int i = 0; i < kOnSpiral; ++i) {
    const double r = kStartRadiusMm + b * theta_rad;
    pts.push_back({kCentreX + r * std::cos(theta_rad),
                   kCentreY + r * std::sin(theta_rad)});
    theta_rad += kSpacingMm / r;
  }
  return pts;
}

const std::vector<ToolPoint>& Waypoints() {
  static const auto* pts = new std::vector<ToolPoint>(SpiralWaypoints());
  return *pts;
}

// What set the cruise speed, from one plan outside the timed loop.
std::string BindingLimits(std::shared_ptr<const RobotGeometry> geometry,
                          JointAngles from, absl::StatusOr<ToolPath> path,
                          const MotionLimits& limits) {
  PlanReport report;
  if (!path.ok() ||
      !Trajectory::PlanToolPath(std::move(geometry), from, *std::move(path),
                                limits, PlanOptions(), &report)
           .ok()) {
    return "plan failed";
  }
  std::string out = "binding:";
  for (const std::string& b : report.binding_limits) out += " " + b;
  return out;
}

void BM_PlanCircle(benchmark::State& state) {
  const auto geometry = Geometry();
  const JointAngles from = InverseKinematics(*geometry, {20, -155}).value();
  MotionLimits limits;
  limits.tool_speed_mm_per_s = 100.0;
  const PlanOptions options;
  double duration_s = 0.0;
  for (auto _ : state) {
    absl::StatusOr<ToolPath> circle =
        ToolPath::Circle({0, -155}, 20.0, 0.0, 2.0);
    auto t = Trajectory::PlanToolPath(geometry, from, *std::move(circle),
                                      limits, options);
    if (!t.ok()) {
      state.SkipWithError(t.status().ToString().c_str());
      break;
    }
    duration_s = (*t)->duration_s();
    benchmark::DoNotOptimize(t);
  }
  state.counters["motion_s"] = duration_s;
  state.SetLabel(BindingLimits(
      geometry, from, ToolPath::Circle({0, -155}, 20.0, 0.0, 2.0), limits));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PlanCircle)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_PlanWaypoints1000(benchmark::State& state) {
  const auto geometry = Geometry();
  const std::vector<ToolPoint>& pts = Waypoints();
  const JointAngles from = InverseKinematics(*geometry, pts.front()).value();
  const MotionLimits limits;
  const PlanOptions options;
  double duration_s = 0.0, length_mm = 0.0;
  for (auto _ : state) {
    absl::StatusOr<ToolPath> path = ToolPath::Waypoints(pts, 2.0);
    if (!path.ok()) {
      state.SkipWithError(path.status().ToString().c_str());
      break;
    }
    length_mm = path->length_mm();
    auto t = Trajectory::PlanToolPath(geometry, from, *std::move(path), limits,
                                      options);
    if (!t.ok()) {
      state.SkipWithError(t.status().ToString().c_str());
      break;
    }
    duration_s = (*t)->duration_s();
    benchmark::DoNotOptimize(t);
  }
  state.counters["motion_s"] = duration_s;
  state.counters["length_mm"] = length_mm;
  state.SetLabel(
      BindingLimits(geometry, from, ToolPath::Waypoints(pts, 2.0), limits));
  state.SetItemsProcessed(state.iterations() * kWaypoints);
}
BENCHMARK(BM_PlanWaypoints1000)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_IkBaseline(benchmark::State& state) {
  const RobotGeometry& geometry = *Geometry();
  const std::vector<ToolPoint>& pts = Waypoints();
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(InverseKinematics(geometry, pts[i]));
    if (++i == pts.size()) i = 0;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_IkBaseline)->UseRealTime();

std::shared_ptr<const Trajectory> CircleTrajectory() {
  const ToolPoint start{20.0, -155.0};
  auto t = Trajectory::PlanToolPath(
      Geometry(), InverseKinematics(*Geometry(), start).value(),
      ToolPath::Circle({0.0, -155.0}, 20.0, 0.0, 2.0).value(),
      [] {
        MotionLimits l;
        l.tool_speed_mm_per_s = 100.0;
        return l;
      }(),
      PlanOptions());
  return t.value();
}

void BM_CycleSample(benchmark::State& state) {
  const auto t = CircleTrajectory();
  TrajectorySample sample;
  double tau = 0.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(t->Evaluate(t->StateAt(tau), false, &sample));
    tau += 1e-3;
    if (tau > t->duration_s()) tau = 0.0;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CycleSample)->UseRealTime();

void OverrideSteps(benchmark::State& state, bool changing) {
  const auto t = CircleTrajectory();
  SpeedOverrideGovernor g(SpeedOverrideOptions(), 1e-3);
  double tau = 0.0;
  int64_t cycle = 0;
  for (auto _ : state) {
    // Changing: a new target every 150 ms, between 20 % and 100 %.
    const double target = changing && (cycle++ / 150) % 2 ? 0.2 : 1.0;
    tau = g.Step(*t, tau, target, 1e-3);
    if (tau >= t->duration_s()) tau = 0.0;
  }
  state.SetItemsProcessed(state.iterations());
}
void BM_OverrideStepSteady(benchmark::State& state) {
  OverrideSteps(state, false);
}
BENCHMARK(BM_OverrideStepSteady)->UseRealTime();
void BM_OverrideStepChanging(benchmark::State& state) {
  OverrideSteps(state, true);
}
BENCHMARK(BM_OverrideStepChanging)->UseRealTime();

void BM_JogStep(benchmark::State& state) {
  JogOptions o;
  o.mode = JogMode::kCartesian;
  o.limits = {25.0, 250.0, 5000.0};
  o.geometry = Geometry();
  JogMotion jog(o, 1e-3);
  const JointAngles home = InverseKinematics(*Geometry(), {0, -155}).value();
  JointSetpoint sp;
  int64_t cycle = 0;
  for (auto _ : state) {
    // Back and forth along x, 1 s each way: at speed, never at an edge.
    if (cycle == 0) jog.Start(home);
    jog.Step((cycle / 1000) % 2 ? -1.0 : 1.0, 0.0, &sp);
    benchmark::DoNotOptimize(sp);
    if (++cycle == 4000) cycle = 0;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_JogStep)->UseRealTime();

}  // namespace
}  // namespace d2delta::core

BENCHMARK_MAIN();
