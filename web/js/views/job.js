// One job: live progress while it runs, then its result as plots and a metrics table.

import { api, API, authFetch } from '../api.js';
import { h, shortId, chip, progressBar, timeAgo, errorBox, num, microns, factorText, isFinished, verdict } from '../format.js';
import { derivatives, decimateMinMax, solverStatus } from '../model.js';
import { PlotGroup, linePlot, xyPlot, COLORS } from '../plots.js';
import { measurementsSection } from './measurements.js';
import { learningStepPanel } from './learnstep.js';
import { toolpathSection } from './toolpath.js';
import { plotCard } from './plotcard.js';
import { coupledSection } from './coupled.js';

const MAX_POINTS = 2000;
const PLOT_SERIES = ['desired', 'command', 'predicted', 'uncompensated', 'error', 'contour', 'velocity', 'acceleration', 'spectrum'];

export async function render(root, [id]) {
  const head = h('div', { class: 'page-head' });
  const statusBox = h('div');
  const content = h('div', { id: 'job-content' });
  root.append(head, statusBox, content);

  let stopped = false;
  let timer = null;
  let groups = [];
  let shown = null;

  async function poll() {
    let job;
    try {
      job = await api.get(`/jobs/${encodeURIComponent(id)}`);
    } catch (error) {
      statusBox.replaceChildren(errorBox(error, error.status === 404 ? 'No such job' : 'Cannot read the job'));
      if (error.status !== 404 && !stopped) timer = setTimeout(poll, 2000);
      return;
    }
    if (stopped) return;
    renderHead(head, job, id, () => { clearTimeout(timer); poll(); });
    renderStatus(statusBox, job);
    if (!isFinished(job.status)) {
      timer = setTimeout(poll, 400);
      return;
    }
    if (shown !== job.status) {
      shown = job.status;
      if (job.status === 'succeeded') groups = await renderResult(content, job, id, () => stopped);
    }
  }
  await poll();
  return () => {
    stopped = true;
    clearTimeout(timer);
    for (const g of groups) g.destroy();
  };
}

function renderHead(head, job, id, refresh) {
  const running = !isFinished(job.status);
  const solver = solverStatus(job);
  const resultUrl = `${API}/jobs/${encodeURIComponent(id)}/result`;
  head.replaceChildren(...[
    h('a', { href: '#/jobs', class: 'sub' }, '← Jobs'),
    h('h1', {}, 'Job ', h('span', { class: 'mono', title: id }, shortId(id))),
    chip(job.status),
    solver ? h('span', { class: 'sub' }, 'solver ', chip(solver)) : null,
    h('span', { class: 'sub', title: job.created_at || '' }, job.created_at ? `created ${timeAgo(job.created_at)}` : ''),
    job.series_id && job.iteration > 0 ? h('span', { class: 'sub', id: 'job-series' }, `iteration ${job.iteration} of learning series `,
      h('a', { href: `#/series/${encodeURIComponent(job.series_id)}`, class: 'mono', title: job.series_id }, shortId(job.series_id))) : null,
    h('span', { class: 'spacer' }),
    job.status === 'succeeded' ? h('div', { class: 'toolbar' },
      h('a', { class: 'button', href: resultUrl, download: `quell-${shortId(id)}.json`, id: 'download-json' }, '⤓ Result JSON'),
      h('button', { id: 'download-csv', onclick: () => downloadCsv(id) }, '⤓ CSV')) : null,
    running ? h('button', {
      class: 'danger', id: 'cancel-job',
      onclick: async (e) => {
        e.target.disabled = true;
        try { await api.del(`/jobs/${encodeURIComponent(id)}`); } catch (error) { alert(error.message); }
        refresh();
      },
    }, 'Cancel job') : null].filter(Boolean));
}

// CSV needs `Accept: text/csv`, which a plain link cannot send: fetch it and save the blob.
async function downloadCsv(id) {
  const response = await authFetch(`${API}/jobs/${encodeURIComponent(id)}/result`, { headers: { Accept: 'text/csv' } });
  if (!response.ok) { alert(`CSV download failed: HTTP ${response.status}`); return; }
  const blob = await response.blob();
  const url = URL.createObjectURL(blob);
  const a = h('a', { href: url, download: `quell-${shortId(id)}.csv`, style: { display: 'none' } });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 5000);
}

