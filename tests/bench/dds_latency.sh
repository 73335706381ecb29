#!/usr/bin/env bash
# DDS latency on loopback (issue 5): per-segment latency of a real-time 10 kHz stream of the
# seed butterfly in 100-sample segments (2 axes), and the round trip of a seed-sized request.
#
#   tests/bench/dds_latency.sh BUILD_DIR [DOMAIN] [STREAMS] [REQUESTS] [RUNS]
#
# Starts its own `quell serve --dds-domain DOMAIN` (loopback-only profile, temp data dir,
# ephemeral HTTP port) and stops it with SIGTERM at the end. The stream runs RUNS times
# (default 1) against the same server; each run prints the load average before it, since
# on a loaded machine the latency measures the scheduler more than the service (the core's
# own cost per segment, in CPU time: quell_bench_stream_segments).
# DDS_QOS=FILE runs both sides with that QoS file instead of the build's proto/quell_qos.xml
# (to compare builds of different QoS files in the same minutes).
# Before each run it also measures for 2 s how often the machine stalls a running thread
# (quell_bench_machine_stalls): on a virtual machine those stalls, not the service, set the
# p99 (README, "DDS latency").
set -euo pipefail
build="${1:?usage: dds_latency.sh BUILD_DIR [DOMAIN] [STREAMS] [REQUESTS] [RUNS]}"
domain="${2:-90}"
streams="${3:-1}"
requests="${4:-5}"
runs="${5:-1}"
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
work="$(mktemp -d)"
qos=()
if [[ -n ${DDS_QOS:-} ]]; then qos=(--dds-qos "$DDS_QOS"); fi
trap 'kill -TERM "$server" 2>/dev/null; wait "$server" 2>/dev/null; rm -rf "$work"' EXIT

"$build/bin/quell" serve --listen 127.0.0.1:0 --data "$work/data" --no-fsync \
  --dds-domain "$domain" "${qos[@]}" >"$work/serve.out" 2>"$work/serve.err" &
server=$!
for _ in $(seq 100); do grep -q "listening on" "$work/serve.out" 2>/dev/null && break; sleep 0.1; done
url="$(sed -n 's/.*listening on \(http[^ ]*\).*/\1/p' "$work/serve.out" | head -1)"
# The service's own part of each segment's latency (arrival to reply sent), from its /metrics
# histogram: the count at or below each bound since the previous call.
declare -A before=()
service_part() {
  local line bound count total=0 out=""
  while read -r line; do
    bound="$(sed -n 's/.*le="\([^"]*\)".*/\1/p' <<<"$line")"
    count="${line##* }"
    local new=$((count - ${before[$bound]:-0}))
    before[$bound]=$count
    if [[ $bound == "+Inf" ]]; then total=$new; else out+=" <=${bound}s: $new,"; fi
  done < <(curl -fsS "$url/metrics" | grep '^quell_dds_segment_service_seconds_bucket')
  echo "  service part (arrival to reply sent) of $total segments:${out%,}"
}
service_part >/dev/null

echo "## stream: seed butterfly, 10 kHz real time, 100-sample segments, $streams stream(s)"
for run in $(seq "$runs"); do
  echo "run $run, $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
  if [[ -x "$build/tests/bench/quell_bench_machine_stalls" ]]; then
    echo "  machine stalls just before:"
    "$build/tests/bench/quell_bench_machine_stalls" 2
  fi
  "$build/bin/quell-controller" --dds-domain "$domain" "${qos[@]}" --streams "$streams" \
    --stream-id "bench-$run" --stats-json "$work/stats.json" | grep -v "^stream "
  service_part
done
echo "## request/reply: seed butterfly job (2 axes x 10001 samples, 51 control points)"
for i in $(seq "$requests"); do
  "$build/bin/quell-controller" --dds-domain "$domain" "${qos[@]}" --request "$work/result.json" \
    --job "$repo/tests/data/seed_butterfly_job.json" --stream-id "rtt-$i"
done
