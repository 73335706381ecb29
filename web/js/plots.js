// Plot building blocks on uPlot (vendor/uPlot.esm.js, copied from npm by scripts/web-setup.sh).
//
// - PlotGroup: plots whose x axes zoom and pan together (and share the cursor).
// - linePlot: y(x) lines, with optional dashed limit lines, log x for Bode plots.
// - xyPlot: parametric paths (x(t), y(t)) with equal aspect, for the machine's XY path.
// - pzPlot: pole-zero map, poles as ×, zeros as ○, non-minimum-phase zeros filled red.
//
// Interaction on every plot: drag to zoom a box, mouse wheel to zoom, Shift+drag to pan,
// double-click to reset. With the plot focused (Tab): + / - zoom, ← / → pan, 0 resets.

import uPlot from '../vendor/uPlot.esm.js';
import { num } from './format.js';

export const COLORS = {
  desired: '#1b2430',
  uncompensated: '#e0712c',
  compensated: '#1f6fd1',
  command: '#7b3fc4',
  limit: '#c0392b',
  axes: ['#1f6fd1', '#e0712c', '#2a9d5b', '#9b4dca', '#c0392b', '#5d6b7c'],
};

const GRID = { stroke: '#e9edf2', width: 1 };
const TICKS = { stroke: '#c8d0da', width: 1, size: 4 };
const AXIS_FONT = '11px system-ui, "DejaVu Sans", sans-serif';
const LABEL_FONT = '600 11px system-ui, "DejaVu Sans", sans-serif';

let groupCount = 0;

// Plots in one group share the cursor, and an x zoom or pan in one applies to all.
export class PlotGroup {
  constructor(name = 'g') {
    this.key = `${name}-${++groupCount}`;
    this.plots = [];
    this.syncing = false;
  }
  add(plot) { this.plots.push(plot); return plot; }
  propagate(source) {
    if (this.syncing) return;
    const { min, max } = source.scales.x;
    if (min === null || max === null) return;
    this.syncing = true;
    try {
      for (const plot of this.plots) {
        if (plot !== source && plot.scales.x && (plot.scales.x.min !== min || plot.scales.x.max !== max)) {
          plot.setScale('x', { min, max });
        }
      }
    } finally {
      this.syncing = false;
    }
  }
  reset() {
    const first = this.plots[0];
    if (!first) return;
    const [lo, hi] = dataExtent(first);
    if (lo !== null) first.setScale('x', { min: lo, max: hi });
  }
  destroy() { for (const plot of this.plots) plot.destroy(); this.plots = []; }
}

function dataExtent(u) {
  const xs = u.data[0];
  if (!xs || xs.length === 0) return [null, null];
  let lo = Infinity;
  let hi = -Infinity;
  for (const x of xs) {
    if (x === null || !Number.isFinite(x)) continue;
    if (x < lo) lo = x;
    if (x > hi) hi = x;
  }
  return lo <= hi ? [lo, hi] : [null, null];
}

// Wheel zoom, Shift+drag pan and keyboard zoom/pan on the x scale (in log space for log axes).
function navigationPlugin({ log = false } = {}) {
  const fwd = log ? Math.log10 : (v) => v;
  const inv = log ? (v) => 10 ** v : (v) => v;
  const setRange = (u, lo, hi) => {
    const [dmin, dmax] = dataExtent(u).map((v) => (v === null ? v : fwd(v)));
    if (dmin === null) return;
    const span = Math.min(hi - lo, dmax - dmin);
    if (!(span > 0)) return;
    if (lo < dmin) { lo = dmin; hi = dmin + span; }
    if (hi > dmax) { hi = dmax; lo = dmax - span; }
    u.setScale('x', { min: inv(lo), max: inv(hi) });
  };
  const zoomAt = (u, fraction, scale) => {
    const lo = fwd(u.scales.x.min);
    const hi = fwd(u.scales.x.max);
    const at = lo + fraction * (hi - lo);
    setRange(u, at - fraction * (hi - lo) * scale, at + (1 - fraction) * (hi - lo) * scale);
  };
  const panBy = (u, fraction) => {
    const lo = fwd(u.scales.x.min);
    const hi = fwd(u.scales.x.max);
    setRange(u, lo + fraction * (hi - lo), hi + fraction * (hi - lo));
  };
  return {
    hooks: {
      ready: (u) => {
        const over = u.over;
        const wrap = over.parentNode;
        over.addEventListener('wheel', (e) => {
          e.preventDefault();
          const rect = over.getBoundingClientRect();
          zoomAt(u, (e.clientX - rect.left) / rect.width, e.deltaY < 0 ? 0.8 : 1.25);
        }, { passive: false });
        wrap.addEventListener('mousedown', (e) => {
          if (!e.shiftKey || e.button !== 0) return;
          e.preventDefault();
          e.stopPropagation();
          const rect = over.getBoundingClientRect();
          let lastX = e.clientX;
          const move = (m) => {
            panBy(u, -(m.clientX - lastX) / rect.width);
            lastX = m.clientX;
          };
          const up = () => {
            document.removeEventListener('mousemove', move);
            document.removeEventListener('mouseup', up);
          };
          document.addEventListener('mousemove', move);
          document.addEventListener('mouseup', up);
        }, true);
        u.root.tabIndex = 0;
        u.root.setAttribute('role', 'img');
        u.root.addEventListener('keydown', (e) => {
          const actions = {
            '+': () => zoomAt(u, 0.5, 0.8), '=': () => zoomAt(u, 0.5, 0.8), '-': () => zoomAt(u, 0.5, 1.25),
            ArrowLeft: () => panBy(u, -0.1), ArrowRight: () => panBy(u, 0.1),
            0: () => { const [lo, hi] = dataExtent(u); if (lo !== null) u.setScale('x', { min: lo, max: hi }); },
          };
          const action = actions[e.key];
          if (action) { e.preventDefault(); action(); }
        });
      },
    },
  };
}

