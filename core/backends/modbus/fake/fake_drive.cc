#include "d2delta/modbus/fake_drive.h"

#include <chrono>
#include <cmath>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "bus_server.h"
#include "drive_model.h"

namespace d2delta::modbus {
namespace {

using fake_internal::BusServer;
using fake_internal::DriveModel;

constexpr double kTwoPi = 6.283185307179586476925286766559;

absl::Status Invalid(const std::string& message) {
  return absl::InvalidArgumentError(absl::StrCat("fake_drive: ", message));
}

absl::Status ValidateOptions(const FakeDriveOptions& o) {
  if (absl::Status s = o.registers.Validate(); !s.ok()) return s;
  if (o.unit_id < 1 || o.unit_id > 247) {
    return Invalid(
        absl::StrCat("unit_id = ", o.unit_id, " must be in [1, 247]"));
  }
  if (o.serial_device.empty() && (o.port < 0 || o.port > 65535)) {
    return Invalid(absl::StrCat("port = ", o.port, " must be in [0, 65535]"));
  }
  if (!o.serial_device.empty() && o.baud <= 0) {
    return Invalid(absl::StrCat("baud = ", o.baud, " must be > 0"));
  }
  if (o.step_ns < 10'000 || o.step_ns > 100'000'000) {
    return Invalid(absl::StrCat("step_ns = ", o.step_ns,
                                " must be in [10000, 100000000]"));
  }
  if (!std::isfinite(o.natural_frequency_hz) || o.natural_frequency_hz <= 0) {
    return Invalid(absl::StrFormat("natural_frequency_hz = %.6g must be > 0",
                                   o.natural_frequency_hz));
  }
  // Explicit integration of the servo loop needs wn * dt well below 1.
  const double wn_dt =
      kTwoPi * o.natural_frequency_hz * static_cast<double>(o.step_ns) * 1e-9;
  if (wn_dt > 0.5) {
    return Invalid(absl::StrFormat(
        "natural_frequency_hz = %.6g is too high for step_ns = %d "
        "(2 pi f step = %.3g must be <= 0.5)",
        o.natural_frequency_hz, o.step_ns, wn_dt));
  }
  if (!std::isfinite(o.damping_ratio) || o.damping_ratio < 0) {
    return Invalid(
        absl::StrFormat("damping_ratio = %.6g must be >= 0", o.damping_ratio));
  }
  if (!std::isfinite(o.max_velocity_counts_per_s) ||
      o.max_velocity_counts_per_s <= 0) {
    return Invalid(
        absl::StrFormat("max_velocity_counts_per_s = %.6g must be > 0",
                        o.max_velocity_counts_per_s));
  }
  return absl::OkStatus();
}

// One drive as the user sees it: its model, and a share of the server that
// serves it (the server, and with it the threads, goes with the last one).
class FakeDriveHandle : public FakeDrive {
 public:
  FakeDriveHandle(std::shared_ptr<BusServer> server,
                  std::shared_ptr<DriveModel> drive)
      : server_(std::move(server)), drive_(std::move(drive)) {}
  ~FakeDriveHandle() override {
    // The server first: its threads use the model.
    server_.reset();
    drive_.reset();
  }

  int port() const override { return server_->port(); }
  void InjectFault(FakeFault fault, uint16_t error_code) override {
    drive_->InjectFault(fault, error_code);
  }
  void ClearFault() override { drive_->ClearFault(); }
  void SetDigitalInputs(uint32_t bits) override {
    drive_->SetDigitalInputs(bits);
  }
  uint16_t statusword() const override { return drive_->statusword(); }
  int64_t position_counts() const override { return drive_->position_counts(); }
  int64_t target_counts() const override { return drive_->target_counts(); }
  int8_t mode_of_operation() const override { return drive_->mode_display(); }
  double velocity_counts_per_s() const override {
    return drive_->velocity_counts_per_s();
  }
  uint16_t error_code() const override { return drive_->error_code(); }
  uint32_t digital_outputs() const override {
    return drive_->digital_outputs();
  }
  int watchdog_ms() const override { return drive_->watchdog_ms(); }
  uint64_t requests() const override { return drive_->requests(); }

 private:
  std::shared_ptr<BusServer> server_;
  std::shared_ptr<DriveModel> drive_;
};

}  // namespace

absl::StatusOr<std::unique_ptr<FakeDrive>> FakeDrive::Start(
    const FakeDriveOptions& options) {
  if (!options.serial_device.empty()) {
    absl::StatusOr<std::vector<std::unique_ptr<FakeDrive>>> line =
        StartRtuLine({options});
    if (!line.ok()) return line.status();
    return std::move(line->front());
  }
  if (absl::Status s = ValidateOptions(options); !s.ok()) return s;
  absl::StatusOr<std::unique_ptr<DriveModel>> model =
      DriveModel::Create(options, std::chrono::steady_clock::now());
  if (!model.ok()) return model.status();
  std::shared_ptr<DriveModel> drive = std::move(*model);
  absl::StatusOr<std::unique_ptr<BusServer>> server =
      BusServer::StartTcp(options.listen_host, options.port, drive);
  if (!server.ok()) return server.status();
  return std::make_unique<FakeDriveHandle>(std::move(*server),
                                           std::move(drive));
}

absl::StatusOr<std::vector<std::unique_ptr<FakeDrive>>> FakeDrive::StartRtuLine(
    const std::vector<FakeDriveOptions>& drives) {
  if (drives.empty()) return Invalid("an RTU line needs at least one drive");
  std::set<int> unit_ids;
  for (const FakeDriveOptions& o : drives) {
    if (absl::Status s = ValidateOptions(o); !s.ok()) return s;
    if (o.serial_device.empty()) {
      return Invalid("serial_device must be set for an RTU line");
    }
    if (o.serial_device != drives.front().serial_device ||
        o.baud != drives.front().baud) {
      return Invalid(absl::StrCat(
          "all drives of an RTU line need the same serial_device and baud (",
          o.serial_device, " at ", o.baud, " vs ", drives.front().serial_device,
          " at ", drives.front().baud, ")"));
    }
    if (!unit_ids.insert(o.unit_id).second) {
      return Invalid(absl::StrCat("unit_id ", o.unit_id,
                                  " appears twice on one RTU line"));
    }
  }
  const auto now = std::chrono::steady_clock::now();
  std::vector<std::shared_ptr<DriveModel>> models;
  for (const FakeDriveOptions& o : drives) {
    absl::StatusOr<std::unique_ptr<DriveModel>> model =
        DriveModel::Create(o, now);
    if (!model.ok()) return model.status();
    models.push_back(std::move(*model));
  }
  absl::StatusOr<std::unique_ptr<BusServer>> server = BusServer::StartRtu(
      drives.front().serial_device, drives.front().baud, models);
  if (!server.ok()) return server.status();
  std::shared_ptr<BusServer> shared = std::move(*server);
  std::vector<std::unique_ptr<FakeDrive>> out;
  for (std::shared_ptr<DriveModel>& model : models) {
    out.push_back(std::make_unique<FakeDriveHandle>(shared, std::move(model)));
  }
  return out;
}

}  // namespace d2delta::modbus
