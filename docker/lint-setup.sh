#!/usr/bin/env bash
# Installs dockerfilelint, pinned by docker/package-lock.json, into docker/node_modules
# (ctest's docker.lint_setup runs it before docker.lint). Idempotent: npm ci runs only when
# node_modules is missing or older than the lockfile.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
if ! command -v npm >/dev/null 2>&1; then
  echo "lint-setup.sh: error: npm is not installed (scripts/packages.txt lists nodejs)" >&2
  exit 1
fi
stamp="$here/node_modules/.package-lock.json"
if [[ ! -f "$stamp" || "$here/package-lock.json" -nt "$stamp" ]]; then
  echo "lint-setup.sh: npm ci in docker/"
  (cd "$here" && npm ci --no-audit --no-fund --loglevel=error)
fi
echo "lint-setup.sh: dockerfilelint $("$here/node_modules/.bin/dockerfilelint" --version)"