// Dashed horizontal lines, e.g. ±velocity limit, drawn over the plot with their label (in the
// limit colour unless a line gives its own `color`).
function limitLinesPlugin(limits) {
  return {
    hooks: {
      draw: (u) => {
        if (!limits || limits.length === 0) return;
        const { ctx } = u;
        const { left, width, top, height } = u.bbox;
        ctx.save();
        ctx.beginPath();
        ctx.rect(left, top, width, height);
        ctx.clip();
        ctx.lineWidth = 1.5 * devicePixelRatio;
        ctx.setLineDash([6 * devicePixelRatio, 4 * devicePixelRatio]);
        ctx.font = `${11 * devicePixelRatio}px system-ui, sans-serif`;
        for (const limit of limits) {
          ctx.strokeStyle = limit.color || COLORS.limit;
          ctx.fillStyle = limit.color || COLORS.limit;
          const y = Math.round(u.valToPos(limit.value, 'y', true));
          ctx.beginPath();
          ctx.moveTo(left, y);
          ctx.lineTo(left + width, y);
          ctx.stroke();
          if (limit.label) {
            ctx.textAlign = 'right';
            // Inside the band between the limits, so the plot's edge never clips the label.
            ctx.textBaseline = limit.value >= 0 ? 'top' : 'bottom';
            ctx.fillText(limit.label, left + width - 4 * devicePixelRatio, y + (limit.value >= 0 ? 3 : -3) * devicePixelRatio);
          }
        }
        ctx.restore();
      },
    },
  };
}

function tickValues(digits = 3) {
  return (u, splits) => splits.map((v) => (v === null ? '' : num(v, digits)));
}

function observeWidth(container, u, height) {
  const observer = new ResizeObserver(() => {
    const width = Math.max(200, Math.floor(container.clientWidth));
    if (Math.abs(width - u.width) > 1) u.setSize({ width, height });
  });
  observer.observe(container);
  const destroy = u.destroy.bind(u);
  u.destroy = () => { observer.disconnect(); destroy(); };
}

/**
 * A line plot. `x` is the shared abscissa, `series` = [{label, values, color, dash, width,
 * markers, markerSize, line, spanGaps}] (markers: a dot per value; line: false for no line;
 * spanGaps: join across null values, for a series sampled on part of a merged x).
 * Options: xLabel, yLabel, height, group (PlotGroup), limits [{value, label, color}], log (log x),
 * logY (log y), yRange [min, max] fixed, xRange [min, max] fixed, integerX (ticks only at
 * whole numbers, e.g. iterations).
 */
