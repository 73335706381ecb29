// Shared by the browser tests: the real `quell serve` on a loopback port, headless Chromium
// (playwright-core) that may only talk to 127.0.0.1, and small helpers. Environment: QUELL_BIN
// (required), QUELL_WEB_ROOT (default web/), QUELL_CHROMIUM (default /usr/lib/chromium/chromium),
// QUELL_ARTIFACTS (default tests/artifacts).

import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import { before, after, afterEach } from 'node:test';
import { createRequire } from 'node:module';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
export const repo = path.resolve(here, '../..');
export const webRoot = process.env.QUELL_WEB_ROOT || path.join(repo, 'web');
export const artifacts = process.env.QUELL_ARTIFACTS || path.join(repo, 'tests', 'artifacts');
const chromiumPath = process.env.QUELL_CHROMIUM || '/usr/lib/chromium/chromium';
const quellBin = process.env.QUELL_BIN;

const CHROMIUM_ARGS = [
  '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync',
  '--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1',
];

// playwright-core is pinned by web/package-lock.json and installed by scripts/web-setup.sh.
function loadPlaywright() {
  try {
    return createRequire(path.join(webRoot, 'package.json'))('playwright-core');
  } catch (error) {
    throw new Error(`playwright-core is not installed in ${webRoot}/node_modules: run scripts/web-setup.sh (${error.message})`);
  }
}

// Starts `quell serve` on an ephemeral loopback port and reads the port from its output.
function startServer(dataDir, serveArgs) {
  let log = '';
  const child = spawn(quellBin, ['serve', '--listen', '127.0.0.1:0', '--data', dataDir, '--web-root', webRoot, '--workers', '1', '--grace-seconds', '1', ...serveArgs],
    { stdio: ['ignore', 'pipe', 'pipe'] });
  return new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`quell serve did not report its address in 15 s:\n${log}`)), 15000);
    child.stdout.on('data', (chunk) => {
      log += chunk;
      const match = /listening on (http:\/\/127\.0\.0\.1:\d+)/.exec(log);
      if (match) { clearTimeout(timer); resolve({ child, url: match[1] }); }
    });
    child.stderr.on('data', (chunk) => { log += chunk; });
    child.on('exit', (code) => { clearTimeout(timer); reject(new Error(`quell serve exited (${code}):\n${log}`)); });
  });
}

// The server, a browser page and the problem log (console errors, page errors, requests off
// the machine). `allowed` holds predicates (text, url) for console errors a test expects.
// Options: serveArgs (more `quell serve` options), token (sent by H.api, e.g. with --tokens).
export async function startHarness({ serveArgs = [], token = '' } = {}) {
  assert.ok(quellBin, 'QUELL_BIN must name the quell program');
  assert.ok(fs.existsSync(chromiumPath), `Chromium not found at ${chromiumPath} (apt-get install chromium)`);
  assert.ok(fs.existsSync(path.join(webRoot, 'vendor', 'uPlot.esm.js')), `${webRoot}/vendor/uPlot.esm.js is missing: run scripts/web-setup.sh`);
  const { chromium } = loadPlaywright();
  fs.mkdirSync(artifacts, { recursive: true });
  const dataDir = fs.mkdtempSync(path.join(os.tmpdir(), 'quell-e2e-data-'));
  const profileDir = fs.mkdtempSync(path.join(os.tmpdir(), 'quell-e2e-chromium-'));
  const { child, url } = await startServer(dataDir, serveArgs);
  const problems = [];
  const allowed = [];
  const context = await chromium.launchPersistentContext(profileDir, {
    executablePath: chromiumPath, headless: true, args: CHROMIUM_ARGS, viewport: { width: 1280, height: 800 },
  });
  await context.route('**/*', (route) => {
    const target = new URL(route.request().url());
    if (target.hostname === '127.0.0.1') return route.continue();
    problems.push(`request off the machine: ${target.href}`);
    return route.abort('blockedbyclient');
  });
  const page = context.pages()[0] || await context.newPage();
  page.on('console', (message) => {
    if (message.type() !== 'error') return;
    const where = message.location() ? message.location().url : '';
    if (allowed.some((ok) => ok(message.text(), where))) return;
    problems.push(`console error: ${message.text()} (${where})`);
  });
  page.on('pageerror', (error) => problems.push(`page error: ${error.message}`));

  const api = async (method, route, body, contentType = 'application/json') => {
    const response = await fetch(`${url}/api/v1${route}`, {
      method,
      headers: {
        ...(body !== undefined ? { 'Content-Type': contentType } : {}),
        ...(token ? { Authorization: `Bearer ${token}` } : {}),
      },
      body: body === undefined ? undefined : typeof body === 'string' ? body : JSON.stringify(body),
    });
    const text = await response.text();
    if (!response.ok) throw new Error(`${method} ${route}: HTTP ${response.status} ${text.slice(0, 300)}`);
    return text ? JSON.parse(text) : null;
  };

  return {
    base: url, page, api, problems, allowed, dataDir,
    shot: (name, fullPage = false) => page.screenshot({ path: path.join(artifacts, name), fullPage }),
    async stop() {
      await context.close();
      child.kill('SIGTERM');
      const exited = await new Promise((resolve) => { child.once('exit', () => resolve(true)); setTimeout(() => resolve(false), 5000); });
      if (!exited) child.kill('SIGKILL');
      for (const dir of [dataDir, profileDir]) fs.rmSync(dir, { recursive: true, force: true });
    },
  };
}

// Polls GET /jobs/ID until the job has finished; returns its status view.
// The node:test hooks every browser test file needs: `start` (default startHarness()) gives
// the harness before the tests; after each test no browser problem may be left (and the
// expected console errors are forgotten); after all the harness stops, then `cleanup` runs.
export function useHarness(start = () => startHarness(), cleanup = () => {}) {
  let harness = null;
  before(async () => { harness = await start(); });
  afterEach(() => {
    harness.allowed.length = 0;
    const found = harness.problems.splice(0);
    assert.deepEqual(found, [], `browser problems:\n${found.join('\n')}`);
  });
  after(async () => {
    if (harness) await harness.stop();
    await cleanup();
  });
}

export async function waitForJob(api, id, timeoutMs = 90000) {
  const until = Date.now() + timeoutMs;
  for (;;) {
    const job = await api('GET', `/jobs/${id}`);
    if (['succeeded', 'failed', 'cancelled'].includes(job.status)) return job;
    if (Date.now() > until) throw new Error(`job ${id} still ${job.status} after ${timeoutMs} ms`);
    await new Promise((resolve) => setTimeout(resolve, 200));
  }
}

// Each uPlot canvas under `selector`: its size, its saturated (series) pixels, its points.
export async function plotStats(page, selector) {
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
