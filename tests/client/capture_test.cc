// d2ctl calibrate capture against the real server (simulated backend) on an
// ephemeral port: the capture functions called directly, and the d2ctl and
// d2calib binaries run as a user would (capture -> device file -> merge ->
// samples reader). Checked against independent truth: the requested poses
// (the recorded angles are within the settle tolerance of them), core FK of
// the nominal geometry for the device's positions, the file formats written
// out literally, and the server's own state after Ctrl-C and errors.

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "d2ctl_capture.h"
#include "d2delta/calibration/merge.h"
#include "d2delta/calibration/samples.h"
#include "d2delta/client/client.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/server/server.h"

extern char** environ;

namespace d2delta::client::cli {
namespace {

using ::testing::HasSubstr;

constexpr char kCaptureHeader[] =
    "index,time,theta1_rad,theta4_rad,x_mm,y_mm,sigma_mm";
constexpr double kTolRad = 1e-4;  // d2ctl's default --settle-tol-rad

// Three poses of the paper-notes tables (joint coordinates, rad).
const double kPoses[3][2] = {
    {0.0, 0.0}, {0.2, -0.1}, {-0.367604772570, 0.202245426175}};

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

void WriteFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// The poses as `d2calib suggest` writes them.
std::string PosesCsv(const std::vector<std::array<double, 2>>& poses) {
  std::string csv = "theta1_rad,theta4_rad,x_mm,y_mm\n";
  for (const auto& p : poses)
    absl::StrAppendFormat(&csv, "%.9f,%.9f,,\n", p[0], p[1]);
  return csv;
}

std::vector<std::array<double, 2>> ThreePoses() {
  return {{kPoses[0][0], kPoses[0][1]},
          {kPoses[1][0], kPoses[1][1]},
          {kPoses[2][0], kPoses[2][1]}};
}

// A child process with stdout and stderr in files.
class Child {
 public:
  Child(const std::vector<std::string>& args, const std::string& log_prefix)
      : out_(log_prefix + ".out"), err_(log_prefix + ".err") {
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, out_.c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, 2, err_.c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    std::vector<char*> argv;
    for (const std::string& a : args)
      argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    // The child must see Ctrl-C whatever this process blocks.
    posix_spawnattr_t attr;
    posix_spawnattr_init(&attr);
    sigset_t none;
    sigemptyset(&none);
    posix_spawnattr_setsigmask(&attr, &none);
    sigset_t int_default;
    sigemptyset(&int_default);
    sigaddset(&int_default, SIGINT);
    posix_spawnattr_setsigdefault(&attr, &int_default);
    posix_spawnattr_setflags(&attr,
                             POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
    spawned_ =
        posix_spawn(&pid_, argv[0], &actions, &attr, argv.data(), environ) == 0;
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attr);
  }
  ~Child() {
    if (spawned_ && !waited_) {
      kill(pid_, SIGKILL);
      Wait();
    }
  }
  bool spawned() const { return spawned_; }
  void Interrupt() { kill(pid_, SIGINT); }
  // The exit status (128 + signal when killed), -1 after 60 s.
  int Wait() {
    for (int i = 0; i < 6000; ++i) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        waited_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      absl::SleepFor(absl::Milliseconds(10));
    }
    return -1;
  }
  std::string out() const { return ReadFile(out_); }
  std::string err() const { return ReadFile(err_); }

