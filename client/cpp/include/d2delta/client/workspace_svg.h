#ifndef D2DELTA_CLIENT_WORKSPACE_SVG_H_
#define D2DELTA_CLIENT_WORKSPACE_SVG_H_

/// @file
/// A picture of the workspace as SVG: cells shaded by the tool Jacobian's
/// condition number, the boundary, the paper's four extremes labelled, the
/// base and the robot drawn at one pose, a scale bar and a legend.

#include <string>

#include "d2delta/v1/kinematics_service.pb.h"
#include "d2delta/v1/robot_service.pb.h"
#include "d2delta/v1/workspace_service.pb.h"

namespace d2delta::client {

struct WorkspacePicture {
  v1::GetRobotInfoResponse info;
  v1::GetWorkspaceBoundaryResponse boundary;
  v1::GetWorkspaceExtremesResponse extremes;
  v1::SampleWorkspaceGridResponse grid;
  /// The pose to draw (a ForwardKinematics configuration).
  v1::Configuration pose;
};

/// Renders the picture; 1 mm = `px_per_mm` pixels.
std::string RenderWorkspaceSvg(const WorkspacePicture& picture,
                               double px_per_mm = 3.0);

}  // namespace d2delta::client

#endif  // D2DELTA_CLIENT_WORKSPACE_SVG_H_
