#include "d2delta/modbus/register_map.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace d2delta::modbus {
namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;
constexpr int kMaxAddress = 0xFFFF;

// One object of the map: its field name, first register, width in
// registers, and whether -1 ("the drive does not have it") is allowed.
struct MapEntry {
  const char* name;
  int address;
  int width;
  bool optional;
};

std::string Hex(int address) { return absl::StrFormat("0x%04X", address); }

// "0x6064" or "0x6064..0x6065".
std::string Range(const MapEntry& e) {
  if (e.width == 1) return Hex(e.address);
  return absl::StrCat(Hex(e.address), "..", Hex(e.address + e.width - 1));
}

std::vector<MapEntry> Entries(const RegisterMap& m) {
  return {
      {"controlword", m.controlword, 1, false},
      {"statusword", m.statusword, 1, false},
      {"modes_of_operation", m.modes_of_operation, 1, false},
      {"modes_display", m.modes_display, 1, false},
      {"target_position", m.target_position, 2, false},
      {"velocity_offset", m.velocity_offset, 2, true},
      {"position_actual", m.position_actual, 2, false},
      {"velocity_actual", m.velocity_actual, 2, false},
      {"error_code", m.error_code, 1, false},
      {"homing_method", m.homing_method, 1, true},
      {"digital_inputs", m.digital_inputs, 2, true},
      {"digital_outputs", m.digital_outputs, 2, true},
      {"watchdog_ms", m.watchdog_ms, 1, false},
  };
}

absl::Status Invalid(const std::string& message) {
  return absl::InvalidArgumentError(absl::StrCat("register_map: ", message));
}

// Rounds to the nearest integer, saturating instead of overflowing (and 0
// for NaN) so that no input is undefined behaviour.
int64_t RoundSaturated(double x) {
  constexpr double kLimit = 9.2e18;  // Below 2^63, exactly representable.
  if (std::isnan(x)) return 0;
  if (x >= kLimit) return static_cast<int64_t>(kLimit);
  if (x <= -kLimit) return -static_cast<int64_t>(kLimit);
  return std::llround(x);
}

}  // namespace

const char* ToString(WordOrder order) {
  switch (order) {
    case WordOrder::kHighWordFirst:
      return "high_word_first";
    case WordOrder::kLowWordFirst:
      return "low_word_first";
  }
  return "unknown";
}

absl::Status RegisterMap::Validate() const {
  const std::vector<MapEntry> entries = Entries(*this);
  for (const MapEntry& e : entries) {
    if (e.optional && e.address == -1) continue;
    const int last = kMaxAddress - (e.width - 1);
    if (e.address < 0 || e.address > last) {
      const std::string shown =
          e.address < 0 ? std::to_string(e.address) : Hex(e.address);
      std::string rule = absl::StrCat("must be in [0x0000, ", Hex(last), "]");
      if (e.width == 2) absl::StrAppend(&rule, " (32-bit: two registers)");
      if (e.optional) absl::StrAppend(&rule, " or -1 (absent)");
      return Invalid(absl::StrCat(e.name, " = ", shown, " ", rule));
    }
  }
  for (size_t j = 0; j < entries.size(); ++j) {
    const MapEntry& b = entries[j];
    if (b.address == -1) continue;
    for (size_t i = 0; i < j; ++i) {
      const MapEntry& a = entries[i];
      if (a.address == -1) continue;
      const bool disjoint =
          b.address + b.width <= a.address || a.address + a.width <= b.address;
      if (!disjoint) {
        return Invalid(absl::StrCat(b.name, " (", Range(b), ") overlaps ",
                                    a.name, " (", Range(a), ")"));
      }
    }
  }
  return absl::OkStatus();
}

void SplitWords(uint32_t value, WordOrder order, uint16_t words[2]) {
  const auto high = static_cast<uint16_t>(value >> 16);
  const auto low = static_cast<uint16_t>(value & 0xFFFFu);
  if (order == WordOrder::kHighWordFirst) {
    words[0] = high;
    words[1] = low;
  } else {
    words[0] = low;
    words[1] = high;
  }
}

uint32_t JoinWords(const uint16_t words[2], WordOrder order) {
  const uint32_t high =
      order == WordOrder::kHighWordFirst ? words[0] : words[1];
  const uint32_t low = order == WordOrder::kHighWordFirst ? words[1] : words[0];
  return (high << 16) | low;
}

absl::Status AxisScaling::Validate() const {
  if (counts_per_revolution <= 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "counts_per_revolution = ", counts_per_revolution, " must be > 0"));
  }
  if (!std::isfinite(gear_ratio) || gear_ratio <= 0.0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "gear_ratio = %.6g must be finite and > 0", gear_ratio));
  }
  if (direction != 1 && direction != -1) {
    return absl::InvalidArgumentError(
        absl::StrCat("direction = ", direction, " must be +1 or -1"));
  }
  return absl::OkStatus();
}

double AxisScaling::CountsToRad(int64_t counts) const {
  // The difference is exact in int64; only the scaling is floating point.
  const double delta = static_cast<double>(counts - zero_offset_counts);
  return direction * delta * kTwoPi /
         (static_cast<double>(counts_per_revolution) * gear_ratio);
}

int64_t AxisScaling::RadToCounts(double rad) const {
  const double delta = direction * rad *
                       static_cast<double>(counts_per_revolution) * gear_ratio /
                       kTwoPi;
  return RoundSaturated(delta) + zero_offset_counts;
}

double AxisScaling::CountsPerSecondToRadPerSecond(double counts_per_s) const {
  return direction * counts_per_s * kTwoPi /
         (static_cast<double>(counts_per_revolution) * gear_ratio);
}

double AxisScaling::RadPerSecondToCountsPerSecond(double rad_per_s) const {
  return direction * rad_per_s * static_cast<double>(counts_per_revolution) *
         gear_ratio / kTwoPi;
}

int64_t CountUnwrapper::Update(uint32_t raw) {
  if (!has_last_) {
    value_ = static_cast<int32_t>(raw);
    has_last_ = true;
  } else {
    // The modular difference, taken as the signed step of least magnitude.
    value_ += static_cast<int32_t>(raw - last_raw_);
  }
  last_raw_ = raw;
  return value_;
}

}  // namespace d2delta::modbus
