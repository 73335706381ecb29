// End-to-end tests of the dashboard (web/) in headless Chromium, driven by playwright-core,
// against the real `quell serve` on loopback. Run by ctest (tests/e2e/CMakeLists.txt), or:
//
//   QUELL_BIN=build/release/bin/quell node --test tests/e2e/dashboard.test.mjs
//
// Environment: QUELL_BIN (the quell program, required), QUELL_WEB_ROOT (default web/),
// QUELL_CHROMIUM (default /usr/lib/chromium/chromium), QUELL_ARTIFACTS (default
// tests/artifacts: screenshots and the downloaded CSV land there).
//
// Every test fails on a console error or page error in the browser, and on any request to a
// host other than 127.0.0.1 (such requests are also aborted).

import { test, before, after, afterEach } from 'node:test';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import { createRequire } from 'node:module';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const repo = path.resolve(here, '../..');
const webRoot = process.env.QUELL_WEB_ROOT || path.join(repo, 'web');
const chromiumPath = process.env.QUELL_CHROMIUM || '/usr/lib/chromium/chromium';
const artifacts = process.env.QUELL_ARTIFACTS || path.join(repo, 'tests', 'artifacts');
const quellBin = process.env.QUELL_BIN;

// playwright-core is pinned by web/package-lock.json and installed by scripts/web-setup.sh.
function loadPlaywright() {
  try {
    return createRequire(path.join(webRoot, 'package.json'))('playwright-core');
  } catch (error) {
    throw new Error(`playwright-core is not installed in ${webRoot}/node_modules: run scripts/web-setup.sh (${error.message})`);
  }
}

const CHROMIUM_ARGS = [
  '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync',
  '--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1',
];

let server = null;
let serverLog = '';
let base = '';
let dataDir = '';
let profileDir = '';
let context = null;
let page = null;
const problems = [];       // console errors, page errors, off-machine requests of the current test
const allowed = [];        // console errors a test expects, as predicates
let formJobId = null;      // the job the first test submits through the form

// Starts `quell serve` on an ephemeral loopback port and reads the port from its first line.
function startServer() {
  dataDir = fs.mkdtempSync(path.join(os.tmpdir(), 'quell-e2e-data-'));
  const child = spawn(quellBin, ['serve', '--listen', '127.0.0.1:0', '--data', dataDir, '--web-root', webRoot, '--workers', '1', '--grace-seconds', '1'],
    { stdio: ['ignore', 'pipe', 'pipe'] });
  return new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`quell serve did not report its address in 15 s:\n${serverLog}`)), 15000);
    const onData = (chunk) => {
      serverLog += chunk;
      const match = /listening on (http:\/\/127\.0\.0\.1:\d+)/.exec(serverLog);
      if (match) { clearTimeout(timer); resolve({ child, url: match[1] }); }
    };
    child.stdout.on('data', onData);
    child.stderr.on('data', (chunk) => { serverLog += chunk; });
    child.on('exit', (code) => { clearTimeout(timer); reject(new Error(`quell serve exited (${code}):\n${serverLog}`)); });
  });
}

async function api(method, route, body) {
  const response = await fetch(`${base}/api/v1${route}`, {
    method,
    headers: body ? { 'Content-Type': 'application/json' } : {},
    body: body ? JSON.stringify(body) : undefined,
  });
  const text = await response.text();
  if (!response.ok) throw new Error(`${method} ${route}: HTTP ${response.status} ${text.slice(0, 300)}`);
  return text ? JSON.parse(text) : null;
}

async function shot(name, fullPage = false) {
  await page.screenshot({ path: path.join(artifacts, name), fullPage });
}

