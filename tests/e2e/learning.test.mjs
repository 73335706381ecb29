// "Learn from the machine" in the dashboard (issue 16), in headless Chromium against the real
// `quell serve` on loopback. Run by ctest as e2e.learning (tests/e2e/CMakeLists.txt), or:
//
//   QUELL_BIN=build/release/bin/quell node --test tests/e2e/learning.test.mjs
//
// The "machine" is made up here from each job's own prediction, with no plant simulation: its
// static gain is 0.2 % higher than the model's (in deviation from the start position), its
// measurement chain is 2 samples late, and a 0.2 µm ripple at 113 Hz stands for the noise.
// Loop: job 1 (the small seed butterfly, stored plants) → measurement (REST, JSON) → job 2
// (learn_from, REST) → measurement of job 2 (uploaded as CSV through the job page) → a bad
// CSV (one sample short) is refused with its field → "Learn from this run" makes job 3.
//
// The test fails on a browser console error (except the expected 400 of the bad upload), a page
// error, or a request to a host other than 127.0.0.1.

import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { repo, startHarness, useHarness, waitForJob, plotStats } from './harness.mjs';

const GAIN_ERROR = 0.002;  // the machine's static gain relative to the model's, minus 1
const DELAY = 2;           // samples
const RIPPLE_MM = 0.0002;  // 0.2 µm
const RIPPLE_HZ = 113;

let H = null;
const ids = {};            // job1, job2, job3, m1, m2: what the steps create, for the later steps

useHarness(async () => (H = await startHarness()));

// The made-up machine's output for a job's predicted output p (see the file comment).
function machine(p, ts) {
  const y0 = p[0];
  return p.map((_, k) => {
    const late = p[Math.max(0, k - DELAY)];
    return y0 + (1 + GAIN_ERROR) * (late - y0) + RIPPLE_MM * Math.sin(2 * Math.PI * RIPPLE_HZ * k * ts);
  });
}

async function measuredRun(jobId) {
  const result = await H.api('GET', `/jobs/${jobId}/result?series=all`);
  const ts = result.sample_time_s;
  return { ts, axes: result.axes.map((a) => ({ name: a.name, output: machine(a.predicted_output, ts) })), samples: result.axes[0].command.length };
}

function csvOf(run, drop = 0) {
  const n = run.axes[0].output.length - drop;
  const lines = [`t,${run.axes.map((a) => a.name).join(',')}`];
  for (let k = 0; k < n; k++) lines.push([(k * run.ts).toFixed(6), ...run.axes.map((a) => a.output[k])].join(','));
  return `${lines.join('\n')}\n`;
}

// The uPlot of a plot card: its series labels and the non-null values per series.
async function plotData(selector) {
  return H.page.$eval(`${selector} .plot-body`, (body) => {
    const u = body.uplot;
    return { labels: u.series.slice(1).map((s) => s.label), counts: u.data.slice(1).map((d) => d.filter((v) => v !== null && Number.isFinite(v)).length), x: Array.from(u.data[0]) };
  });
}

test('job 1 measured and learned from over REST: the series lists 2 runs', async () => {
  const seed = JSON.parse(fs.readFileSync(path.join(repo, 'tests/data/seed_butterfly_job_small.json'), 'utf8'));
  // Stored plants, so that the runs name plant versions.
  for (const axis of seed.axes) {
    const plant = await H.api('POST', '/plants', axis.plant);
    delete axis.plant;
    axis.plant_id = plant.id;
  }
  const job1 = await H.api('POST', '/jobs', seed);
  ids.job1 = job1.id;
  assert.equal((await waitForJob(H.api, job1.id)).status, 'succeeded');
  const run = await measuredRun(job1.id);
  const m1 = await H.api('POST', `/jobs/${job1.id}/measurements`, { sample_time_s: run.ts, axes: run.axes.map((a) => ({ name: a.name, output: a.output })) });
  ids.m1 = m1.id;
  // Job 2 keeps job 1's plant models: its prediction is then the same model's response as job
  // 1's, and the made-up machine stays one machine (job 3 takes the default, the refined models).
  const job2 = await H.api('POST', '/jobs', { learn_from: { job_id: job1.id, measurement: m1.id, update_model: false } });
  ids.job2 = job2.id;
  assert.equal((await waitForJob(H.api, job2.id)).status, 'succeeded');

  await H.page.goto(`${H.base}/#/series`);
  const row = H.page.locator(`#series-table tr[data-series-id="${job1.id}"]`);
  await row.waitFor();
  assert.equal(await row.getAttribute('data-runs'), '2');
  assert.match(await row.innerText(), /iteration 1/);
  assert.equal(await H.page.locator('nav a[data-nav="series"]').getAttribute('aria-current'), 'page');
  await H.shot('learning-series-list.png');
});

