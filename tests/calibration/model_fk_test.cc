// The calibration model's templated FK (calibration/src/model_fk.h) against
// core's ForwardKinematics, and its automatic derivatives against central
// differences of core's FK.

#include "model_fk.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "calib_test_util.h"
#include "d2delta/calibration/calibrate.h"
#include "d2delta/calibration/parameters.h"
#include "d2delta/core/kinematics.h"

namespace d2delta::calibration {
namespace {

using testing::Random;

// FK of the model at `v`; false when it does not assemble.
bool ModelFk(const ParameterVector& v, core::JointAngles q, int sign,
             core::ToolPoint* o) {
  return internal::ModelForwardKinematics(v.data(), q.theta1_rad, q.theta4_rad,
                                          sign, &o->x_mm, &o->y_mm);
}

TEST(ModelFkTest, PaperReferenceValues) {
  const ParameterVector v = ToVector(core::GeometrySpec{}, DeviceFrame{});
  const struct {
    core::JointAngles q;
    core::ToolPoint o;
  } cases[] = {{{0.0, 0.0}, {0.0, -132.764792950}},
               {{M_PI / 4, M_PI / 4}, {-79.069240590, -109.098143290}},
               {{0.2, -0.1}, {-4.801082059, -124.382498598}}};
  for (const auto& c : cases) {
    core::ToolPoint o;
    ASSERT_TRUE(ModelFk(v, c.q, -1, &o));
    EXPECT_NEAR(o.x_mm, c.o.x_mm, 1e-9);
    EXPECT_NEAR(o.y_mm, c.o.y_mm, 1e-9);
  }
}

// Random geometries (lengths and offsets perturbed, both assembly modes) and
// random angles over the whole circle: wherever core's FK assembles away
// from tangency, the model agrees to 1e-9 mm; where core finds no assembly,
// neither does the model.
TEST(ModelFkTest, AgreesWithCoreForwardKinematics) {
  Random rng(20240501);
  D2_CALIB_TRACE_SEED(rng);
  int compared = 0, both_fail = 0;
  double worst = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    core::GeometrySpec spec = testing::PerturbedRobot(&rng, 10.0, 0.2);
    spec.l6_mm += rng.Uniform(-5.0, 5.0);
    const core::RobotGeometry g = core::RobotGeometry::Create(spec).value();
    const ParameterVector v = ToVector(spec, DeviceFrame{});
    for (int k = 0; k < 100; ++k) {
      const core::JointAngles q{rng.Uniform(-M_PI, M_PI),
                                rng.Uniform(-M_PI, M_PI)};
      for (const core::AssemblyMode mode :
           {core::AssemblyMode::kDown, core::AssemblyMode::kUp}) {
        const absl::StatusOr<core::Configuration> ref =
            core::ForwardKinematics(g, q, mode);
        core::ToolPoint o;
        const bool ok = ModelFk(v, q, core::Sign(mode), &o);
        if (!ref.ok()) {
          EXPECT_FALSE(ok);
          ++both_fail;
          continue;
        }
        if (!ok) {
          // Only within rounding of tangency may the model refuse (it needs
          // a derivative there); core accepts 1e-12 relative of slack.
          const core::Point2Mm fp =
              ref->elbow_left + core::Point2Mm{0.5 * spec.l6_mm, 0.0};
          const core::Point2Mm cp =
              ref->elbow_right - core::Point2Mm{0.5 * spec.l6_mm, 0.0};
          const double d = core::Norm(cp - fp);
          EXPECT_NEAR(d, spec.l2_mm + spec.l3_mm, 1e-9);
          continue;
        }
        const double err = core::Norm(o - ref->tool);
        worst = std::max(worst, err);
        EXPECT_LE(err, 1e-9)
            << "q = (" << q.theta1_rad << ", " << q.theta4_rad << ")";
        ++compared;
      }
    }
  }
  EXPECT_GT(compared, 10000);
  EXPECT_GT(both_fail, 100);
  std::printf("%d poses compared, worst |model - core| = %.3g mm\n", compared,
              worst);
}

// The Jacobian Ceres computes from the template (Jets) against central
// differences of core's FK with respect to each length and offset, and of
// the device transform with respect to the frame.
TEST(ModelFkTest, AutomaticDerivativesMatchCentralDifferences) {
  using Jet = ceres::Jet<double, kParameterCount>;
  Random rng(7);
  D2_CALIB_TRACE_SEED(rng);
  for (int trial = 0; trial < 50; ++trial) {
    const core::GeometrySpec spec = testing::PerturbedRobot(&rng);
    const DeviceFrame frame{rng.Uniform(-5, 5), rng.Uniform(-5, 5),
                            rng.Uniform(-0.1, 0.1)};
    const ParameterVector v = ToVector(spec, frame);
    const core::JointAngles q = testing::RandomPoses(spec, 1, &rng)[0];
    const core::Point2Mm m{rng.Uniform(-100, 100), rng.Uniform(-200, -80)};
    Jet p[kParameterCount];
    for (int i = 0; i < kParameterCount; ++i) p[i] = Jet(v[i], i);
    Jet x, y, mx, my;
    ASSERT_TRUE(internal::ModelForwardKinematics(p, q.theta1_rad, q.theta4_rad,
                                                 -1, &x, &y));
    internal::DeviceToRobot(p, m.x_mm, m.y_mm, &mx, &my);
    for (const Parameter param : kAllParameters) {
      const int i = Index(param);
      const double h = 1e-6;
      ParameterVector plus = v, minus = v;
      plus[i] += h;
      minus[i] -= h;
      core::GeometrySpec gp = spec, gm = spec;
      DeviceFrame fp, fm;
      FromVector(plus, &gp, &fp);
      FromVector(minus, &gm, &fm);
      const core::ToolPoint op =
          core::ForwardKinematics(core::RobotGeometry::Create(gp).value(), q)
              .value()
              .tool;
      const core::ToolPoint om =
          core::ForwardKinematics(core::RobotGeometry::Create(gm).value(), q)
              .value()
              .tool;
      EXPECT_NEAR(x.v[i], (op.x_mm - om.x_mm) / (2 * h), 1e-5)
          << ParameterName(param);
      EXPECT_NEAR(y.v[i], (op.y_mm - om.y_mm) / (2 * h), 1e-5)
          << ParameterName(param);
      // The device transform R m + t.
      const auto transform = [&](const DeviceFrame& f) {
        const double c = std::cos(f.rotation_rad), s = std::sin(f.rotation_rad);
        return core::Point2Mm{c * m.x_mm - s * m.y_mm + f.x_mm,
                              s * m.x_mm + c * m.y_mm + f.y_mm};
      };
      const core::Point2Mm tp = transform(fp), tm = transform(fm);
      EXPECT_NEAR(mx.v[i], (tp.x_mm - tm.x_mm) / (2 * h), 1e-5);
      EXPECT_NEAR(my.v[i], (tp.y_mm - tm.y_mm) / (2 * h), 1e-5);
    }
  }
}

// PredictMeasurement is the inverse of the device transform.
TEST(ModelFkTest, PredictMeasurementInvertsTheDeviceTransform) {
  const core::GeometrySpec spec;
  const DeviceFrame frame{3.0, -2.0, 0.05};
  const ParameterVector v = ToVector(spec, frame);
  const core::JointAngles q{0.2, -0.1};
  const core::Point2Mm m = PredictMeasurement(spec, frame, q).value();
  double x = 0.0, y = 0.0;
  internal::DeviceToRobot(v.data(), m.x_mm, m.y_mm, &x, &y);
  EXPECT_NEAR(x, -4.801082059, 1e-9);
  EXPECT_NEAR(y, -124.382498598, 1e-9);
}

}  // namespace
}  // namespace d2delta::calibration