// Each uPlot canvas must hold series pixels: saturated colours (grid and axes are grey).
async function plotStats(selector) {
  return page.$$eval(`${selector} canvas`, (canvases) => canvases.map((canvas) => {
    const ctx = canvas.getContext('2d');
    const { data } = ctx.getImageData(0, 0, canvas.width, canvas.height);
    let coloured = 0;
    for (let i = 0; i < data.length; i += 4) {
      const [r, g, b, a] = [data[i], data[i + 1], data[i + 2], data[i + 3]];
      if (a > 0 && Math.max(r, g, b) - Math.min(r, g, b) > 60) coloured++;
    }
    const owner = canvas.closest('[data-plot]');
    return { plot: owner ? owner.dataset.plot : '?', width: canvas.width, height: canvas.height, coloured, points: Number(canvas.closest('.uplot')?.dataset.points || 0) };
  }));
}

function seedPlants() {
  return JSON.parse(fs.readFileSync(path.join(repo, 'tests/data/seed_butterfly_job.json'), 'utf8')).axes.map((a) => a.plant);
}

function seedJob() {
  return JSON.parse(fs.readFileSync(path.join(repo, 'tests/data/seed_butterfly_job.json'), 'utf8'));
}

// The seed butterfly at 10 kHz as the CSV a user would upload: t, x, y.
function seedCsv() {
  const job = seedJob();
  const [x, y] = job.axes.map((a) => a.desired);
  const lines = ['t,x,y'];
  for (let k = 0; k < x.length; k++) lines.push(`${(k * job.sample_time_s).toFixed(6)},${x[k]},${y[k]}`);
  const file = path.join(dataDir, 'butterfly.csv');
  fs.writeFileSync(file, lines.join('\n'));
  return file;
}

// A job that keeps the one worker (--workers 1) busy for seconds: the butterfly back and forth
// `turns` times at 10 kHz (10,000 samples a turn), limited look-ahead. Jobs submitted meanwhile
// queue behind it, so their progress is seen whatever the machine's speed.
function blockerJob(turns) {
  const job = seedJob();
  for (const a of job.axes) {
    const out = [];
    for (let k = 0; k < turns; k++) {
      const seg = k % 2 === 0 ? a.desired : [...a.desired].reverse();
      out.push(...(out.length ? seg.slice(1) : seg));
    }
    a.desired = out;
  }
  job.spline = { degree: 5, knot_spacing_samples: 200 };
  job.lookahead = { mode: 'limited', window_samples: 4000, commit_samples: 2000 };
  return job;
}

before(async () => {
  assert.ok(quellBin, 'QUELL_BIN must name the quell program');
  assert.ok(fs.existsSync(chromiumPath), `Chromium not found at ${chromiumPath} (apt-get install chromium)`);
  assert.ok(fs.existsSync(path.join(webRoot, 'vendor', 'uPlot.esm.js')), `${webRoot}/vendor/uPlot.esm.js is missing: run scripts/web-setup.sh`);
  const { chromium } = loadPlaywright();
  fs.mkdirSync(artifacts, { recursive: true });
  const started = await startServer();
  server = started.child;
  base = started.url;
  profileDir = fs.mkdtempSync(path.join(os.tmpdir(), 'quell-e2e-chromium-'));
  context = await chromium.launchPersistentContext(profileDir, {
    executablePath: chromiumPath, headless: true, args: CHROMIUM_ARGS,
    viewport: { width: 1280, height: 800 }, acceptDownloads: true,
  });
  await context.route('**/*', (route) => {
    const url = new URL(route.request().url());
    if (url.hostname === '127.0.0.1') return route.continue();
    problems.push(`request off the machine: ${url.href}`);
    return route.abort('blockedbyclient');
  });
  page = context.pages()[0] || await context.newPage();
  page.on('console', (message) => {
    if (message.type() !== 'error') return;
    const where = message.location() ? message.location().url : '';
    if (allowed.some((ok) => ok(message.text(), where))) return;
    problems.push(`console error: ${message.text()} (${where})`);
  });
  page.on('pageerror', (error) => problems.push(`page error: ${error.message}`));
  for (const plant of seedPlants()) await api('POST', '/plants', plant);
});

afterEach(() => {
  allowed.length = 0;
  const found = problems.splice(0);
  assert.deepEqual(found, [], `browser problems:\n${found.join('\n')}`);
});

