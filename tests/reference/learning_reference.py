#!/usr/bin/python3
"""Independent reference for Quell's learning tests (issue "Learn from the machine"): what FBS
achieves on the seed job when it knows the TRUE plant, for each of the four model-error corners.
Writes tests/reference/learning_reference.json.  Re-run from the repository root:

    /usr/bin/python3 tests/reference/learning_reference.py      # numpy + scipy; ~20 s

Setting (issue 16, "Must show"): the seed job tests/data/seed_butterfly_job.json (1 s at
10 kHz, degree 5, 51 control points, ICs 0..2) with the patent's command limits
(velocity 100 mm/s, acceleration 8000 mm/s^2).  The model is Table 1; the truth is Table 1
with every mode's natural frequency scaled by f in {0.95, 1.05} and every damping ratio by
z in {0.7, 1.3}; alpha and beta are scaled by f^2, so that each mode keeps its static gain
alpha / w^2 (as README Table 3 does).

For each corner and axis this script computes, with its own dense implementation (the
conventions of fbs_reference.py, whose helpers it imports; nothing from the C++ core):
  true_fbs_rms     RMS of x_d - y_true for the FBS command computed WITH the true plant
                   (full look-ahead, KKT of Eq. 12).  The patent limits do not bind on it:
                   the script checks that the command's peak velocity and acceleration stay
                   below them (then the least squares optimum is also the QP's optimum).
  nominal_rms      RMS error on the truth of the FBS command computed with the model
                   (Table 1): the run a learning series starts from.
  uncompensated_rms  RMS error of x_d itself on the truth.
  model_update_rms   RMS error on the truth after ONE model update, computed here by a
                   separate implementation of the same idea: scipy's Levenberg-Marquardt
                   over (log f_i, log zeta_i) with the residues solved by a dense
                   constrained least squares (static gain kept), fitted to the noise-free
                   run of the nominal command.  It shows what the method can reach; the
                   tests bound the C++ result by 1.5 x true_fbs_rms as the issue asks.
The truth is simulated by per-mode second-order sections (scipy.signal.lfilter of each
ZOH-discretized mode), not by the state-space loop of fbs_reference.py; the two agree
(checked below) and neither is the C++ code.
"""
import hashlib
import json
import math
import os
import sys

import numpy as np
import scipy.optimize as so
import scipy.signal as sig

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import fbs_reference as R  # noqa: E402  (dense FBS helpers: basis, zoh, KKT)

DATA = os.path.normpath(os.path.join(HERE, "..", "data"))
JOB = os.path.join(DATA, "seed_butterfly_job.json")
OUT = os.path.join(HERE, "learning_reference.json")
LIMITS = {"velocity": 100.0, "acceleration": 8000.0}
CORNERS = [(0.95, 0.7), (0.95, 1.3), (1.05, 0.7), (1.05, 1.3)]


def scaled(modes, f, z):
    return [dict(frequency_hz=m["frequency_hz"] * f, damping_ratio=m["damping_ratio"] * z,
                 alpha=m["alpha"] * f * f, beta=m["beta"] * f * f) for m in modes]


def mode_sections(modes, ts):
    """(num, den) of each ZOH-discretized mode as a transfer function in z^-1."""
    out = []
    for m in modes:
        A, B, C, D = R.modal_ss([m])
        Ad, Bd = R.zoh(A, B, ts)
        num, den = sig.ss2tf(Ad, Bd, C, D)
        out.append((num[0], den))
    return out


def simulate_truth(modes, u, ts):
    """y = u0 + G(u - u0): at rest in equilibrium with u(0) (unity static gain)."""
    u0 = u[0]
    y = np.zeros(len(u))
    for num, den in mode_sections(modes, ts):
        y += sig.lfilter(num, den, u - u0)
    return u0 + y


def fbs_command(modes, xd, ts, E, n, m):
    _, mats = R.basis(E, n, m, ts, 2)
    N = mats[0]
    A, B, C, D = R.modal_ss(modes)
    Ad, Bd = R.zoh(A, B, ts)
    Nt = R.simulate(Ad, Bd, C, D, N)
    Q = np.vstack([mats[r][0] for r in range(3)])
    z = R.ic_rhs(xd, ts, 2)
    K = np.block([[Nt.T @ Nt, Q.T], [Q, np.zeros((3, 3))]])
    u0 = xd[0]
    p = np.linalg.solve(K, np.concatenate([Nt.T @ (xd - u0), z]))[: n + 1] + u0
    return N @ p, mats[1] @ p, mats[2] @ p


