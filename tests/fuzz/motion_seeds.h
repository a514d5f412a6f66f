#ifndef D2DELTA_TESTS_FUZZ_MOTION_SEEDS_H_
#define D2DELTA_TESTS_FUZZ_MOTION_SEEDS_H_

// Valid motion requests for d2fuzz to mutate. Requests built from nothing
// almost never get a move past validation (a few per thousand calls), and a
// move that runs is where a bad setpoint would come from; a valid request
// with one or two fields made wrong, or merely extreme, reaches the planner
// and the controller far more often.

#include <google/protobuf/message.h>

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "d2delta/v1/types.pb.h"
#include "generator.h"

namespace d2delta::fuzz {

/// Joint angles that put the tool at a point, if it can be reached (the
/// server's own inverse kinematics, so the seeds follow a calibration).
using InverseKinematicsFn =
    std::function<std::optional<v1::JointAngles>(const v1::ToolPoint&)>;

/// The methods there are seeds for ("/d2delta.v1.MotionService/MoveLinear",
/// ...).
std::vector<std::string> SeededMethods();

/// A valid request of `method` (one of SeededMethods()) with the lease
/// `known.lease_id`: random reachable targets near the middle of the
/// workspace, random limits within the defaults, preempting the running
/// motion most of the time. Null for other methods.
std::unique_ptr<google::protobuf::Message> ValidMotionRequest(
    const std::string& method, Generator* gen, const Known& known,
    const InverseKinematicsFn& ik);

}  // namespace d2delta::fuzz

#endif  // D2DELTA_TESTS_FUZZ_MOTION_SEEDS_H_
