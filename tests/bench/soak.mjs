// Soak (issue 18): one real `quell serve` under mixed jobs, bad inputs and slow clients for a
// while; then the server is stopped and started again on the same data. Passes when
//   - every accepted job finished `succeeded` and its result was served (no job lost),
//   - every bad input was refused with a 4xx naming a field or a code,
//   - the restart's start-up check found nothing damaged, re-queued or warned about,
//   - RSS stayed flat: the largest sample of the last two thirds <= 1.1 x the largest of the
//     first third (after a warm-up of a tenth of the run).
// Usage: node tests/bench/soak.mjs --quell build/release/bin/quell [--minutes 30]
// Prints a summary and a markdown row for tests/bench/README.md; exit code 1 on a failure.
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const data = path.resolve(here, '../data');
const args = process.argv.slice(2);
const option = (name, fallback) => {
  const i = args.indexOf(`--${name}`);
  return i >= 0 ? args[i + 1] : fallback;
};
const quell = option('quell', process.env.QUELL_BIN);
const minutes = Number(option('minutes', '30'));
if (!quell || !(minutes > 0)) {
  console.error('usage: soak.mjs --quell PATH [--minutes N]');
  process.exit(2);
}

const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'quell-soak-'));
const small = JSON.parse(fs.readFileSync(path.join(data, 'seed_butterfly_job_small.json')));
const seed = JSON.parse(fs.readFileSync(path.join(data, 'seed_butterfly_job.json')));
const limited = JSON.parse(fs.readFileSync(path.join(data, 'seed_butterfly_limits_job.json')));

function startServer() {
  const child = spawn(quell, ['serve', '--listen', '127.0.0.1:0', '--data', path.join(dir, 'data'),
    '--workers', '2', '--grace-seconds', '2'], { stdio: ['ignore', 'pipe', 'pipe'] });
  let log = '';
  return new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`no address in 20 s:\n${log}`)), 20000);
    const take = (chunk) => {
      log += chunk;
      const match = /listening on (http:\/\/127\.0\.0\.1:(\d+))/.exec(log);
      if (match) { clearTimeout(timer); resolve({ child, url: match[1], port: Number(match[2]) }); }
    };
    child.stdout.on('data', take);
    child.stderr.on('data', take);
    child.on('exit', (code) => { clearTimeout(timer); reject(new Error(`exited ${code}:\n${log}`)); });
  });
}

function stopServer(child) {
  return new Promise((resolve) => { child.on('exit', resolve); child.kill('SIGTERM'); });
}

