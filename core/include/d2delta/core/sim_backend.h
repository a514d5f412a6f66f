#ifndef D2DELTA_CORE_SIM_BACKEND_H_
#define D2DELTA_CORE_SIM_BACKEND_H_

/// @file
/// The simulated robot: per joint a second-order position loop (natural
/// frequency, damping) with velocity feed-forward, acceleration (torque) and
/// velocity limits, encoder quantisation, Gaussian sensor noise, transport
/// latency, and injectable faults. It integrates lazily up to the injected
/// clock's time whenever it is read or written, so a SteppedClock makes it
/// fully deterministic and a SteadyClock runs it in real time.

#include <array>
#include <cstdint>
#include <mutex>
#include <random>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "d2delta/core/backend.h"
#include "d2delta/core/clock.h"
#include "d2delta/core/geometry.h"

namespace d2delta::core {

struct SimOptions {
  double natural_frequency_hz = 30.0;  ///< Position loop bandwidth.
  double damping_ratio = 0.9;
  double max_velocity_rad_per_s = 6.0;
  double max_acceleration_rad_per_s2 = 200.0;
  /// The drives' quick-stop ramp (QuickStop, the emergency stop).
  double quick_stop_deceleration_rad_per_s2 = 100.0;
  /// Encoder resolution; 0 disables quantisation.
  int64_t counts_per_revolution = 1 << 17;
  double position_noise_rad = 0.0;        ///< Standard deviation.
  double velocity_noise_rad_per_s = 0.0;  ///< Standard deviation.
  /// Delay between WriteSetpoint and the drive acting on it.
  int64_t latency_ns = 0;
  /// Integration step (RK4).
  int64_t step_ns = 50'000;
  /// Time constant with which a disabled joint coasts to rest.
  double coast_time_constant_s = 0.05;
  JointAngles initial_position = {0.0, 0.0};
  bool referenced = true;
  int digital_outputs = 4;
  uint64_t noise_seed = 1;

  /// @return INVALID_ARGUMENT naming the field when a value is out of range.
  absl::Status Validate() const;
};

/// Faults a test (or the debug RPC) can inject.
enum class SimFault {
  kDriveTheta1,     ///< Latched until ResetFaults.
  kDriveTheta4,     ///< Latched until ResetFaults.
  kEncoderDropout,  ///< Active until cleared; latched bit until reset.
  kCommTimeout,     ///< Active until cleared; drives stop by themselves.
};

/// One change of a digital output, for tests of path-synchronised outputs.
struct DigitalOutputEvent {
  int index = 0;
  bool value = false;
  int64_t time_ns = 0;
};

/// The simulated robot. Beyond Backend it injects faults (FaultInjector)
/// and audits every setpoint (SetpointAuditor).
class SimBackend final : public Backend,
                         public FaultInjector,
                         public SetpointAuditor {
 public:
  /// @pre options.Validate().ok(); `clock` outlives the backend.
  SimBackend(const SimOptions& options, const Clock* clock);

  std::string name() const override { return "sim"; }
  BackendCapabilities capabilities() const override;
  absl::Status Open() override;
  void Close() override;
  absl::Status Enable() override;
  void Disable() override;
  void QuickStop() override;
  absl::StatusCode ReadState(JointState* state) override;
  absl::StatusCode WriteSetpoint(const JointSetpoint& setpoint) override;
  absl::Status ResetFaults() override;
  bool referenced() const override;
  bool emergency_stop_active() const override;
  absl::Status SetDigitalOutput(int index, bool value) override;
  FaultInjector* fault_injector() override { return this; }
  SetpointAuditor* setpoint_auditor() override { return this; }

  /// FaultInjector: InjectFault / ClearFault, or SetEmergencyStop.
  void SetFault(InjectedFault fault, bool active) override;

  // Test and debug controls.
  void InjectFault(SimFault fault);
  /// Ends an active fault (encoder dropout, communication timeout); latched
  /// bits stay until ResetFaults.
  void ClearFault(SimFault fault);
  /// The emergency-stop input, wired as a safe stop 1: true starts the
  /// drives' quick stop (then power off) and blocks Enable until it is
  /// false and the fault is reset.
  void SetEmergencyStop(bool active);
  void SetReferenced(bool referenced);
  /// The true (noise-free, unquantised) joint positions.
  JointAngles TruePosition();
  std::vector<DigitalOutputEvent> DigitalOutputLog() const;

  /// Like a careful drive, every setpoint is checked: finite, velocity
  /// feed-forward within max_velocity_rad_per_s (+1 %), and position within
  /// these limits (+1e-6 rad) once set. A setpoint that fails is rejected
  /// (INVALID_ARGUMENT: the controller faults) and counted; the fuzzer
  /// asserts the count stays 0. Limits unset: positions are not checked.
  void SetPositionLimits(const JointLimits& limits) override;
  SetpointAudit setpoint_audit() const override;
  uint64_t setpoint_violations() const;
  /// Setpoints received (and so checked), violations included; of them,
  /// those with a velocity feed-forward (the arm moving, not holding).
  uint64_t setpoints_checked() const;
  uint64_t moving_setpoints_checked() const;
  /// The first violation, described ("" if none).
  std::string first_setpoint_violation() const;

 private:
  struct Joint {
    double x = 0.0, v = 0.0;        // state
    double target = 0.0, ff = 0.0;  // active command
  };
  struct Pending {
    int64_t apply_ns = 0;
    JointSetpoint setpoint;
  };

  // Why `sp` breaks the checks above, or "" when it passes. mu_ held.
  std::string CheckSetpoint(const JointSetpoint& sp) const;
  void AdvanceTo(int64_t t_ns);   // mu_ held
  void Step(double dt);           // mu_ held
  void StepQuickStop(double dt);  // mu_ held
  void BeginQuickStop();          // mu_ held
  double Accel(const Joint& j, double x, double v) const;
  double Measure(double x);
  uint32_t FaultWord() const;  // mu_ held

  const SimOptions options_;
  const Clock* clock_;
  mutable std::mutex mu_;
  std::array<Joint, 2> joints_{};
  // A fixed ring of pending setpoints: no allocation on the control path.
  std::array<Pending, 256> pending_{};
  size_t pending_head_ = 0, pending_size_ = 0;
  int64_t sim_time_ns_ = 0;
  bool open_ = false;
  bool enabled_ = false;
  bool quick_stopping_ = false;  // enabled_ stays true until at rest
  bool referenced_ = true;
  bool estop_ = false;
  bool dropout_active_ = false;
  bool comm_timeout_active_ = false;
  uint32_t latched_ = 0;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::vector<bool> outputs_;
  bool check_positions_ = false;
  JointLimits position_limits_;
  uint64_t violations_ = 0;
  uint64_t checked_ = 0;
  uint64_t checked_moving_ = 0;
  std::string first_violation_;
  std::vector<DigitalOutputEvent> output_log_;
};

}  // namespace d2delta::core

#endif  // D2DELTA_CORE_SIM_BACKEND_H_
