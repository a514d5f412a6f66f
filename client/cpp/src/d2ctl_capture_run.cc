// The capture itself (d2ctl_capture.h): poses in, moves, settling, the
// recorded means and their CSV rows out. The command around it (files,
// lease, Ctrl-C) is d2ctl_capture.cc.

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "d2ctl_capture.h"
#include "d2delta/util/csv_table.h"
#include "d2delta/util/file_text.h"

namespace d2delta::client::cli {
namespace {

namespace v1 = d2delta::v1;

constexpr int kMaxListed = 20;

absl::Time ToTime(const google::protobuf::Timestamp& t) {
  return absl::FromUnixSeconds(t.seconds()) + absl::Nanoseconds(t.nanos());
}

double Seconds(const google::protobuf::Duration& d) {
  return static_cast<double>(d.seconds()) + d.nanos() * 1e-9;
}

// "pose 2 of 5 (line 3, theta = (a, b) rad): " + the status' message.
absl::Status AtPose(const CapturePose& p, size_t count, const absl::Status& s) {
  return absl::Status(
      s.code(),
      absl::StrFormat("pose %d of %d (line %d, theta = (%.9g, %.9g) rad): %s",
                      p.index, count, p.line, p.theta1_rad, p.theta4_rad,
                      s.message()));
}

absl::Status Interrupted() { return absl::CancelledError("interrupted"); }

bool Cancelled(const std::atomic<bool>* cancel) {
  return cancel != nullptr && cancel->load();
}

// Starts the joint move and waits for its end in short steps (to see
// `cancel` and the heartbeat). @return the ended motion, which succeeded.
absl::StatusOr<v1::MotionStatus> MoveTo(Client& client, const Lease& lease,
                                        const CapturePose& pose,
                                        const CaptureSettings& settings,
                                        const std::atomic<bool>* cancel) {
  MoveOptions options;
  options.limits = settings.limits;
  options.wait = false;
  absl::StatusOr<v1::MotionStatus> started =
      client.Move(JointsTo(pose.theta1_rad, pose.theta4_rad), options);
  if (!started.ok()) return started.status();
  const absl::Time deadline =
      absl::Now() + absl::Seconds(Seconds(started->planned_duration())) +
      settings.motion_margin;
  while (true) {
    if (Cancelled(cancel)) return Interrupted();
    if (absl::Status beat = lease.heartbeat_status(); !beat.ok()) return beat;
    const absl::Duration left = deadline - absl::Now();
    if (left <= absl::ZeroDuration()) {
      return absl::DeadlineExceededError(absl::StrFormat(
          "motion %d did not end within its planned %.3f s + %s",
          started->motion_id(), Seconds(started->planned_duration()),
          absl::FormatDuration(settings.motion_margin)));
    }
    absl::StatusOr<v1::MotionStatus> ended =
        client.Wait(started->motion_id(),
                    std::min(left, absl::Milliseconds(200)), /*check=*/false);
    if (ended.ok()) {
      if (absl::Status s = OutcomeStatus(*ended); !s.ok()) return s;
      return ended;
    }
    if (ended.status().code() != absl::StatusCode::kDeadlineExceeded) {
      return ended.status();
    }
  }
}

// Accumulates the measured angles of consecutive settled states.
class Window {
 public:
  void Clear() { *this = Window(); }
  void Add(absl::Time t, double q1, double q4) {
    if (n_ == 0) {
      first_ = t;
      min1_ = max1_ = q1;
      min4_ = max4_ = q4;
    }
    last_ = t;
    ++n_;
    sum1_ += q1;
    sum4_ += q4;
    min1_ = std::min(min1_, q1);
    max1_ = std::max(max1_, q1);
    min4_ = std::min(min4_, q4);
    max4_ = std::max(max4_, q4);
  }
  int size() const { return n_; }
  absl::Duration span() const {
    return n_ == 0 ? absl::ZeroDuration() : last_ - first_;
  }
  void Fill(CapturedPose* p) const {
    p->time = first_ + (last_ - first_) / 2;
    p->theta1_rad = sum1_ / n_;
    p->theta4_rad = sum4_ / n_;
    p->states = n_;
    p->spread_rad = std::max(max1_ - min1_, max4_ - min4_);
  }