export function linePlot(container, { x, series, xLabel = 't [s]', yLabel = '', height = 220, group = null, limits = [], log = false, logY = false, yRange = null, xRange = null, integerX = false, xFormat = null }) {
  container.replaceChildren();
  const width = Math.max(200, Math.floor(container.clientWidth || 600));
  const limitValues = limits.map((l) => l.value).filter(Number.isFinite);
  // A log axis shows five decades below the peak at most: rounding noise stays off the plot.
  const yScale = logY ? { auto: true, distr: 3, log: 10, range: (u, min, max) => [Math.max(min, max * 1e-5), max] } : { auto: true };
  if (yRange) yScale.range = () => yRange;
  else if (limitValues.length > 0) {
    yScale.range = (u, min, max) => {
      const lo = Math.min(min, ...limitValues);
      const hi = Math.max(max, ...limitValues);
      const pad = (hi - lo) * 0.06 || 1;
      return [lo - pad, hi + pad];
    };
  }
  const opts = {
    width,
    height,
    scales: { x: { time: false, ...(log ? { distr: 3, log: 10, range: (u, min, max) => [min, max] } : {}), ...(xRange ? { range: () => xRange } : {}) }, y: yScale },
    series: [
      { label: xLabel, value: (u, v) => (v === null ? '—' : xFormat ? xFormat(v) : num(v, 5)) },
      ...series.map((s, i) => ({
        label: s.label,
        stroke: s.color || COLORS.axes[i % COLORS.axes.length],
        width: s.width || 1.4,
        dash: s.dash,
        // markers: true draws each value as a dot (measured points); line: false drops the line.
        points: s.markers ? { show: true, size: s.markerSize || 5, stroke: s.color, fill: s.color, width: 1 } : { show: false },
        ...(s.line === false ? { paths: () => null } : {}),
        spanGaps: Boolean(s.spanGaps),
        value: (u, v) => (v === null ? '—' : num(v, 4)),
      })),
    ],
    axes: [
      { label: xLabel, labelSize: 18, labelFont: LABEL_FONT, font: AXIS_FONT, grid: GRID, ticks: TICKS, size: 34, values: log ? (u, splits) => splits.map((v) => (Number.isInteger(Math.log10(v)) ? num(v, 3) : '')) : tickValues(4),
        ...(integerX ? { incrs: [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000] } : {}) },
      { label: yLabel, labelSize: 18, labelFont: LABEL_FONT, font: AXIS_FONT, grid: GRID, ticks: TICKS, size: 62, space: 24, values: tickValues(3) },
    ],
    cursor: {
      drag: { x: true, y: false },
      points: { size: 6 },
      sync: group ? { key: group.key, setSeries: false } : undefined,
    },
    legend: { live: true },
    hooks: group ? { setScale: [(u, key) => { if (key === 'x') group.propagate(u); }] } : {},
    plugins: [navigationPlugin({ log }), limitLinesPlugin(limits)],
  };
  const data = [x, ...series.map((s) => s.values)];
  const u = new uPlot(opts, data, container);
  u.root.setAttribute('aria-label', `${yLabel} over ${xLabel}`);
  u.root.dataset.points = String(x.length);
  container.uplot = u;
  observeWidth(container, u, height);
  if (group) group.add(u);
  return u;
}

// Bounds of several parametric paths, padded and widened so that x and y have the same scale.
function equalAspectRange(paths, aspect) {
  let xmin = Infinity, xmax = -Infinity, ymin = Infinity, ymax = -Infinity;
  for (const p of paths) {
    for (let i = 0; i < p.xs.length; i++) {
      const x = p.xs[i], y = p.ys[i];
      if (Number.isFinite(x)) { if (x < xmin) xmin = x; if (x > xmax) xmax = x; }
      if (Number.isFinite(y)) { if (y < ymin) ymin = y; if (y > ymax) ymax = y; }
    }
  }
  if (!(xmin <= xmax && ymin <= ymax)) return { x: [-1, 1], y: [-1, 1] };
  let w = (xmax - xmin) || 1e-9;
  let hgt = (ymax - ymin) || 1e-9;
  w *= 1.08; hgt *= 1.08;
  if (w / hgt > aspect) hgt = w / aspect; else w = hgt * aspect;
  const cx = (xmin + xmax) / 2, cy = (ymin + ymax) / 2;
  return { x: [cx - w / 2, cx + w / 2], y: [cy - hgt / 2, cy + hgt / 2] };
}

// Draws a facet's points joined in order (uPlot's own line paths assume a monotone x).
function parametricPaths(u, seriesIdx) {
  const [xs, ys] = u.data[seriesIdx];
  const stroke = new Path2D();
  let pen = false;
  for (let i = 0; i < xs.length; i++) {
    if (!Number.isFinite(xs[i]) || !Number.isFinite(ys[i])) { pen = false; continue; }
    const px = u.valToPos(xs[i], 'x', true);
    const py = u.valToPos(ys[i], 'y', true);
    if (pen) stroke.lineTo(px, py); else stroke.moveTo(px, py);
    pen = true;
  }
  return { stroke, fill: null, clip: null, band: null, gaps: null, flags: 0 };
}

