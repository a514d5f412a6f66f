"""One version source: the repository's VERSION file is the package's
__version__, the wheel's metadata (when installed) and the server's
reported version (GetRobotInfo build.version)."""

import importlib.metadata
import os
import pathlib

import pytest

import d2delta

ROOT = pathlib.Path(__file__).resolve().parents[2]
VERSION = (ROOT / "VERSION").read_text().strip()


def test_package_version_is_the_version_file():
    assert VERSION.count(".") == 2
    assert d2delta.__version__ == VERSION


def test_the_server_reports_the_same_version(robot):
    assert robot.info().build.version == VERSION


def test_the_installed_wheel_says_so_too():
    if os.environ.get("D2DELTA_PYTHON_INSTALLED") != "1":
        pytest.skip("build/python is not an installed distribution "
                    "(D2DELTA_PYTHON_INSTALLED=1 tests the wheel)")
    meta = importlib.metadata.metadata("d2delta")
    assert meta["Version"] == VERSION
    assert meta["License"] == "Apache-2.0"
    files = [str(f) for f in importlib.metadata.files("d2delta") or ()]
    assert any(f.endswith("LICENSE") for f in files), files
    assert any(f.endswith("py.typed") for f in files)
    assert any(f.endswith("types_pb2.pyi") for f in files)
    assert not any(f.startswith("google/") for f in files), \
        "the wheel must not ship a top-level google package"