after(async () => {
  if (context) await context.close();
  if (server) {
    server.kill('SIGTERM');
    const exited = await new Promise((resolve) => { server.once('exit', () => resolve(true)); setTimeout(() => resolve(false), 5000); });
    if (!exited) server.kill('SIGKILL');
  }
  for (const dir of [dataDir, profileDir]) if (dir) fs.rmSync(dir, { recursive: true, force: true });
});

test('submit a job through the form, watch its progress, land on its plots', async () => {
  await page.goto(`${base}/#/new`);
  await page.locator('#trajectory-file').setInputFiles(seedCsv());
  await page.locator('#trajectory-info', { hasText: '10001 samples' }).waitFor();
  // The stored seed plants are picked by name (seed-stage-x for axis x, seed-stage-y for y).
  for (const i of [0, 1]) assert.match(await page.locator(`#plant-select-${i}`).inputValue(), /^id:/);
  await page.fill('#f-limits-command-velocity', '100');
  await page.fill('#f-limits-command-acceleration', '8000');
  await shot('new-job-form.png', true);
  // Occupy the worker just before submitting, so that the form's job is seen waiting.
  const blocker = await api('POST', '/jobs', blockerJob(10));
  await page.click('#submit-job');

  await page.waitForURL(/#\/jobs\/[0-9a-zA-Z-]+$/);
  const id = decodeURIComponent(page.url().split('#/jobs/')[1]);
  formJobId = id;
  await page.locator('#job-progress [role=progressbar]').waitFor({ timeout: 15000 });
  await shot('job-progress.png');
  // Free the worker for the form's job (409: the blocker finished first, which is fine too).
  await api('DELETE', `/jobs/${blocker.id}`).catch((e) => { if (!/HTTP 409/.test(e.message)) throw e; });

  await page.locator('#metrics').waitFor({ timeout: 60000 });
  await page.locator('[data-plot="spectrum"] canvas').waitFor();
  await page.waitForTimeout(300); // the last plots draw in the next animation frame
  const stats = await plotStats('#job-content');
  const plots = new Set(stats.map((s) => s.plot));
  for (const key of ['xy', 'error-before', 'error-after', 'contour', 'axis-x', 'axis-y', 'kin-velocity', 'kin-acceleration', 'kin-jerk', 'spectrum']) {
    assert.ok(plots.has(key), `plot ${key} is missing (have ${[...plots].join(', ')})`);
  }
  for (const s of stats) {
    assert.ok(s.points > 1, `plot ${s.plot} has no data points`);
    assert.ok(s.coloured > 200, `plot ${s.plot} shows no series (${s.coloured} coloured pixels)`);
  }
  await shot('job-result.png', true);
  // The README's picture: the path and error plots of the seed-sized job (copied by hand to
  // web/screenshot.png when the dashboard changes; tests/docs checks that the README's
  // picture exists).
  await page.locator('.grid-xy').screenshot({ path: path.join(artifacts, 'readme-dashboard.png') });

  // Zoom one time plot from the keyboard: every time plot follows (same x range).
  await page.locator('[data-plot="axis-x"] .uplot').focus();
  await page.keyboard.press('+');
  await page.keyboard.press('+');
  await page.keyboard.press('ArrowRight');
  const ranges = await page.$$eval('[data-plot] .plot-body', (bodies) => bodies.filter((b) => b.uplot && b.closest('[data-plot]').dataset.plot !== 'spectrum')
    .map((b) => [b.closest('[data-plot]').dataset.plot, b.uplot.scales.x.min, b.uplot.scales.x.max]));
  const [, min0, max0] = ranges.find((r) => r[0] === 'axis-x');
  assert.ok(max0 - min0 < 0.9, `the keyboard zoomed in (x range ${min0}..${max0})`);
  for (const [plot, min, max] of ranges) {
    assert.ok(Math.abs(min - min0) < 1e-9 && Math.abs(max - max0) < 1e-9, `${plot} follows the zoom: ${min}..${max} vs ${min0}..${max0}`);
  }
  await page.locator('[data-plot="kin-velocity"]').scrollIntoViewIfNeeded();
  await shot('job-zoomed.png');
  // Every download link of the page answers: the SVG of each plot and the result JSON.
  const links = await page.$$eval('#view a[download]', (as) => [...new Set(as.map((a) => a.href))]);
  assert.ok(links.filter((l) => l.endsWith('.svg')).length >= 9, `SVG links: ${links.length}`);
  for (const link of links) {
    const response = await fetch(link);
    assert.equal(response.status, 200, link);
    assert.match(response.headers.get('content-type'), link.endsWith('.svg') ? /image\/svg\+xml/ : /json/, link);
  }
  const rows = await page.locator('#metrics tbody tr').count();
  assert.equal(rows, 3, 'metrics rows: x, y, contour');
  const jobs = await api('GET', '/jobs');
  assert.equal(jobs.jobs.find((j) => j.id === id).status, 'succeeded');

  await page.goto(`${base}/#/jobs`);
  await page.locator(`tr[data-job-id="${id}"][data-status="succeeded"]`).waitFor();
  await shot('jobs-list.png');
});

// Before the cancel test: its blocker keeps the one worker busy for a while after the cancel.
test('a job compared with baselines shows them beside FBS, per axis', async () => {
  await page.goto(`${base}/#/new`);
  await page.click('#load-example');
  await page.locator('#trajectory-info', { hasText: '1001 samples' }).waitFor();
  // The example fills in the patent's 51 control points (the default would give 6 here).
  assert.equal(await page.inputValue('#f-spline-control-points'), '51');
  await page.check('#compare-all');
  for (const key of ['zv', 'mzv', 'zvd', 'ei', '2hei', '3hei', 'zpetc']) assert.ok(await page.isChecked(`#compare-${key}`), key);
  await page.click('#submit-job');
  await page.waitForURL(/#\/jobs\/[0-9a-zA-Z-]+$/);
  const id = decodeURIComponent(page.url().split('#/jobs/')[1]);
  await page.locator('#baselines').waitFor({ timeout: 90000 });
  const result = await api('GET', `/jobs/${id}/result`);
  assert.equal(result.status, 'succeeded');
  for (const axis of result.axes) {
    const m = axis.metrics;
    const want = {
      fbs: [m.rms_error, m.max_error, m.command_peak.velocity, m.command_peak.acceleration, m.command_peak.jerk],
      ...Object.fromEntries(Object.entries(axis.baselines).map(([k, b]) => [k, [b.rms_error, b.max_error, b.command_peak.velocity, b.command_peak.acceleration, b.command_peak.jerk]])),
    };
    assert.deepEqual(Object.keys(axis.baselines).sort(), ['2hei', '3hei', 'ei', 'mzv', 'zpetc', 'zv', 'zvd']);
    const table = page.locator(`[data-baselines-axis="${axis.name}"]`);
    const shownMethods = await table.locator('tbody tr').evaluateAll((trs) => trs.map((tr) => tr.dataset.method));
    assert.deepEqual(shownMethods, ['fbs', 'zv', 'mzv', 'zvd', 'ei', '2hei', '3hei', 'zpetc', 'uncompensated']);
    for (const [method, values] of Object.entries(want)) {
      const cells = await table.locator(`tr[data-method="${method}"] td[data-value]`).evaluateAll((tds) => tds.map((td) => [Number(td.dataset.value), td.innerText]));
      assert.deepEqual(cells.map((c) => c[0]), values, `axis ${axis.name}, ${method}: values`);
      // Shown in µm with 4 significant digits (errors) and as numbers (peaks).
      for (const [i, [value, text]] of cells.entries()) {
        const shownValue = Number(text.replace('µm', '').trim()) / (i < 2 ? 1000 : 1);
        assert.ok(Math.abs(shownValue - value) <= 5e-4 * Math.abs(value), `axis ${axis.name}, ${method}, column ${i}: ${text} vs ${value}`);
      }
    }
  }
  await page.locator('#baselines').scrollIntoViewIfNeeded();
  await shot('job-baselines.png');
});

test('cancel a waiting job from its page', async () => {
  // The service checks for cancellation between solver steps, so a running job may still
  // finish first; a job waiting behind the blocker is cancelled at once, deterministically.
  // The blocker (about 10 s of solving) is cancelled at the end and left to stop on its own:
  // the remaining tests need no solver.
  const running = await api('POST', '/jobs', blockerJob(30));
  const waiting = await api('POST', '/jobs', seedJob());
  await page.goto(`${base}/#/jobs`);
  await page.locator(`tr[data-job-id="${running.id}"] [role=progressbar]`).waitFor();
  await shot('jobs-running.png');
  await page.locator(`tr[data-job-id="${waiting.id}"] a`).click();
  await page.locator('#view .chip[data-status="queued"]').waitFor();
  await page.click('#cancel-job');
  await page.locator('#view .chip[data-status="cancelled"]').waitFor({ timeout: 15000 });
  await page.locator('.alert.info', { hasText: 'cancelled' }).waitFor();
  assert.equal((await api('GET', `/jobs/${waiting.id}`)).status, 'cancelled');
  await shot('job-cancelled.png');
  await api('DELETE', `/jobs/${running.id}`).catch((e) => { if (!/HTTP 409/.test(e.message)) throw e; });
});

test('download the result as CSV', async () => {
  assert.ok(formJobId, 'the job submitted through the form in the first test');
  await page.goto(`${base}/#/jobs/${formJobId}`);
  await page.locator('#download-csv').waitFor();
  const [download] = await Promise.all([page.waitForEvent('download'), page.click('#download-csv')]);
  const file = path.join(artifacts, 'result.csv');
  await download.saveAs(file);
  const lines = fs.readFileSync(file, 'utf8').trim().split('\n');
  assert.match(lines[0], /^t,/, `CSV header: ${lines[0]}`);
  assert.ok(lines[0].includes('x') && lines[0].includes('y'), `CSV header names the axes: ${lines[0]}`);
  assert.equal(lines.length, 10002, 'header + 10001 samples');
});

test('open a plant and see its Bode plot and pole-zero map', async () => {
  await page.goto(`${base}/#/plants`);
  await page.locator('#plants-table a', { hasText: 'seed-stage-y' }).click();
  await page.locator('[data-plot="bode-magnitude"] canvas').waitFor();
  await page.locator('[data-plot="pole-zero"] canvas').waitFor();
  await page.waitForTimeout(200);
  const stats = await plotStats('#plant-detail');
  for (const key of ['bode-magnitude', 'bode-phase', 'pole-zero']) {
    const s = stats.find((x) => x.plot === key);
    assert.ok(s && s.coloured > 100, `${key} shows no data`);
  }
  assert.equal(await page.locator('#mode-table tbody tr').count(), 4, 'four modes of Table 1');
  const note = await page.locator('[data-plot="pole-zero"] .plot-note').innerText();
  assert.match(note, /1 non-minimum-phase zero/);
  await shot('plant-bode.png', true);
});

test('an invalid setting shows the service\'s field error next to the field', async () => {
  // The browser logs the 400 answer to POST /jobs as a console error: that one is expected.
  allowed.push((text, where) => /status of 400/.test(text) && where.endsWith('/api/v1/jobs'));
  await page.goto(`${base}/#/new`);
  await page.click('#load-example');
  await page.locator('#trajectory-info', { hasText: '1001 samples' }).waitFor();
  await page.fill('#f-spline-degree', '0');
  await page.click('#submit-job');
  const message = page.locator('[data-error-for="spline.degree"]');
  await message.filter({ hasText: /\S/ }).waitFor();
  assert.ok((await message.innerText()).length > 5);
  assert.equal(await page.locator('#f-spline-degree').getAttribute('aria-invalid'), 'true');
  assert.match(page.url(), /#\/new$/, 'stays on the form');
  await shot('validation-error.png', true);
});

// Eq. 1 of the patent, G(s) = sum (alpha + beta s) / (s^2 + 2 zeta w s + w^2) at s = j 2 pi f,
// for the Table 1 plants of the seed job: the "measured" FRF the next test uploads.
function eq1(modes, f) {
  let re = 0;
  let im = 0;
  const s = 2 * Math.PI * f; // s = j*s
  for (const m of modes) {
    const w = 2 * Math.PI * m.frequency_hz;
    // numerator a + j b s, denominator (w^2 - s^2) + j (2 zeta w s)
    const [nr, ni] = [m.alpha, m.beta * s];
    const [dr, di] = [w * w - s * s, 2 * m.damping_ratio * w * s];
    const d = dr * dr + di * di;
    re += (nr * dr + ni * di) / d;
    im += (ni * dr - nr * di) / d;
  }
  return [re, im];
}

test('fit a measured FRF from a CSV upload and see it over the model', async () => {
  // The form's bad upload is answered 400, which the browser logs: expected.
  allowed.push((text, where) => /status of 400/.test(text) && where.includes('/api/v1/plants'));
  const modes = seedPlants()[0].model.modes; // Table 1, X axis
  const lines = ['frequency_hz,real,imag'];
  for (let k = 0; k < 300; k++) {
    const f = 2 * 100 ** (k / 299); // 2 .. 200 Hz, log-spaced
    const [re, im] = eq1(modes, f);
    lines.push(`${f},${re},${im}`);
  }
  const good = path.join(dataDir, 'stage-x-measured.csv');
  fs.writeFileSync(good, `${lines.join('\n')}\n`);
  const bad = path.join(dataDir, 'bad.csv');
  fs.writeFileSync(bad, `${lines.slice(0, 10).join('\n')}\n${lines[5]}\n`); // frequency goes back

  await page.goto(`${base}/#/plants`);
  await page.locator('#frf-csv-file').setInputFiles(bad);
  await page.fill('#frf-modes', '2');
  await page.click('#frf-submit');
  await page.locator('#frf-error', { hasText: /line 11/ }).waitFor();
  assert.match(await page.locator('#frf-error').innerText(), /increase strictly/);
  const before = await api('GET', '/plants');

  await page.locator('#frf-csv-file').setInputFiles(good);
  assert.equal(await page.inputValue('#frf-name'), 'bad', 'the name came from the first file');
  await page.fill('#frf-name', 'stage-x-measured');
  await page.fill('#frf-modes', '4');
  await page.click('#frf-submit');
  await page.waitForURL(/#\/plants\/[0-9a-zA-Z_-]+$/);
  const id = decodeURIComponent(page.url().split('#/plants/')[1]);
  assert.equal((await api('GET', '/plants')).plants.length, before.plants.length + 1);
  const plant = await api('GET', `/plants/${id}`);
  assert.equal(plant.name, 'stage-x-measured');
  assert.equal(plant.measurement.frequency_hz.length, 300);
  // The fitted modes are Table 1's (no noise in the upload).
  plant.model.modes.forEach((m, i) => assert.ok(Math.abs(m.frequency_hz - modes[i].frequency_hz) < 1e-3 * modes[i].frequency_hz, `mode ${i}: ${m.frequency_hz} Hz`));

  await page.locator('[data-plot="bode-magnitude"] canvas').waitFor();
  await page.locator('#fit-quality').waitFor();
  await page.waitForTimeout(300);
  // The measured points are on the magnitude and phase plots: one non-null value per point.
  const overlay = await page.$$eval('[data-plot^="bode-"] .plot-body', (bodies) => bodies.map((b) => {
    const u = b.uplot;
    const count = (re) => { const i = u.series.findIndex((s) => re.test(s.label)); return i > 0 ? u.data[i].filter((v) => v !== null).length : 0; };
    return { plot: b.closest('[data-plot]').dataset.plot, measured: count(/^measured/), model: count(/^model$/) };
  }));
  for (const o of overlay) {
    assert.equal(o.measured, 300, `${o.plot}: measured points drawn`);
    assert.equal(o.model, 400, `${o.plot}: model points drawn`);
  }
  const stats = await plotStats('#plant-detail');
  for (const key of ['bode-magnitude', 'bode-phase']) assert.ok(stats.find((s) => s.plot === key).coloured > 100, `${key} shows data`);
  // Fit quality as the service computed it: overall and per mode.
  const cell = page.locator('[data-fit="relative_rms_error"] td.num');
  assert.equal(Number(await cell.getAttribute('data-value')), plant.fit.relative_rms_error);
  assert.match(await cell.innerText(), /^[0-9.e+-]+ %$/);
  assert.ok(plant.fit.relative_rms_error < 1e-3, `noise-free upload fits closely: ${plant.fit.relative_rms_error}`);
  assert.equal(await page.locator('#fit-modes tbody tr').count(), 4);
  const perMode = await page.$$eval('#fit-modes td[data-value]', (tds) => tds.map((td) => Number(td.dataset.value)));
  assert.deepEqual(perMode, plant.fit.per_mode.map((m) => m.relative_rms_error));
  await shot('plant-frf-fit.png', true);
});

// One lightly damped mode (25 Hz, zeta 0.05, unity DC gain) driven by uniform noise, simulated
// here (RK4, 20 steps per held input sample): an io_data plant whose H1 estimate has coherence.
function ioDataPlant() {
  const ts = 1e-3, w = 2 * Math.PI * 25, zeta = 0.05, n = 8192;
  let state = 12345;
  const random = () => { state = (state * 1103515245 + 12345) % 2147483648; return state / 2147483648 - 0.5; };
  const input = [], output = [];
  let x1 = 0, x2 = 0;
  const f = (a, b, u) => [b, u - 2 * zeta * w * b - w * w * a];
  for (let k = 0; k < n; k++) {
    const u = random();
    input.push(u);
    output.push(w * w * x1);
    const h = ts / 20;
    for (let step = 0; step < 20; step++) {
      const k1 = f(x1, x2, u), k2 = f(x1 + h / 2 * k1[0], x2 + h / 2 * k1[1], u);
      const k3 = f(x1 + h / 2 * k2[0], x2 + h / 2 * k2[1], u), k4 = f(x1 + h * k3[0], x2 + h * k3[1], u);
      x1 += h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]);
      x2 += h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]);
    }
  }
  return { name: 'shaker-test', model: { type: 'io_data', sample_time_s: ts, input, output, modes: 1 } };
}

