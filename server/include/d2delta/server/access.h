#ifndef D2DELTA_SERVER_ACCESS_H_
#define D2DELTA_SERVER_ACCESS_H_

/// @file
/// Who may call what (docs/security.md): bearer tokens from a tokens file,
/// their roles, and each method's least role from the proto option
/// (d2delta.v1.minimum_role). Every handler reaches Authorizer::Authorize
/// through the shared helpers (unary.h, reactors.h); nothing else decides.

#include <cstddef>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "d2delta/server/runtime_names.h"

namespace google::protobuf {
class ServiceDescriptor;
}

namespace d2delta::server {

/// Ordered: each role may do everything the ones below it may.
enum class Role { kNone = 0, kObserver = 1, kOperator = 2, kAdmin = 3 };

/// "observer", "operator", "admin" ("none" for kNone).
absl::string_view RoleName(Role role);
/// The inverse of RoleName for the three real roles.
/// @return INVALID_ARGUMENT naming the value and the known roles.
absl::StatusOr<Role> ParseRole(absl::string_view name);

/// An authenticated caller.
struct Caller {
  /// The token's name ("anonymous" when authentication is off).
  std::string name;
  Role role = Role::kNone;
};

/// The tokens file, parsed: the SHA-256 of each token -> its caller. The
/// table never holds a token, only hashes.
class TokenTable {
 public:
  /// Parses YAML (schema d2delta.config.v1.TokensFile). `source` names the
  /// file in messages. @return INVALID_ARGUMENT naming the entry, the key
  /// and the rule (unknown role, a hash that is not 64 hex digits, a
  /// duplicate name or hash).
  static absl::StatusOr<TokenTable> Parse(absl::string_view yaml,
                                          absl::string_view source);
  /// @return NOT_FOUND if the file cannot be read, else as Parse.
  static absl::StatusOr<TokenTable> Load(const std::string& path);

  /// The caller whose token this is, or nullptr.
  const Caller* Find(absl::string_view token) const;
  size_t size() const { return by_hash_.size(); }

 private:
  absl::flat_hash_map<std::string, Caller> by_hash_;
};

/// Each method's least role, read from the descriptors.
class MethodRoles {
 public:
  /// @return INTERNAL naming the first method without
  /// (d2delta.v1.minimum_role): a method nobody decided about is a bug.
  static absl::StatusOr<MethodRoles> FromServices(
      const std::vector<const google::protobuf::ServiceDescriptor*>& services);
  /// The services of package d2delta.v1 that the server may serve.
  static absl::StatusOr<MethodRoles> ForAllServices();

  /// kNone when the method is not known (Authorize then denies it).
  Role Required(absl::string_view service, absl::string_view method) const;
  size_t size() const { return roles_.size(); }

 private:
  absl::flat_hash_map<std::string, Role> roles_;  // "pkg.Service/Method"
};

/// The one place that decides. Thread-safe; the table is swapped whole on
/// Reload, so a call sees the old table or the new one, never a mixture.
class Authorizer {
 public:
  /// Authentication off: every caller is an anonymous admin (only unknown
  /// methods are refused). `log` may be null (no denial lines).
  Authorizer(MethodRoles roles, const Logger* log);

  /// Turns authentication on with the tokens file at `path`, or re-reads it.
  /// On error the previous table stays in force.
  absl::Status Load(const std::string& path);
  /// Re-reads the file last loaded (SIGHUP). FAILED_PRECONDITION when
  /// authentication is off.
  absl::Status Reload();
  bool enabled() const;

  /// Decides one call. `authorization` is the call's "authorization"
  /// metadata values (normally one: "Bearer TOKEN"); `peer` is for the log.
  /// @return the caller, or UNAUTHENTICATED (no token, a malformed header,
  /// an unknown token) or PERMISSION_DENIED (the caller's role is below the
  /// method's), naming the method, the caller and the roles but never the
  /// token. Denials are logged at warning level.
  absl::StatusOr<Caller> Authorize(
      absl::string_view service, absl::string_view method,
      const std::vector<absl::string_view>& authorization,
      absl::string_view peer) const;

  /// The method's least role (kNone: unknown).
  Role Required(absl::string_view service, absl::string_view method) const {
    return roles_.Required(service, method);
  }
  /// Whether calls of the method go to the audit trail: everything above
  /// observer (motion, lease, power, cell and calibration changes), and
  /// Stop.
  bool Audited(absl::string_view service, absl::string_view method) const {
    return Required(service, method) >= Role::kOperator || method == "Stop";
  }

 private:
  MethodRoles roles_;
  const Logger* log_;
  mutable std::mutex mu_;
  std::string path_;                         // guarded by mu_
  std::shared_ptr<const TokenTable> table_;  // guarded by mu_; null: off
};

}  // namespace d2delta::server

#endif  // D2DELTA_SERVER_ACCESS_H_
