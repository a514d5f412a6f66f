#!/usr/bin/env python3
"""The calibration fit of bench_calibration with scipy.optimize.least_squares.

The baseline of the "Calibration fit" benchmark (docs/dev/performance.md): reads
the samples bench_calibration wrote (--samples_out, the CSV `d2calib fit`
reads) and fits the same model as d2delta::calibration (calibration/src/
model_fk.h, residuals.h) with the same free parameters and start values:

  r_i = (FK(theta_joint_i + offsets; L1..L6) - (R(rot) m_i + (fx, fy))) / sigma

FK is the circle-chord form in the nominal geometry's assembly mode ("down",
sign -1), vectorised over the samples with numpy. Free: L1..L5, both offsets,
the device frame (10 unknowns; L6 fixed at its nominal 40 mm); start: the
default geometry and the identity frame; no robust loss; xtol = ftol = gtol =
1e-14 (--tol). Methods 'trf' and 'lm', each with two Jacobians:
  - "2-point": scipy's default forward differences of the residual (the
    residual vectorised with numpy is all there is to write); trf/2-point,
    least_squares' defaults, is the gated baseline;
  - "analytic": vectorised numpy too. The tool point o satisfies
    |o - F'| = L2 and |o - C'| = L3, so [u; v] do = [u . dF' + L2 dL2;
    v . dC' + L3 dL3] with u = o - F', v = o - C' (implicit differentiation:
    exact; the library's sample cost, calibration/src/residuals.cc, uses
    the same).

Timed: the least_squares() call only (its set-up, every residual and Jacobian
evaluation, the solver's linear algebra), the same work as Ceres' Solve that
bench_calibration times. Reading the CSV and building the arrays are not
timed, as the C++ side does not time building the problem. BLAS runs on one
thread (Ceres runs on one).

Two modes:
  - --serve: what bench_calibration --scipy_script runs (a child process):
    one timed fit per request line, see serve();
  - standalone: prints JSON with one entry per fit of --fits (default: all
    four), {"name", "time_s" (median of --repeat, after one untimed warm-up),
    "times_s", "params", "rms_mm", "nfev", "njev", ...}; with --reference
    (bench_calibration --fit_out) also each fit's largest difference of the
    predictions (model minus measured) from the Ceres fits.
"""
import argparse
import csv
import json
import math
import os
import sys
import time

# One thread for BLAS/LAPACK, as Ceres is run (before numpy is imported).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402
import scipy  # noqa: E402
from scipy.optimize import least_squares  # noqa: E402

# The parameter vector of d2delta::calibration (parameters.h), in order.
NAMES = ["l1_mm", "l2_mm", "l3_mm", "l4_mm", "l5_mm", "l6_mm",
         "theta1_offset_rad", "theta4_offset_rad",
         "frame_x_mm", "frame_y_mm", "frame_rotation_rad"]
# core::GeometrySpec's defaults and the identity frame: the start values.
NOMINAL = [57.927, 151.744, 151.744, 57.927, 71.112, 40.0,
           0.0, 0.0, 0.0, 0.0, 0.0]
FIXED = {"l6_mm"}
FREE = [i for i, n in enumerate(NAMES) if n not in FIXED]
ASSEMBLY_SIGN = -1.0  # the nominal geometry's assembly mode: down
TOL = 1e-14


def read_samples(path, default_sigma):
    t1, t4, mx, my, sig = [], [], [], [], []
    with open(path, newline="") as f:
        rows = (line for line in f
                if line.strip() and not line.lstrip().startswith("#"))
        for row in csv.DictReader(rows):
            t1.append(float(row["theta1_rad"]))
            t4.append(float(row["theta4_rad"]))
            mx.append(float(row["x_mm"]))
            my.append(float(row["y_mm"]))
            s = (row.get("sigma_mm") or "").strip()
            sig.append(float(s) if s and float(s) > 0 else default_sigma)
    return tuple(np.array(a) for a in (t1, t4, mx, my, sig))


