#!/usr/bin/env bash
# Set-up, build (warnings as errors) and the test suite with ctest.
#
#   scripts/test.sh                   the whole suite (preset release)
#   scripts/test.sh --preset NAME     one preset: release or debug-asan
#   scripts/test.sh --with-sanitizers the whole suite, then the unit and integration tests
#                                     again under ASan + UBSan (preset debug-asan, leak
#                                     detection on)
#
# The output ends with ctest's summary, and the exit code is non-zero when any run failed.
set -euo pipefail

repo_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
presets=(release)
case "${1:-}" in
  --preset) presets=("${2:?test.sh: --preset needs a name}") ;;
  --preset=*) presets=("${1#*=}") ;;
  --with-sanitizers) presets=(release debug-asan) ;;
  "") ;;
  *)
    echo "test.sh: unknown argument '$1'" >&2
    exit 2
    ;;
esac

cd "$repo_root"
failed=()
for preset in "${presets[@]}"; do
  echo "== test.sh: preset $preset"
  "$repo_root/scripts/setup.sh" --preset "$preset"
  ctest --preset "$preset" || failed+=("$preset")
done
# A later run's passing summary must not be the last word on an earlier failure: run the
# failed tests of the first failed preset again, so that the output ends with that summary.
if ((${#failed[@]} > 0)); then
  if [[ "${failed[-1]}" != "${presets[-1]}" ]]; then
    echo "== test.sh: preset ${failed[0]} failed; its failed tests again:"
    ctest --preset "${failed[0]}" --rerun-failed || true
  fi
  exit 1
fi
