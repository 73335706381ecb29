// New job: trajectory (CSV or C2 JSON), a plant per axis, settings; submit and follow it.

import { api, listOf } from '../api.js';
import { h, errorBox, num } from '../format.js';
import { parseTrajectory, TrajectoryError } from '../trajectory.js';
import { butterflyCsv, hframeJob, SEED_PLANTS } from '../examples.js';
import { linePlot, COLORS } from '../plots.js';
import { HANDOVER_KEY } from './newtoolpath.js';

// Settings inputs: [field path in C2, label, default, hint]. Empty means "not set" (null / default).
const SPLINE_FIELDS = [
  ['spline.degree', 'Degree m', 5, 'B-spline degree'],
  ['spline.control_points', 'Control points', '', 'empty: one per 200 samples'],
  ['spline.knot_spacing_samples', 'or knot spacing', '', 'samples between knots'],
];
const LIMIT_FIELDS = ['velocity', 'acceleration', 'jerk'];
const LIMIT_UNITS = { velocity: 'mm/s', acceleration: 'mm/s²', jerk: 'mm/s³' };
const OTHER_FIELDS = [
  ['initial_conditions.derivatives', 'Initial conditions', 2, 'derivatives matched at t = 0'],
  ['tracking_weights.velocity', 'Velocity weight', 0, 'tracking weight (Eq. 13)'],
  ['tracking_weights.acceleration', 'Acceleration weight', 0, 'tracking weight (Eq. 13)'],
  ['settle_s', 'Settle time [s]', 0, 'hold at the end, axis still after the move'],
];
// C2 "compare": baselines evaluated on the same job after the FBS solve.
const BASELINES = [['zv', 'ZV'], ['mzv', 'MZV'], ['zvd', 'ZVD'], ['ei', 'EI'], ['2hei', '2HEI'], ['3hei', '3HEI'], ['zpetc', 'ZPETC']];

