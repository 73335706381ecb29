// The "Measurements" section of a succeeded job: its measured runs (GET /jobs/ID/measurements),
// measured vs predicted per axis (…/measurements/MID/plot), the upload of a measured run
// (POST …/measurements, CSV or C7 JSON) and "Learn from this run" (POST /jobs with learn_from).

import { api, plantNames } from '../api.js';
import { h, shortId, chip, timeAgo, errorBox, num, microns, verdict } from '../format.js';
import { decimateMinMax } from '../model.js';
import { linePlot, PlotGroup, COLORS } from '../plots.js';

const MAX_POINTS = 3000;
// The overlay is fetched undecimated (up to the service's limit) so that the differences to
// the desired are taken sample by sample; they are decimated here.
const FETCH_POINTS = 200000;

// The measured curve is drawn wide and translucent, so that the refined model's dashed line
// stays visible on top of it where the two agree.
const COLOR_MEASURED = 'rgba(224, 113, 44, 0.75)';
const COLOR_REFINED = '#2a9d5b';

// Errors of a position axis in µm; an acceleration axis keeps its unit.
const errorText = (value, quantity) => (quantity === 'acceleration' ? (Number.isFinite(value) ? `${num(value)} mm/s²` : '—') : microns(value));

export function measurementsSection(job, result, id) {
  const base = `/jobs/${encodeURIComponent(id)}/measurements`;
  const list = h('div', { id: 'measurement-list' }, h('div', { class: 'sub', style: { padding: '8px 0' } }, 'Loading the measurements…'));
  const overlayHead = h('div', { class: 'section-title', id: 'overlay-title' });
  const overlayGrid = h('div', { class: `grid ${(result.axes || []).length > 1 ? 'grid-2' : ''}`, id: 'overlay' });
  const overlayBox = h('div', { hidden: true }, overlayHead, overlayGrid);
  const state = { records: [], selected: null, view: 'error', group: null, cache: null, plants: new Map() };
  const learn = learnForm(id, () => state.selected);
  const upload = uploadForm(base, result.sample_time_s, (record) => refresh(record.id), (pid) => state.plants.get(pid) || shortId(pid));

  const viewToggle = h('div', { class: 'segmented', role: 'radiogroup', 'aria-label': 'Overlay shows' },
    ...[['error', 'tracking error [µm]'], ['position', 'position [mm]']].map(([value, label]) => h('label', {},
      h('input', { type: 'radio', name: 'overlay-view', value, checked: value === state.view, onchange: () => { state.view = value; drawOverlay(); } }), label)));

  async function refresh(select) {
    let answer;
    try {
      [answer, state.plants] = await Promise.all([api.get(base), plantNames()]);
    } catch (error) {
      list.replaceChildren(errorBox(error, 'Cannot list the measurements'));
      return;
    }
    state.records = Array.isArray(answer.measurements) ? answer.measurements : [];
    const newest = state.records[state.records.length - 1];
    if (select || !state.records.some((r) => r.id === state.selected)) state.selected = select || (newest ? newest.id : null);
    drawList();
    learn.update(state.selected);
    await drawOverlay();
  }

  const seriesId = job.series_id || id;
  const seriesLink = h('a', { href: `#/series/${encodeURIComponent(seriesId)}`, id: 'measurements-series', hidden: true }, 'error per iteration in the learning series →');
  function drawList() {
    seriesLink.hidden = !(state.records.length || job.iteration > 0);
    if (!state.records.length) {
      list.replaceChildren(h('div', { class: 'empty compact' }, h('strong', {}, 'No measurement yet'),
        'Run the command on the machine, record the axis positions at the job\'s sample time, and upload them below.'));
      return;
    }
    const plantName = (pid) => state.plants.get(pid) || shortId(pid);
    list.replaceChildren(recordsTable(state.records, state.selected, result.sample_time_s, plantName, (mid) => {
      state.selected = mid;
      drawList();
      learn.update(mid);
      drawOverlay();
    }));
  }

  let overlayRun = 0;
  async function drawOverlay() {
    const mine = ++overlayRun;
    if (!state.selected) { overlayBox.hidden = true; return; }
    overlayBox.hidden = false;
    overlayHead.replaceChildren(h('span', {}, 'Measured vs predicted — measurement '), h('span', { class: 'mono', style: { textTransform: 'none' } }, shortId(state.selected)),
      h('span', { class: 'overlay-tools' }, viewToggle));
    if (!overlayGrid.children.length) overlayGrid.append(h('div', { class: 'plot-empty' }, 'Loading the overlay…'));
    const mid = state.selected;
    let plot = state.cache && state.cache.mid === mid ? state.cache.plot : null;
    try {
      if (!plot) plot = await api.get(`${base}/${encodeURIComponent(mid)}/plot?max_points=${FETCH_POINTS}`);
      state.cache = { mid, plot };
    } catch (error) {
      if (mine === overlayRun) overlayGrid.replaceChildren(errorBox(error, 'Cannot read the overlay'));
      return;
    }
    if (mine !== overlayRun) return;
    // The old plots stay until the new data is here: the page does not jump meanwhile.
    if (state.group) state.group.destroy();
    const group = new PlotGroup('overlay');
    state.group = group;
    // The service decimates each curve on its own: differences of decimated curves would be
    // wrong, so a run longer than FETCH_POINTS samples is shown as positions only.
    const view = plot.decimated ? 'position' : state.view;
    for (const input of viewToggle.querySelectorAll('input')) {
      input.checked = input.value === view;
      input.disabled = Boolean(plot.decimated) && input.value === 'error';
    }
    overlayGrid.replaceChildren(...(plot.axes || []).map((axis) => overlayCard(plot, axis, view, group)));
    if (plot.decimated) overlayGrid.append(h('div', { class: 'plot-note' }, `The service decimated this run (${plot.source_points} samples): shown as positions only.`));
  }

  const el = h('div', { class: 'panel', id: 'measurements' },
    h('div', { class: 'toolbar', style: { marginBottom: '6px' } }, h('h2', { style: { margin: 0 } }, 'Measurements'),
      h('span', { class: 'sub' }, 'runs of this job measured on the machine; each refines the plant models and can seed the next iteration'),
      h('span', { class: 'spacer', style: { flex: 1 } }), seriesLink),
    list,
    h('div', { class: 'grid grid-2', style: { marginTop: '12px' } }, upload, learn.el));
  return {
    el,
    overlay: overlayBox,
    start: () => refresh(),
    destroy: () => { overlayRun++; if (state.group) state.group.destroy(); },
  };
}

