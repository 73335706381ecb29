// Coupled axis groups (claim 11, C3 coupled[]) on the job page. Per group: each axis' tracking
// error of the joint solve beside per-axis FBS run on the same coupled plant, and the
// cross-coupling terms G_ij N p_j (output i's response to input j's compensated command).

import { h, microns, factorText, verdict } from '../format.js';
import { linePlot, COLORS } from '../plots.js';
import { plotCard } from './plotcard.js';

const PER_AXIS_COLOR = COLORS.uncompensated;
const um = (values) => (values || []).map((v) => (Number.isFinite(v) ? v * 1000 : null));
// A number cell with its exact value in data-value (what the tests compare).
const cell = (value, text, cls = '') => h('td', { class: `num ${cls}`, 'data-value': Number.isFinite(value) ? value : '' }, text);

// plots: {error, coupling} from GET …/plot/error and …/plot/coupling (null when not sent);
// group: the PlotGroup of the page's time plots.
export function coupledSection(result, plots, id, group) {
  const groups = result.coupled || [];
  if (!groups.length) return null;
  return h('div', { id: 'coupled' }, ...groups.map((g, gi) => groupPanel(result, g, gi, plots, id, group)));
}

function groupPanel(result, g, gi, plots, id, group) {
  const joint = Object.fromEntries((result.axes || []).map((a) => [a.name, a.metrics || {}]));
  const perAxis = Object.fromEntries((g.per_axis_fbs || []).map((m) => [m.axis, m]));
  const names = g.axes || [];
  const prefix = `coupled-${gi}`;
  const missing = (what) => h('div', { class: 'plot-empty' }, `The service sent no ${what} series for this job.`);

  // (a) Joint against per-axis FBS, both on the coupled plant.
  const compareRows = names.map((name) => {
    const j = joint[name] || {};
    const p = perAxis[name] || {};
    return h('tr', { 'data-axis': name },
      h('th', { scope: 'row', class: 'mono' }, name),
      cell(p.rms_error, microns(p.rms_error)),
      cell(j.rms_error, microns(j.rms_error), verdict(p.rms_error, j.rms_error)),
      h('td', { class: 'num' }, factorText(p.rms_error, j.rms_error)),
      cell(p.max_error, microns(p.max_error)),
      cell(j.max_error, microns(j.max_error), verdict(p.max_error, j.max_error)),
      h('td', { class: 'num' }, factorText(p.max_error, j.max_error)));
  });
  const compare = h('table', { class: 'metrics', id: `${prefix}-compare` },
    h('caption', { class: 'sub' }, 'Tracking error of each axis on the coupled plant (desired − predicted output)'),
    h('thead', {},
      h('tr', {}, h('th', { rowspan: 2, scope: 'col' }, 'Axis'), h('th', { colspan: 3, class: 'group', scope: 'colgroup' }, 'RMS tracking error'),
        h('th', { colspan: 3, class: 'group', scope: 'colgroup' }, 'Max tracking error')),
      h('tr', {}, ...['per-axis FBS', 'joint FBS', 'reduction', 'per-axis FBS', 'joint FBS', 'reduction'].map((t) => h('th', { class: 'num', scope: 'col' }, t)))),
    h('tbody', {}, ...compareRows));
  const perAxisNote = g.per_axis_fbs_message
    ? h('div', { class: 'alert info', id: `${prefix}-per-axis-message` }, `No per-axis comparison: ${g.per_axis_fbs_message}`)
    : null;

  // Joint error per axis, with the per-axis solve's max error as dashed lines for scale (the
  // service reports per-axis FBS as numbers, not as a series).
  const errorCards = names.map((name) => plotCard(`Axis ${name}: tracking error, joint FBS [µm]`, id, ['error'], (body) => {
    const line = plots.error && plots.error.axes.find((a) => a.name === name);
    if (!line) return body.replaceChildren(missing('error'));
    const p = perAxis[name];
    const max = p && Number.isFinite(p.max_error) ? p.max_error * 1000 : null;
    const limits = max === null ? [] : [
      { value: max, label: `per-axis FBS max +${microns(p.max_error)}`, color: PER_AXIS_COLOR },
      { value: -max, label: `per-axis FBS max −${microns(p.max_error)}`, color: PER_AXIS_COLOR }];
    return linePlot(body, {
      x: plots.error.x, group, height: 190, yLabel: `e ${name} [µm]`, limits,
      series: [{ label: 'joint FBS', values: um(line.values), color: COLORS.compensated }],
    });
  }, `${prefix}-error-${name}`));

  // (b) Cross-coupling: output i (row) driven by input j (column), i != j.
  const terms = (g.cross_coupling || []);
  const term = (i, j) => terms.find((t) => t.output === i && t.input === j);
  const matrix = h('table', { class: 'metrics coupling-matrix', id: `${prefix}-matrix` },
    h('caption', { class: 'sub' }, 'Size of G_ij N p_j: output i\'s response to the compensated command of input j, RMS and max |·| over the samples'),
    h('thead', {}, h('tr', {}, h('th', { scope: 'col' }, 'output ↓ · input →'), ...names.map((j) => h('th', { class: 'num', scope: 'col' }, `from ${j}`)))),
    h('tbody', {}, ...names.map((i) => h('tr', { 'data-output': i },
      h('th', { scope: 'row', class: 'mono' }, `${i} output`),
      ...names.map((j) => {
        if (i === j) return h('td', { class: 'num sub', 'data-input': j, title: `axis ${i}'s own channel G_${i}${i}` }, 'own channel');
        const t = term(i, j);
        if (!t) return h('td', { class: 'num', 'data-input': j }, '—');
        return h('td', { class: 'num', 'data-input': j, 'data-rms': t.rms, 'data-peak': t.peak, title: `${j} drives ${i}` },
          h('span', { class: 'rms' }, microns(t.rms)), h('div', { class: 'sub peak' }, `max ${microns(t.peak)}`));
      })))));

  const coupling = plots.coupling;
  const couplingCard = plotCard('Cross-coupling terms G_ij N p_j [µm]', id, ['coupling'], (body) => {
    const lines = coupling ? coupling.axes.filter((a) => names.includes(a.output) && names.includes(a.input)) : [];
    if (!lines.length) return body.replaceChildren(missing('coupling'));
    return linePlot(body, {
      x: coupling.x, group, height: 220, yLabel: 'G_ij N p_j [µm]',
      series: lines.map((a) => ({ label: `${a.output} from ${a.input}`, values: um(a.values), color: COLORS.axes[names.indexOf(a.input) % COLORS.axes.length] })),
    });
  }, `${prefix}-coupling`);
  couplingCard.append(h('div', { class: 'plot-note' }, 'What each axis\' command does to the other axes\' positions: the part of the error per-axis FBS cannot see and the joint solve compensates. Line colour: the driving (input) axis.'));

  return h('div', { class: 'panel coupled-group', id: prefix, 'data-axes': names.join(',') },
    h('div', { class: 'toolbar', style: { marginBottom: '6px' } },
      h('h2', { style: { margin: 0 } }, `Coupled axes ${names.join(', ')}`),
      h('span', { class: 'sub' }, 'one MIMO plant: joint FBS solves all of the group\'s control points together; per-axis FBS solves each axis on its own diagonal channel G_jj, then runs on the same coupled plant')),
    h('div', { class: 'stack' },
      h('div', { style: { overflowX: 'auto' } }, compare), perAxisNote,
      h('div', { class: `grid ${names.length > 1 ? 'grid-2' : ''}` }, ...errorCards),
      h('div', { class: 'plot-note' }, 'Dashed: the largest error per-axis FBS leaves on the same axis, for scale (the service reports it as a number, not as a series).'),
      h('h3', {}, 'Cross-coupling: which axis drives which'),
      h('div', { class: 'grid grid-xy' }, h('div', { style: { overflowX: 'auto' } }, matrix), couplingCard)));
}
