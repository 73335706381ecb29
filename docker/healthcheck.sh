#!/usr/bin/env bash
# Exit 0 when GET /api/v1/health on HOST:PORT answers 200 (the image's HEALTHCHECK). Uses bash's
# /dev/tcp, so the runtime image needs no HTTP client package.
#
#   healthcheck.sh [HOST] [PORT]      (default 127.0.0.1 8080)
set -euo pipefail
host="${1:-127.0.0.1}"
port="${2:-8080}"
exec 3<>"/dev/tcp/$host/$port"
printf 'GET /api/v1/health HTTP/1.1\r\nHost: %s\r\nConnection: close\r\n\r\n' "$host" >&3
IFS= read -r -t 3 status_line <&3
[[ "$status_line" =~ ^HTTP/1\.[01]\ 200 ]]
