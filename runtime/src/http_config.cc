#include <string>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "config_error.h"
#include "d2delta/util/error_info.h"
#include "security_config.h"

namespace d2delta::runtime {
namespace {

// An origin as browsers send it: scheme://host[:port], nothing after.
bool IsOrigin(const std::string& origin) {
  const bool http = absl::StartsWith(origin, "http://");
  const bool https = absl::StartsWith(origin, "https://");
  if (!http && !https) return false;
  const std::string rest = origin.substr(http ? 7 : 8);
  return !rest.empty() && rest.find('/') == std::string::npos &&
         rest.find('*') == std::string::npos;
}

}  // namespace

absl::Status ResolveHttpSettings(const config::v1::ServerConfig& config,
                                 const ConfigOverrides& overrides,
                                 absl::string_view source,
                                 ServerSettings* settings) {
  HttpSettings& h = settings->http;
  const config::v1::Http& c = config.http();
  if (config.has_http()) {
    h.listen_address =
        c.listen_address().empty() ? "127.0.0.1:8080" : c.listen_address();
  }
  if (overrides.http_listen_address) {
    h.listen_address = *overrides.http_listen_address;
  }
  h.web_root = c.web_root();
  if (overrides.web_root) h.web_root = *overrides.web_root;
  if (h.listen_address.empty()) return absl::OkStatus();
  if (h.listen_address.find(':') == std::string::npos) {
    return ConfigError(source, "http.listen_address",
                       absl::StrCat("\"", h.listen_address,
                                    "\" must be host:port (port 0: any free)"));
  }
  if (absl::StartsWith(h.listen_address, "unix:")) {
    return ConfigError(
        source, "http.listen_address",
        absl::StrCat("\"", h.listen_address, "\": HTTP listens on TCP only"));
  }
  if (!settings->tls && !IsLoopbackAddress(h.listen_address) &&
      !settings->allow_plaintext_non_loopback) {
    return ConfigError(
        source, "http.listen_address",
        absl::StrCat("\"", h.listen_address,
                     "\" is not a loopback address: plaintext HTTP there "
                     "lets anyone on the network read the traffic and move "
                     "the robot; configure tls (the HTTP listener then "
                     "serves HTTPS), listen on 127.0.0.1, or set "
                     "allow_plaintext_non_loopback: true behind a firewall "
                     "(docs/security.md)"));
  }
  for (int i = 0; i < c.cors_allowed_origins_size(); ++i) {
    const std::string& origin = c.cors_allowed_origins(i);
    if (!IsOrigin(origin)) {
      return ConfigError(
          source, absl::StrCat("http.cors_allowed_origins[", i, "]"),
          absl::StrCat("\"", origin,
                       "\" must be an origin: scheme://host[:port] with "
                       "scheme http or https, no path and no wildcard"));
    }
    h.cors_allowed_origins.push_back(origin);
  }
  if (c.max_streams() < 0 || c.max_streams() > 1024) {
    return ConfigError(
        source, "http.max_streams",
        absl::StrCat(c.max_streams(), " must be in [1, 1024] (0: default 16)"));
  }
  if (c.max_streams() > 0) h.max_streams = c.max_streams();
  if (c.max_threads() != 0 &&
      (c.max_threads() < h.max_streams + 8 || c.max_threads() > 4096)) {
    return ConfigError(
        source, "http.max_threads",
        absl::StrCat(c.max_threads(),
                     " must be in [http.max_streams + 8 = ", h.max_streams + 8,
                     ", 4096] (0: default 64): a stream "
                     "holds a thread, and Stop must always find one"));
  }
  if (c.max_threads() > 0) {
    h.max_threads = c.max_threads();
  } else if (h.max_threads < h.max_streams + 8) {
    h.max_threads = h.max_streams + 8;
  }
  return absl::OkStatus();
}

}  // namespace d2delta::runtime
