#include "d2delta/runtime/config.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "d2delta/config_yaml/yaml_message.h"
#include "d2delta/modbus/modbus_registration.h"
#include "d2delta/sim/sim_registration.h"

namespace d2delta::runtime {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

std::string TempDir(const char* name) {
  const auto dir = std::filesystem::temp_directory_path() / name;
  std::filesystem::remove_all(dir);
  return dir.string();
}

// What the backends make of their sections (their own readers).
core::SimOptions SimOf(const ServerSettings& s) {
  core::SteadyClock clock;
  return sim::SimOptionsFromConfig(BackendConfigFor(s, "sim", &clock)).value();
}
modbus::ModbusBackendOptions ModbusOf(const ServerSettings& s) {
  core::SteadyClock clock;
  return modbus::ModbusOptionsFromConfig(BackendConfigFor(s, "modbus", &clock))
      .value();
}

absl::StatusOr<ServerSettings> Resolve(const std::string& yaml,
                                       const std::string& state_dir) {
  absl::StatusOr<config::v1::ServerConfig> c =
      ParseConfigYaml(yaml, "test.yaml");
  if (!c.ok()) return c.status();
  ConfigOverrides o;
  o.state_dir = state_dir;
  return ResolveSettings(*c, o, "test.yaml");
}

TEST(ConfigTest, EmptyFileGivesTheDefaults) {
  const ServerSettings s = Resolve("", TempDir("d2cfg-empty")).value();
  EXPECT_EQ(s.listen_address, "127.0.0.1:50051");
  EXPECT_EQ(s.backend, "sim");
  EXPECT_EQ(s.geometry.l2_mm(), 151.744);
  EXPECT_EQ(s.geometry_source, "config");
  EXPECT_EQ(s.max_batch_points, 100000);
  EXPECT_TRUE(std::filesystem::is_directory(s.state_dir));
}

TEST(ConfigTest, EveryKeyIsRead) {
  const std::string yaml = R"(
listen_address: 0.0.0.0:6000
allow_plaintext_non_loopback: true
backend: sim
log_level: debug
geometry:
  l1_mm: 60
  l6_mm: 38.5
  limits:
    theta1_min_rad: -1.5
  theta4_offset_rad: 0.01
  working_mode:
    left: ELBOW_MODE_OUT
default_margins:
  type1_rad: 0.04
limits:
  max_batch_points: 500
  max_grid_cells: 1000
)";
  const ServerSettings s = Resolve(yaml, TempDir("d2cfg-all")).value();
  EXPECT_EQ(s.listen_address, "0.0.0.0:6000");
  EXPECT_TRUE(s.allow_plaintext_non_loopback);
  EXPECT_EQ(s.log_level, LogLevel::kDebug);
  EXPECT_EQ(s.geometry.l1_mm(), 60.0);
  EXPECT_EQ(s.geometry.l6_mm(), 38.5);
  EXPECT_EQ(s.geometry.l2_mm(), 151.744);  // untouched keys keep defaults
  EXPECT_EQ(s.geometry.limits().theta1_min_rad, -1.5);
  EXPECT_EQ(s.geometry.spec().theta4_offset_rad, 0.01);
  EXPECT_EQ(s.default_margins.type1_rad, 0.04);
  EXPECT_EQ(s.default_margins.type2_rad, 0.10);
  EXPECT_EQ(s.max_batch_points, 500);
  EXPECT_EQ(s.max_grid_cells, 1000);
}

