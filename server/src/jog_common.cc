#include "jog_common.h"

#include <array>
#include <cmath>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "d2delta/server/status_mapping.h"

namespace d2delta::server::internal {

absl::Status JogFractions(core::JogMode mode, const core::WorkFrame& frame,
                          double axis1, double axis2, double out[2]) {
  const char* names[2] = {"axis1_fraction", "axis2_fraction"};
  const double v[2] = {axis1, axis2};
  for (int i = 0; i < 2; ++i) {
    if (!std::isfinite(v[i]) || v[i] < -1.0 || v[i] > 1.0) {
      return util::Error(
          absl::InvalidArgumentError(
              absl::StrCat(names[i], " = ", v[i], " must be in [-1, 1]")),
          util::kReasonInvalidValue,
          {{util::kMetaValue, absl::StrCat(v[i])}, {util::kMetaLimit, "1"}},
          names[i]);
    }
  }
  if (mode == core::JogMode::kCartesian) {
    const core::Point2Mm r = frame.VectorToRobot({axis1, axis2});
    out[0] = r.x_mm;
    out[1] = r.y_mm;
  } else {
    out[0] = axis1;
    out[1] = axis2;
  }
  return absl::OkStatus();
}

bool LastHoldInward(const core::JogSession& jog, const core::WorkFrame& frame,
                    v1::JogDirection* out) {
  const std::array<double, 2> inward = jog.last_hold_inward();
  core::Point2Mm d{inward[0], inward[1]};
  if (jog.hold_count() == 0 || (d.x_mm == 0.0 && d.y_mm == 0.0)) return false;
  if (jog.options().mode == core::JogMode::kCartesian) {
    d = frame.VectorFromRobot(d);
  }
  out->set_axis1(d.x_mm);
  out->set_axis2(d.y_mm);
  return true;
}

absl::StatusOr<CheckedJogStart> CheckJogStart(const ServiceContext& sc,
                                              const std::string& lease_id,
                                              v1::JogMode mode,
                                              const std::string& frame,
                                              double axis1, double axis2) {
  MotionRuntime& rt = *sc.motion;
  if (absl::Status s = rt.leases().Check(lease_id); !s.ok()) return s;
  CheckedJogStart out;
  switch (mode) {
    case v1::JOG_MODE_JOINT:
      out.request.mode = core::JogMode::kJoint;
      break;
    case v1::JOG_MODE_CARTESIAN:
      out.request.mode = core::JogMode::kCartesian;
      break;
    default:
      return InvalidField(
          "mode",
          absl::StrCat("mode = ", mode,
                       " must be JOG_MODE_JOINT or JOG_MODE_CARTESIAN"));
  }
  if (out.request.mode == core::JogMode::kCartesian) {
    absl::StatusOr<core::WorkFrame> f =
        sc.cell->Snapshot()->Frame("frame", frame);
    if (!f.ok()) return f.status();
    out.frame = *f;
  } else if (!frame.empty()) {
    return InvalidField("frame", "a joint jog has no frame");
  }
  double f[2] = {0.0, 0.0};
  if (absl::Status s =
          JogFractions(out.request.mode, out.frame, axis1, axis2, f);
      !s.ok()) {
    return s;
  }
  out.request.fraction1 = f[0];
  out.request.fraction2 = f[1];
  out.request.geometry = sc.geometry->Get();
  out.request.margins = sc.settings->default_margins;
  out.request.lease_id = lease_id;
  return out;
}

absl::Status JogEndStatus(const ServiceContext& sc, const core::JogSession& jog,
                          bool client_ended) {
  const core::JogEndReason reason = jog.end_reason();
  if (reason == core::JogEndReason::kClientEnded && client_ended) {
    return absl::OkStatus();
  }
  MotionRuntime& rt = *sc.motion;
  std::string why = core::ToString(reason);
  const char* code = util::kReasonInterrupted;
  std::vector<std::pair<absl::string_view, std::string>> facts = {
      {util::kMetaJogId, absl::StrCat(jog.id())}};
  const double timeout_ms =
      static_cast<double>(rt.settings().jog_timeout_ns) * 1e-6;
  if (reason == core::JogEndReason::kDeadman) {
    why = absl::StrCat(why, " (", timeout_ms, " ms)");
    code = util::kReasonDeadmanTimeout;
    facts.emplace_back(util::kMetaLimit, absl::StrCat(timeout_ms));
  } else if (reason == core::JogEndReason::kFault) {
    const core::ControllerSnapshot snap = rt.controller().Snapshot();
    why = absl::StrCat(why, ": ", core::ToString(snap.fault));
    code = util::kReasonControllerFault;
    facts.emplace_back(util::kMetaFault, core::ToString(snap.fault));
  } else if (reason == core::JogEndReason::kLeaseLapsed) {
    code = util::kReasonLeaseExpired;
  } else if (reason == core::JogEndReason::kLeaseTaken) {
    code = util::kReasonLeaseTaken;
  }
  absl::Status ended = util::WithErrorInfo(
      absl::AbortedError(absl::StrCat("jog ", jog.id(), " ended: ", why)),
      code);
  for (const auto& [key, value] : facts) {
    ended = util::WithErrorMetadata(std::move(ended), key, value);
  }
  return ended;
}

}  // namespace d2delta::server::internal
