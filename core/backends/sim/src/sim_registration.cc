#include "d2delta/sim/sim_registration.h"

#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "d2delta/config/v1/sim_config.pb.h"
#include "d2delta/config_yaml/yaml_message.h"

namespace d2delta::sim {

absl::StatusOr<core::SimOptions> SimOptionsFromConfig(
    const core::BackendConfig& config) {
  config::v1::Sim sc;
  const std::string key = config.name;
  if (absl::Status s = config_yaml::ParseYamlInto(
          config.section, absl::StrCat(config.section_source, ": ", key), &sc);
      !s.ok()) {
    return s;
  }
  core::SimOptions sim;
  if (sc.has_natural_frequency_hz())
    sim.natural_frequency_hz = sc.natural_frequency_hz();
  if (sc.has_damping_ratio()) sim.damping_ratio = sc.damping_ratio();
  if (sc.has_max_velocity_rad_per_s())
    sim.max_velocity_rad_per_s = sc.max_velocity_rad_per_s();
  if (sc.has_max_acceleration_rad_per_s2())
    sim.max_acceleration_rad_per_s2 = sc.max_acceleration_rad_per_s2();
  if (sc.has_counts_per_revolution())
    sim.counts_per_revolution = sc.counts_per_revolution();
  if (sc.has_position_noise_rad())
    sim.position_noise_rad = sc.position_noise_rad();
  if (sc.has_velocity_noise_rad_per_s())
    sim.velocity_noise_rad_per_s = sc.velocity_noise_rad_per_s();
  if (sc.has_latency()) sim.latency_ns = config_yaml::DurationNs(sc.latency());
  if (sc.has_quick_stop_deceleration_rad_per_s2()) {
    sim.quick_stop_deceleration_rad_per_s2 =
        sc.quick_stop_deceleration_rad_per_s2();
  }
  if (sc.has_initial_position()) {
    sim.initial_position = {sc.initial_position().theta1_rad(),
                            sc.initial_position().theta4_rad()};
  } else if (config.rest_position.has_value()) {
    sim.initial_position = *config.rest_position;
  }
  if (absl::Status s = sim.Validate(); !s.ok()) {
    return config_yaml::KeyError(config.section_source, key, s);
  }
  return sim;
}

absl::Status RegisterSimBackend(core::BackendRegistry* registry) {
  return registry->Register(
      "sim",
      [](const core::BackendConfig& c)
          -> absl::StatusOr<std::unique_ptr<core::Backend>> {
        absl::StatusOr<core::SimOptions> options = SimOptionsFromConfig(c);
        if (!options.ok()) return options.status();
        return std::unique_ptr<core::Backend>(
            new core::SimBackend(*options, c.clock));
      });
}

}  // namespace d2delta::sim