test('job 1 shows its measurement, model update and the overlay', async () => {
  await H.page.goto(`${H.base}/#/jobs/${ids.job1}`);
  await H.page.locator(`#measurements-table tr[data-measurement-id="${ids.m1}"]`).first().waitFor({ timeout: 30000 });
  const record = await H.api('GET', `/jobs/${ids.job1}/measurements/${ids.m1}`);
  const text = await H.page.locator('#measurements-table').innerText();
  assert.match(text, new RegExp(`${record.delay.samples} samples`));
  assert.match(text, record.delay.estimated ? /estimated/ : /given/);
  for (const a of record.axes) {
    const cell = H.page.locator(`#measurements-table tr[data-measurement-id="${ids.m1}"][data-axis="${a.name}"] td[data-value]`).nth(1);
    assert.equal(Number(await cell.getAttribute('data-value')), a.measured.rms_error, `axis ${a.name}: measured RMS`);
    assert.match(await cell.innerText(), / µm$/);
    assert.match(text, new RegExp(a.model_update.status));
  }
  // The overlay: three error curves per axis (predicted, measured, refined), all drawn.
  for (const a of record.axes) {
    await H.page.locator(`[data-plot="overlay-${a.name}"] canvas`).waitFor();
  }
  await H.page.waitForTimeout(300);
  for (const a of record.axes) {
    const data = await plotData(`[data-plot="overlay-${a.name}"]`);
    assert.equal(data.labels.length, 3, `overlay ${a.name}: ${data.labels}`);
    assert.ok(data.counts.every((c) => c > 100), `overlay ${a.name} has its samples: ${data.counts}`);
  }
  for (const s of await plotStats(H.page, '#overlay')) assert.ok(s.coloured > 200, `${s.plot} shows its series (${s.coloured} coloured pixels)`);
  await H.page.locator('#measurements').scrollIntoViewIfNeeded();
  await H.shot('learning-job1-measurements.png');
  // As positions: desired, predicted, measured, refined (four curves).
  await H.page.locator('#overlay-title label', { hasText: 'position' }).click();
  await H.page.locator('[data-plot="overlay-x"][data-view="position"] canvas').waitFor();
  await H.page.waitForTimeout(300);
  assert.equal((await plotData('[data-plot="overlay-x"]')).labels.length, 4);
  await H.page.locator('#overlay').scrollIntoViewIfNeeded();
  await H.shot('learning-overlay-position.png');

  // A JSON file goes up as JSON (the CSV options do not apply): an unknown axis is refused.
  H.allowed.push((t, where) => /status of 400/.test(t) && where.includes(`/jobs/${ids.job1}/measurements`));
  const run = await measuredRun(ids.job1);
  const file = path.join(H.dataDir, 'job1-wrong-axis.json');
  fs.writeFileSync(file, JSON.stringify({ sample_time_s: run.ts, axes: [{ name: 'z', output: run.axes[0].output }, run.axes[1]] }));
  await H.page.locator('#measurement-file').setInputFiles(file);
  await H.page.locator('#measurement-csv-options[disabled]').waitFor();
  await H.page.click('#measurement-submit');
  await H.page.locator('#measurement-error', { hasText: /^axes\[0\]\.name: / }).waitFor({ timeout: 30000 });
  assert.equal((await H.api('GET', `/jobs/${ids.job1}/measurements`)).measurements.length, 1, 'nothing stored');
});

test('job 2: a CSV uploaded through the page, a bad one refused with its field', async () => {
  // The refused upload is answered 400, which the browser logs: expected.
  H.allowed.push((text, where) => /status of 400/.test(text) && where.includes(`/jobs/${ids.job2}/measurements`));
  const run = await measuredRun(ids.job2);
  const good = path.join(H.dataDir, 'job2-run.csv');
  const bad = path.join(H.dataDir, 'job2-short.csv');
  fs.writeFileSync(good, csvOf(run));
  fs.writeFileSync(bad, csvOf(run, 1));

  await H.page.goto(`${H.base}/#/jobs/${ids.job2}`);
  await H.page.locator('#measurement-list .empty').waitFor({ timeout: 30000 });
  assert.ok(await H.page.locator('#learn-from').isDisabled(), 'nothing to learn from yet');
  assert.match(await H.page.locator('#job-series').innerText(), /iteration 1 of learning series/);
  await H.page.locator('#learning-step').waitFor();
  await H.page.locator('#measurement-file').setInputFiles(good);
  // The known latency of the made-up machine: estimated, a modal fit may take it into the model.
  await H.page.fill('#measurement-delay', String(DELAY));
  await H.page.click('#measurement-submit');
  await H.page.locator('#measurements-table').waitFor({ timeout: 30000 });
  const list = (await H.api('GET', `/jobs/${ids.job2}/measurements`)).measurements;
  assert.equal(list.length, 1);
  ids.m2 = list[0].id;
  assert.equal(list[0].samples, run.samples);
  assert.deepEqual([list[0].delay.samples, list[0].delay.estimated], [DELAY, false]);
  await H.page.locator(`#measurements-table tr[data-measurement-id="${ids.m2}"]`).first().waitFor();
  assert.equal(await H.page.locator('#learn-measurement').getAttribute('title'), ids.m2);
  await H.page.locator('[data-plot="overlay-y"] canvas').waitFor();

  await H.page.locator('#measurement-file').setInputFiles(bad);
  await H.page.click('#measurement-submit');
  const error = H.page.locator('#measurement-error');
  await error.filter({ hasText: /\S/ }).waitFor({ timeout: 30000 });
  const message = await error.innerText();
  assert.match(message, /^axes\[0\]\.output: /, message);
  assert.match(message, new RegExp(`${run.samples - 1} samples`), message);
  assert.match(message, new RegExp(`${run.samples}`), message);
  assert.equal(await error.getAttribute('data-field'), 'axes[0].output');
  assert.equal((await H.api('GET', `/jobs/${ids.job2}/measurements`)).measurements.length, 1, 'nothing stored');
  assert.equal(await H.page.locator('#measurements-table tbody tr[data-axis="x"]').count(), 1, 'the list is unchanged');
  await H.page.locator('#measurements').scrollIntoViewIfNeeded();
  await H.shot('learning-upload-refused.png');
  await H.shot('learning-job2-full.png', true);
});

