// Learning: the learning series (loops of learn_from jobs, GET /series) and one series
// (GET /series/ID): the error per iteration as a chart and a table of its runs.

import { api, listOf, plantNames } from '../api.js';
import { h, shortId, chip, timeAgo, errorBox, emptyState, num, microns, isFinished, verdict } from '../format.js';
import { linePlot, COLORS } from '../plots.js';

export async function render(root, [id], context) {
  return id ? renderSeries(root, id, context) : renderList(root, context);
}

// Polls `load` (fast while a job of the page is unfinished) and calls `show` when the answer
// changed, so that an unchanged page is never redrawn (no flicker, no lost zoom).
function poller(load, show, context) {
  let timer = null;
  let stopped = false;
  let last = null;
  const tick = async () => {
    let active = false;
    try {
      const data = await load();
      if (stopped || !context.isCurrent()) return;
      const key = JSON.stringify(data);
      if (key !== last) { last = key; show(data, null); }
      active = data.active;
    } catch (error) {
      if (stopped) return;
      last = null;
      show(null, error);
    }
    if (!stopped) timer = setTimeout(tick, active ? 1000 : 5000);
  };
  return { start: tick, stop: () => { stopped = true; clearTimeout(timer); } };
}

async function renderList(root, context) {
  const holder = h('div', { class: 'panel', style: { padding: '0' } }, h('div', { class: 'sub', style: { padding: '12px 14px' } }, 'Loading…'));
  const message = h('div');
  const count = h('span', { class: 'sub', id: 'series-count' });
  root.append(
    h('div', { class: 'page-head' }, h('h1', {}, 'Learning'), count,
      h('span', { class: 'sub' }, 'iterative learning loops: the same part run again, each job learning from the measured run of the one before')),
    message, holder);
  const p = poller(async () => {
    const series = listOf(await api.get('/series'), 'series');
    return { series, active: series.some((s) => s.newest && !isFinished(s.newest.status)) };
  }, (data, error) => {
    if (error) { message.replaceChildren(errorBox(error, 'Cannot list the learning series')); return; }
    message.replaceChildren();
    const { series } = data;
    count.textContent = series.length ? `${series.length} series` : '';
    if (series.length === 0) {
      holder.replaceChildren(emptyState('No learning series yet',
        'Open a finished job, upload the run measured on the machine under "Measurements", then press "Learn from this run".',
        h('a', { class: 'button', href: '#/jobs' }, 'Go to the jobs')));
      return;
    }
    holder.replaceChildren(h('table', { id: 'series-table' },
      h('thead', {}, h('tr', {}, h('th', {}, 'Series'), h('th', { class: 'num' }, 'Runs'), h('th', {}, 'Newest run'), h('th', {}, 'Status'), h('th', {}, 'Last activity'))),
      h('tbody', {}, ...series.map((s) => {
        const newest = s.newest || {};
        return h('tr', { 'data-series-id': s.id, 'data-runs': s.jobs },
          h('td', {}, h('a', { href: `#/series/${encodeURIComponent(s.id)}`, class: 'mono', title: s.id }, shortId(s.id))),
          h('td', { class: 'num' }, String(s.jobs)),
          h('td', {}, `iteration ${newest.iteration ?? '—'} · job `, newest.job_id ? h('a', { href: `#/jobs/${encodeURIComponent(newest.job_id)}`, class: 'mono', title: newest.job_id }, shortId(newest.job_id)) : '—'),
          h('td', {}, chip(newest.status)),
          h('td', { title: newest.created_at || '' }, timeAgo(newest.created_at)));
      }))));
  }, context);
  await p.start();
  return p.stop;
}

async function renderSeries(root, id, context) {
  const message = h('div');
  const chartBody = h('div', { class: 'plot-body', style: { minHeight: '260px' } });
  const chartNote = h('div', { class: 'plot-note' });
  const runs = h('div', { class: 'panel', style: { padding: '0', overflowX: 'auto' } }, h('div', { class: 'sub', style: { padding: '12px 14px' } }, 'Loading…'));
  const count = h('span', { class: 'sub', id: 'series-runs' });
  root.append(
    h('div', { class: 'page-head' },
      h('a', { href: '#/series', class: 'sub' }, '← Learning'),
      h('h1', {}, 'Series ', h('span', { class: 'mono', title: id }, shortId(id))), count,
      h('span', { class: 'sub' }, 'root job ', h('a', { href: `#/jobs/${encodeURIComponent(id)}`, class: 'mono', title: id }, shortId(id)))),
    message,
    h('section', { class: 'plot-card', 'data-plot': 'error-per-iteration' },
      h('div', { class: 'plot-head' }, h('h3', {}, 'RMS tracking error per iteration [µm], log scale')),
      chartBody, chartNote),
    h('div', { class: 'section-title' }, 'Runs'),
    runs);
  let plot = null;
  const names = await plantNames();
  const p = poller(async () => {
    const series = await api.get(`/series/${encodeURIComponent(id)}`);
    const jobs = Array.isArray(series.jobs) ? series.jobs : [];
    return { jobs, active: jobs.some((j) => !isFinished(j.status)) };
  }, (data, error) => {
    if (error) { message.replaceChildren(errorBox(error, error.status === 404 ? 'No such series' : 'Cannot read the series')); return; }
    message.replaceChildren();
    const { jobs } = data;
    count.textContent = `${jobs.length} run${jobs.length === 1 ? '' : 's'}`;
    runs.replaceChildren(runsTable(jobs, names));
    if (plot) plot.destroy();
    plot = errorChart(chartBody, jobs);
    chartNote.textContent = plot
      ? 'Solid with dots: measured on the machine (the run\'s newest measurement); dashed: predicted by the job\'s plant model. A run without a measurement has no measured point yet.'
      : '';
  }, context);
  await p.start();
  return () => { p.stop(); if (plot) plot.destroy(); };
}

