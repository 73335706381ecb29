#!/usr/bin/env python3
"""Plot table 4 of quell_bench_patent (scaling) as an SVG, Python standard library only.

    quell_bench_patent --csv scaling.csv > tables.md
    python3 tests/bench/plot_scaling.py scaling.csv tests/bench/scaling.svg

Four log-log panels: compensate CPU time and peak RSS against trajectory length (knot
spacing 200 samples), and against control points (at the fixed length of the control-point
sweep), full and limited look-ahead.
"""
import csv
import math
import sys

W, H = 900, 640           # whole figure, px
PW, PH = 340, 200         # one panel's plot area
ML, MT, GX, GY = 80, 50, 110, 100   # left/top margin, gaps between panels
COLOURS = {"full": "#1f77b4", "limited": "#d62728"}


def read(path):
    with open(path) as f:
        rows = [r for r in csv.DictReader(f) if r["ok"] == "1"]
    for r in rows:
        for k in ("samples", "control_points"):
            r[k] = int(r[k])
        for k in ("knot_spacing", "cpu_ms", "peak_rss_mb"):
            r[k] = float(r[k])
    return rows


def decades(lo, hi):
    a, b = math.floor(math.log10(lo)), math.ceil(math.log10(hi))
    if a == b:
        b += 1
    return a, b


def panel(out, x0, y0, title, xlabel, ylabel, series):
    xs = [x for pts in series.values() for x, _ in pts]
    ys = [y for pts in series.values() for _, y in pts]
    if not xs:
        return
    xa, xb = decades(min(xs), max(xs))
    ya, yb = decades(min(ys), max(ys))

    def px(x):
        return x0 + PW * (math.log10(x) - xa) / (xb - xa)

    def py(y):
        return y0 + PH - PH * (math.log10(y) - ya) / (yb - ya)

    out.append('<rect x="%d" y="%d" width="%d" height="%d" fill="none" stroke="#444"/>'
               % (x0, y0, PW, PH))
    for e in range(xa, xb + 1):
        x = px(10 ** e)
        out.append('<line x1="%.1f" y1="%d" x2="%.1f" y2="%d" stroke="#ddd"/>' % (x, y0, x, y0 + PH))
        out.append('<text x="%.1f" y="%d" text-anchor="middle">10<tspan dy="-6" font-size="9">%d'
                   '</tspan></text>' % (x, y0 + PH + 18, e))
    for e in range(ya, yb + 1):
        y = py(10 ** e)
        out.append('<line x1="%d" y1="%.1f" x2="%d" y2="%.1f" stroke="#ddd"/>' % (x0, y, x0 + PW, y))
        out.append('<text x="%d" y="%.1f" text-anchor="end">10<tspan dy="-6" font-size="9">%d'
                   '</tspan></text>' % (x0 - 6, y + 4, e))
    out.append('<text x="%d" y="%d" text-anchor="middle" font-weight="bold">%s</text>'
               % (x0 + PW / 2, y0 - 12, title))
    out.append('<text x="%d" y="%d" text-anchor="middle">%s</text>' % (x0 + PW / 2, y0 + PH + 38,
                                                                        xlabel))
    out.append('<text transform="translate(%d,%d) rotate(-90)" text-anchor="middle">%s</text>'
               % (x0 - 48, y0 + PH / 2, ylabel))
    for name, pts in series.items():
        pts = sorted(pts)
        c = COLOURS[name]
        out.append('<polyline fill="none" stroke="%s" stroke-width="2" points="%s"/>'
                   % (c, " ".join("%.1f,%.1f" % (px(x), py(y)) for x, y in pts)))
        for x, y in pts:
            out.append('<circle cx="%.1f" cy="%.1f" r="3" fill="%s"/>' % (px(x), py(y), c))


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: plot_scaling.py SCALING.csv OUT.svg")
    rows = read(sys.argv[1])
    by_len = [r for r in rows if r["knot_spacing"] == 200]
    cp_len = max((r["samples"] for r in rows if r["knot_spacing"] != 200), default=None)
    by_cp = [r for r in rows if r["samples"] == cp_len]

    def series(rs, xkey, ykey):
        s = {}
        for r in rs:
            s.setdefault(r["lookahead"], []).append((r[xkey], max(r[ykey], 1e-3)))
        return s

    out = ['<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d" '
           'font-family="sans-serif" font-size="12">' % (W, H),
           '<rect width="100%" height="100%" fill="white"/>']
    x1, x2 = ML, ML + PW + GX
    y1, y2 = MT, MT + PH + GY
    panel(out, x1, y1, "CPU time vs length (spacing 200)", "samples", "compensate CPU [ms]",
          series(by_len, "samples", "cpu_ms"))
    panel(out, x2, y1, "Peak memory vs length (spacing 200)", "samples", "peak RSS [MB]",
          series(by_len, "samples", "peak_rss_mb"))
    if cp_len:
        panel(out, x1, y2, "CPU time vs control points (%d samples)" % cp_len, "control points",
              "compensate CPU [ms]", series(by_cp, "control_points", "cpu_ms"))
        panel(out, x2, y2, "Peak memory vs control points (%d samples)" % cp_len,
              "control points", "peak RSS [MB]", series(by_cp, "control_points", "peak_rss_mb"))
    ly = H - 22
    for i, (name, c) in enumerate(COLOURS.items()):
        x = ML + i * 200
        out.append('<line x1="%d" y1="%d" x2="%d" y2="%d" stroke="%s" stroke-width="2"/>'
                   % (x, ly, x + 24, ly, c))
        out.append('<text x="%d" y="%d">%s look-ahead</text>' % (x + 30, ly + 4, name))
    out.append('<text x="%d" y="%d" fill="#666">quell_bench_patent table 4, one axis (seed X), '
               'degree 5, no limits</text>' % (ML + 400, ly + 4))
    out.append("</svg>")
    with open(sys.argv[2], "w") as f:
        f.write("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
