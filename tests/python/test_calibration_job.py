"""Calibration jobs through the Python client. Truth: a perturbed geometry
is applied, the server's FK of it (the core's, independent of the fit's
model) gives the "measured" points; after rolling back to the nominal
geometry a job must find the perturbed lengths again within its reported
uncertainty, and applying the job's result must reproduce those points."""

import random

import grpc
import pytest

TRUTH = {"l1_mm": 58.6, "l2_mm": 151.1, "l4_mm": 57.5,
         "theta1_offset_rad": 0.004}


def _samples(robot, count=40, sigma=0.05, seed=4):
    rng = random.Random(seed)
    joints = []
    while len(joints) < count:
        x, y = rng.uniform(-40, 40), rng.uniform(-185, -125)
        try:
            joints.append(robot.ik(x, y))  # nominal geometry
        except Exception:  # noqa: BLE001 - unreachable point, draw again
            continue
    with robot.lease("pytest-truth"):
        robot.apply_calibration(TRUTH, source="truth")
        measured = [robot.fk(q.theta1_rad, q.theta4_rad).tool for q in joints]
        robot.rollback_calibration(0)
    return [(q.theta1_rad, q.theta4_rad, p.x_mm + rng.gauss(0, sigma),
             p.y_mm + rng.gauss(0, sigma)) for q, p in zip(joints, measured)]


def test_a_job_finds_the_truth_and_its_result_goes_live(robot):
    import d2delta
    rows = _samples(robot)
    updates = []
    job = robot.calibrate(rows, label="pytest", holdout_folds=4,
                          on_progress=updates.append)
    assert updates and updates[-1].name == job.name
    fractions = [u.progress.fraction_done for u in updates]
    assert fractions == sorted(fractions) and fractions[-1] == 1.0
    r = job.result
    assert r.verdict == r.VERDICT_OK
    assert "Verdict: OK" in r.report_text
    assert r.holdout.count == len(rows)
    values = {p.name: p for p in r.parameters}
    for name, true_value in TRUTH.items():
        p = values[name]
        assert p.free and p.HasField("std_dev")
        assert abs(p.value - true_value) < 5 * p.std_dev, name
    with robot.lease("pytest-apply"):
        v = robot.apply_calibration(job=job)
        assert job.name in v.source
        q = robot.ik(10.0, -150.0)
        fitted = robot.fk(q.theta1_rad, q.theta4_rad).tool
        robot.apply_calibration(TRUTH, source="truth again")
        true = robot.fk(q.theta1_rad, q.theta4_rad).tool
        assert abs(fitted.x_mm - true.x_mm) < 0.05
        assert abs(fitted.y_mm - true.y_mm) < 0.05
        robot.rollback_calibration(0)
    assert robot.calibration_jobs()[0].name == job.name
    assert robot.calibration_job(job.name).result.report_json.startswith("{")
    with pytest.raises(d2delta.D2DeltaError) as e:
        robot.start_calibration(rows, free=["l9_mm"])
    assert e.value.code == grpc.StatusCode.INVALID_ARGUMENT
    assert e.value.field == "options.free_parameters[0]"
    with pytest.raises(TypeError):
        robot.start_calibration(rows, tolerance=1e-9)


def test_csv_text_and_cancel(robot, tmp_path):
    import d2delta
    rows = _samples(robot, count=20, seed=8)
    path = tmp_path / "samples.csv"
    path.write_text("theta1_rad,theta4_rad,x_mm,y_mm\n" + "".join(
        f"{a!r},{b!r},{x!r},{y!r}\n" for a, b, x, y in rows))
    job = robot.calibrate(path)
    assert job.sample_count == 20
    assert job.result.verdict == job.result.VERDICT_OK
    big = robot.start_calibration(rows * 400, holdout_folds=10)
    robot.cancel_calibration(big)
    final = list(robot.watch_calibration(big))[-1]
    assert final.state == final.STATE_CANCELLED
    with pytest.raises(d2delta.D2DeltaError) as e:
        with robot.lease("pytest-apply"):
            robot.apply_calibration(job=big)
    assert e.value.code == grpc.StatusCode.FAILED_PRECONDITION


