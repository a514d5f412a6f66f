#include "d2delta/util/error_info.h"

#include <gtest/gtest.h>

#include <cmath>

#include "d2delta/core/differential.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/core/singularity.h"
#include "tests/core/test_util.h"

namespace d2delta::core {
namespace {

using testing::PaperGeometry;

TEST(ErrorInfoTest, RoundTripsReasonAndField) {
  const absl::Status s = util::WithErrorInfo(absl::OutOfRangeError("x"),
                                             "SOME_REASON", "some_field");
  EXPECT_EQ(util::ErrorReason(s), "SOME_REASON");
  EXPECT_EQ(util::ErrorField(s), "some_field");
  EXPECT_EQ(s.message(), "x");
  EXPECT_EQ(util::ErrorReason(absl::OutOfRangeError("y")), "");
  EXPECT_TRUE(util::WithErrorInfo(absl::OkStatus(), "R").ok());
}

TEST(ErrorInfoTest, FieldPrefixNamesTheWholeValueWhenNoFieldIsSet) {
  const absl::Status whole =
      util::Error(absl::OutOfRangeError("beyond reach"),
                  util::kReasonBeyondReach, {{util::kMetaLimit, "209.671"}});
  const absl::Status s = util::WithFieldPrefix(whole, "tool");
  EXPECT_EQ(util::ErrorField(s), "tool");
  EXPECT_EQ(util::ErrorReason(s), util::kReasonBeyondReach);
  EXPECT_EQ(util::ErrorMetadata(s).at(util::kMetaLimit), "209.671");
  EXPECT_EQ(s.message(), "beyond reach");
  // Nested: the path grows from the outside in.
  EXPECT_EQ(util::ErrorField(util::WithFieldPrefix(s, "move")), "move.tool");
  // No reason: not one of ours, left alone.
  EXPECT_EQ(util::ErrorField(
                util::WithFieldPrefix(absl::OutOfRangeError("x"), "tool")),
            "");
}

TEST(ErrorInfoTest, CoreErrorsCarryReasonAndField) {
  const RobotGeometry g = PaperGeometry();
  absl::Status s = ForwardKinematics(g, {NAN, 0.0}).status();
  EXPECT_EQ(util::ErrorReason(s), util::kReasonNotFinite);
  EXPECT_EQ(util::ErrorField(s), "theta1_rad");

  s = CheckJointLimits(g, {0.0, 2.0});
  EXPECT_EQ(util::ErrorReason(s), util::kReasonJointLimit);
  EXPECT_EQ(util::ErrorField(s), "theta4_rad");

  const ToolPoint beyond = ForwardKinematics(g, {1.0, 0.0}).value().tool;
  s = InverseKinematics(g, beyond).status();
  EXPECT_EQ(util::ErrorReason(s), util::kReasonJointLimit);
  EXPECT_EQ(util::ErrorField(s), "theta1_rad");

  s = InverseKinematics(g, {0.0, -400.0}).status();
  EXPECT_EQ(util::ErrorReason(s), util::kReasonBeyondReach);

  GeometrySpec spec;
  spec.l2_mm = -3.0;
  s = RobotGeometry::Create(spec).status();
  EXPECT_EQ(util::ErrorReason(s), util::kReasonInvalidValue);
  EXPECT_EQ(util::ErrorField(s), "l2_mm");

  spec = GeometrySpec{};
  spec.limits.theta4_min_rad = 3.0;
  s = RobotGeometry::Create(spec).status();
  EXPECT_EQ(util::ErrorField(s), "theta4_min_rad");

  SingularityMargins m;
  m.type2_rad = -1.0;
  EXPECT_EQ(util::ErrorField(m.Validate()), "type2_rad");
}

}  // namespace
}  // namespace d2delta::core