TEST(ConfigTest, UnknownKeysAndBadValuesNameKeyAndReason) {
  const std::string dir = TempDir("d2cfg-bad");
  struct Case {
    const char* yaml;
    std::vector<const char*> words;
  } cases[] = {
      {"listen_adress: x:1\n", {"test.yaml", "listen_adress"}},
      {"geometry:\n  l9_mm: 3\n", {"l9_mm"}},
      {"geometry:\n  l2_mm: -3\n", {"geometry.l2_mm", "> 0"}},
      {"geometry:\n  l2_mm: abc\n", {"test.yaml", "l2_mm"}},
      {"backend: can\n", {"backend", "can", "known: modbus, sim"}},
      // A mapping that is no key of the schema and no backend's section.
      {"modbsu:\n  transport: tcp\n",
       {"test.yaml: modbsu", "neither a configuration key",
        "backends: modbus, sim"}},
      // A key unknown to the backend's own schema, named by it.
      {"sim:\n  dampnig_ratio: 1\n", {"test.yaml: sim", "dampnig_ratio"}},
      {"backend: modbus\nmodbus:\n  transport: udp\n",
       {"modbus.transport", "udp"}},
      {"modbus:\n  theta4:\n    referencing: magic\n",
       {"modbus.theta4.referencing", "magic"}},
      {"modbus:\n  registers:\n    word_order: middle\n",
       {"modbus.registers.word_order", "middle"}},
      {"modbus:\n  theta1:\n    unit_id: 0\n", {"modbus", "theta1.unit_id"}},
      {"modbus:\n  registers:\n    statusword: 24676\n",
       {"modbus", "statusword", "overlaps"}},
      {"modbus:\n  emergency_stop_input:\n    drive: theta5\n",
       {"modbus", "emergency_stop_input.drive", "theta5"}},
      {"modbus:\n  emergency_stop_input:\n    bit: 40\n",
       {"modbus", "emergency_stop_input.bit = 40", "[0, 31]"}},
      {"modbus:\n  emergency_stop_input: {}\n  registers:\n"
       "    digital_inputs: -1\n",
       {"modbus", "registers.digital_inputs"}},
      {"modbus:\n  digital_outputs:\n    count: 33\n",
       {"modbus", "digital_outputs.count = 33", "[0, 32]"}},
      {"modbus:\n  digital_outputs:\n    drive: left\n",
       {"modbus", "digital_outputs.drive", "left"}},
      {"sim:\n  quick_stop_deceleration_rad_per_s2: 0\n",
       {"quick_stop_deceleration_rad_per_s2"}},
      {"log_level: loud\n", {"log_level", "loud"}},
      {"listen_address: nowhere\n", {"listen_address", "host:port"}},
      {"limits:\n  max_batch_points: -1\n", {"limits.max_batch_points"}},
      {"default_margins:\n  type2_rad: 3\n", {"default_margins.type2_rad"}},
      {"geometry:\n  assembly_mode: SIDEWAYS\n", {"assembly_mode"}},
      {"geometry: [1, 2\n", {"test.yaml:", "not valid YAML"}},
      {"- a\n- b\n", {"mapping"}},
  };
  for (const Case& c : cases) {
    absl::StatusOr<ServerSettings> s = Resolve(c.yaml, dir);
    ASSERT_FALSE(s.ok()) << c.yaml;
    EXPECT_EQ(s.status().code(), absl::StatusCode::kInvalidArgument) << c.yaml;
    for (const char* w : c.words) {
      EXPECT_THAT(std::string(s.status().message()), HasSubstr(w)) << c.yaml;
    }
  }
}

TEST(ConfigTest, StringFieldsKeepTheirTextEvenWhenItLooksLikeANumber) {
  // YAML has no schema: "0755" and "1e3" are numbers to it, and a hash of
  // all digits would lose its leading zeros. String fields keep the text.
  absl::StatusOr<config::v1::ServerConfig> c = ParseConfigYaml(
      "state_dir: 0755\nlog_level: 1e3\nmotion:\n  cycle_hz: 1e3\n",
      "test.yaml");
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->state_dir(), "0755");
  EXPECT_EQ(c->log_level(), "1e3");
  EXPECT_EQ(c->motion().cycle_hz(), 1000.0);  // numbers stay numbers
  config::v1::TokensFile tokens;
  ASSERT_TRUE(config_yaml::ParseYamlInto(
                  "tokens:\n  - sha256: 0000000000000000000000000000"
                  "000000000000000000000000000000000000\n",
                  "t.yaml", &tokens)
                  .ok());
  EXPECT_EQ(tokens.tokens(0).sha256(), std::string(64, '0'));
}

