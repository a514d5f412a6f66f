#ifndef D2DELTA_RUNTIME_CONFIG_H_
#define D2DELTA_RUNTIME_CONFIG_H_

/// @file
/// The server configuration: a YAML file whose schema is the proto message
/// d2delta.config.v1.ServerConfig (YAML -> JSON -> JsonStringToMessage, so
/// unknown keys and wrong types are rejected), plus command-line overrides,
/// resolved into validated settings. docs/configuration.md documents every
/// key; deploy/config/d2deltad.yaml is the example.

#include <google/protobuf/message.h>

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "d2delta/config/v1/server_config.pb.h"
#include "d2delta/core/backend_registry.h"
#include "d2delta/core/controller.h"
#include "d2delta/core/geometry.h"
#include "d2delta/core/singularity.h"
#include "d2delta/core/trajectory.h"
#include "d2delta/runtime/log.h"

namespace d2delta::runtime {

/// Motion execution settings (config key `motion`).
struct MotionSettings {
  core::ControllerOptions controller;
  /// Ceiling of every motion's limits.
  core::MotionLimits limits;
  int64_t lease_ttl_ns = 500'000'000;
  int records_kept = 16;
  int record_max_samples = 120000;
  /// Unset: on when the backend injects faults (the simulator).
  std::optional<bool> debug_service;
  /// Jogging: the deadman's timeout, and the jog limits as a fraction of
  /// `limits` (docs/operating.md).
  int64_t jog_timeout_ns = 200'000'000;
  double jog_speed_fraction = 0.1;
};

/// TLS for the API (config key `tls`; docs/security.md).
struct TlsSettings {
  std::string cert_file;
  std::string key_file;
  /// Empty: client certificates are not requested.
  std::string client_ca_file;
  bool require_client_cert = false;
  /// The files' PEM text, read and checked by ResolveSettings.
  std::string cert_pem;
  std::string key_pem;
  std::string client_ca_pem;
};

/// HTTP/JSON (Connect) and the HMI (config `http`; docs/http.md).
struct HttpSettings {
  /// host:port; empty: off.
  std::string listen_address;
  /// The HMI's files; empty: no HMI (the API still works).
  std::string web_root;
  /// Origins allowed to call from other pages (CORS); empty: none.
  std::vector<std::string> cors_allowed_origins;
  int max_streams = 16;
  int max_threads = 64;
};

/// Everything the server needs, validated.
struct ServerSettings {
  std::string listen_address = "127.0.0.1:50051";
  /// Plaintext on a non-loopback address only when allowed (config
  /// allow_plaintext_non_loopback); checked by ResolveSettings.
  bool allow_plaintext_non_loopback = false;
  /// Absent: plaintext.
  std::optional<TlsSettings> tls;
  /// The tokens file (config auth.tokens_file); empty: authentication off,
  /// every caller is an anonymous admin.
  std::string tokens_file;
  core::RobotGeometry nominal_geometry = core::RobotGeometry::Default();
  /// The geometry in use: the nominal one, or the state directory's
  /// geometry.json when present.
  core::RobotGeometry geometry = core::RobotGeometry::Default();
  std::string geometry_source = "config";
  core::SingularityMargins default_margins;
  std::string state_dir = "state";
  std::string backend = "sim";
  LogLevel log_level = LogLevel::kInfo;
  int max_batch_points = 100000;
  int max_receive_message_bytes = 8 << 20;
  int max_send_message_bytes = 32 << 20;
  int max_grid_cells = 1000000;
  /// Streaming calls open at once (docs/security.md, Limits).
  int max_streams_per_client = 32;
  int max_streams_total = 256;
  /// A state stream not read for this long is dropped.
  int64_t stalled_stream_timeout_ns = 10'000'000'000;
  /// WaitMotion's deadline when the client set none.
  int64_t default_wait_timeout_ns = 600'000'000'000;
  /// The audit trail's rotation (file: state_dir/audit.log).
  int64_t audit_max_file_bytes = 10 << 20;
  int audit_files_kept = 5;
  /// GET /metrics (config `metrics`); empty: off.
  std::string metrics_listen_address;
  HttpSettings http;
  MotionSettings motion;
  /// Each backend's own section of the configuration file (YAML text by
  /// backend name), passed through unread: the backend checks it
  /// (core::BackendConfig::section). Tests set them directly too.
  std::map<std::string, std::string> backend_sections;
  /// The configuration file's name, prefixing the backends' messages.
  std::string config_source = "config";
  /// Where the arm rests by default (ResolveSettings: the joints of
  /// (0, -155) mm); a simulator starts there unless its section sets a
  /// start. Unset (a default-built ServerSettings, tests): the simulator's
  /// own default, (0, 0) rad.
  std::optional<core::JointAngles> rest_position;
};

/// Whether `listen_address` (host:port) is a loopback address: 127.0.0.0/8,
/// [::1], ::1 or localhost (or a unix: socket).
bool IsLoopbackAddress(const std::string& listen_address);

/// Command-line values that override the file.
struct ConfigOverrides {
  std::optional<std::string> listen_address;
  std::optional<std::string> state_dir;
  std::optional<std::string> log_level;
  std::optional<std::string> backend;
  std::optional<std::string> metrics_listen_address;
  std::optional<std::string> http_listen_address;
  std::optional<std::string> web_root;
};

/// Parses YAML text into the config message (config_yaml::ParseYamlInto);
/// each top-level mapping that is not a key of the schema goes to
/// backend_sections unread. `source` names the file in messages. @return
/// INVALID_ARGUMENT with source, line/key and reason.
absl::StatusOr<config::v1::ServerConfig> ParseConfigYaml(
    absl::string_view yaml, absl::string_view source);

/// Reads and parses a file. @return NOT_FOUND if it cannot be read.
absl::StatusOr<config::v1::ServerConfig> LoadConfigFile(
    const std::string& path);

/// Applies defaults and overrides, validates every value, creates the state
/// directory if needed and loads its geometry override. Never returns a
/// half-valid result. @return INVALID_ARGUMENT naming the key and reason, or
/// FAILED_PRECONDITION for an unusable state directory.
/// Every backend section is checked by its backend's factory (`backends`;
/// null: d2deltad's built-in ones), the one in use and any other present;
/// a section no backend is registered for is INVALID_ARGUMENT naming it.
absl::StatusOr<ServerSettings> ResolveSettings(
    const config::v1::ServerConfig& config, const ConfigOverrides& overrides,
    absl::string_view source, const core::BackendRegistry* backends = nullptr);

/// What the backend `name`'s factory gets from `settings`: its section,
/// the file's name, the rest position and `clock`.
core::BackendConfig BackendConfigFor(const ServerSettings& settings,
                                     const std::string& name,
                                     const core::Clock* clock);

/// Name of the geometry override file inside the state directory.
inline constexpr char kStateGeometryFile[] = "geometry.json";

}  // namespace d2delta::runtime

#endif  // D2DELTA_RUNTIME_CONFIG_H_
