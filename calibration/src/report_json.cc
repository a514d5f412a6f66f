// The report as JSON and back (docs/calibration.md, "The result file").

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "d2delta/calibration/report.h"
#include "d2delta/util/error_info.h"
#include "geometry_io.h"
#include "json_writer.h"
#include "yaml_util.h"

namespace d2delta::calibration {
namespace {

using internal::JsonWriter;

constexpr char kFormat[] = "d2delta-calibration-report-1";

void WriteSummary(const ResidualSummary& s, JsonWriter* w) {
  w->BeginObject(true);
  w->Key("count");
  w->Int(s.count);
  w->Key("rms_mm");
  w->Number(s.rms_mm);
  w->Key("max_mm");
  w->Number(s.max_mm);
  w->Key("max_sample");
  w->Int(s.max_sample);
  w->Key("normalised_rms");
  w->Number(s.normalised_rms);
  w->EndObject();
}

void WriteCombinations(const std::vector<Combination>& list, JsonWriter* w) {
  w->BeginArray();
  for (const Combination& c : list) {
    w->BeginObject();
    w->Key("singular_value");
    w->Number(c.singular_value);
    w->Key("relative");
    w->Number(c.relative);
    w->Key("text");
    w->String(ToString(c));
    w->Key("terms");
    w->BeginArray(true);
    for (const auto& t : c.terms) {
      w->BeginObject(true);
      w->Key("parameter");
      w->String(ParameterName(t.first));
      w->Key("coefficient");
      w->Number(t.second);
      w->EndObject();
    }
    w->EndArray();
    w->EndObject();
  }
  w->EndArray();
}

void WriteNames(const std::vector<Parameter>& list, JsonWriter* w) {
  w->BeginArray(true);
  for (const Parameter p : list) w->String(ParameterName(p));
  w->EndArray();
}

void WriteMatrix(const std::vector<std::vector<double>>& m, JsonWriter* w) {
  w->BeginArray();
  for (const std::vector<double>& row : m) w->Numbers(row);
  w->EndArray();
}

// Reads required fields, keeping the first error.
class Reader {
 public:
  explicit Reader(absl::string_view source) : source_(source) {}

