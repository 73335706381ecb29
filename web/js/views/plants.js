// Plants: the stored plant models (C1), with Bode plot, pole-zero map and mode table; for a plant
// identified from a measurement (FRF JSON or CSV, io_data) the measured points over the model's
// Bode plot, the fit quality and, for an H1 estimate, its coherence.

import { api, listOf } from '../api.js';
import { h, shortId, errorBox, emptyState, num, percent } from '../format.js';
import { complex } from '../model.js';
import { PlotGroup, linePlot, pzPlot, COLORS } from '../plots.js';

export async function render(root, [id], context) {
  const list = h('div', { class: 'panel', style: { padding: '0' } });
  const detail = h('div', { id: 'plant-detail' });
  const message = h('div');
  root.append(
    h('div', { class: 'page-head' }, h('h1', {}, 'Plants'), h('span', { class: 'sub' }, 'plant models per axis (position to position, contract C1)')),
    message,
    h('div', { class: 'grid', style: { gridTemplateColumns: '330px minmax(0, 1fr)', alignItems: 'start' } },
      h('div', { class: 'stack' }, list, uploadPanel(), csvPanel()), detail));

  let plants = [];
  try {
    plants = listOf(await api.get('/plants'), 'plants');
  } catch (error) {
    message.append(errorBox(error, 'Cannot list plants'));
  }
  if (!context.isCurrent()) return null;
  if (plants.length === 0) {
    list.replaceChildren(emptyState('No plants stored', 'Upload a C1 plant JSON below, or submit a job with inline plants.'));
  } else {
    list.replaceChildren(h('table', { id: 'plants-table' },
      h('thead', {}, h('tr', {}, h('th', {}, 'Name'), h('th', {}, 'Model'), h('th', {}, 'Id'))),
      h('tbody', {}, ...plants.map((p) => h('tr', { 'data-plant-id': p.id, class: p.id === id ? 'selected' : '' },
        h('td', {}, h('a', { href: `#/plants/${encodeURIComponent(p.id)}` }, p.name || '(unnamed)')),
        h('td', { class: 'sub' }, modelSummary(p.model || p, p.fit)),
        h('td', { class: 'mono sub', title: p.id }, shortId(p.id)))))));
  }
  const selected = id || (plants[0] && plants[0].id);
  if (!selected) {
    detail.append(h('div', { class: 'panel' }, emptyState('Nothing to show', 'Pick a plant to see its Bode plot and pole-zero map.')));
    return null;
  }
  return renderDetail(detail, selected, context);
}

function modelSummary(model, fit) {
  if (!model || !model.type) return '—';
  if (model.type === 'modal' && fit) return `modal, ${(model.modes || []).length} modes, fitted`;
  if (model.type === 'modal') return `modal, ${(model.modes || []).length} modes`;
  if (model.type === 'frf') return `FRF, ${(model.frequency_hz || []).length} points`;
  return model.type.replaceAll('_', ' ');
}

