// Coupled axes in the dashboard (issue 21, claim 11), in headless Chromium against the real
// `quell serve` on loopback. Run by ctest as e2e.coupled (tests/e2e/CMakeLists.txt), or:
//
//   QUELL_BIN=build/release/bin/quell node --test tests/e2e/coupled.test.mjs
//
// The New job form's coupled example (the H-frame of tests/data/coupled) is submitted from the
// browser; the job page's coupled panel must show both axes, joint against per-axis FBS with
// the numbers of the C3 result read from the REST API, and the cross-coupling matrix with the
// RMS and max of each off-diagonal term computed here from the C3 series.

import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { repo, artifacts, startHarness, useHarness, waitForJob, plotStats } from './harness.mjs';

let H = null;
let jobId = null;

const referenceJob = () => JSON.parse(fs.readFileSync(path.join(repo, 'tests/data/coupled/hframe_job.json'), 'utf8'));
const rms = (v) => Math.sqrt(v.reduce((s, x) => s + x * x, 0) / v.length);
const maxAbs = (v) => v.reduce((m, x) => Math.max(m, Math.abs(x)), 0);
// The page shows lengths in µm with 4 significant digits ("13.76 µm").
const shownMicrons = (text) => {
  const m = /(-?[\d.]+(?:e[-+]?\d+)?) µm/.exec(text);
  assert.ok(m, `no µm value in "${text}"`);
  return Number(m[1]) / 1000;
};
const close = (shown, exact, what) => assert.ok(Math.abs(shown - exact) <= 5e-4 * Math.abs(exact), `${what}: shown ${shown}, expected ${exact}`);

useHarness(async () => (H = await startHarness()));

