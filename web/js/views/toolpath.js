// The toolpath of a toolpath job (issue 17) on its job page: the path of one Z layer with the
// tracking error before/after magnified, the feed along the path, the G-code download.

import { API } from '../api.js';
import { h, num, shortId } from '../format.js';
import { linePlot, xyPlot, COLORS } from '../plots.js';

const MAX_PATH_POINTS = 4000;
const MAX_FEED_POINTS = 3000;

// Layers: the Z values the path spends time at (at least 2 % of the samples), lowest first.
export function layersOf(z) {
  if (!z || !z.length) return [];
  const counts = new Map();
  for (const v of z) {
    const key = Math.round(v * 1000) / 1000;
    counts.set(key, (counts.get(key) || 0) + 1);
  }
  const floor = Math.max(2, z.length * 0.02);
  return [...counts.entries()].filter(([, n]) => n >= floor).map(([v]) => v).sort((a, b) => a - b);
}

// Indices of the samples on a layer (and, when `extruding` is given, where E advances),
// thinned to at most `max`; null where samples were left out, so the path breaks there.
function samplesOn(z, layer, max, extruding = null) {
  const on = [];
  for (let k = 0; k < z.length; k++) {
    if (Math.abs(z[k] - layer) < 5e-4 && (!extruding || extruding(k))) on.push(k);
  }
  const stride = Math.max(1, Math.ceil(on.length / max));
  const kept = on.filter((_, i) => i % stride === 0 || i === on.length - 1);
  const out = [];
  kept.forEach((k, i) => {
    if (i > 0 && k - kept[i - 1] > 2 * stride) out.push(null);
    out.push(k);
  });
  return out;
}

