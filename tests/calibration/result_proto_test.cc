// The calibration result's one schema, d2delta.v1.CalibrationResult: the
// JSON a report made by hand becomes, read back by a JSON parser that knows
// nothing of the schema (google.protobuf.Struct) and checked key by key
// against values worked out by hand; the message's round trip; the
// reader's errors; a file written by d2calib before issue 16.

#include "d2delta/calibration/result_proto.h"

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "calib_test_util.h"
#include "d2delta/calibration/calibrate.h"
#include "d2delta/calibration/result_json.h"
#include "report_compare.h"

namespace d2delta::calibration {
namespace {

namespace pb = google::protobuf;
using testing::ExpectSameReport;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A report of 3 samples for 2 free parameters (l1_mm, theta1_offset_rad)
// plus a prior: 7 residuals, as if the fit had 0 degrees of freedom.
CalibrationReport HandMadeReport() {
  CalibrationReport r;
  r.verdict = Verdict::kLowRedundancy;
  r.sample_count = 3;
  r.default_sigma_mm = 0.05;
  r.loss = LossKind::kHuber;
  r.loss_scale = 2.0;
  r.outlier_threshold = 3.5;
  r.rank_tolerance = 1e-6;
  r.weak_condition_number = 100.0;
  for (const Parameter p : kAllParameters) {
    ParameterEstimate e;
    e.parameter = p;
    e.free = p == Parameter::kL1 || p == Parameter::kTheta1Offset;
    e.start = Index(p);
    e.value = e.free ? Index(p) + 0.5 : Index(p);
    e.std_dev = e.free ? 0.25 : kNaN;
    r.parameters.push_back(e);
  }
  r.parameters[0].has_prior = true;
  r.parameters[0].prior_value = 57.9;
  r.parameters[0].prior_sigma = 0.5;
  r.parameters[5].has_prior = true;  // l6_mm, fixed
  r.parameters[5].prior_value = 40.0;
  r.parameters[5].prior_sigma = 1.0;
  r.parameters[5].prior_ignored = true;
  r.calibrated.l1_mm = 0.5;
  r.calibrated.assembly_mode = core::AssemblyMode::kUp;
  r.calibrated.working_mode.right = core::ElbowMode::kIn;
  r.frame = {1.5, -2.0, 0.01};
  r.calibrated_valid = false;
  r.calibrated_error = "l1_mm = 0.5 is too short";
  r.covariance_available = true;
  r.free_parameters = {Parameter::kL1, Parameter::kTheta1Offset};
  r.covariance = {{0.0625, 0.01}, {0.01, 0.0625}};
  r.correlation = {{1.0, 0.16}, {0.16, 1.0}};
  IdentifiabilityReport& id = r.identifiability;
  id.columns = r.free_parameters;
  id.column_norms = {10.0, 200.0};
  id.singular_values = {2.0, 0.5};
  id.condition_number = 4.0;
  id.rank = 2;
  id.identifiable = true;
  Combination weak;
  weak.singular_value = 0.5;
  weak.relative = 0.25;
  weak.terms = {{Parameter::kTheta1Offset, 0.8}, {Parameter::kL1, -0.6}};
  id.weak = {weak};
  id.has_priors = true;
  id.data_rank = 1;
  Combination only_prior;
  only_prior.singular_value = 1e-9;
  only_prior.relative = 5e-10;
  only_prior.terms = {{Parameter::kL1, 1.0}};
  id.data_not_identifiable = {only_prior};
  r.residual_count = 6;
  r.prior_count = 1;
  r.free_count = 2;
  r.degrees_of_freedom = 0;  // not what 6 + 1 - 2 gives: read, not derived
  r.chi_square = 2.0;
  r.reduced_chi_square = kNaN;
  r.reduced_chi_square_low = kNaN;
  r.reduced_chi_square_high = kNaN;
  r.before = {3, 0.1, 0.2, 1, 2.0};
  r.after = {3, 0.01, 0.02, 2, 0.2};
  r.after_inliers = {2, 0.005, 0.01, 0, 0.1};
  r.residuals = {{0, 2, 0.001, -0.002, 0.05, 0.0447, false},
                 {1, 3, 0.0, 0.0, 0.08, 0.0, false},
                 {2, 4, 0.02, 0.0, 0.005, 4.0, true}};
  r.outliers = {2};
  r.holdout.note = "not requested (holdout_folds = 0)";
  r.solver.converged = true;
  r.solver.usable = true;
  r.solver.termination = "CONVERGENCE";
  r.solver.message = "Function tolerance reached.";
  r.solver.iterations = 5;
  r.solver.successful_iterations = 4;
  r.solver.time_s = 1.25;
  r.solver.initial_cost = 13.0;
  r.solver.final_cost = 0.5;
  r.solver.stages = 2;
  r.notes = {"a note", "another"};
  return r;
}

pb::Struct ParseGenerically(const std::string& json) {
  pb::Struct s;
  EXPECT_TRUE(pb::util::JsonStringToMessage(json, &s).ok()) << json;
  return s;
}

const pb::Value& At(const pb::Struct& s, const std::string& key) {
  static const pb::Value kMissing;
  const auto it = s.fields().find(key);
  EXPECT_NE(it, s.fields().end()) << key;
  return it == s.fields().end() ? kMissing : it->second;
}

std::vector<double> Numbers(const pb::Value& v) {
  std::vector<double> out;
  for (const pb::Value& e : v.list_value().values()) {
    out.push_back(e.number_value());
  }
  return out;
}

TEST(ResultJsonTest, AReportMadeByHandHasTheKeysAndValuesOfTheSchema) {
  const std::string json = ReportToJson(HandMadeReport());
  ASSERT_EQ(json.back(), '\n');
  const pb::Struct root = ParseGenerically(json);

  // Every field of the message, under its .proto name.
  std::set<std::string> keys;
  for (const auto& [key, value] : root.fields()) keys.insert(key);
  EXPECT_EQ(keys, (std::set<std::string>{
                      "format",
                      "verdict",
                      "inputs",
                      "calibrated_geometry",
                      "device_frame",
                      "calibrated_valid",
                      "calibrated_error",
                      "parameters",
                      "correlation",
                      "covariance",
                      "before",
                      "after",
                      "after_inliers",
                      "holdout_validation",  // "holdout": unset, not run
                      "outliers",
                      "sample_residuals",
                      "condition_number",
                      "not_identifiable",
                      "weakly_identifiable",
                      "identifiability",
                      "degrees_of_freedom",
                      "reduced_chi_square",
                      "statistics",
                      "converged",
                      "solver_message",
                      "iterations",
                      "solve_duration",
                      "solver",
                      "notes",
                      "report_text",
                      "report_json",
                  }));

  EXPECT_EQ(At(root, "format").string_value(), "d2delta-calibration-result-2");
  EXPECT_EQ(At(root, "verdict").string_value(), "VERDICT_LOW_REDUNDANCY");
  const pb::Struct& inputs = At(root, "inputs").struct_value();
  EXPECT_EQ(At(inputs, "sample_count").number_value(), 3);
  EXPECT_EQ(At(inputs, "default_sigma_mm").number_value(), 0.05);
  EXPECT_EQ(At(inputs, "loss").string_value(), "CALIBRATION_LOSS_HUBER");
  EXPECT_EQ(At(inputs, "loss_scale").number_value(), 2.0);
  EXPECT_EQ(At(inputs, "rank_tolerance").number_value(), 1e-6);

  const pb::Struct& g = At(root, "calibrated_geometry").struct_value();
  EXPECT_EQ(At(g, "l1_mm").number_value(), 0.5);
  EXPECT_EQ(At(g, "l2_mm").number_value(), 151.744);
  EXPECT_EQ(At(g, "theta1_offset_rad").number_value(), 0.0);
  EXPECT_EQ(At(At(g, "limits").struct_value(), "theta4_max_rad").number_value(),
            core::GeometrySpec().limits.theta4_max_rad);
  EXPECT_EQ(At(g, "assembly_mode").string_value(), "ASSEMBLY_MODE_UP");
  const pb::Struct& wm = At(g, "working_mode").struct_value();
  EXPECT_EQ(At(wm, "left").string_value(), "ELBOW_MODE_OUT");
  EXPECT_EQ(At(wm, "right").string_value(), "ELBOW_MODE_IN");
  const pb::Struct& frame = At(root, "device_frame").struct_value();
  EXPECT_EQ(At(frame, "x_mm").number_value(), 1.5);
  EXPECT_EQ(At(frame, "y_mm").number_value(), -2.0);
  EXPECT_EQ(At(frame, "rotation_rad").number_value(), 0.01);
  EXPECT_FALSE(At(root, "calibrated_valid").bool_value());
  EXPECT_EQ(At(root, "calibrated_error").string_value(),
            "l1_mm = 0.5 is too short");

  const auto& params = At(root, "parameters").list_value().values();
  ASSERT_EQ(params.size(), 11);
  const pb::Struct& l1 = params[0].struct_value();
  EXPECT_EQ(At(l1, "name").string_value(), "l1_mm");
  EXPECT_TRUE(At(l1, "free").bool_value());
  EXPECT_EQ(At(l1, "start_value").number_value(), 0.0);
  EXPECT_EQ(At(l1, "value").number_value(), 0.5);
  EXPECT_EQ(At(l1, "std_dev").number_value(), 0.25);
  EXPECT_EQ(At(At(l1, "prior").struct_value(), "value").number_value(), 57.9);
  EXPECT_EQ(At(At(l1, "prior").struct_value(), "sigma").number_value(), 0.5);
  EXPECT_FALSE(At(l1, "prior_ignored").bool_value());
  const pb::Struct& l2 = params[1].struct_value();
  EXPECT_EQ(l2.fields().count("prior"), 0u);  // none
  const pb::Struct& l6 = params[5].struct_value();
  EXPECT_EQ(At(l6, "name").string_value(), "l6_mm");
  EXPECT_FALSE(At(l6, "free").bool_value());
  EXPECT_EQ(At(l6, "value").number_value(), 5.0);
  EXPECT_EQ(l6.fields().count("std_dev"), 0u);  // NaN: unset
  EXPECT_TRUE(At(l6, "prior_ignored").bool_value());
  EXPECT_EQ(At(params[10].struct_value(), "name").string_value(),
            "frame_rotation_rad");

  EXPECT_EQ(Numbers(At(root, "correlation")),
            (std::vector<double>{1.0, 0.16, 0.16, 1.0}));
  const pb::Struct& cov = At(root, "covariance").struct_value();
  EXPECT_TRUE(At(cov, "available").bool_value());
  ASSERT_EQ(At(cov, "parameters").list_value().values_size(), 2);
  EXPECT_EQ(At(cov, "parameters").list_value().values(1).string_value(),
            "theta1_offset_rad");
  EXPECT_EQ(Numbers(At(cov, "values")),
            (std::vector<double>{0.0625, 0.01, 0.01, 0.0625}));

  const pb::Struct& before = At(root, "before").struct_value();
  EXPECT_EQ(At(before, "count").number_value(), 3);
  EXPECT_EQ(At(before, "max_sample").number_value(), 1);
  EXPECT_EQ(At(before, "normalised_rms").number_value(), 2.0);
  EXPECT_EQ(
      At(At(root, "after_inliers").struct_value(), "count").number_value(), 2);
  const pb::Struct& hv = At(root, "holdout_validation").struct_value();
  EXPECT_FALSE(At(hv, "performed").bool_value());
  EXPECT_EQ(At(hv, "note").string_value(), "not requested (holdout_folds = 0)");
  EXPECT_EQ(Numbers(At(root, "outliers")), (std::vector<double>{2}));
  const auto& samples = At(root, "sample_residuals").list_value().values();
  ASSERT_EQ(samples.size(), 3);
  EXPECT_EQ(At(samples[2].struct_value(), "line").number_value(), 4);
  EXPECT_EQ(At(samples[2].struct_value(), "dx_mm").number_value(), 0.02);
  EXPECT_EQ(At(samples[2].struct_value(), "sigma_mm").number_value(), 0.005);
  EXPECT_TRUE(At(samples[2].struct_value(), "outlier").bool_value());

  EXPECT_EQ(At(root, "condition_number").number_value(), 4.0);
  EXPECT_EQ(At(root, "not_identifiable").list_value().values_size(), 0);
  ASSERT_EQ(At(root, "weakly_identifiable").list_value().values_size(), 1);
  EXPECT_EQ(
      At(root, "weakly_identifiable").list_value().values(0).string_value(),
      "0.800 theta1_offset_rad - 0.600 l1_mm");
  const pb::Struct& idn = At(root, "identifiability").struct_value();
  EXPECT_EQ(Numbers(At(idn, "singular_values")),
            (std::vector<double>{2.0, 0.5}));
  EXPECT_EQ(At(idn, "rank").number_value(), 2);
  EXPECT_EQ(At(idn, "data_rank").number_value(), 1);
  const pb::Struct& w = At(idn, "weak").list_value().values(0).struct_value();
  EXPECT_EQ(At(w, "relative").number_value(), 0.25);
  const pb::Struct& term = At(w, "terms").list_value().values(1).struct_value();
  EXPECT_EQ(At(term, "parameter").string_value(), "l1_mm");
  EXPECT_EQ(At(term, "coefficient").number_value(), -0.6);
  EXPECT_EQ(At(idn, "data_not_identifiable").list_value().values_size(), 1);

  EXPECT_EQ(At(root, "degrees_of_freedom").number_value(), 0);
  EXPECT_EQ(At(root, "reduced_chi_square").number_value(), 0);  // NaN: 0
  const pb::Struct& st = At(root, "statistics").struct_value();
  EXPECT_EQ(At(st, "residual_count").number_value(), 6);
  EXPECT_EQ(At(st, "prior_count").number_value(), 1);
  EXPECT_EQ(At(st, "chi_square").number_value(), 2.0);
  EXPECT_EQ(At(st, "reduced_chi_square_low").string_value(), "NaN");

  EXPECT_TRUE(At(root, "converged").bool_value());
  EXPECT_EQ(At(root, "solver_message").string_value(),
            "Function tolerance reached.");
  EXPECT_EQ(At(root, "iterations").number_value(), 5);
  EXPECT_EQ(At(root, "solve_duration").string_value(), "1.250s");
  const pb::Struct& so = At(root, "solver").struct_value();
  EXPECT_EQ(At(so, "termination").string_value(), "CONVERGENCE");
  EXPECT_EQ(At(so, "successful_iterations").number_value(), 4);
  EXPECT_EQ(At(so, "final_cost").number_value(), 0.5);
  EXPECT_EQ(At(so, "stages").number_value(), 2);
  EXPECT_EQ(At(root, "notes").list_value().values(1).string_value(), "another");
  EXPECT_EQ(At(root, "report_text").string_value(), "");

  // And back: the same report.
  const absl::StatusOr<CalibrationReport> back =
      ReportFromJson(json, "hand.json");
  ASSERT_TRUE(back.ok()) << back.status();
  ExpectSameReport(HandMadeReport(), *back);
}

TEST(ResultJsonTest, NotFiniteNumbersAreNaNAndInfinity) {
  CalibrationReport r = HandMadeReport();
  r.identifiability.condition_number = std::numeric_limits<double>::infinity();
  r.correlation[0][1] = kNaN;
  const std::string json = ReportToJson(r);
  const pb::Struct root = ParseGenerically(json);
  EXPECT_EQ(At(root, "condition_number").string_value(), "Infinity");
  EXPECT_EQ(At(root, "correlation").list_value().values(1).string_value(),
            "NaN");
  const absl::StatusOr<CalibrationReport> back = ReportFromJson(json, "x");
  ASSERT_TRUE(back.ok()) << back.status();
  ExpectSameReport(r, *back);
}

TEST(ResultProtoTest, AMessageOfAFitComesBackUnchanged) {
  testing::Random rng(21);
  std::vector<Sample> samples = testing::SyntheticSamples(
      testing::PerturbedRobot(&rng), {}, 25, 0.05, &rng);
  samples[4].measured.y_mm -= 1.0;  // an outlier
  CalibrationOptions o;
  o.loss = LossKind::kCauchy;
  o.holdout_folds = 3;
  const CalibrationReport report = Calibrate(samples, o).value();
  const v1::CalibrationResult m = ToProto(report);
  EXPECT_TRUE(m.has_holdout());
  EXPECT_EQ(m.sample_residuals_size(), 25);
  EXPECT_EQ(ToProto(report, false).sample_residuals_size(), 0);  // BASIC
  const absl::StatusOr<CalibrationReport> r = FromProto(m);
  ASSERT_TRUE(r.ok()) << r.status();
  std::string diff;
  pb::util::MessageDifferencer d;
  d.ReportDifferencesToString(&diff);
  EXPECT_TRUE(d.Compare(m, ToProto(*r))) << diff;
  // Through the JSON too.
  const absl::StatusOr<v1::CalibrationResult> read =
      ResultFromJson(ResultToJson(m), "m.json");
  ASSERT_TRUE(read.ok()) << read.status();
  EXPECT_TRUE(d.Compare(m, *read)) << diff;
}

TEST(ResultJsonTest, RejectsWhatIsNotAResult) {
  const auto message = [](const absl::Status& s) {
    return std::string(s.message());
  };
  absl::StatusOr<v1::CalibrationResult> r = ResultFromJson("{}", "x.json");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(message(r.status()),
            "x.json: not a calibration result (format '', expected "
            "'d2delta-calibration-result-2')");
  EXPECT_FALSE(ResultFromJson("{\"format\": \"other\"}", "x.json").ok());
  EXPECT_FALSE(ResultFromJson("[1, 2]", "x.json").ok());
  EXPECT_FALSE(ResultFromJson("not json", "x.json").ok());
  // A d2delta.v1.Geometry is not a result.
  r = ResultFromJson("{\"l1_mm\": 57.9}", "g.json");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(message(r.status()).find("g.json: not a calibration result"),
            std::string::npos)
      << r.status();

  const std::string good = ReportToJson(HandMadeReport());
  std::string bad = good;
  bad.replace(bad.find("\"VERDICT_LOW_REDUNDANCY\""), 24, "\"VERDICT_MEH\"");
  r = ResultFromJson(bad, "x.json");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(message(r.status()).find("verdict"), std::string::npos)
      << r.status();
  bad = good;
  bad.replace(bad.find("\"calibrated_valid\""), 18, "\"calibrated_vaild\"");
  EXPECT_FALSE(ResultFromJson(bad, "x.json").ok());  // unknown key

  // Messages ToProto cannot have made.
  const v1::CalibrationResult m = ToProto(HandMadeReport());
  v1::CalibrationResult w = m;
  w.mutable_parameters(3)->set_name("l9_mm");
  EXPECT_EQ(message(FromProto(w).status()),
            "parameters[3].name: 'l9_mm' is not a parameter");
  w = m;
  w.mutable_parameters(3)->set_name("l5_mm");
  EXPECT_EQ(message(FromProto(w).status()),
            "parameters[3].name: 'l5_mm' out of order (expected 'l4_mm')");
  w = m;
  w.mutable_parameters()->RemoveLast();
  EXPECT_EQ(message(FromProto(w).status()),
            "parameters: 10 parameters, expected 11");
  w = m;
  w.mutable_covariance()->mutable_values()->RemoveLast();
  EXPECT_EQ(message(FromProto(w).status()),
            "covariance.values: holds 3 numbers, expected 2 x 2 "
            "(covariance.parameters)");
  w = m;
  w.clear_verdict();
  EXPECT_EQ(message(FromProto(w).status()),
            "verdict: VERDICT_UNSPECIFIED is not a verdict of a fit");
  w = m;
  w.mutable_identifiability()->mutable_weak(0)->mutable_terms(0)->set_parameter(
      "x");
  EXPECT_EQ(message(FromProto(w).status()),
            "identifiability.weak[0].terms[0].parameter: 'x' is not a "
            "parameter");
  w = m;
  w.clear_format();
  EXPECT_FALSE(FromProto(w).ok());
  EXPECT_EQ(message(ReportFromJson(ResultToJson(w), "y.json").status()),
            "y.json: not a calibration result (format '', expected "
            "'d2delta-calibration-result-2')");
}

std::string ReadFixture(const std::string& name) {
  std::ifstream in(std::string(D2DELTA_CALIBRATION_TEST_DATA) + "/" + name);
  EXPECT_TRUE(in.good()) << name;
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// tests/calibration/data/result_format1.json was written by d2calib at
// commit 2d50f65 (before issue 16): `d2calib simulate --random 8 --truth
// fit2.yaml --sigma 0.05 --seed 3`, then `d2calib fit` with fit2.yaml =
// {frame: {x_mm: 1.5, y_mm: -2.0, rotation_rad: 0.01}, priors: {l2_mm:
// {sigma: 0.5}}, holdout_folds: 2}. The values below are copied from it.
TEST(ResultJsonTest, AFileOfTheFormatBeforeIssue16GivesItsGeometry) {
  const std::string text = ReadFixture("result_format1.json");
  ASSERT_NE(text.find("\"format\": \"d2delta-calibration-report-1\""),
            std::string::npos);
  const absl::StatusOr<v1::CalibrationResult> r =
      ResultFromJson(text, "old.json");
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(IsLegacyResult(*r));
  const v1::Geometry& g = r->calibrated_geometry();
  EXPECT_EQ(g.l1_mm(), 57.89149031809629);
  EXPECT_EQ(g.l2_mm(), 151.7516256334384);
  EXPECT_EQ(g.l3_mm(), 151.85461757365354);
  EXPECT_EQ(g.l4_mm(), 57.841064056392014);
  EXPECT_EQ(g.l5_mm(), 71.07867070612511);
  EXPECT_EQ(g.l6_mm(), 40.0);
  EXPECT_EQ(g.theta1_offset_rad(), 0.0005285369054222222);
  EXPECT_EQ(g.theta4_offset_rad(), -0.0024822601883702626);
  EXPECT_EQ(g.limits().theta1_min_rad(), -1.5707963267948966);
  EXPECT_EQ(g.limits().theta4_max_rad(), 1.5707963267948966);
  // Its modes were words ("down", "out"): not read.
  EXPECT_EQ(g.assembly_mode(), v1::ASSEMBLY_MODE_UNSPECIFIED);
  EXPECT_FALSE(g.has_working_mode());
  EXPECT_EQ(r->device_frame().x_mm(), 1.5);
  EXPECT_EQ(r->device_frame().y_mm(), -2.0);
  EXPECT_EQ(r->device_frame().rotation_rad(), 0.01);
  // Nothing else is taken from it.
  EXPECT_EQ(r->verdict(), v1::CalibrationResult::VERDICT_UNSPECIFIED);
  EXPECT_EQ(r->parameters_size(), 0);
  EXPECT_TRUE(r->notes().empty());

  // The geometry merges over a nominal one, keeping the nominal's modes.
  core::GeometrySpec spec;
  spec.assembly_mode = core::AssemblyMode::kUp;
  MergeProto(g, &spec);
  EXPECT_EQ(spec.l3_mm, 151.85461757365354);
  EXPECT_EQ(spec.theta4_offset_rad, -0.0024822601883702626);
  EXPECT_EQ(spec.assembly_mode, core::AssemblyMode::kUp);

  // The whole report is not in it.
  const absl::StatusOr<CalibrationReport> report =
      ReportFromJson(text, "old.json");
  ASSERT_FALSE(report.ok());
  EXPECT_NE(std::string(report.status().message())
                .find("old.json: a result file of d2calib before issue 16 "
                      "(format 'd2delta-calibration-report-1')"),
            std::string::npos)
      << report.status();
}

}  // namespace
}  // namespace d2delta::calibration
