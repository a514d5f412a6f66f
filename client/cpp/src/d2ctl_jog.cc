#include "d2ctl_jog.h"

#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>
#include <mutex>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "d2ctl_common.h"
#include "d2ctl_interrupt.h"
#include "d2ctl_jog_keys.h"

namespace d2delta::client::cli {
namespace {

namespace v1 = d2delta::v1;

// How often the stream is fed: four times within the default 200 ms
// deadman, so one late message does not stop the robot.
constexpr auto kSendPeriod = std::chrono::milliseconds(50);
// Key hold windows (d2ctl_jog_keys.h).
constexpr int64_t kFirstRepeatNs = 600'000'000;
constexpr int64_t kRepeatNs = 150'000'000;

int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// The terminal in raw mode (no line buffering, no echo; signals stay on)
// while alive.
class RawTerminal {
 public:
  RawTerminal() {
    ok_ = tcgetattr(STDIN_FILENO, &saved_) == 0;
    if (!ok_) return;
    termios raw = saved_;
    raw.c_lflag &= ~static_cast<tcflag_t>(ICANON | ECHO);
    raw.c_cc[VMIN] = 0;
    raw.c_cc[VTIME] = 0;
    ok_ = tcsetattr(STDIN_FILENO, TCSANOW, &raw) == 0;
  }
  ~RawTerminal() {
    if (ok_) tcsetattr(STDIN_FILENO, TCSANOW, &saved_);
  }
  bool ok() const { return ok_; }

 private:
  termios saved_{};
  bool ok_ = false;
};

// Feeds the jog every kSendPeriod with the latest command, from its thread.
class Feeder {
 public:
  explicit Feeder(JogStream* jog) : jog_(jog), thread_([this] { Run(); }) {}
  ~Feeder() {
    done_ = true;
    thread_.join();
  }
  void Set(double a, double b) {
    std::lock_guard<std::mutex> lock(mu_);
    a_ = a;
    b_ = b;
  }
  bool alive() const { return alive_; }

