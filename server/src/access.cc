#include "d2delta/server/access.h"

#include <google/protobuf/descriptor.h>

#include <utility>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "d2delta/config/v1/server_config.pb.h"
#include "d2delta/config_yaml/yaml_message.h"
#include "d2delta/server/runtime_names.h"
#include "d2delta/util/error_info.h"
#include "d2delta/util/file_text.h"
#include "d2delta/util/sha256.h"
#include "d2delta/v1/access.pb.h"
#include "d2delta/v1/calibration_service.pb.h"
#include "d2delta/v1/cell_service.pb.h"
#include "d2delta/v1/debug_service.grpc.pb.h"
#include "d2delta/v1/kinematics_service.pb.h"
#include "d2delta/v1/motion_service.pb.h"
#include "d2delta/v1/robot_service.pb.h"
#include "d2delta/v1/workspace_service.pb.h"

namespace d2delta::server {
namespace {

bool IsLowerHex64(absl::string_view s) {
  if (s.size() != 64) return false;
  for (char c : s) {
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  }
  return true;
}

std::string Key(absl::string_view service, absl::string_view method) {
  return absl::StrCat(service, "/", method);
}

// The reasons a client can act on (google.rpc.ErrorInfo.reason).
constexpr const char* kNoToken = util::kReasonTokenMissing;
constexpr const char* kBadToken = util::kReasonTokenInvalid;
constexpr const char* kRole = util::kReasonRoleInsufficient;

}  // namespace

absl::string_view RoleName(Role role) {
  switch (role) {
    case Role::kObserver:
      return "observer";
    case Role::kOperator:
      return "operator";
    case Role::kAdmin:
      return "admin";
    case Role::kNone:
      break;
  }
  return "none";
}

absl::StatusOr<Role> ParseRole(absl::string_view name) {
  for (Role r : {Role::kObserver, Role::kOperator, Role::kAdmin}) {
    if (name == RoleName(r)) return r;
  }
  return absl::InvalidArgumentError(absl::StrCat(
      "role \"", name, "\" is not known (known: observer, operator, admin)"));
}

absl::StatusOr<TokenTable> TokenTable::Parse(absl::string_view yaml,
                                             absl::string_view source) {
  config::v1::TokensFile file;
  if (absl::Status s = config_yaml::ParseYamlInto(yaml, source, &file);
      !s.ok()) {
    return s;
  }
  TokenTable table;
  absl::flat_hash_map<std::string, int> names;
  for (int i = 0; i < file.tokens_size(); ++i) {
    const config::v1::Token& t = file.tokens(i);
    const std::string at = absl::StrCat(source, ": tokens[", i, "]");
    if (t.name().empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat(at,
                       ".name: a name is required (it is who the caller "
                       "is in the logs)"));
    }
    absl::StatusOr<Role> role = ParseRole(t.role());
    if (!role.ok()) {
      return absl::InvalidArgumentError(absl::StrCat(
          at, ".role (", t.name(), "): ", role.status().message()));
    }
    const std::string hash = absl::AsciiStrToLower(t.sha256());
    if (!IsLowerHex64(hash)) {
      return absl::InvalidArgumentError(
          absl::StrCat(at, ".sha256 (", t.name(),
                       "): must be the 64 hex digits of the "
                       "token's SHA-256 (d2ctl token new prints it), got ",
                       t.sha256().size(), " characters"));
    }
    if (auto [it, added] = names.emplace(t.name(), i); !added) {
      return absl::InvalidArgumentError(absl::StrCat(at, ".name: \"", t.name(),
                                                     "\" is already tokens[",
                                                     it->second, "]'s name"));
    }
    if (!table.by_hash_.emplace(hash, Caller{t.name(), *role}).second) {
      return absl::InvalidArgumentError(absl::StrCat(
          at, ".sha256 (", t.name(), "): the same token as another entry"));
    }
  }
  return table;
}

absl::StatusOr<TokenTable> TokenTable::Load(const std::string& path) {
  absl::StatusOr<std::string> text = util::ReadFileText(path, "tokens file");
  if (!text.ok()) return text.status();
  return Parse(*text, path);
}

const Caller* TokenTable::Find(absl::string_view token) const {
  auto it = by_hash_.find(util::Sha256Hex(token));
  return it == by_hash_.end() ? nullptr : &it->second;
}

absl::StatusOr<MethodRoles> MethodRoles::FromServices(
    const std::vector<const google::protobuf::ServiceDescriptor*>& services) {
  MethodRoles roles;
  for (const google::protobuf::ServiceDescriptor* service : services) {
    for (int i = 0; i < service->method_count(); ++i) {
      const google::protobuf::MethodDescriptor* m = service->method(i);
      const v1::Role role = m->options().GetExtension(v1::minimum_role);
      if (role == v1::ROLE_UNSPECIFIED) {
        return absl::InternalError(absl::StrCat(
            m->full_name(),
            " has no (d2delta.v1.minimum_role) option: every "
            "method must say who may call it (proto/d2delta/v1/access.proto)"));
      }
      roles.roles_[Key(service->full_name(), m->name())] =
          static_cast<Role>(role);
    }
  }
  return roles;
}

