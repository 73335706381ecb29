#!/usr/bin/env bash
# Prints, one a line, the Debian packages that own the shared libraries the given programs
# load (ldd), so that the runtime image installs only those. Fails when a library belongs to
# no package (it would be missing at run time).
#
#   docker/runtime-packages.sh PROGRAM...
set -euo pipefail

(($# > 0)) || { echo "runtime-packages.sh: usage: runtime-packages.sh PROGRAM..." >&2; exit 2; }

declare -A needed_by=()
for program in "$@"; do
  [[ -f "$program" && -x "$program" ]] || continue
  while read -r library; do
    needed_by["$library"]="$program"
  done < <(ldd "$program" | awk '$2 == "=>" && $3 ~ /^\// {print $3}')
done
((${#needed_by[@]} > 0)) || { echo "runtime-packages.sh: no shared libraries found" >&2; exit 1; }

# With merged /usr a library may be registered under /lib or /usr/lib: ask for every spelling
# in one dpkg-query call (one call per path is slow), then map each spelling to its library.
declare -A library_of=()
for library in "${!needed_by[@]}"; do
  for spelling in "$library" "/usr${library}" "${library#/usr}" "$(readlink -f "$library")"; do
    library_of["$spelling"]="$library"
  done
done
declare -A packages=() owned=()
while IFS= read -r line; do
  package="${line%%:*}"  # "libstdc++6:amd64: /usr/lib/..." -> libstdc++6
  path="${line##*: }"
  [[ -n "${library_of[$path]:-}" ]] || continue
  packages["$package"]=1
  owned["${library_of[$path]}"]=1
done < <(dpkg-query -S "${!library_of[@]}" 2>/dev/null || true)

status=0
for library in "${!needed_by[@]}"; do
  if [[ -z "${owned[$library]:-}" ]]; then
    echo "runtime-packages.sh: error: $library (needed by ${needed_by[$library]}) belongs to no package" >&2
    status=1
  fi
done
printf '%s\n' "${!packages[@]}" | sort
exit "$status"
