#ifndef D2DELTA_SERVER_SRC_LISTEN_ADDRESS_H_
#define D2DELTA_SERVER_SRC_LISTEN_ADDRESS_H_

// Internal: host:port of the HTTP listeners (/metrics, Connect and the HMI),
// as cpp-httplib binds them.

#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"

namespace d2delta::server::internal {

struct HostPort {
  std::string host;  // without IPv6 brackets
  int port = 0;      // 0: any free
};

/// "127.0.0.1:8080", "[::1]:0". @return INVALID_ARGUMENT naming `key`.
inline absl::StatusOr<HostPort> ParseListenAddress(const std::string& listen,
                                                   absl::string_view key) {
  const size_t colon = listen.rfind(':');
  int port = -1;
  if (colon == std::string::npos ||
      !absl::SimpleAtoi(listen.substr(colon + 1), &port) || port < 0 ||
      port > 65535) {
    return absl::InvalidArgumentError(absl::StrCat(
        key, " \"", listen, "\" must be host:port (port 0: any free)"));
  }
  HostPort hp{listen.substr(0, colon), port};
  if (hp.host.size() >= 2 && hp.host.front() == '[') {
    hp.host = hp.host.substr(1, hp.host.size() - 2);
  }
  return hp;
}

/// host:port as a client writes it (IPv6 in brackets).
inline std::string FormatHostPort(const std::string& host, int port) {
  return absl::StrCat(
      host.find(':') != std::string::npos ? absl::StrCat("[", host, "]") : host,
      ":", port);
}

}  // namespace d2delta::server::internal

#endif  // D2DELTA_SERVER_SRC_LISTEN_ADDRESS_H_