class Model:
    """Residuals and Jacobian of the free parameters, over all samples."""

    def __init__(self, samples):
        self.t1j, self.t4j, self.mx, self.my, sigma = samples
        self.inv_sigma = 1.0 / sigma
        self.full = np.array(NOMINAL, dtype=float)
        self._x = None

    def _params(self, x):
        p = self.full.copy()
        p[FREE] = x
        return p

    def _eval(self, x):
        """Everything residual and Jacobian need, cached for the last x."""
        if self._x is not None and np.array_equal(x, self._x):
            return self._cache
        self._cache = self._eval_full(self._params(x))
        self._x = x.copy()
        return self._cache

    def _eval_full(self, p):
        """As _eval, for a full parameter vector (NAMES order)."""
        l1, l2, l3, l4, l5, l6, o1, o4, fx, fy, rot = p
        t1 = self.t1j + o1
        t4 = self.t4j + o4
        c1, s1 = np.cos(t1), np.sin(t1)
        c4, s4 = np.cos(t4), np.sin(t4)
        # F' = F + (L6/2, 0), C' = C - (L6/2, 0) (model_fk.h).
        f_x = (-0.5 * l5 - l1 * c1) + 0.5 * l6
        f_y = l1 * s1
        c_x = (0.5 * l5 + l4 * c4) - 0.5 * l6
        c_y = -l4 * s4
        dx = c_x - f_x
        dy = c_y - f_y
        dist2 = dx * dx + dy * dy
        dist = np.sqrt(dist2)
        a = ((l2 - l3) * (l2 + l3) + dist2) / (2.0 * dist)
        h2 = (l2 - a) * (l2 + a)
        if not np.all(h2 > 0.0):
            raise FloatingPointError("a sample does not assemble")
        h = np.sqrt(h2)
        ux = dx / dist
        uy = dy / dist
        ox = f_x + a * ux + ASSEMBLY_SIGN * (-h * uy)
        oy = f_y + a * uy + ASSEMBLY_SIGN * (h * ux)
        cr, sr = math.cos(rot), math.sin(rot)
        mx = cr * self.mx - sr * self.my + fx
        my = sr * self.mx + cr * self.my + fy
        return (l1, l2, l3, l4, c1, s1, c4, s4, f_x, f_y, c_x, c_y,
                ox, oy, cr, sr, mx, my)

    def model_minus_measured_mm(self, params):
        """(dx, dy) per sample in mm for a {name: value} parameter dict."""
        (*_, ox, oy, _cr, _sr, mx, my) = self._eval_full(
            np.array([params[n] for n in NAMES], dtype=float))
        return ox - mx, oy - my

    def residuals(self, x):
        (*_, ox, oy, _cr, _sr, mx, my) = self._eval(x)
        return np.concatenate(((ox - mx) * self.inv_sigma,
                               (oy - my) * self.inv_sigma))

    def jacobian(self, x):
        (l1, l2, l3, l4, c1, s1, c4, s4, f_x, f_y, c_x, c_y,
         ox, oy, cr, sr, _mx, _my) = self._eval(x)
        n = ox.size
        ux, uy = ox - f_x, oy - f_y  # u = o - F'
        vx, vy = ox - c_x, oy - c_y  # v = o - C'
        inv_det = 1.0 / (ux * vy - uy * vx)
        # Right-hand sides per free parameter: u . dF' + L2 dL2 and
        # v . dC' + L3 dL3; columns in FREE order.
        zero = np.zeros(n)
        r1 = [ux * -c1 + uy * s1,          # l1: dF' = (-cos t1, sin t1)
              np.full(n, l2),              # l2
              zero,                        # l3
              zero,                        # l4
              -0.5 * ux,                   # l5: dF' = (-1/2, 0)
              ux * (l1 * s1) + uy * (l1 * c1),  # theta1 offset
              zero, zero, zero, zero]      # theta4 offset, frame
        r2 = [zero, zero,
              np.full(n, l3),              # l3
              vx * c4 + vy * -s4,          # l4: dC' = (cos t4, -sin t4)
              0.5 * vx,                    # l5: dC' = (1/2, 0)
              zero,
              vx * (-l4 * s4) + vy * (-l4 * c4),  # theta4 offset
              zero, zero, zero]
        r1 = np.stack(r1, axis=1)
        r2 = np.stack(r2, axis=1)
        # do = [u; v]^-1 rhs.
        dox = (vy * inv_det)[:, None] * r1 - (uy * inv_det)[:, None] * r2
        doy = (ux * inv_det)[:, None] * r2 - (vx * inv_det)[:, None] * r1
        # The measured point in robot coordinates: d/d(fx, fy, rot).
        dox[:, 7] -= 1.0
        doy[:, 8] -= 1.0
        dox[:, 9] -= -sr * self.mx - cr * self.my
        doy[:, 9] -= cr * self.mx - sr * self.my
        return np.concatenate((dox * self.inv_sigma[:, None],
                               doy * self.inv_sigma[:, None]))


JAC_LABELS = {
    "analytic": "analytic (vectorised numpy, implicit differentiation)",
    "2-point": "2-point forward differences (scipy's default)",
}


def fit(model, method, jac, tol):
    x0 = np.array(NOMINAL)[FREE]
    return least_squares(
        model.residuals, x0,
        jac=model.jacobian if jac == "analytic" else jac,
        method=method, xtol=tol, ftol=tol, gtol=tol, loss="linear",
        max_nfev=10000)