function delayText(delay, ts) {
  if (!delay) return '—';
  const ms = Number.isFinite(ts) ? ` (${num(delay.samples * ts * 1000, 3)} ms)` : '';
  return `${delay.samples} samples${ms}`;
}

// Given or estimated, with the correlation; an estimate the fit changed also names the
// cross-correlation's own guess (a model error looks like a delay to the correlation alone,
// and a modal model can absorb a latency: give the delay when it is known).
function delayNotes(delay) {
  if (!delay) return [];
  const notes = [h('div', { class: 'sub', title: 'r: normalized cross-correlation of the increments of prediction and aligned measurement' },
    `${delay.estimated ? 'estimated' : 'given'}${Number.isFinite(delay.correlation) ? `, r = ${num(delay.correlation, 4)}` : ''}`)];
  if (delay.estimated && Number.isInteger(delay.correlated_samples) && delay.correlated_samples !== delay.samples) {
    notes.push(h('div', { class: 'sub warn', title: 'The plant refinement chose another delay than the cross-correlation. If the latency of the measurement chain is known, upload again with the delay given.' },
      `correlation alone: ${delay.correlated_samples}`));
  }
  return notes;
}

// Green when the refined model predicts the run better, red when worse, plain when the same.
function change(before, after) {
  if (!Number.isFinite(before) || !Number.isFinite(after) || Math.abs(after - before) <= 1e-9 * Math.max(before, after)) return '';
  return verdict(before, after);
}

