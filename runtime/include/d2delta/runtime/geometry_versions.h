#ifndef D2DELTA_RUNTIME_GEOMETRY_VERSIONS_H_
#define D2DELTA_RUNTIME_GEOMETRY_VERSIONS_H_

/// @file
/// Applied calibrations: versioned geometries in the state directory.
///
///   STATE_DIR/geometry.json                 the geometry in use (read at
///   start) STATE_DIR/calibrations/v0001.json ...   every applied version, kept
///
/// Applying validates the geometry (RobotGeometry::Create), runs a
/// kinematics self-test on it, writes the version file and then
/// geometry.json, each by write-to-temporary-then-rename (a half-written
/// file is impossible), and only then switches the GeometryStore, so every
/// later call uses it while running calls keep their snapshot. Rolling back
/// re-applies an earlier version (or, version 0, the nominal geometry of
/// the config file, which is never rewritten) as a new version.

#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "d2delta/core/geometry.h"
#include "d2delta/runtime/geometry_store.h"

namespace d2delta::runtime {

struct GeometryVersion {
  int version = 0;  ///< 0: the nominal geometry of the configuration.
  std::string
      source;  ///< Who applied it and from what ("job 3", "rollback to 1").
  int64_t applied_unix_s = 0;
  core::GeometrySpec spec;
};

/// Checks a geometry before it goes live: FK -> IK round trips on a grid of
/// joint angles inside the limits (every assembling pose must come back
/// within 1e-9 rad) and at least a quarter of the grid assembling in the
/// configured modes. @return FAILED_PRECONDITION saying what failed.
absl::Status KinematicsSelfTest(const core::RobotGeometry& geometry);

class GeometryVersions {
 public:
  /// Reads the versions already in `state_dir`. @pre store outlives this.
  GeometryVersions(std::string state_dir, core::GeometrySpec nominal,
                   GeometryStore* store);

  /// @return INVALID_ARGUMENT for an invalid geometry (field named),
  ///   FAILED_PRECONDITION when the self-test fails, INTERNAL when the
  ///   state directory cannot be written (nothing changed then).
  absl::StatusOr<GeometryVersion> Apply(const core::GeometrySpec& spec,
                                        const std::string& source);
  /// Re-applies version `version` (0: nominal) as a new version.
  /// @return NOT_FOUND for an unknown version, or as Apply.
  absl::StatusOr<GeometryVersion> Rollback(int version);
  /// Version 0 (nominal) first, then every applied version in order.
  std::vector<GeometryVersion> List() const;
  /// The version in use.
  int current() const;

 private:
  const std::string dir_;
  const core::GeometrySpec nominal_;
  GeometryStore* store_;
  mutable std::mutex mu_;
  std::vector<GeometryVersion> versions_;  // applied, in order
  int current_ = 0;
};

}  // namespace d2delta::runtime

#endif  // D2DELTA_RUNTIME_GEOMETRY_VERSIONS_H_
