// Jobs: every job, newest first, with live progress for running ones.

import { api, listOf } from '../api.js';
import { h, shortId, chip, progressBar, timeAgo, errorBox, emptyState, factorText, microns, isFinished, verdict } from '../format.js';
import { jobAxes, solverStatus } from '../model.js';

export async function render(root) {
  const body = h('tbody');
  const table = h('table', { id: 'jobs-table' },
    h('thead', {}, h('tr', {},
      h('th', {}, 'Job'), h('th', {}, 'Status'), h('th', {}, 'Progress'), h('th', {}, 'Created'),
      h('th', {}, 'Axes'), h('th', { class: 'num' }, 'RMS error before → after'), h('th', { class: 'num' }, 'Reduction'),
      h('th', {}, 'Solver'))),
    body);
  const holder = h('div', { class: 'panel', style: { padding: '0' } });
  const message = h('div');
  root.append(
    h('div', { class: 'page-head' }, h('h1', {}, 'Jobs'), h('span', { class: 'sub', id: 'jobs-count' }), h('span', { class: 'spacer' }),
      h('a', { class: 'button primary', href: '#/new' }, '+ New job')),
    message, holder);

  let timer = null;
  let stopped = false;
  async function refresh() {
    let active = false;
    try {
      const jobs = listOf(await api.get('/jobs'), 'jobs');
      jobs.sort((a, b) => String(b.created_at || '').localeCompare(String(a.created_at || '')));
      message.replaceChildren();
      document.getElementById('jobs-count').textContent = jobs.length ? `${jobs.length} job${jobs.length === 1 ? '' : 's'}` : '';
      if (jobs.length === 0) {
        holder.replaceChildren(emptyState('No jobs yet',
          'Submit a trajectory and a plant per axis; Quell returns the command that makes the axis follow it.',
          h('a', { class: 'button primary', href: '#/new' }, 'Create the first job')));
      } else {
        body.replaceChildren(...jobs.map(row));
        if (!holder.contains(table)) holder.replaceChildren(table);
      }
      active = jobs.some((j) => !isFinished(j.status));
    } catch (error) {
      message.replaceChildren(errorBox(error, 'Cannot list jobs'));
    }
    if (!stopped) timer = setTimeout(refresh, active ? 700 : 4000);
  }
  await refresh();
  return () => { stopped = true; clearTimeout(timer); };
}

function row(job) {
  const axes = jobAxes(job);
  const status = job.status;
  const after = axes.map((a) => a.after).filter(Number.isFinite);
  const rms = axes.length && after.length
    ? h('div', {}, ...axes.map((a) => h('div', { class: 'mono' }, `${a.name}: ${microns(a.before)} → `, h('span', { class: verdict(a.before, a.after) }, microns(a.after)))))
    : '—';
  const reduction = after.length
    ? h('div', {}, ...axes.map((a) => h('div', { class: 'mono' }, factorText(a.before, a.after))))
    : '—';
  return h('tr', { 'data-job-id': job.id, 'data-status': status },
    h('td', {}, h('a', { href: `#/jobs/${encodeURIComponent(job.id)}`, class: 'mono', title: job.id }, shortId(job.id)),
      job.iteration > 0 && job.series_id ? h('div', { class: 'sub' }, h('a', { href: `#/series/${encodeURIComponent(job.series_id)}`, title: `learning series ${job.series_id}` }, `iteration ${job.iteration}`)) : null),
    h('td', {}, chip(status)),
    h('td', {}, isFinished(status) ? h('span', { class: 'sub' }, status === 'succeeded' ? 'done' : '—') : progressBar(job.progress)),
    h('td', { title: job.created_at || '' }, timeAgo(job.created_at)),
    h('td', { class: 'mono' }, axes.map((a) => a.name).join(', ') || '—'),
    h('td', { class: 'num' }, rms),
    h('td', { class: 'num' }, reduction),
    h('td', {}, solverStatus(job) ? chip(solverStatus(job)) : h('span', { class: 'sub' }, '—')));
}