export function toolpathSection(result, id) {
  const tp = result.toolpath;
  const planned = Object.fromEntries(tp.axes.map((a) => [a.name, a.planned]));
  const byName = Object.fromEntries((result.axes || []).map((a) => [a.name, a]));
  const ts = tp.sample_time_s;
  const z = planned.z || null;
  const layers = z ? layersOf(z) : [];
  const layerSelect = h('select', { id: 'toolpath-layer', 'aria-label': 'Z layer' },
    ...(layers.length ? layers : [0]).map((v, i) => h('option', { value: v, selected: i === 0 }, z ? `z = ${num(v)} mm` : 'the path')));
  const e = planned.e || null;
  const travel = h('input', { type: 'checkbox', id: 'toolpath-travel', checked: !e, 'aria-label': 'Show travel moves' });
  const magnify = h('select', { id: 'toolpath-magnify', 'aria-label': 'Error magnification of the toolpath' },
    ...[1, 10, 30, 100, 300, 1000].map((k) => h('option', { value: k, selected: k === 30 }, `×${k}`)));
  const tolerance = h('input', { id: 'gcode-tolerance', type: 'number', step: 'any', min: '0', value: '0.001', 'aria-label': 'Chord tolerance of the G-code [mm]', style: { width: '7em' } });
  const download = h('a', { class: 'button', id: 'download-gcode', download: `quell-${shortId(id)}.gcode` }, '⤓ G-code');
  const setHref = () => { download.href = `${API}/jobs/${encodeURIComponent(id)}/result.gcode?chord_tolerance_mm=${encodeURIComponent(tolerance.value || '0.001')}`; };
  tolerance.addEventListener('input', setHref);
  setHref();

  const pathBody = h('div', { class: 'plot-body' });
  const feedBody = h('div', { class: 'plot-body' });
  const info = h('div', { class: 'plot-note', id: 'toolpath-info' });
  let pathPlot = null;
  let feedPlot = null;

  const x = byName.x || null;
  const y = byName.y || null;
  // Desired, uncompensated and compensated output of x and y; a carried axis is its plan.
  const series = (axis, name, key) => (axis && axis[key] ? axis[key] : planned[name]);
  const drawPath = () => {
    if (pathPlot) { pathPlot.destroy(); pathPlot = null; }
    const xd = series(x, 'x', 'desired');
    const yd = series(y, 'y', 'desired');
    if (!xd || !yd) { pathBody.replaceChildren(h('div', { class: 'plot-empty' }, 'This toolpath has no x and y axes.')); return; }
    // Without travel: the samples where E advances (the extruding moves) when there is an E.
    const extruding = e && !travel.checked ? (i) => i + 1 < e.length && e[i + 1] > e[i] + 1e-9 : null;
    const idx = samplesOn(z || new Array(xd.length).fill(0), z ? Number(layerSelect.value) : 0, MAX_PATH_POINTS, extruding);
    const k = Number(magnify.value);
    const pick = (v) => idx.map((i) => (i === null ? null : v[Math.min(i, v.length - 1)]));
    const mag = (d, v) => {
      if (!v) return null;
      const pd = pick(d), pv = pick(v);
      return pd.map((di, j) => (di === null ? null : di + k * (pv[j] - di)));
    };
    const paths = [{ label: 'planned path', xs: pick(xd), ys: pick(yd), color: COLORS.desired, width: 2 }];
    const xu = series(x, 'x', 'uncompensated_output'), yu = series(y, 'y', 'uncompensated_output');
    const xp = series(x, 'x', 'predicted_output'), yp = series(y, 'y', 'predicted_output');
    if (x && y && x.uncompensated_output) paths.push({ label: `uncompensated (error ×${k})`, xs: mag(xd, xu), ys: mag(yd, yu), color: COLORS.uncompensated, width: 1.2 });
    if (x && y && x.predicted_output) paths.push({ label: `FBS compensated (error ×${k})`, xs: mag(xd, xp), ys: mag(yd, yp), color: COLORS.compensated, width: 1.2 });
    pathBody.dataset.samples = String(idx.filter((i) => i !== null).length);
    pathPlot = xyPlot(pathBody, { paths, xLabel: 'x [mm]', yLabel: 'y [mm]', height: 440 });
  };
  const drawFeed = () => {
    if (feedPlot) feedPlot.destroy();
    const v = tp.path_speed || [];
    const stride = Math.max(1, Math.ceil(v.length / MAX_FEED_POINTS));
    const idx = [];
    for (let i = 0; i < v.length; i += stride) idx.push(i);
    const seriesList = [{ label: 'path speed', values: idx.map((i) => v[i]), color: COLORS.command }];
    if (z) seriesList.push({ label: 'z [mm] × 10', values: idx.map((i) => z[i] * 10), color: COLORS.axes[2], dash: [4, 3], width: 1 });
    feedPlot = linePlot(feedBody, { x: idx.map((i) => i * ts), height: 200, yLabel: 'v [mm/s]', series: seriesList });
  };
  layerSelect.addEventListener('change', drawPath);
  travel.addEventListener('change', drawPath);
  magnify.addEventListener('change', drawPath);

  info.textContent = `${tp.source === 'gcode' ? 'G-code' : 'Polyline'}: ${tp.moves ?? '?'} moves → ${tp.segments ?? '?'} segments (${tp.blends ?? 0} corner blends, ${tp.merged_moves ?? 0} moves merged, ${tp.stops ?? 0} stops), ${tp.samples} samples, ${num(tp.duration_s)} s, profile ${tp.profile || 'trapezoid'}`
    + `; carried: ${tp.axes.filter((a) => !a.compensated).map((a) => a.name).join(', ') || 'none'}; ${tp.passthrough.length} commands passed through.`;
  const notes = (tp.notes || []).length ? h('ul', { class: 'plot-note', id: 'toolpath-notes' }, ...tp.notes.map((n) => h('li', {}, n))) : null;
  const el = h('div', { id: 'toolpath' },
    h('div', { class: 'section-title' }, 'Toolpath'),
    h('div', { class: 'grid grid-xy' },
      h('section', { class: 'plot-card', 'data-plot': 'toolpath-path' },
        h('div', { class: 'plot-head' }, h('h3', {}, 'Path of one layer'),
          h('div', { class: 'tools' }, h('label', { for: 'toolpath-layer' }, 'layer'), layerSelect,
            h('label', { for: 'toolpath-travel' }, travel, ' travel'),
            h('label', { for: 'toolpath-magnify' }, 'error magnification'), magnify)),
        pathBody, info, notes),
      h('div', { class: 'stack' },
        h('section', { class: 'plot-card', 'data-plot': 'toolpath-feed' },
          h('div', { class: 'plot-head' }, h('h3', {}, 'Feed along the path [mm/s]')), feedBody),
        h('section', { class: 'plot-card', 'data-plot': 'toolpath-gcode' },
          h('div', { class: 'plot-head' }, h('h3', {}, 'Compensated command as G-code')),
          h('div', { class: 'toolbar' }, h('label', { for: 'gcode-tolerance' }, 'chord tolerance [mm]'), tolerance, download),
          h('div', { class: 'plot-note' }, 'G1 moves on whole samples, F = length / time: for a machine planner that runs each move at its F (no acceleration or junction handling of its own).')))));
  return {
    el,
    start: () => requestAnimationFrame(() => { drawPath(); drawFeed(); }),
    destroy: () => { if (pathPlot) pathPlot.destroy(); if (feedPlot) feedPlot.destroy(); },
  };
}