function updateCells(a, plantName) {
  const u = a.model_update || {};
  const before = u.prediction_error_before;
  const after = u.prediction_error_after;
  const q = a.quantity;
  const errors = before || after
    ? h('span', {}, errorText(before && before.rms, q), ' → ', h('span', { class: change(before && before.rms, after && after.rms) }, errorText(after && after.rms, q)))
    : '—';
  let plant = h('span', { class: 'sub' }, '—');
  if (u.version) plant = h('a', { href: `#/plants/${encodeURIComponent(u.plant_id)}`, class: 'mono', title: `new version ${u.version} of plant ${u.plant_id}` }, `${plantName(u.plant_id)}@${u.from_version ?? '?'} → @${u.version}`);
  else if (u.plant_id) plant = h('span', { class: 'mono sub', title: 'the job\'s version stays the newest' }, `${plantName(u.plant_id)}@${u.from_version ?? '?'} kept`);
  else if (u.status === 'refined') plant = h('span', { class: 'sub' }, 'inline plant (no version)');
  return [
    h('td', { title: u.message || '' }, chip(u.status || 'unknown')),
    h('td', { class: 'num', title: 'RMS of measured − predicted: the job\'s model → the refined model' }, errors),
    h('td', {}, plant),
  ];
}

// One row per measurement and axis; the measurement's own columns span its axes.
function recordsTable(records, selected, ts, plantName, onSelect) {
  const rows = [];
  for (const r of [...records].reverse()) {
    const axes = r.axes || [];
    const isSelected = r.id === selected;
    axes.forEach((a, k) => {
      const span = { rowspan: axes.length };
      rows.push(h('tr', { 'data-measurement-id': r.id, 'data-axis': a.name, class: `${k === 0 ? 'run-first' : 'run-more'}${isSelected ? ' selected' : ''}` },
        k === 0 ? [
          h('td', { ...span, title: r.id }, h('span', { class: 'mono' }, shortId(r.id)), h('div', { class: 'sub', title: r.created_at || '' }, timeAgo(r.created_at)),
            h('button', {
              class: 'small show-overlay', 'aria-pressed': isSelected ? 'true' : 'false', 'data-show': r.id,
              title: 'measured vs predicted of this measurement, below', onclick: () => onSelect(r.id),
            }, isSelected ? 'overlay shown' : 'show overlay')),
          h('td', { ...span, class: 'num' }, delayText(r.delay, ts),
            ...delayNotes(r.delay)),
        ] : null,
        h('td', { class: 'mono' }, a.name, a.quantity === 'acceleration' ? h('div', { class: 'sub' }, 'acceleration') : null),
        h('td', { class: 'num', 'data-value': a.predicted ? a.predicted.rms_error : '' }, errorText(a.predicted && a.predicted.rms_error, 'position')),
        h('td', { class: 'num', 'data-value': a.measured ? a.measured.rms_error : '' }, a.measured ? microns(a.measured.rms_error) : h('span', { class: 'sub' }, 'no position')),
        ...updateCells(a, plantName)));
    });
  }
  return h('div', { style: { overflowX: 'auto' } }, h('table', { class: 'metrics', id: 'measurements-table' },
    h('thead', {}, h('tr', {},
      h('th', {}, 'Measurement'), h('th', { class: 'num' }, 'Delay'), h('th', {}, 'Axis'),
      h('th', { class: 'num', title: 'desired − the job\'s predicted output' }, 'Predicted RMS'),
      h('th', { class: 'num', title: 'desired − the aligned measured output' }, 'Measured RMS'),
      h('th', {}, 'Model update'), h('th', { class: 'num' }, 'Prediction error before → after'), h('th', {}, 'Plant version'))),
    h('tbody', {}, ...rows)));
}

