#ifndef D2DELTA_TESTS_CALIBRATION_CALIB_TEST_UTIL_H_
#define D2DELTA_TESTS_CALIBRATION_CALIB_TEST_UTIL_H_

// Shared helpers for the calibration tests: a seeded generator with Gaussian
// draws, "true" robots near the nominal one, valid random poses and
// synthetic samples computed with core's ForwardKinematics (independent of
// the calibration library's own model).

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "d2delta/calibration/parameters.h"
#include "d2delta/calibration/samples.h"
#include "d2delta/core/geometry.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/core/singularity.h"

namespace d2delta::calibration::testing {

/// A seeded generator; D2_CALIB_TRACE_SEED prints the seed with failures.
class Random {
 public:
  explicit Random(uint64_t seed) : seed_(seed), engine_(seed) {}
  double Uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(engine_);
  }
  double Normal(double sigma) {
    return std::normal_distribution<double>(0.0, sigma)(engine_);
  }
  uint64_t seed() const { return seed_; }
  std::mt19937_64& engine() { return engine_; }

 private:
  uint64_t seed_;
  std::mt19937_64 engine_;
};

#define D2_CALIB_TRACE_SEED(rng) \
  SCOPED_TRACE(::testing::Message() << "seed " << (rng).seed())

/// A "true" robot: the nominal one with every length off by up to
/// `length_mm` and both offsets by up to `offset_rad` (uniform, signed).
inline core::GeometrySpec PerturbedRobot(Random* rng, double length_mm = 3.0,
                                         double offset_rad = 0.005) {
  core::GeometrySpec g;
  g.l1_mm += rng->Uniform(-length_mm, length_mm);
  g.l2_mm += rng->Uniform(-length_mm, length_mm);
  g.l3_mm += rng->Uniform(-length_mm, length_mm);
  g.l4_mm += rng->Uniform(-length_mm, length_mm);
  g.l5_mm += rng->Uniform(-length_mm, length_mm);
  g.theta1_offset_rad = rng->Uniform(-offset_rad, offset_rad);
  g.theta4_offset_rad = rng->Uniform(-offset_rad, offset_rad);
  return g;
}

/// `count` joint poses uniform in the limits of `truth` that assemble in
/// its modes and keep the default singularity margins.
inline std::vector<core::JointAngles> RandomPoses(
    const core::GeometrySpec& truth, int count, Random* rng) {
  const core::RobotGeometry g = core::RobotGeometry::Create(truth).value();
  std::vector<core::JointAngles> out;
  while (static_cast<int>(out.size()) < count) {
    const core::JointAngles q{
        rng->Uniform(truth.limits.theta1_min_rad, truth.limits.theta1_max_rad),
        rng->Uniform(truth.limits.theta4_min_rad, truth.limits.theta4_max_rad)};
    absl::StatusOr<core::Configuration> pose = core::ForwardKinematics(g, q);
    if (!pose.ok() || pose->working_mode != g.working_mode()) continue;
    if (core::MeasureSingularity(g, *pose, {}).classification !=
        core::SingularityClass::kRegular) {
      continue;
    }
    out.push_back(q);
  }
  return out;
}

/// What a device with frame `frame` measures at `q` on robot `truth` (core
/// FK, then into device coordinates), plus Gaussian noise of `sigma_mm` per
/// coordinate.
inline Sample Measure(const core::RobotGeometry& truth,
                      const DeviceFrame& frame, core::JointAngles q,
                      double sigma_mm, Random* rng) {
  const core::ToolPoint o = core::ForwardKinematics(truth, q).value().tool;
  const double dx = o.x_mm - frame.x_mm;
  const double dy = o.y_mm - frame.y_mm;
  const double c = std::cos(frame.rotation_rad);
  const double s = std::sin(frame.rotation_rad);
  Sample out;
  out.joints = q;
  out.measured = {c * dx + s * dy, -s * dx + c * dy};
  if (sigma_mm > 0.0) {
    out.measured.x_mm += rng->Normal(sigma_mm);
    out.measured.y_mm += rng->Normal(sigma_mm);
  }
  return out;
}

/// Samples of `truth` at the poses `poses`.
inline std::vector<Sample> MeasureAll(
    const core::GeometrySpec& truth, const DeviceFrame& frame,
    const std::vector<core::JointAngles>& poses, double sigma_mm, Random* rng) {
  const core::RobotGeometry g = core::RobotGeometry::Create(truth).value();
  std::vector<Sample> out;
  for (const core::JointAngles& q : poses) {
    out.push_back(Measure(g, frame, q, sigma_mm, rng));
  }
  return out;
}

/// Samples of `truth` at `count` random poses.
inline std::vector<Sample> SyntheticSamples(const core::GeometrySpec& truth,
                                            const DeviceFrame& frame, int count,
                                            double sigma_mm, Random* rng) {
  const std::vector<core::JointAngles> poses = RandomPoses(truth, count, rng);
  return MeasureAll(truth, frame, poses, sigma_mm, rng);
}

}  // namespace d2delta::calibration::testing

#endif  // D2DELTA_TESTS_CALIBRATION_CALIB_TEST_UTIL_H_
