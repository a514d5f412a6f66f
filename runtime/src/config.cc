#include "d2delta/runtime/config.h"

#include <arpa/inet.h>
#include <google/protobuf/util/json_util.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <tuple>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "config_error.h"
#include "d2delta/backends/builtin_backends.h"
#include "d2delta/config_yaml/yaml_message.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/runtime/convert.h"
#include "d2delta/runtime/motion_config.h"
#include "d2delta/util/error_info.h"
#include "d2delta/util/file_text.h"
#include "d2delta/util/json_text.h"
#include "security_config.h"

namespace d2delta::runtime {
namespace {

using util::JsonQuote;

int OrDefault(int value, int fallback) { return value == 0 ? fallback : value; }

absl::Status CheckPositive(absl::string_view source, absl::string_view key,
                           int value) {
  if (value < 0) {
    return ConfigError(
        source, key, absl::StrCat(value, " must be > 0 (0 or unset: default)"));
  }
  return absl::OkStatus();
}

// Creates the directory if needed and proves it is writable.
absl::Status PrepareStateDir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    return absl::FailedPreconditionError(absl::StrCat(
        "state_dir \"", dir, "\" cannot be created: ", ec.message()));
  }
  const std::string probe = dir + "/.write-test";
  std::FILE* f = std::fopen(probe.c_str(), "w");
  if (f == nullptr) {
    return absl::FailedPreconditionError(absl::StrCat(
        "state_dir \"", dir, "\" is not writable: ", std::strerror(errno)));
  }
  std::fclose(f);
  std::remove(probe.c_str());
  return absl::OkStatus();
}

}  // namespace

core::BackendConfig BackendConfigFor(const ServerSettings& settings,
                                     const std::string& name,
                                     const core::Clock* clock) {
  core::BackendConfig c;
  c.name = name;
  c.clock = clock;
  auto section = settings.backend_sections.find(name);
  if (section != settings.backend_sections.end()) c.section = section->second;
  c.section_source = settings.config_source;
  c.rest_position = settings.rest_position;
  return c;
}

absl::StatusOr<config::v1::ServerConfig> ParseConfigYaml(
    absl::string_view yaml, absl::string_view source) {
  config::v1::ServerConfig config;
  std::map<std::string, std::string> sections;
  if (absl::Status s = config_yaml::ParseYamlSplittingSections(
          yaml, source, &config, &sections);
      !s.ok()) {
    return s;
  }
  for (auto& [key, text] : sections) {
    (*config.mutable_backend_sections())[key] = std::move(text);
  }
  return config;
}

absl::StatusOr<config::v1::ServerConfig> LoadConfigFile(
    const std::string& path) {
  absl::StatusOr<std::string> text = util::ReadFileText(path, "config file");
  if (!text.ok()) return text.status();
  return ParseConfigYaml(*text, path);
}

bool IsLoopbackAddress(const std::string& listen_address) {
  // A Unix socket never leaves the machine.
  if (absl::StartsWith(listen_address, "unix:")) return true;
  const size_t colon = listen_address.rfind(':');
  std::string host = listen_address.substr(0, colon);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  }
  if (host == "localhost" || host == "::1") return true;
  // An IPv4 address in 127.0.0.0/8, parsed: "127.0.0.1.example.com" is a
  // name anyone can point elsewhere.
  in_addr v4{};
  return inet_pton(AF_INET, host.c_str(), &v4) == 1 &&
         (ntohl(v4.s_addr) >> 24) == 127;
}