def run(samples, method, jac, tol, repeat, references):
    fit(Model(samples), method, jac, tol)  # warm-up, not timed
    times, result = [], None
    for _ in range(repeat):
        model = Model(samples)  # fresh: no cache carried between runs
        start = time.perf_counter()
        result = fit(model, method, jac, tol)
        times.append(time.perf_counter() - start)
    model = Model(samples)
    p = model._params(result.x)
    r = model.residuals(result.x)
    n = samples[0].size
    dx, dy = r[:n] / model.inv_sigma, r[n:] / model.inv_sigma
    rms = math.sqrt(float(np.mean(dx * dx + dy * dy)))
    params = {name: float(v) for name, v in zip(NAMES, p)}
    vs = {}
    for ref in references:
        ax, ay = model.model_minus_measured_mm(params)
        bx, by = model.model_minus_measured_mm(ref["params"])
        vs[ref["name"]] = {"max_model_diff_mm": float(
            np.max(np.hypot(ax - bx, ay - by)))}
    return {
        "name": f"{method}/{jac}",
        "method": method,
        "jac": jac,
        "jac_description": JAC_LABELS[jac],
        "tolerances": tol,
        "time_s": float(np.median(times)),
        "times_s": times,
        "repeat": repeat,
        "status": int(result.status),
        "message": result.message,
        "nfev": int(result.nfev),
        "njev": int(result.njev) if result.njev is not None else None,
        "cost": float(result.cost),
        "rms_mm": rms,
        "params": params,
        "vs": vs,
    }


def serve(samples, tol):
    """--serve: for bench_calibration. Reads one request per line (METHOD/JAC),
    makes one timed fit and answers one line: "ok TIME_S NFEV NJEV STATUS
    COST P0 .. P10 MESSAGE" (NJEV -1 when scipy reports none) or "error
    MESSAGE". Ends at end of input."""
    for line in sys.stdin:
        method, _, jac = line.strip().partition("/")
        if method not in ("lm", "trf") or jac not in JAC_LABELS:
            print(f"error: bad request '{line.strip()}'", flush=True)
            continue
        model = Model(samples)
        start = time.perf_counter()
        result = fit(model, method, jac, tol)
        elapsed = time.perf_counter() - start
        p = model._params(result.x)
        njev = -1 if result.njev is None else int(result.njev)
        message = " ".join(str(result.message).split())
        print(f"ok {elapsed!r} {int(result.nfev)} {njev} {int(result.status)} "
              f"{float(result.cost)!r} " + " ".join(repr(float(v)) for v in p)
              + f" {message}", flush=True)
    return 0


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("samples", help="CSV written by bench_calibration")
    ap.add_argument("--fits", default="lm/analytic,trf/analytic,lm/2-point,"
                    "trf/2-point", help="comma-separated METHOD/JAC "
                    "(METHOD lm or trf, JAC analytic or 2-point)")
    ap.add_argument("--tol", type=float, default=TOL,
                    help="xtol = ftol = gtol")
    ap.add_argument("--repeat", type=int, default=9,
                    help="timed fits per method (the median is reported)")
    ap.add_argument("--sigma", type=float, default=0.05,
                    help="sigma_mm of samples without their own")
    ap.add_argument("--reference", help="bench_calibration --fit_out file: "
                    "report each fit's largest difference of the predicted "
                    "positions from its fits")
    ap.add_argument("--out", help="write the JSON here (default: stdout)")
    ap.add_argument("--serve", action="store_true",
                    help="serve timed fits to bench_calibration (stdin/out)")
    args = ap.parse_args(argv[1:])
    samples = read_samples(args.samples, args.sigma)
    if args.serve:
        return serve(samples, args.tol)
    references = []
    if args.reference:
        with open(args.reference) as f:
            references = json.load(f)["ceres"]
    fits = []
    for item in args.fits.split(","):
        method, _, jac = item.partition("/")
        if method not in ("lm", "trf") or jac not in JAC_LABELS:
            ap.error(f"--fits: bad item '{item}'")
        fits.append((method, jac))
    out = {"format": "d2delta-bench-scipy-calibration-1",
           "samples": int(samples[0].size),
           "scipy": scipy.__version__, "numpy": np.__version__,
           "python": sys.version.split()[0],
           "max_measured_radius_mm": float(
               np.max(np.hypot(samples[2], samples[3]))),
           "fits": [run(samples, m, j, args.tol, args.repeat, references)
                    for m, j in fits]}
    text = json.dumps(out, indent=2) + "\n"
    if args.out:
        with open(args.out, "w") as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