// A measured FRF as CSV (frequency,real,imag or frequency,magnitude_db,phase_deg): POST
// /plants with Content-Type text/csv, name, modes and band as query parameters.
function csvPanel() {
  const file = h('input', { type: 'file', id: 'frf-csv-file', accept: '.csv,.txt,text/csv', 'aria-label': 'Measured FRF (CSV file)' });
  const name = h('input', { type: 'text', id: 'frf-name', placeholder: 'stage-x-measured', 'aria-label': 'Plant name' });
  const modes = h('input', { type: 'number', id: 'frf-modes', min: 1, max: 50, step: 1, value: 4, 'aria-label': 'Modes to fit' });
  const bandLo = h('input', { type: 'number', id: 'frf-band-lo', min: 0, step: 'any', placeholder: 'all', 'aria-label': 'Band from [Hz]' });
  const bandHi = h('input', { type: 'number', id: 'frf-band-hi', min: 0, step: 'any', placeholder: 'all', 'aria-label': 'Band to [Hz]' });
  const unity = h('input', { type: 'checkbox', id: 'frf-unity' });
  const error = h('div', { class: 'field-error', role: 'alert', id: 'frf-error' });
  const button = h('button', { class: 'primary', id: 'frf-submit' }, 'Fit and store');
  file.addEventListener('change', () => {
    if (file.files[0] && !name.value) name.value = file.files[0].name.replace(/\.[^.]*$/, '');
  });
  const submit = async () => {
    error.textContent = '';
    if (!file.files[0]) { error.textContent = 'Choose a CSV file first.'; return; }
    const query = new URLSearchParams({ modes: modes.value });
    if (name.value.trim()) query.set('name', name.value.trim());
    if (bandLo.value !== '' || bandHi.value !== '') query.set('band_hz', `${bandLo.value || 0},${bandHi.value || 1e9}`);
    if (unity.checked) query.set('unity_dc_gain', 'true');
    button.disabled = true;
    button.textContent = 'Fitting…';
    try {
      const created = await api.postText(`/plants?${query}`, await file.files[0].text(), 'text/csv');
      location.hash = `#/plants/${encodeURIComponent(created.id)}`;
    } catch (e) {
      error.textContent = e.field ? `${e.field}: ${e.message}` : e.message;
      error.dataset.field = e.field || '';
    } finally {
      button.disabled = false;
      button.textContent = 'Fit and store';
    }
  };
  button.addEventListener('click', submit);
  const field = (label, input, forId) => h('div', { class: 'field' }, h('label', { for: forId }, label), input);
  return h('div', { class: 'panel', id: 'frf-csv-form' }, h('h2', {}, 'Fit a measured FRF'),
    h('div', { class: 'stack', style: { gap: '6px' } },
      h('div', { class: 'sub' }, 'CSV columns frequency [Hz], real, imag — or frequency, magnitude [dB], phase [deg]; a header line names them.'),
      file,
      h('div', { class: 'form-row' }, field('Name', name, 'frf-name'), field('Modes', modes, 'frf-modes')),
      h('div', { class: 'form-row' }, field('Band from [Hz]', bandLo, 'frf-band-lo'), field('to [Hz]', bandHi, 'frf-band-hi')),
      h('label', { for: 'frf-unity' }, unity, ' unity DC gain'),
      error,
      h('div', {}, button)));
}

function uploadPanel() {
  const text = h('textarea', { rows: 5, id: 'plant-json', placeholder: '{"name": "stage-x", "model": {"type": "modal", "modes": [...]}}', 'aria-label': 'Plant JSON (C1)' });
  const file = h('input', { type: 'file', accept: '.json,application/json', 'aria-label': 'Plant JSON file' });
  const error = h('div', { class: 'field-error', role: 'alert' });
  file.addEventListener('change', async () => { if (file.files[0]) text.value = await file.files[0].text(); });
  const submit = async () => {
    error.textContent = '';
    let body;
    try { body = JSON.parse(text.value); } catch (e) { error.textContent = `Not valid JSON: ${e.message}`; return; }
    try {
      const created = await api.post('/plants', body);
      location.hash = `#/plants/${encodeURIComponent(created.id)}`;
    } catch (e) {
      error.textContent = e.field ? `${e.field}: ${e.message}` : e.message;
    }
  };
  return h('div', { class: 'panel' }, h('h2', {}, 'Add a plant'), h('div', { class: 'stack', style: { gap: '6px' } }, file, text, error,
    h('div', {}, h('button', { class: 'primary', onclick: submit, id: 'plant-submit' }, 'Store plant'))));
}

