#include "geometry_io.h"

#include <string>

#include "absl/strings/str_cat.h"
#include "d2delta/util/error_info.h"
#include "yaml_util.h"

namespace d2delta::calibration::internal {
namespace {

absl::Status BadMode(absl::string_view source, const YAML::Node& n,
                     absl::string_view key, absl::string_view allowed) {
  return util::WithErrorInfo(
      absl::InvalidArgumentError(absl::StrCat(
          Where(source, n), ": ", key, " = '",
          n.IsScalar() ? n.Scalar() : "(not a scalar)", "' must be ", allowed)),
      util::kReasonInvalidValue, std::string(key));
}

absl::Status ReadElbow(const YAML::Node& map, const char* key,
                       absl::string_view source, core::ElbowMode* mode) {
  const YAML::Node n = map[key];
  if (!n.IsDefined()) return absl::OkStatus();
  if (n.IsScalar() && (n.Scalar() == "out" || n.Scalar() == "in")) {
    *mode = n.Scalar() == "out" ? core::ElbowMode::kOut : core::ElbowMode::kIn;
    return absl::OkStatus();
  }
  return BadMode(source, n, key, "'out' or 'in'");
}

}  // namespace

absl::Status ReadGeometry(const YAML::Node& node, absl::string_view source,
                          core::GeometrySpec* g) {
  static const char* const kKeys[] = {"l1_mm",
                                      "l2_mm",
                                      "l3_mm",
                                      "l4_mm",
                                      "l5_mm",
                                      "l6_mm",
                                      "theta1_offset_rad",
                                      "theta4_offset_rad",
                                      "limits",
                                      "assembly_mode",
                                      "working_mode",
                                      nullptr};
  if (absl::Status s = CheckKeys(node, kKeys, source, "the geometry");
      !s.ok()) {
    return s;
  }
  const struct {
    const char* key;
    double* value;
  } doubles[] = {{"l1_mm", &g->l1_mm},
                 {"l2_mm", &g->l2_mm},
                 {"l3_mm", &g->l3_mm},
                 {"l4_mm", &g->l4_mm},
                 {"l5_mm", &g->l5_mm},
                 {"l6_mm", &g->l6_mm},
                 {"theta1_offset_rad", &g->theta1_offset_rad},
                 {"theta4_offset_rad", &g->theta4_offset_rad}};
  for (const auto& d : doubles) {
    if (absl::Status s = ReadDouble(node, d.key, source, d.value); !s.ok()) {
      return s;
    }
  }
  if (const YAML::Node lim = node["limits"]; lim.IsDefined()) {
    static const char* const kLimitKeys[] = {"theta1_min_rad", "theta1_max_rad",
                                             "theta4_min_rad", "theta4_max_rad",
                                             nullptr};
    if (absl::Status s = CheckKeys(lim, kLimitKeys, source, "limits");
        !s.ok()) {
      return s;
    }
    const struct {
      const char* key;
      double* value;
    } limits[] = {{"theta1_min_rad", &g->limits.theta1_min_rad},
                  {"theta1_max_rad", &g->limits.theta1_max_rad},
                  {"theta4_min_rad", &g->limits.theta4_min_rad},
                  {"theta4_max_rad", &g->limits.theta4_max_rad}};
    for (const auto& d : limits) {
      if (absl::Status s = ReadDouble(lim, d.key, source, d.value); !s.ok()) {
        return s;
      }
    }
  }
  if (const YAML::Node n = node["assembly_mode"]; n.IsDefined()) {
    if (!(n.IsScalar() && (n.Scalar() == "down" || n.Scalar() == "up"))) {
      return BadMode(source, n, "assembly_mode", "'down' or 'up'");
    }
    g->assembly_mode = n.Scalar() == "down" ? core::AssemblyMode::kDown
                                            : core::AssemblyMode::kUp;
  }
  if (const YAML::Node wm = node["working_mode"]; wm.IsDefined()) {
    static const char* const kModeKeys[] = {"left", "right", nullptr};
    if (absl::Status s = CheckKeys(wm, kModeKeys, source, "working_mode");
        !s.ok()) {
      return s;
    }
    if (absl::Status s = ReadElbow(wm, "left", source, &g->working_mode.left);
        !s.ok()) {
      return s;
    }
    if (absl::Status s = ReadElbow(wm, "right", source, &g->working_mode.right);
        !s.ok()) {
      return s;
    }
  }
  return absl::OkStatus();
}

absl::Status ReadFrame(const YAML::Node& node, absl::string_view source,
                       DeviceFrame* f) {
  static const char* const kKeys[] = {"x_mm", "y_mm", "rotation_rad", nullptr};
  if (absl::Status s = CheckKeys(node, kKeys, source, "the device frame");
      !s.ok()) {
    return s;
  }
  if (absl::Status s = ReadDouble(node, "x_mm", source, &f->x_mm); !s.ok()) {
    return s;
  }
  if (absl::Status s = ReadDouble(node, "y_mm", source, &f->y_mm); !s.ok()) {
    return s;
  }
  return ReadDouble(node, "rotation_rad", source, &f->rotation_rad);
}

}  // namespace d2delta::calibration::internal