function renderStatus(box, job) {
  if (job.status === 'queued' || job.status === 'running') {
    box.replaceChildren(h('div', { class: 'panel', id: 'job-progress' },
      h('div', { class: 'toolbar' },
        h('strong', {}, job.status === 'queued'
          ? `Waiting in the queue${Number.isFinite(job.queue_position) ? ` (${job.queue_position === 0 ? 'next' : `${job.queue_position} ahead`})` : ''}`
          : job.cancel_requested ? 'Cancelling…' : 'Compensating'),
        progressBar(job.progress, true),
        h('span', { class: 'sub' }, 'the result appears here when the solver finishes'))));
  } else if (job.status === 'failed') {
    const err = job.error || {};
    box.replaceChildren(errorBox({ message: err.message || job.message || 'The job failed without a message.', field: err.field }, 'Job failed'));
  } else if (job.status === 'cancelled') {
    box.replaceChildren(h('div', { class: 'alert info' }, 'This job was cancelled before it finished; it has no result.'));
  } else {
    box.replaceChildren();
  }
}

async function fetchOrNull(path) {
  try { return await api.get(path); } catch { return null; }
}

// Limits of the job's request when the service reports them; else those this browser submitted.
function limitsOf(job) {
  const request = job.request || job.job || {};
  const limits = request.limits || job.limits;
  if (limits) return { ...limits, source: 'service' };
  const remembered = rememberedLimits(job.id);
  return remembered ? { ...remembered, source: 'browser' } : { source: 'none' };
}

function rememberedLimits(id) {
  try { return JSON.parse(sessionStorage.getItem(`quell.limits.${id}`) || 'null'); } catch { return null; }
}

// Every axis of a plot series: [{name, values, uncompensated}] and its abscissa.
function lines(plot) {
  if (!plot) return null;
  const x = plot[plot.x] || plot.t || plot.frequency_hz || [];
  return { x, axes: plot.axes || [], yLabel: plot.y_label || '' };
}

const strided = (values, stride) => values.filter((_, i) => i % stride === 0 || i === values.length - 1);
const scaled = (values, k) => (values ? values.map((v) => (Number.isFinite(v) ? v * k : null)) : null);
const limitLines = (L) => (L ? [{ value: L, label: `+${num(L)}` }, { value: -L, label: `−${num(L)}` }] : []);

