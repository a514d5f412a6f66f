// CalibrationOptions, ParameterSettings and the parameter names.

#include "d2delta/calibration/options.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "d2delta/calibration/parameters.h"
#include "d2delta/util/error_info.h"

namespace d2delta::calibration {
namespace {

TEST(ParametersTest, NamesRoundTrip) {
  for (const Parameter p : kAllParameters) {
    Parameter back;
    ASSERT_TRUE(ParameterFromName(ParameterName(p), &back));
    EXPECT_EQ(back, p);
    const std::string unit = ParameterUnit(p);
    EXPECT_TRUE(std::string(ParameterName(p)).find("_" + unit) !=
                std::string::npos);
  }
  Parameter p;
  EXPECT_FALSE(ParameterFromName("l7_mm", &p));
}

TEST(ParametersTest, VectorRoundTrip) {
  core::GeometrySpec g;
  g.l1_mm = 1;
  g.l2_mm = 2;
  g.l3_mm = 3;
  g.l4_mm = 4;
  g.l5_mm = 5;
  g.l6_mm = 6;
  g.theta1_offset_rad = 7;
  g.theta4_offset_rad = 8;
  const DeviceFrame f{9, 10, 11};
  const ParameterVector v = ToVector(g, f);
  for (int i = 0; i < kParameterCount; ++i) EXPECT_EQ(v[i], i + 1);
  core::GeometrySpec g2;
  DeviceFrame f2;
  FromVector(v, &g2, &f2);
  EXPECT_EQ(ToVector(g2, f2), v);
  EXPECT_EQ(g2.limits.theta1_max_rad, g.limits.theta1_max_rad);  // kept
}

TEST(ParametersTest, DefaultSettingsFreeSevenAndFixL6AndTheFrame) {
  const ParameterSettings s;
  EXPECT_EQ(s.FreeCount(), 7);
  EXPECT_FALSE(s[Parameter::kL6].free);
  EXPECT_FALSE(s[Parameter::kFrameRotation].free);
  EXPECT_TRUE(s[Parameter::kL5].free);
  ParameterSettings t;
  t.SetFrameFree(true);
  EXPECT_EQ(t.FreeCount(), 10);
  EXPECT_TRUE(s.Validate().ok());
}

TEST(ParametersTest, SettingsValidation) {
  ParameterSettings none;
  for (ParameterSetting& p : none.settings) p.free = false;
  EXPECT_EQ(util::ErrorField(none.Validate()), "parameters");
  ParameterSettings prior;
  prior[Parameter::kL2].has_prior = true;
  prior[Parameter::kL2].prior_value = 150;
  prior[Parameter::kL2].prior_sigma = 0;
  const absl::Status s = prior.Validate();
  EXPECT_EQ(util::ErrorField(s), "l2_mm.prior_sigma");
  EXPECT_NE(std::string(s.message()).find("must be finite and > 0"),
            std::string::npos);
  prior[Parameter::kL2].prior_sigma = 1;
  prior[Parameter::kL2].prior_value = NAN;
  EXPECT_EQ(util::ErrorField(prior.Validate()), "l2_mm.prior_value");
  // A prior on a fixed parameter is not validated (it is ignored).
  ParameterSettings fixed;
  fixed[Parameter::kL6].has_prior = true;
  EXPECT_TRUE(fixed.Validate().ok());
}

TEST(OptionsTest, DefaultsAreValid) {
  EXPECT_TRUE(CalibrationOptions{}.Validate().ok());
}

TEST(OptionsTest, EachRuleNamesItsField) {
  const struct {
    void (*change)(CalibrationOptions*);
    const char* field;
  } cases[] = {
      {[](CalibrationOptions* o) { o->default_sigma_mm = -1; },
       "default_sigma_mm"},
      {[](CalibrationOptions* o) { o->loss_scale = 0; }, "loss_scale"},
      {[](CalibrationOptions* o) { o->outlier_threshold = NAN; },
       "outlier_threshold"},
      {[](CalibrationOptions* o) { o->holdout_folds = 1; }, "holdout_folds"},
      {[](CalibrationOptions* o) { o->holdout_folds = -2; }, "holdout_folds"},
      {[](CalibrationOptions* o) { o->max_iterations = 0; }, "max_iterations"},
      {[](CalibrationOptions* o) { o->solver_tolerance = 0.0; },
       "solver_tolerance"},
      {[](CalibrationOptions* o) { o->solver_tolerance = 1e-3; },
       "solver_tolerance"},
      {[](CalibrationOptions* o) { o->solver_tolerance = NAN; },
       "solver_tolerance"},
      {[](CalibrationOptions* o) { o->rank_tolerance = 1.0; },
       "rank_tolerance"},
      {[](CalibrationOptions* o) { o->weak_condition_number = 0.5; },
       "weak_condition_number"},
      {[](CalibrationOptions* o) { o->nominal_frame.rotation_rad = INFINITY; },
       "nominal_frame.rotation_rad"},
      {[](CalibrationOptions* o) { o->nominal.l2_mm = -1; }, "nominal.l2_mm"},
  };
  for (const auto& c : cases) {
    CalibrationOptions o;
    c.change(&o);
    const absl::Status s = o.Validate();
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << c.field;
    EXPECT_EQ(util::ErrorField(s), c.field) << s;
  }
}

TEST(OptionsTest, SolverToleranceRule) {
  CalibrationOptions o;
  EXPECT_EQ(o.solver_tolerance, 1e-12);
  o.solver_tolerance = 1e-14;
  EXPECT_TRUE(o.Validate().ok());
  o.solver_tolerance = 9e-4;
  EXPECT_TRUE(o.Validate().ok());
  o.solver_tolerance = -1e-12;
  const absl::Status s = o.Validate();
  EXPECT_EQ(s.message(), "solver_tolerance = -1e-12 must be in (0, 1e-3)");
}

TEST(OptionsTest, LossNames) {
  for (const LossKind k :
       {LossKind::kNone, LossKind::kHuber, LossKind::kCauchy}) {
    LossKind back;
    ASSERT_TRUE(LossKindFromName(ToString(k), &back));
    EXPECT_EQ(back, k);
  }
  LossKind k;
  EXPECT_FALSE(LossKindFromName("tukey", &k));
}

}  // namespace
}  // namespace d2delta::calibration
