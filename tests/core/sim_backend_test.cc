#include "d2delta/core/sim_backend.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "d2delta/core/backend_registry.h"

namespace d2delta::core {
namespace {

using ::testing::HasSubstr;

SimOptions Quiet() {
  SimOptions o;
  o.counts_per_revolution = 0;  // exact readings unless a test asks
  return o;
}

class SimTest : public ::testing::Test {
 protected:
  void Make(const SimOptions& o) {
    ASSERT_TRUE(o.Validate().ok()) << o.Validate();
    sim_ = std::make_unique<SimBackend>(o, &clock_);
    ASSERT_TRUE(sim_->Open().ok());
    ASSERT_TRUE(sim_->Enable().ok());
  }
  // The loop-facing calls return bare codes; as Status for readable tests.
  absl::StatusOr<JointState> Read() {
    JointState s;
    const absl::StatusCode c = sim_->ReadState(&s);
    if (c != absl::StatusCode::kOk) return absl::Status(c, "read failed");
    return s;
  }
  absl::Status Write(const JointSetpoint& sp) {
    const absl::StatusCode c = sim_->WriteSetpoint(sp);
    return c == absl::StatusCode::kOk ? absl::OkStatus()
                                      : absl::Status(c, "write failed");
  }
  JointSetpoint To(double t1, double t4) {
    return JointSetpoint{{t1, t4}, {0.0, 0.0}};
  }
  SteppedClock clock_;
  std::unique_ptr<SimBackend> sim_;
};

// Small step, no limit binding: the position loop is the textbook
// second-order system x'' = wn^2 (1 - x) - 2 zeta wn x'.
TEST_F(SimTest, StepResponseMatchesTheAnalyticSecondOrderSystem) {
  SimOptions o = Quiet();
  Make(o);
  const double step = 0.001;
  ASSERT_TRUE(Write(To(step, -step)).ok());
  const double wn = 2 * M_PI * o.natural_frequency_hz, z = o.damping_ratio;
  const double wd = wn * std::sqrt(1 - z * z);
  for (int ms = 1; ms <= 200; ++ms) {
    clock_.AdvanceNs(1'000'000);
    const double t = ms * 1e-3;
    const double expected =
        step * (1 - std::exp(-z * wn * t) *
                        (std::cos(wd * t) +
                         z / std::sqrt(1 - z * z) * std::sin(wd * t)));
    const JointAngles q = sim_->TruePosition();
    ASSERT_NEAR(q.theta1_rad, expected, 1e-9 * 1000 * step) << "t = " << t;
    ASSERT_NEAR(q.theta4_rad, -expected, 1e-9 * 1000 * step);
  }
}

TEST_F(SimTest, VelocityAndAccelerationLimitsHoldOnALargeStep) {
  SimOptions o = Quiet();
  Make(o);
  ASSERT_TRUE(Write(To(1.0, -1.0)).ok());
  double prev_v = 0.0, peak_v = 0.0;
  for (int ms = 1; ms <= 2000; ++ms) {
    clock_.AdvanceNs(1'000'000);
    const JointState s = Read().value();
    const double v = s.velocity.theta1_rad_per_s;
    ASSERT_LE(std::fabs(v), o.max_velocity_rad_per_s + 1e-12);
    ASSERT_LE(std::fabs(v - prev_v) / 1e-3,
              o.max_acceleration_rad_per_s2 * (1 + 1e-9));
    peak_v = std::fmax(peak_v, std::fabs(v));
    prev_v = v;
  }
  EXPECT_NEAR(peak_v, o.max_velocity_rad_per_s, 1e-9);  // the limit binds
  EXPECT_NEAR(sim_->TruePosition().theta1_rad, 1.0, 1e-6);
}

TEST_F(SimTest, ReadingsAreQuantisedToTheEncoderResolution) {
  SimOptions o;
  o.counts_per_revolution = 4096;
  o.initial_position = {0.123456, -0.654321};
  Make(o);
  const double q = 2 * M_PI / 4096;
  const JointState s = Read().value();
  for (double x : {s.position.theta1_rad, s.position.theta4_rad}) {
    EXPECT_NEAR(x / q, std::round(x / q), 1e-9);
  }
  EXPECT_NEAR(s.position.theta1_rad, 0.123456, q / 2 + 1e-12);
}

TEST_F(SimTest, NoiseHasTheConfiguredSpread) {
  SimOptions o = Quiet();
  o.position_noise_rad = 1e-4;
  Make(o);
  double sum = 0, sum2 = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double x = Read()->position.theta1_rad;
    sum += x;
    sum2 += x * x;
  }
  const double mean = sum / n;
  const double sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 5 * 1e-4 / std::sqrt(n));
  EXPECT_NEAR(sd, 1e-4, 0.03 * 1e-4);
}

