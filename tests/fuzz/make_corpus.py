#!/usr/bin/env python3
"""Writes the small seed corpus of the fuzz targets into corpus/{job,plant,frf_csv}/.

Seeds are valid inputs that reach each part of the codec (every model type, every job section)
kept small (a few hundred bytes) so that libFuzzer mutates them quickly. Re-run after changing
the contracts; the files are committed.
"""
import json
import math
import pathlib

here = pathlib.Path(__file__).resolve().parent
modal = {"type": "modal", "modes": [
    {"frequency_hz": 20.5, "damping_ratio": 0.09, "alpha": 16590, "beta": 0}]}


def desired(n=24):
    # A smooth rest-to-rest move, 0 -> 1 mm.
    return [round(0.5 - 0.5 * math.cos(math.pi * k / (n - 1)), 6) for k in range(n)]


plants = {
    "modal": {"name": "x", "model": modal},
    "modal_two": {"model": {"type": "modal", "modes": [
        {"frequency_hz": 20.5, "damping_ratio": 0.09, "alpha": 8295, "beta": 12},
        {"frequency_hz": 57.0, "damping_ratio": 0.03, "alpha": 64130, "beta": -3}]}},
    "transfer_function": {"model": {"type": "transfer_function",
                                    "numerator": [1000], "denominator": [1, 30, 1000]}},
    "zpk": {"model": {"type": "zpk", "zeros": [[-50, 0]],
                      "poles": [[-5, 30], [-5, -30], [-80, 0]], "gain": 1500}},
    "state_space": {"model": {"type": "state_space", "a": [[0, 1], [-1000, -20]],
                              "b": [[0], [1]], "c": [[1000, 0]], "d": [[0]]}},
    "discrete_tf": {"model": {"type": "discrete_transfer_function", "numerator": [0, 0.1],
                              "denominator": [1, -0.9], "sample_time_s": 0.001}},
    "frf": {"model": {"type": "frf", "modes": 1,
                      "frequency_hz": [1, 5, 10, 15, 20, 25, 30, 40, 60, 100],
                      "real": [1.0, 1.06, 1.31, 1.99, 2.4, -0.9, -0.75, -0.3, -0.12, -0.04],
                      "imag": [-0.01, -0.06, -0.22, -0.8, -3.1, -2.4, -0.6, -0.15, -0.04, -0.01]}},
    "frf_polar": {"model": {"type": "frf", "modes": 1, "band_hz": [1, 80],
                            "frequency_hz": [2, 8, 16, 20, 24, 40, 80],
                            "magnitude_db": [0.0, 1.5, 6.0, 14.7, 8.0, -8.0, -22.0],
                            "phase_deg": [-1, -5, -30, -88, -150, -172, -178]}},
    "io_data": {"model": {"type": "io_data", "modes": 1, "sample_time_s": 0.01,
                          "segment_length": 16, "overlap": 0.5,
                          "input": [math.sin(0.7 * k) + math.sin(2.3 * k) for k in range(64)],
                          "output": [0.9 * math.sin(0.7 * k - 0.2) for k in range(64)]}},
}

base_job = {"sample_time_s": 0.001,
            "axes": [{"name": "x", "desired": desired(), "plant": {"model": modal}}],
            "spline": {"degree": 3, "control_points": 8}}
jobs = {
    "minimal": base_job,
    "two_axes_plant_id": {**base_job, "axes": [
        base_job["axes"][0], {"name": "y", "desired": desired(), "plant_id": "stage-x"}]},
    "limits": {**base_job, "limits": {
        "command": {"velocity": 100, "acceleration": 8000, "jerk": None},
        "output": {"velocity": 120}}},
    "options": {**base_job, "initial_conditions": {"derivatives": -1},
                "tracking_weights": {"velocity": 0.01, "acceleration": 0},
                "settle_s": 0.005, "compare": ["zv", "zpetc"]},
    "limited_lookahead": {**base_job, "spline": {"degree": 2, "knot_spacing_samples": 4},
                          "initial_conditions": {"derivatives": 1},
                          "lookahead": {"mode": "limited", "window_samples": 16,
                                        "commit_samples": 8}},
    "knots_weights": {**base_job, "initial_conditions": {"derivatives": 0}, "spline": {
        "degree": 1, "knots": [0, 0, 0.5, 1, 1], "weights": [1, 2, 1]}},
    "tf_plant": {**base_job, "axes": [{"name": "x", "desired": desired(),
                                       "plant": plants["transfer_function"]}]},
}

csv = {
    "real_imag": "frequency_hz,real,imag\n1,1.0,-0.01\n10,1.3,-0.2\n20,2.4,-3.1\n40,-0.3,-0.15\n",
    "polar_units": "# measured\nfreq (Hz); magnitude [dB]; phase (deg)\n2;0;-1\n16;6;-30\n24;8;-150\n",
    "no_header_weights": "1 1.0 -0.01\n10 1.3 -0.2\n20 2.4 -3.1\n",
    "coherence": "f\tre\tim\tweights\tcoherence\n1\t1\t0\t1\t0.99\n5\t1.1\t-0.1\t2\t0.95\n",
}

for folder, items, suffix in (("plant", plants, "json"), ("job", jobs, "json"),
                              ("frf_csv", csv, "csv")):
    out = here / "corpus" / folder
    out.mkdir(parents=True, exist_ok=True)
    for name, value in items.items():
        text = value if isinstance(value, str) else json.dumps(value, separators=(",", ":"))
        (out / f"{name}.{suffix}").write_text(text)
print("corpus written to", here / "corpus")
