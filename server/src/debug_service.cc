// The debug service: fault injection through the backend's FaultInjector
// capability (on by default only when the backend has one).

#include "absl/strings/str_cat.h"
#include "d2delta/server/reply_delays.h"
#include "d2delta/server/runtime_names.h"
#include "d2delta/server/services.h"
#include "d2delta/server/status_mapping.h"
#include "motion_convert.h"
#include "unary.h"

namespace d2delta::server {

grpc::ServerUnaryReactor* DebugServiceImpl::InjectFault(
    grpc::CallbackServerContext* ctx, const v1::InjectFaultRequest* request,
    v1::InjectFaultResponse* response) {
  return internal::Unary(
      ctx, sc_, "InjectFault", *request, response, [&]() -> absl::Status {
        core::FaultInjector* faults = sc_.motion->fault_injector();
        if (faults == nullptr) {
          return util::WithErrorInfo(
              absl::FailedPreconditionError(absl::StrCat(
                  "backend \"", sc_.motion->backend_name(),
                  "\" has no fault injection (the simulator has)")),
              util::kReasonNotSupported);
        }
        const bool clear = request->clear();
        core::InjectedFault fault;
        switch (request->fault()) {
          case v1::SIMULATED_FAULT_DRIVE_THETA1:
            fault = core::InjectedFault::kDriveTheta1;
            break;
          case v1::SIMULATED_FAULT_DRIVE_THETA4:
            fault = core::InjectedFault::kDriveTheta4;
            break;
          case v1::SIMULATED_FAULT_ENCODER_DROPOUT:
            fault = core::InjectedFault::kEncoderDropout;
            break;
          case v1::SIMULATED_FAULT_COMM_TIMEOUT:
            fault = core::InjectedFault::kCommTimeout;
            break;
          case v1::SIMULATED_FAULT_EMERGENCY_STOP:
            fault = core::InjectedFault::kEmergencyStop;
            break;
          default:
            return InvalidField("fault",
                                absl::StrCat("fault = ", request->fault(),
                                             " is not a simulated fault"));
        }
        faults->SetFault(fault, !clear);
        sc_.log->Warning(
            "debug", absl::StrCat("fault=", request->fault(), " clear=", clear,
                                  " peer=", internal::PeerOf(ctx)));
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* DebugServiceImpl::DelayReplies(
    grpc::CallbackServerContext* ctx, const v1::DelayRepliesRequest* request,
    v1::DelayRepliesResponse* response) {
  return internal::Unary(
      ctx, sc_, "DelayReplies", *request, response, [&]() -> absl::Status {
        if (sc_.reply_delays == nullptr) {
          return util::WithErrorInfo(
              absl::FailedPreconditionError("this server has no reply delays"),
              util::kReasonNotSupported);
        }
        const int64_t ns = internal::DurationToNs(request->delay());
        if (ns < 0 || ns > 60'000'000'000) {
          return InvalidField("delay", "delay must be in [0, 60] s");
        }
        sc_.reply_delays->Set(request->method(), ns, request->count());
        sc_.log->Warning(
            "debug", absl::StrCat("delay_replies method=", request->method(),
                                  " delay_s=", static_cast<double>(ns) * 1e-9,
                                  " count=", request->count()));
        return absl::OkStatus();
      });
}

}  // namespace d2delta::server