TEST_F(SimTest, LatencyDelaysTheSetpoint) {
  SimOptions o = Quiet();
  o.latency_ns = 5'000'000;
  Make(o);
  ASSERT_TRUE(Write(To(0.001, 0.0)).ok());
  clock_.AdvanceNs(4'900'000);
  EXPECT_EQ(sim_->TruePosition().theta1_rad, 0.0);
  clock_.AdvanceNs(1'000'000);
  EXPECT_GT(sim_->TruePosition().theta1_rad, 0.0);
}

TEST_F(SimTest, TimestampsFollowTheInjectedClock) {
  Make(Quiet());
  clock_.AdvanceNs(1'234'000);
  EXPECT_EQ(Read()->timestamp_ns, 1'234'000);
}

TEST_F(SimTest, ADriveFaultDisablesAndLatchesUntilReset) {
  Make(Quiet());
  sim_->InjectFault(SimFault::kDriveTheta4);
  const JointState s = Read().value();
  EXPECT_EQ(s.fault_word, kFaultDriveTheta4);
  EXPECT_FALSE(s.enabled);
  const absl::Status w = Write(To(0, 0));
  EXPECT_EQ(w.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(sim_->Enable().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(sim_->Enable().message()), HasSubstr("drive theta4"));
  EXPECT_TRUE(sim_->ResetFaults().ok());
  EXPECT_TRUE(sim_->Enable().ok());
  EXPECT_EQ(Read()->fault_word, 0u);
}

TEST_F(SimTest, EncoderDropoutGivesNoDataNeverStaleData) {
  Make(Quiet());
  sim_->InjectFault(SimFault::kEncoderDropout);
  const absl::StatusOr<JointState> s = Read();
  EXPECT_EQ(s.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_EQ(sim_->ResetFaults().code(), absl::StatusCode::kFailedPrecondition);
  sim_->ClearFault(SimFault::kEncoderDropout);
  EXPECT_EQ(Read()->fault_word, kFaultEncoderDropout);  // latched
  EXPECT_TRUE(sim_->ResetFaults().ok());
  EXPECT_EQ(Read()->fault_word, 0u);
}

TEST_F(SimTest, CommunicationTimeoutStopsTheDrivesByThemselves) {
  Make(Quiet());
  ASSERT_TRUE(Write(To(1.0, 0.0)).ok());
  clock_.AdvanceS(0.05);
  const double moving = Read()->velocity.theta1_rad_per_s;
  ASSERT_GT(moving, 1.0);
  sim_->InjectFault(SimFault::kCommTimeout);
  EXPECT_EQ(Read().status().code(), absl::StatusCode::kUnavailable);
  EXPECT_EQ(Write(To(0, 0)).code(), absl::StatusCode::kUnavailable);
  clock_.AdvanceS(1.0);  // 20 coast time constants
  sim_->ClearFault(SimFault::kCommTimeout);
  const JointState s = Read().value();
  EXPECT_FALSE(s.enabled);
  EXPECT_LT(std::fabs(s.velocity.theta1_rad_per_s), 1e-6 * moving + 1e-8);
}

// Drives a joint pair to a cruise speed (theta1 at the velocity limit,
// theta4 slower) and returns the true velocities there.
JointRates Cruise(SimBackend* sim, SteppedClock* clock) {
  const double v1 = 6.0, v4 = -2.5;  // theta1 at max_velocity_rad_per_s
  for (int ms = 1; ms <= 100; ++ms) {
    clock->AdvanceNs(1'000'000);
    const double t = ms * 1e-3;
    EXPECT_EQ(sim->WriteSetpoint({{v1 * t, v4 * t}, {v1, v4}}),
              absl::StatusCode::kOk);
  }
  JointState s;
  EXPECT_EQ(sim->ReadState(&s), absl::StatusCode::kOk);
  return s.velocity;
}

// The quick stop is a constant deceleration per joint: rest after v / a,
// having travelled v^2 / (2 a), then power off (no coasting tail: a
// disabled joint would still move v tau).
TEST_F(SimTest, QuickStopBrakesEachJointOnTheRampThenPowersOff) {
  SimOptions o = Quiet();
  Make(o);
  const JointRates v = Cruise(sim_.get(), &clock_);
  ASSERT_NEAR(v.theta1_rad_per_s, 6.0, 1e-3);
  ASSERT_NEAR(v.theta4_rad_per_s, -2.5, 0.05);
  const JointAngles x0 = sim_->TruePosition();
  sim_->QuickStop();
  const double a = o.quick_stop_deceleration_rad_per_s2;
  EXPECT_FALSE(Read()->enabled);  // braking is not following setpoints
  EXPECT_EQ(Write(To(0, 0)).code(), absl::StatusCode::kFailedPrecondition);
  clock_.AdvanceNs(20'000'000);
  EXPECT_NEAR(Read()->velocity.theta1_rad_per_s, v.theta1_rad_per_s - a * 0.020,
              1e-9);
  EXPECT_NEAR(Read()->velocity.theta4_rad_per_s, v.theta4_rad_per_s + a * 0.020,
              1e-9);
  const double t_stop = std::fabs(v.theta1_rad_per_s) / a;  // the longer
  clock_.AdvanceS(t_stop + 0.001);
  const JointState rest = Read().value();
  EXPECT_EQ(rest.velocity.theta1_rad_per_s, 0.0);
  EXPECT_EQ(rest.velocity.theta4_rad_per_s, 0.0);
  const JointAngles x1 = sim_->TruePosition();
  const auto travel = [a](double w) { return w * std::fabs(w) / (2 * a); };
  EXPECT_NEAR(x1.theta1_rad - x0.theta1_rad, travel(v.theta1_rad_per_s), 1e-9);
  EXPECT_NEAR(x1.theta4_rad - x0.theta4_rad, travel(v.theta4_rad_per_s), 1e-9);
  clock_.AdvanceS(0.5);
  EXPECT_FALSE(Read()->enabled);
  EXPECT_EQ(sim_->TruePosition().theta1_rad, x1.theta1_rad);
  // Powered off: a setpoint needs an explicit Enable, which is bumpless.
  EXPECT_EQ(Write(To(0, 0)).code(), absl::StatusCode::kFailedPrecondition);
  ASSERT_TRUE(sim_->Enable().ok());
  clock_.AdvanceS(0.1);
  EXPECT_NEAR(sim_->TruePosition().theta1_rad, x1.theta1_rad, 1e-12);
}

TEST_F(SimTest, EnableEndsAQuickStopAndDisableTurnsItIntoACoast) {
  Make(Quiet());
  Cruise(sim_.get(), &clock_);
  sim_->QuickStop();
  clock_.AdvanceNs(10'000'000);
  ASSERT_TRUE(sim_->Enable().ok());
  EXPECT_TRUE(Read()->enabled);
  EXPECT_TRUE(Write(To(0.1, 0.1)).ok());

  Cruise(sim_.get(), &clock_);
  sim_->QuickStop();
  sim_->Disable();
  const double v = Read()->velocity.theta1_rad_per_s;
  clock_.AdvanceS(0.1);  // two coast time constants: still moving
  EXPECT_NEAR(Read()->velocity.theta1_rad_per_s, v * std::exp(-2.0), 1e-3 * v);
}

// The emergency-stop input is wired as a safe stop 1: the drives brake on
// the quick-stop ramp, then power is off until released and reset.
TEST_F(SimTest, EmergencyStopQuickStopsAndBlocksEnableUntilReleased) {
  SimOptions o = Quiet();
  Make(o);
  const JointRates v = Cruise(sim_.get(), &clock_);
  sim_->SetEmergencyStop(true);
  EXPECT_TRUE(sim_->emergency_stop_active());
  EXPECT_FALSE(Read()->enabled);
  EXPECT_EQ(Read()->fault_word & kFaultEmergencyStop, kFaultEmergencyStop);
  clock_.AdvanceS(v.theta1_rad_per_s / o.quick_stop_deceleration_rad_per_s2 +
                  0.001);
  EXPECT_EQ(Read()->velocity.theta1_rad_per_s, 0.0);
  EXPECT_EQ(sim_->Enable().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(sim_->ResetFaults().code(), absl::StatusCode::kFailedPrecondition);
  sim_->SetEmergencyStop(false);
  EXPECT_TRUE(sim_->ResetFaults().ok());
  EXPECT_TRUE(sim_->Enable().ok());
}

TEST_F(SimTest, EnableIsBumplessAfterCoasting) {
  Make(Quiet());
  ASSERT_TRUE(Write(To(0.5, 0.0)).ok());
  clock_.AdvanceS(0.1);
  sim_->Disable();
  clock_.AdvanceS(0.5);  // coasts to rest somewhere
  const double rest = sim_->TruePosition().theta1_rad;
  ASSERT_TRUE(sim_->Enable().ok());
  clock_.AdvanceS(0.5);
  EXPECT_NEAR(sim_->TruePosition().theta1_rad, rest, 1e-4);  // held, no jump
}

TEST_F(SimTest, BadSetpointsAndOutputsAreRejected) {
  Make(Quiet());
  EXPECT_EQ(Write(To(NAN, 0)).code(), absl::StatusCode::kInvalidArgument);
  sim_->Disable();
  EXPECT_EQ(Write(To(0, 0)).code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(sim_->SetDigitalOutput(4, true).code(),
            absl::StatusCode::kInvalidArgument);
}

// The check the fuzzer relies on: each rule rejects, is counted, and the
// first violation is the one described.
TEST_F(SimTest, EverySetpointIsCheckedAndViolationsAreCounted) {
  SimOptions o = Quiet();
  o.max_velocity_rad_per_s = 2.0;
  Make(o);
  EXPECT_TRUE(Write(To(0.5, 2.9)).ok());  // no position limits set yet
  EXPECT_EQ(sim_->setpoint_violations(), 0u);
  JointSetpoint fast = To(0.0, 0.0);
  fast.velocity_feedforward.theta4_rad_per_s = -2.03;  // beyond 2.0 + 1 %
  EXPECT_EQ(Write(fast).code(), absl::StatusCode::kInvalidArgument);
  fast.velocity_feedforward.theta4_rad_per_s = -2.01;  // within the 1 %
  EXPECT_TRUE(Write(fast).ok());
  sim_->SetPositionLimits({-1.0, 1.0, 0.5, 3.0});
  EXPECT_EQ(Write(To(1.01, 1.0)).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(Write(To(0.0, 0.4)).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(Write(To(1.0, 0.5)).ok());  // on the limits
  EXPECT_EQ(Write(To(0.0, INFINITY)).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(sim_->setpoints_checked(), 7u);
  EXPECT_EQ(sim_->moving_setpoints_checked(), 2u);  // the two fast ones
  EXPECT_EQ(sim_->setpoint_violations(), 4u);
  EXPECT_THAT(sim_->first_setpoint_violation(),
              HasSubstr("theta4 velocity feed-forward -2.03 rad/s"));
}

TEST_F(SimTest, DigitalOutputsAreLoggedWithTheirTime) {
  Make(Quiet());
  clock_.AdvanceNs(2'000'000);
  ASSERT_TRUE(sim_->SetDigitalOutput(1, true).ok());
  clock_.AdvanceNs(3'000'000);
  ASSERT_TRUE(sim_->SetDigitalOutput(1, false).ok());
  const std::vector<DigitalOutputEvent> log = sim_->DigitalOutputLog();
  ASSERT_EQ(log.size(), 2u);
  EXPECT_EQ(log[0].time_ns, 2'000'000);
  EXPECT_TRUE(log[0].value);
  EXPECT_EQ(log[1].time_ns, 5'000'000);
}

TEST(SimOptionsTest, ValidationNamesTheField) {
  SimOptions o;
  o.damping_ratio = -1;
  EXPECT_THAT(std::string(o.Validate().message()), HasSubstr("damping_ratio"));
  o = SimOptions{};
  o.step_ns = 0;
  EXPECT_THAT(std::string(o.Validate().message()), HasSubstr("step_ns"));
}

TEST(BackendRegistryTest, CreatesByNameAndNamesTheKnownOnes) {
  BackendRegistry registry;
  // A factory that reads its section: "bad" is refused, naming the source.
  ASSERT_TRUE(registry
                  .Register("toy",
                            [](const BackendConfig& c)
                                -> absl::StatusOr<std::unique_ptr<Backend>> {
                              if (c.section == "bad") {
                                return absl::InvalidArgumentError(
                                    c.section_source + ": toy: bad");
                              }
                              return std::unique_ptr<Backend>(
                                  new SimBackend(SimOptions{}, c.clock));
                            })
                  .ok());
  SteppedClock clock;
  BackendConfig config;
  config.name = "toy";
  config.clock = &clock;
  absl::StatusOr<std::unique_ptr<Backend>> toy = registry.Create(config);
  ASSERT_TRUE(toy.ok()) << toy.status();
  EXPECT_EQ((*toy)->name(), "sim");
  config.name = "modbus";
  absl::StatusOr<std::unique_ptr<Backend>> none = registry.Create(config);
  EXPECT_EQ(none.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(std::string(none.status().message()), HasSubstr("known: toy"));
  EXPECT_EQ(registry.Register("toy", nullptr).code(),
            absl::StatusCode::kAlreadyExists);
  config.name = "toy";
  config.section = "bad";
  config.section_source = "cell.yaml";
  EXPECT_EQ(registry.Create(config).status().message(), "cell.yaml: toy: bad");
  config.clock = nullptr;
  EXPECT_EQ(registry.Create(config).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(SimBackendTest, CapabilitiesAreItselfAndFaultsGoThroughTheInjector) {
  SteppedClock clock;
  SimBackend sim(SimOptions{}, &clock);
  Backend& backend = sim;
  EXPECT_EQ(backend.diagnostics(), nullptr);  // no field bus
  ASSERT_EQ(backend.fault_injector(), &sim);
  ASSERT_EQ(backend.setpoint_auditor(), &sim);
  ASSERT_TRUE(sim.Open().ok());
  backend.fault_injector()->SetFault(InjectedFault::kEmergencyStop, true);
  EXPECT_TRUE(sim.emergency_stop_active());
  backend.fault_injector()->SetFault(InjectedFault::kEmergencyStop, false);
  EXPECT_FALSE(sim.emergency_stop_active());
  backend.fault_injector()->SetFault(InjectedFault::kDriveTheta4, true);
  JointState state;
  sim.ReadState(&state);
  EXPECT_NE(state.fault_word & kFaultDriveTheta4, 0u);
  EXPECT_EQ(state.fault_word & kFaultDriveTheta1, 0u);
}

}  // namespace
}  // namespace d2delta::core
