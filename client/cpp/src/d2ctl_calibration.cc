#include "d2ctl_calibration.h"

#include <google/protobuf/util/json_util.h>

#include <cstdio>

#include "absl/strings/str_cat.h"
#include "d2ctl_calibration_job.h"
#include "d2ctl_capture.h"
#include "d2ctl_common.h"
#include "d2delta/calibration/result_json.h"
#include "d2delta/config/v1/server_config.pb.h"
#include "d2delta/util/file_text.h"

namespace d2delta::client::cli {
namespace {

namespace v1 = d2delta::v1;
namespace pb = google::protobuf;

// Only the lengths and offsets of `g`: limits and modes stay the
// configuration's.
v1::Geometry LengthsAndOffsets(const v1::Geometry& g) {
  v1::Geometry out;
  if (g.has_l1_mm()) out.set_l1_mm(g.l1_mm());
  if (g.has_l2_mm()) out.set_l2_mm(g.l2_mm());
  if (g.has_l3_mm()) out.set_l3_mm(g.l3_mm());
  if (g.has_l4_mm()) out.set_l4_mm(g.l4_mm());
  if (g.has_l5_mm()) out.set_l5_mm(g.l5_mm());
  if (g.has_l6_mm()) out.set_l6_mm(g.l6_mm());
  if (g.has_theta1_offset_rad()) {
    out.set_theta1_offset_rad(g.theta1_offset_rad());
  }
  if (g.has_theta4_offset_rad()) {
    out.set_theta4_offset_rad(g.theta4_offset_rad());
  }
  return out;
}

// The geometry to apply, from a file holding a d2delta.v1.Geometry in JSON
// (all of it), a calibration result (d2calib's or `calibrate fit --out`'s,
// read as d2calib reads it: calibration/result_json.h; also the format
// before issue 16) or a version record of the state directory
// (calibrations/vNNNN.json); of the last two only the lengths and offsets.
absl::StatusOr<v1::Geometry> ReadGeometry(const std::string& path) {
  absl::StatusOr<std::string> read = util::ReadFileText(path, "geometry file");
  if (!read.ok()) return read.status();
  const std::string& text = *read;
  v1::Geometry g;
  if (pb::util::JsonStringToMessage(text, &g).ok()) return g;
  absl::StatusOr<v1::CalibrationResult> result =
      calibration::ResultFromJson(text, path);
  if (result.ok()) return LengthsAndOffsets(result->calibrated_geometry());
  config::v1::AppliedGeometry version;
  if (pb::util::JsonStringToMessage(text, &version).ok()) {
    return LengthsAndOffsets(version.geometry());
  }
  return absl::InvalidArgumentError(absl::StrCat(
      path,
      ": neither a d2delta.v1.Geometry, a calibration result nor a "
      "calibration version (",
      result.status().message(), ")"));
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
