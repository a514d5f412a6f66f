#ifndef D2DELTA_CLIENT_CPP_SRC_D2CTL_CELL_H_
#define D2DELTA_CLIENT_CPP_SRC_D2CTL_CELL_H_

// Internal to d2ctl: the cell commands (CellService): taught points
// (`point save|list|show|rename|delete`), work frames (`frame
// set|list|delete`) and the tool offset (`tool show|set`).

#include <optional>
#include <string>
#include <vector>

#include "CLI/CLI.hpp"
#include "d2delta/client/client.h"

namespace d2delta::client::cli {

/// Values of the cell commands (one set: one command runs).
struct CellArgs {
  std::string name, new_name;
  std::vector<double> joints_rad;  ///< point save --joints T1 T4
  std::vector<double> tcp_mm;      ///< point save --tcp X Y
  std::string frame;               ///< point save --frame F
  bool replace = false;
  double x_mm = 0.0, y_mm = 0.0, rotation_rad = 0.0;
};

struct CellCommands {
  CLI::App* point_save = nullptr;
  CLI::App* point_list = nullptr;
  CLI::App* point_show = nullptr;
  CLI::App* point_rename = nullptr;
  CLI::App* point_delete = nullptr;
  CLI::App* frame_set = nullptr;
  CLI::App* frame_list = nullptr;
  CLI::App* frame_delete = nullptr;
  CLI::App* tool_show = nullptr;
  CLI::App* tool_set = nullptr;
};

/// Registers `point`, `frame` and `tool` on `app`, writing into `a`.
CellCommands AddCellCommands(CLI::App& app, CellArgs& a);

/// The exit status of the cell command that was parsed, or nullopt.
std::optional<int> RunCellCommand(Client& client, const CellCommands& c,
                                  const CellArgs& a);

}  // namespace d2delta::client::cli

#endif  // D2DELTA_CLIENT_CPP_SRC_D2CTL_CELL_H_
