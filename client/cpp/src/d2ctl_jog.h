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
  double speed_percent = 50.0;  ///< of the jog limit, interactive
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
