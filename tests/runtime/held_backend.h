#ifndef D2DELTA_TESTS_RUNTIME_HELD_BACKEND_H_
#define D2DELTA_TESTS_RUNTIME_HELD_BACKEND_H_

// A simulated robot whose control loop a test can hold: while the gate is
// held, the loop's next ReadState waits at it, so no cycle completes, no
// state changes and nothing waiting for the loop can finish, however long
// the test takes. Registered as the backend "held-sim" (RegisterHeldSim).

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <utility>

#include "d2delta/core/backend.h"
#include "d2delta/core/backend_registry.h"
#include "d2delta/core/sim_backend.h"
#include "d2delta/runtime/motion_runtime.h"
#include "d2delta/sim/sim_registration.h"
#include "tests/runtime/forwarding_backend.h"

namespace d2delta::testing {

class LoopGate {
 public:
  void Hold() {
    std::lock_guard<std::mutex> lock(mu_);
    held_ = true;
  }
  void Release() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      held_ = false;
    }
    cv_.notify_all();
  }
  /// Whether the loop is waiting at the gate within `timeout` (a hang
  /// guard, not a measurement).
  bool AwaitLoopHeld(std::chrono::seconds timeout = std::chrono::seconds(30)) {
    std::unique_lock<std::mutex> lock(mu_);
    return cv_.wait_for(lock, timeout, [this] { return loop_waiting_; });
  }
  /// Backend::Enable calls so far (a call waiting for the loop to enable
  /// has made its request once this counts it).
  int enable_calls() const { return enable_calls_.load(); }
  /// A backend whose drives lost their reference (homing) when false.
  void SetReferenced(bool referenced) { referenced_.store(referenced); }
  bool referenced() const { return referenced_.load(); }
  void CountEnable() { enable_calls_.fetch_add(1); }
  /// Called by the loop (ReadState): waits while held.
  void Pass() {
    std::unique_lock<std::mutex> lock(mu_);
    if (!held_) return;
    loop_waiting_ = true;
    cv_.notify_all();
    cv_.wait(lock, [this] { return !held_; });
    loop_waiting_ = false;
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  bool held_ = false;
  bool loop_waiting_ = false;
  std::atomic<int> enable_calls_{0};
  std::atomic<bool> referenced_{true};
};

/// The simulator, with ReadState behind a LoopGate.
class HeldBackend final : public ForwardingBackend {
 public:
  HeldBackend(std::unique_ptr<core::Backend> inner, LoopGate* gate)
      : ForwardingBackend("held-sim", std::move(inner)), gate_(gate) {}

  absl::Status Enable() override {
    gate_->CountEnable();
    return ForwardingBackend::Enable();
  }
  absl::StatusCode ReadState(core::JointState* state) override {
    gate_->Pass();
    return ForwardingBackend::ReadState(state);
  }
  bool referenced() const override {
    return gate_->referenced() && ForwardingBackend::referenced();
  }

 private:
  LoopGate* const gate_;
};

/// Adds "held-sim": the configured simulator behind `gate`.
inline runtime::BackendRegistration RegisterHeldSim(LoopGate* gate) {
  return [gate](core::BackendRegistry* registry) {
    (void)registry->Register(
        "held-sim",
        [gate](const core::BackendConfig& c)
            -> absl::StatusOr<std::unique_ptr<core::Backend>> {
          // Its section is a sim section (under the key "held-sim").
          absl::StatusOr<core::SimOptions> options =
              sim::SimOptionsFromConfig(c);
          if (!options.ok()) return options.status();
          return std::make_unique<HeldBackend>(
              std::make_unique<core::SimBackend>(*options, c.clock), gate);
        });
  };
}

}  // namespace d2delta::testing

#endif  // D2DELTA_TESTS_RUNTIME_HELD_BACKEND_H_