async function renderResult(content, job, id, isStopped) {
  const base = `/jobs/${encodeURIComponent(id)}`;
  content.replaceChildren(h('div', { class: 'panel sub' }, 'Loading the result…'));
  const [result, ...answers] = await Promise.all([
    fetchOrNull(`${base}/result?series=all`),
    // The spectrum is not decimated: min/max buckets would turn it into a zigzag on a dB scale.
    ...PLOT_SERIES.map((s) => fetchOrNull(`${base}/plot/${s}?max_points=${s === 'spectrum' ? 100000 : MAX_POINTS}`)),
  ]);
  if (isStopped()) return [];
  if (!result) {
    content.replaceChildren(errorBox({ message: 'The job succeeded but its result could not be read.' }));
    return [];
  }
  const plot = Object.fromEntries(PLOT_SERIES.map((s, i) => [s, lines(answers[i])]));
  // Only a job with coupled groups has the coupling series (any other answers 400).
  if (result.coupled && result.coupled.length) {
    plot.coupling = lines(await fetchOrNull(`${base}/plot/coupling?max_points=${MAX_POINTS}`));
    if (isStopped()) return [];
  }
  const axes = result.axes || [];
  const limits = limitsOf(job);
  const timeGroup = new PlotGroup('time');
  const specGroup = new PlotGroup('spec');
  const disposables = [timeGroup, specGroup];
  const missing = (what) => h('div', { class: 'plot-empty' }, `The service sent no ${what} series for this job.`);

  content.replaceChildren(metricsTable(result, limits));
  const coupled = coupledSection(result, plot, id, timeGroup);
  if (coupled) content.append(coupled);
  const baselines = baselinesPanel(result);
  if (baselines) content.append(baselines);
  const learning = learningStepPanel(result);
  if (learning) content.append(learning);
  const measurements = measurementsSection(job, result, id);
  disposables.push(measurements);
  content.append(measurements.el, measurements.overlay);
  measurements.start();

  // A toolpath job (issue 17): its layers, feed along the path and the G-code download.
  if (result.toolpath) {
    const toolpath = toolpathSection(result, id);
    disposables.push(toolpath);
    content.append(toolpath.el);
    toolpath.start();
  }

  // The XY path (first two axes) with the tracking and contour errors beside it.
  const errorStack = h('div', { class: 'stack' });
  if (axes.length >= 2) {
    const xy = xyCard(axes[0], axes[1], plot, id);
    disposables.push(xy);
    content.append(h('div', { class: 'section-title' }, 'Path and errors'), h('div', { class: 'grid grid-xy' }, xy.el, errorStack));
    xy.start();
  } else {
    content.append(h('div', { class: 'section-title' }, 'Errors'), errorStack);
  }
  const error = plot.error;
  const errorPlot = (key, title, dataKey) => plotCard(title, id, ['error'], (body) => {
    if (!error) return body.replaceChildren(missing('error'));
    return linePlot(body, {
      x: error.x, group: timeGroup, height: 165, yLabel: 'e [µm]',
      series: error.axes.map((a, i) => ({ label: a.name, values: scaled(a[dataKey], 1000), color: COLORS.axes[i % COLORS.axes.length] })),
    });
  }, key);
  errorStack.append(
    errorPlot('error-before', 'Tracking error before — uncompensated [µm]', 'uncompensated'),
    errorPlot('error-after', 'Tracking error after — FBS compensated [µm]', 'values'));
  if (axes.length >= 2) {
    errorStack.append(plotCard('Contour error [µm], log scale', id, ['contour'], (body) => {
      const c = plot.contour;
      if (!c || !c.axes.length) return body.replaceChildren(missing('contour'));
      const positive = (v) => (Number.isFinite(v) && v > 0 ? v * 1000 : null);
      return linePlot(body, {
        x: c.x, group: timeGroup, height: 165, yLabel: 'ε [µm]', logY: true,
        series: [
          { label: 'before (uncompensated)', values: (c.axes[0].uncompensated || []).map(positive), color: COLORS.uncompensated },
          { label: 'after (FBS)', values: c.axes[0].values.map(positive), color: COLORS.compensated },
        ],
      });
    }, 'contour'));
  }

  // Per-axis time plots.
  content.append(h('div', { class: 'section-title' }, 'Axes over time'));
  const axisGrid = h('div', { class: `grid ${axes.length > 1 ? 'grid-2' : ''}` });
  content.append(axisGrid);
  const byName = (p, name) => (p ? (p.axes.find((a) => a.name === name) || {}).values : null);
  axes.forEach((a) => {
    const x = plot.desired ? plot.desired.x : null;
    const series = [
      ['desired', 'desired', COLORS.desired, undefined, 1.6],
      ['uncompensated', 'output, uncompensated', COLORS.uncompensated, [5, 3], 1.3],
      ['command', 'command (FBS)', COLORS.command, undefined, 1.3],
      ['predicted', 'output, compensated', COLORS.compensated, undefined, 1.2],
    ].map(([key, label, color, dash, width]) => ({ label, color, dash, width, values: byName(plot[key], a.name) })).filter((s) => s.values);
    axisGrid.append(plotCard(`Axis ${a.name}: position`, id, ['desired', 'command', 'predicted', 'uncompensated'], (body) => {
      if (!x) return body.replaceChildren(missing('position'));
      return linePlot(body, { x, group: timeGroup, height: 230, yLabel: `${a.name} [mm]`, series });
    }, `axis-${a.name}`));
  });

  // Command kinematics against the limits: velocity and acceleration from the service, jerk here.
  const limitNote = limits.source === 'browser' ? ' (limits as submitted from this browser)' : limits.source === 'none' ? ' (the service did not report the job\'s limits)' : '';
  content.append(h('div', { class: 'section-title' }, `Command kinematics against the limits${limitNote}`));
  const kinGrid = h('div', { class: 'grid grid-3' });
  content.append(kinGrid);
  const jerk = jerkSeries(axes, result.sample_time_s);
  for (const [q, unit] of [['velocity', 'v [mm/s]'], ['acceleration', 'a [mm/s²]'], ['jerk', 'j [mm/s³]']]) {
    const L = limits.command && Number.isFinite(limits.command[q]) ? limits.command[q] : null;
    const data = q === 'jerk' ? jerk : plot[q];
    const title = `Command ${q}${L ? ` (limit ±${num(L)})` : ' (no limit)'}`;
    kinGrid.append(plotCard(title, id, q === 'jerk' ? [] : [q], (body) => {
      if (!data) return body.replaceChildren(missing(q));
      const series = [];
      data.axes.forEach((a, i) => {
        const color = COLORS.axes[i % COLORS.axes.length];
        if (a.uncompensated) series.push({ label: `${a.name} desired`, values: a.uncompensated, color, dash: [3, 3], width: 1 });
        series.push({ label: `${a.name} command`, values: a.values, color });
      });
      return linePlot(body, { x: data.x, group: timeGroup, height: 200, yLabel: unit, series, limits: limitLines(L) });
    }, `kin-${q}`));
  }

  // Spectrum of the predicted output acceleration, before and after.
  content.append(h('div', { class: 'section-title' }, 'Output acceleration spectrum'));
  content.append(spectrumCard(plot.spectrum, specGroup, id));
  return disposables;
}

