#!/usr/bin/env bash
# Set-up, build (warnings as errors) and the test suite with ctest.
#
#   scripts/test.sh                the whole suite: preset release (gcc, every test), then
#                                  preset debug-asan (clang, ASan + UBSan: the unit and
#                                  integration tests again, and the libFuzzer runs)
#   scripts/test.sh --preset NAME  one preset: release or debug-asan
#
# The output ends with ctest's summary, and the exit code is non-zero when any run failed.
set -euo pipefail

repo_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
presets=(release debug-asan)
case "${1:-}" in
  --preset) presets=("${2:?test.sh: --preset needs a name}") ;;
  --preset=*) presets=("${1#*=}") ;;
  --with-sanitizers | "") ;; # --with-sanitizers: the default since the sanitizer pass is in CI
  *)
    echo "test.sh: unknown argument '$1'" >&2
    exit 2
    ;;
esac

cd "$repo_root"
"$repo_root/scripts/setup.sh" --preset "${presets[0]}"
# Nice value 0 for a process and its descendants (ninja's compilers have process groups of
# their own).
renice_tree() {
  local child
  for child in $(ps -o pid= --ppid "$1" 2>/dev/null); do renice_tree "$child"; done
  renice -n 0 -p "$1" >/dev/null 2>&1 || true
}
failed=()
last_failed=0 # whether the output so far ends with a failure
build_pid=""
# An interrupted test.sh takes its background build with it (its own process group).
trap '[[ -n "$build_pid" ]] && kill -- "-$build_pid" 2>/dev/null' EXIT
for i in "${!presets[@]}"; do
  preset="${presets[i]}" next="${presets[i + 1]:-}"
  # The tests leave cores idle much of the time (servers starting, the browser, DDS
  # discovery): the next preset compiles meanwhile, niced so that the tests keep their speed.
  if [[ -n "$next" ]]; then
    build_log="build/$next.build.log"
    echo "== test.sh: building preset $next in the background (niced; $build_log)"
    setsid nice -n 19 "$repo_root/scripts/setup.sh" --preset "$next" --build-only \
      >"$build_log" 2>&1 &
    build_pid=$!
  fi
  echo "== test.sh: tests of preset $preset"
  if ctest --preset "$preset"; then last_failed=0; else
    failed+=("$preset") last_failed=1
  fi
  if [[ -n "$next" ]]; then
    # The tests are done: the build gets its full share again (only root may lower the nice
    # value; otherwise it stays niced, which costs nothing on an otherwise idle machine).
    renice_tree "$build_pid"
    build_ok=1
    wait "$build_pid" || build_ok=0
    build_pid=""
    if ((build_ok == 0)); then
      echo "== test.sh: the build of preset $next failed; the end of $build_log:"
      tail -n 60 "$build_log"
      failed+=("$next") last_failed=1
      break
    fi
    echo "== test.sh: preset $next built (log: $build_log)"
  fi
done
# A later run's passing summary must not be the last word on an earlier failure: run the
# failed tests of the first failed preset again, so that the output ends with that summary.
if ((${#failed[@]} > 0)); then
  if ((last_failed == 0)); then
    echo "== test.sh: preset ${failed[0]} failed; its failed tests again:"
    ctest --preset "${failed[0]}" --rerun-failed || true
  fi
  exit 1
fi
