#include "bus_server.h"

#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "rtu_frame.h"

namespace d2delta::modbus::fake_internal {
namespace {

// TCP: the MBAP header before the function code; its last byte is the unit
// id. 0xFF is the usual "no routing" unit id on TCP.
constexpr int kTcpHeaderLength = 7;
constexpr int kTcpAnyUnit = 0xFF;
// RTU: a partial frame with no byte for this long is dropped.
constexpr int kRtuFrameTimeoutMs = 50;
// After a hang-up on the serial line (the other end closed), wait this long
// between polls instead of spinning.
constexpr int kHangupPauseMs = 20;

std::string Errno() { return std::strerror(errno); }

int ListenTcp(const std::string& host, int port, std::string* error) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* found = nullptr;
  const std::string service = std::to_string(port);
  const int rc = getaddrinfo(host.empty() ? nullptr : host.c_str(),
                             service.c_str(), &hints, &found);
  if (rc != 0) {
    *error = gai_strerror(rc);
    return -1;
  }
  int fd = -1;
  for (addrinfo* a = found; a != nullptr; a = a->ai_next) {
    fd = socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) {
      *error = Errno();
      continue;
    }
    const int yes = 1;
    setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
    if (bind(fd, a->ai_addr, a->ai_addrlen) == 0 && listen(fd, 4) == 0) break;
    *error = Errno();
    close(fd);
    fd = -1;
  }
  freeaddrinfo(found);
  return fd;
}

int BoundPort(int fd) {
  sockaddr_storage addr{};
  socklen_t length = sizeof(addr);
  if (getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &length) != 0) {
    return -1;
  }
  if (addr.ss_family == AF_INET) {
    return ntohs(reinterpret_cast<sockaddr_in*>(&addr)->sin_port);
  }
  return ntohs(reinterpret_cast<sockaddr_in6*>(&addr)->sin6_port);
}

}  // namespace

