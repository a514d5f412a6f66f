#ifndef D2DELTA_RUNTIME_SRC_SECURITY_CONFIG_H_
#define D2DELTA_RUNTIME_SRC_SECURITY_CONFIG_H_

// Internal: the `tls` and `auth` sections of the configuration, and the
// plaintext rule (docs/security.md).

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "d2delta/config/v1/server_config.pb.h"
#include "d2delta/runtime/config.h"

namespace d2delta::runtime {

/// Fills settings->tls (reading and checking the PEM files: the
/// certificate parses, is in its validity period and matches the key; the
/// CA bundle parses) and settings->tokens_file, then applies the plaintext
/// rule to settings->listen_address. @return INVALID_ARGUMENT naming the
/// key, the file and what is wrong with it.
absl::Status ResolveSecuritySettings(const config::v1::ServerConfig& config,
                                     absl::string_view source,
                                     ServerSettings* settings);

/// Fills settings->http from config `http` and the overrides (--http-listen,
/// --web-root), after ResolveSecuritySettings: the same plaintext rule
/// applies to the HTTP listener. @return INVALID_ARGUMENT naming the key,
/// the value and the rule.
absl::Status ResolveHttpSettings(const config::v1::ServerConfig& config,
                                 const ConfigOverrides& overrides,
                                 absl::string_view source,
                                 ServerSettings* settings);

}  // namespace d2delta::runtime

#endif  // D2DELTA_RUNTIME_SRC_SECURITY_CONFIG_H_
