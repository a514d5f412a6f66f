#ifndef D2DELTA_TESTS_RUNTIME_FORWARDING_BACKEND_H_
#define D2DELTA_TESTS_RUNTIME_FORWARDING_BACKEND_H_

// A backend that forwards every call, capabilities included, to another:
// the base of the test tree's backends (held_backend.h, recording_backend.h),
// which override only the calls they watch.

#include <memory>
#include <string>
#include <utility>

#include "d2delta/core/backend.h"

namespace d2delta::testing {

class ForwardingBackend : public core::Backend {
 public:
  ForwardingBackend(std::string name, std::unique_ptr<core::Backend> inner)
      : name_(std::move(name)), inner_(std::move(inner)) {}

  std::string name() const override { return name_; }
  core::BackendCapabilities capabilities() const override {
    return inner_->capabilities();
  }
  absl::Status Open() override { return inner_->Open(); }
  void Close() override { inner_->Close(); }
  absl::Status Enable() override { return inner_->Enable(); }
  void Disable() override { inner_->Disable(); }
  void QuickStop() override { inner_->QuickStop(); }
  absl::StatusCode ReadState(core::JointState* state) override {
    return inner_->ReadState(state);
  }
  absl::StatusCode WriteSetpoint(const core::JointSetpoint& s) override {
    return inner_->WriteSetpoint(s);
  }
  absl::Status ResetFaults() override { return inner_->ResetFaults(); }
  bool referenced() const override { return inner_->referenced(); }
  bool emergency_stop_active() const override {
    return inner_->emergency_stop_active();
  }
  absl::Status SetDigitalOutput(int index, bool value) override {
    return inner_->SetDigitalOutput(index, value);
  }
  const core::BusDiagnosticsSource* diagnostics() const override {
    return inner_->diagnostics();
  }
  core::FaultInjector* fault_injector() override {
    return inner_->fault_injector();
  }
  core::SetpointAuditor* setpoint_auditor() override {
    return inner_->setpoint_auditor();
  }

 private:
  const std::string name_;
  std::unique_ptr<core::Backend> inner_;
};

}  // namespace d2delta::testing

#endif  // D2DELTA_TESTS_RUNTIME_FORWARDING_BACKEND_H_
