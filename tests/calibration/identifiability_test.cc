// Identifiability: exact degeneracies are named and fail the fit; weak
// combinations are named; priors resolve what the data cannot.

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "calib_test_util.h"
#include "d2delta/calibration/calibrate.h"

namespace d2delta::calibration {
namespace {

using testing::Random;

double Coefficient(const Combination& c, Parameter p) {
  for (const auto& t : c.terms) {
    if (t.first == p) return t.second;
  }
  return 0.0;
}

class IdentifiabilityTest : public ::testing::Test {
 protected:
  void SetUp() override {
    Random rng(11);
    truth_ = testing::PerturbedRobot(&rng);
    samples_ = testing::SyntheticSamples(truth_, frame_, 30, 0.05, &rng);
  }
  core::GeometrySpec truth_;
  DeviceFrame frame_{2.0, -1.5, 0.01};
  std::vector<Sample> samples_;
};

// Only L5 - L6 enters the tool position: with both free the Jacobian has an
// exact null direction (L5 and L6 moved together), named in the report.
TEST_F(IdentifiabilityTest, FreeingBothL5AndL6IsNotIdentifiable) {
  CalibrationOptions o;
  o.parameters[Parameter::kL6].free = true;
  o.parameters.SetFrameFree(true);
  const CalibrationReport r = Calibrate(samples_, o).value();
  EXPECT_EQ(r.verdict, Verdict::kNotIdentifiable);
  EXPECT_FALSE(r.identifiability.identifiable);
  EXPECT_EQ(r.identifiability.rank, 10);
  ASSERT_EQ(r.identifiability.not_identifiable.size(), 1u);
  const Combination& c = r.identifiability.not_identifiable[0];
  EXPECT_LT(c.relative, 1e-12);
  EXPECT_NEAR(Coefficient(c, Parameter::kL5), M_SQRT1_2, 1e-6);
  EXPECT_NEAR(Coefficient(c, Parameter::kL6), M_SQRT1_2, 1e-6);
  EXPECT_EQ(c.terms.size(), 2u) << ToString(c);
  EXPECT_FALSE(r.covariance_available);
  EXPECT_TRUE(std::isnan(r.estimate(Parameter::kL5).std_dev));
  const std::string text = ReportToText(r);
  EXPECT_NE(text.find("NOT IDENTIFIABLE: 0.707 l5_mm + 0.707 l6_mm"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("L5 and L6 are both free"), std::string::npos);
  // The observable difference is still right.
  EXPECT_NEAR(
      r.estimate(Parameter::kL5).value - r.estimate(Parameter::kL6).value,
      truth_.l5_mm - truth_.l6_mm, 0.5);
}

// The default keeps L6 fixed: identifiable, and the report says why.
TEST_F(IdentifiabilityTest, DefaultFixesL6AndSaysSo) {
  CalibrationOptions o;
  o.parameters.SetFrameFree(true);
  const CalibrationReport r = Calibrate(samples_, o).value();
  EXPECT_EQ(r.verdict, Verdict::kOk);
  EXPECT_FALSE(r.estimate(Parameter::kL6).free);
  const std::string text = ReportToText(r);
  EXPECT_NE(text.find("L6 is fixed at its nominal 40.0000 mm: L5 and L6 are "
                      "not separately identifiable"),
            std::string::npos)
      << text;
}

// A prior on L6 resolves the degeneracy: identifiable with data + prior, and
// the data-only analysis names what only the prior determines.
TEST_F(IdentifiabilityTest, APriorResolvesWhatTheDataCannot) {
  CalibrationOptions o;
  o.parameters[Parameter::kL6].free = true;
  o.parameters[Parameter::kL6].has_prior = true;
  o.parameters[Parameter::kL6].prior_value = 40.0;
  o.parameters[Parameter::kL6].prior_sigma = 0.01;
  o.parameters.SetFrameFree(true);
  const CalibrationReport r = Calibrate(samples_, o).value();
  EXPECT_TRUE(r.identifiability.identifiable);
  EXPECT_TRUE(r.identifiability.has_priors);
  EXPECT_EQ(r.identifiability.data_rank, 10);
  ASSERT_EQ(r.identifiability.data_not_identifiable.size(), 1u);
  EXPECT_NEAR(
      Coefficient(r.identifiability.data_not_identifiable[0], Parameter::kL5),
      M_SQRT1_2, 1e-6);
  EXPECT_EQ(r.prior_count, 1);
  // L6's uncertainty is its prior's; L5 follows it.
  EXPECT_NEAR(r.estimate(Parameter::kL6).std_dev, 0.01, 1e-4);
  EXPECT_GT(r.estimate(Parameter::kL5).std_dev, 0.01);
  EXPECT_NE(ReportToText(r).find("only the prior determines"),
            std::string::npos);
}

// The device frame's rotation is nearly a common change of both offsets
// (exactly so only if L5 = L6): freeing it with the offsets is identifiable
// in principle but weak. The report names the combination, the condition
// number rises several-fold and the offsets' standard deviations grow.
TEST_F(IdentifiabilityTest, DeviceFrameWithOffsetsIsFlaggedWeak) {
  CalibrationOptions fixed_frame;
  Random rng(12);
  const std::vector<Sample> robot_frame =
      testing::SyntheticSamples(truth_, {}, 30, 0.05, &rng);
  const CalibrationReport a = Calibrate(robot_frame, fixed_frame).value();
  EXPECT_EQ(a.verdict, Verdict::kOk);
  EXPECT_TRUE(a.identifiability.weak.empty());

  CalibrationOptions free_frame;
  free_frame.parameters.SetFrameFree(true);
  const CalibrationReport b = Calibrate(samples_, free_frame).value();
  EXPECT_TRUE(b.identifiability.identifiable);
  EXPECT_GT(b.identifiability.condition_number,
            3.0 * a.identifiability.condition_number);
  ASSERT_FALSE(b.identifiability.weak.empty()) << ReportToText(b);
  const Combination& c = b.identifiability.weak[0];
  EXPECT_EQ(c.terms[0].first, Parameter::kFrameRotation) << ToString(c);
  EXPECT_LT(Coefficient(c, Parameter::kTheta1Offset), -0.2) << ToString(c);
  EXPECT_LT(Coefficient(c, Parameter::kTheta4Offset), -0.2) << ToString(c);
  for (const Parameter p :
       {Parameter::kTheta1Offset, Parameter::kTheta4Offset}) {
    EXPECT_GT(b.estimate(p).std_dev, 2.5 * a.estimate(p).std_dev)
        << ParameterName(p);
  }
  const std::string text = ReportToText(b);
  EXPECT_NE(text.find("weakly identifiable: "), std::string::npos) << text;
  EXPECT_NE(text.find("nearly interchangeable"), std::string::npos);
  // Still within its (large) uncertainty of the truth.
  EXPECT_LT(std::fabs(b.estimate(Parameter::kFrameRotation).value - 0.01),
            4 * b.estimate(Parameter::kFrameRotation).std_dev);
}

// Poses all at one place determine only two directions.
TEST_F(IdentifiabilityTest, RepeatedPoseHasRankTwo) {
  std::vector<Sample> same(10, samples_[0]);
  Random rng(3);
  for (Sample& s : same) {
    s.measured.x_mm += rng.Normal(0.05);
    s.measured.y_mm += rng.Normal(0.05);
  }
  const CalibrationReport r = Calibrate(same, CalibrationOptions{}).value();
  EXPECT_EQ(r.verdict, Verdict::kNotIdentifiable);
  EXPECT_EQ(r.identifiability.rank, 2);
  EXPECT_EQ(r.identifiability.not_identifiable.size(), 5u);
}

}  // namespace
}  // namespace d2delta::calibration