def fit_model(modes0, u, y, ts):
    """Output-error fit by variable projection (scipy LM), static gain kept."""
    M = len(modes0)
    u0 = u[0]
    du, dy = u - u0, y - u0
    dc0 = sum(md["alpha"] / (2 * math.pi * md["frequency_hz"]) ** 2 for md in modes0)

    def columns(th):
        cols = []
        for i in range(M):
            f, zeta = math.exp(th[2 * i]), math.exp(th[2 * i + 1])
            for a, b in ((1.0, 0.0), (0.0, 1.0)):
                (num, den), = mode_sections(
                    [dict(frequency_hz=f, damping_ratio=zeta, alpha=a, beta=b)], ts)
                cols.append(sig.lfilter(num, den, du))
        return np.array(cols).T

    def residual(th):
        Phi = columns(th)
        c = np.zeros(2 * M)
        for i in range(M):
            c[2 * i] = 1.0 / (2 * math.pi * math.exp(th[2 * i])) ** 2
        K = np.block([[Phi.T @ Phi, c[:, None]], [c[None, :], np.zeros((1, 1))]])
        x = np.linalg.lstsq(K, np.concatenate([Phi.T @ dy, [dc0]]), rcond=None)[0][: 2 * M]
        return Phi @ x - dy, x

    th0 = np.array([v for md in modes0
                    for v in (math.log(md["frequency_hz"]), math.log(md["damping_ratio"]))])
    r = so.least_squares(lambda th: residual(th)[0], th0, method="lm", x_scale=0.05)
    _, x = residual(r.x)
    return [dict(frequency_hz=math.exp(r.x[2 * i]), damping_ratio=math.exp(r.x[2 * i + 1]),
                 alpha=x[2 * i], beta=x[2 * i + 1]) for i in range(M)]


def rms(e):
    return float(np.sqrt(np.mean(np.square(e))))


def main():
    with open(JOB, "rb") as f:
        raw = f.read()
    job = json.loads(raw)
    ts = job["sample_time_s"]
    n = job["spline"]["control_points"] - 1
    m = job["spline"]["degree"]
    out = {"job": "tests/data/seed_butterfly_job.json",
           "job_sha256": hashlib.sha256(raw).hexdigest(),
           "limits": {"command": LIMITS}, "corners": []}
    # Self-check: the two simulations of the Table 1 plant agree.
    ax0 = job["axes"][0]
    xd0 = np.array(ax0["desired"])
    modes0 = ax0["plant"]["model"]["modes"]
    A, B, C, D = R.modal_ss(modes0)
    Ad, Bd = R.zoh(A, B, ts)
    y_ss = xd0[0] + R.simulate(Ad, Bd, C, D, xd0 - xd0[0])
    diff = np.max(np.abs(y_ss - simulate_truth(modes0, xd0, ts)))
    R.check("learning.sections_vs_state_space", diff / np.max(np.abs(y_ss)), 1e-9)
    for f, z in CORNERS:
        corner = {"frequency_scale": f, "damping_scale": z, "axes": []}
        for ax in job["axes"]:
            xd = np.array(ax["desired"])
            E = len(xd) - 1
            model = ax["plant"]["model"]["modes"]
            truth = scaled(model, f, z)
            cmd_t, vel_t, acc_t = fbs_command(truth, xd, ts, E, n, m)
            if np.max(np.abs(vel_t)) >= LIMITS["velocity"] or \
               np.max(np.abs(acc_t)) >= LIMITS["acceleration"]:
                sys.exit("the patent limits bind on the true-plant FBS command: use a QP here")
            cmd_0, _, _ = fbs_command(model, xd, ts, E, n, m)
            y0 = simulate_truth(truth, cmd_0, ts)
            fitted = fit_model(model, cmd_0, y0, ts)
            cmd_1, _, _ = fbs_command(fitted, xd, ts, E, n, m)
            corner["axes"].append({
                "name": ax["name"],
                "truth": {"type": "modal", "modes": truth},
                "true_fbs_rms": rms(xd - simulate_truth(truth, cmd_t, ts)),
                "true_fbs_peak_velocity": float(np.max(np.abs(vel_t))),
                "true_fbs_peak_acceleration": float(np.max(np.abs(acc_t))),
                "nominal_rms": rms(xd - y0),
                "uncompensated_rms": rms(xd - simulate_truth(truth, xd, ts)),
                "model_update_rms": rms(xd - simulate_truth(truth, cmd_1, ts)),
            })
            a = corner["axes"][-1]
            print("f x%.2f zeta x%.1f %s: true FBS %.3f um, nominal %.1f um, one update %.3f um"
                  % (f, z, ax["name"], a["true_fbs_rms"] * 1e3, a["nominal_rms"] * 1e3,
                     a["model_update_rms"] * 1e3))
        out["corners"].append(corner)
    out["checks"] = R.CHECKS
    with open(OUT, "w") as fh:
        json.dump(out, fh, indent=1)
        fh.write("\n")
    print("wrote", OUT)


if __name__ == "__main__":
    main()
