// The debug service: fault injection through the backend's FaultInjector
// capability (on by default only when the backend has one).

#include "absl/strings/str_cat.h"
#include "d2delta/server/runtime_names.h"
#include "d2delta/server/services.h"
#include "d2delta/server/status_mapping.h"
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
                                  " peer=", ctx->peer()));
        return absl::OkStatus();
      });
}

}  // namespace d2delta::server
