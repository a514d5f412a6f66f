#include "d2delta/calibration/config.h"

#include <string>
#include <utility>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "d2delta/calibration/samples.h"
#include "d2delta/util/error_info.h"
#include "geometry_io.h"
#include "yaml_util.h"

namespace d2delta::calibration {
namespace {

using internal::CheckKeys;
using internal::ReadDouble;
using internal::ReadInt;
using internal::Where;

absl::Status Bad(absl::string_view source, const YAML::Node& n,
                 absl::string_view message) {
  return util::WithErrorInfo(
      absl::InvalidArgumentError(absl::StrCat(Where(source, n), ": ", message)),
      util::kReasonInvalidValue);
}

absl::Status ReadFree(const YAML::Node& list, absl::string_view source,
                      ParameterSettings* settings) {
  if (!list.IsSequence()) return Bad(source, list, "free must be a list");
  for (const Parameter p : kAllParameters) (*settings)[p].free = false;
  for (size_t i = 0; i < list.size(); ++i) {
    const YAML::Node n = list[i];
    if (n.IsScalar() && n.Scalar() == "frame") {
      settings->SetFrameFree(true);
      continue;
    }
    Parameter p;
    if (!n.IsScalar() || !ParameterFromName(n.Scalar(), &p)) {
      return Bad(source, n,
                 absl::StrCat("free: unknown parameter '",
                              n.IsScalar() ? n.Scalar() : "(not a name)",
                              "' (known: l1_mm .. l6_mm, theta1_offset_rad, "
                              "theta4_offset_rad, frame_x_mm, frame_y_mm, "
                              "frame_rotation_rad, frame)"));
    }
    (*settings)[p].free = true;
  }
  return absl::OkStatus();
}

absl::Status ReadPriors(const YAML::Node& map, absl::string_view source,
                        const ParameterVector& nominal,
                        ParameterSettings* settings) {
  if (!map.IsMap()) return Bad(source, map, "priors must be a mapping");
  for (const auto& kv : map) {
    Parameter p;
    if (!ParameterFromName(kv.first.Scalar(), &p)) {
      return Bad(
          source, kv.first,
          absl::StrCat("priors: unknown parameter '", kv.first.Scalar(), "'"));
    }
    static const char* const kKeys[] = {"sigma", "value", nullptr};
    if (absl::Status s = CheckKeys(kv.second, kKeys, source,
                                   absl::StrCat("priors.", kv.first.Scalar()));
        !s.ok()) {
      return s;
    }
    if (!kv.second["sigma"].IsDefined()) {
      return Bad(source, kv.second,
                 absl::StrCat("priors.", kv.first.Scalar(), " needs a sigma"));
    }
    ParameterSetting& s = (*settings)[p];
    s.has_prior = true;
    s.prior_value = nominal[Index(p)];
    if (absl::Status st =
            ReadDouble(kv.second, "sigma", source, &s.prior_sigma);
        !st.ok()) {
      return st;
    }
    if (absl::Status st =
            ReadDouble(kv.second, "value", source, &s.prior_value);
        !st.ok()) {
      return st;
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<CalibrationConfig> ParseConfig(absl::string_view text,
                                              absl::string_view source) {
  absl::StatusOr<YAML::Node> parsed = internal::ParseYamlText(text, source);
  if (!parsed.ok()) return parsed.status();
  CalibrationConfig config;
  const YAML::Node root = *parsed;
  if (root.IsNull()) return config;  // an empty file: all defaults
  static const char* const kKeys[] = {"nominal",
                                      "frame",
                                      "free",
                                      "priors",
                                      "sigma_mm",
                                      "loss",
                                      "outlier_threshold",
                                      "holdout_folds",
                                      "holdout_seed",
                                      "max_iterations",
                                      "solver_tolerance",
                                      "rank_tolerance",
                                      "weak_condition_number",
                                      "suggest",
                                      nullptr};
  if (absl::Status s = CheckKeys(root, kKeys, source, "the configuration");
      !s.ok()) {
    return s;
  }
  CalibrationOptions& o = config.options;
  if (const YAML::Node n = root["nominal"]; n.IsDefined()) {
    if (absl::Status s = internal::ReadGeometry(n, source, &o.nominal);
        !s.ok()) {
      return s;
    }
  }
  if (const YAML::Node n = root["frame"]; n.IsDefined()) {
    if (absl::Status s = internal::ReadFrame(n, source, &o.nominal_frame);
        !s.ok()) {
      return s;
    }
  }
  if (const YAML::Node n = root["free"]; n.IsDefined()) {
    if (absl::Status s = ReadFree(n, source, &o.parameters); !s.ok()) return s;
  }
  if (const YAML::Node n = root["priors"]; n.IsDefined()) {
    if (absl::Status s = ReadPriors(
            n, source, ToVector(o.nominal, o.nominal_frame), &o.parameters);
        !s.ok()) {
      return s;
    }
  }
  for (const auto& d :
       {std::make_pair("sigma_mm", &o.default_sigma_mm),
        std::make_pair("outlier_threshold", &o.outlier_threshold),
        std::make_pair("solver_tolerance", &o.solver_tolerance),
        std::make_pair("rank_tolerance", &o.rank_tolerance),
        std::make_pair("weak_condition_number", &o.weak_condition_number)}) {
    if (absl::Status s = ReadDouble(root, d.first, source, d.second); !s.ok()) {
      return s;
    }
  }
  if (absl::Status s = ReadInt(root, "holdout_folds", source, &o.holdout_folds);
      !s.ok()) {
    return s;
  }
  if (absl::Status s =
          ReadInt(root, "max_iterations", source, &o.max_iterations);
      !s.ok()) {
    return s;
  }
  if (const YAML::Node n = root["holdout_seed"]; n.IsDefined()) {
    if (!n.IsScalar() || !absl::SimpleAtoi(n.Scalar(), &o.holdout_seed)) {
      return Bad(source, n, "holdout_seed must be a whole number >= 0");
    }
  }
  if (const YAML::Node n = root["loss"]; n.IsDefined()) {
    static const char* const kLossKeys[] = {"type", "scale", nullptr};
    if (absl::Status s = CheckKeys(n, kLossKeys, source, "loss"); !s.ok()) {
      return s;
    }
    if (const YAML::Node t = n["type"]; t.IsDefined()) {
      if (!t.IsScalar() || !LossKindFromName(t.Scalar(), &o.loss)) {
        return Bad(source, t, "loss.type must be none, huber or cauchy");
      }
    }
    if (absl::Status s = ReadDouble(n, "scale", source, &o.loss_scale);
        !s.ok()) {
      return s;
    }
  }
  if (const YAML::Node n = root["suggest"]; n.IsDefined()) {
    static const char* const kSuggestKeys[] = {
        "grid_steps",       "limit_margin_rad", "min_spacing_rad",
        "type1_margin_rad", "type2_margin_rad", nullptr};
    if (absl::Status s = CheckKeys(n, kSuggestKeys, source, "suggest");
        !s.ok()) {
      return s;
    }
    SuggestOptions& so = config.suggest;
    if (absl::Status s = ReadInt(n, "grid_steps", source, &so.grid_steps);
        !s.ok()) {
      return s;
    }
    for (const auto& d :
         {std::make_pair("limit_margin_rad", &so.limit_margin_rad),
          std::make_pair("min_spacing_rad", &so.min_spacing_rad),
          std::make_pair("type1_margin_rad", &so.margins.type1_rad),
          std::make_pair("type2_margin_rad", &so.margins.type2_rad)}) {
      if (absl::Status s = ReadDouble(n, d.first, source, d.second); !s.ok()) {
        return s;
      }
    }
  }
  config.suggest.sigma_mm = o.default_sigma_mm;
  if (absl::Status s = o.Validate(); !s.ok()) {
    return util::WithErrorInfo(
        absl::InvalidArgumentError(absl::StrCat(source, ": ", s.message())),
        util::ErrorReason(s), util::ErrorField(s));
  }
  if (absl::Status s = config.suggest.Validate(); !s.ok()) {
    return util::WithErrorInfo(absl::InvalidArgumentError(absl::StrCat(
                                   source, ": suggest: ", s.message())),
                               util::ErrorReason(s), util::ErrorField(s));
  }
  return config;
}

absl::StatusOr<CalibrationConfig> ReadConfigFile(const std::string& path) {
  std::string text;
  if (absl::Status s = ReadTextFile(path, &text); !s.ok()) return s;
  return ParseConfig(text, path);
}

}  // namespace d2delta::calibration