def test_d2ctl_fit_apply_and_exit_codes(robot, server, tmp_path):
    import json
    import subprocess

    from conftest import BUILD
    rows = _samples(robot, count=30, seed=12)
    path = tmp_path / "samples.csv"
    path.write_text("theta1_rad,theta4_rad,x_mm,y_mm\n" + "".join(
        f"{a!r},{b!r},{x!r},{y!r}\n" for a, b, x, y in rows))
    d2ctl = [str(BUILD / "bin" / "d2ctl"), "--target", server.target]
    out = tmp_path / "result.json"
    run = subprocess.run(d2ctl + ["calibrate", "fit", str(path), "--out",
                                  str(out), "--apply", "--label", "cli"],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    assert "Verdict: OK" in run.stdout and "applied as v" in run.stdout
    assert "100%" in run.stderr  # the progress lines
    # The file is d2delta.v1.CalibrationResult's JSON (field names kept).
    report = json.loads(out.read_text())
    assert report["format"] == "d2delta-calibration-result-2"
    assert report["verdict"] == "VERDICT_OK"
    assert abs(report["calibrated_geometry"]["l2_mm"] - TRUTH["l2_mm"]) < 0.3
    assert len(report["sample_residuals"]) == 30
    current = [v for v in robot.calibrations() if v.current][0]
    assert "calibrationJobs/" in current.source and "cli" in current.source
    # d2ctl reads result files as d2calib does: today's, and a file of
    # d2calib before issue 16 (its lengths and offsets; the key names and
    # enum words differ).
    from conftest import ROOT
    legacy = ROOT / "tests" / "calibration" / "data" / "result_format1.json"
    for result, geometry in ((out, report["calibrated_geometry"]),
                             (legacy, json.loads(legacy.read_text())[
                                 "calibrated_geometry"])):
        run = subprocess.run(d2ctl + ["calibrate", "apply", str(result),
                                      "--source", "file"],
                             capture_output=True, text=True, timeout=60)
        assert run.returncode == 0, run.stderr
        current = [v for v in robot.calibrations() if v.current][0]
        assert current.source == "file"
        for key in ("l1_mm", "l3_mm", "l5_mm", "theta1_offset_rad",
                    "theta4_offset_rad"):
            assert getattr(current.geometry, key) == geometry[key], key
    bad = tmp_path / "bad.json"
    bad.write_text('{"verdict": "ok"}')
    run = subprocess.run(d2ctl + ["calibrate", "apply", str(bad)],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode != 0 and "not a calibration result" in run.stderr
    # Not identifiable: the job runs, the verdict is not ok: exit 1.
    run = subprocess.run(d2ctl + ["calibrate", "fit", str(path), "-q",
                                  "--free", "l5_mm,l6_mm"],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 1 and "NOT IDENTIFIABLE" in run.stdout
    # Bad input: exit 2, the field named.
    run = subprocess.run(d2ctl + ["calibrate", "fit", str(path), "--free",
                                  "l7_mm"], capture_output=True, text=True)
    assert run.returncode == 2 and "free_parameters[0]" in run.stderr
    jobs = subprocess.run(d2ctl + ["calibrate", "jobs"], capture_output=True,
                          text=True)
    assert jobs.returncode == 0 and "not_identifiable" in jobs.stdout
    with robot.lease("pytest-reset"):
        robot.rollback_calibration(0)


def test_a_json_samples_file_is_refused_naming_the_format(robot, server,
                                                          tmp_path):
    """The job reads CSV text: a .json samples file (which d2calib fit
    reads) is refused by the client before anything is sent, instead of
    being refused line by line as bad CSV."""
    import subprocess

    from conftest import BUILD
    path = tmp_path / "samples.json"
    path.write_text('[{"theta1_rad": 0.1, "theta4_rad": 0.2, "x_mm": 1, '
                    '"y_mm": -150}]')
    jobs_before = len(robot.calibration_jobs())
    with pytest.raises(ValueError, match="samples CSV file.*d2calib fit"):
        robot.start_calibration(path)
    run = subprocess.run([str(BUILD / "bin" / "d2ctl"), "--target",
                          server.target, "calibrate", "fit", str(path)],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode != 0
    assert "a server fit takes a samples CSV file" in run.stderr
    assert "d2calib fit" in run.stderr
    assert len(robot.calibration_jobs()) == jobs_before
