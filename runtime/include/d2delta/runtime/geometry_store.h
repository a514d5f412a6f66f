#ifndef D2DELTA_RUNTIME_GEOMETRY_STORE_H_
#define D2DELTA_RUNTIME_GEOMETRY_STORE_H_

/// @file
/// The geometry in use, which a calibration may replace while calls run.

#include <memory>
#include <mutex>
#include <string>
#include <utility>

#include "d2delta/core/geometry.h"

namespace d2delta::runtime {

/// The geometry in use. Readers take a snapshot (a shared_ptr copy) once per
/// call, so a replacement never changes the geometry under a running call.
class GeometryStore {
 public:
  GeometryStore(core::RobotGeometry geometry, std::string source)
      : current_(
            std::make_shared<const core::RobotGeometry>(std::move(geometry))),
        source_(std::move(source)) {}

  std::shared_ptr<const core::RobotGeometry> Get() const {
    std::lock_guard<std::mutex> lock(mu_);
    return current_;
  }
  std::string source() const {
    std::lock_guard<std::mutex> lock(mu_);
    return source_;
  }
  void Set(core::RobotGeometry geometry, std::string source) {
    auto next =
        std::make_shared<const core::RobotGeometry>(std::move(geometry));
    std::lock_guard<std::mutex> lock(mu_);
    current_ = std::move(next);
    source_ = std::move(source);
  }

 private:
  mutable std::mutex mu_;
  std::shared_ptr<const core::RobotGeometry> current_;
  std::string source_;
};

}  // namespace d2delta::runtime

#endif  // D2DELTA_RUNTIME_GEOMETRY_STORE_H_