  YAML::Node Child(const YAML::Node& map, const char* key) {
    if (!status_.ok()) return YAML::Node();
    if (!map.IsMap()) {
      Fail(map, absl::StrCat("expected an object holding '", key, "'"));
      return YAML::Node();
    }
    const YAML::Node n = map[key];
    if (!n.IsDefined()) Fail(map, absl::StrCat("missing key '", key, "'"));
    return n;
  }
  double Number(const YAML::Node& map, const char* key) {
    const YAML::Node n = Child(map, key);
    return NumberOf(n, key);
  }
  double NumberOf(const YAML::Node& n, absl::string_view what) {
    double v = 0.0;
    if (status_.ok() && !internal::ScalarToDouble(n, &v, true)) {
      Fail(n, absl::StrCat(what, " is not a number"));
    }
    return v;
  }
  int Int(const YAML::Node& map, const char* key) {
    const YAML::Node n = Child(map, key);
    int v = 0;
    if (status_.ok() && !(n.IsScalar() && absl::SimpleAtoi(n.Scalar(), &v))) {
      Fail(n, absl::StrCat(key, " is not a whole number"));
    }
    return v;
  }
  bool Bool(const YAML::Node& map, const char* key) {
    const YAML::Node n = Child(map, key);
    if (status_.ok() &&
        !(n.IsScalar() && (n.Scalar() == "true" || n.Scalar() == "false"))) {
      Fail(n, absl::StrCat(key, " is not true or false"));
    }
    return status_.ok() && n.Scalar() == "true";
  }
  std::string String(const YAML::Node& map, const char* key) {
    const YAML::Node n = Child(map, key);
    if (status_.ok() && !n.IsScalar()) {
      Fail(n, absl::StrCat(key, " is not a string"));
    }
    return status_.ok() ? n.Scalar() : "";
  }
  YAML::Node Sequence(const YAML::Node& map, const char* key) {
    const YAML::Node n = Child(map, key);
    if (status_.ok() && !n.IsSequence()) {
      Fail(n, absl::StrCat(key, " is not an array"));
    }
    return status_.ok() ? n : YAML::Node(YAML::NodeType::Sequence);
  }
  Parameter ParameterOf(const YAML::Node& n) {
    Parameter p = Parameter::kL1;
    if (status_.ok() && !(n.IsScalar() && ParameterFromName(n.Scalar(), &p))) {
      Fail(n, "not a parameter name");
    }
    return p;
  }
  std::vector<double> Numbers(const YAML::Node& map, const char* key) {
    std::vector<double> out;
    const YAML::Node n = Sequence(map, key);
    for (size_t i = 0; status_.ok() && i < n.size(); ++i) {
      out.push_back(NumberOf(n[i], key));
    }
    return out;
  }
  std::vector<std::vector<double>> Matrix(const YAML::Node& map,
                                          const char* key) {
    std::vector<std::vector<double>> out;
    const YAML::Node n = Sequence(map, key);
    for (size_t i = 0; status_.ok() && i < n.size(); ++i) {
      std::vector<double> row;
      if (!n[i].IsSequence()) Fail(n[i], "a matrix row is not an array");
      for (size_t j = 0; status_.ok() && j < n[i].size(); ++j) {
        row.push_back(NumberOf(n[i][j], key));
      }
      out.push_back(row);
    }
    return out;
  }
  std::vector<Parameter> Names(const YAML::Node& map, const char* key) {
    std::vector<Parameter> out;
    const YAML::Node n = Sequence(map, key);
    for (size_t i = 0; status_.ok() && i < n.size(); ++i) {
      out.push_back(ParameterOf(n[i]));
    }
    return out;
  }
  ResidualSummary Summary(const YAML::Node& map, const char* key) {
    const YAML::Node n = Child(map, key);
    ResidualSummary s;
    s.count = Int(n, "count");
    s.rms_mm = Number(n, "rms_mm");
    s.max_mm = Number(n, "max_mm");
    s.max_sample = Int(n, "max_sample");
    s.normalised_rms = Number(n, "normalised_rms");
    return s;
  }
  std::vector<Combination> Combinations(const YAML::Node& map,
                                        const char* key) {
    std::vector<Combination> out;
    const YAML::Node list = Sequence(map, key);
    for (size_t i = 0; status_.ok() && i < list.size(); ++i) {
      Combination c;
      c.singular_value = Number(list[i], "singular_value");
      c.relative = Number(list[i], "relative");
      const YAML::Node terms = Sequence(list[i], "terms");
      for (size_t k = 0; status_.ok() && k < terms.size(); ++k) {
        const Parameter p = ParameterOf(Child(terms[k], "parameter"));
        c.terms.emplace_back(p, Number(terms[k], "coefficient"));
      }
      out.push_back(c);
    }
    return out;
  }
  void Geometry(const YAML::Node& map, const char* key, core::GeometrySpec* g) {
    const YAML::Node n = Child(map, key);
    if (status_.ok()) status_ = internal::ReadGeometry(n, source_, g);
  }
  void Frame(const YAML::Node& map, const char* key, DeviceFrame* f) {
    const YAML::Node n = Child(map, key);
    if (status_.ok()) status_ = internal::ReadFrame(n, source_, f);
  }

  void Fail(const YAML::Node& n, absl::string_view message) {
    if (!status_.ok()) return;
    status_ =
        util::WithErrorInfo(absl::InvalidArgumentError(absl::StrCat(
                                internal::Where(source_, n), ": ", message)),
                            util::kReasonInvalidValue);
  }
  const absl::Status& status() const { return status_; }

