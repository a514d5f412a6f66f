#ifndef D2DELTA_MODBUS_FAKE_BUS_SERVER_H_
#define D2DELTA_MODBUS_FAKE_BUS_SERVER_H_

/// @file
/// Internal to the fake drive: the threads around DriveModels. A TCP server
/// (one drive, one client at a time) or an RTU line (one or more drives told
/// apart by unit id) serves requests on one thread and steps the drives'
/// dynamics on another. Destroying it stops both (no hang: a wake pipe
/// interrupts the serving thread's poll).

#include <modbus/modbus.h>

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/statusor.h"
#include "drive_model.h"

namespace d2delta::modbus::fake_internal {

class BusServer {
 public:
  /// Listens on host:port (port 0: any free port, see port()).
  /// @return UNAVAILABLE if it cannot.
  static absl::StatusOr<std::unique_ptr<BusServer>> StartTcp(
      const std::string& host, int port, std::shared_ptr<DriveModel> drive);
  /// Opens the serial device. @return UNAVAILABLE if it cannot.
  static absl::StatusOr<std::unique_ptr<BusServer>> StartRtu(
      const std::string& device, int baud,
      std::vector<std::shared_ptr<DriveModel>> drives);
  ~BusServer();
  BusServer(const BusServer&) = delete;
  BusServer& operator=(const BusServer&) = delete;

  int port() const { return port_; }

 private:
  BusServer() = default;
  absl::Status StartThreads();
  void ServeTcp();
  void ServeRtu();
  // Dispatches one RTU frame (CRC checked) to the drive it addresses.
  void DispatchRtu(const uint8_t* frame, int length);
  void RunDynamics();
  // Sleeps up to `ms` unless stopping; false once stopping.
  bool Pause(int ms);

  bool rtu_ = false;
  modbus_t* ctx_ = nullptr;
  int listen_fd_ = -1;
  int port_ = 0;
  int wake_fds_[2] = {-1, -1};
  std::vector<std::shared_ptr<DriveModel>> drives_;

  std::atomic<bool> stop_{false};
  std::mutex stop_mu_;
  std::condition_variable stop_cv_;
  std::thread serve_thread_;
  std::thread dynamics_thread_;
};

}  // namespace d2delta::modbus::fake_internal

#endif  // D2DELTA_MODBUS_FAKE_BUS_SERVER_H_
