#!/usr/bin/env bash
# quell-controller --rest: a learning series over REST on a simulated machine, end to end.
# The real `quell serve` on a loopback port with the seed plants stored; the seed job (1 s at
# 10 kHz) run 0 with the stored Table 1 plants, then 2 learning runs on a machine whose plants
# are 5 % / 30 % off (tests/data/seed_true_plants.json), 1 um noise, a 3-sample measurement
# delay that the measurements state. Checks, from the controller's own simulation of the truth:
# run 0 is worse than 30 um on both axes (the model is off: 124 / 65 um in
# tests/reference/learning_reference.json), run 2 is within 1.5x of FBS on the true plant there
# (0.380 / 0.936 um), no run is worse than the one before, and the series lists the 3 jobs.
# With a token (--token-file, issue 18): the controller sends $QUELL_TOKEN on every request.
#
#   rest_series_test.sh QUELL QUELL_CONTROLLER REPO_ROOT NODE
set -euo pipefail
quell=$1 controller=$2 repo=$3 node=${4:-node}
dir=$(mktemp -d)
# shellcheck source=../support/serve.sh
source "$repo/tests/support/serve.sh"
cleanup() {
  stop_quell
  rm -rf "$dir"
}
trap cleanup EXIT
printf 'series-test-token-0123456789\n' >"$dir/token"
export QUELL_TOKEN=series-test-token-0123456789
start_quell "$quell" "$dir" --workers 1 --token-file "$dir/token" --preload-seed \
  --seed-plants "$repo/tests/integration/data/seed_table1_plants.json" \
  --seed-job "$repo/tests/data/seed_butterfly_job.json"
"$controller" --rest "${url#http://}" --job "$repo/tests/data/seed_butterfly_job.json" \
  --plant-ids seed-stage-x,seed-stage-y --simulate-plant "$repo/tests/data/seed_true_plants.json" \
  --noise 0.001 --delay-samples 3 --report-delay --runs 2 --series-json "$dir/series.json"
"$node" - "$dir/series.json" "$repo/tests/reference/learning_reference.json" "$url" <<'JS'
const fs = require('fs');
const [series, reference, url] = process.argv.slice(2);
const runs = JSON.parse(fs.readFileSync(series, 'utf8'));
const corner = JSON.parse(fs.readFileSync(reference, 'utf8')).corners
  .find((c) => c.frequency_scale === 1.05 && c.damping_scale === 0.7);
const fail = (m) => { console.error('FAIL: ' + m); process.exit(1); };
if (runs.length !== 3) fail(`expected 3 runs, got ${runs.length}`);
runs[0].axes.forEach((a) => { if (!(a.true_rms_error > 0.03)) fail(`run 0 ${a.name}: ${a.true_rms_error}`); });
for (let k = 1; k < runs.length; ++k)
  runs[k].axes.forEach((a, i) => {
    if (!(a.true_rms_error <= runs[k - 1].axes[i].true_rms_error * 1.002))
      fail(`run ${k} ${a.name} worse than run ${k - 1}`);
  });
runs[2].axes.forEach((a, i) => {
  const bound = 1.5 * corner.axes[i].true_fbs_rms;
  if (!(a.true_rms_error <= bound)) fail(`run 2 ${a.name}: ${a.true_rms_error} > ${bound}`);
});
runs.forEach((r) => { if (r.delay.samples !== 3) fail(`run ${r.run}: delay ${JSON.stringify(r.delay)}`); });
const http = require('http');
http.get(`${url}/api/v1/series/${runs[0].job_id}`, { headers: { Authorization: `Bearer ${process.env.QUELL_TOKEN}` } }, (res) => {
  let body = '';
  res.on('data', (c) => { body += c; });
  res.on('end', () => {
    const jobs = JSON.parse(body).jobs;
    if (!jobs || jobs.length !== 3) fail(`series lists ${jobs && jobs.length} jobs: ${body.slice(0, 300)}`);
    console.log('rest series: ' + runs.map((r) => r.axes.map((a) => (a.true_rms_error * 1e3).toFixed(3)).join('/')).join(' -> ') + ' um');
  });
}).on('error', (e) => fail(e.message));
JS
