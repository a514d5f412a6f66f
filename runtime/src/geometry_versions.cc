#include "d2delta/runtime/geometry_versions.h"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "atomic_file.h"
#include "d2delta/config/v1/server_config.pb.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/runtime/config.h"
#include "d2delta/runtime/convert.h"
#include "d2delta/util/error_info.h"
#include "d2delta/util/file_text.h"

namespace d2delta::runtime {
namespace {

// A geometry that fails the self-test cannot be applied (error_reason.proto).
absl::Status SelfTestFailed(const std::string& message) {
  return util::WithErrorInfo(absl::FailedPreconditionError(message),
                             util::kReasonCalibrationNotApplicable);
}

namespace fs = std::filesystem;

// Grid of the self-test and its tolerance.
constexpr int kSelfTestGrid = 41;
constexpr double kSelfTestToleranceRad = 1e-9;

std::string VersionFile(const std::string& dir, int version) {
  return absl::StrFormat("%s/calibrations/v%04d.json", dir, version);
}

std::string Json(const google::protobuf::Message& m) {
  std::string out;
  google::protobuf::util::JsonPrintOptions o;
  o.preserve_proto_field_names = true;
  o.add_whitespace = true;
  (void)google::protobuf::util::MessageToJsonString(m, &out, o);
  return out;
}

bool SameSpec(const core::GeometrySpec& a, const core::GeometrySpec& b) {
  return ToProto(a).SerializeAsString() == ToProto(b).SerializeAsString();
}

}  // namespace

absl::Status KinematicsSelfTest(const core::RobotGeometry& g) {
  const core::JointLimits& l = g.limits();
  int assembled = 0, total = 0;
  double worst = 0.0;
  for (int i = 0; i < kSelfTestGrid; ++i) {
    for (int k = 0; k < kSelfTestGrid; ++k) {
      ++total;
      const core::JointAngles q{
          l.theta1_min_rad +
              (l.theta1_max_rad - l.theta1_min_rad) * i / (kSelfTestGrid - 1),
          l.theta4_min_rad +
              (l.theta4_max_rad - l.theta4_min_rad) * k / (kSelfTestGrid - 1)};
      absl::StatusOr<core::Configuration> c = core::ForwardKinematics(g, q);
      if (!c.ok() || c->working_mode != g.working_mode()) continue;
      absl::StatusOr<core::JointAngles> back =
          core::InverseKinematics(g, c->tool, g.working_mode());
      if (!back.ok()) {
        return SelfTestFailed(absl::StrCat("self-test: IK fails at the FK of (",
                                           q.theta1_rad, ", ", q.theta4_rad,
                                           ") rad: ", back.status().message()));
      }
      ++assembled;
      worst = std::max(
          {worst,
           std::fabs(std::remainder(back->theta1_rad - q.theta1_rad, 2 * M_PI)),
           std::fabs(
               std::remainder(back->theta4_rad - q.theta4_rad, 2 * M_PI))});
    }
  }
  if (worst > kSelfTestToleranceRad) {
    return SelfTestFailed(absl::StrCat("self-test: FK -> IK round trip error ",
                                       worst, " rad exceeds ",
                                       kSelfTestToleranceRad));
  }
  if (assembled * 4 < total) {
    return SelfTestFailed(
        absl::StrCat("self-test: only ", assembled, " of ", total,
                     " joint-grid poses assemble in the configured modes"));
  }
  return absl::OkStatus();
}

GeometryVersions::GeometryVersions(std::string state_dir,
                                   core::GeometrySpec nominal,
                                   GeometryStore* store)
    : dir_(std::move(state_dir)), nominal_(nominal), store_(store) {
  std::error_code ec;
  for (int v = 1;; ++v) {
    absl::StatusOr<std::optional<std::string>> text =
        util::ReadFileIfExists(VersionFile(dir_, v));
    if (!text.ok() || !text->has_value()) break;
    config::v1::AppliedGeometry a;
    if (!google::protobuf::util::JsonStringToMessage(**text, &a).ok()) {
      break;
    }
    absl::StatusOr<core::GeometrySpec> spec =
        MergeGeometry(a.geometry(), nominal_, "geometry");
    if (!spec.ok()) break;
    versions_.push_back({v, a.source(), a.applied_unix_s(), *spec});
  }
  // Which one is in use: the newest whose geometry is the store's.
  const core::GeometrySpec in_use = store_->Get()->spec();
  for (const GeometryVersion& v : versions_) {
    if (SameSpec(v.spec, in_use)) current_ = v.version;
  }
}

absl::StatusOr<GeometryVersion> GeometryVersions::Apply(
    const core::GeometrySpec& spec, const std::string& source) {
  absl::StatusOr<core::RobotGeometry> g = core::RobotGeometry::Create(spec);
  if (!g.ok()) return g.status();
  if (absl::Status s = KinematicsSelfTest(*g); !s.ok()) return s;
  std::lock_guard<std::mutex> lock(mu_);
  std::error_code ec;
  fs::create_directories(dir_ + "/calibrations", ec);
  GeometryVersion v;
  v.version = versions_.empty() ? 1 : versions_.back().version + 1;
  v.source = source;
  v.applied_unix_s = absl::ToUnixSeconds(absl::Now());
  v.spec = spec;
  config::v1::AppliedGeometry record;
  record.set_version(v.version);
  record.set_source(source);
  record.set_applied_unix_s(v.applied_unix_s);
  *record.mutable_geometry() = ToProto(spec);
  if (absl::Status s = internal::WriteFileAtomically(
          VersionFile(dir_, v.version), Json(record));
      !s.ok()) {
    return s;
  }
  if (absl::Status s = internal::WriteFileAtomically(
          dir_ + "/" + kStateGeometryFile, Json(ToProto(spec)));
      !s.ok()) {
    // Not applied: a restart must not list it as a version.
    fs::remove(VersionFile(dir_, v.version), ec);
    return s;
  }
  store_->Set(*g, absl::StrCat(dir_, "/", kStateGeometryFile, " (v", v.version,
                               ": ", source, ")"));
  versions_.push_back(v);
  current_ = v.version;
  return v;
}

absl::StatusOr<GeometryVersion> GeometryVersions::Rollback(int version) {
  core::GeometrySpec spec;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (version == 0) {
      spec = nominal_;
    } else {
      auto it = std::find_if(
          versions_.begin(), versions_.end(),
          [&](const GeometryVersion& v) { return v.version == version; });
      if (it == versions_.end()) {
        return util::Error(
            absl::NotFoundError(absl::StrCat(
                "calibration version ", version, " is not known (versions 0..",
                versions_.empty() ? 0 : versions_.back().version, ")")),
            util::kReasonUnknownId, {{util::kMetaValue, absl::StrCat(version)}},
            "version");
      }
      spec = it->spec;
    }
  }
  return Apply(spec, absl::StrCat("rollback to v", version));
}

std::vector<GeometryVersion> GeometryVersions::List() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<GeometryVersion> out;
  out.push_back({0, "nominal (config file)", 0, nominal_});
  out.insert(out.end(), versions_.begin(), versions_.end());
  return out;
}

int GeometryVersions::current() const {
  std::lock_guard<std::mutex> lock(mu_);
  return current_;
}

}  // namespace d2delta::runtime
