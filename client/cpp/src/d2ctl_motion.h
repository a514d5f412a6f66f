#ifndef D2DELTA_CLIENT_CPP_SRC_D2CTL_MOTION_H_
#define D2DELTA_CLIENT_CPP_SRC_D2CTL_MOTION_H_

// Internal to d2ctl: the motion commands (enable, disable, reset-faults,
// move, plan, stop, watch, record; docs/api.md "d2ctl motion commands").

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "CLI/CLI.hpp"
#include "absl/time/time.h"
#include "d2delta/client/client.h"

namespace d2delta::client::cli {

/// "d2ctl@HOSTNAME".
std::string DefaultHolder();

/// Values of the motion commands (one set: one command runs).
struct MotionArgs {
  std::string holder = DefaultHolder();
  absl::Duration timeout;
  double a = 0.0, b = 0.0;  // joint or tool target, circle centre
  std::string point;        // joints/line --point: a taught point
  std::string frame;        // line/circle/path/watch --frame: a work frame
  std::vector<std::string> events;  // move line/circle/path --event
  std::optional<double> speed_mm_per_s, joint_speed_rad_per_s;
  bool preempt = false;
  std::optional<double> radius_mm, start_angle_rad, turns, sweep_rad;
  std::vector<double> path_mm;
  double blend_mm = 0.0;
  std::string csv;
  std::vector<double> from_rad;
  double sample_interval_ms = 10.0;
  int category = 2;
  int interval_ms = 100;
  int count = 0;
  uint64_t motion_id = 0;
};

/// The shapes, under `move` and under `plan`.
struct ShapeCommands {
  CLI::App* joints = nullptr;
  CLI::App* line = nullptr;
  CLI::App* circle = nullptr;
  CLI::App* path = nullptr;
  /// The first number of the joints and line targets (unset with --point).
  CLI::Option* joints_target = nullptr;
  CLI::Option* line_target = nullptr;
};

struct MotionCommands {
  CLI::App* enable = nullptr;
  CLI::App* disable = nullptr;
  CLI::App* reset_faults = nullptr;
  CLI::App* stop = nullptr;
  CLI::App* cancel = nullptr;
  CLI::App* motions = nullptr;
  CLI::App* watch = nullptr;
  CLI::App* record = nullptr;
  CLI::App* move = nullptr;
  CLI::App* plan = nullptr;
  ShapeCommands move_shapes, plan_shapes;
  /// Commands that stop or cancel on Ctrl-C.
  bool Interruptible() const { return move->parsed() || watch->parsed(); }
};

/// Registers the motion subcommands on `app`, writing into `m`.
MotionCommands AddMotionCommands(CLI::App& app, MotionArgs& m);

/// SIGINT (Ctrl-C) is blocked in every thread so that the interrupt
/// watcher alone takes it. Call before any thread exists.
void BlockInterrupts();

/// The exit status of the motion command that was parsed, or nullopt.
std::optional<int> RunMotionCommand(Client& client, const MotionCommands& c,
                                    const MotionArgs& m);

}  // namespace d2delta::client::cli

#endif  // D2DELTA_CLIENT_CPP_SRC_D2CTL_MOTION_H_