async function renderDetail(detail, id, context) {
  detail.replaceChildren(h('div', { class: 'panel sub' }, 'Loading…'));
  let plant;
  try {
    plant = await api.get(`/plants/${encodeURIComponent(id)}`);
  } catch (error) {
    detail.replaceChildren(errorBox(error, error.status === 404 ? 'No such plant' : 'Cannot read the plant'));
    return null;
  }
  if (!context.isCurrent()) return null;
  const model = plant.model || {};
  const maxMode = Math.max(0, ...((model.modes || (plant.fit && plant.fit.modes) || []).map((m) => m.frequency_hz || 0)));
  const fMin = h('input', { type: 'number', value: 1, min: 0, step: 'any', 'aria-label': 'Lowest frequency [Hz]', id: 'f-min' });
  const fMax = h('input', { type: 'number', value: maxMode > 0 ? Math.max(100, Math.ceil(maxMode * 5 / 50) * 50) : 500, min: 0, step: 'any', 'aria-label': 'Highest frequency [Hz]', id: 'f-max' });
  const plotsBox = h('div');
  let groups = [];
  const draw = async () => {
    for (const g of groups) g.destroy();
    groups = [];
    plotsBox.replaceChildren(h('div', { class: 'panel sub' }, 'Computing the frequency response…'));
    let fr;
    try {
      fr = await api.get(`/plants/${encodeURIComponent(id)}/frequency_response?f_min=${fMin.value}&f_max=${fMax.value}&points=400`);
    } catch (error) {
      plotsBox.replaceChildren(errorBox(error, 'Cannot compute the frequency response'));
      return;
    }
    if (!context.isCurrent()) return;
    groups = drawResponse(plotsBox, fr, model, plant);
  };
  const remove = async () => {
    if (!confirm(`Delete plant ${plant.name || id}?`)) return;
    try { await api.del(`/plants/${encodeURIComponent(id)}`); location.hash = '#/plants'; } catch (error) { alert(error.message); }
  };
  detail.replaceChildren(
    h('div', { class: 'panel', style: { marginBottom: '12px', padding: '8px 14px' } },
      h('div', { class: 'toolbar' },
        h('h2', { style: { margin: 0 } }, plant.name || '(unnamed plant)'),
        h('span', { class: 'mono sub', title: id }, shortId(id)),
        h('span', { class: 'sub' }, modelSummary(model, plant.fit), plant.fit ? ` to ${plant.fit.source === 'io_data' ? 'an H1 estimate from records' : 'a measured FRF'}` : ''),
        h('span', { style: { flex: 1 } }),
        h('label', { for: 'f-min' }, 'f from'), fMin, h('label', { for: 'f-max' }, 'to'), fMax, h('span', { class: 'sub' }, 'Hz'),
        h('button', { onclick: draw }, 'Update'),
        h('span', { class: 'sep' }),
        h('button', { class: 'danger small', onclick: remove }, 'Delete'))),
    plotsBox);
  await draw();
  return () => { for (const g of groups) g.destroy(); };
}