absl::StatusOr<std::unique_ptr<BusServer>> BusServer::StartTcp(
    const std::string& host, int port, std::shared_ptr<DriveModel> drive) {
  std::unique_ptr<BusServer> server(new BusServer());
  std::string error;
  server->listen_fd_ = ListenTcp(host, port, &error);
  if (server->listen_fd_ < 0) {
    return absl::UnavailableError(absl::StrCat("fake_drive: cannot listen on ",
                                               host, ":", port, ": ", error));
  }
  server->port_ = BoundPort(server->listen_fd_);
  // The context only frames and answers requests on the accepted socket.
  server->ctx_ = modbus_new_tcp("127.0.0.1", server->port_);
  if (server->ctx_ == nullptr) {
    return absl::UnavailableError(
        absl::StrCat("fake_drive: modbus_new_tcp: ", Errno()));
  }
  modbus_set_indication_timeout(server->ctx_, 0, 200'000);
  modbus_set_byte_timeout(server->ctx_, 0, 200'000);
  server->drives_.push_back(std::move(drive));
  if (absl::Status s = server->StartThreads(); !s.ok()) return s;
  return server;
}

absl::StatusOr<std::unique_ptr<BusServer>> BusServer::StartRtu(
    const std::string& device, int baud,
    std::vector<std::shared_ptr<DriveModel>> drives) {
  std::unique_ptr<BusServer> server(new BusServer());
  server->rtu_ = true;
  server->ctx_ = modbus_new_rtu(device.c_str(), baud, 'N', 8, 1);
  if (server->ctx_ == nullptr) {
    return absl::InvalidArgumentError(
        absl::StrCat("fake_drive: modbus_new_rtu(", device, "): ", Errno()));
  }
  if (modbus_connect(server->ctx_) != 0) {
    const std::string why = modbus_strerror(errno);
    modbus_free(server->ctx_);
    server->ctx_ = nullptr;
    return absl::UnavailableError(
        absl::StrCat("fake_drive: cannot open ", device, ": ", why));
  }
  server->drives_ = std::move(drives);
  if (absl::Status s = server->StartThreads(); !s.ok()) return s;
  return server;
}

absl::Status BusServer::StartThreads() {
  if (pipe2(wake_fds_, O_CLOEXEC | O_NONBLOCK) != 0) {
    return absl::UnavailableError(absl::StrCat("fake_drive: pipe: ", Errno()));
  }
  serve_thread_ = std::thread([this] { rtu_ ? ServeRtu() : ServeTcp(); });
  dynamics_thread_ = std::thread([this] { RunDynamics(); });
  return absl::OkStatus();
}

BusServer::~BusServer() {
  stop_ = true;
  {
    std::lock_guard<std::mutex> lock(stop_mu_);
    stop_cv_.notify_all();
  }
  if (wake_fds_[1] >= 0) {
    const char byte = 1;
    [[maybe_unused]] const ssize_t n = write(wake_fds_[1], &byte, 1);
  }
  if (serve_thread_.joinable()) serve_thread_.join();
  if (dynamics_thread_.joinable()) dynamics_thread_.join();
  if (ctx_ != nullptr) {
    if (rtu_) modbus_close(ctx_);
    modbus_free(ctx_);
  }
  for (int fd : {listen_fd_, wake_fds_[0], wake_fds_[1]}) {
    if (fd >= 0) close(fd);
  }
}

bool BusServer::Pause(int ms) {
  std::unique_lock<std::mutex> lock(stop_mu_);
  stop_cv_.wait_for(lock, std::chrono::milliseconds(ms),
                    [this] { return stop_.load(); });
  return !stop_;
}

void BusServer::ServeTcp() {
  DriveModel& drive = *drives_.front();
  int client = -1;
  auto drop_client = [&] {
    if (client < 0) return;
    modbus_set_socket(ctx_, -1);
    shutdown(client, SHUT_RDWR);
    close(client);
    client = -1;
  };
  uint8_t req[MODBUS_TCP_MAX_ADU_LENGTH];
  while (!stop_) {
    pollfd fds[3] = {{wake_fds_[0], POLLIN, 0},
                     {listen_fd_, POLLIN, 0},
                     {client, POLLIN, 0}};
    if (poll(fds, client >= 0 ? 3 : 2, -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    if (fds[0].revents != 0) break;
    if ((fds[1].revents & POLLIN) != 0) {
      const int accepted = accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
      if (accepted >= 0) {
        drop_client();  // One client at a time: the newest wins.
        client = accepted;
        const int yes = 1;
        setsockopt(client, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof(yes));
        // A client that stops reading cannot block the server (and with it
        // the drive's lock and the destructor) for long.
        const timeval send_timeout{1, 0};
        setsockopt(client, SOL_SOCKET, SO_SNDTIMEO, &send_timeout,
                   sizeof(send_timeout));
        modbus_set_socket(ctx_, client);
      }
      continue;  // The old client's revents are stale now.
    }
    if (client < 0 || fds[2].revents == 0) continue;
    const int length = modbus_receive(ctx_, req);
    if (length < 0) {
      drop_client();  // Closed by the client, or a broken frame.
      continue;
    }
    if (length == 0) continue;
    const int unit = req[kTcpHeaderLength - 1];
    if (unit != drive.unit_id() && unit != kTcpAnyUnit) {
      modbus_reply_exception(ctx_, req, MODBUS_EXCEPTION_GATEWAY_TARGET);
      continue;
    }
    const RequestAction action = drive.Handle(
        ctx_, req, length, kTcpHeaderLength, std::chrono::steady_clock::now());
    if (action == RequestAction::kDropConnection) drop_client();
  }
  drop_client();
}

void BusServer::DispatchRtu(const uint8_t* frame, int length) {
  const int unit = frame[0];
  for (const std::shared_ptr<DriveModel>& drive : drives_) {
    if (drive->unit_id() != unit) continue;
    // kDropConnection has no connection to drop: the request goes
    // unanswered.
    drive->Handle(ctx_, frame, length, 1, std::chrono::steady_clock::now());
    return;
  }
  // Another unit id or a broadcast (0): not ours to answer.
}

void BusServer::ServeRtu() {
  const int fd = modbus_get_socket(ctx_);
  std::vector<uint8_t> buffer;
  auto last_byte = std::chrono::steady_clock::now();
  while (!stop_) {
    pollfd fds[2] = {{wake_fds_[0], POLLIN, 0}, {fd, POLLIN, 0}};
    const int timeout = buffer.empty() ? -1 : kRtuFrameTimeoutMs;
    if (poll(fds, 2, timeout) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    if (fds[0].revents != 0) break;
    const auto now = std::chrono::steady_clock::now();
    if ((fds[1].revents & POLLIN) != 0) {
      uint8_t chunk[256];
      const ssize_t n = read(fd, chunk, sizeof(chunk));
      if (n > 0) {
        buffer.insert(buffer.end(), chunk, chunk + n);
        last_byte = now;
      } else if (n < 0 && errno != EAGAIN && errno != EINTR) {
        if (!Pause(kHangupPauseMs)) break;
      }
    } else if ((fds[1].revents & (POLLHUP | POLLERR)) != 0) {
      if (!Pause(kHangupPauseMs)) break;
    }
    // Take every complete frame off the front of the buffer.
    while (!buffer.empty()) {
      const int length = RtuRequestLength(buffer.data(), buffer.size());
      if (length < 0) {
        buffer.clear();  // Unknown function: resynchronise on silence.
        break;
      }
      if (length == 0 || buffer.size() < static_cast<size_t>(length)) break;
      if (!RtuCrcOk(buffer.data(), static_cast<size_t>(length))) {
        buffer.clear();  // Garbage: resynchronise.
        break;
      }
      DispatchRtu(buffer.data(), length);
      buffer.erase(buffer.begin(), buffer.begin() + length);
    }
    if (!buffer.empty() &&
        now - last_byte > std::chrono::milliseconds(kRtuFrameTimeoutMs)) {
      buffer.clear();  // A partial frame that never completed.
    }
  }
}

void BusServer::RunDynamics() {
  int64_t step_ns = drives_.front()->step_ns();
  for (const auto& drive : drives_) {
    step_ns = std::min(step_ns, drive->step_ns());
  }
  const std::chrono::nanoseconds step(step_ns);
  auto next = std::chrono::steady_clock::now();
  std::unique_lock<std::mutex> lock(stop_mu_);
  while (!stop_) {
    next += step;
    if (stop_cv_.wait_until(lock, next, [this] { return stop_.load(); })) {
      break;
    }
    const auto now = std::chrono::steady_clock::now();
    lock.unlock();
    for (const auto& drive : drives_) drive->AdvanceTo(now);
    lock.lock();
    if (next < now - step) next = now;  // Late: do not try to catch up.
  }
}

}  // namespace d2delta::modbus::fake_internal
