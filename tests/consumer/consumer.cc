// A user's program against an installed d2delta (tests/consumer): the
// client against a running d2deltad, the core's kinematics and the
// calibration fit, each checked against independent truth.
//   consumer TARGET VERSION   (exit 0: every check passed)
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "d2delta/calibration/calibrate.h"
#include "d2delta/client/client.h"
#include "d2delta/core/geometry.h"
#include "d2delta/core/kinematics.h"
#include "google/protobuf/descriptor.h"
#include "google/rpc/error_details.pb.h"

namespace {

int failures = 0;

void Check(bool ok, const std::string& what) {
  std::printf("%s %s\n", ok ? "ok  " : "FAIL", what.c_str());
  if (!ok) ++failures;
}

// docs/paper-notes.md: FK of (0.2, -0.1) rad is (-4.801082059, -124.382498598).
constexpr double kPaperX = -4.801082059, kPaperY = -124.382498598;

void CheckClient(const std::string& target, const std::string& version) {
  d2delta::client::ClientOptions options;
  options.target = target;
  d2delta::client::Client client(options);

  auto info = client.GetRobotInfo();
  Check(info.ok() && info->build().version() == version,
        "server version " + (info.ok() ? info->build().version() : "?") +
            " == " + version);

  d2delta::v1::ForwardKinematicsRequest fk;
  fk.mutable_joints()->set_theta1_rad(0.2);
  fk.mutable_joints()->set_theta4_rad(-0.1);
  auto pose = client.ForwardKinematics(fk);
  Check(pose.ok() &&
            std::abs(pose->configuration().tool().x_mm() - kPaperX) < 1e-6 &&
            std::abs(pose->configuration().tool().y_mm() - kPaperY) < 1e-6,
        "server FK(0.2, -0.1) is the paper's point");

  // A point 1 m away: OUT_OF_RANGE with the reason decoded from the
  // google.rpc.ErrorInfo detail (the messages the consumer links).
  d2delta::v1::InverseKinematicsRequest ik;
  ik.mutable_tool()->set_x_mm(1000);
  ik.mutable_tool()->set_y_mm(0);
  auto far = client.InverseKinematics(ik);
  Check(!far.ok() && absl::IsOutOfRange(far.status()) &&
            d2delta::client::ReasonOf(far.status()) ==
                d2delta::v1::ERROR_REASON_BEYOND_REACH,
        "IK of (1000, 0) is OUT_OF_RANGE, BEYOND_REACH: " +
            far.status().ToString());
}

void CheckCore() {
  const d2delta::core::RobotGeometry geometry =
      d2delta::core::RobotGeometry::Default();
  auto pose = d2delta::core::ForwardKinematics(geometry, {0.2, -0.1});
  Check(pose.ok() && std::abs(pose->tool.x_mm - kPaperX) < 1e-6 &&
            std::abs(pose->tool.y_mm - kPaperY) < 1e-6,
        "core FK(0.2, -0.1) is the paper's point");
}

// Samples measured on a robot whose left distal link is 0.4 mm long: the
// fit must find it.
void CheckCalibration() {
  d2delta::core::GeometrySpec truth;
  truth.l2_mm += 0.4;
  std::vector<d2delta::calibration::Sample> samples;
  for (double t1 = -1.2; t1 <= 0.5; t1 += 0.25) {
    for (double t4 = -0.5; t4 <= 1.2; t4 += 0.25) {
      auto measured = d2delta::calibration::PredictMeasurement(
          truth, d2delta::calibration::DeviceFrame{}, {t1, t4});
      if (!measured.ok()) continue;
      d2delta::calibration::Sample s;
      s.joints = {t1, t4};
      s.measured = *measured;
      samples.push_back(s);
    }
  }
  auto report = d2delta::calibration::Calibrate(
      samples, d2delta::calibration::CalibrationOptions{});
  Check(report.ok() && std::abs(report->calibrated.l2_mm - truth.l2_mm) < 1e-3,
        "calibration recovers l2_mm = " + std::to_string(truth.l2_mm) +
            " from " + std::to_string(samples.size()) + " samples (fit " +
            (report.ok() ? std::to_string(report->calibrated.l2_mm)
                         : report.status().ToString()) +
            ")");
}

// One copy of google/rpc/status.proto in the process, and with
// OWN_GOOGLE_RPC it is the user's (in the shared library), not d2delta's.
void CheckOneGoogleRpc() {
  const google::protobuf::FileDescriptor* file =
      google::protobuf::DescriptorPool::generated_pool()->FindFileByName(
          "google/rpc/status.proto");
  Check(file != nullptr, "google/rpc/status.proto is registered");
  Check(google::rpc::ErrorInfo::descriptor()->file()->name() ==
            "google/rpc/error_details.proto",
        "google.rpc.ErrorInfo links");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: consumer TARGET VERSION\n");
    return 2;
  }
  CheckCore();
  CheckCalibration();
  CheckOneGoogleRpc();
  CheckClient(argv[1], argv[2]);
  std::printf("%s\n", failures == 0 ? "consumer: all checks passed"
                                    : "consumer: FAILED");
  return failures == 0 ? 0 : 1;
}