test('an io_data plant shows its H1 estimate with coherence', async () => {
  const created = await api('POST', '/plants', ioDataPlant());
  assert.ok(Math.abs(created.model.modes[0].frequency_hz - 25) < 0.25, `fitted ${created.model.modes[0].frequency_hz} Hz`);
  await page.goto(`${base}/#/plants/${created.id}`);
  await page.locator('[data-plot="coherence"] canvas').waitFor();
  await page.waitForTimeout(300);
  const range = `f_min=${await page.inputValue('#f-min')}&f_max=${await page.inputValue('#f-max')}`;
  const fr = await api('GET', `/plants/${created.id}/frequency_response?${range}&points=400`);
  const coherence = await page.$eval('[data-plot="coherence"] .plot-body', (b) => b.uplot.data[1]);
  assert.deepEqual(coherence, fr.measurement.coherence, 'the plotted coherence is the service\'s');
  const stats = await plotStats('#plant-detail');
  assert.ok(stats.find((s) => s.plot === 'coherence').coloured > 100, 'coherence plot shows data');
  assert.match(await page.locator('[data-fit="coherence"]').innerText(), /\d/);
  assert.match(await page.locator('#plant-detail .toolbar').innerText(), /H1 estimate/);
  assert.match(await page.locator('#sampled-note').innerText(), /Ts = 1 ms/);
  await shot('plant-io-data.png', true);
});
