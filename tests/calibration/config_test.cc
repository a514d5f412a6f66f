// The d2calib configuration file (YAML or JSON).

#include "d2delta/calibration/config.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

namespace d2delta::calibration {
namespace {

TEST(ConfigTest, EmptyFileGivesDefaults) {
  const CalibrationConfig c = ParseConfig("", "empty.yaml").value();
  EXPECT_EQ(c.options.parameters.FreeCount(), 7);
  EXPECT_EQ(c.options.default_sigma_mm, 0.05);
  EXPECT_EQ(c.options.loss, LossKind::kNone);
  EXPECT_EQ(c.suggest.grid_steps, 41);
}

TEST(ConfigTest, FullYamlExample) {
  const char* text = R"(# d2calib configuration
nominal:
  l1_mm: 58.0
  l5_mm: 71.5
  theta1_offset_rad: 0.001
  limits: {theta1_min_rad: -1.5, theta1_max_rad: 0.7, theta4_min_rad: -0.7, theta4_max_rad: 1.5}
  assembly_mode: down
  working_mode: {left: out, right: out}
frame: {x_mm: 1.0, y_mm: -2.0, rotation_rad: 0.0}
free: [l1_mm, l2_mm, l3_mm, l4_mm, l5_mm, theta1_offset_rad, theta4_offset_rad, frame]
priors:
  l2_mm: {sigma: 0.5}
  frame_rotation_rad: {value: 0.01, sigma: 0.02}
sigma_mm: 0.03
loss: {type: cauchy, scale: 2}
outlier_threshold: 4
holdout_folds: 10
holdout_seed: 99
max_iterations: 50
solver_tolerance: 1e-14
rank_tolerance: 1e-7
weak_condition_number: 300
suggest: {grid_steps: 21, limit_margin_rad: 0.05, min_spacing_rad: 0.2, type1_margin_rad: 0.06, type2_margin_rad: 0.12}
)";
  const auto parsed = ParseConfig(text, "c.yaml");
  ASSERT_TRUE(parsed.ok()) << parsed.status();
  const CalibrationOptions& o = parsed->options;
  EXPECT_EQ(o.nominal.l1_mm, 58.0);
  EXPECT_EQ(o.nominal.l2_mm, 151.744);  // default kept
  EXPECT_EQ(o.nominal.l5_mm, 71.5);
  EXPECT_EQ(o.nominal.theta1_offset_rad, 0.001);
  EXPECT_EQ(o.nominal.limits.theta4_max_rad, 1.5);
  EXPECT_EQ(o.nominal_frame.y_mm, -2.0);
  EXPECT_EQ(o.parameters.FreeCount(), 10);
  EXPECT_TRUE(o.parameters[Parameter::kFrameX].free);
  EXPECT_FALSE(o.parameters[Parameter::kL6].free);
  EXPECT_TRUE(o.parameters[Parameter::kL2].has_prior);
  EXPECT_EQ(o.parameters[Parameter::kL2].prior_value, 151.744);  // nominal
  EXPECT_EQ(o.parameters[Parameter::kL2].prior_sigma, 0.5);
  EXPECT_EQ(o.parameters[Parameter::kFrameRotation].prior_value, 0.01);
  EXPECT_EQ(o.default_sigma_mm, 0.03);
  EXPECT_EQ(o.loss, LossKind::kCauchy);
  EXPECT_EQ(o.loss_scale, 2.0);
  EXPECT_EQ(o.outlier_threshold, 4.0);
  EXPECT_EQ(o.holdout_folds, 10);
  EXPECT_EQ(o.holdout_seed, 99u);
  EXPECT_EQ(o.max_iterations, 50);
  EXPECT_EQ(o.solver_tolerance, 1e-14);
  EXPECT_EQ(o.rank_tolerance, 1e-7);
  EXPECT_EQ(o.weak_condition_number, 300.0);
  EXPECT_EQ(parsed->suggest.grid_steps, 21);
  EXPECT_EQ(parsed->suggest.limit_margin_rad, 0.05);
  EXPECT_EQ(parsed->suggest.min_spacing_rad, 0.2);
  EXPECT_EQ(parsed->suggest.margins.type2_rad, 0.12);
  EXPECT_EQ(parsed->suggest.sigma_mm, 0.03);
}

TEST(ConfigTest, JsonIsReadToo) {
  const auto parsed = ParseConfig(
      "{\"free\": [\"l1_mm\", \"l4_mm\"], \"loss\": {\"type\": \"huber\"}, "
      "\"sigma_mm\": 0.1}",
      "c.json");
  ASSERT_TRUE(parsed.ok()) << parsed.status();
  EXPECT_EQ(parsed->options.parameters.FreeCount(), 2);
  EXPECT_EQ(parsed->options.loss, LossKind::kHuber);
  EXPECT_EQ(parsed->options.default_sigma_mm, 0.1);
}

TEST(ConfigTest, ErrorsNameTheLine) {
  const struct {
    const char* text;
    const char* expected;
  } cases[] = {
      {"sigma_mm: 0.05\nsigmma: 1\n", "c.yaml:2: unknown key 'sigmma'"},
      {"free: [l1_mm, l9_mm]\n", "c.yaml:1: free: unknown parameter 'l9_mm'"},
      {"priors:\n  l2_mm: {value: 150}\n",
       "c.yaml:2: priors.l2_mm needs a sigma"},
      {"priors:\n  l2_mm: {sigma: 0}\n",
       "l2_mm.prior_sigma = 0 must be finite"},
      {"loss: {type: tukey}\n",
       "c.yaml:1: loss.type must be none, huber or cauchy"},
      {"sigma_mm: abc\n", "c.yaml:1: sigma_mm = 'abc' is not a number"},
      {"holdout_folds: 1\n", "holdout_folds = 1 must be 0"},
      {"solver_tolerance: 0.01\n",
       "c.yaml: solver_tolerance = 0.01 must be in (0, 1e-3)"},
      {"nominal: {l2_mm: -1}\n", "nominal geometry"},
      {"nominal: {assembly_mode: sideways}\n",
       "assembly_mode = 'sideways' must be 'down' or 'up'"},
      {"nominal: {working_mode: {left: up}}\n", "left = 'up' must be"},
      {"frame: {z_mm: 1}\n", "unknown key 'z_mm'"},
      {"suggest: {grid_steps: 1}\n", "suggest: grid_steps = 1 must be >= 2"},
      {"free: [l1_mm\n", "c.yaml:"},
      {"- 1\n- 2\n", "the configuration must be a mapping"},
  };
  for (const auto& c : cases) {
    const auto parsed = ParseConfig(c.text, "c.yaml");
    ASSERT_FALSE(parsed.ok()) << c.text;
    EXPECT_EQ(parsed.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_NE(std::string(parsed.status().message()).find(c.expected),
              std::string::npos)
        << c.text << " -> " << parsed.status();
  }
}

TEST(ConfigTest, ReadsFiles) {
  const std::string path = ::testing::TempDir() + "/calib_config_test.yaml";
  std::ofstream(path) << "sigma_mm: 0.02\n";
  EXPECT_EQ(ReadConfigFile(path).value().options.default_sigma_mm, 0.02);
  std::remove(path.c_str());
  EXPECT_EQ(ReadConfigFile(path).status().code(), absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace d2delta::calibration
