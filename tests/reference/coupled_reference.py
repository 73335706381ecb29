#!/usr/bin/python3
"""Independent dense reference for the joint FBS solve of coupled axes (claim 11).

Writes tests/data/coupled/hframe_job.json (a C2 job with a "coupled" group) and
tests/reference/coupled_reference.json, which tests/core/coupled_test.cpp and the
integration test compare against.  Re-run from the repository root:

    /usr/bin/python3 tests/reference/coupled_reference.py

Plant: a representative H-frame (H-bot) gantry with a racking (yaw) mode.  The values are
REPRESENTATIVE, chosen by us to resemble a desktop printer's closed-loop axes (X and Y
servo modes at a few tens of Hz, a stiffer racking mode); they are not taken from a paper.
The structure follows the H-frame racking described for H-bot/CoreXY printers (the X belt's
force reacts on the gantry as a yaw moment, the yaw moves the tool in Y), the kind of
coupling the filtered B-spline work of Okwudire's group addresses (e.g. Duan, Yoon,
Okwudire, Mechatronics 2018, for the FBS method itself).
States [x, y, th, x', y', th']:
    mx x''  = kx (ux - x) - cx x'
    my y''  = ky (uy - y) - cy y'
    J  th'' = e kx (ux - x) + d ky (uy - y) - kth th - cth th'
Outputs (tool point): x_tool = x - b th, y_tool = y + a th.  G(0) = I (servo integral action:
at rest the axes sit at their commands and the gantry is square).

Solve (the C++ core's conventions, fbs_reference.py's basis, ZOH and ICs): ZOH of all inputs
at once via expm([[A, B], [0, 0]] Ts) (checked against scipy.signal.cont2discrete); Ntilde_ij
= channel (i, j) applied to each column of N from rest (checked against dlsim); unknowns
[p'_x; p'_y] with p'_j = p_j - u0_j, u0_j = x_d,j(0); one dense KKT over
[[Nt_xx, Nt_xy], [Nt_yx, Nt_yy]] against [x_d,x - u0_x; x_d,y - u0_y] with each axis' initial
conditions (derivatives 0..2) on its own block (solve_kkt also cross-checks by null space).
Per-axis FBS: each axis solved on its own diagonal channel Nt_jj only; both command sets are
then run through the coupled plant, y = u0 + G (u - u0).

Limited look-ahead (coupled_limited_reference.json): windows of W samples over the same dense
matrices.  Column j of the spline lives on the samples whose knot span (g_s <= xi_k < g_s+1, the
last sample in the last non-empty span) is one of s = j..j+m: samples [start_j, end_j).  A
window [k0, k1 = min(k0 + W, E + 1)) frees the uncommitted columns whose first knot span,
counted as (end_j - start_j) / (m + 1) samples (integer division), begins before k1 (at least
one; every column in the last window); it then commits the free columns whose support ends by
k0 + S (at least one; all in the last window), and the next window starts at start_j of the
first uncommitted column.  Each window solves the joint least squares over every axis' free
columns: outputs on [k0, k1) minus what the committed columns give (the whole coupled plant
simulated from t = 0 with the committed coefficients only: no carried state here), with the
initial-condition rows that still touch a free column (less their committed part).  Per-axis
limited FBS is the same with every axis on its diagonal channel alone (its past included).
"""
import json
import math
import os
import sys

import numpy as np
import scipy.signal as sig

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import fbs_reference as fr  # noqa: E402

DATA = os.path.normpath(os.path.join(HERE, "..", "data", "coupled"))

PARAMS = {
    "mx_kg": 0.5, "fx_hz": 35.0, "zeta_x": 0.06,
    "my_kg": 1.5, "fy_hz": 22.0, "zeta_y": 0.05,
    "J_kg_m2": 0.004, "fth_hz": 48.0, "zeta_th": 0.04,
    "e_m": 0.03, "d_m": 0.02, "a_m": 0.10, "b_m": 0.01,
}
TS = 0.001
SAMPLES = 1001
CONTROL_POINTS = 101
DEGREE = 5
LIMITED_CASES = [(150, 50), (300, 120)]  # (window_samples W, commit_samples S)