function drawResponse(box, fr, model, plant) {
  const bode = new PlotGroup('bode');
  const measured = fr.measurement && (fr.measurement.frequency_hz || []).length ? fr.measurement : null;
  // Model and measurement on one x: the merged frequencies, each series null where it has no
  // value (the model line joins across them, the measured points stand alone).
  const merged = mergeFrequencies(fr, measured);
  const f = merged.x;
  const magSeries = [{ label: 'model', values: merged.model(fr.magnitude_db), color: COLORS.compensated, width: 1.6, spanGaps: true }];
  const phaseSeries = [{ label: 'model', values: merged.model(fr.phase_deg), color: COLORS.compensated, width: 1.6, spanGaps: true }];
  if (measured) {
    // Drawn first, so that the model line stays visible over the points.
    const label = `measured${measured.coherence ? ' (H1 estimate)' : ''}`;
    magSeries.unshift({ label, values: merged.measured(measured.magnitude_db), color: COLORS.uncompensated, line: false, markers: true, markerSize: 4 });
    phaseSeries.unshift({ label, values: merged.measured(measured.phase_deg), color: COLORS.uncompensated, line: false, markers: true, markerSize: 4 });
  }
  const poles = (fr.poles || []).map(complex);
  const nmpList = (fr.non_minimum_phase_zeros || []).map(complex);
  const zeros = (fr.zeros || []).map(complex);
  // The service lists the non-minimum-phase zeros (right half-plane, or outside the unit circle
  // for a discrete plant); match them among all zeros.
  const isNmp = (z) => nmpList.some((n) => Math.abs(n[0] - z[0]) < 1e-9 * (1 + Math.abs(z[0])) && Math.abs(n[1] - z[1]) < 1e-9 * (1 + Math.abs(z[1])));
  const nmp = nmpList;
  const mp = zeros.filter((z) => !isNmp(z));

  const magCard = h('section', { class: 'plot-card', 'data-plot': 'bode-magnitude' }, h('div', { class: 'plot-head' }, h('h3', {}, 'Magnitude')), h('div', { class: 'plot-body' }));
  const phaseCard = h('section', { class: 'plot-card', 'data-plot': 'bode-phase' }, h('div', { class: 'plot-head' }, h('h3', {}, 'Phase')), h('div', { class: 'plot-body' }));
  const pzCard = h('section', { class: 'plot-card', 'data-plot': 'pole-zero' }, h('div', { class: 'plot-head' }, h('h3', {}, fr.discrete ? 'Pole-zero map (z-plane)' : 'Pole-zero map (s-plane)')), h('div', { class: 'plot-body' }),
    h('div', { class: 'plot-note' }, nmp.length ? `${nmp.length} non-minimum-phase zero${nmp.length > 1 ? 's' : ''} (filled red): the plant cannot be inverted causally; FBS handles it.` : 'All zeros in the left half-plane.'));
  const facts = h('table', { class: 'kv' }, h('tbody', {},
    h('tr', {}, h('td', {}, 'DC gain'), h('td', { class: 'num' }, num(fr.dc_gain))),
    h('tr', {}, h('td', {}, 'Poles'), h('td', { class: 'num' }, String(poles.length))),
    h('tr', {}, h('td', {}, 'Zeros'), h('td', { class: 'num' }, String(zeros.length || '—'))),
    h('tr', {}, h('td', {}, 'Non-minimum-phase zeros'), h('td', { class: `num${nmp.length ? ' worse' : ''}` }, String(nmp.length))),
    ...nmp.map((z) => h('tr', {}, h('td', { class: 'sub' }, '  at'), h('td', { class: 'num' }, `${num(z[0])} ${z[1] >= 0 ? '+' : '−'} ${num(Math.abs(z[1]))}j${fr.discrete ? '' : ' rad/s'}`)))));

  const cohCard = measured && measured.coherence
    ? h('section', { class: 'plot-card', 'data-plot': 'coherence' }, h('div', { class: 'plot-head' }, h('h3', {}, 'Coherence of the H1 estimate')), h('div', { class: 'plot-body' }),
      h('div', { class: 'plot-note' }, 'γ² near 1: the output is explained by the input; low values mark noisy or unexcited bands.'))
    : null;
  if (measured) {
    magCard.append(h('div', { class: 'plot-note', id: 'measurement-note' },
      `${measured.points} measured point${measured.points === 1 ? '' : 's'} in this range${measured.decimated ? ` (every ${Math.ceil(measured.source_points / measured.points)}th of ${measured.source_points})` : ''}, over the fitted model.`));
    if (Number.isFinite(measured.sample_time_s)) {
      // The fit maps the sampled response back to continuous time (inverse ZOH); the plot does not.
      phaseCard.append(h('div', { class: 'plot-note', id: 'sampled-note' },
        `The measurement is of the sampled plant (zero-order hold, Ts = ${num(measured.sample_time_s * 1000)} ms); the model is the continuous one fitted to it, so the measured phase lags by the hold's half-sample delay, about ${num(180 * measured.sample_time_s, 3)}° per Hz.`));
    }
  }
  const fit = plant.fit || fr.fit || null;
  box.replaceChildren(
    h('div', { class: 'grid', style: { gridTemplateColumns: 'minmax(0, 3fr) minmax(300px, 2fr)', alignItems: 'start' } },
      h('div', { class: 'stack' }, magCard, phaseCard, cohCard),
      h('div', { class: 'stack' }, fit ? fitPanel(fit) : null, pzCard, h('div', { class: 'panel' }, h('h2', {}, 'Summary'), facts), modeTable(model, plant, fr))));

  linePlot(magCard.children[1], { x: f, series: magSeries, group: bode, log: true, xLabel: 'f [Hz]', yLabel: '|G| [dB]', height: 230, xFormat: (v) => `${num(v, 4)} Hz` });
  linePlot(phaseCard.children[1], { x: f, series: phaseSeries, group: bode, log: true, xLabel: 'f [Hz]', yLabel: '∠G [deg]', height: 200, xFormat: (v) => `${num(v, 4)} Hz` });
  if (cohCard) {
    linePlot(cohCard.children[1], { x: measured.frequency_hz, series: [{ label: 'γ²', values: measured.coherence, color: COLORS.axes[2], markers: true, markerSize: 3 }], group: bode, log: true, xLabel: 'f [Hz]', yLabel: 'γ²', height: 150, yRange: [0, 1.05], xFormat: (v) => `${num(v, 4)} Hz` });
  }
  const pz = pzPlot(pzCard.children[1], {
    height: 300,
    discrete: Boolean(fr.discrete),
    groups: [
      { label: 'poles', points: poles, shape: 'x', color: '#1b2430' },
      { label: 'minimum-phase zeros', points: mp, shape: 'o', color: COLORS.compensated },
      { label: 'NMP zeros', points: nmp, shape: 'O', color: COLORS.limit },
    ],
  });
  return [bode, { destroy: () => pz.destroy() }];
}

