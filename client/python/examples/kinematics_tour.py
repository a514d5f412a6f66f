#!/usr/bin/env python3
"""A tour of the d2delta Python client.

    ./scripts/run.sh &                      # a server on 127.0.0.1:50051
    PYTHONPATH=build/python /usr/bin/python3 client/python/examples/kinematics_tour.py

Units are mm and rad; batch calls take and return numpy arrays.
"""

import math
import sys

import numpy as np

import d2delta
from d2delta.v1 import types_pb2 as types


def main(target: str) -> None:
    with d2delta.connect(target) as robot:
        info = robot.info()
        g = info.geometry
        print(f"server {info.build.version}, geometry from {info.geometry_source}:"
              f" L1={g.l1_mm} L2={g.l2_mm} L5-L6={g.l5_mm - g.l6_mm:.3f} mm")

        pose = robot.fk(0.2, -0.1)
        print(f"FK(0.2, -0.1) -> o = ({pose.tool.x_mm:.6f}, {pose.tool.y_mm:.6f}) mm")

        q = robot.ik(10, -150)
        print(f"IK(10, -150) -> theta = ({q.theta1_rad:.9f}, {q.theta4_rad:.9f}) rad")
        for s in robot.ik_all(10, -150):
            mode = (types.ElbowMode.Name(s.working_mode.left)[11:].lower() + "/" +
                    types.ElbowMode.Name(s.working_mode.right)[11:].lower())
            print(f"  {mode:8s} ({s.joints.theta1_rad:+.6f}, {s.joints.theta4_rad:+.6f})"
                  f" {'within limits' if s.within_limits else 'beyond limits'}")

        try:
            robot.ik(0, -300)
        except d2delta.BeyondReachError as err:  # a d2delta.D2DeltaError
            print(f"IK(0, -300) -> {err.code.name} ({err.reason}): {err.message}")

        # The paper's experiment path: a 20 mm circle about (0, -155).
        circle = robot.check_arc((0, -155), 20, 0.0, 4 * math.pi)
        print(f"two turns of the 20 mm circle: {'inside' if circle.inside else 'NOT inside'}")
        angles = np.linspace(0.0, 2 * math.pi, 360, endpoint=False)
        t1, t4, statuses = robot.batch_ik(20 * np.cos(angles),
                                          -155 + 20 * np.sin(angles))
        print(f"batch IK of 360 circle points: theta1 in [{t1.min():.4f}, {t1.max():.4f}] rad,"
              f" all OK: {bool((statuses == types.POINT_STATUS_OK).all())}")

        corners = {c.name: c.tool for c in robot.workspace_extremes()}
        print("extremes: " + ", ".join(
            f"{n} ({p.x_mm:.1f}, {p.y_mm:.1f})" for n, p in sorted(corners.items())))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "127.0.0.1:50051")
