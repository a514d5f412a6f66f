// CalibrationReport <-> d2delta.v1.CalibrationResult, and the report's JSON
// (docs/calibration.md, "The result file").

#include "d2delta/calibration/result_proto.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "d2delta/calibration/result_json.h"

namespace d2delta::calibration {
namespace {

// NaN: "no value" (a report field the message leaves at 0).
constexpr double kNoValue = std::numeric_limits<double>::quiet_NaN();

using Result = v1::CalibrationResult;

v1::ResidualSummary ToProto(const ResidualSummary& s) {
  v1::ResidualSummary out;
  out.set_count(s.count);
  out.set_rms_mm(s.rms_mm);
  out.set_max_mm(s.max_mm);
  out.set_max_sample(s.max_sample);
  out.set_normalised_rms(s.normalised_rms);
  return out;
}

ResidualSummary FromProto(const v1::ResidualSummary& s) {
  ResidualSummary out;
  out.count = s.count();
  out.rms_mm = s.rms_mm();
  out.max_mm = s.max_mm();
  out.max_sample = s.max_sample();
  out.normalised_rms = s.normalised_rms();
  return out;
}

void ToProto(const std::vector<Combination>& list,
             google::protobuf::RepeatedPtrField<Result::Combination>* out) {
  for (const Combination& c : list) {
    Result::Combination* m = out->Add();
    m->set_singular_value(c.singular_value);
    m->set_relative(c.relative);
    for (const auto& [p, coefficient] : c.terms) {
      Result::Combination::Term* t = m->add_terms();
      t->set_parameter(ParameterName(p));
      t->set_coefficient(coefficient);
    }
  }
}

v1::CalibrationLoss ToProto(LossKind loss) {
  switch (loss) {
    case LossKind::kNone:
      return v1::CALIBRATION_LOSS_NONE;
    case LossKind::kHuber:
      return v1::CALIBRATION_LOSS_HUBER;
    case LossKind::kCauchy:
      return v1::CALIBRATION_LOSS_CAUCHY;
  }
  return v1::CALIBRATION_LOSS_UNSPECIFIED;
}

// Flattened row-major.
void Flatten(const std::vector<std::vector<double>>& m,
             google::protobuf::RepeatedField<double>* out) {
  for (const std::vector<double>& row : m) {
    for (const double v : row) out->Add(v);
  }
}

// Reads the message, keeping the first problem (each names its field).
class Reader {
 public:
  Parameter ParameterOf(const std::string& name, const std::string& field) {
    Parameter p = Parameter::kL1;
    if (!ParameterFromName(name, &p)) {
      Fail(field, absl::StrCat("'", name, "' is not a parameter"));
    }
    return p;
  }
  std::vector<Parameter> Names(
      const google::protobuf::RepeatedPtrField<std::string>& names,
      const std::string& field) {
    std::vector<Parameter> out;
    for (int i = 0; i < names.size(); ++i) {
      out.push_back(ParameterOf(names[i], absl::StrCat(field, "[", i, "]")));
    }
    return out;
  }
  std::vector<Combination> Combinations(
      const google::protobuf::RepeatedPtrField<Result::Combination>& list,
      const std::string& field) {
    std::vector<Combination> out;
    for (int i = 0; i < list.size(); ++i) {
      const Result::Combination& m = list[i];
      Combination c;
      c.singular_value = m.singular_value();
      c.relative = m.relative();
      for (int k = 0; k < m.terms_size(); ++k) {
        c.terms.emplace_back(ParameterOf(m.terms(k).parameter(),
                                         absl::StrCat(field, "[", i, "].terms[",
                                                      k, "].parameter")),
                             m.terms(k).coefficient());
      }
      out.push_back(c);
    }
    return out;
  }
  // n x n from row-major; empty stays empty.
  std::vector<std::vector<double>> Square(
      const google::protobuf::RepeatedField<double>& flat, size_t n,
      const std::string& field) {
    std::vector<std::vector<double>> out;
    if (flat.empty()) return out;
    if (static_cast<size_t>(flat.size()) != n * n) {
      Fail(field, absl::StrCat("holds ", flat.size(), " numbers, expected ", n,
                               " x ", n, " (covariance.parameters)"));
      return out;
    }
    for (size_t r = 0; r < n; ++r) {
      out.emplace_back(flat.begin() + static_cast<int>(r * n),
                       flat.begin() + static_cast<int>((r + 1) * n));
    }
    return out;
  }
  void Fail(const std::string& field, absl::string_view message) {
    if (status_.ok()) {
      status_ = absl::InvalidArgumentError(absl::StrCat(field, ": ", message));
    }
  }
  const absl::Status& status() const { return status_; }