def plant(P):
    wx, wy, wt = (2 * math.pi * P[k] for k in ("fx_hz", "fy_hz", "fth_hz"))
    mx, my, J = P["mx_kg"], P["my_kg"], P["J_kg_m2"]
    kx, ky, kt = mx * wx * wx, my * wy * wy, J * wt * wt
    cx, cy, ct = 2 * P["zeta_x"] * mx * wx, 2 * P["zeta_y"] * my * wy, 2 * P["zeta_th"] * J * wt
    e, d, a, b = P["e_m"], P["d_m"], P["a_m"], P["b_m"]
    A = np.zeros((6, 6))
    A[0:3, 3:6] = np.eye(3)
    A[3, 0], A[3, 3] = -kx / mx, -cx / mx
    A[4, 1], A[4, 4] = -ky / my, -cy / my
    A[5, 0], A[5, 1], A[5, 2], A[5, 5] = -e * kx / J, -d * ky / J, -kt / J, -ct / J
    B = np.zeros((6, 2))
    B[3, 0] = kx / mx
    B[4, 1] = ky / my
    B[5, 0], B[5, 1] = e * kx / J, d * ky / J
    C = np.array([[1.0, 0, -b, 0, 0, 0], [0, 1.0, a, 0, 0, 0]])
    return A, B, C, np.zeros((2, 2))


def quintic(t, t0, dur, x0, x1):
    s = np.clip((t - t0) / dur, 0.0, 1.0)
    return x0 + (x1 - x0) * (10 * s**3 - 15 * s**4 + 6 * s**5)


def desired():
    t = np.arange(SAMPLES) * TS
    x = quintic(t, 0.05, 0.22, 0.0, 30.0) + quintic(t, 0.55, 0.22, 0.0, -30.0)
    y = 5.0 + quintic(t, 0.30, 0.35, 0.0, 15.0)
    return np.round(x, 9), np.round(y, 9)


def sim(Ad, Bd, Cd, Dd, U):
    s = np.zeros(Ad.shape[0])
    Y = np.empty((U.shape[0], Cd.shape[0]))
    for k in range(U.shape[0]):
        Y[k] = Cd @ s + Dd @ U[k]
        s = Ad @ s + Bd @ U[k]
    return Y


def filtered(Ad, Bd, Cd, Dd, N, i, j):
    """Channel (i, j) applied to every column of N from rest."""
    s = np.zeros((Ad.shape[0], N.shape[1]))
    out = np.empty_like(N)
    for k in range(N.shape[0]):
        out[k] = Cd[i] @ s + Dd[i, j] * N[k]
        s = Ad @ s + np.outer(Bd[:, j], N[k])
    return out


def supports(g, m, E):
    """[start_j, end_j) in samples of every column (knot spans j..j+m)."""
    xi = np.arange(E + 1) / E
    last = np.max(np.nonzero(g < g[-1])[0])
    span = np.minimum(np.searchsorted(g, xi, side="right") - 1, last)
    nb = len(g) - m - 1
    start = np.array([np.argmax(span >= j) for j in range(nb)])
    end = np.array([np.argmax(span > j + m) if np.any(span > j + m) else E + 1 for j in range(nb)])
    return start, end


def windowed(Ad, Bd, C, D, N, Nt, t, q, z, start, end, m, W, S, diagonal_only):
    """The limited look-ahead scheme of the docstring; returns P (axes x columns, deviation)."""
    R, nc = N.shape
    axes = len(t)
    P = np.zeros((axes, nc))
    k0 = committed = 0
    windows = 0
    while committed < nc:
        k1 = min(R, k0 + W)
        c1 = committed
        while c1 < nc and start[c1] + (end[c1] - start[c1]) // (m + 1) < k1:
            c1 += 1
        c1 = max(c1, committed + 1)
        nxt = committed + 1
        while nxt < c1 and end[nxt] <= k0 + S:
            nxt += 1
        if k1 == R:
            c1 = nxt = nc
        free = range(committed, c1)
        Pk = P.copy()
        Pk[:, committed:] = 0
        U = N[:k1] @ Pk.T
        if diagonal_only:  # per-axis FBS: each axis sees its own channel only
            past = np.column_stack([sim(Ad, Bd[:, [i]], C[[i]], D[[i]][:, [i]], U[:, [i]])[k0:k1, 0]
                                    for i in range(axes)])
        else:
            past = sim(Ad, Bd, C, D, U)[k0:k1]
        M = np.block([[Nt[i][j][k0:k1][:, free] if (not diagonal_only or i == j)
                       else np.zeros((k1 - k0, len(free))) for j in range(axes)]
                      for i in range(axes)])
        rhs = np.concatenate([t[i][k0:k1] - past[:, i] for i in range(axes)])
        rows, vals = [], []
        for j in range(axes):
            for r in range(q.shape[0]):
                row = np.zeros(axes * len(free))
                row[j * len(free):(j + 1) * len(free)] = q[r, committed:c1]
                if np.any(row != 0):
                    rows.append(row)
                    vals.append(z[j][r] - q[r, :committed] @ P[j, :committed])
        if rows:
            Q = np.array(rows)
            nf = M.shape[1]
            K = np.block([[M.T @ M, Q.T], [Q, np.zeros((len(rows), len(rows)))]])
            sol = np.linalg.solve(K, np.concatenate([M.T @ rhs, vals]))[:nf]
            fr.CHECKS["limited_W%d_S%d_%s_window%d_ic_residual" % (W, S, "diag" if diagonal_only else "joint", windows)] = \
                float(np.max(np.abs(Q @ sol - vals)))
        else:
            sol = np.linalg.lstsq(M, rhs, rcond=None)[0]
        for j in range(axes):
            P[j, committed:c1] = sol[j * len(free):(j + 1) * len(free)]
        windows += 1
        committed = nxt
        k0 = start[nxt] if nxt < nc else R
    return P, windows


