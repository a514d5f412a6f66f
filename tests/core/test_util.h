#ifndef D2DELTA_TESTS_CORE_TEST_UTIL_H_
#define D2DELTA_TESTS_CORE_TEST_UTIL_H_

// Shared helpers for the core tests: the reference geometry and seeded
// random draws whose seed is printed on failure.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>

#include "d2delta/core/geometry.h"

namespace d2delta::core::testing {

/// The geometry paper-notes' reference values were computed with (exactly
/// the defaults; spelled out so a change of defaults cannot go unnoticed).
inline RobotGeometry PaperGeometry() {
  GeometrySpec spec;
  spec.l1_mm = spec.l4_mm = 57.927;
  spec.l2_mm = spec.l3_mm = 151.744;
  spec.l5_mm = 71.112;
  spec.l6_mm = 40.0;
  spec.limits = {-M_PI / 2, M_PI / 4, -M_PI / 4, M_PI / 2};
  return RobotGeometry::Create(spec).value();
}

/// A seeded generator; SCOPED_TRACE prints the seed with any failure.
class SeededRandom {
 public:
  explicit SeededRandom(uint64_t seed) : seed_(seed), engine_(seed) {}
  double Uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(engine_);
  }
  uint64_t seed() const { return seed_; }

 private:
  uint64_t seed_;
  std::mt19937_64 engine_;
};

#define D2_TRACE_SEED(rng) \
  SCOPED_TRACE(::testing::Message() << "seed " << (rng).seed())

}  // namespace d2delta::core::testing

#endif  // D2DELTA_TESTS_CORE_TEST_UTIL_H_
