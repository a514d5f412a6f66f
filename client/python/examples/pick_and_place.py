#!/usr/bin/python3
"""Pick and place on the simulated robot (docs/operating.md, "Example").

A gripper 10 mm below point o (tool offset (0, -10)), a tray and a conveyor
given as work frames, the grip and release as path-synchronised outputs:

  1. jog up by hand (as an operator would) and teach "home" there; teach
     the pick pose as a TCP position in the tray's frame; run this first
     cycle at a 50 % speed override, as a dry run;
  2. approach above the part in the tray, go down, close the gripper
     (output 0 on) exactly at the end of the descent, lift;
  3. lift, carry it over to the conveyor along a path rounded above the
     drop point, signal the conveyor (output 1 on) where the path passes
     that corner and open the gripper (output 0 off) at the bottom;
  4. return home, and put the override back to 100 %.

It prints each output event with the arc length and time it fired and exits
1 unless every event fired and the TCP ended within 0.2 mm of each target.

    pick_and_place.py [--target HOST:PORT | --start-server]
"""

import argparse
import math
import os
import pathlib
import subprocess
import sys
import tempfile
import time
from typing import Optional

ROOT = pathlib.Path(__file__).resolve().parents[3]
BUILD = pathlib.Path(os.environ.get("D2DELTA_BUILD_DIR", ROOT / "build"))
try:
    import d2delta  # installed (the wheel)
except ImportError:
    sys.path.insert(0, str(BUILD / "python"))  # or staged by the build
    import d2delta  # noqa: E402
from d2delta.v1.motion_service_pb2 import MotionStatus  # noqa: E402

GRIPPER = 0  # digital output of the gripper valve
CONVEYOR_SIGNAL = 1  # "part coming" to the conveyor's PLC
TOLERANCE_MM = 0.2


def fired(status: MotionStatus) -> bool:
    """Prints the motion's output events; True if all of them fired."""
    ok = True
    for e in status.output_events:
        when = (f"{e.fire_offset.ToNanoseconds() * 1e-6:8.1f} ms"
                if e.HasField("fire_offset") else "  NOT FIRED")
        ok &= e.HasField("fire_offset")
        print(f"    output {e.output} -> {int(e.value)} at s = "
              f"{e.arc_length_mm:7.3f} mm: {when}")
    return ok


def tcp_near(robot: d2delta.Robot, frame: Optional[str], x_mm: float,
             y_mm: float) -> bool:
    tcp = robot.state(frame=frame).tcp
    error = math.hypot(tcp.x_mm - x_mm, tcp.y_mm - y_mm)
    print(f"    TCP in {frame or 'robot'}: ({tcp.x_mm:.3f}, {tcp.y_mm:.3f}) "
          f"mm, {error:.3f} mm from the target")
    return error <= TOLERANCE_MM


def run(target: str) -> bool:
    ok = True
    with d2delta.connect(target) as robot:
        # The cell: the gripper's TCP, the tray and the conveyor.
        robot.set_tool_offset(0.0, -10.0)
        robot.set_frame("tray", -22.0, -165.0, 0.2, replace=True)
        robot.set_frame("conveyor", 24.0, -168.0, -0.3, replace=True)
        with robot.lease("pick-and-place"):
            robot.enable()
            print("jog up by hand (0.8 s at half the jog speed), teach home")
            with robot.jog() as jog:  # Cartesian, as d2ctl's
                jog.set(0.0, 0.5)
                time.sleep(0.8)
            result = jog.result  # the JogResponse, once it has ended
            assert result is not None
            print(f"    {result.end_reason}: o at "
                  f"({result.final_tool.x_mm:.3f}, "
                  f"{result.final_tool.y_mm:.3f}) mm")
            robot.teach("home", replace=True)
            robot.set_speed_override(50)  # the first cycle is a dry run
            robot.teach("above-pick", tcp=(0.0, 12.0), frame="tray",
                        replace=True)
            print("approach above the part")
            robot.move_line(point="above-pick", tool_speed_mm_per_s=80)
            print("down, close the gripper at the bottom")
            descent = robot.move_line(0.0, 0.0, frame="tray",
                                      events=[(GRIPPER, True, 12.0)],
                                      tool_speed_mm_per_s=30)
            ok &= fired(descent) and tcp_near(robot, "tray", 0.0, 0.0)
            print("lift")
            robot.move_line(point="above-pick", tool_speed_mm_per_s=30)
            print("carry over the conveyor and down; tell the conveyor while "
                  "passing above the drop point, open at the bottom")
            carry = robot.move_path(
                [(0.0, 12.0), (0.0, 0.0)], blend_mm=6.0, frame="conveyor",
                tool_speed_mm_per_s=80,
                events=[(CONVEYOR_SIGNAL, True, ("waypoint", 0)),
                        (GRIPPER, False, ("waypoint", 1))])
            ok &= fired(carry) and tcp_near(robot, "conveyor", 0.0, 0.0)
            print("home")
            robot.move_joints(point="home")
            robot.set_speed_override(100)  # the server keeps the override
    return ok


def main() -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--target", default="127.0.0.1:50051")
    parser.add_argument("--start-server", action="store_true")
    args = parser.parse_args()
    server = None
    try:
        if args.start_server:
            state = tempfile.mkdtemp(prefix="d2-pick-")
            server = subprocess.Popen(
                [str(BUILD / "bin" / "d2deltad"), "--listen", "127.0.0.1:0",
                 "--state-dir", state], stdout=subprocess.PIPE, text=True)
            assert server.stdout is not None
            args.target = server.stdout.readline().split()[-1]
        ok = run(args.target)
    finally:
        if server is not None:
            server.terminate()
            server.wait(timeout=10)
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