// Markers for a pole-zero map: 'x' crosses, 'o' circles, 'O' filled circles.
function markerPaths(shape) {
  return (u, seriesIdx) => {
    const [xs, ys] = u.data[seriesIdx];
    const stroke = new Path2D();
    const fill = shape === 'O' ? new Path2D() : null;
    const r = 4.5 * devicePixelRatio;
    for (let i = 0; i < xs.length; i++) {
      const px = u.valToPos(xs[i], 'x', true);
      const py = u.valToPos(ys[i], 'y', true);
      if (shape === 'x') {
        stroke.moveTo(px - r, py - r); stroke.lineTo(px + r, py + r);
        stroke.moveTo(px - r, py + r); stroke.lineTo(px + r, py - r);
      } else {
        stroke.moveTo(px + r, py);
        stroke.arc(px, py, r, 0, 2 * Math.PI);
        if (fill) { fill.moveTo(px + r, py); fill.arc(px, py, r, 0, 2 * Math.PI); }
      }
    }
    return { stroke, fill, clip: null, band: null, gaps: null, flags: 0 };
  };
}

function facetPlot(container, { paths, xLabel, yLabel, height, equalAspect, pathBuilder }) {
  container.replaceChildren();
  const width = Math.max(200, Math.floor(container.clientWidth || 500));
  const plotAspect = (width - 70) / (height - 60);
  const bounds = equalAspect ? equalAspectRange(paths, plotAspect) : null;
  const range = (axis) => (u, min, max) => {
    if (bounds) return bounds[axis];
    const pad = (max - min) * 0.08 || Math.abs(max) * 0.1 || 1;
    return [min - pad, max + pad];
  };
  const opts = {
    mode: 2,
    width,
    height,
    scales: { x: { time: false, auto: true, range: range('x') }, y: { auto: true, range: range('y') } },
    series: [
      {},
      ...paths.map((p, i) => ({
        label: p.label,
        stroke: p.color || COLORS.axes[i % COLORS.axes.length],
        fill: p.fill || undefined,
        width: p.width || 1.4,
        dash: p.dash,
        paths: p.paths || pathBuilder,
        points: { show: false },
        facets: [{ scale: 'x', auto: true }, { scale: 'y', auto: true }],
      })),
    ],
    axes: [
      { label: xLabel, labelSize: 18, labelFont: LABEL_FONT, font: AXIS_FONT, grid: GRID, ticks: TICKS, size: 34, values: tickValues(4) },
      { label: yLabel, labelSize: 18, labelFont: LABEL_FONT, font: AXIS_FONT, grid: GRID, ticks: TICKS, size: 62, values: tickValues(4) },
    ],
    cursor: { drag: { x: true, y: true, uni: 30 }, points: { show: false } },
    legend: { live: false },
    plugins: [{
      hooks: {
        ready: (u) => {
          u.root.tabIndex = 0;
          u.root.setAttribute('role', 'img');
          u.root.setAttribute('aria-label', `${yLabel} over ${xLabel}`);
        },
      },
    }],
  };
  const data = [null, ...paths.map((p) => [p.xs, p.ys])];
  const u = new uPlot(opts, data, container);
  u.root.dataset.points = String(paths.reduce((n, p) => n + p.xs.length, 0));
  observeWidth(container, u, height);
  return u;
}

// The machine's path in the plane: paths = [{label, xs, ys, color, dash, width}].
export function xyPlot(container, { paths, xLabel = 'x', yLabel = 'y', height = 420 }) {
  return facetPlot(container, { paths, xLabel, yLabel, height, equalAspect: true, pathBuilder: parametricPaths });
}

// Pole-zero map: groups = [{label, points: [[re, im]], shape: 'x'|'o'|'O', color}].
export function pzPlot(container, { groups, height = 300, discrete = false }) {
  const xLabel = discrete ? 'Re z' : 'Re s [rad/s]';
  const yLabel = discrete ? 'Im z' : 'Im s [rad/s]';
  const paths = groups.filter((g) => g.points.length > 0).map((g) => ({
    label: `${g.label} (${g.points.length})`,
    xs: g.points.map((p) => p[0]),
    ys: g.points.map((p) => p[1]),
    color: g.color,
    fill: g.shape === 'O' ? g.color : undefined,
    width: 1.6,
    paths: markerPaths(g.shape),
  }));
  // The stability boundary, so that non-minimum-phase zeros stand out: jω axis or unit circle.
  if (discrete) {
    const circle = Array.from({ length: 181 }, (_, i) => (2 * Math.PI * i) / 180);
    paths.unshift({ label: 'unit circle', xs: circle.map(Math.cos), ys: circle.map(Math.sin), color: '#9aa7b6', dash: [4, 4], width: 1, paths: parametricPaths });
  } else {
    const all = paths.flatMap((p) => p.ys);
    const ylo = Math.min(0, ...all), yhi = Math.max(0, ...all);
    paths.unshift({ label: 'jω axis', xs: [0, 0], ys: [ylo * 1.15 - 1, yhi * 1.15 + 1], color: '#9aa7b6', dash: [4, 4], width: 1, paths: parametricPaths });
  }
  return facetPlot(container, { paths, xLabel, yLabel, height, equalAspect: discrete });
}

export { uPlot };
