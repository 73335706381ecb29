#!/usr/bin/python3
"""Independent numpy/scipy reference for the online-learning stream test
(tests/core/online_learning_test.cpp, tests/dds/stream_learning_test.cpp): the limited
look-ahead FBS of claim 2 run on the TRUE plant of each corner, and the RMS tracking error of
the true (noise-free) output over the stream's last second.  Writes
tests/reference/stream_learning_reference.json.  Re-run from the repository root:

    /usr/bin/python3 tests/reference/stream_learning_reference.py     # ~1 min

The stream: the seed job's desired (tests/data/seed_butterfly_job.json, 10001 samples per
axis, Ts 1e-4) forward, then time-reversed, five times; every piece after the first drops its
first sample (it repeats the previous piece's last): 10001 + 9 * 10000 = 100001 samples.
Settings: degree 5, knots every h = 100 samples, window W = 2000, commit B = 1000, initial
conditions on derivatives 0..2, command limits |v| <= 100 mm/s, |a| <= 8000 mm/s^2.

Truth of a corner: every Table 1 mode with frequency x f (0.95 or 1.05) and damping ratio x d
(0.7 or 1.3), alpha and beta x f^2 (each mode keeps its static gain alpha / w^2).

Conventions (those of tests/reference/fbs_reference.py and of core/src/streaming.cpp, written
here from their definitions, not from the C++ code):
- Deviation form: u0 = x_d(0); targets x_d - u0; the plant rests at deviation 0.  At the end
  the desired is held at its last value for (m + 1) h samples (R = E + 1 + (m + 1) h samples
  in all); only the real samples are commands.
- Columns: B-splines of degree m on knots (in samples) m + 1 zeros, then h, 2h, ...: column j
  has support [max(0, (j - m) h), (j + 1) h); n = max(m + 1, (R - 1) // h + m) columns.
  Derivatives in time units (d/dt = d/dk / Ts).
- Plant: each mode (alpha + beta s) / (s^2 + 2 zeta w s + w^2) ZOH-discretized on its own
  (scipy.signal.cont2discrete), filtered with scipy.signal.lfilter, outputs summed (the same
  as the ZOH of the block-diagonal sum: ZOH acts on the input).
- Window at (k0, c) (c columns committed): k1 = min(R, k0 + W); free columns c .. c1 - 1,
  where column j is free while start(j) + (end(j) - start(j)) // (m + 1) < k1 (at least one
  whole knot span in the window), at least one, all of them in the last window (k1 = R).
  Commit c .. next - 1: next = c + 1, then more while end(next) <= k0 + B (all in the last
  window); the next window starts at k0' = start(next).  The window solves
  min || x_d - u0 - y_committed - F p_free ||^2 over [k0, k1), y_committed the (carried) plant
  output of the committed columns, F the free columns' responses from rest at k0; the first
  window (k0 = 0) with N_r(0) p = z_r, r = 0..2 (z of fbs_reference.py); limits on every
  window sample: |N_1 p| <= 100, |N_2 p| <= 8000 (committed part as offset).  The QP: cutting
  planes (most violated samples added until none is violated by more than 1e-9 relative), each
  solved exactly as a least-distance problem through NNLS (Lawson & Hanson, ch. 23).
- The plant state is carried by filtering the committed command with lfilter's state (zi).
- Metric: RMS of x_d - y_true over the last 10000 samples (1 s), y_true = u0 + G_true(u - u0)
  from rest, noise-free.

Also written: the same with the nominal (Table 1) model driving the stream but the true plant
executing it ("nominal_model"), i.e. what the stream does without learning.
"""
import json
import math
import os
import sys
import time

import numpy as np
import scipy.linalg as sla
import scipy.signal as sig
from scipy.interpolate import BSpline
from scipy.optimize import nnls

HERE = os.path.dirname(os.path.abspath(__file__))
JOB = os.path.normpath(os.path.join(HERE, "..", "data", "seed_butterfly_job.json"))
OUT = os.path.join(HERE, "stream_learning_reference.json")

M_DEG, H, W, B = 5, 100, 2000, 1000
V_LIMIT, A_LIMIT = 100.0, 8000.0
REPEATS = 5
LAST_SAMPLES = 10000
CORNERS = [(0.95, 0.7), (0.95, 1.3), (1.05, 0.7), (1.05, 1.3)]


def stream_of(desired):
    x = np.asarray(desired, float)
    pieces = [x]
    for i in range(1, 2 * REPEATS):
        piece = x[::-1] if i % 2 else x
        pieces.append(piece[1:])
    return np.concatenate(pieces)


def corner_modes(modes, f, d):
    return [{"frequency_hz": m["frequency_hz"] * f, "damping_ratio": m["damping_ratio"] * d,
             "alpha": m["alpha"] * f * f, "beta": m["beta"] * f * f} for m in modes]