// Per axis: desired, the job's prediction, the aligned measurement and the refined model's
// prediction; as positions, or as tracking errors desired − each (where they differ).
function overlayCard(plot, axis, view, group) {
  const body = h('div', { class: 'plot-body', style: { minHeight: '250px' } });
  const accel = axis.quantity === 'acceleration';
  const card = h('section', { class: 'plot-card', 'data-plot': `overlay-${axis.name}`, 'data-view': view },
    h('div', { class: 'plot-head' }, h('h3', {}, `Axis ${axis.name}: measured vs predicted${accel ? ' (accelerations)' : ''}`)), body);
  requestAnimationFrame(() => {
    try {
      const t = plot.t || [];
      let series;
      let yLabel;
      if (view === 'position') {
        series = [
          { label: 'desired', values: axis.desired, color: COLORS.desired, width: 1.6 },
          { label: 'predicted (job\'s model)', values: axis.predicted, color: COLORS.compensated, width: 1.3 },
          { label: 'measured (aligned)', values: axis.measured, color: COLOR_MEASURED, width: 2.6 },
          { label: 'predicted (refined model)', values: axis.refined_predicted, color: COLOR_REFINED, dash: [6, 4], width: 1.3 },
        ];
        yLabel = accel ? `${axis.name} [mm/s²]` : `${axis.name} [mm]`;
      } else {
        const k = accel ? 1 : 1000;
        const diff = (v) => axis.desired.map((d, i) => (Number.isFinite(d) && Number.isFinite(v[i]) ? (d - v[i]) * k : null));
        series = [
          { label: 'predicted (job\'s model)', values: diff(axis.predicted), color: COLORS.compensated, width: 1.3 },
          { label: 'measured (aligned)', values: diff(axis.measured), color: COLOR_MEASURED, width: 2.6 },
          { label: 'predicted (refined model)', values: diff(axis.refined_predicted), color: COLOR_REFINED, dash: [6, 4], width: 1.3 },
        ];
        yLabel = accel ? 'desired − a [mm/s²]' : 'e = desired − x [µm]';
      }
      // Decimated on the measured curve's envelope; every curve keeps the same samples.
      const ref = view === 'position' ? 2 : 1;
      const ordered = [series[ref], ...series.filter((_, i) => i !== ref)];
      const d = decimateMinMax(t, ordered.map((s) => s.values.map((v) => (v === null ? NaN : v))), MAX_POINTS);
      const back = (values) => values.map((v) => (Number.isFinite(v) ? v : null));
      const decimated = series.map((s) => ({ ...s, values: back(d.ys[ordered.indexOf(s)]) }));
      const u = linePlot(body, { x: d.t, series: decimated, group, height: 250, yLabel });
      u.root.dataset.series = String(decimated.length);
      return u;
    } catch (error) {
      body.replaceChildren(h('div', { class: 'plot-empty' }, `Cannot draw: ${error.message}`));
      return null;
    }
  });
  return card;
}

