#!/usr/bin/env bash
# Fuzzes one target for a bounded time, starting from the committed seed corpus and the kept
# regression inputs. New interesting inputs go to WORK_DIR/corpus (not into the source tree);
# a crashing input is written to WORK_DIR/crash-* and the run fails: fix the codec, then copy
# the input into tests/fuzz/regressions/NAME/ so that it is replayed from then on.
#
#   tests/fuzz/run.sh FUZZER NAME SECONDS WORK_DIR
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
fuzzer="$1" name="$2" seconds="$3" work="$4"
mkdir -p "$work/corpus"
inputs=("$here/corpus/$name")
[[ -d "$here/regressions/$name" ]] && inputs+=("$here/regressions/$name")
# One job, bounded memory and time per input; leak detection on (ASan's default on Linux).
exec "$fuzzer" -max_total_time="$seconds" -max_len=8192 -timeout=10 -rss_limit_mb=2048 \
  -print_final_stats=1 -artifact_prefix="$work/" "$work/corpus" "${inputs[@]}"
