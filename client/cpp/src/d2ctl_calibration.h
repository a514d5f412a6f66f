#ifndef D2DELTA_CLIENT_CPP_SRC_D2CTL_CALIBRATION_H_
#define D2DELTA_CLIENT_CPP_SRC_D2CTL_CALIBRATION_H_

// Internal to d2ctl: `calibrate list | apply FILE|--job NAME | rollback
// VERSION`, and the capture and job subcommands (their own files).

#include <optional>
#include <string>

#include "CLI/CLI.hpp"
#include "d2delta/client/client.h"

namespace d2delta::client::cli {

struct CalibrationArgs {
  std::string file;  ///< apply: geometry JSON or a d2calib result
  std::string source;
  std::string job;  ///< apply --job: a server job's result
  int version = 0;
};

struct CalibrationCommands {
  CLI::App* list = nullptr;
  CLI::App* apply = nullptr;
  CLI::App* rollback = nullptr;
};

CalibrationCommands AddCalibrationCommands(CLI::App& app, CalibrationArgs& a);

/// The exit status of the calibrate command that was parsed, or nullopt.
/// Apply and rollback take the lease as `holder` for the call.
std::optional<int> RunCalibrationCommand(Client& client,
                                         const CalibrationCommands& c,
                                         const CalibrationArgs& a,
                                         const std::string& holder);

}  // namespace d2delta::client::cli

#endif  // D2DELTA_CLIENT_CPP_SRC_D2CTL_CALIBRATION_H_
