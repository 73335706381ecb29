#!/usr/bin/python3
"""Independent LP reference for the max-error objective (objective.norm "inf", issue 21,
claim 9) and for travel limits in it (limits.*.position, claim 4).  Writes
tests/reference/norm_reference.json, which tests/core/objective_inf_test.cpp reads.
Re-run from the repository root (needs numpy + scipy, i.e. Debian's python):

    /usr/bin/python3 tests/reference/norm_reference.py   # ~1 min

The matrices are built here with fbs_reference.py's functions (plant realization, ZOH,
knots, time-unit derivatives, initial-condition right-hand sides); nothing comes from the
C++ core.  Convention of the core (core/src/compensate.cpp): the axis rests at u0 = x_d(0),
y = u0 + Ntilde p' with p' = p - u0, so the error is d - Ntilde p' with d = x_d - u0.

LP (epigraph form):  min t  s.t.  -t <= d_k - Ntilde_k p' <= t  (every sample k),
Q p' = z (Eq. 11), and the case's limits as rows; solved by scipy.optimize.linprog (HiGHS
dual simplex, feasibility tolerances 1e-10).  Each solution is checked: the max error
recomputed from p by simulating the command, and every limit row at p.
"""
import hashlib
import json
import os
import sys

import numpy as np
from scipy.optimize import linprog

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import fbs_reference as ref  # noqa: E402

OUT = os.path.join(HERE, "norm_reference.json")


def axis_matrices(job, ax, offset):
    Ts = job["sample_time_s"]
    m = job["spline"]["degree"]
    n = job["spline"]["control_points"] - 1
    R = job["initial_conditions"]["derivatives"]
    xd = np.array(ax["desired"], float) + offset
    E = len(xd) - 1
    A, B, C, D = ref.modal_ss(ax["plant"]["model"]["modes"])
    Ad, Bd = ref.zoh(A, B, Ts)
    _, mats = ref.basis(E, n, m, Ts, 3)
    Nt = ref.simulate(Ad, Bd, C, D, mats[0])
    Q = np.vstack([mats[r][0] for r in range(R + 1)])
    z = ref.ic_rhs(xd, Ts, R)
    return xd, mats, Nt, Q, z, (Ad, Bd, C, D)


def solve_inf(xd, mats, Nt, Q, z, limits, sigma):
    """limits: list of (matrix, lower, upper) rows on p' (bounds may be None).  The LP is
    solved in units of sigma (about the expected max error), so that HiGHS's absolute
    feasibility tolerance is relative to the error."""
    p, t, res = solve_inf_scaled(xd, Nt, Q, z / sigma,
                                 [(M, None if lo is None else lo / sigma,
                                   None if hi is None else hi / sigma) for M, lo, hi in limits],
                                 sigma)
    return p * sigma, t * sigma, res


def solve_inf_scaled(xd, Nt, Q, z, limits, sigma):
    u0 = xd[0]
    d = (xd - u0) / sigma
    E1, nc = Nt.shape
    one = np.ones((E1, 1))
    rows = [np.hstack([-Nt, -one]), np.hstack([Nt, -one])]
    rhs = [-d, d]
    for M, lo, hi in limits:
        s = 1.0 / max(np.max(np.abs(M)), 1e-300)  # row scaling only
        zero = np.zeros((M.shape[0], 1))
        if hi is not None:
            rows.append(np.hstack([s * M, zero]))
            rhs.append(s * np.full(M.shape[0], hi))
        if lo is not None:
            rows.append(np.hstack([-s * M, zero]))
            rhs.append(-s * np.full(M.shape[0], lo))
    A_ub = np.vstack(rows)
    b_ub = np.concatenate(rhs)
    A_eq = np.hstack([Q, np.zeros((Q.shape[0], 1))])
    c = np.zeros(nc + 1)
    c[-1] = 1.0
    res = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=z, bounds=[(None, None)] * (nc + 1),
                  method="highs-ds",
                  options={"primal_feasibility_tolerance": 1e-10,
                           "dual_feasibility_tolerance": 1e-10})
    if res.status != 0:
        sys.exit("linprog failed: " + res.message)
    # HiGHS meets its tolerances on its own internally scaled rows (violations of ~3e-7 here):
    # polish the vertex it found by solving its active rows exactly, then certify optimality
    # by the multipliers of those rows (c = -A_act^T lam - A_eq^T nu with lam >= 0).
    neq = A_eq.shape[0]
    act = np.argsort(b_ub - A_ub @ res.x)[:nc + 1 - neq]
    M = np.vstack([A_ub[act], A_eq])
    x = np.linalg.solve(M, np.concatenate([b_ub[act], z]))
    mult = np.linalg.solve(M.T, -c)
    ref.check("lp_polished_feasibility", np.max(A_ub @ x - b_ub), 1e-10)
    ref.check("lp_polished_dual_feasibility", -np.min(mult[:len(act)]), 1e-10)
    return x[:nc], float(x[-1]), res


