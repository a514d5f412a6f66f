#ifndef D2DELTA_SERVER_SRC_JOG_COMMON_H_
#define D2DELTA_SERVER_SRC_JOG_COMMON_H_

// Internal: what the streaming Jog call and the unary jog sessions
// (StartJog, UpdateJog, EndJog) share, so that both check, command and end a
// jog alike (jog_call.cc, jog_session_calls.cc).

#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "d2delta/core/frames.h"
#include "d2delta/core/jog.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/server/runtime_names.h"
#include "d2delta/server/service_context.h"
#include "d2delta/v1/motion_service.pb.h"
#include "motion_calls.h"
#include "motion_convert.h"

namespace d2delta::server::internal {

/// A checked jog start: the runtime's request and the frame whose axes a
/// Cartesian jog's fractions are.
struct CheckedJogStart {
  JogRequest request;
  core::WorkFrame frame;
};

/// Checks a jog's first message (lease, mode, frame, fractions).
/// @return the lease's error, or INVALID_ARGUMENT naming mode, frame or
///   axis1_fraction / axis2_fraction.
absl::StatusOr<CheckedJogStart> CheckJogStart(const ServiceContext& sc,
                                              const std::string& lease_id,
                                              v1::JogMode mode,
                                              const std::string& frame,
                                              double axis1, double axis2);

/// The fractions of one command, checked ([-1, 1]) and as robot-frame axes
/// (a Cartesian jog's are the frame's). @return INVALID_ARGUMENT naming
/// axis1_fraction or axis2_fraction.
absl::Status JogFractions(core::JogMode mode, const core::WorkFrame& frame,
                          double axis1, double axis2, double out[2]);

/// How an ended jog ended as a call's status: OK when its client ended it
/// (`client_ended`), else ABORTED with the reason (DEADMAN_TIMEOUT,
/// INTERRUPTED, CONTROLLER_FAULT, LEASE_EXPIRED, LEASE_TAKEN) and jog_id.
absl::Status JogEndStatus(const ServiceContext& sc, const core::JogSession& jog,
                          bool client_ended);

/// The inward direction of the jog's last hold in the jog's axes (a
/// Cartesian jog's in its work frame); false when there is none.
bool LastHoldInward(const core::JogSession& jog, const core::WorkFrame& frame,
                    v1::JogDirection* out);

/// Fills a jog's summary (JogResponse or EndJogResponse: the same fields)
/// with where it came to rest.
template <typename Summary>
void FillJogSummary(const ServiceContext& sc, const core::JogSession& jog,
                    const core::WorkFrame& frame, int64_t commands,
                    int64_t start_ns, Summary* out) {
  MotionRuntime& rt = *sc.motion;
  const core::ControllerSnapshot snap = rt.controller().Snapshot();
  out->set_end_reason(core::ToString(jog.end_reason()));
  out->set_limit_holds(jog.hold_count());
  out->set_last_limit(jog.last_hold());
  v1::JogDirection inward;
  if (LastHoldInward(jog, frame, &inward)) {
    *out->mutable_last_limit_inward() = inward;
  }
  *out->mutable_final_joints() = server::ToProto(snap.commanded);
  if (absl::StatusOr<core::Configuration> c =
          core::ForwardKinematics(*sc.geometry->Get(), snap.commanded);
      c.ok()) {
    *out->mutable_final_tool() = server::ToProto(c->tool);
  }
  out->set_commands(commands);
  *out->mutable_duration() = SecondsToDuration(
      static_cast<double>(rt.clock().NowNs() - start_ns) * 1e-9);
}

}  // namespace d2delta::server::internal

#endif  // D2DELTA_SERVER_SRC_JOG_COMMON_H_
