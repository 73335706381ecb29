#!/usr/bin/env bash
# Prints, one a line, the Debian packages that own the shared libraries the given programs
# load (ldd), so that the runtime image installs only those. Fails when a library belongs to
# no package (it would be missing at run time).
#
#   docker/runtime-packages.sh PROGRAM...
set -euo pipefail

(($# > 0)) || { echo "runtime-packages.sh: usage: runtime-packages.sh PROGRAM..." >&2; exit 2; }

owner() {
  # With merged /usr a library may be registered under /lib or /usr/lib: try both spellings.
  local path="$1" candidate
  for candidate in "$path" "/usr${path}" "${path#/usr}" "$(readlink -f "$path")"; do
    if dpkg-query -S "$candidate" 2>/dev/null | head -n 1 | cut -d: -f1; then
      return 0
    fi
  done
  return 1
}

declare -A packages=()
status=0
for program in "$@"; do
  [[ -f "$program" && -x "$program" ]] || continue
  while read -r library; do
    if package="$(owner "$library")" && [[ -n "$package" ]]; then
      packages["$package"]=1
    else
      echo "runtime-packages.sh: error: $library (needed by $program) belongs to no package" >&2
      status=1
    fi
  done < <(ldd "$program" | awk '$2 == "=>" && $3 ~ /^\// {print $3}')
done
((${#packages[@]} > 0)) && printf '%s\n' "${!packages[@]}" | sort
exit "$status"