absl::StatusOr<ServerSettings> ResolveSettings(
    const config::v1::ServerConfig& config, const ConfigOverrides& overrides,
    absl::string_view source, const core::BackendRegistry* backends) {
  core::BackendRegistry builtin;
  if (backends == nullptr) {
    backends::RegisterBuiltinBackends(&builtin);
    backends = &builtin;
  }
  ServerSettings s;
  s.config_source = std::string(source);
  if (!config.listen_address().empty())
    s.listen_address = config.listen_address();
  if (overrides.listen_address) s.listen_address = *overrides.listen_address;
  if (s.listen_address.find(':') == std::string::npos) {
    return ConfigError(source, "listen_address",
                       absl::StrCat("\"", s.listen_address,
                                    "\" must be host:port (port 0: any free)"));
  }

  if (absl::Status st = ResolveSecuritySettings(config, source, &s); !st.ok())
    return st;
  if (overrides.metrics_listen_address) {
    s.metrics_listen_address = *overrides.metrics_listen_address;
  }
  if (absl::Status st = ResolveHttpSettings(config, overrides, source, &s);
      !st.ok()) {
    return st;
  }

  if (!config.backend().empty()) s.backend = config.backend();
  if (overrides.backend) s.backend = *overrides.backend;
  const std::vector<std::string> known = backends->Names();
  if (std::find(known.begin(), known.end(), s.backend) == known.end()) {
    return ConfigError(
        source, "backend",
        absl::StrCat("\"", s.backend, "\" is not a known backend (known: ",
                     absl::StrJoin(known, ", "), ")"));
  }
  for (const auto& [key, text] : config.backend_sections()) {
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      return ConfigError(
          source, key,
          absl::StrCat("neither a configuration key nor a backend's section "
                       "(backends: ",
                       absl::StrJoin(known, ", "), ")"));
    }
    s.backend_sections[key] = text;
  }

  std::string level = config.log_level().empty() ? "info" : config.log_level();
  if (overrides.log_level) level = *overrides.log_level;
  absl::StatusOr<LogLevel> parsed = ParseLogLevel(level);
  if (!parsed.ok())
    return ConfigError(source, "log_level", parsed.status().message());
  s.log_level = *parsed;

  const config::v1::Limits& l = config.limits();
  for (const auto& [key, value] :
       {std::pair<const char*, int>{"limits.max_batch_points",
                                    l.max_batch_points()},
        {"limits.max_receive_message_bytes", l.max_receive_message_bytes()},
        {"limits.max_send_message_bytes", l.max_send_message_bytes()},
        {"limits.max_grid_cells", l.max_grid_cells()}}) {
    if (absl::Status st = CheckPositive(source, key, value); !st.ok())
      return st;
  }
  s.max_batch_points = OrDefault(l.max_batch_points(), s.max_batch_points);
  s.max_receive_message_bytes =
      OrDefault(l.max_receive_message_bytes(), s.max_receive_message_bytes);
  s.max_send_message_bytes =
      OrDefault(l.max_send_message_bytes(), s.max_send_message_bytes);
  s.max_grid_cells = OrDefault(l.max_grid_cells(), s.max_grid_cells);
  for (const auto& [key, value] :
       {std::pair<const char*, int>{"limits.max_streams_per_client",
                                    l.max_streams_per_client()},
        {"limits.max_streams_total", l.max_streams_total()}}) {
    if (absl::Status st = CheckPositive(source, key, value); !st.ok())
      return st;
  }
  s.max_streams_per_client =
      OrDefault(l.max_streams_per_client(), s.max_streams_per_client);
  s.max_streams_total = OrDefault(l.max_streams_total(), s.max_streams_total);
  if (s.max_streams_per_client > s.max_streams_total) {
    return ConfigError(source, "limits.max_streams_per_client",
                       absl::StrCat(s.max_streams_per_client,
                                    " must be <= limits.max_streams_total (",
                                    s.max_streams_total, ")"));
  }
  for (const auto& [key, duration, out] :
       {std::tuple<const char*, const google::protobuf::Duration*, int64_t*>{
            "limits.stalled_stream_timeout", &l.stalled_stream_timeout(),
            &s.stalled_stream_timeout_ns},
        {"limits.default_wait_timeout", &l.default_wait_timeout(),
         &s.default_wait_timeout_ns}}) {
    const int64_t ns = duration->seconds() * 1'000'000'000 + duration->nanos();
    if (ns < 0 || (ns > 0 && ns < 100'000'000)) {
      return ConfigError(source, key,
                         absl::StrCat(static_cast<double>(ns) * 1e-9,
                                      " s must be >= 0.1 s (unset: default)"));
    }
    if (ns > 0) *out = ns;
  }

  absl::StatusOr<core::SingularityMargins> margins = FromProto(
      config.default_margins(), core::SingularityMargins{}, "default_margins");
  if (!margins.ok()) {
    return ConfigError(source, util::ErrorField(margins.status()),
                       margins.status().message());
  }
  s.default_margins = *margins;

  absl::StatusOr<core::GeometrySpec> spec =
      MergeGeometry(config.geometry(), core::GeometrySpec{}, "geometry");
  if (!spec.ok()) {
    return ConfigError(source, util::ErrorField(spec.status()),
                       spec.status().message());
  }
  absl::StatusOr<core::RobotGeometry> nominal =
      core::RobotGeometry::Create(*spec);
  if (!nominal.ok()) {
    const std::string field = util::ErrorField(nominal.status());
    return ConfigError(source, field.empty() ? "geometry" : "geometry." + field,
                       nominal.status().message());
  }
  s.nominal_geometry = *nominal;
  s.geometry = *nominal;

  if (!config.state_dir().empty()) s.state_dir = config.state_dir();
  if (overrides.state_dir) s.state_dir = *overrides.state_dir;
  if (absl::Status st = PrepareStateDir(s.state_dir); !st.ok()) return st;

  // A geometry saved in the state directory (an applied calibration)
  // overrides the nominal one; a broken file stops the start.
  const std::string state_geometry = s.state_dir + "/" + kStateGeometryFile;
  absl::StatusOr<std::optional<std::string>> text =
      util::ReadFileIfExists(state_geometry, "saved geometry");
  if (!text.ok()) return absl::FailedPreconditionError(text.status().message());
  if (text->has_value()) {
    v1::Geometry saved;
    google::protobuf::util::JsonParseOptions options;
    options.ignore_unknown_fields = false;
    const auto parse =
        google::protobuf::util::JsonStringToMessage(**text, &saved, options);
    if (!parse.ok()) {
      return absl::FailedPreconditionError(
          absl::StrCat(state_geometry, ": ", std::string(parse.message())));
    }
    absl::StatusOr<core::GeometrySpec> merged =
        MergeGeometry(saved, nominal->spec(), "geometry");
    absl::StatusOr<core::RobotGeometry> g =
        merged.ok() ? core::RobotGeometry::Create(*merged)
                    : absl::StatusOr<core::RobotGeometry>(merged.status());
    if (!g.ok()) {
      return absl::FailedPreconditionError(
          absl::StrCat(state_geometry, ": ", g.status().message()));
    }
    s.geometry = *g;
    s.geometry_source = state_geometry;
  }
  if (absl::Status st = ResolveMotionSettings(config, source, &s); !st.ok()) {
    return st;
  }
  // Where the arm rests by default: the joints of (0, -155) mm (a
  // simulator starts there unless its section says otherwise).
  absl::StatusOr<core::JointAngles> rest =
      core::InverseKinematics(s.geometry, {0.0, -155.0});
  if (rest.ok()) s.rest_position = *rest;
  // Each backend checks its own section: the one in use and every other
  // one present, so a typo in a section not used today is found today.
  for (const std::string& name : known) {
    if (name != s.backend && s.backend_sections.count(name) == 0) continue;
    core::SteadyClock clock;  // a factory does not touch hardware
    absl::StatusOr<std::unique_ptr<core::Backend>> checked =
        backends->Create(BackendConfigFor(s, name, &clock));
    if (!checked.ok()) return checked.status();
  }
  return s;
}

}  // namespace d2delta::runtime
