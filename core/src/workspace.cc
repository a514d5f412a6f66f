#include "d2delta/core/workspace.h"

#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "arm_math.h"
#include "d2delta/core/kinematics.h"
#include "format.h"

namespace d2delta::core {
namespace {

using internal::Num;

Reachability Fail(Reachability r, ReachFailure failure, double excess,
                  const char* unit, std::string message) {
  r.reachable = false;
  r.failure = failure;
  r.excess = excess;
  r.excess_unit = unit;
  r.message = std::move(message);
  return r;
}

// Reach failure of one arm, or kNone.
ReachFailure ArmReach(const internal::CircleIntersection& c, bool left) {
  if (c.meets) return ReachFailure::kNone;
  if (c.too_far_mm > 0.0) {
    return left ? ReachFailure::kLeftBeyondReach
                : ReachFailure::kRightBeyondReach;
  }
  return left ? ReachFailure::kLeftTooClose : ReachFailure::kRightTooClose;
}

}  // namespace

const char* ToString(ReachFailure f) {
  switch (f) {
    case ReachFailure::kNone:
      return "reachable";
    case ReachFailure::kLeftBeyondReach:
      return "beyond the left arm's reach";
    case ReachFailure::kLeftTooClose:
      return "too close to the left pivot";
    case ReachFailure::kRightBeyondReach:
      return "beyond the right arm's reach";
    case ReachFailure::kRightTooClose:
      return "too close to the right pivot";
    case ReachFailure::kJointLimit:
      return "beyond a joint limit";
    case ReachFailure::kAssemblyMode:
      return "only in the other assembly mode";
    case ReachFailure::kType1Margin:
      return "within the Type-1 singularity margin";
    case ReachFailure::kType2Margin:
      return "within the Type-2 singularity margin";
  }
  return "unknown";
}

absl::StatusOr<Reachability> CheckReachability(
    const RobotGeometry& g, ToolPoint tool, const SingularityMargins& margins) {
  if (absl::Status s = margins.Validate(); !s.ok()) return s;
  if (absl::Status s = CheckFinite("x_mm", tool.x_mm); !s.ok()) return s;
  if (absl::Status s = CheckFinite("y_mm", tool.y_mm); !s.ok()) return s;
  Reachability r;
  const internal::CircleIntersection left = internal::LeftArmCircles(g, tool);
  const internal::CircleIntersection right = internal::RightArmCircles(g, tool);
  for (const auto* arm : {&left, &right}) {
    const ReachFailure f = ArmReach(*arm, arm == &left);
    if (f == ReachFailure::kNone) continue;
    // The kinematics builds the one message for reach failures.
    absl::StatusOr<JointAngles> ik =
        InverseKinematics(g, tool, g.working_mode());
    const double excess =
        arm->too_far_mm > 0.0 ? arm->too_far_mm : arm->too_close_mm;
    return Fail(r, f, excess, "mm", std::string(ik.status().message()));
  }
  const WorkingMode mode = g.working_mode();
  const Point2Mm f = internal::LeftElbowOf(left, mode.left);
  const Point2Mm c = internal::RightElbowOf(right, mode.right);
  r.has_solution = true;
  r.joints = internal::JointsFromElbows(g, f, c);
  const Configuration pose = ConfigurationOf(g, r.joints, tool);
  r.singularity = MeasureSingularity(g, pose, margins);

  if (absl::Status s = CheckJointLimits(g, r.joints); !s.ok()) {
    const JointLimits& lim = g.limits();
    const double excess =
        std::fmax(std::fmax(lim.theta1_min_rad - r.joints.theta1_rad,
                            r.joints.theta1_rad - lim.theta1_max_rad),
                  std::fmax(lim.theta4_min_rad - r.joints.theta4_rad,
                            r.joints.theta4_rad - lim.theta4_max_rad));
    return Fail(r, ReachFailure::kJointLimit, excess, "rad",
                std::string(s.message()));
  }
  if (pose.assembly_mode != g.assembly_mode()) {
    return Fail(r, ReachFailure::kAssemblyMode, 0.0, "rad",
                absl::StrCat("reachable only in assembly mode ",
                             ToString(pose.assembly_mode), " (configured: ",
                             ToString(g.assembly_mode()), ")"));
  }
  const SingularityMeasures& m = r.singularity;
  if (m.type1_rad() < margins.type1_rad) {
    const bool is_left = m.type1_left_rad <= m.type1_right_rad;
    return Fail(
        r, ReachFailure::kType1Margin, margins.type1_rad - m.type1_rad(), "rad",
        absl::StrCat(is_left ? "left" : "right", " arm is ", Num(m.type1_rad()),
                     " rad from collinear with its distal link, "
                     "inside the Type-1 margin ",
                     Num(margins.type1_rad), " rad"));
  }
  if (m.type2_rad < margins.type2_rad) {
    return Fail(r, ReachFailure::kType2Margin, margins.type2_rad - m.type2_rad,
                "rad",
                absl::StrCat("distal links are ", Num(m.type2_rad),
                             " rad from collinear, inside the Type-2 margin ",
                             Num(margins.type2_rad), " rad"));
  }
  r.reachable = true;
  r.message = "reachable";
  return r;
}

std::array<CornerExtreme, 4> CornerExtremes(const RobotGeometry& g) {
  const JointLimits& l = g.limits();
  std::array<CornerExtreme, 4> out = {{
      {"A",
       "both arms at their clockwise limit",
       {l.theta1_max_rad, l.theta4_max_rad},
       false,
       {}},
      {"B",
       "both arms at their counter-clockwise limit",
       {l.theta1_min_rad, l.theta4_min_rad},
       false,
       {}},
      {"C",
       "left arm clockwise, right arm counter-clockwise",
       {l.theta1_max_rad, l.theta4_min_rad},
       false,
       {}},
      {"D",
       "left arm counter-clockwise, right arm clockwise",
       {l.theta1_min_rad, l.theta4_max_rad},
       false,
       {}},
  }};
  for (CornerExtreme& c : out) {
    absl::StatusOr<Configuration> pose = ForwardKinematics(g, c.joints);
    c.assembles = pose.ok();
    if (pose.ok()) c.tool = pose->tool;
  }
  return out;
}

absl::StatusOr<WorkspaceGrid> SampleWorkspaceGrid(
    const RobotGeometry& g, const RectangleMm& region, double cell_mm,
    const SingularityMargins& margins, int max_cells) {
  if (absl::Status s = margins.Validate(); !s.ok()) return s;
  for (const auto& [field, value] :
       {std::pair<const char*, double>{"x_min_mm", region.x_min_mm},
        {"x_max_mm", region.x_max_mm},
        {"y_min_mm", region.y_min_mm},
        {"y_max_mm", region.y_max_mm},
        {"cell_mm", cell_mm}}) {
    if (absl::Status s = CheckFinite(field, value); !s.ok()) return s;
  }
  if (!(region.x_max_mm > region.x_min_mm) ||
      !(region.y_max_mm > region.y_min_mm)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "region [", Num(region.x_min_mm), ", ", Num(region.x_max_mm), "] x [",
        Num(region.y_min_mm), ", ", Num(region.y_max_mm),
        "] is empty: each max must exceed its min"));
  }
  if (!(cell_mm > 0.0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("cell_mm = ", Num(cell_mm), " must be > 0"));
  }
  const double cols = std::ceil(region.width_mm() / cell_mm);
  const double rows = std::ceil(region.height_mm() / cell_mm);
  if (cols * rows > max_cells) {
    return absl::InvalidArgumentError(
        absl::StrCat("cell_mm = ", Num(cell_mm), " gives ", Num(cols), " x ",
                     Num(rows), " cells, more than the limit of ", max_cells));
  }
  WorkspaceGrid grid;
  grid.region = region;
  grid.cell_mm = cell_mm;
  grid.columns = static_cast<int>(cols);
  grid.rows = static_cast<int>(rows);
  grid.cells.reserve(static_cast<size_t>(grid.columns) * grid.rows);
  for (int row = 0; row < grid.rows; ++row) {
    for (int col = 0; col < grid.columns; ++col) {
      GridCell cell;
      cell.center = {region.x_min_mm + (col + 0.5) * cell_mm,
                     region.y_min_mm + (row + 0.5) * cell_mm};
      absl::StatusOr<Reachability> r =
          CheckReachability(g, cell.center, margins);
      cell.reachable = r->reachable;
      cell.failure = r->failure;
      if (r->has_solution) {
        cell.condition_number = r->singularity.condition_number;
        cell.type1_rad = r->singularity.type1_rad();
        cell.type2_rad = r->singularity.type2_rad;
      } else {
        cell.condition_number = std::numeric_limits<double>::infinity();
      }
      grid.reachable_cells += cell.reachable ? 1 : 0;
      grid.cells.push_back(cell);
    }
  }
  return grid;
}

}  // namespace d2delta::core
