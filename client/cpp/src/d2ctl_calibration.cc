#include "d2ctl_calibration.h"

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include <cstdio>

#include "absl/strings/str_cat.h"
#include "d2ctl_calibration_job.h"
#include "d2ctl_capture.h"
#include "d2ctl_common.h"
#include "d2delta/util/file_text.h"

namespace d2delta::client::cli {
namespace {

namespace v1 = d2delta::v1;
namespace pb = google::protobuf;

// The geometry to apply: a file holding a d2delta.v1.Geometry in JSON, or
// a JSON object with one under "calibrated_geometry" (d2calib's result) or
// "geometry". Only lengths and offsets are taken from a result: limits and
// modes stay the configuration's.
absl::StatusOr<v1::Geometry> ReadGeometry(const std::string& path) {
  absl::StatusOr<std::string> read = util::ReadFileText(path, "geometry file");
  if (!read.ok()) return read.status();
  const std::string& text = *read;
  pb::util::JsonParseOptions strict;
  v1::Geometry g;
  if (pb::util::JsonStringToMessage(text, &g, strict).ok()) return g;
  pb::Struct root;
  if (!pb::util::JsonStringToMessage(text, &root).ok()) {
    return absl::InvalidArgumentError(absl::StrCat(path, " is not JSON"));
  }
  auto it = root.fields().find("calibrated_geometry");
  if (it == root.fields().end()) it = root.fields().find("geometry");
  if (it == root.fields().end() || !it->second.has_struct_value()) {
    return absl::InvalidArgumentError(absl::StrCat(
        path, ": neither a d2delta.v1.Geometry nor a d2calib result"));
  }
  const auto& f = it->second.struct_value().fields();
  auto number = [&](const char* key, void (v1::Geometry::*set)(double)) {
    auto v = f.find(key);
    if (v != f.end() && v->second.has_number_value()) {
      (g.*set)(v->second.number_value());
    }
  };
  number("l1_mm", &v1::Geometry::set_l1_mm);
  number("l2_mm", &v1::Geometry::set_l2_mm);
  number("l3_mm", &v1::Geometry::set_l3_mm);
  number("l4_mm", &v1::Geometry::set_l4_mm);
  number("l5_mm", &v1::Geometry::set_l5_mm);
  number("l6_mm", &v1::Geometry::set_l6_mm);
  number("theta1_offset_rad", &v1::Geometry::set_theta1_offset_rad);
  number("theta4_offset_rad", &v1::Geometry::set_theta4_offset_rad);
  return g;
}

void PrintVersion(const v1::CalibrationVersion& v) {
  const v1::Geometry& g = v.geometry();
  std::printf(
      "%s v%d  %s\n    L1 %.6f  L2 %.6f  L3 %.6f  L4 %.6f  L5 %.6f  L6 %.6f mm"
      "  offsets (%.6g, %.6g) rad\n",
      v.current() ? "*" : " ", v.version(), v.source().c_str(), g.l1_mm(),
      g.l2_mm(), g.l3_mm(), g.l4_mm(), g.l5_mm(), g.l6_mm(),
      g.theta1_offset_rad(), g.theta4_offset_rad());
}

}  // namespace

CalibrationCommands AddCalibrationCommands(CLI::App& app, CalibrationArgs& a) {
  CLI::App* cal = app.add_subcommand(
      "calibrate",
      "calibration: capture, fit jobs, and applied versions (list, apply, "
      "rollback)");
  cal->require_subcommand(1);
  CalibrationCommands c;
  c.list = cal->add_subcommand("list", "every version, * = in use");
  c.apply = cal->add_subcommand("apply", "apply a geometry (needs the lease)");
  CLI::Option* file = c.apply->add_option(
      "file", a.file, "d2delta.v1.Geometry JSON, or a d2calib result");
  CLI::Option* job = c.apply->add_option(
      "--job", a.job, "instead of a file: a server job (calibrationJobs/N)");
  file->excludes(job);
  c.apply->callback([file, job] {
    if (file->count() == 0 && job->count() == 0) {
      throw CLI::ValidationError("apply", "give a FILE or --job NAME");
    }
  });
  c.apply->add_option("--source", a.source, "note kept with the version");
  c.rollback = cal->add_subcommand("rollback", "re-apply an earlier version");
  c.rollback->add_option("version", a.version, "0: the nominal geometry")
      ->required();
  AddCaptureCommand(*cal);
  AddCalibrationJobCommands(*cal);
  return c;
}

std::optional<int> RunCalibrationCommand(Client& client,
                                         const CalibrationCommands& c,
                                         const CalibrationArgs& a,
                                         const std::string& holder) {
  if (std::optional<int> code = RunCaptureCommand(client, holder)) return code;
  if (std::optional<int> code = RunCalibrationJobCommand(client, holder)) {
    return code;
  }
  if (c.list->parsed()) {
    return Show(client.ListCalibrations(),
                [](const v1::ListCalibrationsResponse& r) {
                  for (const auto& v : r.versions()) PrintVersion(v);
                  return 0;
                });
  }
  if (!c.apply->parsed() && !c.rollback->parsed()) return std::nullopt;
  absl::StatusOr<std::unique_ptr<Lease>> lease = client.TakeLease(holder);
  if (!lease.ok()) return Fail(lease.status());
  int code;
  if (c.apply->parsed() && !a.job.empty()) {
    code = ApplyJobResult(client, a.job);
  } else if (c.apply->parsed()) {
    absl::StatusOr<v1::Geometry> g = ReadGeometry(a.file);
    if (!g.ok()) {
      (*lease)->Release();
      return Fail(g.status());
    }
    v1::ApplyCalibrationRequest req;
    req.set_lease_id(client.lease_id());
    *req.mutable_geometry() = *g;
    req.set_source(a.source.empty() ? absl::StrCat("d2ctl apply ", a.file)
                                    : a.source);
    code = Show(client.ApplyCalibration(req),
                [](const v1::ApplyCalibrationResponse& r) {
                  PrintVersion(r.applied());
                  return 0;
                });
  } else {
    v1::RollbackCalibrationRequest req;
    req.set_lease_id(client.lease_id());
    req.set_version(a.version);
    code = Show(client.RollbackCalibration(req),
                [](const v1::RollbackCalibrationResponse& r) {
                  PrintVersion(r.applied());
                  return 0;
                });
  }
  (*lease)->Release();
  return code;
}

}  // namespace d2delta::client::cli
