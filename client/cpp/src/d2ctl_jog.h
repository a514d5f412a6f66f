#ifndef D2DELTA_CLIENT_CPP_SRC_D2CTL_JOG_H_
#define D2DELTA_CLIENT_CPP_SRC_D2CTL_JOG_H_

// Internal to d2ctl: `jog` (interactive in a terminal, or for a given time
// with fixed fractions) and `override PERCENT` (docs/operating.md).

#include <optional>
#include <string>

#include "CLI/CLI.hpp"
#include "d2delta/client/client.h"

namespace d2delta::client::cli {

struct JogArgs {
  std::string mode = "cartesian";  ///< joint | cartesian
  std::string frame;
  /// Interactive: the speed while a key is held, as a fraction of the jog
  /// limit, (0, 1].
  double fraction = 0.5;
  /// Deprecated spelling of `fraction` in percent (--speed; every other
  /// --speed is a tool speed in mm/s). Removed in 2.0 (docs/releasing.md).
  std::optional<double> deprecated_speed_percent;
  std::optional<double> axis1, axis2, for_s;
  double percent = 100.0;  ///< override
};

struct JogCommands {
  CLI::App* jog = nullptr;
  CLI::App* override_ = nullptr;
  /// Ctrl-C ends the jog (braking to rest).
  bool Interruptible() const { return jog->parsed(); }
};

JogCommands AddJogCommands(CLI::App& app, JogArgs& a);

/// The exit status of the command that was parsed, or nullopt.
std::optional<int> RunJogCommand(Client& client, const JogCommands& c,
                                 const JogArgs& a, const std::string& holder);

}  // namespace d2delta::client::cli

#endif  // D2DELTA_CLIENT_CPP_SRC_D2CTL_JOG_H_
