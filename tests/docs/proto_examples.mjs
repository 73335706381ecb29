// The examples of proto/README.md are what the service does (issue 22: contracts that say what
// they mean). Each `<!-- example: NAME -->` JSON block is a request sent as printed or the
// response the page shows; against a real `quell serve` on a loopback port:
//   C1 is stored (201); C1-refused gets exactly C1-refused-response;
//   C2 is queued (202) and succeeds, and its result has every key of C3 with the same type
//   and the same numbers (to the 4 significant digits printed; arrays as far as shown);
//   C2-objective succeeds with its command inside its travel; C2-refused gets exactly
//   C2-refused-response; C7 posted to the C2 job gives C7-response; C2-coupled succeeds
//   with C3-coupled's keys and numbers.
// Ids, times and solve_ms differ from run to run and are not compared.
//
//   node tests/docs/proto_examples.mjs QUELL REPO_ROOT
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';

const [quell, root] = process.argv.slice(2);
const page = fs.readFileSync(path.join(root, 'proto/README.md'), 'utf8');
const examples = {};
for (const m of page.matchAll(/<!-- example: ([\w-]+) -->\n```json\n([\s\S]*?)\n```/g)) {
  examples[m[1]] = JSON.parse(m[2]);
}
for (const name of ['C1', 'C1-refused', 'C1-refused-response', 'C2', 'C2-objective',
  'C2-refused',
  'C2-refused-response', 'C3', 'C7', 'C7-response', 'C2-spline-auto', 'C3-spline-auto',
  'C2-coupled', 'C3-coupled', 'C1-mimo', 'C2-coupled-by-id']) {
  assert.ok(examples[name], `proto/README.md has no example ${name}`);
}

const varying = new Set(['id', 'job_id', 'series_id', 'created_at', 'solve_ms']);
// Every key of `shown` is in `got` with the same JSON type; numbers agree to what is printed.
function matches(shown, got, where) {
  if (Array.isArray(shown)) {
    assert.ok(Array.isArray(got), `${where}: expected an array, got ${JSON.stringify(got)}`);
    shown.forEach((v, i) => matches(v, got[i], `${where}[${i}]`));
  } else if (shown !== null && typeof shown === 'object') {
    assert.ok(got !== null && typeof got === 'object', `${where}: expected an object`);
    for (const key of Object.keys(shown)) {
      assert.ok(key in got, `${where}.${key}: shown on the page, not in the response`);
      if (!varying.has(key)) matches(shown[key], got[key], `${where}.${key}`);
    }
  } else if (typeof shown === 'number') {
    assert.equal(typeof got, 'number', `${where}: expected a number`);
    const tolerance = Math.max(1e-4, 1e-3 * Math.abs(got));
    assert.ok(Math.abs(shown - got) <= tolerance, `${where}: page ${shown}, server ${got}`);
  } else {
    assert.deepEqual(got, shown, where);
  }
}

const data = fs.mkdtempSync(path.join(os.tmpdir(), 'quell-proto-'));
const server = spawn(quell, ['serve', '--listen', '127.0.0.1:0', '--data', data, '--workers', '1'],
  { stdio: ['ignore', 'pipe', 'pipe'] });
let log = '';
const base = await new Promise((resolve, reject) => {
  const timer = setTimeout(() => reject(new Error(`no address in 15 s:\n${log}`)), 15000);
  server.stdout.on('data', (chunk) => {
    log += chunk;
    const m = /listening on (http:\/\/127\.0\.0\.1:\d+)/.exec(log);
    if (m) { clearTimeout(timer); resolve(m[1]); }
  });
  server.stderr.on('data', (chunk) => { log += chunk; });
});

async function call(method, route, body) {
  const response = await fetch(`${base}/api/v1${route}`, {
    method,
    headers: body ? { 'Content-Type': 'application/json' } : {},
    body: body ? JSON.stringify(body) : undefined,
  });
  return { status: response.status, body: await response.json() };
}

