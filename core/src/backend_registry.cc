#include "d2delta/core/backend_registry.h"

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace d2delta::core {

absl::Status BackendRegistry::Register(const std::string& name,
                                       Factory factory) {
  if (!factories_.emplace(name, std::move(factory)).second) {
    return absl::AlreadyExistsError(
        absl::StrCat("a backend named \"", name, "\" is already registered"));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::unique_ptr<Backend>> BackendRegistry::Create(
    const BackendConfig& config) const {
  if (config.clock == nullptr) {
    return absl::InvalidArgumentError("backend config has no clock");
  }
  auto it = factories_.find(config.name);
  if (it == factories_.end()) {
    return absl::NotFoundError(absl::StrCat(
        "backend \"", config.name,
        "\" is not known (known: ", absl::StrJoin(Names(), ", "), ")"));
  }
  return it->second(config);
}

std::vector<std::string> BackendRegistry::Names() const {
  std::vector<std::string> names;
  for (const auto& [name, factory] : factories_) names.push_back(name);
  return names;
}

}  // namespace d2delta::core
