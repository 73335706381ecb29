// New toolpath job (issue 17): a G-code program and a machine (axes, plants, limits) in; the
// service plans the path and compensates the axes with a plant.

import { api } from '../api.js';
import { h, errorBox } from '../format.js';
import { SEED_PLANTS } from '../examples.js';

// A small part: a square with rounded corners (G2 arcs) on two layers, and a helix down.
export const EXAMPLE_GCODE = `; Quell example: a 20 mm square with 4 mm corner arcs, two layers
G21
G90
G0 X40 Y36 Z0.2
G1 X56 F3000
G3 X60 Y40 I0 J4
G1 Y56
G3 X56 Y60 I-4 J0
G1 X44
G3 X40 Y56 I0 J-4
G1 Y40
G3 X44 Y36 I4 J0
G1 Z0.4 F600
G1 X56 F3000
G3 X60 Y40 I0 J4
G1 Y56
G3 X56 Y60 I-4 J0
G1 X44
G3 X40 Y56 I0 J-4
G1 Y40
G3 X44 Y36 I4 J0
M400
`;

// The seed's X/Y stage (Table 1 plants) as a printer-like machine; z carried.
export function exampleMachine() {
  return {
    sample_time_s: 0.001,
    axes: [
      { name: 'x', plant: SEED_PLANTS.x, velocity: 200, acceleration: 3000, jerk: 100000, travel: [0, 200] },
      { name: 'y', plant: SEED_PLANTS.y, velocity: 200, acceleration: 3000, jerk: 100000, travel: [0, 200] },
      { name: 'z', velocity: 10, acceleration: 200, jerk: 10000, travel: [0, 100] },
      { name: 'e', velocity: 60, acceleration: 5000, jerk: 1000000 },
    ],
    junction_deviation_mm: 0.013,
    rapid_feed_mm_s: 150,
    profile: 'trapezoid',
  };
}

// The New job form hands a G-code file over through sessionStorage.
export const HANDOVER_KEY = 'quell.toolpath.gcode';

