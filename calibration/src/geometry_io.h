#ifndef D2DELTA_CALIBRATION_SRC_GEOMETRY_IO_H_
#define D2DELTA_CALIBRATION_SRC_GEOMETRY_IO_H_

// Internal: a core::GeometrySpec and a DeviceFrame read from the
// configuration file (YAML), with the field names of GeometrySpec.

#include <yaml-cpp/yaml.h>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "d2delta/calibration/parameters.h"
#include "d2delta/core/geometry.h"

namespace d2delta::calibration::internal {

/// {l1_mm: ..., ..., limits: {...}, assembly_mode: down,
///  working_mode: {left: out, right: out}}: overwrites the fields present
/// in `node` (others keep their values).
/// @return INVALID_ARGUMENT for an unknown key or a bad value, with its line.
absl::Status ReadGeometry(const YAML::Node& node, absl::string_view source,
                          core::GeometrySpec* spec);
absl::Status ReadFrame(const YAML::Node& node, absl::string_view source,
                       DeviceFrame* frame);

}  // namespace d2delta::calibration::internal

#endif  // D2DELTA_CALIBRATION_SRC_GEOMETRY_IO_H_
