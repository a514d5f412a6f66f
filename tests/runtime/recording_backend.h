#ifndef D2DELTA_TESTS_RUNTIME_RECORDING_BACKEND_H_
#define D2DELTA_TESTS_RUNTIME_RECORDING_BACKEND_H_

// A third backend that lives in the test tree: the simulator behind a
// recorder of every setpoint the control loop sent and every power call.
// It plugs in like any backend, by one registration line
// (ServerHooks::more_backends = RegisterRecording(&recording)), which proves
// that nothing in the server knows the built-in ones; motion_service_test
// runs all its tests on it too (ctest prefix "recording.").

#include <cstdint>
#include <memory>
#include <mutex>
#include <utility>
#include <vector>

#include "d2delta/core/backend.h"
#include "d2delta/core/backend_registry.h"
#include "d2delta/core/sim_backend.h"
#include "d2delta/runtime/motion_runtime.h"
#include "d2delta/sim/sim_registration.h"
#include "tests/runtime/forwarding_backend.h"

namespace d2delta::testing {

/// What a RecordingBackend saw. Thread-safe.
class Recording {
 public:
  /// Room for about a minute of setpoints at 1 kHz, reserved up front so
  /// that the loop's WriteSetpoint does not allocate; later ones are
  /// counted, not kept.
  Recording() { setpoints_.reserve(kKept); }

  void AddSetpoint(const core::JointSetpoint& s) {
    std::lock_guard<std::mutex> lock(mu_);
    ++setpoint_count_;
    if (setpoints_.size() < kKept) setpoints_.push_back(s);
  }
  void AddEnable() {
    std::lock_guard<std::mutex> lock(mu_);
    ++enables_;
  }
  void AddDisable() {
    std::lock_guard<std::mutex> lock(mu_);
    ++disables_;
  }

  std::vector<core::JointSetpoint> setpoints() const {
    std::lock_guard<std::mutex> lock(mu_);
    return setpoints_;
  }
  uint64_t setpoint_count() const {
    std::lock_guard<std::mutex> lock(mu_);
    return setpoint_count_;
  }
  int enables() const {
    std::lock_guard<std::mutex> lock(mu_);
    return enables_;
  }
  int disables() const {
    std::lock_guard<std::mutex> lock(mu_);
    return disables_;
  }

 private:
  static constexpr size_t kKept = 60000;
  mutable std::mutex mu_;
  std::vector<core::JointSetpoint> setpoints_;
  uint64_t setpoint_count_ = 0;
  int enables_ = 0;
  int disables_ = 0;
};

/// The simulator (configured by its section) with every call recorded.
class RecordingBackend final : public ForwardingBackend {
 public:
  RecordingBackend(std::unique_ptr<core::Backend> inner, Recording* recording)
      : ForwardingBackend("recording", std::move(inner)),
        recording_(recording) {}

  absl::Status Enable() override {
    recording_->AddEnable();
    return ForwardingBackend::Enable();
  }
  void Disable() override {
    recording_->AddDisable();
    ForwardingBackend::Disable();
  }
  absl::StatusCode WriteSetpoint(const core::JointSetpoint& s) override {
    recording_->AddSetpoint(s);
    return ForwardingBackend::WriteSetpoint(s);
  }

 private:
  Recording* const recording_;
};

/// Registers "recording" (its section is a sim section).
inline runtime::BackendRegistration RegisterRecording(Recording* recording) {
  return [recording](core::BackendRegistry* registry) {
    (void)registry->Register(
        "recording",
        [recording](const core::BackendConfig& c)
            -> absl::StatusOr<std::unique_ptr<core::Backend>> {
          absl::StatusOr<core::SimOptions> options =
              sim::SimOptionsFromConfig(c);
          if (!options.ok()) return options.status();
          return std::make_unique<RecordingBackend>(
              std::make_unique<core::SimBackend>(*options, c.clock), recording);
        });
  };
}

}  // namespace d2delta::testing

#endif  // D2DELTA_TESTS_RUNTIME_RECORDING_BACKEND_H_
