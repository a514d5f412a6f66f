#include "d2delta/core/frames.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "d2delta/util/error_info.h"

namespace d2delta::core {
namespace {

using ::testing::HasSubstr;

// A quarter turn, worked by hand: the frame's x axis is the robot's +y, its
// y axis the robot's -x.
TEST(WorkFrameTest, AQuarterTurnMapsTheAxesByHand) {
  const WorkFrame f{10.0, -150.0, M_PI / 2};
  const Point2Mm x = f.ToRobot({1.0, 0.0});
  EXPECT_NEAR(x.x_mm, 10.0, 1e-12);
  EXPECT_NEAR(x.y_mm, -149.0, 1e-12);
  const Point2Mm y = f.ToRobot({0.0, 1.0});
  EXPECT_NEAR(y.x_mm, 9.0, 1e-12);
  EXPECT_NEAR(y.y_mm, -150.0, 1e-12);
  const Point2Mm v = f.VectorToRobot({2.0, 0.0});  // no translation
  EXPECT_NEAR(v.x_mm, 0.0, 1e-12);
  EXPECT_NEAR(v.y_mm, 2.0, 1e-12);
}

// Round trips and invariants over random frames and points: distances are
// kept (a rigid motion), FromRobot inverts ToRobot, and the TCP helpers
// invert each other.
TEST(WorkFrameTest, TransformsRoundTripAndKeepDistances) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> mm(-500.0, 500.0);
  std::uniform_real_distribution<double> angle(-2 * M_PI, 2 * M_PI);
  for (int i = 0; i < 2000; ++i) {
    const WorkFrame f{mm(rng), mm(rng), angle(rng)};
    const ToolOffset t{mm(rng) / 10, mm(rng) / 10};
    const Point2Mm p{mm(rng), mm(rng)}, q{mm(rng), mm(rng)};
    const Point2Mm back = f.FromRobot(f.ToRobot(p));
    ASSERT_NEAR(back.x_mm, p.x_mm, 1e-9);
    ASSERT_NEAR(back.y_mm, p.y_mm, 1e-9);
    ASSERT_NEAR(Norm(f.ToRobot(p) - f.ToRobot(q)), Norm(p - q), 1e-9);
    const Point2Mm vb = f.VectorFromRobot(f.VectorToRobot(p));
    ASSERT_NEAR(vb.x_mm, p.x_mm, 1e-9);
    // Orientation kept: a counter-clockwise arc stays counter-clockwise.
    ASSERT_GT(Cross(f.VectorToRobot({1, 0}), f.VectorToRobot({0, 1})), 0.0);
    const ToolPoint o = ToolPointForTcp(f, t, p);
    const Point2Mm tcp = TcpInFrame(f, t, o);
    ASSERT_NEAR(tcp.x_mm, p.x_mm, 1e-9);
    ASSERT_NEAR(tcp.y_mm, p.y_mm, 1e-9);
    // The TCP is o plus the offset, in the robot frame.
    const Point2Mm tcp_robot = f.ToRobot(p);
    ASSERT_NEAR(tcp_robot.x_mm - o.x_mm, t.x_mm, 1e-9);
    ASSERT_NEAR(tcp_robot.y_mm - o.y_mm, t.y_mm, 1e-9);
  }
}

TEST(WorkFrameTest, ValidationNamesTheFieldAndRule) {
  WorkFrame f;
  f.rotation_rad = NAN;
  absl::Status s = f.Validate("frame");
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(), "frame.rotation_rad = nan must be finite");
  EXPECT_EQ(util::ErrorField(s), "frame.rotation_rad");
  f.rotation_rad = 7.0;
  s = f.Validate("frame");
  EXPECT_THAT(std::string(s.message()),
              HasSubstr("frame.rotation_rad = 7 must be within"));
  const WorkFrame near_turn{1, 2, -6.28};
  EXPECT_TRUE(near_turn.Validate("frame").ok());
  const ToolOffset too_long{2000, 0}, infinite{0, INFINITY}, fine{30, -12.5};
  EXPECT_EQ(too_long.Validate("tool_offset").code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(infinite.Validate("tool_offset").message(),
            "tool_offset.y_mm = inf must be finite");
  EXPECT_TRUE(fine.Validate("tool_offset").ok());
}

TEST(CellNameTest, AcceptsTheRuleAndNamesTheBreach) {
  for (const char* good : {"a", "pick-1", "place_2", "fixture-a0"}) {
    EXPECT_TRUE(ValidateCellName("point_id", good).ok()) << good;
  }
  struct Case {
    std::string name;
    const char* why;
  };
  for (const Case& c :
       {Case{"", "is empty"}, Case{"1st", "does not start with a letter"},
        Case{"Pick", "does not start with a letter"},
        Case{"pick 1", "has a character outside the rule"},
        Case{"pick/1", "has a character outside the rule"},
        Case{std::string(64, 'a'), "is too long"}}) {
    const absl::Status s = ValidateCellName("point_id", c.name);
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << c.name;
    EXPECT_THAT(std::string(s.message()), HasSubstr(c.why)) << c.name;
    EXPECT_THAT(std::string(s.message()), HasSubstr("point_id = \""));
  }
}

}  // namespace
}  // namespace d2delta::core