function modeTable(model, plant, fr) {
  const modes = model.modes || (plant.fit && plant.fit.modes) || fr.modes || [];
  if (!modes.length) return h('div', { class: 'panel sub' }, 'This model type has no mode table.');
  return h('div', { class: 'panel', id: 'mode-table' }, h('h2', {}, 'Modes'),
    h('table', {},
      h('thead', {}, h('tr', {}, h('th', { class: 'num' }, '#'), h('th', { class: 'num nocase' }, 'f [Hz]'), h('th', { class: 'num nocase' }, 'ζ'), h('th', { class: 'num nocase' }, 'α'), h('th', { class: 'num nocase' }, 'β [1/s]'))),
      h('tbody', {}, ...modes.map((m, i) => h('tr', {},
        h('td', { class: 'num' }, String(i + 1)), h('td', { class: 'num' }, num(m.frequency_hz)), h('td', { class: 'num' }, num(m.damping_ratio)),
        h('td', { class: 'num' }, num(m.alpha)), h('td', { class: 'num' }, num(m.beta)))))));
}

// The model's and the measurement's frequencies merged in order; model(values) and
// measured(values) spread each series over the merged x with nulls elsewhere.
function mergeFrequencies(fr, measured) {
  const fm = fr.frequency_hz || [];
  if (!measured) return { x: fm, model: (v) => v, measured: () => [] };
  const fd = measured.frequency_hz;
  const x = [];
  const from = []; // [source, index]: 0 model, 1 measurement
  let i = 0;
  let j = 0;
  while (i < fm.length || j < fd.length) {
    if (j >= fd.length || (i < fm.length && fm[i] <= fd[j])) { x.push(fm[i]); from.push([0, i++]); } else { x.push(fd[j]); from.push([1, j++]); }
  }
  const spread = (source) => (values) => from.map(([s, k]) => (s === source && values && Number.isFinite(values[k]) ? values[k] : null));
  return { x, model: spread(0), measured: spread(1) };
}

// How well the fitted model matches the measurement (the service's "fit"), overall and per mode.
function fitPanel(fit) {
  const band = (b) => (Array.isArray(b) ? `${num(b[0])} – ${num(b[1])} Hz` : '—');
  const row = (label, value, key) => h('tr', key ? { 'data-fit': key } : {}, h('td', {}, label),
    h('td', { class: 'num', 'data-value': key && Number.isFinite(fit[key]) ? fit[key] : null }, value));
  const perMode = fit.per_mode || [];
  return h('div', { class: 'panel', id: 'fit-quality' }, h('h2', {}, 'Fit to the measurement'),
    h('table', { class: 'kv' }, h('tbody', {},
      row('Measured as', fit.source === 'io_data' ? 'input/output records (Welch H1)' : 'frequency response'),
      row('Relative RMS error', percent(fit.relative_rms_error), 'relative_rms_error'),
      row('Weighted RMS error', percent(fit.weighted_rms_error), 'weighted_rms_error'),
      row('Band fitted', band(fit.band_hz)),
      row('Points fitted', String(fit.points ?? '—')),
      row('Modes', `${fit.modes ?? perMode.length}${fit.unity_dc_gain ? ', unity DC gain' : ''}`),
      row('Iterations', `${fit.iterations ?? '—'}${fit.converged === false ? ' (not converged)' : ''}, ${fit.refinement_steps ?? 0} refinement steps`),
      row('DC gain', num(fit.dc_gain)),
      fit.coherence ? row('Coherence γ² (min / mean)', `${num(fit.coherence.min, 3)} / ${num(fit.coherence.mean, 3)}`, 'coherence') : null)),
    perMode.length ? h('h3', { style: { margin: '10px 0 2px', fontSize: '13px' } }, 'Per mode, over its half-power band') : null,
    perMode.length ? h('table', { id: 'fit-modes' },
      h('thead', {}, h('tr', {}, h('th', { class: 'num' }, '#'), h('th', { class: 'num nocase' }, 'f [Hz]'), h('th', { class: 'num nocase' }, 'ζ'),
        h('th', { class: 'num', title: 'measured points in the mode\'s half-power band' }, 'points'), h('th', { class: 'num' }, 'rel. RMS'))),
      h('tbody', {}, ...perMode.map((m, i) => h('tr', { 'data-mode': i, title: `half-power band ${band(m.band_hz)}` },
        h('td', { class: 'num' }, String(i + 1)), h('td', { class: 'num' }, num(m.frequency_hz)), h('td', { class: 'num' }, num(m.damping_ratio)),
        h('td', { class: 'num' }, String(m.points)),
        h('td', { class: 'num', 'data-value': m.relative_rms_error }, percent(m.relative_rms_error)))))) : null);
}