try {
  const plant = await call('POST', '/plants', examples.C1);
  assert.equal(plant.status, 201, JSON.stringify(plant.body));
  assert.equal(plant.body.version, 1);
  matches(examples.C1, plant.body, 'C1 response');

  const refusedPlant = await call('POST', '/plants', examples['C1-refused']);
  assert.equal(refusedPlant.status, 400);
  assert.deepEqual(refusedPlant.body, examples['C1-refused-response']);

  const job = await call('POST', '/jobs', examples.C2);
  assert.equal(job.status, 202, JSON.stringify(job.body));
  assert.equal(job.body.status, 'queued');
  let status = job.body.status;
  for (let i = 0; i < 300 && !['succeeded', 'failed', 'cancelled'].includes(status); ++i) {
    await new Promise((r) => setTimeout(r, 100));
    status = (await call('GET', `/jobs/${job.body.id}`)).body.status;
  }
  assert.equal(status, 'succeeded');
  const result = await call('GET', `/jobs/${job.body.id}/result`);
  assert.equal(result.status, 200);
  matches(examples.C3, result.body, 'C3');

  // A submitted job's status once it has finished (polled for up to 30 s).
  const finalStatus = async (view) => {
    let status = view.status;
    for (let i = 0; i < 300 && !['succeeded', 'failed', 'cancelled'].includes(status); ++i) {
      await new Promise((r) => setTimeout(r, 100));
      status = (await call('GET', `/jobs/${view.id}`)).body.status;
    }
    return status;
  };
  // The max-error objective inside a travel: succeeds, and the command keeps to the travel.
  const objective = await call('POST', '/jobs', examples['C2-objective']);
  assert.equal(objective.status, 202, JSON.stringify(objective.body));
  assert.equal(await finalStatus(objective.body), 'succeeded');
  const travel = examples['C2-objective'].limits.command.position;
  const objectiveResult = await call('GET', `/jobs/${objective.body.id}/result`);
  for (const v of objectiveResult.body.axes[0].command) {
    assert.ok(v >= travel.min - 1e-9 && v <= travel.max + 1e-9, `command ${v} leaves the travel`);
  }
  // Claim 8: the service chooses the control point count (spline_search in the result).
  const searched = await call('POST', '/jobs', examples['C2-spline-auto']);
  assert.equal(searched.status, 202, JSON.stringify(searched.body));
  assert.equal(await finalStatus(searched.body), 'succeeded');
  matches(examples['C3-spline-auto'], (await call('GET', `/jobs/${searched.body.id}/result`)).body,
    'C3-spline-auto');

  const refusedJob = await call('POST', '/jobs', examples['C2-refused']);
  assert.equal(refusedJob.status, 400);
  assert.deepEqual(refusedJob.body, examples['C2-refused-response']);

  const measurement = await call('POST', `/jobs/${job.body.id}/measurements`, examples.C7);
  assert.equal(measurement.status, 201, JSON.stringify(measurement.body));
  matches(examples['C7-response'], measurement.body, 'C7 response');
  const coupled = await call('POST', '/jobs', examples['C2-coupled']);
  assert.equal(coupled.status, 202, JSON.stringify(coupled.body));
  assert.equal(await finalStatus(coupled.body), 'succeeded');
  matches(examples['C3-coupled'], (await call('GET', `/jobs/${coupled.body.id}/result`)).body,
    'C3-coupled');
  // A stored MIMO plant used by id: the same result as the inline plant, bit for bit.
  const mimo = await call('POST', '/plants', examples['C1-mimo']);
  assert.equal(mimo.status, 201, JSON.stringify(mimo.body));
  assert.equal(mimo.body.inputs, 2);
  const byId = structuredClone(examples['C2-coupled']);
  byId.coupled = structuredClone(examples['C2-coupled-by-id'].coupled);
  byId.coupled[0].plant_id = mimo.body.id;
  const stored = await call('POST', '/jobs', byId);
  assert.equal(stored.status, 202, JSON.stringify(stored.body));
  assert.equal(await finalStatus(stored.body), 'succeeded');
  const inlineAxes = (await call('GET', `/jobs/${coupled.body.id}/result`)).body.axes;
  const storedAxes = (await call('GET', `/jobs/${stored.body.id}/result`)).body.axes;
  assert.deepEqual(storedAxes.map((a) => a.command), inlineAxes.map((a) => a.command));
  console.log(`proto examples: C1, C2 -> C3, C2-objective, C2-spline-auto -> C3-spline-auto, C2-coupled -> C3-coupled, C1-mimo + C2-coupled-by-id, C7 and both refusals as the page shows (${base})`);
} finally {
  server.kill('SIGTERM');
  fs.rmSync(data, { recursive: true, force: true });
}
