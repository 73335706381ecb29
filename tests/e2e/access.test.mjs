// The dashboard when reads need a token (issue 18, `quell serve --tokens`), in headless
// Chromium against the real server on loopback. Run by ctest as e2e.access, or:
//
//   QUELL_BIN=build/release/bin/quell node --test tests/e2e/access.test.mjs
//
// The page asks for a token on the first 401, keeps it for the tab's session only
// (sessionStorage: a new tab asks again, localStorage holds nothing), shows the tenant in the
// header, lists only that tenant's jobs, and downloads a result link with the token.

import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { repo, startHarness, useHarness, waitForJob } from './harness.mjs';

const CAM = 'cam-token-0123456789';
const OPS = 'ops-token-0123456789';
let H = null;
let tokensDir = null;
let camJob = null;
let opsJob = null;

// The browser logs each refused request as a console error; those 401s are the point here.
const refused = (text) => /status of 401/.test(text);

// The harness with two tenants, each with a job of its own.
async function start() {
  tokensDir = fs.mkdtempSync(path.join(os.tmpdir(), 'quell-e2e-tokens-'));
  const tokens = path.join(tokensDir, 'tokens.json');
  fs.writeFileSync(tokens, JSON.stringify({
    tenants: [
      { name: 'cam', token: CAM, scopes: ['read', 'submit'] },
      { name: 'ops', token: OPS, scopes: ['admin'] },
    ],
  }));
  H = await startHarness({ serveArgs: ['--tokens', tokens], token: OPS });
  try {
    const job = fs.readFileSync(path.join(repo, 'tests/data/seed_butterfly_job.json'), 'utf8');
    const post = async (token) => {
      const response = await fetch(`${H.base}/api/v1/jobs`, {
        method: 'POST', body: job, headers: { 'Content-Type': 'application/json', Authorization: `Bearer ${token}` },
      });
      const text = await response.text();
      assert.equal(response.status, 202, text);
      return JSON.parse(text).id;
    };
    camJob = await post(CAM);
    opsJob = await post(OPS);
    await waitForJob(H.api, camJob);
  } catch (error) {
    await H.stop();  // useHarness stops only what start returned
    throw error;
  }
  return H;
}

useHarness(start, () => {
  if (tokensDir) fs.rmSync(tokensDir, { recursive: true, force: true });
});

test('the page asks for a token, refuses a wrong one and shows the tenant', async () => {
  H.allowed.push(refused);
  await H.page.goto(`${H.base}/#/jobs`);
  const dialog = H.page.locator('#token-dialog');
  await dialog.waitFor();
  assert.match(await dialog.innerText(), /needs an access token/);
  await H.shot('access-sign-in.png');
  await H.page.fill('#token-input', 'not-a-token-0123456789');
  await H.page.click('#token-submit');
  await H.page.locator('#token-dialog', { hasText: 'not accepted' }).waitFor();
  await H.page.fill('#token-input', CAM);
  await H.page.click('#token-submit');
  await H.page.locator(`tr[data-job-id="${camJob}"]`).waitFor();
  assert.equal(await H.page.locator(`tr[data-job-id="${opsJob}"]`).count(), 0, "another tenant's job is not listed");
  await H.page.locator('#tenant-name', { hasText: 'cam' }).waitFor();
  assert.equal(await H.page.locator('#token-dialog').count(), 0);
  await H.shot('access-tenant.png');
  assert.equal(await H.page.evaluate(() => sessionStorage.getItem('quell.token')), CAM);
  assert.equal(await H.page.evaluate(() => localStorage.length), 0, 'nothing kept beyond the tab');
});

test('a reload keeps the session; a new tab asks again', async () => {
  H.allowed.push(refused);
  await H.page.reload();
  await H.page.locator(`tr[data-job-id="${camJob}"]`).waitFor();
  assert.equal(await H.page.locator('#token-dialog').count(), 0);
  const other = await H.page.context().newPage();
  try {
    await other.goto(`${H.base}/#/jobs`);
    await other.locator('#token-dialog').waitFor();
  } finally {
    await other.close();
  }
});

test('a result link downloads with the token', async () => {
  await H.page.goto(`${H.base}/#/jobs/${camJob}`);
  const link = H.page.locator('#download-json');
  await link.waitFor();
  const [download] = await Promise.all([H.page.waitForEvent('download'), link.click()]);
  const file = await download.path();
  const result = JSON.parse(fs.readFileSync(file, 'utf8'));
  assert.equal(result.axes[0].name, 'x', 'the C3 result, not a 401 page');
});

test('signing out forgets the token', async () => {
  H.allowed.push(refused);
  await H.page.goto(`${H.base}/#/jobs`);
  await H.page.click('#sign-out');
  await H.page.locator('#token-dialog').waitFor();
  assert.equal(await H.page.evaluate(() => sessionStorage.getItem('quell.token')), null);
});
