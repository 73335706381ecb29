// A titled plot card of the job page: its SVG download links (GET …/plot/{series}.svg) in the
// head, the plot drawn on the next frame (the body has its width by then).

import { API } from '../api.js';
import { h, shortId } from '../format.js';

export function plotCard(title, id, svgSeries, draw, key) {
  const body = h('div', { class: 'plot-body' });
  const links = svgSeries.map((s) => h('a', { href: `${API}/jobs/${encodeURIComponent(id)}/plot/${s}.svg`, download: `quell-${shortId(id)}-${s}.svg`, title: `SVG of the ${s} series` }, `SVG ${s}`));
  const el = h('section', { class: 'plot-card', 'data-plot': key || title },
    h('div', { class: 'plot-head' }, h('h3', {}, title), h('div', { class: 'tools' }, ...links)), body);
  requestAnimationFrame(() => {
    try { draw(body); } catch (error) { body.replaceChildren(h('div', { class: 'plot-empty' }, `Cannot draw: ${error.message}`)); }
  });
  return el;
}
