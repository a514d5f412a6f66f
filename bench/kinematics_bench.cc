// Kinematics benchmarks with their baselines in the same run (ratios are
// computed by scripts/bench.sh, targets in docs/dev/performance.md):
//  - BM_BareClosedFormIk: the same closed form with no checks at all;
//  - BM_NewtonIk: Newton-Raphson on the FK with the analytic Jacobian,
//    tolerance 1e-10 mm, at most 50 iterations, seeded at the middle of the
//    joint ranges (what generic frameworks do), with counters for how often
//    it fails or lands in the wrong working mode.
// Every benchmark processes the same 1e4 seeded points per iteration, so
// items_per_second compares directly.

#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "d2delta/core/batch_kinematics.h"
#include "d2delta/core/differential.h"
#include "d2delta/core/kinematics.h"

namespace d2delta::core {
namespace {

constexpr int kPoints = 10000;

struct Data {
  RobotGeometry geometry = RobotGeometry::Default();
  std::vector<JointAngles> joints;
  std::vector<ToolPoint> tools;
};

const Data& TheData() {
  static const Data* data = [] {
    auto* d = new Data;
    std::mt19937_64 rng(42);
    const JointLimits& l = d->geometry.limits();
    std::uniform_real_distribution<double> u1(l.theta1_min_rad,
                                              l.theta1_max_rad);
    std::uniform_real_distribution<double> u4(l.theta4_min_rad,
                                              l.theta4_max_rad);
    while (static_cast<int>(d->tools.size()) < kPoints) {
      const JointAngles q = {u1(rng), u4(rng)};
      d->joints.push_back(q);
      d->tools.push_back(ForwardKinematics(d->geometry, q).value().tool);
    }
    return d;
  }();
  return *data;
}

void SetItems(benchmark::State& state) {
  state.SetItemsProcessed(state.iterations() * kPoints);
}

void BM_ForwardKinematics(benchmark::State& state) {
  const Data& d = TheData();
  for (auto _ : state) {
    for (const JointAngles& q : d.joints) {
      benchmark::DoNotOptimize(ForwardKinematics(d.geometry, q));
    }
  }
  SetItems(state);
}
BENCHMARK(BM_ForwardKinematics);

void BM_InverseKinematics(benchmark::State& state) {
  const Data& d = TheData();
  for (auto _ : state) {
    for (const ToolPoint& o : d.tools) {
      benchmark::DoNotOptimize(InverseKinematics(d.geometry, o));
    }
  }
  SetItems(state);
}
BENCHMARK(BM_InverseKinematics);

void BM_InverseKinematicsAllModes(benchmark::State& state) {
  const Data& d = TheData();
  for (auto _ : state) {
    for (const ToolPoint& o : d.tools) {
      benchmark::DoNotOptimize(InverseKinematicsAll(d.geometry, o));
    }
  }
  SetItems(state);
}
BENCHMARK(BM_InverseKinematicsAllModes);

void BM_ToolJacobian(benchmark::State& state) {
  const Data& d = TheData();
  for (auto _ : state) {
    for (const JointAngles& q : d.joints) {
      benchmark::DoNotOptimize(ToolJacobian(d.geometry, q));
    }
  }
  SetItems(state);
}
BENCHMARK(BM_ToolJacobian);

// Scalar checked IK in a loop over arrays: the reference for the batch call.
void BM_ScalarIkLoop(benchmark::State& state) {
  const Data& d = TheData();
  std::vector<JointAngles> out(kPoints);
  std::vector<BatchStatus> status(kPoints);
  for (auto _ : state) {
    for (int i = 0; i < kPoints; ++i) {
      absl::StatusOr<JointAngles> q = InverseKinematics(d.geometry, d.tools[i]);
      status[i] = q.ok() ? BatchStatus::kOk : BatchStatus::kUnreachable;
      out[i] = q.ok() ? *q : JointAngles{};
    }
    benchmark::DoNotOptimize(out.data());
    benchmark::DoNotOptimize(status.data());
  }
  SetItems(state);
}
BENCHMARK(BM_ScalarIkLoop);

void BM_BatchIk(benchmark::State& state) {
  const Data& d = TheData();
  std::vector<JointAngles> out(kPoints);
  std::vector<BatchStatus> status(kPoints);
  for (auto _ : state) {
    benchmark::DoNotOptimize(InverseKinematicsBatch(
        d.geometry, d.tools, absl::MakeSpan(out), absl::MakeSpan(status)));
    benchmark::DoNotOptimize(out.data());
  }
  SetItems(state);
}
BENCHMARK(BM_BatchIk);

// Baseline 1: the closed form without a single check (elbows out).
JointAngles BareIk(double l1, double l2, double l3, double l4, double l5,
                   double l6, ToolPoint o) {
  const double ax = -0.5 * l5, bx = 0.5 * l5;
  // Left: circle(A, L1) and circle(E, L2), elbow on the -1 side of A -> E.
  double dx = o.x_mm - 0.5 * l6 - ax, dy = o.y_mm;
  double d = std::sqrt(dx * dx + dy * dy);
  double a = (l1 * l1 - l2 * l2 + d * d) / (2 * d);
  double h = std::sqrt(l1 * l1 - a * a);
  const double fx = ax + (a * dx + h * dy) / d;
  const double fy = (a * dy - h * dx) / d;
  // Right: circle(B, L4) and circle(D, L3), elbow on the +1 side of B -> D.
  dx = o.x_mm + 0.5 * l6 - bx;
  d = std::sqrt(dx * dx + dy * dy);
  a = (l4 * l4 - l3 * l3 + d * d) / (2 * d);
  h = std::sqrt(l4 * l4 - a * a);
  const double cx = bx + (a * dx - h * dy) / d;
  const double cy = (a * dy + h * dx) / d;
  return {std::atan2(fy, -(fx - ax)), std::atan2(-cy, cx - bx)};
}

void BM_BareClosedFormIk(benchmark::State& state) {
  const Data& d = TheData();
  const RobotGeometry& g = d.geometry;
  for (auto _ : state) {
    for (const ToolPoint& o : d.tools) {
      benchmark::DoNotOptimize(BareIk(g.l1_mm(), g.l2_mm(), g.l3_mm(),
                                      g.l4_mm(), g.l5_mm(), g.l6_mm(), o));
    }
  }
  SetItems(state);
}
BENCHMARK(BM_BareClosedFormIk);

// Baseline 2: Newton-Raphson on FK with the analytic tool Jacobian.
struct NewtonResult {
  JointAngles q;
  bool converged = false;
};

NewtonResult NewtonIk(const RobotGeometry& g, ToolPoint target) {
  const JointLimits& l = g.limits();
  JointAngles q = {0.5 * (l.theta1_min_rad + l.theta1_max_rad),
                   0.5 * (l.theta4_min_rad + l.theta4_max_rad)};
  for (int it = 0; it < 50; ++it) {
    absl::StatusOr<Configuration> pose = ForwardKinematics(g, q);
    if (!pose.ok()) return {q, false};
    const double ex = target.x_mm - pose->tool.x_mm;
    const double ey = target.y_mm - pose->tool.y_mm;
    if (std::hypot(ex, ey) < 1e-10) return {q, true};
    absl::StatusOr<Matrix2> j = ToolJacobian(g, *pose);
    if (!j.ok()) return {q, false};
    const double det = j->Determinant();
    if (det == 0.0) return {q, false};
    q.theta1_rad += (j->m11 * ex - j->m01 * ey) / det;
    q.theta4_rad += (j->m00 * ey - j->m10 * ex) / det;
  }
  return {q, false};
}

// Newton-Raphson over `g` on the benchmark's points, counting failures and
// solutions in another working mode or beyond the limits.
void RunNewton(benchmark::State& state, const RobotGeometry& g) {
  const Data& d = TheData();
  long failed = 0, wrong_mode = 0, total = 0;
  for (auto _ : state) {
    for (const ToolPoint& o : d.tools) {
      const NewtonResult r = NewtonIk(g, o);
      benchmark::DoNotOptimize(r);
      ++total;
      if (!r.converged) {
        ++failed;
      } else if (ConfigurationOf(g, r.q, o).working_mode != g.working_mode() ||
                 !CheckJointLimits(g, r.q).ok()) {
        ++wrong_mode;
      }
    }
  }
  SetItems(state);
  state.counters["failed_fraction"] =
      static_cast<double>(failed) / static_cast<double>(total);
  state.counters["wrong_mode_fraction"] =
      static_cast<double>(wrong_mode) / static_cast<double>(total);
}

void BM_NewtonIk(benchmark::State& state) {
  RunNewton(state, TheData().geometry);
}
BENCHMARK(BM_NewtonIk);

// The same points with the joint ranges widened to almost a full turn (the
// seed moves to the middle of the wider ranges): now the generic method
// often converges to another working mode, which it cannot know about.
void BM_NewtonIkWideLimits(benchmark::State& state) {
  GeometrySpec spec;
  spec.limits = {-3.1, 3.1, -3.1, 3.1};
  RunNewton(state, RobotGeometry::Create(spec).value());
}
BENCHMARK(BM_NewtonIkWideLimits);

}  // namespace
}  // namespace d2delta::core

BENCHMARK_MAIN();
