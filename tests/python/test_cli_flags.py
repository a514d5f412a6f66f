"""The command-line tools against the project's rules: one version (the
VERSION file) and one meaning per flag (docs/releasing.md)."""

import subprocess

from conftest import BUILD, ROOT

VERSION = (ROOT / "VERSION").read_text().strip()


def _run(*args, **kwargs):
    return subprocess.run([str(a) for a in args], capture_output=True,
                          text=True, timeout=60, **kwargs)


def test_every_program_reports_the_version_file():
    for program in ("d2deltad", "d2ctl"):
        out = _run(BUILD / "bin" / program, "--version")
        assert out.returncode == 0, out.stderr
        assert out.stdout.strip() == VERSION, program


def test_the_server_reports_the_version_file(robot):
    assert robot.info().build.version == VERSION


def test_jog_speed_in_percent_is_deprecated_and_still_works(server):
    # --for: the scripted jog, which ends by itself; the robot is not
    # enabled, so the jog is refused after the warning.
    out = _run(BUILD / "bin" / "d2ctl", "--target", server.target, "jog",
               "--speed", "40", "--for", "0.1")
    assert "--speed 40 is deprecated" in out.stderr
    assert "use --fraction 0.4" in out.stderr


def test_jog_fraction_and_speed_exclude_each_other(server):
    out = _run(BUILD / "bin" / "d2ctl", "--target", server.target, "jog",
               "--speed", "40", "--fraction", "0.4", "--for", "0.1")
    assert out.returncode != 0
    assert "excludes" in out.stderr


def test_jog_fraction_outside_its_range_is_refused_naming_it(server):
    for bad in ("0", "1.5", "-0.5"):
        out = _run(BUILD / "bin" / "d2ctl", "--target", server.target, "jog",
                   "--fraction", bad)
        assert out.returncode != 0, bad
        assert "--fraction" in out.stderr, out.stderr
