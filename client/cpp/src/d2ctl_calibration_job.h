#ifndef D2DELTA_CLIENT_CPP_SRC_D2CTL_CALIBRATION_JOB_H_
#define D2DELTA_CLIENT_CPP_SRC_D2CTL_CALIBRATION_JOB_H_

// Internal to d2ctl: calibration jobs in the server (docs/calibration.md).
//   calibrate fit SAMPLES.csv [options] [--out R.json] [--apply]
//   calibrate jobs | job NAME [--out R.json] | cancel NAME
// `fit` uploads the samples, prints the progress to stderr and the report
// to stdout; exit 0 when the verdict is ok (and, with --apply, the result
// went live), 1 when the job ended otherwise, else the usual error codes.

#include <optional>
#include <string>

#include "CLI/CLI.hpp"
#include "d2delta/client/client.h"

namespace d2delta::client::cli {

/// Registers fit, jobs, job and cancel under the `calibrate` command.
void AddCalibrationJobCommands(CLI::App& calibrate);

/// The exit status of the job command that was parsed, else nullopt.
/// `fit --apply` takes the lease as `holder`.
std::optional<int> RunCalibrationJobCommand(Client& client,
                                            const std::string& holder);

/// Applies the result of job `name` with the client's lease; prints the
/// version. @return the exit status.
int ApplyJobResult(Client& client, const std::string& name);

}  // namespace d2delta::client::cli

#endif  // D2DELTA_CLIENT_CPP_SRC_D2CTL_CALIBRATION_JOB_H_