 private:
  absl::Status status_;
};

}  // namespace

v1::Geometry ToProto(const core::GeometrySpec& g) {
  v1::Geometry out;
  out.set_l1_mm(g.l1_mm);
  out.set_l2_mm(g.l2_mm);
  out.set_l3_mm(g.l3_mm);
  out.set_l4_mm(g.l4_mm);
  out.set_l5_mm(g.l5_mm);
  out.set_l6_mm(g.l6_mm);
  v1::JointLimits* l = out.mutable_limits();
  l->set_theta1_min_rad(g.limits.theta1_min_rad);
  l->set_theta1_max_rad(g.limits.theta1_max_rad);
  l->set_theta4_min_rad(g.limits.theta4_min_rad);
  l->set_theta4_max_rad(g.limits.theta4_max_rad);
  out.set_theta1_offset_rad(g.theta1_offset_rad);
  out.set_theta4_offset_rad(g.theta4_offset_rad);
  out.set_assembly_mode(g.assembly_mode == core::AssemblyMode::kDown
                            ? v1::ASSEMBLY_MODE_DOWN
                            : v1::ASSEMBLY_MODE_UP);
  v1::WorkingMode* w = out.mutable_working_mode();
  w->set_left(g.working_mode.left == core::ElbowMode::kOut ? v1::ELBOW_MODE_OUT
                                                           : v1::ELBOW_MODE_IN);
  w->set_right(g.working_mode.right == core::ElbowMode::kOut
                   ? v1::ELBOW_MODE_OUT
                   : v1::ELBOW_MODE_IN);
  return out;
}

void MergeProto(const v1::Geometry& g, core::GeometrySpec* s) {
  if (g.has_l1_mm()) s->l1_mm = g.l1_mm();
  if (g.has_l2_mm()) s->l2_mm = g.l2_mm();
  if (g.has_l3_mm()) s->l3_mm = g.l3_mm();
  if (g.has_l4_mm()) s->l4_mm = g.l4_mm();
  if (g.has_l5_mm()) s->l5_mm = g.l5_mm();
  if (g.has_l6_mm()) s->l6_mm = g.l6_mm();
  if (g.has_theta1_offset_rad()) s->theta1_offset_rad = g.theta1_offset_rad();
  if (g.has_theta4_offset_rad()) s->theta4_offset_rad = g.theta4_offset_rad();
  const v1::JointLimits& l = g.limits();
  if (l.has_theta1_min_rad()) s->limits.theta1_min_rad = l.theta1_min_rad();
  if (l.has_theta1_max_rad()) s->limits.theta1_max_rad = l.theta1_max_rad();
  if (l.has_theta4_min_rad()) s->limits.theta4_min_rad = l.theta4_min_rad();
  if (l.has_theta4_max_rad()) s->limits.theta4_max_rad = l.theta4_max_rad();
  if (g.assembly_mode() == v1::ASSEMBLY_MODE_DOWN) {
    s->assembly_mode = core::AssemblyMode::kDown;
  } else if (g.assembly_mode() == v1::ASSEMBLY_MODE_UP) {
    s->assembly_mode = core::AssemblyMode::kUp;
  }
  const auto elbow = [](v1::ElbowMode m, core::ElbowMode* out) {
    if (m == v1::ELBOW_MODE_OUT) *out = core::ElbowMode::kOut;
    if (m == v1::ELBOW_MODE_IN) *out = core::ElbowMode::kIn;
  };
  elbow(g.working_mode().left(), &s->working_mode.left);
  elbow(g.working_mode().right(), &s->working_mode.right);
}

v1::DeviceFrame ToProto(const DeviceFrame& f) {
  v1::DeviceFrame out;
  out.set_x_mm(f.x_mm);
  out.set_y_mm(f.y_mm);
  out.set_rotation_rad(f.rotation_rad);
  return out;
}

DeviceFrame FromProto(const v1::DeviceFrame& f) {
  return {f.x_mm(), f.y_mm(), f.rotation_rad()};
}

Result::Verdict ToProto(Verdict v) {
  switch (v) {
    case Verdict::kOk:
      return Result::VERDICT_OK;
    case Verdict::kLowRedundancy:
      return Result::VERDICT_LOW_REDUNDANCY;
    case Verdict::kNotConverged:
      return Result::VERDICT_NOT_CONVERGED;
    case Verdict::kNotIdentifiable:
      return Result::VERDICT_NOT_IDENTIFIABLE;
    case Verdict::kInvalidGeometry:
      return Result::VERDICT_INVALID_GEOMETRY;
  }
  return Result::VERDICT_UNSPECIFIED;
}

v1::CalibrationResult ToProto(const CalibrationReport& r,
                              bool sample_residuals) {
  Result out;
  out.set_format(kResultFormat);
  out.set_verdict(ToProto(r.verdict));

  Result::Inputs* in = out.mutable_inputs();
  in->set_sample_count(r.sample_count);
  in->set_default_sigma_mm(r.default_sigma_mm);
  in->set_loss(ToProto(r.loss));
  in->set_loss_scale(r.loss_scale);
  in->set_outlier_threshold(r.outlier_threshold);
  in->set_rank_tolerance(r.rank_tolerance);
  in->set_weak_condition_number(r.weak_condition_number);

  *out.mutable_calibrated_geometry() = ToProto(r.calibrated);
  *out.mutable_device_frame() = ToProto(r.frame);
  out.set_calibrated_valid(r.calibrated_valid);
  out.set_calibrated_error(r.calibrated_error);

  for (const ParameterEstimate& e : r.parameters) {
    v1::CalibrationParameter* p = out.add_parameters();
    p->set_name(ParameterName(e.parameter));
    p->set_free(e.free);
    p->set_start_value(e.start);
    p->set_value(e.value);
    if (std::isfinite(e.std_dev)) p->set_std_dev(e.std_dev);
    if (e.has_prior) {
      p->mutable_prior()->set_value(e.prior_value);
      p->mutable_prior()->set_sigma(e.prior_sigma);
    }
    p->set_prior_ignored(e.prior_ignored);
  }

  Flatten(r.correlation, out.mutable_correlation());
  Result::Covariance* cov = out.mutable_covariance();
  cov->set_available(r.covariance_available);
  cov->set_note(r.covariance_note);
  for (const Parameter p : r.free_parameters) {
    cov->add_parameters(ParameterName(p));
  }
  Flatten(r.covariance, cov->mutable_values());

  *out.mutable_before() = ToProto(r.before);
  *out.mutable_after() = ToProto(r.after);
  *out.mutable_after_inliers() = ToProto(r.after_inliers);
  if (r.holdout.performed) *out.mutable_holdout() = ToProto(r.holdout.summary);
  Result::Holdout* h = out.mutable_holdout_validation();
  h->set_performed(r.holdout.performed);
  h->set_note(r.holdout.note);
  h->set_folds(r.holdout.folds);
  h->set_failed_folds(r.holdout.failed_folds);
  for (const int i : r.outliers) out.add_outliers(i);
  for (size_t i = 0; sample_residuals && i < r.residuals.size(); ++i) {
    const SampleResidual& s = r.residuals[i];
    Result::SampleResidual* m = out.add_sample_residuals();
    m->set_index(s.index);
    m->set_line(s.line);
    m->set_dx_mm(s.dx_mm);
    m->set_dy_mm(s.dy_mm);
    m->set_sigma_mm(s.sigma_mm);
    m->set_normalised(s.normalised);
    m->set_outlier(s.outlier);
  }

  const IdentifiabilityReport& id = r.identifiability;
  out.set_condition_number(id.condition_number);
  for (const Combination& c : id.not_identifiable) {
    out.add_not_identifiable(ToString(c));
  }
  for (const Combination& c : id.weak) out.add_weakly_identifiable(ToString(c));
  Result::Identifiability* idm = out.mutable_identifiability();
  for (const Parameter p : id.columns) idm->add_columns(ParameterName(p));
  for (const double v : id.column_norms) idm->add_column_norms(v);
  for (const double v : id.singular_values) idm->add_singular_values(v);
  idm->set_rank(id.rank);
  idm->set_identifiable(id.identifiable);
  ToProto(id.not_identifiable, idm->mutable_not_identifiable());
  ToProto(id.weak, idm->mutable_weak());
  idm->set_has_priors(id.has_priors);
  idm->set_data_rank(id.data_rank);
  ToProto(id.data_not_identifiable, idm->mutable_data_not_identifiable());

  out.set_degrees_of_freedom(r.degrees_of_freedom);
  if (std::isfinite(r.reduced_chi_square)) {
    out.set_reduced_chi_square(r.reduced_chi_square);
  }
  Result::Statistics* st = out.mutable_statistics();
  st->set_residual_count(r.residual_count);
  st->set_prior_count(r.prior_count);
  st->set_free_count(r.free_count);
  st->set_chi_square(r.chi_square);
  st->set_reduced_chi_square_low(r.reduced_chi_square_low);
  st->set_reduced_chi_square_high(r.reduced_chi_square_high);

  const SolverReport& s = r.solver;
  out.set_converged(s.converged);
  out.set_solver_message(s.message);
  out.set_iterations(s.iterations);
  const int64_t ns = std::llround(s.time_s * 1e9);
  out.mutable_solve_duration()->set_seconds(ns / 1'000'000'000);
  out.mutable_solve_duration()->set_nanos(
      static_cast<int32_t>(ns % 1'000'000'000));
  Result::SolverDetails* sd = out.mutable_solver();
  sd->set_usable(s.usable);
  sd->set_termination(s.termination);
  sd->set_successful_iterations(s.successful_iterations);
  sd->set_initial_cost(s.initial_cost);
  sd->set_final_cost(s.final_cost);
  sd->set_stages(s.stages);

  for (const std::string& n : r.notes) out.add_notes(n);
  return out;
}

absl::StatusOr<CalibrationReport> FromProto(const v1::CalibrationResult& m) {
  if (IsLegacyResult(m)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "a result file of d2calib before issue 16 (format '",
        kLegacyResultFormat,
        "'): only its calibrated geometry can be read (d2calib suggest "
        "--result, d2ctl calibrate apply); run d2calib fit again for the "
        "whole report"));
  }
  Reader in;
  if (m.format() != kResultFormat) {
    in.Fail("format",
            absl::StrCat("'", m.format(), "', expected '", kResultFormat, "'"));
  }
  CalibrationReport r;
  switch (m.verdict()) {
    case Result::VERDICT_OK:
      r.verdict = Verdict::kOk;
      break;
    case Result::VERDICT_LOW_REDUNDANCY:
      r.verdict = Verdict::kLowRedundancy;
      break;
    case Result::VERDICT_NOT_CONVERGED:
      r.verdict = Verdict::kNotConverged;
      break;
    case Result::VERDICT_NOT_IDENTIFIABLE:
      r.verdict = Verdict::kNotIdentifiable;
      break;
    case Result::VERDICT_INVALID_GEOMETRY:
      r.verdict = Verdict::kInvalidGeometry;
      break;
    default:
      in.Fail("verdict", absl::StrCat(Result::Verdict_Name(m.verdict()),
                                      " is not a verdict of a fit"));
  }

  const Result::Inputs& inputs = m.inputs();
  r.sample_count = inputs.sample_count();
  r.default_sigma_mm = inputs.default_sigma_mm();
  switch (inputs.loss()) {
    case v1::CALIBRATION_LOSS_UNSPECIFIED:
    case v1::CALIBRATION_LOSS_NONE:
      r.loss = LossKind::kNone;
      break;
    case v1::CALIBRATION_LOSS_HUBER:
      r.loss = LossKind::kHuber;
      break;
    case v1::CALIBRATION_LOSS_CAUCHY:
      r.loss = LossKind::kCauchy;
      break;
    default:
      in.Fail("inputs.loss", "not a CalibrationLoss");
  }
  r.loss_scale = inputs.loss_scale();
  r.outlier_threshold = inputs.outlier_threshold();
  r.rank_tolerance = inputs.rank_tolerance();
  r.weak_condition_number = inputs.weak_condition_number();

  if (m.parameters_size() != kParameterCount) {
    in.Fail("parameters",
            absl::StrCat(m.parameters_size(), " parameters, expected ",
                         kParameterCount));
  }
  for (int i = 0; i < m.parameters_size() && i < kParameterCount; ++i) {
    const v1::CalibrationParameter& p = m.parameters(i);
    const std::string field = absl::StrCat("parameters[", i, "].name");
    ParameterEstimate e;
    e.parameter = in.ParameterOf(p.name(), field);
    if (in.status().ok() && Index(e.parameter) != i) {
      in.Fail(field, absl::StrCat("'", p.name(), "' out of order (expected '",
                                  ParameterName(kAllParameters[i]), "')"));
    }
    e.free = p.free();
    e.start = p.start_value();
    e.value = p.value();
    e.std_dev = p.has_std_dev() ? p.std_dev() : kNoValue;
    e.has_prior = p.has_prior();
    e.prior_value = p.prior().value();
    e.prior_sigma = p.prior().sigma();
    e.prior_ignored = p.prior_ignored();
    r.parameters.push_back(e);
  }

  MergeProto(m.calibrated_geometry(), &r.calibrated);
  r.frame = FromProto(m.device_frame());
  r.calibrated_valid = m.calibrated_valid();
  r.calibrated_error = m.calibrated_error();

  const Result::Covariance& cov = m.covariance();
  r.covariance_available = cov.available();
  r.covariance_note = cov.note();
  r.free_parameters = in.Names(cov.parameters(), "covariance.parameters");
  const size_t n = r.free_parameters.size();
  r.covariance = in.Square(cov.values(), n, "covariance.values");
  r.correlation = in.Square(m.correlation(), n, "correlation");

  const Result::Identifiability& idm = m.identifiability();
  IdentifiabilityReport& id = r.identifiability;
  id.columns = in.Names(idm.columns(), "identifiability.columns");
  id.column_norms.assign(idm.column_norms().begin(), idm.column_norms().end());
  id.singular_values.assign(idm.singular_values().begin(),
                            idm.singular_values().end());
  id.condition_number = m.condition_number();
  id.rank = idm.rank();
  id.identifiable = idm.identifiable();
  id.not_identifiable = in.Combinations(idm.not_identifiable(),
                                        "identifiability.not_identifiable");
  id.weak = in.Combinations(idm.weak(), "identifiability.weak");
  id.has_priors = idm.has_priors();
  id.data_rank = idm.data_rank();
  id.data_not_identifiable = in.Combinations(
      idm.data_not_identifiable(), "identifiability.data_not_identifiable");

  const Result::Statistics& st = m.statistics();
  r.residual_count = st.residual_count();
  r.prior_count = st.prior_count();
  r.free_count = st.free_count();
  r.degrees_of_freedom = m.degrees_of_freedom();
  r.chi_square = st.chi_square();
  r.reduced_chi_square =
      r.degrees_of_freedom > 0 ? m.reduced_chi_square() : kNoValue;
  r.reduced_chi_square_low = st.reduced_chi_square_low();
  r.reduced_chi_square_high = st.reduced_chi_square_high();

  r.before = FromProto(m.before());
  r.after = FromProto(m.after());
  r.after_inliers = FromProto(m.after_inliers());
  r.outliers.assign(m.outliers().begin(), m.outliers().end());
  for (const Result::SampleResidual& s : m.sample_residuals()) {
    SampleResidual sr;
    sr.index = s.index();
    sr.line = s.line();
    sr.dx_mm = s.dx_mm();
    sr.dy_mm = s.dy_mm();
    sr.sigma_mm = s.sigma_mm();
    sr.normalised = s.normalised();
    sr.outlier = s.outlier();
    r.residuals.push_back(sr);
  }

  const Result::Holdout& h = m.holdout_validation();
  r.holdout.performed = h.performed();
  r.holdout.note = h.note();
  r.holdout.folds = h.folds();
  r.holdout.failed_folds = h.failed_folds();
  if (m.has_holdout()) r.holdout.summary = FromProto(m.holdout());

  SolverReport& s = r.solver;
  s.converged = m.converged();
  s.message = m.solver_message();
  s.iterations = m.iterations();
  s.time_s = static_cast<double>(m.solve_duration().seconds() * 1'000'000'000 +
                                 m.solve_duration().nanos()) /
             1e9;
  const Result::SolverDetails& sd = m.solver();
  s.usable = sd.usable();
  s.termination = sd.termination();
  s.successful_iterations = sd.successful_iterations();
  s.initial_cost = sd.initial_cost();
  s.final_cost = sd.final_cost();
  s.stages = sd.stages();

  r.notes.assign(m.notes().begin(), m.notes().end());
  if (!in.status().ok()) return in.status();
  return r;
}

std::string ReportToJson(const CalibrationReport& report) {
  return ResultToJson(ToProto(report));
}

absl::StatusOr<CalibrationReport> ReportFromJson(absl::string_view text,
                                                 absl::string_view source) {
  absl::StatusOr<v1::CalibrationResult> m = ResultFromJson(text, source);
  if (!m.ok()) return m.status();
  absl::StatusOr<CalibrationReport> r = FromProto(*m);
  if (!r.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat(source, ": ", r.status().message()));
  }
  return r;
}

}  // namespace d2delta::calibration
