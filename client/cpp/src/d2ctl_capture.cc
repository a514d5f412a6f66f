// `d2ctl calibrate capture POSES.csv --out CAPTURE.csv` (d2ctl_capture.h):
// the command around CapturePoses (d2ctl_capture_run.cc): options, the
// lease, the output file and Ctrl-C.
//
// The rows go to CAPTURE.csv.partial as they are recorded (flushed each
// time); after the last pose it is renamed to CAPTURE.csv. On an error or
// Ctrl-C the robot is stopped (category 2) and the lease released, the
// message names the pose that failed, and the .partial file keeps the poses
// captured so far (it is removed if there are none); CAPTURE.csv is not
// touched.

#include "d2ctl_capture.h"

#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <string>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "d2ctl_common.h"

namespace d2delta::client::cli {
namespace {

namespace v1 = d2delta::v1;

constexpr int kExitInterrupted = 130;

// The command's values; one capture per process, so one set.
struct CaptureCommand {
  CLI::App* app = nullptr;
  std::string poses_path, out_path;
  double settle_ms = 300.0, tolerance_rad = 1e-4, velocity_rad_per_s = 1e-3;
  double settle_timeout_s = 10.0, average_ms = 100.0;
  std::optional<double> speed_mm_per_s, joint_speed_rad_per_s;
};

CaptureCommand& Command() {
  static CaptureCommand command;
  return command;
}

// Set by the first Ctrl-C; a second one exits at once (the lease then
// lapses, which stops the robot too).
std::atomic<bool> g_interrupted{false};
static_assert(std::atomic<bool>::is_always_lock_free);

extern "C" void OnCaptureInterrupt(int) {
  if (g_interrupted.exchange(true)) _exit(kExitInterrupted);
}

// Installs OnCaptureInterrupt for SIGINT while alive.
class InterruptHandler {
 public:
  InterruptHandler() {
    struct sigaction action {};
    action.sa_handler = OnCaptureInterrupt;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESTART;
    sigaction(SIGINT, &action, &previous_);
  }
  ~InterruptHandler() { sigaction(SIGINT, &previous_, nullptr); }
  InterruptHandler(const InterruptHandler&) = delete;
  InterruptHandler& operator=(const InterruptHandler&) = delete;

