#ifndef D2DELTA_CLIENT_CPP_SRC_D2CTL_CAPTURE_H_
#define D2DELTA_CLIENT_CPP_SRC_D2CTL_CAPTURE_H_

// Internal to d2ctl: `calibrate capture POSES.csv --out CAPTURE.csv`
// (docs/calibration.md, "Capturing the data"). Moves the robot through the
// server to each pose, waits until it has settled, and records the joint
// angles the backend measures, for `d2calib merge` to join with the
// measuring device's export.

#include <atomic>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "CLI/CLI.hpp"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/time/time.h"
#include "d2delta/client/client.h"

namespace d2delta::client::cli {

/// One pose to visit (joint coordinates, as MoveJoints takes them).
struct CapturePose {
  /// 1-based position among the file's poses: the capture's `index`.
  int index = 0;
  /// Line in the poses file.
  int line = 0;
  double theta1_rad = 0.0, theta4_rad = 0.0;
};

/// How a pose counts as settled and how it is recorded.
struct CaptureSettings {
  /// Every state for this long: |measured - commanded| <= tolerance_rad and
  /// |measured velocity| <= velocity_rad_per_s on both joints.
  absl::Duration settle_window = absl::Milliseconds(300);
  double tolerance_rad = 1e-4;
  double velocity_rad_per_s = 1e-3;
  /// From the motion's end to the recorded mean; past it the pose fails.
  absl::Duration settle_timeout = absl::Seconds(10);
  /// After settling, the measured angles are averaged over this window
  /// (still settled throughout, else settling starts again).
  absl::Duration average_window = absl::Milliseconds(100);
  /// Spacing of the states read (StreamState).
  absl::Duration state_interval = absl::Milliseconds(10);
  /// A motion that has not ended this long after its planned duration fails.
  absl::Duration motion_margin = absl::Seconds(10);
  /// Unset fields take the server's configured limits.
  v1::MotionLimits limits;
};

/// What was recorded at one pose.
struct CapturedPose {
  int index = 0;
  /// The server's time stamp (UTC) of the middle of the averaging window.
  absl::Time time;
  /// Mean of the measured joint angles over the window (joint coordinates,
  /// as the backend reports them).
  double theta1_rad = 0.0, theta4_rad = 0.0;
  /// States averaged, and the largest max - min of a joint among them.
  int states = 0;
  double spread_rad = 0.0;
  /// Motion time, and time from the motion's end to the recorded mean.
  absl::Duration motion_time, settle_time;
};

/// Parses a poses CSV (`d2calib suggest`'s output, or any CSV whose header
/// names theta1_rad and theta4_rad; other columns are ignored). Blank lines
/// and '#' comments skipped, CRLF and a BOM accepted. @return the poses, or
/// INVALID_ARGUMENT listing every bad line ("poses.csv: 2 bad lines, nothing
/// read:\n  line 3: theta4_rad = 'zz' is not a number\n  ...").
absl::StatusOr<std::vector<CapturePose>> ParsePosesCsv(
    absl::string_view text, absl::string_view source);
/// Reads and parses a file; NOT_FOUND if it cannot be opened.
absl::StatusOr<std::vector<CapturePose>> ReadPosesFile(const std::string& path);

/// "index,time,theta1_rad,theta4_rad,x_mm,y_mm,sigma_mm\n".
std::string CaptureCsvHeader();
/// One row: index, RFC 3339 UTC time with milliseconds, the angles with 17
/// significant digits, and empty x_mm, y_mm, sigma_mm.
std::string CaptureCsvRow(const CapturedPose& pose);

/// Dry run: plans the move to each pose from the last reachable one before
/// it (the first from where the robot is) with the settings' limits.
/// @return OK, or the first failure's code with every failing pose listed.
absl::Status CheckPoses(Client& client, const std::vector<CapturePose>& poses,
                        const CaptureSettings& settings);

/// Visits the poses in order with the client's lease (held, robot enabled),
/// calling `on_pose` after each; stops at the first error, which names the
/// pose ("pose 2 of 5 (line 3, theta = (a, b) rad): ..."). Polls `cancel`
/// (may be null) and `lease` (a lapsed heartbeat fails); CANCELLED when
/// `cancel` became true. Does not stop the robot on failure: the caller
/// does.
absl::Status CapturePoses(
    Client& client, const Lease& lease, const std::vector<CapturePose>& poses,
    const CaptureSettings& settings,
    const std::function<absl::Status(const CapturedPose&)>& on_pose,
    const std::atomic<bool>* cancel);

/// Registers `capture` under the `calibrate` command.
void AddCaptureCommand(CLI::App& calibrate);

/// The exit status of `calibrate capture` if it was parsed, else nullopt.
/// Takes the lease as `holder`; Ctrl-C stops the robot and exits with 130.
std::optional<int> RunCaptureCommand(Client& client, const std::string& holder);

}  // namespace d2delta::client::cli

#endif  // D2DELTA_CLIENT_CPP_SRC_D2CTL_CAPTURE_H_
