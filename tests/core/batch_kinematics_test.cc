#include "d2delta/core/batch_kinematics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "d2delta/core/kinematics.h"
#include "tests/core/test_util.h"

namespace d2delta::core {
namespace {

using testing::PaperGeometry;
using testing::SeededRandom;

// What the scalar checked IK says, as a batch status.
BatchStatus ScalarStatus(const RobotGeometry& g, ToolPoint o) {
  if (!std::isfinite(o.x_mm) || !std::isfinite(o.y_mm)) {
    return BatchStatus::kNotFinite;
  }
  absl::StatusOr<JointAngles> q = InverseKinematics(g, o);
  if (q.ok()) return BatchStatus::kOk;
  const std::string m(q.status().message());
  if (m.find("only in assembly mode") != std::string::npos) {
    return BatchStatus::kAssemblyMode;
  }
  if (m.find(" limit ") != std::string::npos) return BatchStatus::kJointLimit;
  return BatchStatus::kUnreachable;
}

void ExpectBatchMatchesScalar(const RobotGeometry& g,
                              const std::vector<ToolPoint>& tools) {
  std::vector<JointAngles> joints(tools.size());
  std::vector<BatchStatus> status(tools.size());
  ASSERT_TRUE(InverseKinematicsBatch(g, tools, absl::MakeSpan(joints),
                                     absl::MakeSpan(status))
                  .ok());
  int per_status[5] = {};
  for (size_t i = 0; i < tools.size(); ++i) {
    const BatchStatus expected = ScalarStatus(g, tools[i]);
    ASSERT_EQ(status[i], expected)
        << "point " << i << " (" << tools[i].x_mm << ", " << tools[i].y_mm
        << "): batch " << ToString(status[i]) << ", scalar "
        << ToString(expected);
    ++per_status[static_cast<int>(expected)];
    if (expected == BatchStatus::kOk || expected == BatchStatus::kJointLimit) {
      const JointAngles q =
          InverseKinematics(g, tools[i], g.working_mode()).value();
      ASSERT_NEAR(joints[i].theta1_rad, q.theta1_rad, 1e-12);
      ASSERT_NEAR(joints[i].theta4_rad, q.theta4_rad, 1e-12);
    }
  }
  EXPECT_GT(per_status[static_cast<int>(BatchStatus::kOk)], 0);
}

TEST(BatchIkTest, MatchesScalarIkOnRandomPointsInAndAroundTheWorkspace) {
  const RobotGeometry g = PaperGeometry();
  SeededRandom rng(5);
  D2_TRACE_SEED(rng);
  std::vector<ToolPoint> tools;
  for (int i = 0; i < 20000; ++i) {
    tools.push_back({rng.Uniform(-250, 250), rng.Uniform(-320, 120)});
  }
  tools.push_back({std::numeric_limits<double>::quiet_NaN(), -150});
  tools.push_back({0, std::numeric_limits<double>::infinity()});
  tools.push_back({g.b().x_mm - 20.0, 0.0});  // D on B: zero distance
  ExpectBatchMatchesScalar(g, tools);
}

TEST(BatchIkTest, MatchesScalarWithOffsetsAndOtherModes) {
  GeometrySpec spec;
  spec.limits = {-3.0, 3.0, -2.5, 3.1};
  spec.theta1_offset_rad = 0.3;
  spec.theta4_offset_rad = -0.2;
  spec.assembly_mode = AssemblyMode::kUp;
  spec.working_mode = {ElbowMode::kIn, ElbowMode::kOut};
  const RobotGeometry g = RobotGeometry::Create(spec).value();
  SeededRandom rng(6);
  D2_TRACE_SEED(rng);
  std::vector<ToolPoint> tools;
  for (int i = 0; i < 20000; ++i) {
    tools.push_back({rng.Uniform(-250, 250), rng.Uniform(-250, 250)});
  }
  ExpectBatchMatchesScalar(g, tools);
}

TEST(BatchIkTest, AngleAccuracyOverWholeCircle) {
  // Every direction of each arm, including theta near +-pi where a wrap
  // or the arctangent's range reduction could slip.
  GeometrySpec spec;
  spec.limits = {-3.14, 3.14, -3.14, 3.14};
  const RobotGeometry g = RobotGeometry::Create(spec).value();
  std::vector<ToolPoint> tools;
  for (double t = -3.14; t <= 3.14; t += 0.001) {
    absl::StatusOr<Configuration> p =
        ForwardKinematics(g, {t, 0.5 * t}, AssemblyMode::kDown);
    if (p.ok() && p->working_mode == g.working_mode()) {
      tools.push_back(p->tool);
    }
  }
  ASSERT_GT(tools.size(), 1000u);
  ExpectBatchMatchesScalar(g, tools);
}

TEST(BatchIkTest, ColumnsGiveTheSameAnswersAsPoints) {
  const RobotGeometry g = PaperGeometry();
  SeededRandom rng(9);
  D2_TRACE_SEED(rng);
  const size_t n = 5001;  // odd: the vector loop's remainder runs too
  std::vector<ToolPoint> tools(n);
  std::vector<double> x(n), y(n);
  for (size_t i = 0; i < n; ++i) {
    tools[i] = {rng.Uniform(-250, 250), rng.Uniform(-320, 120)};
    x[i] = tools[i].x_mm;
    y[i] = tools[i].y_mm;
  }
  x[7] = tools[7].x_mm = std::nan("");
  std::vector<JointAngles> joints(n);
  std::vector<BatchStatus> status(n), column_status(n);
  std::vector<double> t1(n), t4(n);
  ASSERT_TRUE(InverseKinematicsBatch(g, tools, absl::MakeSpan(joints),
                                     absl::MakeSpan(status))
                  .ok());
  ASSERT_TRUE(InverseKinematicsBatch(g, x, y, absl::MakeSpan(t1),
                                     absl::MakeSpan(t4),
                                     absl::MakeSpan(column_status))
                  .ok());
  for (size_t i = 0; i < n; ++i) {
    ASSERT_EQ(status[i], column_status[i]) << i;
    ASSERT_EQ(joints[i].theta1_rad, t1[i]) << i;
    ASSERT_EQ(joints[i].theta4_rad, t4[i]) << i;
  }
  EXPECT_EQ(status[7], BatchStatus::kNotFinite);
  std::vector<double> short_column(n - 1);
  EXPECT_EQ(
      InverseKinematicsBatch(g, x, y, absl::MakeSpan(short_column),
                             absl::MakeSpan(t4), absl::MakeSpan(column_status))
          .code(),
      absl::StatusCode::kInvalidArgument);
}

TEST(BatchIkTest, SizeMismatchIsInvalidArgument) {
  const RobotGeometry g = PaperGeometry();
  std::vector<ToolPoint> tools(3);
  std::vector<JointAngles> joints(2);
  std::vector<BatchStatus> status(3);
  EXPECT_EQ(InverseKinematicsBatch(g, tools, absl::MakeSpan(joints),
                                   absl::MakeSpan(status))
                .code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(BatchFkTest, MatchesScalarFk) {
  const RobotGeometry g = PaperGeometry();
  SeededRandom rng(8);
  D2_TRACE_SEED(rng);
  std::vector<JointAngles> joints;
  for (int i = 0; i < 5000; ++i) {
    joints.push_back({rng.Uniform(-4, 4), rng.Uniform(-4, 4)});
  }
  joints.push_back({std::nan(""), 0.0});
  std::vector<ToolPoint> tools(joints.size());
  std::vector<BatchStatus> status(joints.size());
  ASSERT_TRUE(ForwardKinematicsBatch(g, joints, absl::MakeSpan(tools),
                                     absl::MakeSpan(status))
                  .ok());
  for (size_t i = 0; i < joints.size(); ++i) {
    absl::StatusOr<Configuration> p = ForwardKinematics(g, joints[i]);
    if (!p.ok()) {
      EXPECT_NE(status[i], BatchStatus::kOk);
      continue;
    }
    ASSERT_EQ(status[i], BatchStatus::kOk);
    EXPECT_EQ(tools[i].x_mm, p->tool.x_mm);
    EXPECT_EQ(tools[i].y_mm, p->tool.y_mm);
  }
}

}  // namespace
}  // namespace d2delta::core