// Jerk of the command and of the desired (= uncompensated command), min/max decimated.
function jerkSeries(axes, dt) {
  if (!axes.length || !axes[0].command) return null;
  const n = axes[0].command.length;
  const t = Array.from({ length: n }, (_, i) => i * dt);
  const out = { x: null, axes: [] };
  for (const a of axes) {
    const after = derivatives(a.command, dt)[2];
    const before = a.desired && a.desired.length === n ? derivatives(a.desired, dt)[2] : null;
    const d = decimateMinMax(t, before ? [after, before] : [after], MAX_POINTS);
    out.x = d.t;
    out.axes.push({ name: a.name, values: d.ys[0], uncompensated: before ? d.ys[1] : undefined });
  }
  return out;
}

// The path in the plane of two axes, each output drawn as desired + k·(output − desired).
function xyCard(ax, ay, plot, id) {
  const body = h('div', { class: 'plot-body' });
  const select = h('select', { id: 'magnify', 'aria-label': 'Error magnification' },
    ...[1, 10, 30, 100, 300, 1000].map((k) => h('option', { value: k, selected: k === 10 }, `×${k}`)));
  // Full-rate arrays from the result, thinned by a stride so x and y stay the same sample.
  const full = ax.desired && ay.desired;
  const n = full ? ax.desired.length : 0;
  const stride = Math.max(1, Math.ceil(n / 3000));
  const take = (a, key) => (a[key] ? strided(a[key], stride) : null);
  const src = full
    ? { xd: take(ax, 'desired'), yd: take(ay, 'desired'), xu: take(ax, 'uncompensated_output'), yu: take(ay, 'uncompensated_output'), xp: take(ax, 'predicted_output'), yp: take(ay, 'predicted_output') }
    : null;
  let u = null;
  const draw = () => {
    if (!src) { body.replaceChildren(h('div', { class: 'plot-empty' }, 'The result has no desired series to draw the path.')); return; }
    const k = Number(select.value);
    const mag = (d, v) => (v ? d.map((di, i) => di + k * (v[i] - di)) : null);
    const paths = [
      { label: 'desired', xs: src.xd, ys: src.yd, color: COLORS.desired, width: 2 },
      src.xu && { label: `uncompensated (error ×${k})`, xs: mag(src.xd, src.xu), ys: mag(src.yd, src.yu), color: COLORS.uncompensated, width: 1.3 },
      src.xp && { label: `FBS compensated (error ×${k})`, xs: mag(src.xd, src.xp), ys: mag(src.yd, src.yp), color: COLORS.compensated, width: 1.3 },
    ].filter(Boolean);
    if (u) u.destroy();
    u = xyPlot(body, { paths, xLabel: `${ax.name} [mm]`, yLabel: `${ay.name} [mm]`, height: 470 });
  };
  select.addEventListener('change', draw);
  const el = h('section', { class: 'plot-card', 'data-plot': 'xy' },
    h('div', { class: 'plot-head' }, h('h3', {}, `Path ${ax.name}–${ay.name}`),
      h('div', { class: 'tools' }, h('label', { for: 'magnify' }, 'error magnification'), select)),
    body,
    h('div', { class: 'plot-note' }, 'Deviations from the desired path are magnified. Drag a box to zoom, double-click to reset.'));
  return { el, start: () => requestAnimationFrame(draw), destroy: () => u && u.destroy() };
}