 private:
  struct sigaction previous_ {};
};

CaptureSettings SettingsOf(const CaptureCommand& c) {
  CaptureSettings s;
  s.settle_window = absl::Milliseconds(c.settle_ms);
  s.tolerance_rad = c.tolerance_rad;
  s.velocity_rad_per_s = c.velocity_rad_per_s;
  s.settle_timeout = absl::Seconds(c.settle_timeout_s);
  s.average_window = absl::Milliseconds(c.average_ms);
  if (c.speed_mm_per_s) s.limits.set_tool_speed_mm_per_s(*c.speed_mm_per_s);
  if (c.joint_speed_rad_per_s) {
    s.limits.set_joint_velocity_rad_per_s(*c.joint_speed_rad_per_s);
  }
  return s;
}

// The stop after a failure: category 2, then the lease goes (which would
// stop a motion by itself too).
void StopRobot(Client& client, Lease& lease) {
  absl::StatusOr<v1::StopResponse> stopped = client.Stop(2);
  if (!stopped.ok()) {
    std::fprintf(stderr, "d2ctl: stop failed (%s); releasing the lease\n",
                 std::string(stopped.status().message()).c_str());
  }
  lease.Release();
}

int Capture(Client& client, const CaptureCommand& c,
            const std::string& holder) {
  absl::StatusOr<std::vector<CapturePose>> poses = ReadPosesFile(c.poses_path);
  if (!poses.ok()) return Fail(poses.status());
  const CaptureSettings settings = SettingsOf(c);
  if (absl::Status s = CheckPoses(client, *poses, settings); !s.ok()) {
    return Fail(s);
  }
  // From here Ctrl-C sets g_interrupted, seen between the steps.
  g_interrupted = false;
  const InterruptHandler handler;
  absl::StatusOr<std::unique_ptr<Lease>> lease = client.TakeLease(holder);
  if (!lease.ok()) return Fail(lease.status());
  if (absl::StatusOr<v1::RobotState> on = client.Enable(); !on.ok()) {
    (*lease)->Release();
    return Fail(on.status());
  }
  if (g_interrupted) {
    (*lease)->Release();
    std::fprintf(stderr, "d2ctl: interrupted before the first pose\n");
    return kExitInterrupted;
  }
  const std::string partial = c.out_path + ".partial";
  std::ofstream out(partial, std::ios::binary | std::ios::trunc);
  out << CaptureCsvHeader() << std::flush;
  if (!out) {
    (*lease)->Release();
    return Fail(absl::PermissionDeniedError("cannot write " + partial));
  }
  int captured = 0;
  const auto on_pose = [&](const CapturedPose& p) {
    out << CaptureCsvRow(p) << std::flush;
    if (!out) return absl::DataLossError("cannot write " + partial);
    ++captured;
    absl::PrintF(
        "pose %d/%d: recorded (%.9f, %.9f) rad; moved %.2f s, settled %.2f "
        "s, %d states, spread %.2g rad\n",
        p.index, poses->size(), p.theta1_rad, p.theta4_rad,
        absl::ToDoubleSeconds(p.motion_time),
        absl::ToDoubleSeconds(p.settle_time), p.states, p.spread_rad);
    std::fflush(stdout);
    return absl::OkStatus();
  };
  const absl::Status result =
      CapturePoses(client, **lease, *poses, settings, on_pose, &g_interrupted);
  if (!result.ok()) StopRobot(client, **lease);
  (*lease)->Release();
  out.close();
  if (!result.ok()) {
    const bool interrupted = result.code() == absl::StatusCode::kCancelled;
    if (captured > 0) {
      std::fprintf(stderr,
                   "d2ctl: %s: robot stopped; %d of %zu poses captured, kept "
                   "in %s (%s not written)\n",
                   interrupted ? "interrupted" : "capture failed", captured,
                   poses->size(), partial.c_str(), c.out_path.c_str());
    } else {
      std::remove(partial.c_str());
      std::fprintf(stderr, "d2ctl: %s: robot stopped; no pose captured\n",
                   interrupted ? "interrupted" : "capture failed");
    }
    if (interrupted) {
      std::fprintf(stderr, "d2ctl: %s\n",
                   std::string(result.message()).c_str());
      return kExitInterrupted;
    }
    return Fail(result);
  }
  if (std::rename(partial.c_str(), c.out_path.c_str()) != 0) {
    return Fail(absl::PermissionDeniedError(
        absl::StrCat("cannot rename ", partial, " to ", c.out_path)));
  }
  absl::PrintF(
      "wrote %s: %d poses; measure x_mm, y_mm at each, then d2calib merge\n",
      c.out_path, captured);
  return 0;
}

}  // namespace

void AddCaptureCommand(CLI::App& calibrate) {
  CaptureCommand& c = Command();
  c.app = calibrate.add_subcommand(
      "capture",
      "move to each pose, wait until settled, record the measured joints "
      "(takes the lease)");
  c.app
      ->add_option("poses", c.poses_path,
                   "CSV with theta1_rad, theta4_rad (d2calib suggest)")
      ->required();
  c.app->add_option("--out", c.out_path, "capture CSV to write")->required();
  c.app
      ->add_option("--settle-ms", c.settle_ms,
                   "settled this long before recording (default 300)")
      ->check(CLI::NonNegativeNumber);
  c.app
      ->add_option("--settle-tol-rad", c.tolerance_rad,
                   "settled: |measured - commanded| per joint (default 1e-4)")
      ->check(CLI::PositiveNumber);
  c.app
      ->add_option("--settle-vel-rad-per-s", c.velocity_rad_per_s,
                   "settled: |measured velocity| per joint (default 1e-3)")
      ->check(CLI::PositiveNumber);
  c.app
      ->add_option("--settle-timeout-s", c.settle_timeout_s,
                   "a pose not recorded this long after its motion fails "
                   "(default 10)")
      ->check(CLI::PositiveNumber);
  c.app
      ->add_option("--average-ms", c.average_ms,
                   "the measured joints are averaged over this window "
                   "(default 100)")
      ->check(CLI::NonNegativeNumber);
  c.app->add_option("--speed", c.speed_mm_per_s, "tool speed limit, mm/s");
  c.app->add_option("--joint-speed", c.joint_speed_rad_per_s,
                    "joint velocity limit, rad/s");
}

std::optional<int> RunCaptureCommand(Client& client,
                                     const std::string& holder) {
  const CaptureCommand& c = Command();
  if (c.app == nullptr || !c.app->parsed()) return std::nullopt;
  return Capture(client, c, holder);
}

}  // namespace d2delta::client::cli
