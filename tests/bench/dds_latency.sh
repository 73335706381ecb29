#!/usr/bin/env bash
# DDS latency on loopback (issue 5): per-segment latency of a real-time 10 kHz stream of the
# seed butterfly in 100-sample segments (2 axes), and the round trip of a seed-sized request.
#
#   tests/bench/dds_latency.sh BUILD_DIR [DOMAIN] [STREAMS] [REQUESTS]
#
# Starts its own `quell serve --dds-domain DOMAIN` (loopback-only profile, temp data dir,
# ephemeral HTTP port) and stops it with SIGTERM at the end.
set -euo pipefail
build="${1:?usage: dds_latency.sh BUILD_DIR [DOMAIN] [STREAMS] [REQUESTS]}"
domain="${2:-90}"
streams="${3:-1}"
requests="${4:-5}"
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
work="$(mktemp -d)"
trap 'kill -TERM "$server" 2>/dev/null; wait "$server" 2>/dev/null; rm -rf "$work"' EXIT

"$build/bin/quell" serve --listen 127.0.0.1:0 --data "$work/data" --no-fsync \
  --dds-domain "$domain" >"$work/serve.out" 2>"$work/serve.err" &
server=$!
for _ in $(seq 100); do grep -q "listening on" "$work/serve.out" 2>/dev/null && break; sleep 0.1; done

echo "## stream: seed butterfly, 10 kHz real time, 100-sample segments, $streams stream(s)"
"$build/bin/quell-controller" --dds-domain "$domain" --streams "$streams" \
  --stream-id bench --stats-json "$work/stats.json" | grep -v "^stream "
echo "## request/reply: seed butterfly job (2 axes x 10001 samples, 51 control points)"
for i in $(seq "$requests"); do
  "$build/bin/quell-controller" --dds-domain "$domain" --request "$work/result.json" \
    --job "$repo/tests/data/seed_butterfly_job.json" --stream-id "rtt-$i"
done
