// The debug service (simulator fault injection; off unless configured).

#include "absl/strings/str_cat.h"
#include "d2delta/server/motion_runtime.h"
#include "d2delta/server/services.h"
#include "d2delta/server/status_mapping.h"
#include "unary.h"

namespace d2delta::server {

grpc::ServerUnaryReactor* DebugServiceImpl::InjectFault(
    grpc::CallbackServerContext* ctx, const v1::InjectFaultRequest* request,
    v1::InjectFaultResponse* response) {
  return internal::Unary(
      ctx, sc_, "InjectFault", *request, response, [&]() -> absl::Status {
        core::SimBackend* sim = sc_.motion->sim();
        if (sim == nullptr) {
          return absl::FailedPreconditionError(
              absl::StrCat("backend \"", sc_.motion->backend_name(),
                           "\" has no fault injection (only \"sim\")"));
        }
        const bool clear = request->clear();
        switch (request->fault()) {
          case v1::SIMULATED_FAULT_DRIVE_THETA1:
          case v1::SIMULATED_FAULT_DRIVE_THETA4:
          case v1::SIMULATED_FAULT_ENCODER_DROPOUT:
          case v1::SIMULATED_FAULT_COMM_TIMEOUT: {
            const core::SimFault f =
                request->fault() == v1::SIMULATED_FAULT_DRIVE_THETA1
                    ? core::SimFault::kDriveTheta1
                : request->fault() == v1::SIMULATED_FAULT_DRIVE_THETA4
                    ? core::SimFault::kDriveTheta4
                : request->fault() == v1::SIMULATED_FAULT_ENCODER_DROPOUT
                    ? core::SimFault::kEncoderDropout
                    : core::SimFault::kCommTimeout;
            if (clear) {
              sim->ClearFault(f);
            } else {
              sim->InjectFault(f);
            }
            break;
          }
          case v1::SIMULATED_FAULT_EMERGENCY_STOP:
            sim->SetEmergencyStop(!clear);
            break;
          default:
            return InvalidField("fault",
                                absl::StrCat("fault = ", request->fault(),
                                             " is not a simulated fault"));
        }
        sc_.log->Warning(
            "debug", absl::StrCat("fault=", request->fault(), " clear=", clear,
                                  " peer=", ctx->peer()));
        return absl::OkStatus();
      });
}

}  // namespace d2delta::server
