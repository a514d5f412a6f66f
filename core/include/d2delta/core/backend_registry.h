#ifndef D2DELTA_CORE_BACKEND_REGISTRY_H_
#define D2DELTA_CORE_BACKEND_REGISTRY_H_

/// @file
/// Backends are created by name from configuration. The registry is an
/// ordinary object (no global state). Each backend library registers its own
/// factory (sim: d2delta/sim/sim_registration.h, modbus:
/// d2delta/modbus/modbus_registration.h); d2deltad's list of them is
/// core/backends/builtin (one line per backend), and a test or an embedder
/// adds more through server::ServerHooks::more_backends. docs/backends.md.

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "d2delta/core/backend.h"
#include "d2delta/core/clock.h"
#include "d2delta/core/types.h"

namespace d2delta::core {

/// Everything a backend factory may need.
struct BackendConfig {
  std::string name = "sim";
  const Clock* clock = nullptr;  ///< Required; outlives the backend.
  /// The backend's own section of the configuration file (the YAML text
  /// under the top-level key named after it), passed through unread by
  /// the server; empty: every default. The factory parses and checks it.
  std::string section;
  /// Prefix of the factory's messages about `section`: the file and key
  /// ("d2deltad.yaml: modbus"), so an error reads
  /// "d2deltad.yaml: modbus: theta1.unit_id = 0 must be in [1, 247]".
  std::string section_source;
  /// Where the arm rests when nothing else says (the joints of the
  /// server's rest pose): a simulator starts there unless its section
  /// sets a start; real drives measure and ignore it.
  std::optional<JointAngles> rest_position;
};

/// A backend's factory makes the backend (not opened) from its config,
/// parsing and checking the section. It must not touch hardware (Open()
/// does): the server also calls it at start-up only to check the sections
/// of backends that are not in use, and drops the result.
class BackendRegistry {
 public:
  using Factory = std::function<absl::StatusOr<std::unique_ptr<Backend>>(
      const BackendConfig&)>;

  /// @return ALREADY_EXISTS if `name` is taken.
  absl::Status Register(const std::string& name, Factory factory);

  /// @return NOT_FOUND naming the known backends for an unknown name,
  ///   INVALID_ARGUMENT without a clock, or the factory's error.
  absl::StatusOr<std::unique_ptr<Backend>> Create(
      const BackendConfig& config) const;

  std::vector<std::string> Names() const;

 private:
  std::map<std::string, Factory> factories_;
};

}  // namespace d2delta::core

#endif  // D2DELTA_CORE_BACKEND_REGISTRY_H_
