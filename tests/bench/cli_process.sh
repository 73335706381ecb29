#!/usr/bin/env bash
# Wall time of whole `quell compensate` processes (start, parse, solve, metrics, write, exit):
# the issue-2 goal is <= 20 ms for the seed job. Prints min, median and mean over RUNS runs
# after 5 warm-up runs, and the machine's load average (figures on a loaded machine say so).
#   tests/bench/cli_process.sh [BUILD_DIR] [JOB] [RUNS]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
build="${1:-$here/../../build/release}"
job="${2:-$here/../data/seed_butterfly_job.json}"
runs="${3:-30}"
quell="$build/bin/quell"
[[ -x "$quell" ]] || { echo "cli_process.sh: no $quell (build first)" >&2; exit 2; }
out="$(mktemp)"
trap 'rm -f "$out"' EXIT
for _ in 1 2 3 4 5; do "$quell" compensate "$job" -o "$out"; done
times=()  # microseconds; $EPOCHREALTIME (bash 5) needs no process of its own
for ((i = 0; i < runs; ++i)); do
  start=${EPOCHREALTIME/./}
  "$quell" compensate "$job" -o "$out"
  times+=($((${EPOCHREALTIME/./} - start)))
done
printf '%s\n' "${times[@]}" | sort -n | awk -v job="$(basename "$job")" \
  -v load="$(cut -d' ' -f1-3 /proc/loadavg)" '
  { t[NR] = $1; sum += $1 }
  END { printf "quell compensate %s: %d runs, min %.1f ms, median %.1f ms, mean %.1f ms (load average %s)\n",
               job, NR, t[1] / 1000, t[int((NR + 1) / 2)] / 1000, sum / NR / 1000, load }'
