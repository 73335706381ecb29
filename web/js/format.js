// Small formatting and DOM helpers shared by the views.

export function h(tag, attrs = {}, ...children) {
  const el = document.createElement(tag);
  for (const [key, value] of Object.entries(attrs || {})) {
    if (value === undefined || value === null || value === false) continue;
    if (key === 'class') el.className = value;
    else if (key === 'text') el.textContent = value;
    else if (key === 'html') el.innerHTML = value;
    else if (key.startsWith('on') && typeof value === 'function') el.addEventListener(key.slice(2), value);
    else if (key === 'style' && typeof value === 'object') Object.assign(el.style, value);
    else el.setAttribute(key, value === true ? '' : value);
  }
  append(el, children);
  return el;
}

function append(el, children) {
  for (const child of children) {
    if (child === null || child === undefined || child === false) continue;
    if (Array.isArray(child)) append(el, child);
    else el.append(child instanceof Node ? child : document.createTextNode(String(child)));
  }
}

export const shortId = (id) => String(id || '').slice(0, 8);

// Engineering-friendly number: 4 significant digits, exponent only when needed.
export function num(value, digits = 4) {
  if (value === null || value === undefined || Number.isNaN(value)) return '—';
  if (!Number.isFinite(value)) return value > 0 ? '∞' : '−∞';
  const abs = Math.abs(value);
  if (abs !== 0 && (abs < 1e-3 || abs >= 1e6)) return value.toExponential(digits - 1).replace('e', 'e');
  return Number(value.toPrecision(digits)).toString();
}

// Lengths are in the job's units (mm in the seed jobs); errors are easier to read in µm.
export function microns(mm) {
  if (mm === null || mm === undefined || !Number.isFinite(mm)) return '—';
  return `${num(mm * 1000, 4)} µm`;
}

// A ratio as a percentage with 3 significant digits ("0.812 %").
export function percent(ratio) {
  if (ratio === null || ratio === undefined || !Number.isFinite(ratio)) return '—';
  return `${num(ratio * 100, 3)} %`;
}

export function factor(before, after) {
  if (!Number.isFinite(before) || !Number.isFinite(after) || after <= 0) return null;
  return before / after;
}

export function factorText(before, after) {
  const f = factor(before, after);
  if (f === null) return '—';
  return f >= 100 ? `${Math.round(f)}×` : `${f.toFixed(f >= 10 ? 1 : 2)}×`;
}

// Green when compensation reduced the error, red when it made it larger.
export function verdict(before, after) {
  if (!Number.isFinite(before) || !Number.isFinite(after)) return '';
  return after < before ? 'better' : 'worse';
}

export function timeAgo(stamp) {
  if (!stamp) return '—';
  const t = typeof stamp === 'number' ? (stamp < 1e12 ? stamp * 1000 : stamp) : Date.parse(stamp);
  if (!Number.isFinite(t)) return String(stamp);
  const s = Math.round((Date.now() - t) / 1000);
  if (s < 5) return 'just now';
  if (s < 60) return `${s} s ago`;
  if (s < 3600) return `${Math.round(s / 60)} min ago`;
  if (s < 86400) return `${Math.round(s / 3600)} h ago`;
  return new Date(t).toLocaleString();
}

export function chip(status) {
  const s = status || 'unknown';
  return h('span', { class: `chip ${s}`, 'data-status': s }, s.replace('_', ' '));
}

export function progressBar(fraction, big = false) {
  const pct = Math.max(0, Math.min(1, Number(fraction) || 0)) * 100;
  return h('span', { class: 'progress-wrap' },
    h('span', { class: `progress${big ? ' big' : ''}`, role: 'progressbar', 'aria-valuemin': 0, 'aria-valuemax': 100, 'aria-valuenow': Math.round(pct) },
      h('div', { style: { width: `${pct}%` } })),
    h('span', { class: 'progress-label' }, `${Math.round(pct)} %`));
}

export function errorBox(error, prefix) {
  const message = error && error.message ? error.message : String(error);
  return h('div', { class: 'alert error', role: 'alert' },
    prefix ? h('strong', {}, `${prefix}: `) : null, message,
    error && error.field ? [' ', h('span', { class: 'sub' }, '(field '), h('code', {}, error.field), h('span', { class: 'sub' }, ')')] : null);
}

export function emptyState(title, text, action) {
  return h('div', { class: 'empty' }, h('strong', {}, title), h('div', {}, text), action ? h('div', { style: { marginTop: '12px' } }, action) : null);
}

export function isFinished(status) {
  return status === 'succeeded' || status === 'failed' || status === 'cancelled';
}