function spectrumCard(spec, group, id) {
  const card = plotCard('Output acceleration spectrum, before and after [dB]', id, ['spectrum'], (body) => {
    if (!spec || !spec.axes.length || spec.x.length < 2) { body.replaceChildren(h('div', { class: 'plot-empty' }, 'No spectrum for this job.')); return null; }
    const all = spec.axes.flatMap((a) => [a.values, a.uncompensated || []]);
    // Show the band that carries the motion: up to where every line is 80 dB below the peak.
    let peak = 0;
    for (const v of all) for (const y of v) if (y > peak) peak = y;
    let last = 1;
    for (const v of all) v.forEach((y, i) => { if (y > peak * 1e-4 && i > last) last = i; });
    const fmax = Math.max(spec.x[Math.min(spec.x.length - 1, last)] * 1.3, Math.min(spec.x[spec.x.length - 1], 50));
    const n = Math.max(2, spec.x.findIndex((f) => f > fmax) + 1 || spec.x.length);
    const db = (v) => (v > 0 ? 20 * Math.log10(v) : null);
    const series = [];
    spec.axes.forEach((a, i) => {
      const color = COLORS.axes[i % COLORS.axes.length];
      if (a.uncompensated) series.push({ label: `${a.name} before`, values: a.uncompensated.slice(0, n).map(db), color, dash: [4, 3], width: 1.1 });
      series.push({ label: `${a.name} after (FBS)`, values: a.values.slice(0, n).map(db), color });
    });
    return linePlot(body, { x: spec.x.slice(0, n), group, height: 240, xLabel: 'f [Hz]', yLabel: '|a| [dB re 1 mm/s²]', series, xFormat: (v) => `${num(v, 4)} Hz` });
  }, 'spectrum');
  card.append(h('div', { class: 'plot-note' }, 'Amplitude spectrum of the predicted axis acceleration (GET …/plot/spectrum); residual vibration shows as peaks at the plant\'s modes.'));
  return card;
}

function metricsTable(result, limits) {
  const lim = (q) => (limits.command && Number.isFinite(limits.command[q]) ? limits.command[q] : null);
  const errorCells = (before, after) => [
    h('td', { class: 'num' }, microns(before)),
    h('td', { class: `num ${verdict(before, after)}` }, microns(after)),
    h('td', { class: 'num' }, factorText(before, after)),
  ];
  const rows = (result.axes || []).map((a) => {
    const m = a.metrics || {};
    const peak = m.command_peak || {};
    const peak0 = m.uncompensated_command_peak || {};
    const peakCell = (q) => {
      const L = lim(q);
      const over = L !== null && peak[q] > L * (1 + 1e-9);
      return h('td', { class: 'num', title: `compensated command peak; uncompensated ${num(peak0[q])}; limit ${L !== null ? num(L) : 'none'}` },
        h('span', { class: over ? 'worse' : '' }, num(peak[q])),
        h('div', { class: 'sub' }, `${peak0[q] !== undefined ? `was ${num(peak0[q])}` : ''}${L !== null ? ` · limit ${num(L)}` : ''}`));
    };
    const nmp = Array.isArray(a.non_minimum_phase_zeros) ? a.non_minimum_phase_zeros : null;
    return h('tr', { 'data-axis': a.name },
      h('td', { class: 'mono' }, h('strong', {}, a.name)),
      ...errorCells(m.uncompensated_rms_error, m.rms_error),
      ...errorCells(m.uncompensated_max_error, m.max_error),
      peakCell('velocity'), peakCell('acceleration'), peakCell('jerk'),
      h('td', { class: 'num', title: nmp ? nmp.map((z) => (Array.isArray(z) ? `${num(z[0])}${z[1] ? ` ± ${num(Math.abs(z[1]))}j` : ''}` : num(z))).join(', ') + ' rad/s' : '' },
        nmp ? String(nmp.length) : a.non_minimum_phase_zeros !== undefined ? String(a.non_minimum_phase_zeros) : '—'));
  });
  const c = result.contour;
  if (c) {
    rows.push(h('tr', { 'data-axis': 'contour' },
      h('td', {}, h('strong', {}, 'contour')),
      ...errorCells(c.uncompensated_rms_error, c.rms_error),
      ...errorCells(c.uncompensated_max_error, c.max_error),
      h('td', { colspan: 4 })));
  }
  const s = result.solver || {};
  const first = (result.axes || [])[0] || {};
  return h('div', { class: 'panel', id: 'metrics' },
    h('div', { class: 'toolbar', style: { marginBottom: '6px' } }, h('h2', { style: { margin: 0 } }, 'Metrics'),
      h('span', { class: 'sub' }, `sample time ${num(result.sample_time_s * 1000)} ms · ${first.command ? first.command.length : 0} samples · ${first.control_points ? first.control_points.length : '—'} control points · solver`),
      chip(s.status), h('span', { class: 'sub' }, `${s.iterations ?? '—'} iterations, ${num(s.solve_ms)} ms`)),
    h('table', { class: 'metrics' },
      h('thead', {},
        h('tr', {}, h('th', { rowspan: 2 }, 'Axis'), h('th', { colspan: 3, class: 'group' }, 'RMS tracking error'), h('th', { colspan: 3, class: 'group' }, 'Max tracking error'),
          h('th', { colspan: 3, class: 'group' }, 'Command peaks (FBS)'), h('th', { rowspan: 2, class: 'num' }, 'NMP zeros')),
        h('tr', {}, ...['before', 'after', 'reduction', 'before', 'after', 'reduction', 'velocity', 'acceleration', 'jerk'].map((t) => h('th', { class: 'num' }, t)))),
      h('tbody', {}, ...rows)));
}

