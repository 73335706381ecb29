// The learning step of a learn_from job (C3 learn_from and axes[i].learning): where it learned
// from and what the step chose per axis.

import { h, shortId, num, microns } from '../format.js';

export function learningStepPanel(result) {
  const from = result.learn_from;
  const axes = (result.axes || []).filter((a) => a.learning);
  if (!from && !axes.length) return null;
  const job = from && from.job_id;
  const rows = axes.map((a) => {
    const l = a.learning;
    return h('tr', { 'data-axis': a.name },
      h('td', { class: 'mono' }, h('strong', {}, a.name)),
      h('td', { class: 'num', 'data-value': l.gain }, num(l.gain, 3)),
      h('td', { class: 'num' }, num(l.regularization, 3)),
      h('td', { class: 'num' }, microns(l.noise_rms)),
      h('td', { class: 'num' }, microns(l.error_rms)),
      h('td', { class: 'num' }, microns(l.projected_rms)),
      h('td', { class: 'num' }, microns(l.step_rms)),
      h('td', { class: 'sub', style: { whiteSpace: 'normal' } }, l.message || ''));
  });
  return h('div', { class: 'panel', id: 'learning-step' },
    h('div', { class: 'toolbar', style: { marginBottom: '6px' } }, h('h2', { style: { margin: 0 } }, 'Learning step'),
      job ? h('span', { class: 'sub' }, 'learned from job ', h('a', { href: `#/jobs/${encodeURIComponent(job)}`, class: 'mono', title: job }, shortId(job)),
        from.measurement ? [', measurement ', h('span', { class: 'mono', title: from.measurement }, shortId(from.measurement))] : null,
        from.update_model === false ? ' · with the source job\'s plant models' : ' · with the refined plant models where the measurement refined them') : null),
    rows.length ? h('table', { class: 'metrics' },
      h('thead', {}, h('tr', {}, ...['Axis', 'Gain L', 'Regularization λ', 'Noise σ', 'Error learned from', 'Correctable part', 'Predicted change', ''].map((t, i) => h('th', { class: i && i < 7 ? 'num' : '', title: TITLES[i] || '' }, t)))),
      h('tbody', {}, ...rows)) : null);
}

const TITLES = [
  '',
  'the gain used (default: chosen from the measurement noise)',
  'relative to the mean diagonal of the filtered Gram matrix',
  'RMS of the measurement noise the step assumed (the refined model\'s prediction error)',
  'RMS of e = source desired − aligned measured output',
  'RMS of the part of e the spline can correct',
  'RMS of the predicted output change of this step',
];