test('the coupled example is the H-frame job of tests/data/coupled, submitted from the form', async () => {
  await H.page.goto(`${H.base}/#/new`);
  await H.page.locator('#load-example-coupled').click();
  assert.match(await H.page.locator('#trajectory-info').innerText(), /C2 job: 2 axes \(x, y\), 1001 samples/);
  // No plant chooser for a grouped axis: the group carries the MIMO plant.
  for (const axis of ['x', 'y']) {
    const row = H.page.locator(`#plant-rows [data-axis="${axis}"]`);
    assert.equal(await row.getAttribute('data-coupled'), 'x,y');
    assert.match(await row.innerText(), /hframe-xy \(mimo_state_space\)/);
  }
  assert.equal(await H.page.locator('#f-spline-control-points').inputValue(), '101');
  await H.shot('coupled-new.png');
  const posted = H.page.waitForRequest((r) => r.method() === 'POST' && r.url().endsWith('/api/v1/jobs'));
  await H.page.locator('#submit-job').click();
  const body = JSON.parse((await posted).postData());
  // What the browser sent is the committed job: desired samples, the group and its plant.
  const ref = referenceJob();
  assert.deepEqual(body.coupled, ref.coupled);
  assert.deepEqual(body.axes.map((a) => a.desired), ref.axes.map((a) => a.desired));
  assert.deepEqual(body.spline, ref.spline);
  assert.ok(body.axes.every((a) => !('plant' in a) && !('plant_id' in a)), 'a grouped axis sends no plant of its own');
  await H.page.waitForURL(/#\/jobs\/[0-9a-f]+$/);
  jobId = decodeURIComponent(H.page.url().split('#/jobs/')[1]);
  assert.equal((await waitForJob(H.api, jobId)).status, 'succeeded');
});

test('the job page compares joint and per-axis FBS and shows the cross-coupling terms', async () => {
  assert.ok(jobId, 'the first test submitted the job');
  const result = await H.api('GET', `/jobs/${jobId}/result`);
  assert.equal(result.coupled.length, 1);
  const group = result.coupled[0];
  assert.deepEqual(group.axes, ['x', 'y']);
  await H.page.goto(`${H.base}/#/jobs/${jobId}`);
  const panel = H.page.locator('#coupled-0');
  await panel.locator('[data-plot="coupled-0-coupling"] canvas').first().waitFor({ timeout: 30000 });
  await H.page.waitForTimeout(300);
  assert.equal(await panel.getAttribute('data-axes'), 'x,y');

  // (a) Joint (axes[].metrics) against per-axis FBS (coupled[].per_axis_fbs), per axis.
  for (const axis of ['x', 'y']) {
    const joint = result.axes.find((a) => a.name === axis).metrics;
    const separate = group.per_axis_fbs.find((m) => m.axis === axis);
    const cells = panel.locator(`#coupled-0-compare tr[data-axis="${axis}"] td`);
    const values = await cells.evaluateAll((tds) => tds.map((td) => td.dataset.value ?? null));
    const texts = await cells.allInnerTexts();
    // Columns: RMS per-axis, joint, reduction; max per-axis, joint, reduction.
    const expected = [separate.rms_error, joint.rms_error, null, separate.max_error, joint.max_error, null];
    expected.forEach((v, c) => {
      if (v === null) return;
      assert.equal(Number(values[c]), v, `${axis} column ${c}`);
      close(shownMicrons(texts[c]), v, `${axis} column ${c}`);
    });
    // The claim: the joint solve leaves less error than per-axis FBS on the coupled plant.
    assert.ok(joint.rms_error < separate.rms_error, `${axis}: joint ${joint.rms_error} < per-axis ${separate.rms_error}`);
  }

  // (b) The matrix: off-diagonal cells only, each the RMS / max of the C3 series G_ij N p_j.
  const matrix = panel.locator('#coupled-0-matrix');
  for (const [output, input] of [['x', 'y'], ['y', 'x']]) {
    const term = group.cross_coupling.find((t) => t.output === output && t.input === input);
    assert.equal(term.series.length, result.axes[0].command.length);
    const cellOf = matrix.locator(`tr[data-output="${output}"] td[data-input="${input}"]`);
    close(shownMicrons(await cellOf.locator('.rms').innerText()), rms(term.series), `${output} from ${input} RMS`);
    close(shownMicrons(await cellOf.locator('.peak').innerText()), maxAbs(term.series), `${output} from ${input} max`);
    assert.ok(Math.abs(Number(await cellOf.getAttribute('data-rms')) - rms(term.series)) <= 1e-12 * rms(term.series));
    const own = matrix.locator(`tr[data-output="${output}"] td[data-input="${output}"]`);
    assert.equal(await own.innerText(), 'own channel');
  }
  assert.equal(await matrix.locator('td[data-rms]').count(), 2);

  // The plots hold their series; the coupling plot's lines are the route's, one per term.
  const coupling = await H.api('GET', `/jobs/${jobId}/plot/coupling?max_points=2000`);
  assert.deepEqual(coupling.axes.map((a) => `${a.output}<-${a.input}`).sort(), ['x<-y', 'y<-x']);
  const yFromX = coupling.axes.find((a) => a.output === 'y');
  assert.equal(maxAbs(yFromX.values), maxAbs(group.cross_coupling.find((t) => t.output === 'y').series));
  const stats = await plotStats(H.page, '#coupled-0');
  assert.deepEqual(stats.map((s) => s.plot).sort(), ['coupled-0-coupling', 'coupled-0-error-x', 'coupled-0-error-y']);
  for (const s of stats) assert.ok(s.coloured > 200, `${s.plot} shows its series (${s.coloured} coloured pixels)`);
  assert.match(await panel.locator('[data-plot="coupled-0-coupling"] .u-legend').innerText(), /y from x/);
  // The plot is keyboard-reachable like every other plot.
  assert.equal(await panel.locator('[data-plot="coupled-0-coupling"] .uplot').getAttribute('tabindex'), '0');

  await panel.screenshot({ path: path.join(artifacts, 'coupled-job.png') });
});