 private:
  std::string source_;
  absl::Status status_;
};

}  // namespace

const char* ToString(Verdict v) {
  switch (v) {
    case Verdict::kOk:
      return "ok";
    case Verdict::kNotConverged:
      return "not_converged";
    case Verdict::kNotIdentifiable:
      return "not_identifiable";
    case Verdict::kInvalidGeometry:
      return "invalid_geometry";
  }
  return "ok";
}

std::string ReportToJson(const CalibrationReport& r) {
  JsonWriter w;
  w.BeginObject();
  w.Key("format");
  w.String(kFormat);
  w.Key("verdict");
  w.String(ToString(r.verdict));

  w.Key("inputs");
  w.BeginObject();
  w.Key("sample_count");
  w.Int(r.sample_count);
  w.Key("default_sigma_mm");
  w.Number(r.default_sigma_mm);
  w.Key("loss");
  w.String(ToString(r.loss));
  w.Key("loss_scale");
  w.Number(r.loss_scale);
  w.Key("outlier_threshold");
  w.Number(r.outlier_threshold);
  w.Key("rank_tolerance");
  w.Number(r.rank_tolerance);
  w.Key("weak_condition_number");
  w.Number(r.weak_condition_number);
  w.EndObject();

  w.Key("parameters");
  w.BeginArray();
  for (const ParameterEstimate& e : r.parameters) {
    w.BeginObject(true);
    w.Key("name");
    w.String(ParameterName(e.parameter));
    w.Key("free");
    w.Bool(e.free);
    w.Key("start");
    w.Number(e.start);
    w.Key("value");
    w.Number(e.value);
    w.Key("std_dev");
    w.Number(e.std_dev);
    w.Key("prior");
    if (e.has_prior) {
      w.BeginObject(true);
      w.Key("value");
      w.Number(e.prior_value);
      w.Key("sigma");
      w.Number(e.prior_sigma);
      w.EndObject();
    } else {
      w.Null();
    }
    w.Key("prior_ignored");
    w.Bool(e.prior_ignored);
    w.EndObject();
  }
  w.EndArray();

  w.Key("calibrated_geometry");
  internal::WriteGeometry(r.calibrated, &w);
  w.Key("device_frame");
  internal::WriteFrame(r.frame, &w);
  w.Key("calibrated_valid");
  w.Bool(r.calibrated_valid);
  w.Key("calibrated_error");
  w.String(r.calibrated_error);

  w.Key("covariance");
  w.BeginObject();
  w.Key("available");
  w.Bool(r.covariance_available);
  w.Key("note");
  w.String(r.covariance_note);
  w.Key("parameters");
  WriteNames(r.free_parameters, &w);
  w.Key("matrix");
  WriteMatrix(r.covariance, &w);
  w.Key("correlation");
  WriteMatrix(r.correlation, &w);
  w.EndObject();

  const IdentifiabilityReport& id = r.identifiability;
  w.Key("identifiability");
  w.BeginObject();
  w.Key("columns");
  WriteNames(id.columns, &w);
  w.Key("column_norms");
  w.Numbers(id.column_norms);
  w.Key("singular_values");
  w.Numbers(id.singular_values);
  w.Key("condition_number");  // null: infinite
  w.Number(id.condition_number);
  w.Key("rank");
  w.Int(id.rank);
  w.Key("identifiable");
  w.Bool(id.identifiable);
  w.Key("not_identifiable");
  WriteCombinations(id.not_identifiable, &w);
  w.Key("weak");
  WriteCombinations(id.weak, &w);
  w.Key("has_priors");
  w.Bool(id.has_priors);
  w.Key("data_rank");
  w.Int(id.data_rank);
  w.Key("data_not_identifiable");
  WriteCombinations(id.data_not_identifiable, &w);
  w.EndObject();

  w.Key("statistics");
  w.BeginObject();
  w.Key("residual_count");
  w.Int(r.residual_count);
  w.Key("prior_count");
  w.Int(r.prior_count);
  w.Key("free_count");
  w.Int(r.free_count);
  w.Key("degrees_of_freedom");
  w.Int(r.degrees_of_freedom);
  w.Key("chi_square");
  w.Number(r.chi_square);
  w.Key("reduced_chi_square");
  w.Number(r.reduced_chi_square);
  w.Key("reduced_chi_square_99");
  w.Numbers({r.reduced_chi_square_low, r.reduced_chi_square_high});
  w.EndObject();

  w.Key("residuals");
  w.BeginObject();
  w.Key("before");
  WriteSummary(r.before, &w);
  w.Key("after");
  WriteSummary(r.after, &w);
  w.Key("after_inliers");
  WriteSummary(r.after_inliers, &w);
  w.Key("outliers");
  w.BeginArray(true);
  for (const int i : r.outliers) w.Int(i);
  w.EndArray();
  w.Key("samples");
  w.BeginArray();
  for (const SampleResidual& s : r.residuals) {
    w.BeginObject(true);
    w.Key("index");
    w.Int(s.index);
    w.Key("line");
    w.Int(s.line);
    w.Key("dx_mm");
    w.Number(s.dx_mm);
    w.Key("dy_mm");
    w.Number(s.dy_mm);
    w.Key("sigma_mm");
    w.Number(s.sigma_mm);
    w.Key("normalised");
    w.Number(s.normalised);
    w.Key("outlier");
    w.Bool(s.outlier);
    w.EndObject();
  }
  w.EndArray();
  w.EndObject();

  w.Key("holdout");
  w.BeginObject();
  w.Key("performed");
  w.Bool(r.holdout.performed);
  w.Key("note");
  w.String(r.holdout.note);
  w.Key("folds");
  w.Int(r.holdout.folds);
  w.Key("failed_folds");
  w.Int(r.holdout.failed_folds);
  w.Key("summary");
  WriteSummary(r.holdout.summary, &w);
  w.EndObject();

  const SolverReport& s = r.solver;
  w.Key("solver");
  w.BeginObject();
  w.Key("converged");
  w.Bool(s.converged);
  w.Key("usable");
  w.Bool(s.usable);
  w.Key("termination");
  w.String(s.termination);
  w.Key("message");
  w.String(s.message);
  w.Key("iterations");
  w.Int(s.iterations);
  w.Key("successful_iterations");
  w.Int(s.successful_iterations);
  w.Key("time_s");
  w.Number(s.time_s);
  w.Key("initial_cost");
  w.Number(s.initial_cost);
  w.Key("final_cost");
  w.Number(s.final_cost);
  w.Key("stages");
  w.Int(s.stages);
  w.EndObject();

  w.Key("notes");
  w.BeginArray();
  for (const std::string& n : r.notes) w.String(n);
  w.EndArray();
  w.EndObject();
  return w.str();
}

absl::StatusOr<CalibrationReport> ReportFromJson(absl::string_view text,
                                                 absl::string_view source) {
  absl::StatusOr<YAML::Node> parsed = internal::ParseYamlText(text, source);
  if (!parsed.ok()) return parsed.status();
  const YAML::Node root = *parsed;
  Reader in(source);
  CalibrationReport r;
  if (in.String(root, "format") != kFormat && in.status().ok()) {
    in.Fail(root["format"],
            absl::StrCat("not a calibration report (format is not '", kFormat,
                         "')"));
  }
  const std::string verdict = in.String(root, "verdict");
  bool verdict_known = false;
  for (const Verdict v :
       {Verdict::kOk, Verdict::kNotConverged, Verdict::kNotIdentifiable,
        Verdict::kInvalidGeometry}) {
    if (verdict == ToString(v)) {
      r.verdict = v;
      verdict_known = true;
    }
  }
  if (!verdict_known) in.Fail(root["verdict"], "unknown verdict");

  const YAML::Node inputs = in.Child(root, "inputs");
  r.sample_count = in.Int(inputs, "sample_count");
  r.default_sigma_mm = in.Number(inputs, "default_sigma_mm");
  const std::string loss = in.String(inputs, "loss");
  if (in.status().ok() && !LossKindFromName(loss, &r.loss)) {
    in.Fail(inputs["loss"], "unknown loss");
  }
  r.loss_scale = in.Number(inputs, "loss_scale");
  r.outlier_threshold = in.Number(inputs, "outlier_threshold");
  r.rank_tolerance = in.Number(inputs, "rank_tolerance");
  r.weak_condition_number = in.Number(inputs, "weak_condition_number");

  const YAML::Node params = in.Sequence(root, "parameters");
  if (in.status().ok() && params.size() != kParameterCount) {
    in.Fail(params, absl::StrCat("expected ", kParameterCount, " parameters"));
  }
  for (size_t i = 0; in.status().ok() && i < params.size(); ++i) {
    const YAML::Node n = params[i];
    ParameterEstimate e;
    e.parameter = in.ParameterOf(in.Child(n, "name"));
    if (in.status().ok() && Index(e.parameter) != static_cast<int>(i)) {
      in.Fail(n, "parameters out of order");
    }
    e.free = in.Bool(n, "free");
    e.start = in.Number(n, "start");
    e.value = in.Number(n, "value");
    e.std_dev = in.Number(n, "std_dev");
    const YAML::Node prior = in.Child(n, "prior");
    e.has_prior = in.status().ok() && !prior.IsNull();
    if (e.has_prior) {
      e.prior_value = in.Number(prior, "value");
      e.prior_sigma = in.Number(prior, "sigma");
    }
    e.prior_ignored = in.Bool(n, "prior_ignored");
    r.parameters.push_back(e);
  }
  in.Geometry(root, "calibrated_geometry", &r.calibrated);
  in.Frame(root, "device_frame", &r.frame);
  r.calibrated_valid = in.Bool(root, "calibrated_valid");
  r.calibrated_error = in.String(root, "calibrated_error");

  const YAML::Node cov = in.Child(root, "covariance");
  r.covariance_available = in.Bool(cov, "available");
  r.covariance_note = in.String(cov, "note");
  r.free_parameters = in.Names(cov, "parameters");
  r.covariance = in.Matrix(cov, "matrix");
  r.correlation = in.Matrix(cov, "correlation");

  const YAML::Node idn = in.Child(root, "identifiability");
  IdentifiabilityReport& id = r.identifiability;
  id.columns = in.Names(idn, "columns");
  id.column_norms = in.Numbers(idn, "column_norms");
  id.singular_values = in.Numbers(idn, "singular_values");
  id.condition_number = in.Number(idn, "condition_number");
  if (std::isnan(id.condition_number)) {
    id.condition_number = std::numeric_limits<double>::infinity();
  }
  id.rank = in.Int(idn, "rank");
  id.identifiable = in.Bool(idn, "identifiable");
  id.not_identifiable = in.Combinations(idn, "not_identifiable");
  id.weak = in.Combinations(idn, "weak");
  id.has_priors = in.Bool(idn, "has_priors");
  id.data_rank = in.Int(idn, "data_rank");
  id.data_not_identifiable = in.Combinations(idn, "data_not_identifiable");

  const YAML::Node st = in.Child(root, "statistics");
  r.residual_count = in.Int(st, "residual_count");
  r.prior_count = in.Int(st, "prior_count");
  r.free_count = in.Int(st, "free_count");
  r.degrees_of_freedom = in.Int(st, "degrees_of_freedom");
  r.chi_square = in.Number(st, "chi_square");
  r.reduced_chi_square = in.Number(st, "reduced_chi_square");
  const std::vector<double> interval = in.Numbers(st, "reduced_chi_square_99");
  if (in.status().ok() && interval.size() != 2) {
    in.Fail(st["reduced_chi_square_99"], "expected two numbers");
  } else if (in.status().ok()) {
    r.reduced_chi_square_low = interval[0];
    r.reduced_chi_square_high = interval[1];
  }

  const YAML::Node res = in.Child(root, "residuals");
  r.before = in.Summary(res, "before");
  r.after = in.Summary(res, "after");
  r.after_inliers = in.Summary(res, "after_inliers");
  const YAML::Node outliers = in.Sequence(res, "outliers");
  for (size_t i = 0; in.status().ok() && i < outliers.size(); ++i) {
    int v = 0;
    if (!(outliers[i].IsScalar() &&
          absl::SimpleAtoi(outliers[i].Scalar(), &v))) {
      in.Fail(outliers[i], "an outlier index is not a whole number");
    }
    r.outliers.push_back(v);
  }
  const YAML::Node samples = in.Sequence(res, "samples");
  for (size_t i = 0; in.status().ok() && i < samples.size(); ++i) {
    SampleResidual s;
    s.index = in.Int(samples[i], "index");
    s.line = in.Int(samples[i], "line");
    s.dx_mm = in.Number(samples[i], "dx_mm");
    s.dy_mm = in.Number(samples[i], "dy_mm");
    s.sigma_mm = in.Number(samples[i], "sigma_mm");
    s.normalised = in.Number(samples[i], "normalised");
    s.outlier = in.Bool(samples[i], "outlier");
    r.residuals.push_back(s);
  }

  const YAML::Node ho = in.Child(root, "holdout");
  r.holdout.performed = in.Bool(ho, "performed");
  r.holdout.note = in.String(ho, "note");
  r.holdout.folds = in.Int(ho, "folds");
  r.holdout.failed_folds = in.Int(ho, "failed_folds");
  r.holdout.summary = in.Summary(ho, "summary");

  const YAML::Node so = in.Child(root, "solver");
  r.solver.converged = in.Bool(so, "converged");
  r.solver.usable = in.Bool(so, "usable");
  r.solver.termination = in.String(so, "termination");
  r.solver.message = in.String(so, "message");
  r.solver.iterations = in.Int(so, "iterations");
  r.solver.successful_iterations = in.Int(so, "successful_iterations");
  r.solver.time_s = in.Number(so, "time_s");
  r.solver.initial_cost = in.Number(so, "initial_cost");
  r.solver.final_cost = in.Number(so, "final_cost");
  r.solver.stages = in.Int(so, "stages");

  const YAML::Node notes = in.Sequence(root, "notes");
  for (size_t i = 0; in.status().ok() && i < notes.size(); ++i) {
    if (!notes[i].IsScalar()) in.Fail(notes[i], "a note is not a string");
    r.notes.push_back(notes[i].Scalar());
  }
  if (!in.status().ok()) return in.status();
  return r;
}

}  // namespace d2delta::calibration
