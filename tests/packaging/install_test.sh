#!/usr/bin/env bash
# `cmake --install` of a build tree into a temp prefix, then what a user does with it: build a
# program against find_package(quell) and run it, and run the installed `quell serve`, which
# must find its dashboard (with uPlot from web/vendor) and health endpoint in that prefix.
#
#   install_test.sh BUILD_DIR WORK_DIR CONSUMER_SOURCE [cmake -D options for the consumer...]
set -euo pipefail
build_dir="$1" work="$2" consumer="$3"
shift 3
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
prefix="$work/prefix"
rm -rf "$work"
mkdir -p "$work"

cmake --install "$build_dir" --prefix "$prefix" > "$work/install.log"
for file in bin/quell include/quell/plant.hpp lib/cmake/quell/quellConfig.cmake \
            lib/cmake/quell/quellConfigVersion.cmake lib/cmake/quell/quellTargets.cmake \
            share/quell/web/index.html share/quell/web/vendor/uPlot.esm.js \
            share/quell/seed_table1_plants.json share/quell/seed_butterfly_job.json; do
  [[ -e "$prefix/$file" ]] || { echo "install_test: $file is not installed" >&2; exit 1; }
done
echo "install_test: installed into $prefix"

cmake -S "$consumer" -B "$work/consumer" -G Ninja -DCMAKE_PREFIX_PATH="$prefix" "$@" \
  > "$work/consumer-configure.log" || { cat "$work/consumer-configure.log"; exit 1; }
cmake --build "$work/consumer" > "$work/consumer-build.log" || { cat "$work/consumer-build.log"; exit 1; }
"$work/consumer/quell_consumer"

# The installed program, run from its prefix with no --web-root: the files must be its own.
log="$work/serve.log"
"$prefix/bin/quell" serve --listen 127.0.0.1:0 --data "$work/data" --workers 1 >"$log" 2>&1 &
server=$!
trap 'kill -TERM "$server" 2>/dev/null || true' EXIT
url=""
for _ in $(seq 100); do
  url="$(sed -n 's|^quell: listening on http://||p' "$log")"
  [[ -n "$url" ]] && break
  kill -0 "$server" 2>/dev/null || { cat "$log"; exit 1; }
  sleep 0.1
done
[[ -n "$url" ]] || { echo "install_test: quell serve did not start" >&2; cat "$log"; exit 1; }
host="${url%:*}" port="${url##*:}"
grep -q "\"web_root\":\"$prefix/share/quell/web\"" "$log" ||
  { echo "install_test: quell serve did not pick the installed web root" >&2; cat "$log"; exit 1; }

status_of() {  # GET PATH -> the HTTP status code, over bash's /dev/tcp
  exec 3<>"/dev/tcp/$host/$port"
  printf 'GET %s HTTP/1.1\r\nHost: %s\r\nConnection: close\r\n\r\n' "$1" "$host" >&3
  local line
  IFS= read -r line <&3
  exec 3<&-
  echo "$line" | cut -d' ' -f2
}
for path in / /vendor/uPlot.esm.js /api/v1/health; do
  code="$(status_of "$path")"
  echo "install_test: GET $path -> $code"
  [[ "$code" == 200 ]] || { cat "$log"; exit 1; }
done
"$here/../../docker/healthcheck.sh" "$host" "$port" || { echo "install_test: docker/healthcheck.sh failed" >&2; exit 1; }
echo "install_test: docker/healthcheck.sh -> healthy"
kill -TERM "$server"
wait "$server"
trap - EXIT
