#include "motion_seeds.h"

#include <utility>

#include "d2delta/v1/motion_service.pb.h"

namespace d2delta::fuzz {
namespace {

constexpr char kService[] = "/d2delta.v1.MotionService/";

// Around the paper's circle (centre (0, -155) mm): reachable with room to
// spare for the default geometry and for any calibration near it.
v1::ToolPoint Point(Generator* gen) {
  v1::ToolPoint p;
  p.set_x_mm(gen->Real(-35.0, 35.0));
  p.set_y_mm(gen->Real(-185.0, -125.0));
  return p;
}

// Some limits set, each below its default (docs/motion.md) or near zero.
v1::MotionLimits Limits(Generator* gen) {
  v1::MotionLimits l;
  if (gen->Chance(0.5)) l.set_tool_speed_mm_per_s(gen->Real(1.0, 300.0));
  if (gen->Chance(0.3)) {
    l.set_tool_acceleration_mm_per_s2(gen->Real(10.0, 3000.0));
  }
  if (gen->Chance(0.2)) l.set_tool_jerk_mm_per_s3(gen->Real(100.0, 50000.0));
  if (gen->Chance(0.3)) l.set_joint_velocity_rad_per_s(gen->Real(0.05, 3.0));
  if (gen->Chance(0.2)) {
    l.set_joint_acceleration_rad_per_s2(gen->Real(0.5, 30.0));
  }
  if (gen->Chance(0.1)) l.set_joint_jerk_rad_per_s3(gen->Real(5.0, 500.0));
  return l;
}

v1::LinearMove Linear(Generator* gen) {
  v1::LinearMove m;
  *m.mutable_target() = Point(gen);
  return m;
}

v1::ArcMove Arc(Generator* gen) {
  v1::ArcMove m;
  *m.mutable_center() = Point(gen);
  if (gen->Chance(0.5)) {
    m.set_turns(gen->Real(0.1, 2.0));
  } else {
    m.set_sweep_rad(gen->Real(-6.3, 6.3));
  }
  // Small radii keep most arcs inside the workspace.
  if (gen->Chance(0.7)) m.set_radius_mm(gen->Real(1.0, 15.0));
  if (gen->Chance(0.3)) m.set_start_angle_rad(gen->Real(-3.2, 3.2));
  return m;
}

v1::PathMove Path(Generator* gen) {
  v1::PathMove m;
  const int n = gen->Uniform(2, 8);
  for (int i = 0; i < n; ++i) *m.add_waypoints() = Point(gen);
  if (gen->Chance(0.6)) m.set_blend_mm(gen->Real(0.0, 8.0));
  return m;
}

template <typename Request>
std::unique_ptr<Request> Start(Generator* gen, const Known& known) {
  auto r = std::make_unique<Request>();
  r->set_lease_id(known.lease_id);
  r->set_preempt(gen->Chance(0.8));
  if (gen->Chance(0.6)) *r->mutable_limits() = Limits(gen);
  return r;
}

}  // namespace

std::vector<std::string> SeededMethods() {
  std::vector<std::string> out;
  for (const char* name :
       {"MoveJoints", "MoveLinear", "MoveArc", "MovePath", "PlanMotion"}) {
    out.push_back(std::string(kService) + name);
  }
  return out;
}

std::unique_ptr<google::protobuf::Message> ValidMotionRequest(
    const std::string& method, Generator* gen, const Known& known,
    const InverseKinematicsFn& ik) {
  if (method.rfind(kService, 0) != 0) return nullptr;
  const std::string name = method.substr(sizeof(kService) - 1);
  if (name == "MoveJoints") {
    auto r = Start<v1::MoveJointsRequest>(gen, known);
    if (std::optional<v1::JointAngles> q = ik(Point(gen))) {
      *r->mutable_move()->mutable_target() = *q;
    }
    return r;
  }
  if (name == "MoveLinear") {
    auto r = Start<v1::MoveLinearRequest>(gen, known);
    *r->mutable_move() = Linear(gen);
    return r;
  }
  if (name == "MoveArc") {
    auto r = Start<v1::MoveArcRequest>(gen, known);
    *r->mutable_move() = Arc(gen);
    return r;
  }
  if (name == "MovePath") {
    auto r = Start<v1::MovePathRequest>(gen, known);
    *r->mutable_move() = Path(gen);
    return r;
  }
  if (name == "PlanMotion") {
    auto r = std::make_unique<v1::PlanMotionRequest>();
    switch (gen->Uniform(0, 2)) {
      case 0:
        *r->mutable_linear() = Linear(gen);
        break;
      case 1:
        *r->mutable_arc() = Arc(gen);
        break;
      default:
        *r->mutable_path() = Path(gen);
    }
    if (gen->Chance(0.6)) *r->mutable_limits() = Limits(gen);
    return r;
  }
  return nullptr;
}

}  // namespace d2delta::fuzz