test('the series view: one point per run and axis, and a table of the runs', async () => {
  const series = await H.api('GET', `/series/${ids.job1}`);
  assert.equal(series.jobs.length, 2);
  await H.page.goto(`${H.base}/#/series/${ids.job1}`);
  await H.page.locator('[data-plot="error-per-iteration"] canvas').waitFor();
  await H.page.waitForTimeout(300);
  const data = await plotData('[data-plot="error-per-iteration"]');
  assert.deepEqual(data.x, [0, 1]);
  const axes = series.jobs[0].axes.map((a) => a.name);
  assert.deepEqual(data.labels, axes.flatMap((n) => [`${n} measured`, `${n} predicted`]));
  assert.deepEqual(data.counts, axes.flatMap(() => [2, 2]), 'a measured and a predicted point per run and axis');
  const stats = await plotStats(H.page, '[data-plot="error-per-iteration"]');
  assert.ok(stats[0].coloured > 200, `the chart shows its series (${stats[0].coloured} coloured pixels)`);
  // The table: a row per run and axis with the service's numbers.
  for (const job of series.jobs) {
    for (const a of job.axes) {
      const row = H.page.locator(`#runs-table tr[data-job-id="${job.job_id}"][data-axis="${a.name}"]`);
      const values = await row.locator('td[data-value]').evaluateAll((tds) => tds.map((td) => Number(td.dataset.value)));
      assert.deepEqual(values, [a.predicted_rms_error, a.measured_rms_error], `run ${job.iteration}, axis ${a.name}`);
      if (a.plant) assert.match(await row.innerText(), new RegExp(`seed-stage-${a.name}@${a.plant.version}`));
      if (a.learning) assert.match(await row.innerText(), new RegExp(String(Number(a.learning.gain.toPrecision(3)))));
    }
  }
  assert.ok(series.jobs[1].axes.every((a) => a.learning), 'the learn_from run reports its learning step');
  await H.shot('learning-series.png', true);
});

test('"Learn from this run" on job 2 creates job 3 of the series', async () => {
  await H.page.goto(`${H.base}/#/jobs/${ids.job2}`);
  await H.page.locator(`#measurements-table tr[data-measurement-id="${ids.m2}"]`).first().waitFor({ timeout: 30000 });
  await H.page.locator('#learn-from:not([disabled])').waitFor();
  await H.page.click('#learn-from');
  await H.page.waitForURL((url) => /#\/jobs\/[0-9a-zA-Z_-]+$/.test(url.hash) && !url.hash.endsWith(ids.job2));
  ids.job3 = decodeURIComponent(H.page.url().split('#/jobs/')[1]);
  const job3 = await H.api('GET', `/jobs/${ids.job3}`);
  assert.equal(job3.series_id, ids.job1);
  assert.equal(job3.iteration, 2);
  assert.equal(job3.learn_from.job_id, ids.job2);
  assert.equal(job3.learn_from.measurement, ids.m2);
  await H.page.locator('#job-series', { hasText: 'iteration 2 of learning series' }).waitFor();
  assert.equal((await waitForJob(H.api, ids.job3)).status, 'succeeded');
  await H.page.locator('#learning-step').waitFor({ timeout: 30000 });
  await H.shot('learning-job3.png');

  await H.page.goto(`${H.base}/#/series/${ids.job1}`);
  await H.page.locator(`#runs-table tr[data-job-id="${ids.job3}"]`).first().waitFor();
  assert.match(await H.page.locator('#series-runs').innerText(), /3 runs/);
  await H.page.waitForTimeout(300);
  assert.deepEqual((await plotData('[data-plot="error-per-iteration"]')).x, [0, 1, 2]);
  await H.shot('learning-series-3.png', true);

  // The jobs list names the iteration of the learn_from jobs.
  await H.page.goto(`${H.base}/#/jobs`);
  await H.page.locator(`tr[data-job-id="${ids.job3}"] a`, { hasText: 'iteration 2' }).waitFor();
  assert.equal(await H.page.locator(`tr[data-job-id="${ids.job1}"] a`, { hasText: 'iteration' }).count(), 0);
});