def limited(Ad, Bd, C, D, N, Nt, t, q, z, g, u0, names):
    """Joint and per-axis windowed solves for a few (W, S): coupled_limited_reference.json."""
    E = N.shape[0] - 1
    start, end = supports(g, DEGREE, E)
    cases = []
    for W, S in LIMITED_CASES:
        case = {"window_samples": W, "commit_samples": S, "axes": []}
        P, case["windows"] = windowed(Ad, Bd, C, D, N, Nt, t, q, z, start, end, DEGREE, W, S, False)
        Ps, _ = windowed(Ad, Bd, C, D, N, Nt, t, q, z, start, end, DEGREE, W, S, True)
        Y = sim(Ad, Bd, C, D, N @ P.T)
        Ys = sim(Ad, Bd, C, D, N @ Ps.T)
        for j in range(len(names)):
            case["axes"].append({
                "name": names[j],
                "control_points": (P[j] + u0[j]).tolist(),
                "predicted_output": (Y[:, j] + u0[j]).tolist(),
                "rms_error": fr.rms(t[j] - Y[:, j]),
                "max_error": float(np.max(np.abs(t[j] - Y[:, j]))),
                "per_axis_fbs_rms_error": fr.rms(t[j] - Ys[:, j]),
                "per_axis_fbs_max_error": float(np.max(np.abs(t[j] - Ys[:, j])))})
        cases.append(case)
        print("limited W=%d S=%d (%d windows): %s" % (W, S, case["windows"], ", ".join(
            "%s joint %.4g per-axis %.4g" % (a["name"], a["rms_error"], a["per_axis_fbs_rms_error"])
            for a in case["axes"])))
    return cases