absl::StatusOr<MethodRoles> MethodRoles::ForAllServices() {
  // Found through a message of each file: that links the file's generated
  // code (and so its descriptors) into every binary that calls this.
  const std::pair<const google::protobuf::Descriptor*, const char*> files[] = {
      {v1::GetRobotInfoRequest::descriptor(), "RobotService"},
      {v1::ForwardKinematicsRequest::descriptor(), "KinematicsService"},
      {v1::CheckReachabilityRequest::descriptor(), "WorkspaceService"},
      {v1::MoveLinearRequest::descriptor(), "MotionService"},
      {v1::InjectFaultRequest::descriptor(), "DebugService"},
      {v1::CreateCalibrationJobRequest::descriptor(), "CalibrationService"},
      {v1::CreateTaughtPointRequest::descriptor(), "CellService"}};
  std::vector<const google::protobuf::ServiceDescriptor*> services;
  for (const auto& [message, name] : files) {
    const google::protobuf::ServiceDescriptor* service =
        message->file()->FindServiceByName(name);
    if (service == nullptr) {
      return absl::InternalError(
          absl::StrCat(name, " is not in ", message->file()->name()));
    }
    services.push_back(service);
  }
  return FromServices(services);
}

Role MethodRoles::Required(absl::string_view service,
                           absl::string_view method) const {
  auto it = roles_.find(Key(service, method));
  return it == roles_.end() ? Role::kNone : it->second;
}

Authorizer::Authorizer(MethodRoles roles, const Logger* log)
    : roles_(std::move(roles)), log_(log) {}

absl::Status Authorizer::Load(const std::string& path) {
  absl::StatusOr<TokenTable> table = TokenTable::Load(path);
  if (!table.ok()) return table.status();
  auto next = std::make_shared<const TokenTable>(*std::move(table));
  std::lock_guard<std::mutex> lock(mu_);
  path_ = path;
  table_ = std::move(next);
  return absl::OkStatus();
}

absl::Status Authorizer::Reload() {
  std::string path;
  {
    std::lock_guard<std::mutex> lock(mu_);
    path = path_;
  }
  if (path.empty()) {
    return absl::FailedPreconditionError(
        "authentication is off (no auth.tokens_file): nothing to reload");
  }
  return Load(path);
}

bool Authorizer::enabled() const {
  std::lock_guard<std::mutex> lock(mu_);
  return table_ != nullptr;
}

absl::StatusOr<Caller> Authorizer::Authorize(
    absl::string_view service, absl::string_view method,
    const std::vector<absl::string_view>& authorization,
    absl::string_view peer) const {
  const Role needed = roles_.Required(service, method);
  const std::string name = Key(service, method);
  if (needed == Role::kNone) {
    // Not in the descriptors the server was built with: never guess.
    return absl::PermissionDeniedError(
        absl::StrCat(name, " has no role assigned: refused"));
  }
  std::shared_ptr<const TokenTable> table;
  {
    std::lock_guard<std::mutex> lock(mu_);
    table = table_;
  }
  if (table == nullptr) return Caller{"anonymous", Role::kAdmin};

  auto deny = [&](absl::Status status, absl::string_view who) {
    if (log_ != nullptr) {
      log_->Warning(
          "denied",
          absl::StrCat("method=", name, " caller=", who, " peer=", peer,
                       " code=", absl::StatusCodeToString(status.code())));
    }
    return status;
  };
  if (authorization.empty()) {
    return deny(util::WithErrorInfo(absl::UnauthenticatedError(absl::StrCat(
                                        name,
                                        " needs a token: send the metadata "
                                        "\"authorization: Bearer TOKEN\"")),
                                    kNoToken, ""),
                "(none)");
  }
  constexpr absl::string_view kScheme = "bearer ";
  const absl::string_view header = authorization.front();
  if (authorization.size() != 1 || header.size() <= kScheme.size() ||
      !absl::StartsWithIgnoreCase(header, kScheme)) {
    return deny(
        util::WithErrorInfo(absl::UnauthenticatedError(absl::StrCat(
                                name,
                                ": the authorization metadata must be one "
                                "value \"Bearer TOKEN\"")),
                            kBadToken, ""),
        "(malformed)");
  }
  const Caller* caller = table->Find(
      absl::StripLeadingAsciiWhitespace(header.substr(kScheme.size())));
  if (caller == nullptr) {
    return deny(
        util::WithErrorInfo(absl::UnauthenticatedError(absl::StrCat(
                                name,
                                ": the token is not known (revoked, or not in "
                                "the server's tokens file)")),
                            kBadToken, ""),
        "(unknown token)");
  }
  if (caller->role < needed) {
    return deny(
        util::Error(absl::PermissionDeniedError(absl::StrCat(
                        name, " needs the role ", RoleName(needed), "; \"",
                        caller->name, "\" is ", RoleName(caller->role))),
                    kRole,
                    {{"role", std::string(RoleName(caller->role))},
                     {"required_role", std::string(RoleName(needed))}}),
        caller->name);
  }
  return *caller;
}

}  // namespace d2delta::server