TEST(ConfigTest, MotionAndSimKeysAreRead) {
  const std::string yaml = R"(
motion:
  cycle_hz: 500
  following_error_rad: 0.01
  realtime_priority: 0
  lease_ttl: 1.5s
  limits:
    tool_speed_mm_per_s: 120
  records_kept: 4
sim:
  natural_frequency_hz: 12
  latency: 0.002s
)";
  const ServerSettings s = Resolve(yaml, TempDir("d2cfg-motion")).value();
  EXPECT_EQ(s.motion.controller.cycle_hz, 500.0);
  EXPECT_EQ(s.motion.controller.following_error_rad, 0.01);
  EXPECT_EQ(s.motion.controller.realtime_priority, 0);
  EXPECT_EQ(s.motion.lease_ttl_ns, 1'500'000'000);
  EXPECT_EQ(s.motion.limits.tool_speed_mm_per_s, 120.0);
  // Unset limits keep the built-in defaults.
  EXPECT_EQ(s.motion.limits.joint_velocity_rad_per_s,
            core::MotionLimits().joint_velocity_rad_per_s);
  EXPECT_EQ(s.motion.records_kept, 4);
  EXPECT_EQ(SimOf(s).natural_frequency_hz, 12.0);
  EXPECT_EQ(SimOf(s).latency_ns, 2'000'000);
  // Unset: decided by the backend (on when it injects faults).
  EXPECT_FALSE(s.motion.debug_service.has_value());
}

TEST(ConfigTest, ModbusSafetyKeysAreRead) {
  const std::string yaml = R"(
backend: modbus
modbus:
  registers:
    digital_inputs: 8192
    digital_outputs: 8196
  emergency_stop_input:
    drive: theta4
    bit: 3
    active_low: false
  digital_outputs:
    drive: theta4
    count: 6
sim:
  quick_stop_deceleration_rad_per_s2: 40
)";
  const ServerSettings s = Resolve(yaml, TempDir("d2cfg-modbus")).value();
  EXPECT_EQ(ModbusOf(s).registers.digital_inputs, 8192);
  EXPECT_EQ(ModbusOf(s).registers.digital_outputs, 8196);
  EXPECT_EQ(ModbusOf(s).digital_outputs.drive, 1);
  EXPECT_EQ(ModbusOf(s).digital_outputs.count, 6);
  ASSERT_TRUE(ModbusOf(s).emergency_stop_input.has_value());
  EXPECT_EQ(ModbusOf(s).emergency_stop_input->drive, 1);
  EXPECT_EQ(ModbusOf(s).emergency_stop_input->bit, 3);
  EXPECT_FALSE(ModbusOf(s).emergency_stop_input->active_low);
  EXPECT_EQ(SimOf(s).quick_stop_deceleration_rad_per_s2, 40.0);
  // Absent: no input; `{}`: the defaults (theta1, bit 16, active low).
  EXPECT_FALSE(
      ModbusOf(Resolve("backend: modbus\n", TempDir("d2cfg-modbus0")).value())
          .emergency_stop_input.has_value());
  const ServerSettings d =
      Resolve("modbus:\n  emergency_stop_input: {}\n", TempDir("d2cfg-modbus1"))
          .value();
  ASSERT_TRUE(ModbusOf(d).emergency_stop_input.has_value());
  EXPECT_EQ(ModbusOf(d).emergency_stop_input->drive, 0);
  EXPECT_EQ(ModbusOf(d).emergency_stop_input->bit, 16);
  EXPECT_TRUE(ModbusOf(d).emergency_stop_input->active_low);
}

TEST(ConfigTest, BadMotionValuesNameTheKey) {
  const std::string dir = TempDir("d2cfg-motion-bad");
  for (const auto& [yaml, key] :
       std::vector<std::pair<std::string, std::string>>{
           {"motion:\n  cycle_hz: 5\n", "motion.cycle_hz"},
           {"motion:\n  limits:\n    tool_speed_mm_per_s: -1\n",
            "motion.limits.tool_speed_mm_per_s"},
           {"motion:\n  records_kept: 0\n", "motion.records_kept"},
           {"sim:\n  damping_ratio: -2\n", "sim.damping_ratio"}}) {
    absl::StatusOr<ServerSettings> s = Resolve(yaml, dir);
    ASSERT_EQ(s.status().code(), absl::StatusCode::kInvalidArgument) << yaml;
    EXPECT_THAT(std::string(s.status().message()), HasSubstr(key)) << yaml;
  }
}

