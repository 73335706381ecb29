#!/usr/bin/env bash
# Set-up and build, then run the service in the foreground with the seed's two Table 1 plants
# stored and the seed's butterfly job (two axes, 10001 samples) queued, and print the
# dashboard's URL. Then one learning series runs beside it: quell-controller executes each
# returned command on a simulated machine whose plants are 5 % / 30 % off Table 1
# (tests/data/seed_true_plants.json, 1 um measurement noise), posts the measured output, and
# learns from it four times (dashboard: Learning). Ctrl-C stops it (running jobs finish first).
#
#   scripts/demo.sh [--listen HOST:PORT] [--data DIR] [--no-learn] [other quell serve options]
#
# Defaults: 127.0.0.1:8080, build/release/demo-data (kept between runs; the demo job is
# queued only while the service has no job yet) and DDS on domain 0 with the loopback-only
# profile (--dds-domain N to change it), for build/release/bin/quell-controller.
set -euo pipefail

repo_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
preset="release"
"$repo_root/scripts/setup.sh" --preset "$preset"

quell="$repo_root/build/$preset/bin/quell"
listen="127.0.0.1:8080"
data="$repo_root/build/$preset/demo-data"
dds_domain=0
learn=1
extra=()
while (($# > 0)); do
  case "$1" in
    --listen) listen="${2:?demo.sh: --listen needs HOST:PORT}"; shift 2 ;;
    --data) data="${2:?demo.sh: --data needs a directory}"; shift 2 ;;
    --dds-domain) dds_domain="${2:?demo.sh: --dds-domain needs a number}"; shift 2 ;;
    --no-learn) learn=0; shift ;;
    *) extra+=("$1"); shift ;;
  esac
done

seed_plants="$repo_root/../shared/data/seed_table1_plants.json"
[[ -f "$seed_plants" ]] || seed_plants="$repo_root/tests/integration/data/seed_table1_plants.json"

banner="$(mktemp)"
trap 'rm -f "$banner"' EXIT
"$quell" serve --listen "$listen" --data "$data" --web-root "$repo_root/web" \
  --preload-seed --seed-plants "$seed_plants" \
  --seed-job "$repo_root/tests/data/seed_butterfly_job.json" --dds-domain "$dds_domain" \
  ${extra[@]+"${extra[@]}"} \
  > >(tee "$banner") &
server=$!
# Ctrl-C / TERM go to the service, which drains and exits 0.
trap 'kill -TERM "$server" 2>/dev/null || true' INT TERM
for _ in $(seq 100); do
  grep -q "listening on" "$banner" 2>/dev/null && break
  kill -0 "$server" 2>/dev/null || break
  sleep 0.1
done
if url="$(sed -n 's/^quell: listening on //p' "$banner")" && [[ -n "$url" ]]; then
  echo
  echo "== Quell dashboard: $url/"
  echo "== API:             $url/api/v1/jobs   (seed plants: $url/api/v1/plants)"
  echo "== DDS:             domain $dds_domain (loopback only); try build/$preset/bin/quell-controller --dds-domain $dds_domain"
  echo "== Ctrl-C stops the service."
  echo
  if ((learn == 1)); then
    echo "== Learning series on a simulated machine (5 % / 30 % off the model): $url/#/series"
    "$repo_root/build/$preset/bin/quell-controller" --rest "${url#http://}" \
      --job "$repo_root/tests/data/seed_butterfly_job.json" --plant-ids seed-stage-x,seed-stage-y \
      --simulate-plant "$repo_root/tests/data/seed_true_plants.json" --noise 0.001 --runs 4 \
      --series-json "$data/learning-series.json" 2>&1 | sed 's/^/== learning: /' &
  fi
fi
# wait returns early when a trapped signal arrives: keep waiting until the service has exited.
status=0
while kill -0 "$server" 2>/dev/null; do
  wait "$server" || status=$?
done
exit "$status"
