#!/usr/bin/env bash
# The README's REST example runs as printed (issue 22): the shell block after the marker
# `<!-- readme-example: rest` is extracted from README.md and run with bash -euo pipefail
# against a real `quell serve` on a loopback port (QUELL points it there). Then, from what it
# wrote: the job succeeded, compensation reduced the RMS error at least tenfold (a 10 mm
# quintic move in 0.2 s through a 20.5 Hz mode with 9 % damping: 109 um -> ~1 um when this
# was written), the command velocity stays under the job's limit of 150, and the CSV's header
# and row count match the job (t, x_desired, x_command, x_predicted; 301 samples).
#
#   readme_rest_example.sh QUELL REPO_ROOT NODE
set -euo pipefail
quell=$1 repo=$2 node=${3:-node}
dir=$(mktemp -d)
server=""
cleanup() {
  [[ -n "$server" ]] && kill -TERM "$server" 2>/dev/null && wait "$server" 2>/dev/null
  rm -rf "$dir"
}
trap cleanup EXIT
command -v curl >/dev/null || { echo "curl is missing (scripts/packages.txt lists it)"; exit 1; }

awk '/<!-- readme-example: rest/ { marked = 1; next }
     marked && /^```sh/ { inside = 1; next }
     inside && /^```/ { exit }
     inside' "$repo/README.md" >"$dir/example.sh"
[[ -s "$dir/example.sh" ]] || { echo "README.md has no REST example block"; exit 1; }

"$quell" serve --listen 127.0.0.1:0 --data "$dir/data" --workers 1 >"$dir/serve.log" 2>&1 &
server=$!
for _ in $(seq 200); do
  grep -q "listening on" "$dir/serve.log" && break
  sleep 0.05
done
url=$(sed -n 's/^quell: listening on //p' "$dir/serve.log")
[[ -n "$url" ]] || { cat "$dir/serve.log"; exit 1; }

(cd "$dir" && QUELL=$url timeout 60 bash -euo pipefail example.sh)

"$node" - "$dir/result.json" "$dir/result.csv" <<'JS'
const fs = require('fs');
const [resultPath, csvPath] = process.argv.slice(2);
const fail = (m) => { console.error('FAIL: ' + m); process.exit(1); };
const result = JSON.parse(fs.readFileSync(resultPath, 'utf8'));
if (result.status !== 'succeeded') fail(`status ${result.status}: ${JSON.stringify(result.solver)}`);
const m = result.axes[0].metrics;
if (!(m.rms_error * 10 <= m.uncompensated_rms_error))
  fail(`RMS ${m.uncompensated_rms_error} -> ${m.rms_error}: not reduced tenfold`);
if (!(m.command_peak.velocity <= 150 * (1 + 1e-9))) fail(`command velocity ${m.command_peak.velocity} > 150`);
const lines = fs.readFileSync(csvPath, 'utf8').trim().split(/\r?\n/);
if (lines[0] !== 't,x_desired,x_command,x_predicted') fail(`CSV header: ${lines[0]}`);
if (lines.length !== 302) fail(`CSV has ${lines.length - 1} rows, the job 301 samples`);
console.log(`readme REST example: RMS ${(m.uncompensated_rms_error * 1e3).toFixed(1)} um -> ` +
  `${(m.rms_error * 1e3).toFixed(2)} um, peak command velocity ${m.command_peak.velocity.toFixed(1)}`);
JS
