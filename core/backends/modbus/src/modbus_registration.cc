#include "d2delta/modbus/modbus_registration.h"

#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "d2delta/config/v1/modbus_config.pb.h"
#include "d2delta/config_yaml/yaml_message.h"

namespace d2delta::modbus {
namespace {

using config_yaml::BadValue;
using config_yaml::DurationNs;

absl::Status ResolveDrive(const config::v1::ModbusDrive& c,
                          absl::string_view name, DriveOptions* d) {
  if (!c.host().empty()) d->host = c.host();
  if (c.has_port()) d->port = c.port();
  if (c.has_unit_id()) d->unit_id = c.unit_id();
  if (c.has_counts_per_revolution())
    d->scaling.counts_per_revolution = c.counts_per_revolution();
  if (c.has_gear_ratio()) d->scaling.gear_ratio = c.gear_ratio();
  if (c.has_direction()) d->scaling.direction = c.direction();
  if (c.has_zero_offset_counts())
    d->scaling.zero_offset_counts = c.zero_offset_counts();
  if (c.referencing() == "homing") {
    d->referencing = Referencing::kHoming;
  } else if (c.referencing().empty() || c.referencing() == "absolute") {
    d->referencing = Referencing::kAbsolute;
  } else {
    return BadValue(absl::StrCat(name, ".referencing"),
                    absl::StrCat("'", c.referencing(),
                                 "' is not \"absolute\" or \"homing\""));
  }
  if (c.has_homing_method()) d->homing_method = c.homing_method();
  return absl::OkStatus();
}

void ResolveRegisters(const config::v1::ModbusRegisters& c, RegisterMap* r) {
  if (c.has_controlword()) r->controlword = c.controlword();
  if (c.has_statusword()) r->statusword = c.statusword();
  if (c.has_modes_of_operation())
    r->modes_of_operation = c.modes_of_operation();
  if (c.has_modes_display()) r->modes_display = c.modes_display();
  if (c.has_target_position()) r->target_position = c.target_position();
  if (c.has_velocity_offset()) r->velocity_offset = c.velocity_offset();
  if (c.has_position_actual()) r->position_actual = c.position_actual();
  if (c.has_velocity_actual()) r->velocity_actual = c.velocity_actual();
  if (c.has_error_code()) r->error_code = c.error_code();
  if (c.has_homing_method()) r->homing_method = c.homing_method();
  if (c.has_watchdog_ms()) r->watchdog_ms = c.watchdog_ms();
  if (c.has_digital_inputs()) r->digital_inputs = c.digital_inputs();
  if (c.has_digital_outputs()) r->digital_outputs = c.digital_outputs();
}

// "theta1" (or empty) -> 0, "theta4" -> 1; `field` names the key.
absl::StatusOr<int> DriveIndex(absl::string_view field,
                               const std::string& drive) {
  if (drive == "theta4") return 1;
  if (drive.empty() || drive == "theta1") return 0;
  return BadValue(
      field, absl::StrCat("'", drive, "' is not \"theta1\" or \"theta4\""));
}

absl::Status ResolveEmergencyStop(const config::v1::ModbusEmergencyStopInput& c,
                                  EmergencyStopInput* e) {
  absl::StatusOr<int> drive =
      DriveIndex("emergency_stop_input.drive", c.drive());
  if (!drive.ok()) return drive.status();
  e->drive = *drive;
  if (c.has_bit()) e->bit = c.bit();
  if (c.has_active_low()) e->active_low = c.active_low();
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<ModbusBackendOptions> ModbusOptionsFromConfig(
    const core::BackendConfig& config) {
  const std::string& source = config.section_source;
  const std::string key = config.name;
  config::v1::Modbus c;
  if (absl::Status s = config_yaml::ParseYamlInto(
          config.section, absl::StrCat(source, ": ", key), &c);
      !s.ok()) {
    return s;
  }
  ModbusBackendOptions o;
  o.theta4.unit_id = 2;  // two drives on one RTU line need two ids
  if (c.transport() == "rtu") {
    o.transport = Transport::kRtu;
  } else if (c.transport().empty() || c.transport() == "tcp") {
    o.transport = Transport::kTcp;
  } else {
    return config_yaml::KeyError(
        source, key,
        BadValue("transport", absl::StrCat("'", c.transport(),
                                           "' is not \"tcp\" or "
                                           "\"rtu\"")));
  }
  if (!c.serial_device().empty()) o.serial_device = c.serial_device();
  if (c.has_baud()) o.baud = c.baud();
  if (c.parity().size() == 1) {
    o.parity = c.parity()[0];
  } else if (!c.parity().empty()) {
    return config_yaml::KeyError(
        source, key,
        BadValue("parity",
                 absl::StrCat("'", c.parity(), "' is not N, E or O")));
  }
  if (c.has_data_bits()) o.data_bits = c.data_bits();
  if (c.has_stop_bits()) o.stop_bits = c.stop_bits();
  if (absl::Status s = ResolveDrive(c.theta1(), "theta1", &o.theta1); !s.ok())
    return config_yaml::KeyError(source, key, s);
  if (absl::Status s = ResolveDrive(c.theta4(), "theta4", &o.theta4); !s.ok())
    return config_yaml::KeyError(source, key, s);
  ResolveRegisters(c.registers(), &o.registers);
  const std::string& order = c.registers().word_order();
  if (order == "low_word_first") {
    o.registers.word_order = WordOrder::kLowWordFirst;
  } else if (!order.empty() && order != "high_word_first") {
    return config_yaml::KeyError(
        source, absl::StrCat(key, ".registers"),
        BadValue("word_order", absl::StrCat("'", order,
                                            "' is not \"high_word_first\" or "
                                            "\"low_word_first\"")));
  }
  if (c.has_bus_cycle_hz()) o.bus_cycle_hz = c.bus_cycle_hz();
  if (c.has_response_timeout())
    o.response_timeout_ns = DurationNs(c.response_timeout());
  if (c.has_stale_feedback())
    o.stale_feedback_ns = DurationNs(c.stale_feedback());
  if (c.has_watchdog()) {
    o.watchdog_ms = static_cast<int>(DurationNs(c.watchdog()) / 1'000'000);
  }
  if (c.has_enable_timeout())
    o.enable_timeout_ns = DurationNs(c.enable_timeout());
  if (c.has_homing_timeout())
    o.homing_timeout_ns = DurationNs(c.homing_timeout());
  if (c.has_max_velocity_rad_per_s())
    o.max_velocity_rad_per_s = c.max_velocity_rad_per_s();
  if (c.has_max_acceleration_rad_per_s2())
    o.max_acceleration_rad_per_s2 = c.max_acceleration_rad_per_s2();
  if (c.has_emergency_stop_input()) {
    o.emergency_stop_input.emplace();
    if (absl::Status s = ResolveEmergencyStop(c.emergency_stop_input(),
                                              &*o.emergency_stop_input);
        !s.ok()) {
      return config_yaml::KeyError(source, key, s);
    }
  }
  if (c.has_digital_outputs()) {
    absl::StatusOr<int> drive =
        DriveIndex("digital_outputs.drive", c.digital_outputs().drive());
    if (!drive.ok()) return config_yaml::KeyError(source, key, drive.status());
    o.digital_outputs.drive = *drive;
    o.digital_outputs.count = c.digital_outputs().count();
  }
  if (absl::Status s = o.Validate(); !s.ok()) {
    return config_yaml::KeyError(source, key, s);
  }
  return o;
}

absl::Status RegisterModbusBackend(core::BackendRegistry* registry) {
  return registry->Register(
      "modbus",
      [](const core::BackendConfig& c)
          -> absl::StatusOr<std::unique_ptr<core::Backend>> {
        absl::StatusOr<ModbusBackendOptions> options =
            ModbusOptionsFromConfig(c);
        if (!options.ok()) return options.status();
        return NewModbusBackend(*options, c.clock);
      });
}

}  // namespace d2delta::modbus