export async function render(root) {
  const gcode = h('textarea', { id: 'gcode-text', rows: 14, spellcheck: 'false', 'aria-label': 'G-code program', placeholder: 'G21\nG90\nG1 X10 Y0 F3000\nG2 X20 Y0 I5 J0\n…' });
  const gcodeFile = h('input', { type: 'file', id: 'gcode-file', accept: '.gcode,.gco,.g,.nc,.ngc,.txt', 'aria-label': 'G-code file' });
  const gcodeError = h('div', { class: 'field-error', role: 'alert', 'data-error-for': 'toolpath.gcode', id: 'gcode-error' });
  const gcodeInfo = h('div', { class: 'preview-stats', id: 'gcode-info' });
  const machine = h('textarea', { id: 'machine-text', rows: 14, spellcheck: 'false', 'aria-label': 'Machine JSON (C2 machine)' });
  const machineError = h('div', { class: 'field-error', role: 'alert', 'data-error-for': 'machine', id: 'machine-error' });
  const profile = h('select', { id: 'toolpath-profile', 'aria-label': 'Feed profile' },
    h('option', { value: '' }, 'as the machine says'), h('option', { value: 'trapezoid' }, 'trapezoid (acceleration-limited)'), h('option', { value: 's_curve' }, 'S-curve (jerk-limited)'));
  const formError = h('div', { id: 'form-error' });
  const describe = () => {
    const lines = gcode.value.replace(/\n$/, '').split('\n');
    const moves = lines.filter((l) => /^\s*(N\d+\s*)?G0?[0-3](?!\d)/i.test(l)).length;
    gcodeInfo.textContent = gcode.value.trim() ? `${lines.length} lines, ${moves} G0–G3 moves` : '';
  };
  gcode.addEventListener('input', describe);
  gcodeFile.addEventListener('change', async () => {
    if (!gcodeFile.files[0]) return;
    gcode.value = await gcodeFile.files[0].text();
    describe();
  });
  try {
    const handed = sessionStorage.getItem(HANDOVER_KEY);
    if (handed) { gcode.value = handed; sessionStorage.removeItem(HANDOVER_KEY); }
  } catch { /* storage off */ }
  machine.value = JSON.stringify(exampleMachine(), null, 1);
  describe();

  // A G-code error names the line: select it in the text.
  const showLine = (line) => {
    const lines = gcode.value.split('\n');
    let start = 0;
    for (let i = 0; i < line - 1 && i < lines.length; i++) start += lines[i].length + 1;
    gcode.focus();
    gcode.setSelectionRange(start, start + (lines[line - 1] || '').length);
  };
  const submitButton = h('button', { class: 'primary', type: 'submit', id: 'submit-toolpath' }, 'Plan and compensate');
  const submit = async (event) => {
    event.preventDefault();
    for (const e of [gcodeError, machineError]) e.textContent = '';
    for (const t of [gcode, machine]) { t.classList.remove('invalid'); t.removeAttribute('aria-invalid'); }
    formError.replaceChildren();
    let machineJson;
    try {
      machineJson = JSON.parse(machine.value);
    } catch (e) {
      machine.classList.add('invalid');
      machineError.textContent = `The machine is not valid JSON: ${e.message}`;
      return;
    }
    if (!gcode.value.trim()) { gcode.classList.add('invalid'); gcodeError.textContent = 'Paste or upload a G-code program first.'; return; }
    if (profile.value) machineJson.profile = profile.value;
    submitButton.disabled = true;
    try {
      const created = await api.post('/jobs', { toolpath: { gcode: gcode.value }, machine: machineJson });
      location.hash = `#/jobs/${encodeURIComponent(created.id)}`;
    } catch (error) {
      submitButton.disabled = false;
      const field = error.field || '';
      if (field.startsWith('toolpath')) {
        gcode.classList.add('invalid');
        gcode.setAttribute('aria-invalid', 'true');
        gcodeError.textContent = error.message;
        if (error.details && Number.isInteger(error.details.line)) showLine(error.details.line);
      } else if (field.startsWith('machine')) {
        machine.classList.add('invalid');
        machine.setAttribute('aria-invalid', 'true');
        machineError.textContent = `${field}: ${error.message}`;
      } else {
        formError.append(errorBox(error, 'The service rejected the job'));
      }
    }
  };
  const example = () => { gcode.value = EXAMPLE_GCODE; describe(); };
  const form = h('form', { id: 'new-toolpath-form', novalidate: true, onsubmit: submit },
    h('div', { class: 'grid', style: { gridTemplateColumns: 'minmax(0, 6fr) minmax(360px, 5fr)', alignItems: 'start' } },
      h('fieldset', {}, h('legend', {}, '1 · G-code'),
        h('div', { class: 'toolbar', style: { marginBottom: '6px' } }, gcodeFile, h('span', { class: 'sub' }, 'or paste below'), h('span', { style: { flex: 1 } }),
          h('button', { type: 'button', class: 'small', id: 'load-gcode-example', onclick: example }, 'Load example: rounded square')),
        gcode, gcodeError, gcodeInfo),
      h('div', { class: 'stack' },
        h('fieldset', {}, h('legend', {}, '2 · Machine (C2 "machine": axes with plant, limits, travel)'), machine, machineError),
        h('fieldset', {}, h('legend', {}, '3 · Planner'), h('div', { class: 'field', style: { maxWidth: 'none' } }, h('label', { for: 'toolpath-profile' }, 'Feed profile'), profile)),
        formError,
        h('div', { class: 'toolbar' }, submitButton, h('span', { class: 'sub' }, 'Axes with a plant are compensated; the others (z, e) are carried as planned.')))));
  root.append(h('div', { class: 'page-head' }, h('h1', {}, 'New toolpath job'), h('span', { class: 'sub' }, 'G-code + machine → planned path → compensated command'),
    h('span', { class: 'spacer' }), h('a', { href: '#/new', class: 'sub' }, 'or a desired trajectory per axis →')), form);
  return null;
}
