#!/usr/bin/python3
"""Reference FRF matrix of the H-frame plant for MIMO identification (issue 21, claim 11).

Writes tests/reference/mimo_frf_reference.json, read by tests/core/identify_mimo_test.cpp and
tests/integration/mimo_plants_test.cpp.  numpy only.  Re-run from the repository root:

    /usr/bin/python3 tests/reference/mimo_frf_reference.py

Plant: the mimo_state_space of tests/data/coupled/hframe_job.json (coupled_reference.py).
  exact:  H(j w) = C (j w I - A)^-1 B + D on 400 frequencies, 1..100 Hz (linear), one grid for
          all four channels; the true modes are the eigenvalues of A (f = |p| / 2 pi,
          zeta = -Re p / |p|).
  noisy:  H (1 + 0.01 (n1 + j n2) / sqrt 2), n ~ N(0, 1), seed 21: 1 % relative noise.
Bound on the identified frequencies from the noisy data: the Cramer-Rao bound of the model
    H_c(s) = sum_k R_kc / (s - p_k) + conj(R_kc) / (s - conj p_k)
(parameters per mode: Re p, Im p and the complex residue of each channel, 2 + 8 reals) with
the relative noise above (weighted residuals (H_fit - H) / |H| have std 0.01 / sqrt 2 per real
part): std(f_k) = sqrt(g^T F^-1 g), F = J^T J / s^2.  The C++ fit (vector fitting with weights
from the noisy data, residues then truncated to rank 1) is not an efficient estimator, so the
bound is 5 std(f_k), relative to f_k (a wrong or swapped pole misses it by orders; the
fit comes out at about 1 std).
"""
import json
import pathlib

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
job = json.loads((ROOT / "tests/data/coupled/hframe_job.json").read_text())
model = job["coupled"][0]["plant"]["model"]
A, B, C, D = (np.array(model[k], dtype=float) for k in ("a", "b", "c", "d"))
n_axes = B.shape[1]

frequency_hz = np.linspace(1.0, 100.0, 400)
s = 2j * np.pi * frequency_hz
H = np.stack([C @ np.linalg.solve(si * np.eye(A.shape[0]) - A, B) + D for si in s])  # K x o x i

# The true modes, one per complex pair, by frequency.
poles = np.linalg.eigvals(A)
poles = sorted((p for p in poles if p.imag > 0), key=abs)
true_frequency = [abs(p) / (2 * np.pi) for p in poles]
true_damping = [-p.real / abs(p) for p in poles]

# Residues R_k = lim (s - p_k) H(s) from the eigendecomposition (check of the partial fractions).
w, V = np.linalg.eig(A)
W = np.linalg.inv(V)
residues = []
for p in poles:
    k = int(np.argmin(abs(w - p)))
    residues.append(np.outer(C @ V[:, k], W[k, :] @ B))
H_pf = np.stack([sum(R / (si - p) + R.conj() / (si - p.conjugate()) for R, p in zip(residues, poles))
                 for si in s])
assert np.max(abs(H_pf - H)) < 1e-10 * np.max(abs(H)), "partial fractions disagree"

rng = np.random.default_rng(21)
noise = 0.01 * (rng.standard_normal(H.shape) + 1j * rng.standard_normal(H.shape)) / np.sqrt(2)
H_noisy = H * (1 + noise)

# Cramer-Rao bound of the frequencies (analytic Jacobian of the partial-fraction model).
columns = []
for R, p in zip(residues, poles):
    dp = np.stack([R / (si - p) ** 2 + R.conj() / (si - p.conjugate()) ** 2 for si in s])
    dpi = np.stack([1j * R / (si - p) ** 2 - 1j * R.conj() / (si - p.conjugate()) ** 2 for si in s])
    columns += [dp, dpi]  # d/d Re p, d/d Im p
    for i in range(n_axes):
        for j in range(n_axes):
            e = np.zeros_like(R)
            e[i, j] = 1
            columns.append(np.stack([e / (si - p) + e / (si - p.conjugate()) for si in s]))
            columns.append(np.stack([1j * e / (si - p) - 1j * e / (si - p.conjugate()) for si in s]))
scale = 1 / abs(H)
J = np.stack([(c * scale).ravel() for c in columns], axis=1)
J = np.vstack([J.real, J.imag])
sigma = 0.01 / np.sqrt(2)
cov = sigma**2 * np.linalg.inv(J.T @ J)
per_mode = 2 + 2 * n_axes * n_axes
frequency_std = []
for k, p in enumerate(poles):
    g = np.zeros(J.shape[1])
    g[k * per_mode] = p.real / (2 * np.pi * abs(p))
    g[k * per_mode + 1] = p.imag / (2 * np.pi * abs(p))
    frequency_std.append(float(np.sqrt(g @ cov @ g)))


def channels(values):
    return [[values[:, i, j].tolist() for j in range(n_axes)] for i in range(n_axes)]


def frf_matrix(values):
    return {"type": "frf_matrix", "frequency_hz": frequency_hz.tolist(), "modes": len(poles),
            "real": channels(values.real), "imag": channels(values.imag)}


out = {
    "source": "tests/reference/mimo_frf_reference.py on tests/data/coupled/hframe_job.json",
    "exact": frf_matrix(H),
    "noisy": frf_matrix(H_noisy),
    "true_frequency_hz": true_frequency,
    "true_damping_ratio": true_damping,
    "noise_relative": 0.01,
    "cramer_rao_frequency_std_hz": frequency_std,
    "noisy_frequency_bound_relative": [5 * sd / f for sd, f in zip(frequency_std, true_frequency)],
}
path = ROOT / "tests/reference/mimo_frf_reference.json"
path.write_text(json.dumps(out) + "\n")
print("modes", true_frequency, true_damping)
print("CRB std Hz", frequency_std, "bound rel", out["noisy_frequency_bound_relative"])