const looksJson = (name, text) => /\.json$/i.test(name) || /^\s*[{[]/.test(text);

// The CSV header's columns (first non-empty line), to know whether it carries a t column.
function csvColumns(text) {
  const line = text.split('\n').find((l) => l.trim() !== '') || '';
  return line.split(',').map((c) => c.trim());
}

function uploadForm(base, sampleTime, onStored, plantName) {
  const file = h('input', { type: 'file', id: 'measurement-file', accept: '.csv,.txt,.json,text/csv,application/json', 'aria-describedby': 'measurement-help' });
  const quantity = h('select', { id: 'measurement-quantity' }, h('option', { value: 'position' }, 'position'), h('option', { value: 'acceleration' }, 'acceleration'));
  const delay = h('input', { type: 'number', id: 'measurement-delay', min: 0, step: 1, placeholder: 'estimate' });
  const update = h('input', { type: 'checkbox', id: 'measurement-update-plants', checked: true });
  const options = h('fieldset', { id: 'measurement-csv-options' }, h('legend', {}, 'CSV options (a JSON file carries its own)'),
    h('div', { class: 'form-row' },
      h('div', { class: 'field' }, h('label', { for: 'measurement-quantity' }, 'Measured quantity'), quantity),
      h('div', { class: 'field' }, h('label', { for: 'measurement-delay' }, 'Delay [samples]'), delay),
      h('label', { for: 'measurement-update-plants', class: 'check' }, update, ' refine the plant models')));
  const error = h('div', { class: 'field-error', role: 'alert', id: 'measurement-error' });
  const done = h('div', { class: 'sub', id: 'measurement-done', 'aria-live': 'polite' });
  const button = h('button', { class: 'primary', id: 'measurement-submit', type: 'submit' }, 'Upload measurement');
  let kind = 'csv';
  file.addEventListener('change', async () => {
    error.textContent = '';
    const chosen = file.files[0];
    kind = chosen && looksJson(chosen.name, await chosen.slice(0, 64).text()) ? 'json' : 'csv';
    options.disabled = kind === 'json';
  });
  const submit = async (event) => {
    event.preventDefault();
    error.textContent = '';
    error.dataset.field = '';
    done.textContent = '';
    const chosen = file.files[0];
    if (!chosen) { error.textContent = 'Choose a CSV or JSON file first.'; return; }
    const text = await chosen.text();
    button.disabled = true;
    button.textContent = 'Fitting…';
    try {
      let record;
      if (looksJson(chosen.name, text)) {
        record = await api.postText(base, text, 'application/json');
      } else {
        const query = new URLSearchParams({ quantity: quantity.value, update_plants: String(update.checked) });
        if (delay.value !== '') query.set('delay_samples', delay.value);
        if (!csvColumns(text).includes('t') && Number.isFinite(sampleTime)) query.set('sample_time_s', String(sampleTime));
        record = await api.postText(`${base}?${query}`, text, 'text/csv');
      }
      file.value = '';
      const refined = (record.axes || []).filter((a) => a.model_update && a.model_update.version);
      done.textContent = `Stored measurement ${shortId(record.id)}${refined.length ? `; new plant version${refined.length > 1 ? 's' : ''}: ${refined.map((a) => `${plantName(a.model_update.plant_id)}@${a.model_update.version}`).join(', ')}` : ''}.`;
      await onStored(record);
    } catch (e) {
      error.textContent = e.field ? `${e.field}: ${e.message}` : e.message;
      error.dataset.field = e.field || '';
    } finally {
      button.disabled = false;
      button.textContent = 'Upload measurement';
    }
  };
  return h('form', { class: 'subpanel', id: 'measurement-form', onsubmit: submit, 'aria-labelledby': 'measurement-form-title' },
    h('h3', { id: 'measurement-form-title' }, 'Add a measured run'),
    h('div', { class: 'sub', id: 'measurement-help' },
      'CSV: a header row (t, then one column per axis, e.g. t,x,y; or x.output and x.command), one row per command sample (desired + settle hold). JSON: a C7 measurement.'),
    h('div', { class: 'field wide' }, h('label', { for: 'measurement-file' }, 'Measured run (CSV or JSON file)'), file),
    options, error, done, h('div', {}, button));
}

function learnForm(id, selected) {
  const target = h('span', { class: 'mono', id: 'learn-measurement' }, '—');
  const what = h('div', { class: 'sub', hidden: true }, 'A new job of this series: the same part, its command corrected by the error measured in measurement ', target, '.');
  const gain = h('input', { type: 'number', id: 'learn-gain', min: 0, max: 1, step: 'any', placeholder: 'auto' });
  const reg = h('input', { type: 'number', id: 'learn-regularization', min: 0, step: 'any', placeholder: '1e-6' });
  const updateModel = h('input', { type: 'checkbox', id: 'learn-update-model', checked: true });
  const error = h('div', { class: 'field-error', role: 'alert', id: 'learn-error' });
  const button = h('button', { class: 'primary', id: 'learn-from', type: 'submit', disabled: true }, 'Learn from this run');
  const hint = h('div', { class: 'sub', id: 'learn-hint' }, 'A new job of this series learns from a measured run of this one: upload a measurement first.');
  const submit = async (event) => {
    event.preventDefault();
    const mid = selected();
    if (!mid) return;
    error.textContent = '';
    const learnFrom = { job_id: id, measurement: mid };
    if (gain.value !== '') learnFrom.gain = Number(gain.value);
    if (reg.value !== '') learnFrom.regularization = Number(reg.value);
    if (!updateModel.checked) learnFrom.update_model = false;
    button.disabled = true;
    try {
      const created = await api.post('/jobs', { learn_from: learnFrom });
      location.hash = `#/jobs/${encodeURIComponent(created.id)}`;
    } catch (e) {
      error.textContent = e.field ? `${e.field}: ${e.message}` : e.message;
      error.dataset.field = e.field || '';
      button.disabled = false;
    }
  };
  const el = h('form', { class: 'subpanel', id: 'learn-form', onsubmit: submit, 'aria-labelledby': 'learn-form-title' },
    h('h3', { id: 'learn-form-title' }, 'Next iteration'),
    what,
    h('div', { class: 'form-row' },
      h('div', { class: 'field' }, h('label', { for: 'learn-gain' }, 'Learning gain L (0–1]'), gain),
      h('div', { class: 'field' }, h('label', { for: 'learn-regularization' }, 'Regularization λ'), reg),
      h('label', { for: 'learn-update-model', class: 'check' }, updateModel, ' use the refined plant models')),
    error, hint, h('div', {}, button));
  return {
    el,
    update: (mid) => {
      target.textContent = mid ? shortId(mid) : '—';
      target.title = mid || '';
      button.disabled = !mid;
      hint.hidden = Boolean(mid);
      what.hidden = !mid;
    },
  };
}
