// The example the New job form can fill in: the seed's butterfly path on the X/Y stage of
// US 10,585,414 B2 (Table 1 modal plants; same path as tests/data/make_seed_job.py).

export const SEED_PLANTS = {
  x: { name: 'seed-stage-x', model: { type: 'modal', modes: [
    { frequency_hz: 20.52, damping_ratio: 0.092, alpha: 15797.5, beta: 54.3 },
    { frequency_hz: 34.94, damping_ratio: 0.540, alpha: -135160.6, beta: -587.7 },
    { frequency_hz: 42.53, damping_ratio: 0.029, alpha: 189225.5, beta: -60.5 },
    { frequency_hz: 42.60, damping_ratio: 0.007, alpha: 14633.4, beta: -67.9 }] } },
  y: { name: 'seed-stage-y', model: { type: 'modal', modes: [
    { frequency_hz: 17.86, damping_ratio: 0.120, alpha: 6709.0, beta: 310.4 },
    { frequency_hz: 25.70, damping_ratio: 0.021, alpha: 42872.2, beta: 169.4 },
    { frequency_hz: 30.66, damping_ratio: 0.440, alpha: -43178.2, beta: -1260.2 },
    { frequency_hz: 43.10, damping_ratio: 0.036, alpha: -966.3, beta: 7.5 }] } },
};

// Fay's butterfly in 1 s with a quintic time law, scaled to a peak axis velocity of 100 mm/s.
export function butterflyCsv(sampleTime = 0.001, duration = 1.0) {
  const n = Math.round(duration / sampleTime) + 1;
  const shape = (th) => {
    const r = Math.exp(Math.sin(th)) - 2 * Math.cos(4 * th) + Math.sin((2 * th - Math.PI) / 24) ** 5;
    return [r * Math.sin(th), r * Math.cos(th)];
  };
  const [x0, y0] = shape(0);
  const raw = [];
  for (let k = 0; k < n; k++) {
    const tau = (k * sampleTime) / duration;
    const s = 10 * tau ** 3 - 15 * tau ** 4 + 6 * tau ** 5;
    const [x, y] = shape(2 * Math.PI * s);
    raw.push([x - x0, y - y0]);
  }
  let peak = 0;
  for (let k = 1; k < n; k++) {
    peak = Math.max(peak, Math.abs(raw[k][0] - raw[k - 1][0]) / sampleTime, Math.abs(raw[k][1] - raw[k - 1][1]) / sampleTime);
  }
  const scale = 100 / peak;
  const lines = ['t,x,y'];
  raw.forEach(([x, y], k) => lines.push(`${(k * sampleTime).toFixed(6)},${(x * scale).toPrecision(10)},${(y * scale).toPrecision(10)}`));
  return lines.join('\n');
}

// The coupled-axes job of tests/data/coupled (claim 11), computed as
// tests/reference/coupled_reference.py writes it: a representative H-frame (H-bot) gantry whose
// racking (yaw) mode moves the tool in Y when X accelerates. States [x, y, θ, x', y', θ'];
// values chosen to resemble a desktop printer's axes, not measured.
const HFRAME = {
  mx_kg: 0.5, fx_hz: 35.0, zeta_x: 0.06,
  my_kg: 1.5, fy_hz: 22.0, zeta_y: 0.05,
  J_kg_m2: 0.004, fth_hz: 48.0, zeta_th: 0.04,
  e_m: 0.03, d_m: 0.02, a_m: 0.10, b_m: 0.01,
};

function hframePlant(P) {
  const [wx, wy, wt] = [P.fx_hz, P.fy_hz, P.fth_hz].map((f) => 2 * Math.PI * f);
  const [mx, my, J] = [P.mx_kg, P.my_kg, P.J_kg_m2];
  const [kx, ky, kt] = [mx * wx * wx, my * wy * wy, J * wt * wt];
  const [cx, cy, ct] = [2 * P.zeta_x * mx * wx, 2 * P.zeta_y * my * wy, 2 * P.zeta_th * J * wt];
  const { e_m: e, d_m: d, a_m: a, b_m: b } = P;
  const A = Array.from({ length: 6 }, (_, r) => Array.from({ length: 6 }, (__, c) => (r < 3 && c === r + 3 ? 1 : 0)));
  [A[3][0], A[3][3]] = [-kx / mx, -cx / mx];
  [A[4][1], A[4][4]] = [-ky / my, -cy / my];
  [A[5][0], A[5][1], A[5][2], A[5][5]] = [-e * kx / J, -d * ky / J, -kt / J, -ct / J];
  const B = Array.from({ length: 6 }, () => [0, 0]);
  B[3][0] = kx / mx;
  B[4][1] = ky / my;
  [B[5][0], B[5][1]] = [e * kx / J, d * ky / J];
  const C = [[1, 0, -b, 0, 0, 0], [0, 1, a, 0, 0, 0]];
  return { type: 'mimo_state_space', a: A, b: B, c: C, d: [[0, 0], [0, 0]] };
}

// 1 s at 1 kHz: X 30 mm out and back (quintic, 0.22 s each), Y 5 → 20 mm while X moves.
export function hframeJob() {
  const quintic = (t, t0, dur, x0, x1) => {
    const s = Math.min(1, Math.max(0, (t - t0) / dur));
    return x0 + (x1 - x0) * (10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5);
  };
  const round9 = (v) => Math.round(v * 1e9) / 1e9;
  const t = Array.from({ length: 1001 }, (_, k) => k * 0.001);
  return {
    sample_time_s: 0.001,
    axes: [
      { name: 'x', desired: t.map((v) => round9(quintic(v, 0.05, 0.22, 0, 30) + quintic(v, 0.55, 0.22, 0, -30))) },
      { name: 'y', desired: t.map((v) => round9(5 + quintic(v, 0.30, 0.35, 0, 15))) },
    ],
    coupled: [{ axes: ['x', 'y'], plant: { name: 'hframe-xy', model: hframePlant(HFRAME) } }],
    spline: { degree: 5, control_points: 101 },
  };
}
