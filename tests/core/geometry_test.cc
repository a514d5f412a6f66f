#include "d2delta/core/geometry.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "tests/core/test_util.h"

namespace d2delta::core {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(GeometryTest, DefaultIsThePapersFittedGeometry) {
  const RobotGeometry g = RobotGeometry::Default();
  EXPECT_EQ(g.l1_mm(), 57.927);
  EXPECT_EQ(g.l4_mm(), 57.927);
  EXPECT_EQ(g.l2_mm(), 151.744);
  EXPECT_EQ(g.l3_mm(), 151.744);
  EXPECT_NEAR(g.l5_mm() - g.l6_mm(), 31.112, 1e-12);
  EXPECT_DOUBLE_EQ(g.limits().theta1_min_rad, -M_PI / 2);
  EXPECT_DOUBLE_EQ(g.limits().theta1_max_rad, M_PI / 4);
  EXPECT_DOUBLE_EQ(g.limits().theta4_min_rad, -M_PI / 4);
  EXPECT_DOUBLE_EQ(g.limits().theta4_max_rad, M_PI / 2);
  EXPECT_EQ(g.assembly_mode(), AssemblyMode::kDown);
  EXPECT_EQ(g.working_mode(), (WorkingMode{ElbowMode::kOut, ElbowMode::kOut}));
  // Default() skips validation; the same spec must pass it.
  EXPECT_TRUE(RobotGeometry::Create(GeometrySpec{}).ok());
}

TEST(GeometryTest, BasePivotsFollowTheFrameConvention) {
  const RobotGeometry g = RobotGeometry::Default();
  EXPECT_DOUBLE_EQ(g.a().x_mm, -71.112 / 2);
  EXPECT_DOUBLE_EQ(g.b().x_mm, 71.112 / 2);
  EXPECT_EQ(g.a().y_mm, 0.0);
}

struct BadLength {
  double GeometrySpec::*field;
  const char* name;
  double value;
  const char* rule;
};

class GeometryLengthTest : public ::testing::TestWithParam<BadLength> {};

TEST_P(GeometryLengthTest, RejectsWithFieldValueAndRule) {
  GeometrySpec spec;
  spec.*GetParam().field = GetParam().value;
  absl::StatusOr<RobotGeometry> g = RobotGeometry::Create(spec);
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(g.status().message()),
              AllOf(HasSubstr(GetParam().name), HasSubstr(GetParam().rule)));
}

INSTANTIATE_TEST_SUITE_P(
    AllLengths, GeometryLengthTest,
    ::testing::Values(BadLength{&GeometrySpec::l1_mm, "l1_mm", -1.0, "> 0"},
                      BadLength{&GeometrySpec::l2_mm, "l2_mm", 0.0, "> 0"},
                      BadLength{&GeometrySpec::l3_mm, "l3_mm", kNan, "finite"},
                      BadLength{&GeometrySpec::l4_mm, "l4_mm", kInf, "finite"},
                      BadLength{&GeometrySpec::l5_mm, "l5_mm", -71.0, "> 0"},
                      BadLength{&GeometrySpec::l6_mm, "l6_mm", -kInf,
                                "finite"}));

TEST(GeometryTest, RejectsUnorderedLimits) {
  GeometrySpec spec;
  spec.limits.theta1_min_rad = 1.0;
  spec.limits.theta1_max_rad = 0.5;
  absl::StatusOr<RobotGeometry> g = RobotGeometry::Create(spec);
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(g.status().message()),
              AllOf(HasSubstr("theta1_min_rad = 1"), HasSubstr("below"),
                    HasSubstr("theta1_max_rad = 0.5")));
}

TEST(GeometryTest, RejectsNonFiniteLimitsAndOffsets) {
  GeometrySpec spec;
  spec.limits.theta4_max_rad = kNan;
  EXPECT_THAT(std::string(RobotGeometry::Create(spec).status().message()),
              HasSubstr("theta4_max_rad"));
  spec = GeometrySpec{};
  spec.theta1_offset_rad = kInf;
  EXPECT_THAT(std::string(RobotGeometry::Create(spec).status().message()),
              HasSubstr("theta1_offset_rad"));
  spec = GeometrySpec{};
  spec.theta4_offset_rad = 4.0;
  EXPECT_THAT(std::string(RobotGeometry::Create(spec).status().message()),
              AllOf(HasSubstr("theta4_offset_rad = 4"), HasSubstr("pi")));
}

TEST(GeometryTest, RejectsARangeOfAFullTurn) {
  GeometrySpec spec;
  spec.limits.theta1_min_rad = -M_PI;
  spec.limits.theta1_max_rad = M_PI;
  absl::StatusOr<RobotGeometry> g = RobotGeometry::Create(spec);
  ASSERT_FALSE(g.ok());
  EXPECT_THAT(std::string(g.status().message()), HasSubstr("one turn"));
}

TEST(GeometryTest, RejectsAMechanismThatNeverAssembles) {
  GeometrySpec spec;
  spec.l5_mm = 1000.0;  // pivots so far apart the distal links never meet
  absl::StatusOr<RobotGeometry> g = RobotGeometry::Create(spec);
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(g.status().message()),
              HasSubstr("does not assemble anywhere inside the joint limits"));
}

TEST(GeometryTest, RejectsAWorkingModeThatNeverOccursInsideTheLimits) {
  // With the paper's limits both elbows always point out: elbow-in needs an
  // arm to pass its distal link's line, which the limits forbid.
  GeometrySpec spec;
  spec.working_mode = {ElbowMode::kIn, ElbowMode::kIn};
  absl::StatusOr<RobotGeometry> g = RobotGeometry::Create(spec);
  ASSERT_FALSE(g.ok());
  EXPECT_THAT(std::string(g.status().message()),
              HasSubstr("never in working mode in/in"));
}

TEST(GeometryTest, WithModesRevalidates) {
  GeometrySpec wide;
  wide.limits = {-3.1, 3.1, -3.1, 3.1};
  const RobotGeometry g = RobotGeometry::Create(wide).value();
  absl::StatusOr<RobotGeometry> up =
      g.WithModes(AssemblyMode::kUp, {ElbowMode::kIn, ElbowMode::kOut});
  ASSERT_TRUE(up.ok()) << up.status();
  EXPECT_EQ(up->assembly_mode(), AssemblyMode::kUp);
  EXPECT_EQ(up->working_mode().left, ElbowMode::kIn);
  EXPECT_FALSE(
      RobotGeometry::Default()
          .WithModes(AssemblyMode::kDown, {ElbowMode::kIn, ElbowMode::kIn})
          .ok());
}

TEST(GeometryTest, OffsetsMapJointToKinematicAngles) {
  GeometrySpec spec;
  spec.theta1_offset_rad = 0.01;
  spec.theta4_offset_rad = -0.02;
  const RobotGeometry g = RobotGeometry::Create(spec).value();
  EXPECT_DOUBLE_EQ(g.Theta1FromJoint(0.5), 0.51);
  EXPECT_DOUBLE_EQ(g.Theta4FromJoint(0.5), 0.48);
}

}  // namespace
}  // namespace d2delta::core