class Plant:
    """Sum of ZOH-discretized modes, each filtered with lfilter (state carried as zi)."""

    def __init__(self, modes, ts):
        self.sections = []
        for md in modes:
            w = 2 * math.pi * md["frequency_hz"]
            num = [md["beta"], md["alpha"]]
            den = [1.0, 2 * md["damping_ratio"] * w, w * w]
            bd, ad, _ = sig.cont2discrete((num, den), ts, method="zoh")
            self.sections.append((np.ravel(bd), np.ravel(ad)))

    def zero_state(self):
        return [np.zeros(max(len(a), len(b)) - 1) for b, a in self.sections]

    def run(self, u, state=None):
        """Output for input u from `state` (None: rest) and the state after it."""
        state = state or self.zero_state()
        y = np.zeros(len(u))
        after = []
        for (b, a), zi in zip(self.sections, state):
            yi, zf = sig.lfilter(b, a, u, zi=zi)
            y += yi
            after.append(zf)
        return y, after


class Columns:
    """Clamped-start uniform B-spline columns in sample units; tables for columns 0..m."""

    def __init__(self, m, h, ts):
        self.m, self.h = m, h
        # A clamped spline long enough that its far end leaves columns 0..m alone.
        spans = 3 * m + 3
        knots = np.concatenate([np.zeros(m + 1), h * np.arange(1, spans, dtype=float),
                                np.full(m + 1, float(spans * h))])
        nb = len(knots) - m - 1
        spline = BSpline(knots, np.eye(nb), m)
        self.tables = []
        for j in range(m + 1):
            k = np.arange(self.start(j), self.end(j), dtype=float)
            rows = [spline(k)[:, j]]
            for r in (1, 2):
                rows.append(spline.derivative(r)(k)[:, j] / ts**r)
            self.tables.append(rows)

    def start(self, j):
        return 0 if j <= self.m else (j - self.m) * self.h

    def end(self, j):
        return (j + 1) * self.h

    def values(self, j, r):
        return self.tables[min(j, self.m)][r]

    def count(self, samples):
        return max(self.m + 1, (samples - 1) // self.h + self.m)


def ldp_projection(y_star, Wm, h):
    """argmin ||y - y_star|| s.t. Wm y <= h (least distance via NNLS, Lawson & Hanson)."""
    if Wm.shape[0] == 0:
        return y_star
    G = -Wm
    hv = Wm @ y_star - h  # constraint on v = y - y_star: G v >= hv
    n = len(y_star)
    E = np.vstack([G.T, hv[None, :]])
    f = np.zeros(n + 1)
    f[n] = 1.0
    u, _ = nnls(E, f, maxiter=50 * E.shape[1] + 100)
    r = E @ u - f
    if abs(r[n]) < 1e-14:
        sys.exit("reference QP infeasible")
    return y_star - r[:n] / r[n]


def solve_window(F, target, eq, limits):
    """min ||F p - target||^2, Q p = z, each (L, offset, bound): |L p + offset| <= bound."""
    nf = F.shape[1]
    if eq is not None:
        Q, z = eq
        p0 = np.linalg.lstsq(Q, z, rcond=None)[0]
        Z = sla.null_space(Q)
    else:
        p0, Z = np.zeros(nf), np.eye(nf)
    Qf, Rf = np.linalg.qr(F @ Z)
    y_star = Qf.T @ (target - F @ p0)
    Rinv = sla.solve_triangular(Rf, np.eye(Rf.shape[0]))
    rows, rhs = [], []
    for _ in range(200):
        y = ldp_projection(y_star, np.array(rows).reshape(-1, len(y_star)), np.array(rhs))
        p = p0 + Z @ (Rinv @ y)
        worst, add = 1e-9, []
        for L, offset, bound in limits:
            v = L @ p + offset
            for sign in (1.0, -1.0):
                excess = (sign * v - bound) / bound
                k = int(np.argmax(excess))
                if excess[k] > worst * 0.5:
                    add.append((sign, L, offset, bound, k))
        if not add:
            return p
        for sign, L, offset, bound, k in add:
            # sign (L p + offset) <= bound in y: sign L (p0 + Z Rinv y) <= bound - sign offset
            a = sign * (L[k] @ Z @ Rinv)
            rows.append(a)
            rhs.append(bound - sign * offset[k] - sign * (L[k] @ p0))
    sys.exit("reference QP: no convergence")


def stream_lookahead(x, model, cols, ts):
    """Committed command (deviation form, R samples with the hold) of the limited look-ahead."""
    m = cols.m
    u0 = x[0]
    E1 = len(x)
    d = np.concatenate([x - u0, np.full((m + 1) * cols.h, x[-1] - u0)])
    R = len(d)
    n = cols.count(R)
    z = np.array([0.0, (-3 * x[0] + 4 * x[1] - x[2]) / (2 * ts),
                  (2 * x[0] - 5 * x[1] + 4 * x[2] - x[3]) / ts**2])
    p = np.zeros(n)
    ucomm = np.zeros((3, R + W))  # committed command and its derivatives, orders 0..2
    state = model.zero_state()
    k0, committed = 0, 0

    def column(j, r, lo, hi):
        """Column j's order-r values on samples [lo, hi)."""
        out = np.zeros(hi - lo)
        s, vals = cols.start(j), cols.values(j, r)
        a, b = max(s, lo), min(s + len(vals), hi)
        if b > a:
            out[a - lo:b - lo] = vals[a - s:b - s]
        return out

    while committed < n:
        k1 = min(R, k0 + W)
        c1 = committed
        while c1 < n and cols.start(c1) + (cols.end(c1) - cols.start(c1)) // (m + 1) < k1:
            c1 += 1
        c1 = max(c1, committed + 1)
        if k1 == R:
            c1 = n
        nxt = committed + 1
        while nxt < c1 and cols.end(nxt) <= k0 + B:
            nxt += 1
        if k1 == R:
            nxt = n
        k0_next = cols.start(nxt) if nxt < n else R
        free = range(committed, c1)
        # Output of the committed command over the window, from the carried state.
        y_comm, _ = model.run(ucomm[0, k0:k1], state)
        F = np.column_stack([model.run(column(j, 0, k0, k1))[0] for j in free])
        eq = None
        if k0 == 0:
            Q = np.array([[cols.values(j, r)[0] if cols.start(j) == 0 else 0.0 for j in free]
                          for r in range(3)])
            keep = np.abs(Q).max(axis=1) > 0
            eq = (Q[keep], z[keep])
        limits = []
        for r, bound in ((1, V_LIMIT), (2, A_LIMIT)):
            L = np.column_stack([column(j, r, k0, k1) for j in free])
            limits.append((L, ucomm[r, k0:k1], bound))
        pf = solve_window(F, d[k0:k1] - y_comm, eq, limits)
        p[committed:c1] = pf
        for j in range(committed, nxt):
            s, e = cols.start(j), cols.end(j)
            for r in range(3):
                ucomm[r, s:e] += p[j] * cols.values(j, r)
        _, state = model.run(ucomm[0, k0:k0_next], state)
        committed, k0 = nxt, k0_next
    return ucomm[:, :E1], u0


def last_second_rms(x, u_dev, u0, truth):
    y = u0 + truth.run(u_dev)[0]
    e = x - y
    return float(np.sqrt(np.mean(e[-LAST_SAMPLES:] ** 2))), float(np.sqrt(np.mean(e**2)))


def main():
    start = time.time()
    with open(JOB) as f:
        job = json.load(f)
    ts = job["sample_time_s"]
    cols = Columns(M_DEG, H, ts)
    # Self-checks: partition of unity of the columns, derivatives against finite differences.
    E = 3000
    total = np.zeros(E)
    for j in range(cols.count(E)):
        s, vals = cols.start(j), cols.values(j, 0)
        b = min(s + len(vals), E)
        total[s:b] += vals[:b - s]
    assert np.max(np.abs(total[:E - (M_DEG + 1) * H] - 1)) < 1e-12, "partition of unity"
    v0, v1 = cols.values(M_DEG, 0), cols.values(M_DEG, 1)
    fd = np.gradient(v0, ts)
    assert np.max(np.abs(fd[5:-5] - v1[5:-5])) < 1e-4 * np.max(np.abs(v1)), "derivative"
    out = {"source": "tests/reference/stream_learning_reference.py (see its docstring)",
           "samples": None, "last_samples": LAST_SAMPLES, "corners": []}
    for f, dmp in CORNERS:
        entry = {"frequency_factor": f, "damping_factor": dmp, "axes": []}
        for axis in job["axes"]:
            x = stream_of(axis["desired"])
            out["samples"] = len(x)
            modes = axis["plant"]["model"]["modes"]
            truth = Plant(corner_modes(modes, f, dmp), ts)
            # The limited look-ahead with the true plant.
            u, u0 = stream_lookahead(x, truth, cols, ts)
            last, overall = last_second_rms(x, u[0], u0, truth)
            peak_v, peak_a = float(np.max(np.abs(u[1]))), float(np.max(np.abs(u[2])))
            assert peak_v <= V_LIMIT * (1 + 1e-8) and peak_a <= A_LIMIT * (1 + 1e-8), "limits"
            # The nominal model's stream executed by the true plant (no learning).
            un, _ = stream_lookahead(x, Plant(modes, ts), cols, ts)
            nominal_last, nominal_overall = last_second_rms(x, un[0], u0, truth)
            entry["axes"].append({
                "name": axis["name"],
                "true_model": {"last_second_rms_error": last, "rms_error": overall,
                               "command_peak_velocity": peak_v,
                               "command_peak_acceleration": peak_a,
                               "command_at": {str(k): float(u0 + u[0][k])
                                              for k in (0, 5000, 25000, 50000, 100000)}},
                "nominal_model": {"last_second_rms_error": nominal_last,
                                  "rms_error": nominal_overall}})
            print("f %.2f d %.1f %s: true model last second %.4g mm (all %.4g), nominal model "
                  "%.4g mm" % (f, dmp, axis["name"], last, overall, nominal_last), flush=True)
        out["corners"].append(entry)
    out["seconds"] = round(time.time() - start, 1)
    with open(OUT, "w") as fo:
        json.dump(out, fo, indent=1)
        fo.write("\n")
    print("wrote", OUT, "in", out["seconds"], "s")


if __name__ == "__main__":
    main()