 private:
  std::string out_, err_;
  pid_t pid_ = 0;
  bool spawned_ = false, waited_ = false;
};

int RunToEnd(const std::vector<std::string>& args, const std::string& log,
             std::string* err = nullptr) {
  Child child(args, log);
  EXPECT_TRUE(child.spawned()) << args[0];
  const int code = child.Wait();
  if (err != nullptr) *err = child.err();
  return code;
}

// Data rows of a capture file, split into fields.
std::vector<std::vector<std::string>> CaptureRows(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  for (absl::string_view line : absl::StrSplit(text, '\n', absl::SkipEmpty())) {
    rows.push_back(absl::StrSplit(line, ','));
  }
  return rows;
}

class CaptureTest : public ::testing::Test {
 protected:
  void StartServer(double position_noise_rad = 0.0) {
    client_.reset();
    server_.reset();
    dir_ = std::filesystem::temp_directory_path() /
           ("d2delta-capture-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    server::ServerSettings settings;
    settings.listen_address = "127.0.0.1:0";
    settings.state_dir = (dir_ / "state").string();
    settings.rest_position =
        core::InverseKinematics(geometry_, {0.0, -155.0}).value();
    // The simulator's own section, as in a config file. The noisy test
    // averages the noise: no encoder quantisation (2^17 counts/rev is
    // 4.8e-5 rad, coarser than its 2e-5 rad noise, and would round most
    // readings back to the commanded value).
    settings.backend_sections["sim"] =
        position_noise_rad > 0.0
            ? absl::StrCat("position_noise_rad: ", position_noise_rad,
                           "\ncounts_per_revolution: 0\n")
            : "";
    server_ = server::Server::Start(settings, &log_).value();
    ClientOptions options;
    options.target = server_->address();
    client_ = std::make_unique<Client>(options);
  }
  void SetUp() override { StartServer(); }
  void TearDown() override {
    client_.reset();
    server_.reset();
    std::filesystem::remove_all(dir_);
  }
  std::string Path(const std::string& name) const {
    return (dir_ / name).string();
  }
  std::vector<std::string> D2ctl(std::vector<std::string> args) const {
    args.insert(args.begin(), {D2CTL_PATH, "--target", server_->address()});
    return args;
  }
  // Waits (up to 30 s: a hang fails, a slow machine does not) until the
  // server's state satisfies `done`.
  template <typename F>
  bool WaitForState(F done) const {
    for (int i = 0; i < 3000; ++i) {
      const absl::StatusOr<v1::RobotState> s = client_->State();
      if (s.ok() && done(*s)) return true;
      absl::SleepFor(absl::Milliseconds(10));
    }
    return false;
  }
  // Waits (up to 30 s) until `path` has `rows` data rows.
  bool WaitForRows(const std::string& path, size_t rows) const {
    for (int i = 0; i < 3000; ++i) {
      if (CaptureRows(ReadFile(path)).size() >= rows + 1) return true;
      absl::SleepFor(absl::Milliseconds(10));
    }
    return false;
  }

  std::filesystem::path dir_;
  server::Logger log_{server::LogLevel::kWarning};
  std::unique_ptr<server::Server> server_;
  std::unique_ptr<Client> client_;
  core::RobotGeometry geometry_ = core::RobotGeometry::Default();
};

TEST_F(CaptureTest, CaptureThenDeviceFileThenMergeGiveSamplesForFit) {
  const std::string poses = Path("poses.csv"), capture = Path("capture.csv");
  WriteFile(poses, PosesCsv(ThreePoses()));
  const absl::Time before = absl::Now();
  std::string err;
  ASSERT_EQ(RunToEnd(D2ctl({"calibrate", "capture", poses, "--out", capture}),
                     Path("capture"), &err),
            0)
      << err;
  const absl::Time after = absl::Now();
  EXPECT_FALSE(std::filesystem::exists(capture + ".partial"));

  const std::string text = ReadFile(capture);
  const std::vector<std::vector<std::string>> rows = CaptureRows(text);
  ASSERT_EQ(rows.size(), 4u) << text;
  EXPECT_EQ(text.substr(0, text.find('\n')), kCaptureHeader);
  absl::Time previous = before;
  for (int i = 0; i < 3; ++i) {
    const std::vector<std::string>& r = rows[i + 1];
    ASSERT_EQ(r.size(), 7u) << text;
    EXPECT_EQ(r[0], std::to_string(i + 1));
    // RFC 3339 UTC with milliseconds, in order, during the run.
    EXPECT_EQ(r[1].size(), 24u) << r[1];
    EXPECT_EQ(r[1].back(), 'Z') << r[1];
    absl::Time t;
    std::string why;
    ASSERT_TRUE(absl::ParseTime("%Y-%m-%dT%H:%M:%E3SZ", r[1], &t, &why))
        << r[1] << ": " << why;
    EXPECT_GE(t, previous - absl::Milliseconds(1));
    EXPECT_LE(t, after);
    previous = t;
    // The measured angles: within the settle tolerance of the pose, and
    // within one count of the simulated encoder (2^17 counts per turn).
    const double t1 = std::stod(r[2]), t4 = std::stod(r[3]);
    EXPECT_NEAR(t1, kPoses[i][0], kTolRad);
    EXPECT_NEAR(t4, kPoses[i][1], kTolRad);
    EXPECT_LE(std::fabs(t1 - kPoses[i][0]), 2 * M_PI / (1 << 17));
    EXPECT_LE(std::fabs(t4 - kPoses[i][1]), 2 * M_PI / (1 << 17));
    // Position columns empty, to be filled.
    EXPECT_EQ(r[4], "");
    EXPECT_EQ(r[5], "");
    EXPECT_EQ(r[6], "");
  }
  EXPECT_THAT(ReadFile(Path("capture.out")),
              HasSubstr("wrote " + capture + ": 3 poses"));

  // The server: the robot rests at the last pose, the lease is released.
  const v1::RobotState state = client_->State().value();
  EXPECT_EQ(state.controller_state(), v1::CONTROLLER_STATE_IDLE);
  EXPECT_EQ(state.lease_holder(), "");
  EXPECT_NEAR(state.measured_joints().theta1_rad(), kPoses[2][0], kTolRad);

  // The measuring device: its own column names, rows in another order,
  // positions = FK of the nominal geometry at the recorded joints.
  std::string device = "Point,X,Y,Note\n";
  for (int i : {2, 0, 1}) {
    const core::Configuration c =
        core::ForwardKinematics(
            geometry_, {std::stod(rows[i + 1][2]), std::stod(rows[i + 1][3])})
            .value();
    absl::StrAppendFormat(&device, "%d,%.9f,%.9f,ok\n", i + 1, c.tool.x_mm,
                          c.tool.y_mm);
  }
  const std::string device_path = Path("device.csv");
  const std::string samples = Path("samples.csv");
  WriteFile(device_path, device);
  ASSERT_EQ(RunToEnd({D2CALIB_PATH, "merge", capture, device_path,
                      "--device-columns", "index=Point", "--x-column", "X",
                      "--y-column", "Y", "--out", samples},
                     Path("merge"), &err),
            0)
      << err;
  // What `d2calib fit` reads.
  const auto read = calibration::ReadSamplesFile(samples);
  ASSERT_TRUE(read.ok()) << read.status();
  ASSERT_EQ(read->size(), 3u);
  for (int i = 0; i < 3; ++i) {
    const calibration::Sample& s = (*read)[i];
    EXPECT_EQ(s.joints.theta1_rad, std::stod(rows[i + 1][2]));
    EXPECT_EQ(s.joints.theta4_rad, std::stod(rows[i + 1][3]));
    const core::Configuration nominal =
        core::ForwardKinematics(geometry_, {kPoses[i][0], kPoses[i][1]})
            .value();
    // Within what 1e-4 rad of joint error can move the tool.
    EXPECT_NEAR(s.measured.x_mm, nominal.tool.x_mm, 0.05);
    EXPECT_NEAR(s.measured.y_mm, nominal.tool.y_mm, 0.05);
  }
  EXPECT_NEAR((*read)[0].measured.y_mm, -132.764792950, 0.05);  // paper-notes

  // A device file with a gap: exit 2, the message names file, line and
  // rule, nothing written.
  WriteFile(device_path, "index,x_mm,y_mm\n1,0,-130\n3,0,-130\n");
  const std::string gap = Path("gap.csv");
  EXPECT_EQ(
      RunToEnd({D2CALIB_PATH, "merge", capture, device_path, "--out", gap},
               Path("merge-gap"), &err),
      2);
  EXPECT_THAT(err, HasSubstr(capture + ":3: [no-device-row] index 2"));
  EXPECT_FALSE(std::filesystem::exists(gap));
}

TEST_F(CaptureTest, CapturePosesAveragesNoisyMeasurementsWithinTolerance) {
  StartServer(/*position_noise_rad=*/2e-5);
  std::unique_ptr<Lease> lease = client_->TakeLease("capture_test").value();
  ASSERT_TRUE(client_->Enable().ok());
  const std::vector<CapturePose> poses =
      ParsePosesCsv(PosesCsv(ThreePoses()), "poses.csv").value();
  ASSERT_EQ(poses.size(), 3u);
  CaptureSettings settings;
  ASSERT_TRUE(CheckPoses(*client_, poses, settings).ok());
  std::vector<CapturedPose> captured;
  const absl::Status s = CapturePoses(
      *client_, *lease, poses, settings,
      [&](const CapturedPose& p) {
        captured.push_back(p);
        return absl::OkStatus();
      },
      nullptr);
  ASSERT_TRUE(s.ok()) << s;
  ASSERT_EQ(captured.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    const CapturedPose& p = captured[i];
    EXPECT_EQ(p.index, i + 1);
    EXPECT_NEAR(p.theta1_rad, kPoses[i][0], kTolRad);
    EXPECT_NEAR(p.theta4_rad, kPoses[i][1], kTolRad);
    // 100 ms of 10 ms states: about 11, fewer when a loaded machine makes
    // the stream skip, and at least 2 (the window spans 100 ms of the
    // states' own time stamps). The noise shows in the spread, and the mean
    // of n states of sigma 2e-5 is within 6 of its sigmas (2e-5 / sqrt(n)),
    // whatever n the machine's speed gave: a false alarm once in 5e8.
    EXPECT_GE(p.states, 2);
    RecordProperty(absl::StrCat("pose", i + 1, "_states"), p.states);
    EXPECT_GT(p.spread_rad, 0.0);
    EXPECT_NE(p.theta1_rad, kPoses[i][0]);  // measured, not commanded
    EXPECT_LT(std::fabs(p.theta1_rad - kPoses[i][0]),
              6.0 * 2e-5 / std::sqrt(static_cast<double>(p.states)));
    // The windows are the server's time stamps, this clock the same
    // machine's: it takes at least their length, less the age of the
    // first state's snapshot when the stream started (a cycle; a VM pause
    // of up to ~30 ms at worst; stalls here only make it longer).
    EXPECT_GE(p.settle_time, settings.settle_window + settings.average_window -
                                 absl::Milliseconds(35));
    if (i > 0) {
      EXPECT_GT(p.time - captured[i - 1].time, settings.settle_window);
    }
  }
  lease->Release();
}

TEST_F(CaptureTest, CtrlCStopsTheRobotAndKeepsThePartialFile) {
  // Slow moves (0.3 rad/s) between poses far apart: the second takes
  // seconds.
  const std::string poses = Path("poses.csv"), capture = Path("capture.csv");
  WriteFile(poses, PosesCsv({{-1.0, 1.0}, {0.5, -0.5}, {-1.0, 1.0}}));
  Child child(D2ctl({"calibrate", "capture", poses, "--out", capture,
                     "--joint-speed", "0.3"}),
              Path("capture"));
  ASSERT_TRUE(child.spawned());
  ASSERT_TRUE(WaitForRows(capture + ".partial", 1)) << child.err();
  // Moving to the second pose (seconds at 0.3 rad/s; the first row is
  // written once the first motion has ended): interrupted then.
  EXPECT_TRUE(WaitForState([](const v1::RobotState& s) {
    return s.controller_state() == v1::CONTROLLER_STATE_MOVING;
  })) << child.err();
  child.Interrupt();
  EXPECT_EQ(child.Wait(), 130) << child.err();
  EXPECT_THAT(child.err(),
              HasSubstr("interrupted: robot stopped; 1 of 3 poses captured, "
                        "kept in " +
                        capture + ".partial"));
  EXPECT_THAT(child.err(), HasSubstr("pose 2 of 3 (line 3"));
  EXPECT_FALSE(std::filesystem::exists(capture));
  const std::string partial = ReadFile(capture + ".partial");
  const std::vector<std::vector<std::string>> rows = CaptureRows(partial);
  ASSERT_EQ(rows.size(), 2u) << partial;
  EXPECT_EQ(rows[1][0], "1");
  EXPECT_NEAR(std::stod(rows[1][2]), -1.0, kTolRad);

  // The server stopped the motion short of the second pose, and nobody
  // holds the lease.
  EXPECT_TRUE(WaitForState([](const v1::RobotState& s) {
    return s.controller_state() == v1::CONTROLLER_STATE_IDLE &&
           s.lease_holder().empty();
  }));
  const v1::RobotState state = client_->State().value();
  EXPECT_EQ(state.controller_state(), v1::CONTROLLER_STATE_IDLE);
  EXPECT_EQ(state.lease_holder(), "");
  EXPECT_GT(std::fabs(state.measured_joints().theta1_rad() - 0.5), 0.1);
  const v1::MotionStatus last = client_->Motion(state.last_motion_id()).value();
  EXPECT_NE(last.outcome(), v1::MOTION_OUTCOME_SUCCEEDED);
}

TEST_F(CaptureTest, AFaultMidwayNamesThePoseAndKeepsWhatWasCaptured) {
  const std::string poses = Path("poses.csv"), capture = Path("capture.csv");
  WriteFile(poses, PosesCsv({{-1.0, 1.0}, {0.5, -0.5}, {0.0, 0.0}}));
  Child child(D2ctl({"calibrate", "capture", poses, "--out", capture,
                     "--joint-speed", "0.3"}),
              Path("capture"));
  ASSERT_TRUE(child.spawned());
  ASSERT_TRUE(WaitForRows(capture + ".partial", 1)) << child.err();
  v1::InjectFaultRequest fault;
  fault.set_fault(v1::SIMULATED_FAULT_DRIVE_THETA1);
  ASSERT_TRUE(client_->InjectFault(fault).ok());
  const int code = child.Wait();
  EXPECT_NE(code, 0);
  EXPECT_NE(code, 130);
  EXPECT_THAT(child.err(), HasSubstr("capture failed: robot stopped; 1 of 3 "
                                     "poses captured"));
  EXPECT_THAT(child.err(), HasSubstr("pose 2 of 3 (line 3, theta = (0.5, "
                                     "-0.5) rad)"));
  EXPECT_FALSE(std::filesystem::exists(capture));
  EXPECT_EQ(CaptureRows(ReadFile(capture + ".partial")).size(), 2u);
  EXPECT_EQ(client_->State().value().lease_holder(), "");
}

TEST_F(CaptureTest, UnreachablePosesAreRefusedBeforeAnythingMoves) {
  const v1::RobotState start = client_->State().value();
  const std::string poses = Path("poses.csv"), capture = Path("capture.csv");
  WriteFile(poses, PosesCsv({{0.0, 0.0}, {2.0, 0.0}, {0.1, 0.1}}));
  std::string err;
  EXPECT_EQ(RunToEnd(D2ctl({"calibrate", "capture", poses, "--out", capture}),
                     Path("capture"), &err),
            3);  // OUT_OF_RANGE
  EXPECT_THAT(err, HasSubstr("1 of 3 poses cannot be reached (nothing "
                             "moved):\n  pose 2 of 3 (line 3, theta = (2, 0) "
                             "rad): OUT_OF_RANGE"));
  EXPECT_FALSE(std::filesystem::exists(capture));
  EXPECT_FALSE(std::filesystem::exists(capture + ".partial"));
  const v1::RobotState end = client_->State().value();
  EXPECT_EQ(end.last_motion_id(), start.last_motion_id());
  EXPECT_EQ(end.measured_joints().theta1_rad(),
            start.measured_joints().theta1_rad());
}

TEST(CapturePosesCsvTest, ReadsSuggestOutputAndListsBadLines) {
  const auto p = ParsePosesCsv(
      "\xEF\xBB\xBF# from d2calib suggest\r\n"
      "x_mm,theta4_rad,y_mm,theta1_rad\r\n"
      "\r\n"
      ",0.25,,-0.5\r\n"
      "1,2,3,4\r\n",
      "poses.csv");
  ASSERT_TRUE(p.ok()) << p.status();
  ASSERT_EQ(p->size(), 2u);
  EXPECT_EQ((*p)[0].index, 1);
  EXPECT_EQ((*p)[0].line, 4);
  EXPECT_EQ((*p)[0].theta1_rad, -0.5);
  EXPECT_EQ((*p)[0].theta4_rad, 0.25);
  EXPECT_EQ((*p)[1].index, 2);
  EXPECT_EQ((*p)[1].line, 5);
  EXPECT_EQ((*p)[1].theta1_rad, 4);

  const auto bad = ParsePosesCsv(
      "theta1_rad,theta4_rad\n0.1,0.2\n0.1,zz\n0.1\n,0.2\nnan,0.2\n",
      "poses.csv");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  const std::string m(bad.status().message());
  EXPECT_THAT(m, HasSubstr("poses.csv: 4 bad lines, nothing read"));
  EXPECT_THAT(m, HasSubstr("line 3: theta4_rad = 'zz' is not a number"));
  EXPECT_THAT(m, HasSubstr("line 4: expected 2 fields, found 1"));
  EXPECT_THAT(m, HasSubstr("line 5: theta1_rad is empty"));
  EXPECT_THAT(m, HasSubstr("line 6: theta1_rad = 'nan' is not finite"));
  EXPECT_THAT(
      std::string(
          ParsePosesCsv("x_mm,theta1_rad\n1,2\n", "p.csv").status().message()),
      HasSubstr("line 1: the header lacks column 'theta4_rad'"));
}

TEST(CaptureCsvTest, RowHasTheTimeInMillisecondsAndEmptyPositions) {
  CapturedPose p;
  p.index = 7;
  p.time = absl::FromUnixSeconds(1772360102) + absl::Microseconds(250400);
  p.theta1_rad = 0.1;
  p.theta4_rad = -0.367604772570;
  EXPECT_EQ(CaptureCsvHeader(), std::string(kCaptureHeader) + "\n");
  EXPECT_EQ(CaptureCsvRow(p),
            "7,2026-03-01T10:15:02.250Z,0.10000000000000001,"
            "-0.36760477257000002,,,\n");
}

}  // namespace
}  // namespace d2delta::client::cli