export async function render(root, params, context) {
  const fields = new Map(); // C2 field path -> {input, error}
  let trajectory = null;
  let plants = [];
  try { plants = listOf(await api.get('/plants'), 'plants'); } catch { plants = []; }
  if (!context.isCurrent()) return null;

  const formError = h('div', { id: 'form-error' });
  const register = (path, input, error) => { fields.set(path, { input, error }); return input; };
  const fieldBox = (path, label, value, hint, attrs = {}) => {
    const id = `f-${path.replace(/[^a-z0-9]+/gi, '-')}`;
    const input = register(path, h('input', { type: 'number', step: 'any', id, name: path, value: value === '' ? undefined : value, placeholder: attrs.placeholder || '', 'data-field': path }), null);
    const error = h('div', { class: 'field-error', role: 'alert', 'data-error-for': path });
    fields.get(path).error = error;
    return h('div', { class: 'field' }, h('label', { for: id }, label), input, hint ? h('span', { class: 'hint' }, hint) : null, error);
  };

  // Trajectory input.
  const trajText = h('textarea', { id: 'trajectory-text', rows: 8, spellcheck: 'false', 'aria-label': 'Trajectory: CSV or C2 JSON',
    placeholder: 't,x,y\n0.000,0.0,0.0\n0.001,0.0000001,0.0000002\n…\n\nor a whole C2 job JSON' });
  const trajFile = h('input', { type: 'file', id: 'trajectory-file', accept: '.csv,.txt,.json,.gcode,.gco,.nc,text/csv,application/json', 'aria-label': 'Trajectory file (CSV, C2 JSON or G-code)' });
  const trajError = h('div', { class: 'field-error', role: 'alert', 'data-error-for': 'trajectory' });
  const trajInfo = h('div', { class: 'preview-stats', id: 'trajectory-info' }, 'CSV: a time column (t) and one column per axis, in mm and s. Or a C2 job JSON.');
  const preview = h('div', { class: 'plot-body', style: { minHeight: '0' } });
  fields.set('trajectory', { input: trajText, error: trajError });
  // A coupled group's plant comes with the C2 JSON: its errors belong to the trajectory box.
  fields.set('coupled', { input: trajText, error: trajError });
  const plantRows = h('div', { id: 'plant-rows' });
  let previewPlot = null;

  const parse = () => {
    trajError.textContent = '';
    trajText.classList.remove('invalid');
    if (!trajText.value.trim()) { trajectory = null; refreshAxes(); return; }
    try {
      trajectory = parseTrajectory(trajText.value);
      const n = trajectory.axes[0] ? trajectory.axes[0].desired.length : 0;
      trajInfo.textContent = `${trajectory.source === 'json' ? 'C2 job' : 'CSV'}: ${trajectory.axes.length} ${trajectory.axes.length === 1 ? 'axis' : 'axes'} (${trajectory.axes.map((a) => a.name).join(', ')}), ${n} samples, sample time ${num(trajectory.sampleTime * 1000)} ms, duration ${num((n - 1) * trajectory.sampleTime)} s`;
      if (trajectory.job) applyJobSettings(trajectory.job);
    } catch (error) {
      trajectory = null;
      trajText.classList.add('invalid');
      trajError.textContent = error instanceof TrajectoryError ? error.message : String(error);
      trajInfo.textContent = '';
    }
    refreshAxes();
  };
  trajText.addEventListener('change', parse);
  trajText.addEventListener('input', debounce(parse, 400));
  trajFile.addEventListener('change', async () => {
    if (!trajFile.files[0]) return;
    const text = await trajFile.files[0].text();
    // A G-code program is a toolpath: the toolpath form plans it on a machine.
    if (/\.(gcode|gco|g|nc|ngc)$/i.test(trajFile.files[0].name)) {
      try { sessionStorage.setItem(HANDOVER_KEY, text); } catch { /* storage off: paste it there */ }
      location.hash = '#/new/toolpath';
      return;
    }
    trajText.value = text;
    parse();
  });
  const example = () => {
    trajText.value = butterflyCsv(0.001, 1.0);
    parse();
    // The patent's experiment uses 51 control points; the default (one per 200 samples)
    // would give this 1001-sample path only 6, too coarse to follow it.
    const cp = fields.get('spline.control_points').input;
    if (!cp.value.trim()) cp.value = '51';
    for (const [i, a] of trajectory.axes.entries()) {
      const row = plantRows.children[i];
      // A stored plant picked by name wins; else the seed plant goes in inline.
      if (row && SEED_PLANTS[a.name] && !row.hasPlant()) row.setExample(SEED_PLANTS[a.name]);
    }
  };

  // Claim 11: the H-frame gantry of tests/data/coupled, X and Y in one coupled group.
  const coupledExample = () => {
    trajText.value = JSON.stringify(hframeJob());
    parse();
  };
  const groupOf = (name) => ((trajectory && trajectory.job && trajectory.job.coupled) || []).find((g) => Array.isArray(g.axes) && g.axes.includes(name));

  // One plant chooser per axis (none for an axis of a coupled group: the group has the plant).
  function refreshAxes() {
    if (previewPlot) { previewPlot.destroy(); previewPlot = null; }
    preview.replaceChildren();
    plantRows.replaceChildren();
    if (!trajectory) {
      plantRows.append(h('div', { class: 'sub' }, 'The axes appear here once a trajectory is loaded.'));
      return;
    }
    trajectory.axes.forEach((axis, i) => plantRows.append(plantRow(axis, i)));
    const n = trajectory.axes[0].desired.length;
    const stride = Math.max(1, Math.floor(n / 1500));
    const idx = [];
    for (let k = 0; k < n; k += stride) idx.push(k);
    requestAnimationFrame(() => {
      previewPlot = linePlot(preview, {
        x: idx.map((k) => k * trajectory.sampleTime), height: 150, yLabel: 'desired [mm]',
        series: trajectory.axes.map((a, j) => ({ label: a.name, values: idx.map((k) => a.desired[k]), color: COLORS.axes[j % COLORS.axes.length] })),
      });
    });
  }

  function plantRow(axis, i) {
    const group = groupOf(axis.name);
    if (group) return coupledRow(axis, i, group);
    const select = h('select', { id: `plant-select-${i}`, 'aria-label': `Plant for axis ${axis.name}`, 'data-field': `axes[${i}].plant` });
    const options = [h('option', { value: '' }, '— choose a plant —')];
    if (axis.plant) options.push(h('option', { value: 'inline' }, `from the job: ${axis.plant.name || axis.plant.model?.type || 'inline'}`));
    for (const p of plants) options.push(h('option', { value: `id:${p.id}` }, `${p.name || '(unnamed)'} · ${String(p.id).slice(0, 8)}`));
    options.push(h('option', { value: 'upload' }, 'Upload or paste C1 JSON…'));
    select.append(...options);
    const text = h('textarea', { rows: 3, id: `plant-json-${i}`, 'aria-label': `C1 plant JSON for axis ${axis.name}`, placeholder: '{"name": "stage-x", "model": {"type": "modal", "modes": [...]}}' });
    const file = h('input', { type: 'file', accept: '.json,application/json', id: `plant-file-${i}`, 'aria-label': `C1 plant file for axis ${axis.name}` });
    const upload = h('div', { class: 'stack', style: { gap: '4px', display: 'none' } }, file, text);
    const error = h('div', { class: 'field-error', role: 'alert', 'data-error-for': `axes[${i}].plant` });
    file.addEventListener('change', async () => { if (file.files[0]) text.value = await file.files[0].text(); });
    select.addEventListener('change', () => { upload.style.display = select.value === 'upload' ? '' : 'none'; });
    if (axis.plant) select.value = 'inline';
    else if (axis.plant_id) select.value = `id:${axis.plant_id}`;
    else {
      const guess = plants.filter((p) => p.name && (p.name === axis.name || p.name.endsWith(`-${axis.name}`)));
      if (guess.length === 1) select.value = `id:${guess[0].id}`;
    }
    fields.set(`axes[${i}].plant`, { input: select, error });
    fields.set(`axes[${i}].plant_id`, { input: select, error });
    const row = h('div', { class: 'axis-row', 'data-axis': axis.name },
      h('div', {}, h('strong', { class: 'mono' }, axis.name), h('div', { class: 'sub' }, `axis ${i + 1}`)),
      h('div', { class: 'stack', style: { gap: '4px' } }, select, upload, error),
      h('div', { class: 'sub' }, `${axis.desired.length} samples, range ${num(Math.min(...axis.desired))} … ${num(Math.max(...axis.desired))} mm`));
    row.setExample = (plant) => {
      text.value = JSON.stringify(plant, null, 1);
      select.value = 'upload';
      upload.style.display = '';
    };
    row.hasPlant = () => select.value !== '';
    row.plantFor = () => {
      if (select.value === 'inline') return { plant: axis.plant };
      if (select.value.startsWith('id:')) return { plant_id: select.value.slice(3) };
      if (select.value === 'upload') {
        try { return { plant: JSON.parse(text.value) }; } catch (e) { throw fieldError(`axes[${i}].plant`, `The C1 plant JSON is not valid JSON: ${e.message}`); }
      }
      return {};
    };
    return row;
  }

  function coupledRow(axis, i, group) {
    const model = (group.plant && group.plant.model) || {};
    const row = h('div', { class: 'axis-row', 'data-axis': axis.name, 'data-coupled': group.axes.join(',') },
      h('div', {}, h('strong', { class: 'mono' }, axis.name), h('div', { class: 'sub' }, `axis ${i + 1}`)),
      h('div', { class: 'sub' }, 'coupled with ', h('strong', { class: 'mono' }, group.axes.filter((n) => n !== axis.name).join(', ')),
        `: one MIMO plant from the job, ${(group.plant && group.plant.name) || 'unnamed'} (${model.type || '?'})`),
      h('div', { class: 'sub' }, `${axis.desired.length} samples, range ${num(Math.min(...axis.desired))} … ${num(Math.max(...axis.desired))} mm`));
    row.hasPlant = () => true;
    row.plantFor = () => ({});
    return row;
  }

  // Settings.
  const lookMode = h('select', { id: 'lookahead-mode', 'data-field': 'lookahead.mode', 'aria-label': 'Look-ahead mode' },
    h('option', { value: 'full' }, 'full (whole trajectory at once)'), h('option', { value: 'limited' }, 'limited (window by window)'));
  const lookError = h('div', { class: 'field-error', role: 'alert', 'data-error-for': 'lookahead.mode' });
  fields.set('lookahead.mode', { input: lookMode, error: lookError });
  fields.set('lookahead', { input: lookMode, error: lookError });
  const windowBox = fieldBox('lookahead.window_samples', 'Window W', 400, 'samples per window');
  const commitBox = fieldBox('lookahead.commit_samples', 'Commit B', 200, 'samples committed per window');
  const limitedBoxes = h('div', { class: 'form-row', style: { display: 'none' } }, windowBox, commitBox);
  lookMode.addEventListener('change', () => { limitedBoxes.style.display = lookMode.value === 'limited' ? '' : 'none'; });

  // Baselines to compare with: one checkbox each, plus "all".
  const compareBoxes = BASELINES.map(([key]) => h('input', { type: 'checkbox', id: `compare-${key}`, name: 'compare', value: key }));
  const compareAll = h('input', { type: 'checkbox', id: 'compare-all', 'aria-label': 'Compare with every baseline' });
  compareAll.addEventListener('change', () => { for (const box of compareBoxes) box.checked = compareAll.checked; });
  const compareError = h('div', { class: 'field-error', role: 'alert', 'data-error-for': 'compare' });
  fields.set('compare', { input: compareAll, error: compareError });
  const compareSet = h('div', { class: 'form-row', id: 'compare-options', style: { gap: '4px 14px' } },
    h('label', { for: 'compare-all' }, compareAll, ' all'),
    ...BASELINES.map(([key, label], i) => h('label', { for: `compare-${key}` }, compareBoxes[i], ` ${label}`)));

  const limitsTable = (kind) => h('div', { class: 'form-row' }, ...LIMIT_FIELDS.map((q) => fieldBox(`limits.${kind}.${q}`, `${q} [${LIMIT_UNITS[q]}]`, '', null, { placeholder: 'none' })));

  function applyJobSettings(job) {
    const set = (path, value) => { const f = fields.get(path); if (f && value !== undefined) f.input.value = value === null ? '' : value; };
    for (const [path] of SPLINE_FIELDS) set(path, get(job, path) ?? (path === 'spline.degree' ? 5 : ''));
    for (const kind of ['command', 'output']) for (const q of LIMIT_FIELDS) set(`limits.${kind}.${q}`, get(job, `limits.${kind}.${q}`) ?? '');
    for (const [path, , def] of OTHER_FIELDS) set(path, get(job, path) ?? def);
    if (Array.isArray(job.compare)) {
      for (const box of compareBoxes) box.checked = job.compare.includes(box.value);
      compareAll.checked = compareBoxes.every((box) => box.checked);
    }
    if (job.lookahead) {
      lookMode.value = job.lookahead.mode || 'full';
      lookMode.dispatchEvent(new Event('change'));
      set('lookahead.window_samples', job.lookahead.window_samples);
      set('lookahead.commit_samples', job.lookahead.commit_samples);
    }
  }

  function buildJob() {
    if (!trajectory) throw fieldError('trajectory', 'Paste or upload a trajectory first.');
    const value = (path) => {
      const v = fields.get(path).input.value.trim();
      return v === '' ? null : Number(v);
    };
    const job = {
      sample_time_s: trajectory.sampleTime,
      axes: trajectory.axes.map((a, i) => ({ name: a.name, desired: a.desired, ...plantRows.children[i].plantFor() })),
      spline: { degree: value('spline.degree') ?? 5 },
      limits: { command: {}, output: {} },
      initial_conditions: { derivatives: value('initial_conditions.derivatives') ?? 2 },
      tracking_weights: { velocity: value('tracking_weights.velocity') ?? 0, acceleration: value('tracking_weights.acceleration') ?? 0 },
      settle_s: value('settle_s') ?? 0,
      lookahead: lookMode.value === 'limited'
        ? { mode: 'limited', window_samples: value('lookahead.window_samples'), commit_samples: value('lookahead.commit_samples') }
        : { mode: 'full' },
    };
    const cp = value('spline.control_points');
    const ks = value('spline.knot_spacing_samples');
    if (cp !== null) job.spline.control_points = cp;
    if (ks !== null) job.spline.knot_spacing_samples = ks;
    if (trajectory.job && trajectory.job.spline) {
      for (const k of ['knots', 'weights']) if (trajectory.job.spline[k]) job.spline[k] = trajectory.job.spline[k];
    }
    for (const kind of ['command', 'output']) for (const q of LIMIT_FIELDS) job.limits[kind][q] = value(`limits.${kind}.${q}`);
    const compare = compareBoxes.filter((box) => box.checked).map((box) => box.value);
    if (compare.length) job.compare = compare;
    if (trajectory.job && Array.isArray(trajectory.job.coupled)) job.coupled = trajectory.job.coupled;
    return job;
  }

  function clearErrors() {
    formError.replaceChildren();
    for (const { input, error } of fields.values()) {
      input.classList.remove('invalid');
      input.removeAttribute('aria-invalid');
      if (error) error.textContent = '';
    }
  }

  // Puts an API field error next to its control: the longest registered path that prefixes it.
  function showFieldError(field, message) {
    let best = null;
    for (const path of fields.keys()) {
      if (field === path || field.startsWith(`${path}.`) || field.startsWith(`${path}[`)) {
        if (!best || path.length > best.length) best = path;
      }
    }
    if (!best && /^(axes|sample_time_s)/.test(field)) best = 'trajectory';
    if (!best) return false;
    const { input, error } = fields.get(best);
    input.classList.add('invalid');
    input.setAttribute('aria-invalid', 'true');
    error.textContent = `${describe(field)}${message}`;
    input.focus();
    return true;
  }

  function describe(field) {
    const m = /^axes\[(\d+)\]\.desired\[(\d+)\]/.exec(field);
    if (m && trajectory) {
      const axis = trajectory.axes[Number(m[1])];
      const k = Number(m[2]);
      return `Axis ${axis ? axis.name : m[1]}, sample ${k} (t = ${num(k * trajectory.sampleTime)} s): `;
    }
    return field.startsWith('axes[') || field === 'sample_time_s' ? `${field}: ` : '';
  }

  const submitButton = h('button', { class: 'primary', type: 'submit', id: 'submit-job' }, 'Compensate');
  const submit = async (event) => {
    event.preventDefault();
    clearErrors();
    let job;
    try {
      job = buildJob();
    } catch (error) {
      if (!error.field || !showFieldError(error.field, error.message)) formError.append(errorBox(error, 'Cannot build the job'));
      return;
    }
    submitButton.disabled = true;
    submitButton.textContent = 'Submitting…';
    try {
      const created = await api.post('/jobs', job);
      // The job's status view does not carry its limits; keep them for the kinematics plots.
      try { sessionStorage.setItem(`quell.limits.${created.id}`, JSON.stringify(job.limits)); } catch { /* storage full or off */ }
      location.hash = `#/jobs/${encodeURIComponent(created.id)}`;
    } catch (error) {
      submitButton.disabled = false;
      submitButton.textContent = 'Compensate';
      if (error.status === 503) {
        formError.append(errorBox({ message: 'The job queue is full; wait a moment and submit again.' }, 'Service busy'));
      } else if (!(error.field && showFieldError(error.field, error.message))) {
        formError.append(errorBox(error, 'The service rejected the job'));
      } else {
        formError.append(h('div', { class: 'alert error', role: 'alert' }, 'The service rejected the job: see the highlighted field.'));
      }
    }
  };

  const form = h('form', { id: 'new-job-form', novalidate: true, onsubmit: submit },
    h('div', { class: 'grid', style: { gridTemplateColumns: 'minmax(0, 7fr) minmax(360px, 5fr)', alignItems: 'start' } },
      h('div', { class: 'stack' },
        h('fieldset', {}, h('legend', {}, '1 · Trajectory'),
          h('div', { class: 'toolbar', style: { marginBottom: '6px' } }, trajFile,
            h('span', { class: 'sub' }, 'or paste below'), h('span', { style: { flex: 1 } }),
            h('span', { class: 'toolbar', role: 'group', 'aria-label': 'Load an example job' },
              h('span', { class: 'sub' }, 'Load example:'),
              h('button', { type: 'button', class: 'small', onclick: example, id: 'load-example' }, 'seed butterfly'),
              h('button', { type: 'button', class: 'small', onclick: coupledExample, id: 'load-example-coupled', title: 'An H-frame gantry whose racking mode couples X and Y (tests/data/coupled)' }, 'coupled H-frame'))),
          h('div', { class: 'sub', style: { marginBottom: '6px' } }, 'A toolpath (G-code from CAM or a slicer)? ', h('a', { href: '#/new/toolpath', id: 'toolpath-link' }, 'New toolpath job'), ' — a .gcode file chosen here goes there.'),
          trajText, trajError, trajInfo, preview),
        h('fieldset', {}, h('legend', {}, '2 · Plant per axis'), plantRows,
          h('div', { class: 'sub', style: { marginTop: '6px' } }, 'Stored plants are managed on the ', h('a', { href: '#/plants' }, 'Plants'), ' page.'))),
      h('div', { class: 'stack' },
        h('fieldset', {}, h('legend', {}, '3 · Spline'), h('div', { class: 'form-row' }, ...SPLINE_FIELDS.map(([p, l, d, hint]) => fieldBox(p, l, d, hint, { placeholder: 'auto' })))),
        h('fieldset', {}, h('legend', {}, '4 · Limits (empty = none)'),
          h('div', { class: 'sub', style: { margin: '0 0 4px' } }, 'Command (what the drive is sent)'), limitsTable('command'),
          h('div', { class: 'sub', style: { margin: '8px 0 4px' } }, 'Output (predicted axis motion)'), limitsTable('output')),
        h('fieldset', {}, h('legend', {}, '5 · Solver'),
          h('div', { class: 'form-row' }, ...OTHER_FIELDS.map(([p, l, d, hint]) => fieldBox(p, l, d, hint))),
          h('div', { class: 'form-row', style: { marginTop: '8px' } }, h('div', { class: 'field', style: { maxWidth: 'none' } }, h('label', { for: 'lookahead-mode' }, 'Look-ahead'), lookMode, lookError)),
          limitedBoxes),
        h('fieldset', {}, h('legend', {}, '6 · Compare with baselines'),
          h('div', { class: 'sub', style: { margin: '0 0 4px' } }, 'Input shapers and ZPETC on the same axes; their errors appear beside FBS in the result.'),
          compareSet, compareError),
        formError,
        h('div', { class: 'toolbar' }, submitButton, h('span', { class: 'sub' }, 'The job is queued; you land on its page and see it progress.')))));

  root.append(h('div', { class: 'page-head' }, h('h1', {}, 'New job'), h('span', { class: 'sub' }, 'desired trajectory + plant per axis → compensated command')), form);
  refreshAxes();
  return () => { if (previewPlot) previewPlot.destroy(); };
}

function fieldError(field, message) {
  const e = new Error(message);
  e.field = field;
  return e;
}

function get(obj, path) {
  return path.split('.').reduce((o, k) => (o && typeof o === 'object' ? o[k] : undefined), obj);
}

function debounce(fn, ms) {
  let t = null;
  return (...args) => { clearTimeout(t); t = setTimeout(() => fn(...args), ms); };
}
