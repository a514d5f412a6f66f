"""Every RPC of every service is reachable from d2delta.Robot and from
d2delta.aio.Robot, except the ones listed with why; and the options the
server offers are wrapped: margins, ignore_margins, cell_mm, FK's
within_limits and limit_violation, the inscribed rectangle's area. Truth:
the service descriptors of the protos, the paper's joint limits and the
server's documented behaviour."""

import inspect
import math
import pathlib
import re

import pytest

import d2delta
import d2delta.aio
from d2delta.v1 import (calibration_service_pb2, cell_service_pb2,
                        debug_service_pb2, kinematics_service_pb2,
                        motion_service_pb2, robot_service_pb2,
                        workspace_service_pb2)

ROOT = pathlib.Path(__file__).resolve().parents[2]
MODULES = [robot_service_pb2, kinematics_service_pb2, workspace_service_pb2,
           motion_service_pb2, debug_service_pb2, calibration_service_pb2,
           cell_service_pb2]

# Methods deliberately not wrapped, and why (docs/getting-started-python.md
# says the same).
NOT_WRAPPED = {
    # The unary jog is for clients without client streaming (a browser, a
    # plain HTTP client); robot.jog() is the Jog stream, with the same
    # deadman and limits.
    "MotionService.StartJog", "MotionService.UpdateJog",
    "MotionService.EndJog",
    # Used by the lease's heartbeat and release, not called by hand.
    "MotionService.RenewLease", "MotionService.ReleaseLease",
}


def sources(cls):
    """The source of every method of `cls` and its bases, and of the ops
    modules they build requests with."""
    text = ""
    for klass in cls.__mro__:
        if klass.__module__.startswith("d2delta"):
            text += inspect.getsource(inspect.getmodule(klass))
    for name in ("_kinematics_ops", "_motion_ops", "_cell_ops",
                 "_calibration_ops", "_lease", "aio._lease"):
        text += (ROOT / "client/python/d2delta" /
                 (name.replace(".", "/") + ".py")).read_text()
    return text


@pytest.mark.parametrize("cls", [d2delta.Robot, d2delta.aio.Robot])
def test_every_method_of_every_service_is_wrapped(cls):
    text = sources(cls)
    methods = []
    for module in MODULES:
        for service in module.DESCRIPTOR.services_by_name.values():
            for method in service.methods:
                methods.append(f"{service.name}.{method.name}")
    assert len(methods) > 50
    missing = []
    for full in methods:
        name = full.split(".")[1]
        reached = re.search(r'"%s"|\.%s\b' % (name, name), text)
        if full in NOT_WRAPPED:
            continue
        if not reached:
            missing.append(full)
    assert missing == []
    for full in NOT_WRAPPED:
        assert full in methods, f"{full} is no longer in the protos"


def test_the_aio_robot_has_the_sync_robots_public_calls():
    sync = {n for n in dir(d2delta.Robot) if not n.startswith("_")}
    aio = {n for n in dir(d2delta.aio.Robot) if not n.startswith("_")}
    assert sync - aio == set()


def test_fk_reports_joint_limits(robot):
    inside = robot.forward_kinematics(0.2, -0.1)
    assert inside.within_limits and inside.limit_violation == ""
    # theta1 in [-pi/2, pi/4] (paper section 5): 1.0 rad is beyond.
    beyond = robot.forward_kinematics(1.0, 0.0)
    assert not beyond.within_limits
    assert "theta1" in beyond.limit_violation
    assert beyond.configuration.tool.y_mm < 0


def test_margins_and_ignore_margins_change_the_boundary(robot):
    default = robot.workspace_boundary(2.0)
    # A wider Type-1 margin cuts into the joint-limited workspace...
    wide = robot.workspace_boundary(2.0, margins=(0.5, None))
    assert 0 < wide.area_mm2 < default.area_mm2
    # ...and ignore_margins traces it without any margin.
    bare = robot.workspace_boundary(2.0, margins=(0.5, None),
                                    ignore_margins=True)
    assert bare.area_mm2 == pytest.approx(default.area_mm2, rel=1e-9)
    assert robot.workspace_boundary(2.0, margins=(None, 0.5)).area_mm2 < \
        default.area_mm2


def test_inscribed_rectangle_has_its_area(robot):
    r = robot.inscribed_rectangle(cell_mm=1.0)
    box = r.rectangle
    width = box.x_max_mm - box.x_min_mm
    height = box.y_max_mm - box.y_min_mm
    assert width > 0 and height > 0
    assert r.area_mm2 == pytest.approx(width * height, rel=1e-9)
    # Every corner is reachable.
    for x in (box.x_min_mm, box.x_max_mm):
        for y in (box.y_min_mm, box.y_max_mm):
            assert robot.reach(x, y).reachable


def test_margins_reach_the_reachability_check(robot):
    free = robot.reach(0, -155)
    assert free.reachable
    distance = min(free.singularity.type1_left_rad,
                   free.singularity.type1_right_rad)
    # A Type-1 margin just beyond the point's distance refuses it, by the
    # difference.
    refused = robot.reach(0, -155, margins=(distance + 0.05, None))
    assert not refused.reachable
    assert refused.excess == pytest.approx(0.05, abs=1e-9)
    assert refused.excess_unit == "rad"


def test_public_calls_state_units_in_their_docstrings():
    unitless = []
    for name, member in vars(d2delta.Robot).items():
        if name.startswith("_") or not callable(member):
            continue
        doc = member.__doc__ or ""
        if not re.search(r"\bmm\b|\brad\b|\bs\b|_mm|_rad|%|unit", doc) and \
                name not in {"close", "health", "info"}:
            unitless.append(name)
    assert unitless == []
