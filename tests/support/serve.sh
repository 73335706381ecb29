# Shell tests' shared start-up of a real `quell serve` on a free loopback port (sourced).
#
#   source tests/support/serve.sh
#   start_quell QUELL DIR [serve options...]   # sets $server (pid) and $url; DIR/serve.log
#
# The caller's EXIT trap should call stop_quell (SIGTERM, then wait) and remove DIR.
server=""
url=""

start_quell() {
  local quell=$1 dir=$2
  shift 2
  "$quell" serve --listen 127.0.0.1:0 --data "$dir/data" "$@" >"$dir/serve.log" 2>&1 &
  server=$!
  for _ in $(seq 200); do
    grep -q "listening on" "$dir/serve.log" && break
    sleep 0.05
  done
  url=$(sed -n 's/^quell: listening on //p' "$dir/serve.log")
  [[ -n "$url" ]] || { cat "$dir/serve.log"; return 1; }
}

stop_quell() {
  [[ -n "$server" ]] && kill -TERM "$server" 2>/dev/null && wait "$server" 2>/dev/null
  server=""
}
