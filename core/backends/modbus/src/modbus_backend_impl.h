#ifndef D2DELTA_MODBUS_SRC_MODBUS_BACKEND_IMPL_H_
#define D2DELTA_MODBUS_SRC_MODBUS_BACKEND_IMPL_H_

/// @file
/// Internal: the Modbus backend. Two sides share one short mutex (mu_):
///  - the callers (control loop: ReadState/WriteSetpoint/Disable, which only
///    copy data; service threads: Open/Close/Enable/ResetFaults, which wait
///    on cv_ for the I/O thread);
///  - the I/O thread (io_cycle.cc), which owns the links and the per-drive
///    I/O state, never holds mu_ during bus I/O, and each cycle reads the
///    feedback, latches faults, steps each drive's CiA 402 sequencer and
///    writes setpoint and controlword.
/// Timestamps and staleness use the injected clock; bus pacing and the
/// service calls' waits use real (steady) time.

#include <array>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/status.h"
#include "bus_log.h"
#include "d2delta/core/backend.h"
#include "d2delta/core/clock.h"
#include "d2delta/modbus/modbus_backend.h"
#include "d2delta/modbus/register_map.h"
#include "drive_channel.h"
#include "drive_sequencer.h"
#include "modbus_link.h"

namespace d2delta::modbus::internal {

/// A quick stop (QuickStop, the emergency-stop input, or one drive faulted
/// while enabled: the other brakes) ends in disable voltage once every
/// drive is at rest in quick stop active (statusword bit 10) or unpowered,
/// and after this long at the latest.
inline constexpr int64_t kQuickStopHoldNs = 500'000'000;
/// An unchanged controlword is rewritten every this many cycles.
inline constexpr int kControlwordRefreshCycles = 10;
/// The error code is read every this many cycles (every cycle in a fault).
inline constexpr int kErrorCodeEveryCycles = 20;
/// A fault reset lasts at least this many cycles (low, rising edge, check)
/// and, while a fault persists, the window below (real time).
inline constexpr int kResetMinCycles = 3;
inline constexpr int64_t kResetWindowNs = 250'000'000;

/// Open tries configuring and reading each drive this often.
inline constexpr int kOpenAttempts = 3;

/// std::chrono::steady_clock in ns.
int64_t SteadyNowNs();
/// The fault word bit of drive 0 (theta1) or 1 (theta4).
inline uint32_t DriveFaultBit(int i) {
  return i == 0 ? core::kFaultDriveTheta1 : core::kFaultDriveTheta4;
}

class ModbusBackend final : public core::Backend,
                            public core::BusDiagnosticsSource {
 public:
  ModbusBackend(const ModbusBackendOptions& options, const core::Clock* clock);
  ~ModbusBackend() override;

  std::string name() const override { return "modbus"; }
  core::BackendCapabilities capabilities() const override;
  absl::Status Open() override;
  void Close() override;
  absl::Status Enable() override;
  void Disable() override;
  void QuickStop() override;
  absl::StatusCode ReadState(core::JointState* state) override;
  absl::StatusCode WriteSetpoint(const core::JointSetpoint& setpoint) override;
  absl::Status ResetFaults() override;
  bool referenced() const override;
  /// The configured emergency-stop input (always false without one).
  bool emergency_stop_active() const override;
  absl::Status SetDigitalOutput(int index, bool value) override;

  const core::BusDiagnosticsSource* diagnostics() const override {
    return this;
  }
  BusDiagnostics ReadBusDiagnostics() const override { return log_.Snapshot(); }

 private:
  /// What the callers see of one drive (under mu_).
  struct DriveView {
    double position_rad = 0.0;
    double velocity_rad_per_s = 0.0;
    int64_t read_ns = 0;  ///< Clock time of the last good feedback; 0: none.
    uint16_t statusword = 0;
    uint16_t error_code = 0;
    bool connected = false;
    bool ready = false;  ///< Operation enabled in CSP, referenced.
    bool referenced = false;
    HomingState homing = HomingState::kNotNeeded;
    uint64_t homing_failures = 0;
  };

  /// The I/O thread's own state of one drive.
  struct DriveIo {
    const char* name = "";
    int index = 0;
    const DriveOptions* options = nullptr;
    ModbusLink* link = nullptr;
    std::unique_ptr<DriveChannel> channel;
    std::unique_ptr<DriveSequencer> sequencer;
    CountUnwrapper unwrapper;
    // This cycle's reading.
    bool read_ok = false;
    int64_t read_ns = 0;
    uint16_t statusword = 0;
    uint32_t raw_position = 0;
    int64_t counts = 0;
    int32_t velocity_counts_per_s = 0;
    int8_t mode_display = -1;
    uint16_t error_code = 0;
    uint32_t digital_inputs = 0;  // only for the emergency-stop drive
    // What was written.
    int64_t hold_counts = 0;
    int mode_written = -1000;      ///< Forces a write when unknown.
    int controlword_written = -1;  ///< Forces a write when unknown.
    int cycles_since_controlword = 0;
    int cycles_since_error_code = 0;
    bool ready = false;
    int64_t outputs_written = -1;  // -1: unknown, write at the next cycle
  };

  /// A fault reset in progress (I/O thread only).
  struct ResetJob {
    bool active = false;
    uint64_t seq = 0;
    int cycles = 0;
    int64_t start_ns = 0;         ///< Clock time.
    int64_t start_steady_ns = 0;  ///< For the window.
    std::string reconnect_error;
  };

  // --- Callers' helpers (mu_ held) ---
  bool Stale(const DriveView& v, int64_t now_ns) const;
  bool AnyStale(int64_t now_ns) const;
  bool AllHealthy(int64_t now_ns) const;
  /// "theta1: fault (error code 0x5530); theta4: no connection to ..."
  std::string DescribeProblems(int64_t now_ns) const;
  std::string DescribeDrive(int i, int64_t now_ns) const;

  // --- Open/Close ---
  absl::Status CreateLinks();
  void DestroyLinks();
  /// Watchdog and mode 8. false with channel->last_error() on failure.
  bool ConfigureDrive(DriveIo* d);
  /// Mirrors the I/O state into the view and latches what it shows.
  void PublishOpenState();  // mu_ held

  // --- I/O thread (io_cycle.cc) ---
  void IoThread();
  void IoCycle();
  void ReadDrive(DriveIo* d, Goal goal_hint);
  void WriteDrive(DriveIo* d, const SequencerOutput& out,
                  const core::JointSetpoint& setpoint, bool setpoint_valid);
  /// A request failed: a lost connection closes the link.
  void RequestFailed(DriveIo* d);
  void StartReset(uint64_t seq, Goal goal);
  void BeginQuickStop();                  // mu_ held
  void PublishReads();                    // mu_ held
  void EvaluateFaults(int64_t now_ns);    // mu_ held
  void FinishResetIfDue(int64_t now_ns);  // mu_ held

  const ModbusBackendOptions options_;
  const core::Clock* clock_;
  const int64_t period_ns_;
  BusLog log_;

  std::mutex open_mu_;  // serialises Open and Close
  std::vector<std::unique_ptr<ModbusLink>> links_;
  std::array<DriveIo, 2> io_;
  std::thread io_thread_;
  ResetJob job_;              // I/O thread
  uint64_t enable_seen_ = 0;  // I/O thread: last enable_seq_ handled

  mutable std::mutex mu_;
  std::condition_variable cv_;     // callers wait for the I/O thread
  std::condition_variable io_cv_;  // the I/O thread sleeps (Close wakes it)
  bool open_ = false;
  bool stop_io_ = false;
  Goal goal_ = Goal::kDisabled;
  int64_t quick_stop_since_ns_ = 0;  // steady time
  bool enabled_ = false;
  bool estop_input_active_ = false;
  uint32_t outputs_ = 0;  // digital outputs wanted (SetDigitalOutput)
  uint32_t latched_ = 0;
  core::JointSetpoint setpoint_;
  bool setpoint_valid_ = false;
  uint64_t enable_seq_ = 0;
  uint64_t reset_requested_ = 0, reset_done_ = 0;
  absl::Status reset_result_;
  std::array<DriveView, 2> view_;
};

}  // namespace d2delta::modbus::internal

#endif  // D2DELTA_MODBUS_SRC_MODBUS_BACKEND_IMPL_H_