function rssKb(pid) {
  const status = fs.readFileSync(`/proc/${pid}/status`, 'utf8');
  return Number(/VmRSS:\s+(\d+)/.exec(status)[1]);
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const counts = { submitted: 0, succeeded: 0, not_succeeded: 0, results: 0, bad_refused: 0,
  bad_taken: 0, slow_clients: 0, deleted: 0, errors: 0 };
const problems = [];

async function jobLoop(base, deadline, pick) {
  const mine = [];
  while (Date.now() < deadline) {
    const job = structuredClone(pick());
    let response;
    try {
      response = await fetch(`${base}/api/v1/jobs`, { method: 'POST', body: JSON.stringify(job),
        headers: { 'Content-Type': 'application/json' } });
    } catch (e) { counts.errors++; problems.push(`submit: ${e.message}`); continue; }
    if (response.status === 503) { await response.text(); await sleep(200); continue; }  // queue full
    const body = await response.json();
    if (response.status !== 202 && response.status !== 201) {
      problems.push(`submit answered ${response.status}: ${JSON.stringify(body).slice(0, 200)}`);
      continue;
    }
    counts.submitted++;
    const id = body.id;
    let view;
    for (;;) {
      view = await (await fetch(`${base}/api/v1/jobs/${id}`)).json();
      if (['succeeded', 'failed', 'cancelled'].includes(view.status)) break;
      await sleep(50);
    }
    if (view.status !== 'succeeded') {
      counts.not_succeeded++;
      problems.push(`job ${id} ${view.status}: ${JSON.stringify(view.error ?? view).slice(0, 200)}`);
      continue;
    }
    counts.succeeded++;
    const result = await fetch(`${base}/api/v1/jobs/${id}/result`);
    const text = await result.text();
    if (result.status === 200 && JSON.parse(text).axes) counts.results++;
    else problems.push(`result of ${id}: ${result.status}`);
    mine.push(id);
    if (mine.length > 20) {  // keep the store bounded: delete the oldest finished job
      const old = mine.shift();
      const deleted = await fetch(`${base}/api/v1/jobs/${old}`, { method: 'DELETE' });
      if (deleted.status === 204) counts.deleted++;
      else problems.push(`DELETE ${old}: ${deleted.status}`);
    }
  }
}

// Refused inputs: each must be a 4xx with an error body, and must not create a job.
const badInputs = [
  ['{"sample_time_s": ', 'malformed JSON'],
  [JSON.stringify({ ...small, sample_time_s: -1 }), 'negative sample time'],
  [JSON.stringify({ ...small, axes: 'x' }), 'axes not an array'],
  [JSON.stringify({ ...small, settle_s: 1e6 }), 'settle beyond the sample budget'],
  [JSON.stringify({ ...small, spline: { degree: 99 } }), 'degree out of range'],
  [JSON.stringify({ ...small, limits: { command: { velocity: 'fast' } } }), 'limit not a number'],
];

async function badInputLoop(base, deadline) {
  let i = 0;
  while (Date.now() < deadline) {
    const [body, what] = badInputs[i++ % badInputs.length];
    const response = await fetch(`${base}/api/v1/jobs`, { method: 'POST', body,
      headers: { 'Content-Type': 'application/json' } });
    const answer = await response.json().catch(() => ({}));
    if (response.status >= 400 && response.status < 500 && answer.error) counts.bad_refused++;
    else { counts.bad_taken++; problems.push(`${what}: ${response.status}`); }
    await sleep(100);
  }
}

// A slowloris (headers a byte at a time) and a slow reader of a large result, in turn.
function slowClient(port, request, readSlowly) {
  return new Promise((resolve) => {
    const socket = net.connect(port, '127.0.0.1');
    let sent = 0;
    const timer = setInterval(() => {
      if (sent < request.length) socket.write(request[sent++]);
    }, readSlowly ? 0 : 200);
    socket.on('data', () => {
      if (readSlowly) { socket.pause(); setTimeout(() => socket.resume(), 1000); }
    });
    const done = () => { clearInterval(timer); socket.destroy(); resolve(); };
    socket.on('error', done);
    socket.on('close', done);
    setTimeout(done, 20000);
  });
}

async function slowClientLoop(base, port, deadline, largeResult) {
  while (Date.now() < deadline) {
    const slow = [];
    for (let i = 0; i < 4; ++i) {
      slow.push(slowClient(port, `GET /api/v1/health HTTP/1.1\r\nHost: x\r\nX-Pad: ${'a'.repeat(200)}\r\n\r\n`, false));
      slow.push(slowClient(port, `GET /api/v1/jobs/${largeResult}/result HTTP/1.1\r\nHost: x\r\n\r\n`, true));
    }
    await Promise.all(slow);
    counts.slow_clients += slow.length;
  }
}

const { child, url, port } = await startServer();
const start = Date.now();
const deadline = start + minutes * 60000;
const rss = [];
const sampler = setInterval(() => rss.push([Date.now() - start, rssKb(child.pid)]), 2000);

// A large result for the slow readers (the seed job with limits: 10^4 samples, 2 axes).
const large = await (await fetch(`${url}/api/v1/jobs`, { method: 'POST', body: JSON.stringify(seed) })).json();
const jobs = [small, small, small, seed, limited];
let turn = 0;
await Promise.all([
  jobLoop(url, deadline, () => jobs[turn++ % jobs.length]),
  jobLoop(url, deadline, () => small),
  jobLoop(url, deadline, () => jobs[(turn + 2) % jobs.length]),
  badInputLoop(url, deadline),
  slowClientLoop(url, port, deadline, large.id),
]);
clearInterval(sampler);
const jobsBefore = (await (await fetch(`${url}/api/v1/jobs?limit=1000`)).json());
await stopServer(child);

// The restart: the start-up check verifies every stored file.
const again = await startServer();
const health = await (await fetch(`${again.url}/api/v1/health`)).json();
const jobsAfter = (await (await fetch(`${again.url}/api/v1/jobs?limit=1000`)).json());
await stopServer(again.child);
const atStart = health.store_at_start ?? {};
for (const kind of ['damaged_outcomes', 'damaged_results', 'requeued', 'warnings'])
  if (atStart[kind] !== 0) problems.push(`restart: store_at_start.${kind} = ${atStart[kind]}`);
const listed = (j) => (Array.isArray(j) ? j : j.jobs ?? []).length;
if (listed(jobsAfter) !== listed(jobsBefore))
  problems.push(`restart: ${listed(jobsAfter)} jobs listed, ${listed(jobsBefore)} before`);

// RSS: after a tenth of the run, the first third against the rest.
const warm = rss.filter(([t]) => t > 0.1 * minutes * 60000);
const third = 0.1 * minutes * 60000 + (0.9 * minutes * 60000) / 3;
const firstPeak = Math.max(...warm.filter(([t]) => t <= third).map(([, kb]) => kb));
const laterPeak = Math.max(...warm.filter(([t]) => t > third).map(([, kb]) => kb));
const growth = laterPeak / firstPeak;
if (!(growth <= 1.1)) problems.push(`RSS grew: ${firstPeak} kB peak in the first third, ${laterPeak} kB later (x${growth.toFixed(3)})`);
if (counts.submitted === 0 || counts.results !== counts.succeeded) problems.push('jobs without results');

fs.rmSync(dir, { recursive: true, force: true });
console.log(JSON.stringify({ minutes, ...counts, rss_first_third_peak_kb: firstPeak,
  rss_later_peak_kb: laterPeak, rss_growth: Number(growth.toFixed(3)), store_at_start: atStart }, null, 1));
console.log(`| ${minutes} min | ${counts.succeeded} jobs (${counts.deleted} deleted) | ${counts.bad_refused} bad inputs refused | ${counts.slow_clients} slow clients | RSS ${Math.round(firstPeak / 1024)} -> ${Math.round(laterPeak / 1024)} MB (x${growth.toFixed(3)}) | ${problems.length ? 'FAILED' : 'passed'} |`);
for (const p of problems.slice(0, 20)) console.log(`problem: ${p}`);
process.exit(problems.length ? 1 : 0);