TEST(ConfigTest, FlagsOverrideTheFile) {
  absl::StatusOr<config::v1::ServerConfig> c =
      ParseConfigYaml("listen_address: 127.0.0.1:1\nlog_level: error\n", "f");
  ConfigOverrides o;
  o.listen_address = "127.0.0.1:0";
  o.log_level = "debug";
  o.state_dir = TempDir("d2cfg-flags");
  const ServerSettings s = ResolveSettings(*c, o, "f").value();
  EXPECT_EQ(s.listen_address, "127.0.0.1:0");
  EXPECT_EQ(s.log_level, LogLevel::kDebug);
}

TEST(ConfigTest, StateGeometryOverridesTheNominalOne) {
  const std::string dir = TempDir("d2cfg-state");
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/geometry.json")
      << R"({"l2_mm": 151.9, "l3_mm": 151.6})";
  const ServerSettings s = Resolve("", dir).value();
  EXPECT_EQ(s.nominal_geometry.l2_mm(), 151.744);
  EXPECT_EQ(s.geometry.l2_mm(), 151.9);
  EXPECT_EQ(s.geometry.l3_mm(), 151.6);
  EXPECT_EQ(s.geometry.l1_mm(), 57.927);
  EXPECT_THAT(s.geometry_source, HasSubstr("geometry.json"));
  // A broken state file stops the start rather than being ignored.
  std::ofstream(dir + "/geometry.json") << R"({"l2_mm": -1})";
  absl::StatusOr<ServerSettings> bad = Resolve("", dir);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(bad.status().message()),
              AllOf(HasSubstr("geometry.json"), HasSubstr("l2_mm")));
}

TEST(ConfigTest, AnUnwritableStateDirIsRefused) {
  absl::StatusOr<config::v1::ServerConfig> c = ParseConfigYaml("", "f");
  ConfigOverrides o;
  o.state_dir = "/proc/d2delta-cannot-exist";
  absl::StatusOr<ServerSettings> s = ResolveSettings(*c, o, "f");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(s.status().message()), HasSubstr("state_dir"));
}

}  // namespace
}  // namespace d2delta::runtime

namespace d2delta::runtime {
namespace {

TEST(ConfigTest, PlaintextOffLoopbackNeedsTheExplicitAllowance) {
  const absl::StatusOr<ServerSettings> refused =
      Resolve("listen_address: 0.0.0.0:50051\n", TempDir("d2cfg-plain"));
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(refused.status().message()),
              ::testing::HasSubstr("\"0.0.0.0:50051\" is not a loopback "
                                   "address"));
  EXPECT_THAT(std::string(refused.status().message()),
              ::testing::HasSubstr("allow_plaintext_non_loopback: true"));
  EXPECT_TRUE(Resolve("listen_address: 0.0.0.0:50051\n"
                      "allow_plaintext_non_loopback: true\n",
                      TempDir("d2cfg-plain-ok"))
                  .ok());
  for (const char* loopback : {"127.0.0.1:1", "127.8.9.10:0", "localhost:50051",
                               "[::1]:50051", "unix:/run/d2delta.sock"}) {
    EXPECT_TRUE(IsLoopbackAddress(loopback)) << loopback;
  }
  for (const char* open : {"0.0.0.0:1", "[::]:50051", "192.168.1.5:50051",
                           "cell-pc:50051", "128.0.0.1:1",
                           // Names that only look like loopback addresses.
                           "127.0.0.1.example.com:50051", "127.cell:1"}) {
    EXPECT_FALSE(IsLoopbackAddress(open)) << open;
  }
}

}  // namespace
}  // namespace d2delta::runtime