 private:
  void Run() {
    while (!done_) {
      double a, b;
      {
        std::lock_guard<std::mutex> lock(mu_);
        a = a_;
        b = b_;
      }
      if (!jog_->Send(a, b)) {
        alive_ = false;
        return;
      }
      std::this_thread::sleep_for(kSendPeriod);
    }
  }
  JogStream* jog_;
  std::mutex mu_;
  double a_ = 0.0, b_ = 0.0;
  std::atomic<bool> done_{false}, alive_{true};
  std::thread thread_;
};

int PrintResult(const absl::StatusOr<v1::JogResponse>& r) {
  if (!r.ok()) return Fail(r.status());
  if (g_json) {
    PrintJson(*r);
    return 0;
  }
  std::printf(
      "jog ended: %s\nat theta1=%.6f theta4=%.6f rad, tool x=%.4f y=%.4f mm\n",
      r->end_reason().c_str(), r->final_joints().theta1_rad(),
      r->final_joints().theta4_rad(), r->final_tool().x_mm(),
      r->final_tool().y_mm());
  if (r->limit_holds() > 0) {
    std::printf("held at an edge %d time(s), last: %s\n", r->limit_holds(),
                r->last_limit().c_str());
    if (r->has_last_limit_inward()) {
      std::printf(
          "the way out: axis1 %+.3f, axis2 %+.3f (any jog with a "
          "positive component along it)\n",
          r->last_limit_inward().axis1(), r->last_limit_inward().axis2());
    }
  }
  return 0;
}

// The status line: the TCP, and the edge the jog is held at.
void StatusLoop(Client& client, const std::string& frame,
                std::atomic<bool>* done) {
  v1::StreamStateRequest request;
  *request.mutable_interval() = [] {
    google::protobuf::Duration d;
    d.set_nanos(100'000'000);
    return d;
  }();
  request.set_frame(frame);
  std::unique_ptr<StateStream> stream = client.StreamState(request);
  std::thread cancel([&] {
    while (!*done) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    stream->Cancel();
  });
  v1::RobotState s;
  while (stream->Read(&s)) {
    std::printf("\r\x1b[K x=%9.3f y=%9.3f mm  theta1=%8.5f theta4=%8.5f%s%s",
                s.tcp().x_mm(), s.tcp().y_mm(),
                s.measured_joints().theta1_rad(),
                s.measured_joints().theta4_rad(),
                s.jog_limit().empty() ? "" : "  held: ", s.jog_limit().c_str());
    std::fflush(stdout);
  }
  cancel.join();
  (void)stream->Finish();
}

int Interactive(Client& client, JogStream* jog, const JogArgs& a,
                bool cartesian) {
  RawTerminal terminal;
  if (!terminal.ok()) {
    return Fail(absl::InvalidArgumentError(
        "jog: stdin is not a terminal; give --axis1/--axis2 --for S"));
  }
  std::printf(
      "jogging (%s%s): arrows move while held, space stops, 1-9/0 fraction "
      "0.1-1 of the jog speed, q quits\n",
      cartesian ? "cartesian" : "joint: left/right theta1, up/down theta4",
      a.frame.empty() ? "" : absl::StrCat(", frame ", a.frame).c_str());
  std::fflush(stdout);
  std::atomic<bool> quit{false};
  OnInterrupt quit_on_interrupt([&quit] { quit = true; });
  std::atomic<bool> status_done{false};
  std::thread status(
      [&] { StatusLoop(client, cartesian ? a.frame : "", &status_done); });
  Feeder feeder(jog);
  JogKeyDecoder decoder;
  KeyHold left(kFirstRepeatNs, kRepeatNs), right(kFirstRepeatNs, kRepeatNs),
      up(kFirstRepeatNs, kRepeatNs), down(kFirstRepeatNs, kRepeatNs);
  double speed = a.fraction;
  while (!quit && feeder.alive()) {
    pollfd pfd{STDIN_FILENO, POLLIN, 0};
    if (poll(&pfd, 1, 20) > 0) {
      char buf[64];
      const ssize_t n = read(STDIN_FILENO, buf, sizeof(buf));
      if (n == 0) quit = true;  // end of input
      for (ssize_t i = 0; i < n; ++i) {
        const std::optional<JogKeyEvent> e = decoder.Feed(buf[i]);
        if (!e) continue;
        const int64_t now = NowNs();
        switch (e->key) {
          case JogKey::kLeft:
            right.Release();
            left.Press(now);
            break;
          case JogKey::kRight:
            left.Release();
            right.Press(now);
            break;
          case JogKey::kUp:
            down.Release();
            up.Press(now);
            break;
          case JogKey::kDown:
            up.Release();
            down.Press(now);
            break;
          case JogKey::kStop:
            left.Release();
            right.Release();
            up.Release();
            down.Release();
            break;
          case JogKey::kQuit:
            quit = true;
            break;
          case JogKey::kSpeed:
            speed = e->speed_percent / 100.0;
            break;
        }
      }
    }
    const int64_t now = NowNs();
    const double x =
        (right.Held(now) ? speed : 0.0) - (left.Held(now) ? speed : 0.0);
    const double y =
        (up.Held(now) ? speed : 0.0) - (down.Held(now) ? speed : 0.0);
    feeder.Set(x, y);
  }
  feeder.Set(0.0, 0.0);
  status_done = true;
  status.join();
  std::printf("\n");
  return PrintResult(jog->Finish());
}

}  // namespace

JogCommands AddJogCommands(CLI::App& app, JogArgs& a) {
  JogCommands c;
  c.jog = app.add_subcommand(
      "jog",
      "move by hand while keys are held (takes the lease; the robot must be "
      "enabled)");
  c.jog->add_option("mode", a.mode, "joint | cartesian (default)")
      ->check(CLI::IsMember({"joint", "cartesian"}));
  c.jog->add_option("--frame", a.frame, "cartesian axes of this work frame");
  CLI::Option* fraction =
      c.jog
          ->add_option("--fraction", a.fraction,
                       "interactive: speed while a key is held, fraction of "
                       "the jog limit in (0, 1] (default 0.5)")
          ->check(CLI::Range(1e-3, 1.0));
  c.jog
      ->add_option("--speed", a.deprecated_speed_percent,
                   "deprecated (removed in 2.0): percent of the jog limit; "
                   "use --fraction")
      ->check(CLI::Range(1.0, 100.0))
      ->excludes(fraction);
  CLI::Option* a1 = c.jog->add_option(
      "--axis1", a.axis1, "non-interactive: theta1 or x fraction, [-1, 1]");
  CLI::Option* a2 = c.jog->add_option(
      "--axis2", a.axis2, "non-interactive: theta4 or y fraction, [-1, 1]");
  CLI::Option* f = c.jog->add_option(
      "--for", a.for_s, "non-interactive: jog this many seconds, then stop");
  f->check(CLI::Range(0.0, 600.0));
  a1->needs(f);
  a2->needs(f);
  c.override_ = app.add_subcommand(
      "override",
      "speed override of programmed motions, percent (lowering needs no "
      "lease)");
  c.override_->add_option("percent", a.percent, "0..100")
      ->required()
      ->check(CLI::Range(0.0, 100.0));
  return c;
}

std::optional<int> RunJogCommand(Client& client, const JogCommands& c,
                                 const JogArgs& a, const std::string& holder) {
  if (c.override_->parsed()) {
    v1::SetSpeedOverrideRequest request;
    request.set_speed_override_percent(a.percent);
    return Show(client.SetSpeedOverride(request),
                [](const v1::SetSpeedOverrideResponse& r) {
                  std::printf("speed override: %g %%\n",
                              r.speed_override_percent());
                  return 0;
                });
  }
  if (!c.jog->parsed()) return std::nullopt;
  JogArgs args = a;
  if (a.deprecated_speed_percent) {
    args.fraction = *a.deprecated_speed_percent / 100.0;
    std::fprintf(stderr,
                 "d2ctl jog: --speed %g is deprecated (--speed is a tool "
                 "speed in mm/s everywhere else) and goes in 2.0: use "
                 "--fraction %g\n",
                 *a.deprecated_speed_percent, args.fraction);
  }
  absl::StatusOr<std::unique_ptr<Lease>> lease = client.TakeLease(holder);
  if (!lease.ok()) return Fail(lease.status());
  const bool cartesian = a.mode == "cartesian";
  if (!cartesian && !a.frame.empty()) {
    return Fail(absl::InvalidArgumentError("jog: --frame is for cartesian"));
  }
  const v1::JogMode mode =
      cartesian ? v1::JOG_MODE_CARTESIAN : v1::JOG_MODE_JOINT;
  if (!a.for_s) {
    std::unique_ptr<JogStream> jog = client.Jog(mode, a.frame, 0.0, 0.0);
    return Interactive(client, jog.get(), args, cartesian);
  }
  // Non-interactive: the fractions for the given time, then brake to rest.
  std::unique_ptr<JogStream> jog =
      client.Jog(mode, a.frame, a.axis1.value_or(0.0), a.axis2.value_or(0.0));
  std::atomic<bool> quit{false};
  OnInterrupt quit_on_interrupt([&quit] { quit = true; });
  const auto end =
      std::chrono::steady_clock::now() +
      std::chrono::nanoseconds(static_cast<int64_t>(*a.for_s * 1e9));
  while (!quit && std::chrono::steady_clock::now() < end &&
         jog->Send(a.axis1.value_or(0.0), a.axis2.value_or(0.0))) {
    std::this_thread::sleep_for(kSendPeriod);
  }
  return PrintResult(jog->Finish());
}

}  // namespace d2delta::client::cli
