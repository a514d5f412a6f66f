"""Python client of d2deltad, the D2 robot motion-control server.

    import d2delta
    with d2delta.connect("127.0.0.1:50051") as robot:
        pose = robot.fk(0.2, -0.1)          # d2delta.v1.Configuration
        print(pose.tool.x_mm, pose.tool.y_mm)
        q = robot.ik(10, -150)              # d2delta.v1.JointAngles

Units are mm and rad; messages are the generated protobuf classes of
d2delta.v1 (field names carry units). Every failed call raises D2DeltaError,
which carries the gRPC status code, the message, and the server's ErrorInfo
reason and field ("tool.x_mm").
"""

from ._client import D2DeltaError, Robot, connect

__all__ = ["D2DeltaError", "Robot", "connect"]
__version__ = "0.1.0"