const BASELINE_NAMES = { zv: 'ZV shaper', mzv: 'MZV shaper', zvd: 'ZVD shaper', ei: 'EI shaper', '2hei': '2-hump EI shaper', '3hei': '3-hump EI shaper', zpetc: 'ZPETC' };

// The service's object keys come sorted by name; show shapers by robustness, then ZPETC.
function baselineOrder(baselines) {
  const known = Object.keys(BASELINE_NAMES).filter((k) => k in baselines);
  return [...known, ...Object.keys(baselines).filter((k) => !(k in BASELINE_NAMES))];
}

// Job option "compare": per axis, FBS (the result's own metrics) beside each baseline the
// service evaluated on the same axis (axes[].baselines), and the uncompensated command.
function baselinesPanel(result) {
  const axes = (result.axes || []).filter((a) => a.baselines && Object.keys(a.baselines).length);
  if (!axes.length) return null;
  const cell = (value, text, cls = '') => h('td', { class: `num ${cls}`, 'data-value': Number.isFinite(value) ? value : '' }, text);
  const tables = axes.map((a) => {
    const m = a.metrics || {};
    const rows = [
      { key: 'fbs', label: 'FBS (Quell)', rms: m.rms_error, max: m.max_error, peak: m.command_peak || {} },
      ...baselineOrder(a.baselines).map((key) => {
        const b = a.baselines[key];
        return { key, label: BASELINE_NAMES[key] || key, rms: b.rms_error, max: b.max_error, peak: b.command_peak || {} };
      }),
      { key: 'uncompensated', label: 'uncompensated', rms: m.uncompensated_rms_error, max: m.uncompensated_max_error, peak: m.uncompensated_command_peak || {} },
    ];
    const best = Math.min(...rows.map((r) => (Number.isFinite(r.rms) ? r.rms : Infinity)));
    return h('div', { class: 'baseline-axis', style: { overflowX: 'auto' } },
      h('h3', {}, `Axis ${a.name}`),
      h('table', { class: 'metrics', 'data-baselines-axis': a.name },
        h('thead', {}, h('tr', {}, h('th', {}, 'Method'), ...['RMS error', 'Max error', 'Peak velocity', 'Peak acceleration', 'Peak jerk'].map((t) => h('th', { class: 'num' }, t)))),
        h('tbody', {}, ...rows.map((r) => h('tr', { 'data-method': r.key, class: r.key === 'fbs' ? 'fbs' : '' },
          h('td', {}, r.key === 'fbs' ? h('strong', {}, r.label) : r.label),
          cell(r.rms, microns(r.rms), r.rms === best ? 'better' : ''),
          cell(r.max, microns(r.max)),
          cell(r.peak.velocity, num(r.peak.velocity)),
          cell(r.peak.acceleration, num(r.peak.acceleration)),
          cell(r.peak.jerk, num(r.peak.jerk)))))));
  });
  return h('div', { class: 'panel', id: 'baselines' },
    h('div', { class: 'toolbar', style: { marginBottom: '6px' } }, h('h2', { style: { margin: 0 } }, 'Compared with the usual alternatives'),
      h('span', { class: 'sub' }, 'the same trajectory and plant; input shapers per lightly damped mode and ZPETC (job option "compare"); the smallest RMS error in green; peaks of the command (mm/s, mm/s², mm/s³)')),
    h('div', { class: 'stack' }, ...tables));
}