 private:
  int n_ = 0;
  absl::Time first_, last_;
  double sum1_ = 0.0, sum4_ = 0.0;
  double min1_ = 0.0, max1_ = 0.0, min4_ = 0.0, max4_ = 0.0;
};

// Reads states until the robot has stayed settled for the settle window and
// then for the averaging window; the mean of the latter is the record.
absl::StatusOr<CapturedPose> SettleAndRecord(Client& client,
                                             const CapturePose& pose,
                                             const CaptureSettings& settings,
                                             const std::atomic<bool>* cancel) {
  v1::StreamStateRequest request;
  const int64_t interval_ns = absl::ToInt64Nanoseconds(settings.state_interval);
  request.mutable_interval()->set_seconds(interval_ns / 1'000'000'000);
  request.mutable_interval()->set_nanos(
      static_cast<int32_t>(interval_ns % 1'000'000'000));
  std::unique_ptr<StateStream> stream = client.StreamState(request);
  const absl::Time start = absl::Now();
  absl::Status result;
  CapturedPose record;
  record.index = pose.index;
  bool settling = false, averaging = false;
  absl::Time settled_since;
  Window window;
  v1::RobotState s;
  double e1 = 0.0, e4 = 0.0, w1 = 0.0, w4 = 0.0;  // the last state's
  while (true) {
    if (Cancelled(cancel)) {
      result = Interrupted();
      break;
    }
    if (!stream->Read(&s)) {
      result = absl::UnavailableError("the state stream ended");
      break;
    }
    if (s.controller_state() != v1::CONTROLLER_STATE_IDLE) {
      result = absl::AbortedError(absl::StrCat(
          "the controller went ", ShortName(s.controller_state()),
          " while settling", s.fault().empty() ? "" : ": ", s.fault()));
      break;
    }
    const v1::JointAngles& m = s.measured_joints();
    const v1::JointAngles& c = s.commanded_joints();
    if (std::fabs(c.theta1_rad() - pose.theta1_rad) > 1e-6 ||
        std::fabs(c.theta4_rad() - pose.theta4_rad) > 1e-6) {
      result = absl::AbortedError(absl::StrFormat(
          "the controller commands (%.9g, %.9g) rad, not the pose",
          c.theta1_rad(), c.theta4_rad()));
      break;
    }
    e1 = m.theta1_rad() - c.theta1_rad();
    e4 = m.theta4_rad() - c.theta4_rad();
    w1 = s.measured_joint_velocity().theta1_rad_per_s();
    w4 = s.measured_joint_velocity().theta4_rad_per_s();
    const absl::Time t = ToTime(s.time());
    const bool still = std::fabs(e1) <= settings.tolerance_rad &&
                       std::fabs(e4) <= settings.tolerance_rad &&
                       std::fabs(w1) <= settings.velocity_rad_per_s &&
                       std::fabs(w4) <= settings.velocity_rad_per_s;
    if (!still) {
      settling = averaging = false;
      window.Clear();
    } else if (!settling) {
      settling = true;
      settled_since = t;
    }
    if (settling && !averaging && t - settled_since >= settings.settle_window) {
      averaging = true;
    }
    if (averaging) {
      window.Add(t, m.theta1_rad(), m.theta4_rad());
      if (window.span() >= settings.average_window) {
        window.Fill(&record);
        record.settle_time = absl::Now() - start;
        break;
      }
    }
    if (absl::Now() - start > settings.settle_timeout) {
      result = absl::AbortedError(absl::StrFormat(
          "did not settle within %s: last |measured - commanded| = (%.3g, "
          "%.3g) rad, velocity (%.3g, %.3g) rad/s; settled means <= %.3g rad "
          "and <= %.3g rad/s for %s, then %s of averaging",
          absl::FormatDuration(settings.settle_timeout), std::fabs(e1),
          std::fabs(e4), w1, w4, settings.tolerance_rad,
          settings.velocity_rad_per_s,
          absl::FormatDuration(settings.settle_window),
          absl::FormatDuration(settings.average_window)));
      break;
    }
  }
  stream->Cancel();
  while (stream->Read(&s)) {
  }
  const absl::Status finished = stream->Finish();
  if (!result.ok()) {
    // A broken stream says why better than "ended".
    if (result.code() == absl::StatusCode::kUnavailable && !finished.ok()) {
      return finished;
    }
    return result;
  }
  return record;
}

}  // namespace

absl::StatusOr<std::vector<CapturePose>> ParsePosesCsv(
    absl::string_view text, absl::string_view source) {
  const util::CsvTable table = util::SplitCsv(text);
  if (table.header_line == 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        source, ": no header row (it must name theta1_rad and theta4_rad)"));
  }
  util::LineErrorsOptions errors_options;
  errors_options.max_listed = kMaxListed;
  util::LineErrors bad(source, errors_options);
  int column[2] = {-1, -1};
  const char* const kNames[2] = {"theta1_rad", "theta4_rad"};
  for (int k = 0; k < 2; ++k) {
    for (size_t c = 0; c < table.header.size(); ++c) {
      if (table.header[c] != kNames[k]) continue;
      if (column[k] >= 0) {
        bad.Add(table.header_line,
                absl::StrCat("column '", kNames[k],
                             "' appears twice in the header"));
      }
      column[k] = static_cast<int>(c);
    }
    if (column[k] < 0) {
      bad.Add(table.header_line,
              absl::StrCat("the header lacks column '", kNames[k], "'"));
    }
  }
  if (!bad.empty()) return bad.ToStatus();

  std::vector<CapturePose> poses;
  for (const util::CsvRow& row : table.rows) {
    if (row.fields.size() != table.header.size()) {
      bad.Add(row.line, absl::StrCat("expected ", table.header.size(),
                                     " fields, found ", row.fields.size()));
      continue;
    }
    double value[2] = {0.0, 0.0};
    bool ok = true;
    for (int k = 0; k < 2; ++k) {
      const absl::string_view f = row.fields[column[k]];
      if (f.empty()) {
        bad.Add(row.line, absl::StrCat(kNames[k], " is empty"));
        ok = false;
      } else if (!absl::SimpleAtod(f, &value[k])) {
        bad.Add(row.line,
                absl::StrCat(kNames[k], " = '", f, "' is not a number"));
        ok = false;
      } else if (!std::isfinite(value[k])) {
        bad.Add(row.line,
                absl::StrCat(kNames[k], " = '", f, "' is not finite"));
        ok = false;
      }
    }
    if (!ok) continue;
    CapturePose p;
    p.index = static_cast<int>(poses.size()) + 1;
    p.line = row.line;
    p.theta1_rad = value[0];
    p.theta4_rad = value[1];
    poses.push_back(p);
  }
  if (!bad.empty()) return bad.ToStatus();
  if (poses.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(source, ": no poses after the header"));
  }
  return poses;
}

absl::StatusOr<std::vector<CapturePose>> ReadPosesFile(
    const std::string& path) {
  absl::StatusOr<std::string> text = util::ReadFileText(path, "poses file");
  if (!text.ok()) return text.status();
  return ParsePosesCsv(*text, path);
}

std::string CaptureCsvHeader() {
  return "index,time,theta1_rad,theta4_rad,x_mm,y_mm,sigma_mm\n";
}

std::string CaptureCsvRow(const CapturedPose& p) {
  return absl::StrFormat(
      "%d,%s,%.17g,%.17g,,,\n", p.index,
      absl::FormatTime("%Y-%m-%dT%H:%M:%E3SZ", p.time, absl::UTCTimeZone()),
      p.theta1_rad, p.theta4_rad);
}

absl::Status CheckPoses(Client& client, const std::vector<CapturePose>& poses,
                        const CaptureSettings& settings) {
  absl::Status first;
  std::string listed;
  int failed = 0;
  const CapturePose* from = nullptr;  // the last reachable pose
  for (size_t i = 0; i < poses.size(); ++i) {
    PlanOptions options;
    options.limits = settings.limits;
    options.sample_interval = absl::ZeroDuration();
    if (from != nullptr) {
      v1::JointAngles start;
      start.set_theta1_rad(from->theta1_rad);
      start.set_theta4_rad(from->theta4_rad);
      options.start = start;
    }
    absl::StatusOr<v1::PlanMotionResponse> plan = client.Plan(
        JointsTo(poses[i].theta1_rad, poses[i].theta4_rad), options);
    if (plan.ok()) {
      from = &poses[i];
      continue;
    }
    if (plan.status().code() == absl::StatusCode::kUnavailable ||
        plan.status().code() == absl::StatusCode::kDeadlineExceeded) {
      return plan.status();  // the server, not the pose
    }
    if (first.ok()) first = plan.status();
    if (++failed <= kMaxListed) {
      absl::StrAppend(
          &listed, "\n  ",
          AtPose(poses[i], poses.size(),
                 absl::Status(plan.status().code(),
                              absl::StrCat(absl::StatusCodeToString(
                                               plan.status().code()),
                                           ": ", plan.status().message())))
              .message());
    }
  }
  if (failed == 0) return absl::OkStatus();
  return absl::Status(
      first.code(),
      absl::StrCat(
          failed, " of ", poses.size(),
          " poses cannot be reached (nothing moved):", listed,
          failed > kMaxListed
              ? absl::StrCat("\n  ... and ", failed - kMaxListed, " more")
              : ""));
}

absl::Status CapturePoses(
    Client& client, const Lease& lease, const std::vector<CapturePose>& poses,
    const CaptureSettings& settings,
    const std::function<absl::Status(const CapturedPose&)>& on_pose,
    const std::atomic<bool>* cancel) {
  for (const CapturePose& pose : poses) {
    const absl::Time started = absl::Now();
    absl::StatusOr<v1::MotionStatus> moved =
        MoveTo(client, lease, pose, settings, cancel);
    if (!moved.ok()) return AtPose(pose, poses.size(), moved.status());
    const absl::Duration motion_time = absl::Now() - started;
    absl::StatusOr<CapturedPose> record =
        SettleAndRecord(client, pose, settings, cancel);
    if (!record.ok()) return AtPose(pose, poses.size(), record.status());
    if (absl::Status beat = lease.heartbeat_status(); !beat.ok()) {
      return AtPose(pose, poses.size(), beat);
    }
    record->motion_time = motion_time;
    if (absl::Status s = on_pose(*record); !s.ok()) {
      return AtPose(pose, poses.size(), s);
    }
  }
  return absl::OkStatus();
}

}  // namespace d2delta::client::cli
