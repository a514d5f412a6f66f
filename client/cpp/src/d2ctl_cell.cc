#include "d2ctl_cell.h"

#include <cmath>
#include <cstdio>

#include "absl/strings/str_format.h"
#include "absl/time/time.h"
#include "d2ctl_common.h"

namespace d2delta::client::cli {
namespace {

namespace v1 = d2delta::v1;

std::string TimeText(const google::protobuf::Timestamp& t) {
  const absl::Time time =
      absl::FromUnixSeconds(t.seconds()) + absl::Nanoseconds(t.nanos());
  return absl::FormatTime("%Y-%m-%dT%H:%M:%E3SZ", time, absl::UTCTimeZone());
}

void PrintPoint(const v1::TaughtPoint& p) {
  absl::PrintF("%-16s theta=(%.9f, %.9f) rad  o=(%.4f, %.4f) mm  taught %s\n",
               p.point_id(), p.joints().theta1_rad(), p.joints().theta4_rad(),
               p.tool().x_mm(), p.tool().y_mm(), TimeText(p.create_time()));
}

void PrintPointDetail(const v1::TaughtPoint& p) {
  absl::PrintF("point %s\n", p.point_id());
  absl::PrintF("  joints: theta1 = %.12f rad, theta4 = %.12f rad\n",
               p.joints().theta1_rad(), p.joints().theta4_rad());
  absl::PrintF("  o = (%.6f, %.6f) mm (robot frame, FK when taught)\n",
               p.tool().x_mm(), p.tool().y_mm());
  absl::PrintF("  taught %s\n", TimeText(p.create_time()));
}

void PrintFrame(const v1::WorkFrame& f) {
  absl::PrintF("%-16s origin=(%.4f, %.4f) mm  rotation=%.9f rad (%.4f deg)\n",
               f.frame_id(), f.x_mm(), f.y_mm(), f.rotation_rad(),
               f.rotation_rad() * 180.0 / M_PI);
}

void PrintTool(const v1::ToolOffset& t) {
  absl::PrintF("tool offset (%.4f, %.4f) mm (TCP relative to o, robot frame)\n",
               t.x_mm(), t.y_mm());
}

}  // namespace

CellCommands AddCellCommands(CLI::App& app, CellArgs& a) {
  CellCommands c;
  CLI::App* point = app.add_subcommand(
      "point", "taught points: save, list, show, rename, delete");
  point->require_subcommand(1);
  c.point_save = point->add_subcommand(
      "save", "store a pose: the current one, --joints or --tcp");
  c.point_save->add_option("name", a.name, "a-z 0-9 - _, a letter first")
      ->required();
  CLI::Option* joints =
      c.point_save->add_option("--joints", a.joints_rad, "T1 T4, rad")
          ->expected(2);
  CLI::Option* tcp =
      c.point_save
          ->add_option("--tcp", a.tcp_mm, "X Y of the TCP, mm (through the IK)")
          ->expected(2)
          ->excludes(joints);
  c.point_save
      ->add_option("--frame", a.frame,
                   "work frame of --tcp (default: the robot frame)")
      ->needs(tcp);
  c.point_save->add_flag("--replace", a.replace,
                         "overwrite a point of that name");
  c.point_list = point->add_subcommand("list", "every taught point");
  c.point_show = point->add_subcommand("show", "one taught point");
  c.point_show->add_option("name", a.name)->required();
  c.point_rename = point->add_subcommand("rename", "rename a taught point");
  c.point_rename->add_option("old", a.name)->required();
  c.point_rename->add_option("new", a.new_name)->required();
  c.point_delete = point->add_subcommand("delete", "delete a taught point");
  c.point_delete->add_option("name", a.name)->required();

  CLI::App* frame =
      app.add_subcommand("frame", "work frames: set, list, delete");
  frame->require_subcommand(1);
  c.frame_set = frame->add_subcommand(
      "set", "create a work frame: origin X Y in the robot frame, rotation");
  c.frame_set->add_option("name", a.name, "a-z 0-9 - _, a letter first")
      ->required();
  c.frame_set->add_option("x", a.x_mm, "origin, mm")->required();
  c.frame_set->add_option("y", a.y_mm, "origin, mm")->required();
  c.frame_set->add_option("rotation", a.rotation_rad,
                          "of its x axis from the robot's +x, CCW, rad "
                          "(default 0)");
  c.frame_set->add_flag("--replace", a.replace,
                        "overwrite a frame of that name (not while moving)");
  c.frame_list = frame->add_subcommand("list", "every work frame");
  c.frame_delete = frame->add_subcommand("delete", "delete a work frame");
  c.frame_delete->add_option("name", a.name)->required();

  CLI::App* tool =
      app.add_subcommand("tool", "tool offset: the TCP relative to o");
  tool->require_subcommand(1);
  c.tool_show = tool->add_subcommand("show", "the tool offset");
  c.tool_set = tool->add_subcommand(
      "set", "set the tool offset X Y, mm, robot frame (not while moving)");
  c.tool_set->add_option("x", a.x_mm, "mm")->required();
  c.tool_set->add_option("y", a.y_mm, "mm")->required();
  // --json after the command (`d2ctl point list --json`) is the global
  // option, which every command takes anywhere (d2ctl_main.cc).
  return c;
}

std::optional<int> RunCellCommand(Client& client, const CellCommands& c,
                                  const CellArgs& a) {
  if (c.point_save->parsed()) {
    v1::CreateTaughtPointRequest request;
    request.set_point_id(a.name);
    request.set_replace(a.replace);
    if (!a.joints_rad.empty()) {
      request.mutable_joints()->set_theta1_rad(a.joints_rad[0]);
      request.mutable_joints()->set_theta4_rad(a.joints_rad[1]);
    } else if (!a.tcp_mm.empty()) {
      request.mutable_tcp()->set_x_mm(a.tcp_mm[0]);
      request.mutable_tcp()->set_y_mm(a.tcp_mm[1]);
      request.set_frame(a.frame);
    }
    return Show(client.CreateTaughtPoint(request),
                [](const v1::CreateTaughtPointResponse& r) {
                  PrintPoint(r.point());
                  return 0;
                });
  }
  if (c.point_list->parsed()) {
    return Show(client.ListTaughtPoints(),
                [](const v1::ListTaughtPointsResponse& r) {
                  if (r.points_size() == 0) std::printf("no taught points\n");
                  for (const v1::TaughtPoint& p : r.points()) PrintPoint(p);
                  return 0;
                });
  }
  if (c.point_show->parsed()) {
    v1::GetTaughtPointRequest request;
    request.set_point_id(a.name);
    return Show(client.GetTaughtPoint(request),
                [](const v1::GetTaughtPointResponse& r) {
                  PrintPointDetail(r.point());
                  return 0;
                });
  }
  if (c.point_rename->parsed()) {
    v1::RenameTaughtPointRequest request;
    request.set_point_id(a.name);
    request.set_new_point_id(a.new_name);
    return Show(client.RenameTaughtPoint(request),
                [](const v1::RenameTaughtPointResponse& r) {
                  PrintPoint(r.point());
                  return 0;
                });
  }
  if (c.point_delete->parsed()) {
    v1::DeleteTaughtPointRequest request;
    request.set_point_id(a.name);
    return Show(client.DeleteTaughtPoint(request),
                [&a](const v1::DeleteTaughtPointResponse&) {
                  absl::PrintF("deleted point %s\n", a.name);
                  return 0;
                });
  }
  if (c.frame_set->parsed()) {
    v1::CreateWorkFrameRequest request;
    request.mutable_frame()->set_frame_id(a.name);
    request.mutable_frame()->set_x_mm(a.x_mm);
    request.mutable_frame()->set_y_mm(a.y_mm);
    request.mutable_frame()->set_rotation_rad(a.rotation_rad);
    request.set_replace(a.replace);
    return Show(client.CreateWorkFrame(request),
                [](const v1::CreateWorkFrameResponse& r) {
                  PrintFrame(r.frame());
                  return 0;
                });
  }
  if (c.frame_list->parsed()) {
    return Show(client.ListWorkFrames(),
                [](const v1::ListWorkFramesResponse& r) {
                  if (r.frames_size() == 0) std::printf("no work frames\n");
                  for (const v1::WorkFrame& f : r.frames()) PrintFrame(f);
                  return 0;
                });
  }
  if (c.frame_delete->parsed()) {
    v1::DeleteWorkFrameRequest request;
    request.set_frame_id(a.name);
    return Show(client.DeleteWorkFrame(request),
                [&a](const v1::DeleteWorkFrameResponse&) {
                  absl::PrintF("deleted frame %s\n", a.name);
                  return 0;
                });
  }
  if (c.tool_show->parsed()) {
    return Show(client.GetToolOffset(), [](const v1::GetToolOffsetResponse& r) {
      PrintTool(r.tool_offset());
      return 0;
    });
  }
  if (c.tool_set->parsed()) {
    v1::UpdateToolOffsetRequest request;
    request.mutable_tool_offset()->set_x_mm(a.x_mm);
    request.mutable_tool_offset()->set_y_mm(a.y_mm);
    return Show(client.UpdateToolOffset(request),
                [](const v1::UpdateToolOffsetResponse& r) {
                  PrintTool(r.tool_offset());
                  return 0;
                });
  }
  return std::nullopt;
}

}  // namespace d2delta::client::cli