def case(fname, offset, make_limits):
    path = os.path.join(ref.DATA, fname)
    raw = open(path, "rb").read()
    job = json.loads(raw)
    out = {"job_file": "tests/data/" + fname, "job_sha256": hashlib.sha256(raw).hexdigest(),
           "desired_offset": offset, "axes": []}
    for ax in job["axes"]:
        xd, mats, Nt, Q, z, plant = axis_matrices(job, ax, offset)
        u0 = xd[0]
        # 2-norm (KKT) solution, for comparison and for choosing limits.
        pp2 = ref.solve_kkt(Nt, xd - u0, Q, z, fname + "." + ax["name"] + ".l2")
        limits, record = make_limits(mats, pp2, u0)
        sigma = float(np.max(np.abs(xd - (u0 + Nt @ pp2))))
        pp, t, res = solve_inf(xd, mats, Nt, Q, z, limits, sigma)
        p = pp + u0
        cmd = mats[0] @ p
        pred = u0 + ref.simulate(*plant, cmd - u0)  # independent of Nt
        e = xd - pred
        ref.check(fname + "." + ax["name"] + ".lp_t_vs_simulated_max",
                  abs(np.max(np.abs(e)) - t) / t, 1e-8)
        ref.check(fname + "." + ax["name"] + ".lp_equalities", np.max(np.abs(Q @ pp - z)), 1e-7)
        for M, lo, hi in limits:
            v = M @ pp
            scale = max(abs(lo or 0), abs(hi or 0), 1e-300)
            if hi is not None:
                ref.check(fname + "." + ax["name"] + ".limit_upper", (np.max(v) - hi) / scale, 1e-8)
            if lo is not None:
                ref.check(fname + "." + ax["name"] + ".limit_lower", (lo - np.min(v)) / scale, 1e-8)
        e2 = xd - (u0 + Nt @ pp2)
        out["axes"].append({
            "name": ax["name"], "u0": float(u0),
            "max_error": t, "rms_error": ref.rms(e),
            "l2_max_error": float(np.max(np.abs(e2))), "l2_rms_error": ref.rms(e2),
            "control_points": p.tolist(), "limits": record,
            "lp_iterations": int(res.nit)})
    return out


def no_limits(mats, pp2, u0):
    return [], {}


def travel_and_velocity(mats, pp2, u0):
    """Command travel cut 2 % below the 2-norm command's peak (absolute units, so u0 matters)
    and a command velocity limit at 97 % of the 2-norm command's peak velocity."""
    cmd2 = mats[0] @ pp2 + u0
    vmax = 0.97 * float(np.max(np.abs(mats[1] @ pp2)))
    top = float(np.max(cmd2))
    bottom = float(np.min(cmd2))
    cmd_max = top - 0.02 * (top - bottom)
    limits = [(mats[0], None, cmd_max - u0), (mats[1], -vmax, vmax)]
    record = {"command_position_max": cmd_max, "command_velocity": vmax}
    return limits, record


def main():
    out = {"generator": "tests/reference/norm_reference.py",
           "seed_butterfly": case("seed_butterfly_job.json", 0.0, no_limits),
           "seed_butterfly_travel": case("seed_butterfly_job.json", 3.0, travel_and_velocity)}
    with open(OUT, "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")
    for key in ("seed_butterfly", "seed_butterfly_travel"):
        for a in out[key]["axes"]:
            print(key, a["name"], "inf max", a["max_error"], "l2 max", a["l2_max_error"],
                  a["limits"])


if __name__ == "__main__":
    main()
