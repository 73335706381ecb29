// Hash router: #/jobs, #/jobs/ID, #/new, #/new/toolpath, #/plants, #/plants/ID, #/series, #/series/ID. Each view module exports
// render(root, params) and may return a cleanup function (stops polling, destroys plots).

import { api, API, authFetch, signOut, token } from './api.js';
import { errorBox } from './format.js';
import * as jobsView from './views/jobs.js';
import * as jobView from './views/job.js';
import * as plantsView from './views/plants.js';
import * as newJobView from './views/newjob.js';
import * as newToolpathView from './views/newtoolpath.js';
import * as seriesView from './views/series.js';

const routes = [
  { pattern: /^\/jobs\/?$/, view: jobsView, nav: 'jobs' },
  { pattern: /^\/jobs\/([^/]+)$/, view: jobView, nav: 'jobs' },
  { pattern: /^\/new\/?$/, view: newJobView, nav: 'new' },
  { pattern: /^\/new\/toolpath\/?$/, view: newToolpathView, nav: 'new' },
  { pattern: /^\/plants\/?$/, view: plantsView, nav: 'plants' },
  { pattern: /^\/plants\/([^/]+)$/, view: plantsView, nav: 'plants' },
  { pattern: /^\/series\/?$/, view: seriesView, nav: 'series' },
  { pattern: /^\/series\/([^/]+)$/, view: seriesView, nav: 'series' },
];

const root = document.getElementById('view');
let cleanup = null;
let generation = 0;

async function route() {
  const path = decodeURIComponent((location.hash || '#/jobs').slice(1)) || '/jobs';
  const match = routes.map((r) => ({ r, m: r.pattern.exec(path) })).find((x) => x.m);
  if (cleanup) { try { cleanup(); } catch { /* a view's cleanup must not block navigation */ } cleanup = null; }
  for (const a of document.querySelectorAll('[data-nav]')) {
    a.classList.toggle('active', Boolean(match) && a.dataset.nav === match.r.nav);
    if (match && a.dataset.nav === match.r.nav) a.setAttribute('aria-current', 'page'); else a.removeAttribute('aria-current');
  }
  root.replaceChildren();
  if (!match) {
    location.replace('#/jobs');
    return;
  }
  const mine = ++generation;
  const context = { isCurrent: () => mine === generation };
  try {
    const result = await match.r.view.render(root, match.m.slice(1), context);
    if (mine === generation) cleanup = typeof result === 'function' ? result : null;
    else if (typeof result === 'function') result();
  } catch (error) {
    if (mine === generation) root.replaceChildren(errorBox(error, 'Cannot show this page'));
  }
}

async function pollHealth() {
  const el = document.getElementById('health');
  const [dot, text] = el.children;
  try {
    const health = await api.get('/health');
    dot.className = 'dot ok';
    const version = health && (health.version || health.status);
    text.textContent = version ? `service ${version === 'ok' ? 'ok' : version}` : 'service ok';
  } catch {
    dot.className = 'dot bad';
    text.textContent = 'service unreachable';
  }
}

// Who the dashboard acts as (GET /whoami), shown in the header when the service has tenants.
async function showTenant() {
  const el = document.getElementById('tenant');
  if (!token()) { el.hidden = true; return; }
  try {
    const me = await api.get('/whoami');
    if (me.access !== 'tokens') { el.hidden = true; return; }
    const button = document.createElement('button');
    button.id = 'sign-out';
    button.textContent = 'sign out';
    button.onclick = () => { signOut(); location.reload(); };
    const name = document.createElement('span');
    name.id = 'tenant-name';
    name.textContent = `${me.tenant}${me.admin ? ' (admin)' : ''}`;
    el.replaceChildren('tenant ', name, ' ', button);
    el.hidden = false;
  } catch {
    el.hidden = true;
  }
}

// Links into the API (result JSON, SVG plots, G-code) cannot send the token: with one, fetch
// the file with it and save it as the link would have.
document.addEventListener('click', async (event) => {
  const link = event.target.closest && event.target.closest(`a[href^="${API}/"]`);
  if (!link || !token() || event.defaultPrevented) return;
  event.preventDefault();
  const response = await authFetch(link.href);
  if (!response.ok) { alert(`Download failed: HTTP ${response.status}`); return; }
  const url = URL.createObjectURL(await response.blob());
  const save = document.createElement('a');
  save.href = url;
  save.download = link.getAttribute('download') || link.pathname.split('/').pop();
  document.body.append(save);
  save.click();
  save.remove();
  setTimeout(() => URL.revokeObjectURL(url), 5000);
});

window.addEventListener('quell-token', showTenant);
window.addEventListener('hashchange', route);
route();
showTenant();
pollHealth();
setInterval(pollHealth, 10000);
