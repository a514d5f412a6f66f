#ifndef D2DELTA_CORE_BACKEND_REGISTRY_H_
#define D2DELTA_CORE_BACKEND_REGISTRY_H_

/// @file
/// Backends are created by name from configuration. The registry is an
/// ordinary object (no global state): RegisterBuiltinBackends() adds the
/// built-in ones, so a new backend is a new file plus one line there.

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "d2delta/core/backend.h"
#include "d2delta/core/clock.h"
#include "d2delta/core/sim_backend.h"

namespace d2delta::core {

/// Everything a backend factory may need. Each backend reads its own part.
struct BackendConfig {
  std::string name = "sim";
  const Clock* clock = nullptr;  ///< Required; outlives the backend.
  SimOptions sim;
};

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

/// Adds "sim" (and, later, the real backends).
void RegisterBuiltinBackends(BackendRegistry* registry);

}  // namespace d2delta::core

#endif  // D2DELTA_CORE_BACKEND_REGISTRY_H_