const axisNames = (jobs) => {
  const names = [];
  for (const j of jobs) for (const a of j.axes || []) if (!names.includes(a.name)) names.push(a.name);
  return names;
};

const axisOf = (job, name) => (job.axes || []).find((a) => a.name === name) || {};
const positive = (v) => (Number.isFinite(v) && v > 0 ? v * 1000 : null);

// Measured (solid, dots) and predicted (dashed, dots) RMS error of each axis over the iteration.
function errorChart(body, jobs) {
  const names = axisNames(jobs);
  const x = jobs.map((j) => j.iteration);
  const series = [];
  names.forEach((name, i) => {
    const color = COLORS.axes[i % COLORS.axes.length];
    series.push({ label: `${name} measured`, values: jobs.map((j) => positive(axisOf(j, name).measured_rms_error)), color, width: 2, markers: true, markerSize: 7 });
    series.push({ label: `${name} predicted`, values: jobs.map((j) => positive(axisOf(j, name).predicted_rms_error)), color, dash: [6, 4], width: 1.3, markers: true, markerSize: 5 });
  });
  const values = series.flatMap((s) => s.values).filter((v) => v !== null);
  if (!jobs.length || !values.length) {
    body.replaceChildren(h('div', { class: 'plot-empty' }, 'No errors yet: the first run has not finished.'));
    return null;
  }
  // A decade boundary below and above the points, so that every dot sits inside the plot.
  const lo = 10 ** Math.floor(Math.log10(Math.min(...values)) - 0.05);
  const hi = 10 ** Math.ceil(Math.log10(Math.max(...values)) + 0.05);
  const last = Math.max(...x);
  return linePlot(body, {
    x, series, xLabel: 'iteration', yLabel: 'RMS error [µm]', height: 260, logY: true, yRange: [lo, hi],
    xRange: [-0.35, Math.max(1, last) + 0.35], integerX: true, xFormat: (v) => `iteration ${v}`,
  });
}

function learningCell(learning, key, title) {
  const v = learning ? learning[key] : undefined;
  return h('td', { class: 'num', title }, Number.isFinite(v) ? num(v, 3) : '—');
}

// One row per run and axis; the run's own columns span its axes.
function runsTable(jobs, plantNameOf) {
  const names = axisNames(jobs);
  const rows = [];
  const previous = {}; // the last measured RMS error per axis, green when a run improved on it
  for (const j of jobs) {
    const axes = names.map((name) => ({ name, ...axisOf(j, name) }));
    axes.forEach((a, k) => {
      const span = { rowspan: axes.length };
      const learning = a.learning || null;
      const plant = a.plant ? h('a', { href: `#/plants/${encodeURIComponent(a.plant.id)}`, class: 'mono', title: `plant ${a.plant.id}, version ${a.plant.version}` }, `${plantNameOf.get(a.plant.id) || shortId(a.plant.id)}@${a.plant.version}`) : h('span', { class: 'sub' }, 'inline');
      rows.push(h('tr', { 'data-job-id': j.job_id, 'data-iteration': j.iteration, 'data-axis': a.name, class: k === 0 ? 'run-first' : 'run-more' },
        k === 0 ? [
          h('td', { ...span, class: 'num' }, h('strong', {}, String(j.iteration))),
          h('td', span, h('a', { href: `#/jobs/${encodeURIComponent(j.job_id)}`, class: 'mono', title: j.job_id }, shortId(j.job_id))),
          h('td', span, chip(j.status)),
          h('td', { ...span, title: j.measurement || '' }, j.measurement ? h('span', { class: 'mono' }, shortId(j.measurement)) : h('span', { class: 'sub' }, 'not measured')),
        ] : null,
        h('td', { class: 'mono' }, a.name),
        h('td', { class: 'num', 'data-value': a.predicted_rms_error ?? '' }, microns(a.predicted_rms_error)),
        h('td', { class: `num ${verdict(previous[a.name], a.measured_rms_error)}`, 'data-value': a.measured_rms_error ?? '', title: Number.isFinite(previous[a.name]) ? `previous measured run: ${microns(previous[a.name])}` : '' }, microns(a.measured_rms_error)),
        learningCell(learning, 'gain', 'learning gain L used'),
        learningCell(learning, 'regularization', 'regularization λ used, relative to the mean diagonal of the filtered Gram matrix'),
        h('td', { class: 'num', title: 'RMS of the error the step learned from (source desired − measured)' }, learning ? microns(learning.error_rms) : '—'),
        h('td', {}, plant)));
    });
    for (const a of axes) if (Number.isFinite(a.measured_rms_error)) previous[a.name] = a.measured_rms_error;
  }
  return h('table', { id: 'runs-table', class: 'metrics' },
    h('thead', {}, h('tr', {},
      h('th', { class: 'num' }, 'Iteration'), h('th', {}, 'Job'), h('th', {}, 'Status'), h('th', {}, 'Measurement'), h('th', {}, 'Axis'),
      h('th', { class: 'num', title: 'desired − the job\'s predicted output' }, 'Predicted RMS'),
      h('th', { class: 'num', title: 'desired − the aligned measured output of the run\'s newest measurement' }, 'Measured RMS'),
      h('th', { class: 'num' }, 'Gain L'), h('th', { class: 'num' }, 'Regularization λ'),
      h('th', { class: 'num' }, 'Learned from'), h('th', {}, 'Plant @ version'))),
    h('tbody', {}, ...rows));
}
