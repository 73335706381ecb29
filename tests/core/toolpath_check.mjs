// Independent check of the planned trajectory (issue 17): runs the real `quell compensate` on
// a G-code program and checks the result's `toolpath` section against the program's own
// geometry, read here by a few lines of G-code parsing (G0 G1 G2 G3 G4 G28 G90 G91 G92 M82 M83,
// X Y Z E I J F P S), independent of the C++ reader and planner.
//
//   node toolpath_check.mjs QUELL PROGRAM.gcode MACHINE.json [--s-curve]
//   node toolpath_check.mjs QUELL --all MACHINE.json PROGRAM.gcode...   (ctest: each program,
//                                                  trapezoid and S-curve, in a child process)
//
// (i)   the planned path passes through every programmed end point: within the junction
//       deviation at corners, exactly at stops and tangent points (tolerances below);
// (ii)  samples on arcs lie within 1 um of the programmed circle (helix: and on its rise);
// (iii) per-axis velocity, acceleration (and jerk with --s-curve) by finite differences stay
//       within the machine's limits;
// (iv)  the duration is within 5 % above an independent time-optimal bound (forward/backward
//       pass over the programmed path, per-axis limits, junction-deviation corner speeds).
import { execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';

if (process.argv[3] === '--all') {
  const [quellPath, , machineFile, ...programs] = process.argv.slice(2);
  let bad = 0;
  for (const p of programs)
    for (const extra of [[], ['--s-curve']]) {
      try {
        const args = [fileURLToPath(import.meta.url), quellPath, p, machineFile, ...extra];
        execFileSync(process.execPath, args, { stdio: 'inherit' });
      } catch {
        bad++;
      }
    }
  process.exit(bad ? 1 : 0);
}

const [quell, program, machinePath, ...flags] = process.argv.slice(2);
const sCurve = flags.includes('--s-curve');
const AXES = ['x', 'y', 'z', 'e'];
let failures = 0;
const fail = (msg) => {
  failures++;
  console.log(`FAIL ${msg}`);
};

// ---- machine ----
const machine = JSON.parse(readFileSync(machinePath, 'utf8'));
if (sCurve) machine.profile = 's_curve';
const ts = machine.sample_time_s;
const lim = AXES.map((n) => machine.axes.find((a) => a.name === n));
const delta = machine.junction_deviation_mm ?? 0.013;
const mergeTol = machine.merge_tolerance_mm ?? 0.001;
const rapid = machine.rapid_feed_mm_s > 0 ? machine.rapid_feed_mm_s : Infinity;
const home = AXES.map((_, i) => lim[i]?.home ?? 0);

// ---- G-code ----
function parse(text) {
  const moves = [];
  let pos = [...home];
  let absolute = true, absE = true, mode = 1, feed = 0, stopNext = true;
  for (const raw of text.split('\n')) {
    const line = raw.replace(/\(.*?\)/g, '').replace(/;.*/, '').trim().toUpperCase();
    if (!line) continue;
    const words = [...line.matchAll(/([A-Z])\s*([-+]?[0-9]*\.?[0-9]+)/g)].map((m) => [m[1], +m[2]]);
    const w = Object.fromEntries(words.filter(([l]) => l !== 'G' && l !== 'M'));
    const gs = words.filter(([l]) => l === 'G').map(([, v]) => v);
    const ms = words.filter(([l]) => l === 'M').map(([, v]) => v);
    if (ms.some((m) => [109, 190, 400].includes(m))) stopNext = true;
    if (ms.includes(82)) absE = true;
    if (ms.includes(83)) absE = false;
    if (w.F !== undefined) feed = w.F / 60;
    let motion = null;
    for (const g of gs) {
      if (g === 90) absolute = true;
      else if (g === 91) absolute = false;
      else if (g === 92) {
        AXES.forEach((a, i) => {
          if (w[a.toUpperCase()] !== undefined) pos[i] = w[a.toUpperCase()];
        });
        motion = 'none';
      } else if (g === 4) {
        moves.push({ kind: 'dwell', dwell: w.P !== undefined ? w.P / 1000 : (w.S ?? 0) });
        motion = 'none';
      }
      else if (g === 28) {
        const named = ['X', 'Y', 'Z'].filter((a) => w[a] !== undefined);
        const end = [...pos];
        for (const a of named.length ? named : ['X', 'Y', 'Z'])
          end['XYZ'.indexOf(a)] = home['XYZ'.indexOf(a)];
        if (end.some((v, i) => v !== pos[i]))
          moves.push({ kind: 'line', start: [...pos], end, feed: rapid, stopBefore: true });
        pos = [...end];
        stopNext = true; // the planner stops where the machine waits (after homing too)
        motion = 'none';
      } else if (g <= 3) { mode = g; motion = g; }
    }
    if (motion === 'none') continue;
    if (motion === null && !['X', 'Y', 'Z', 'E'].some((a) => w[a] !== undefined)) continue;
    if (motion === null) motion = mode;
    const end = [...pos];
    AXES.forEach((a, i) => {
      const v = w[a.toUpperCase()];
      if (v === undefined) return;
      end[i] = (i === 3 ? absE && absolute : absolute) ? v : pos[i] + v;
    });
    if (end.every((v, i) => v === pos[i])) continue;
    const m = {
      kind: motion <= 1 ? 'line' : 'arc',
      start: [...pos],
      end,
      feed: motion === 0 ? rapid : feed,
      stopBefore: stopNext,
    };
    stopNext = false;
    if (motion >= 2) {
      const cx = pos[0] + (w.I ?? 0), cy = pos[1] + (w.J ?? 0);
      const r = Math.hypot(pos[0] - cx, pos[1] - cy);
      const a0 = Math.atan2(pos[1] - cy, pos[0] - cx);
      let sweep = Math.atan2(end[1] - cy, end[0] - cx) - a0;
      if (motion === 3) while (sweep <= 1e-12) sweep += 2 * Math.PI;
      else while (sweep >= -1e-12) sweep -= 2 * Math.PI;
      Object.assign(m, { cx, cy, r, a0, sweep, rise: end[2] - pos[2] });
    }
    moves.push(m);
    pos = [...end];
  }
  return moves;
}

// Geometry of a move at arc length s: position, unit tangent d (E: per mm of path), and the
// second derivative n = d(d)/ds (the curvature vector).
function moveLength(m) {
  if (m.kind === 'line') {
    const l = Math.hypot(m.end[0] - m.start[0], m.end[1] - m.start[1], m.end[2] - m.start[2]);
    return l > 1e-9 ? l : Math.abs(m.end[3] - m.start[3]);
  }
  return Math.hypot(m.r * m.sweep, m.rise);
}
function geometry(m, s) {
  const L = moveLength(m);
  const eRate = (m.end[3] - m.start[3]) / L;
  if (m.kind === 'line') {
    const xyzL = Math.hypot(m.end[0] - m.start[0], m.end[1] - m.start[1], m.end[2] - m.start[2]);
    if (xyzL <= 1e-9) return { d: [0, 0, 0, Math.sign(eRate)], n: [0, 0, 0, 0] };
    return { d: [0, 1, 2].map((i) => (m.end[i] - m.start[i]) / L).concat(eRate), n: [0, 0, 0, 0] };
  }
  const phi = m.a0 + (m.sweep * s) / L, k = m.sweep / L;
  return {
    d: [-m.r * k * Math.sin(phi), m.r * k * Math.cos(phi), m.rise / L, eRate],
    n: [-m.r * k * k * Math.cos(phi), -m.r * k * k * Math.sin(phi), 0, 0],
  };
}

// ---- run quell ----
const dir = mkdtempSync(join(tmpdir(), 'quell-toolpath-check-'));
writeFileSync(join(dir, 'machine.json'), JSON.stringify(machine));
const run = ['compensate', program, '--machine', join(dir, 'machine.json')];
execFileSync(quell, [...run, '-o', join(dir, 'result.json')], {
  stdio: ['ignore', 'ignore', 'inherit'],
});
const tp = JSON.parse(readFileSync(join(dir, 'result.json'), 'utf8')).toolpath;
const P = AXES.map((a) => tp.axes.find((x) => x.name === a).planned);
const N = P[0].length;
console.log(
  `${program}: ${tp.profile}, ${N} samples, duration ${tp.duration_s.toFixed(4)} s, ` +
    `${tp.blends} blends, ${tp.stops} stops, K ${tp.smoothing_samples}`,
);

const moves = parse(readFileSync(program, 'utf8'));
const paths = moves.filter((m) => m.kind !== 'dwell');
const aMaxXYZ = Math.max(...[0, 1, 2].map((i) => lim[i].acceleration));

// ---- (i) end points ----
// On the trapezoid plan: the S-curve's moving average delays the path by (K - 1) / 2 samples
// and rounds it by up to max_smoothing_deviation_mm (reported), so it is checked by (iii), (iv).
const geometric = !sCurve;
// Sampled polyline vs the planned curve: a chord of a curve of radius R between samples at
// speed v sags v^2 Ts^2 / (8 R) <= a Ts^2 / 8 (v^2 <= a R on any curve). At a stop or a tangent
// point the planned path goes through the point, so only that sag (and the S-curve's reported
// rounding) is allowed. At a corner the junction-deviation blend is the circle tangent to both
// lines whose distance from the corner is R / sin(theta/2) - R = delta exactly (a blend
// shortened for a short segment passes nearer); merged short moves add merge_tolerance_mm.
const sag = (aMaxXYZ * ts * ts) / 8;
const tolExact = sag + 1e-9;
const tolCorner = delta + mergeTol + sag + 1e-9;
const mergeLength = machine.merge_length_mm ?? 0.5;
function distToSegment(p, k) {
  const a = [0, 1, 2].map((i) => P[i][k]), b = [0, 1, 2].map((i) => P[i][k + 1]);
  const ab = b.map((v, i) => v - a[i]), ap = p.map((v, i) => v - a[i]);
  const l2 = ab.reduce((s, v) => s + v * v, 0);
  const t = l2 > 0 ? Math.min(1, Math.max(0, ap.reduce((s, v, i) => s + v * ab[i], 0) / l2)) : 0;
  return Math.hypot(...ap.map((v, i) => v - t * ab[i]));
}
const corner = []; // per path move: {angle at its end, stop at its end}
for (let j = 0; j < paths.length; j++) {
  const m = paths[j], nx = paths[j + 1];
  const ta = geometry(m, moveLength(m)).d, tb = nx ? geometry(nx, 0).d : null;
  const eOnly = (g) => g.d[0] === 0 && g.d[1] === 0 && g.d[2] === 0;
  const stop = !nx || nx.stopBefore || eOnly({ d: ta }) || eOnly({ d: tb });
  let phi = 0;
  if (!stop) {
    const u = ta.slice(0, 3), v = tb.slice(0, 3);
    const c = u.reduce((s, x, i) => s + x * v[i], 0) / Math.hypot(...u) / Math.hypot(...v);
    phi = Math.acos(Math.max(-1, Math.min(1, c)));
  }
  corner.push({ phi, stop: stop || phi >= Math.PI - 1e-9 });
}
if (geometric) {
let k = 0, worstCorner = 0, worstExact = 0, since = 0;
const S = [0]; // planned XYZ travel at each sample
for (let q = 1; q < N; q++)
  S.push(S[q - 1] + Math.hypot(...[0, 1, 2].map((i) => P[i][q] - P[i][q - 1])));
const matched = [];
for (let j = 0; j < paths.length; j++) {
  const m = paths[j], p = m.end.slice(0, 3);
  const isCorner = !corner[j].stop && corner[j].phi > 1e-7;
  // The end of a short line followed by another may be a vertex merged away: within
  // merge_tolerance_mm of the merged line, which a neighbouring blend may have cut (delta).
  const short = (x) => x && x.kind === 'line' && moveLength(x) < mergeLength;
  const loose = isCorner || (short(m) && short(paths[j + 1]));
  const tol = loose ? tolCorner : tolExact;
  // First sample segment at or after the previous match within the tolerance, then on to the
  // local minimum; a full circle must first go half way round. The search stops after the
  // programmed length since the last end point found (+ 1 um) of planned travel from the end of
  // its sample segment: the planned path is no longer than the program's (blends cut corners),
  // so a later pass over the same point cannot stand in for a missed one.
  since += moveLength(m);
  const limit = S[Math.min(k + 1, N - 1)] + since + 1e-3;
  let start = k;
  if (m.kind === 'arc' && Math.abs(m.sweep) > Math.PI) {
    const mid = m.a0 + m.sweep / 2;
    const zMid = (m.start[2] + m.end[2]) / 2;
    const far = [m.cx + m.r * Math.cos(mid), m.cy + m.r * Math.sin(mid), zMid];
    while (start < N - 2 && distToSegment(far, start) > 1e-3) start++;
  }
  let q = start;
  while (q < N - 1 && S[q] <= limit && distToSegment(p, q) > tol) q++;
  if (q >= N - 1 || distToSegment(p, q) > tol) {
    const at = p.map((x) => x.toFixed(3));
    fail(`(i) end point of move ${j} (${at}) not reached within ${tol.toExponential(2)} mm`);
    matched.push(k);
    continue;
  }
  while (q + 1 < N - 1 && distToSegment(p, q + 1) <= distToSegment(p, q)) q++;
  const d = distToSegment(p, q);
  if (loose) worstCorner = Math.max(worstCorner, d);
  else worstExact = Math.max(worstExact, d);
  matched.push(q);
  since = 0;
  k = q;
}
const um = (x, digits = 4) => (x * 1e3).toFixed(digits);
console.log(
  `(i)   ${paths.length} end points: corners and merged vertices within ${um(worstCorner)} um ` +
    `(tolerance ${um(tolCorner)} um), stops/tangent points within ${um(worstExact)} um ` +
    `(tolerance ${um(tolExact)} um)`,
);

// ---- (ii) arcs ----
let arcSamples = 0, worstArc = 0;
const tolArc = 1e-3;
for (let j = 0; j < paths.length; j++) {
  const m = paths[j];
  if (m.kind !== 'arc') continue;
  const from = j > 0 ? matched[j - 1] + 2 : 0, to = matched[j] - 1; // samples strictly inside
  let unwrap = m.a0, last = m.a0;
  for (let q = from; q <= to; q++) {
    const dx = P[0][q] - m.cx, dy = P[1][q] - m.cy;
    let a = Math.atan2(dy, dx);
    while (a - last > Math.PI) a -= 2 * Math.PI;
    while (a - last < -Math.PI) a += 2 * Math.PI;
    last = a; unwrap = a;
    const radial = Math.abs(Math.hypot(dx, dy) - m.r);
    const frac = (unwrap - m.a0) / m.sweep;
    const axial = Math.abs(P[2][q] - (m.start[2] + m.rise * frac));
    const e = Math.max(radial, m.rise !== 0 ? axial : 0);
    worstArc = Math.max(worstArc, e);
    arcSamples++;
  }
}
const arcs = paths.filter((m) => m.kind === 'arc').length;
if (worstArc > tolArc) fail(`(ii) an arc sample is ${um(worstArc)} um off its circle`);
console.log(
  `(ii)  ${arcSamples} samples on ${arcs} programmed arcs: within ` +
    `${(worstArc * 1e3).toExponential(2)} um of the circle (tolerance ${um(tolArc)} um)`,
);
} else {
  const rounding = (tp.max_smoothing_deviation_mm * 1e3).toFixed(1);
  const k = tp.smoothing_samples;
  console.log(`(i), (ii) on the trapezoid plan (S-curve rounding ${rounding} um, K ${k})`);
}

// ---- (iii) finite differences ----
// A first difference is the mean velocity over the sample interval, a second difference a
// triangle-weighted mean of the acceleration over two intervals, a third of the jerk: each is
// within the bound the continuous trajectory keeps (a velocity step dv where the direction
// jumps adds dv / Ts to one second difference: the planner keeps that within a_i / 2). The
// tolerance covers only the rounding of positions (~1e-13 mm relative to 200 mm): 1e-6 of the
// limit plus 1e-11 mm / Ts^n.
const tolFD = (limit, n) => limit * 1e-6 + 1e-11 / ts ** n;
for (let i = 0; i < 4; i++) {
  const x = P[i], L = lim[i];
  let vm = 0, am = 0, jm = 0;
  for (let q = 0; q + 1 < N; q++) vm = Math.max(vm, Math.abs(x[q + 1] - x[q]) / ts);
  for (let q = 1; q + 1 < N; q++)
    am = Math.max(am, Math.abs(x[q + 1] - 2 * x[q] + x[q - 1]) / ts ** 2);
  for (let q = 1; q + 2 < N; q++)
    jm = Math.max(jm, Math.abs(x[q + 2] - 3 * x[q + 1] + 3 * x[q] - x[q - 1]) / ts ** 3);
  const jerkChecked = sCurve && L.jerk !== undefined;
  let line = `(iii) ${AXES[i]}: |v| ${vm.toFixed(3)} / ${L.velocity}, ` +
    `|a| ${am.toFixed(2)} / ${L.acceleration}`;
  line += jerkChecked
    ? `, |j| ${jm.toFixed(0)} / ${L.jerk}`
    : `, |j| ${jm.toExponential(2)} (not limited: trapezoid)`;
  console.log(line);
  const name = AXES[i];
  if (vm > L.velocity + tolFD(L.velocity, 1)) fail(`(iii) ${name} velocity ${vm} > ${L.velocity}`);
  if (am > L.acceleration + tolFD(L.acceleration, 2))
    fail(`(iii) ${name} acceleration ${am} > ${L.acceleration}`);
  if (jerkChecked && jm > L.jerk + tolFD(L.jerk, 3))
    fail(`(iii) ${name} jerk ${jm} > ${L.jerk}`);
}

// ---- (iv) time-optimal bound ----
// The programmed path (no blends) on a grid of about 0.01 mm; at each point the speed cap
// from the feed, |d_i| v <= v_i, and the existence of a path acceleration a_t with
// |d_i a_t + n_i v^2| <= a_i for every axis (necessary for any profile); at each corner
// v <= sqrt(a delta sin(theta/2) / (1 - sin(theta/2))) (Klipper/Marlin), a the largest XYZ
// acceleration; v = 0 at stops. Forward pass with the largest a_t, backward with the smallest,
// each cell at constant path acceleration: t = 2 ds / (v0 + v1).
function accelRange(g, v) { // [lowest, highest] feasible a_t at speed v, or null
  let lo = -Infinity, hi = Infinity;
  for (let i = 0; i < 4; i++) {
    const A = lim[i].acceleration, d = g.d[i], c = g.n[i] * v * v;
    if (Math.abs(d) < 1e-15) { if (Math.abs(c) > A * (1 + 1e-12)) return null; continue; }
    const a1 = (-A - c) / d, a2 = (A - c) / d;
    lo = Math.max(lo, Math.min(a1, a2)); hi = Math.min(hi, Math.max(a1, a2));
  }
  return lo <= hi ? [lo, hi] : null;
}
function speedCap(m, g) {
  let v = m.feed > 0 ? m.feed : Infinity;
  for (let i = 0; i < 4; i++)
    if (Math.abs(g.d[i]) > 1e-15) v = Math.min(v, lim[i].velocity / Math.abs(g.d[i]));
  if (!accelRange(g, v)) {
    let a = 0, b = v; // bisection: the feasible speeds are an interval from 0
    for (let it = 0; it < 60; it++) {
      const c = (a + b) / 2;
      if (accelRange(g, c)) a = c;
      else b = c;
    }
    v = a;
  }
  return v;
}
const pts = []; // {g, vmax, ds (to next)}
let dwell = 0;
for (const m of moves) if (m.kind === 'dwell') dwell += m.dwell;
for (let j = 0; j < paths.length; j++) {
  const m = paths[j], L = moveLength(m), n = Math.max(2, Math.ceil(L / 0.01));
  for (let c = 0; c < n; c++) {
    const s = (L * c) / n, g = geometry(m, s);
    let vmax = speedCap(m, g);
    if (c === 0) {
      if (j === 0 || paths[j - 1] === undefined || corner[j - 1].stop) vmax = 0;
      else if (corner[j - 1].phi > 1e-9) {
        const sh = Math.cos(corner[j - 1].phi / 2); // sin(theta/2), theta = pi - phi
        const cornerSpeed = Math.sqrt((aMaxXYZ * delta * sh) / (1 - sh));
        vmax = Math.min(vmax, pts[pts.length - 1].vmax, cornerSpeed);
      } else vmax = Math.min(vmax, pts[pts.length - 1].vmax);
      if (j > 0) pts.pop(); // the junction point: one point with the lower cap
    }
    pts.push({ g, vmax, ds: L / n });
  }
  pts.push({ g: geometry(m, L), vmax: speedCap(m, geometry(m, L)), ds: 0 });
}
pts[pts.length - 1].vmax = 0;
const v = pts.map((p) => p.vmax);
for (let q = 0; q + 1 < v.length; q++) {
  const r = accelRange(pts[q].g, v[q]);
  const up = r ? Math.max(0, r[1]) : 0;
  v[q + 1] = Math.min(v[q + 1], Math.sqrt(v[q] * v[q] + 2 * up * pts[q].ds));
}
for (let q = v.length - 1; q > 0; q--) {
  const r = accelRange(pts[q].g, v[q]);
  const down = r ? Math.max(0, -r[0]) : 0;
  v[q - 1] = Math.min(v[q - 1], Math.sqrt(v[q] * v[q] + 2 * down * pts[q - 1].ds));
}
let bound = dwell;
for (let q = 0; q + 1 < v.length; q++)
  if (pts[q].ds > 0) bound += (2 * pts[q].ds) / (v[q] + v[q + 1]);
const ratio = tp.duration_s / bound;
console.log(
  `(iv)  planned ${tp.duration_s.toFixed(4)} s, time-optimal bound ${bound.toFixed(4)} s ` +
    `(${pts.length} grid points), planned / bound = ${ratio.toFixed(4)}`,
);
if (!(tp.duration_s >= bound * (1 - 1e-3)))
  fail(`(iv) planned ${tp.duration_s} s is below the lower bound ${bound} s`);
if (!(tp.duration_s <= 1.05 * bound))
  fail(`(iv) planned ${tp.duration_s} s is more than 5 % above the bound ${bound} s`);

console.log(failures ? `${failures} check(s) failed` : 'all checks passed');
process.exit(failures ? 1 : 0);