def main():
    A, B, C, D = plant(PARAMS)
    fr.check("dc_gain_is_identity", np.max(np.abs(C @ np.linalg.solve(-A, B) - np.eye(2))), 1e-12)
    Ad, Bd = fr.zoh(A, B, TS)
    Ad2, Bd2, _, _, _ = sig.cont2discrete((A, B, C, D), TS, method="zoh")
    fr.check("zoh_vs_cont2discrete", max(np.max(np.abs(Ad - Ad2)), np.max(np.abs(Bd - Bd2))), 1e-12)
    xd = desired()
    E = SAMPLES - 1
    n = CONTROL_POINTS - 1
    g, mats = fr.basis(E, n, DEGREE, TS, rmax=2)
    N = mats[0]
    Nt = [[filtered(Ad, Bd, C, D, N, i, j) for j in range(2)] for i in range(2)]
    for i in range(2):
        for j in range(2):
            _, yy, _ = sig.dlsim((Ad, Bd[:, j:j + 1], C[i:i + 1], D[i:i + 1, j:j + 1], TS), N[:, 7])
            fr.check("filtered_vs_dlsim_%d%d" % (i, j),
                     np.max(np.abs(yy[:, 0] - Nt[i][j][:, 7])) / np.max(np.abs(Nt[i][j])), 1e-10)
    u0 = [xd[0][0], xd[1][0]]
    t = [xd[j] - u0[j] for j in range(2)]
    R = 2
    q = np.vstack([mats[r][0] for r in range(R + 1)])
    z = [fr.ic_rhs(xd[j], TS, R) for j in range(2)]
    nc = n + 1
    # joint
    M = np.block([[Nt[0][0], Nt[0][1]], [Nt[1][0], Nt[1][1]]])
    Q = np.zeros((2 * (R + 1), 2 * nc))
    Q[:R + 1, :nc] = q
    Q[R + 1:, nc:] = q
    P = fr.solve_kkt(M, np.concatenate(t), Q, np.concatenate(z), "joint")
    # per axis on the diagonal channels
    Ps = np.concatenate([fr.solve_kkt(Nt[j][j], t[j], q, z[j], "per_axis_%d" % j) for j in range(2)])
    U = np.column_stack([N @ P[:nc], N @ P[nc:]])
    Us = np.column_stack([N @ Ps[:nc], N @ Ps[nc:]])
    Y = sim(Ad, Bd, C, D, U)
    Ys = sim(Ad, Bd, C, D, Us)
    Yu = sim(Ad, Bd, C, D, np.column_stack(t))
    fr.check("joint_outputs_vs_dense", np.max(np.abs(Y[:, 0] - M[:E + 1] @ P)) / 30, 1e-10)
    names = ["x", "y"]
    axes = []
    for j in range(2):
        err = lambda YY: t[j] - YY[:, j]  # noqa: E731
        axes.append({
            "name": names[j],
            "control_points": (P[j * nc:(j + 1) * nc] + u0[j]).tolist(),
            "predicted_output": (Y[:, j] + u0[j]).tolist(),
            "rms_error": fr.rms(err(Y)), "max_error": float(np.max(np.abs(err(Y)))),
            "uncompensated_rms_error": fr.rms(err(Yu)),
            "uncompensated_max_error": float(np.max(np.abs(err(Yu)))),
            "per_axis_fbs_rms_error": fr.rms(err(Ys)),
            "per_axis_fbs_max_error": float(np.max(np.abs(err(Ys)))),
        })
    cross = {}
    for i in range(2):
        for j in range(2):
            if i != j:
                s = Nt[i][j] @ P[j * nc:(j + 1) * nc]
                cross["%s_from_%s" % (names[i], names[j])] = {"rms": fr.rms(s), "peak": float(np.max(np.abs(s)))}
    job = {
        "sample_time_s": TS,
        "axes": [{"name": names[j], "desired": xd[j].tolist()} for j in range(2)],
        "coupled": [{"axes": names, "plant": {
            "name": "hframe-xy",
            "model": {"type": "mimo_state_space", "a": A.tolist(), "b": B.tolist(),
                      "c": C.tolist(), "d": D.tolist()}}}],
        "spline": {"degree": DEGREE, "control_points": CONTROL_POINTS},
    }
    os.makedirs(DATA, exist_ok=True)
    with open(os.path.join(DATA, "hframe_job.json"), "w") as f:
        json.dump(job, f, separators=(",", ":"))
        f.write("\n")
    ref = {"source": "representative H-frame racking plant, see coupled_reference.py",
           "parameters": PARAMS, "A": A.tolist(), "B": B.tolist(), "C": C.tolist(),
           "sample_time_s": TS, "control_points": CONTROL_POINTS, "degree": DEGREE,
           "axes": axes, "cross_coupling": cross, "checks": fr.CHECKS}
    with open(os.path.join(HERE, "coupled_reference.json"), "w") as f:
        json.dump(ref, f, indent=1)
        f.write("\n")
    lim = {"source": "windowed joint scheme of coupled_reference.py's docstring on hframe_job.json",
           "cases": limited(Ad, Bd, C, D, N, Nt, t, q, z, g, u0, names), "checks": {
               k: v for k, v in fr.CHECKS.items() if k.startswith("limited_")}}
    with open(os.path.join(HERE, "coupled_limited_reference.json"), "w") as f:
        json.dump(lim, f, indent=1)
        f.write("\n")
    for a in axes:
        print("%s: uncompensated rms %.4g, per-axis FBS rms %.4g, joint FBS rms %.4g (max %.4g / %.4g / %.4g)" % (
            a["name"], a["uncompensated_rms_error"], a["per_axis_fbs_rms_error"], a["rms_error"],
            a["uncompensated_max_error"], a["per_axis_fbs_max_error"], a["max_error"]))
    print(cross)


if __name__ == "__main__":
    main()
