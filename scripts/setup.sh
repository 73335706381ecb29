#!/usr/bin/env bash
# Installs the Debian packages Quell needs (scripts/packages.txt) and builds it with a preset.
#
#   scripts/setup.sh [--preset NAME] [--no-build | --build-only]
#
# Idempotent: only missing packages are installed, and apt-get update runs only then. Works as
# root, or through sudo otherwise. The build goes to build/NAME (default preset: release).
# --build-only: configure and build, without checking packages or the dashboard's npm packages.
set -euo pipefail

repo_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
package_list="$repo_root/scripts/packages.txt"
preset="release"
build=1
install=1

usage() {
  sed -n '2,9s/^# \{0,1\}//p' "${BASH_SOURCE[0]}"
}

while (($# > 0)); do
  case "$1" in
    --preset)
      preset="${2:?setup.sh: --preset needs a name}"
      shift 2
      ;;
    --preset=*)
      preset="${1#*=}"
      shift
      ;;
    --no-build)
      build=0
      shift
      ;;
    --build-only)
      install=0
      shift
      ;;
    -h | --help)
      usage
      exit 0
      ;;
    *)
      echo "setup.sh: unknown argument '$1' (see --help)" >&2
      exit 2
      ;;
  esac
done

# Runs a command as root: directly when we are root, through sudo otherwise.
as_root() {
  if [[ "$(id -u)" -eq 0 ]]; then
    "$@"
  elif command -v sudo >/dev/null 2>&1; then
    sudo "$@"
  else
    echo "setup.sh: error: installing packages needs root, and sudo is not installed" >&2
    return 1
  fi
}

is_installed() {
  [[ "$(dpkg-query -W -f='${db:Status-Status}' "$1" 2>/dev/null)" == "installed" ]]
}

apt_install() {
  as_root env DEBIAN_FRONTEND=noninteractive \
    apt-get install -y -q --no-install-recommends -o DPkg::Lock::Timeout=300 "$@"
}

install_missing_packages() {
  local -a wanted=() missing=()
  local package
  # One package per line; blank lines and '#' comments are allowed.
  while read -r package; do
    package="${package%%#*}"
    package="${package//[[:space:]]/}"
    [[ -n "$package" ]] && wanted+=("$package")
  done <"$package_list"

  for package in "${wanted[@]}"; do
    is_installed "$package" || missing+=("$package")
  done
  if ((${#missing[@]} == 0)); then
    echo "setup.sh: all ${#wanted[@]} packages of scripts/packages.txt are installed"
    return 0
  fi

  echo "setup.sh: installing ${missing[*]}"
  if ! as_root env DEBIAN_FRONTEND=noninteractive apt-get update -q -o DPkg::Lock::Timeout=300; then
    echo "setup.sh: error: apt-get update failed (see its message above); cannot install ${missing[*]}" >&2
    return 1
  fi
  if apt_install "${missing[@]}"; then
    return 0
  fi
  # The batch failed: install one by one to name the package that cannot be installed.
  local -a failed=()
  for package in "${missing[@]}"; do
    is_installed "$package" || apt_install "$package" || failed+=("$package")
  done
  if ((${#failed[@]} > 0)); then
    for package in "${failed[@]}"; do
      echo "setup.sh: error: cannot install Debian package '$package' (see apt-get's message above)" >&2
    done
    return 1
  fi
}

# Debian's nodejs comes without npm (NodeSource's includes it): add Debian's npm only then, so
# that it always matches the nodejs that is installed.
install_npm_if_missing() {
  command -v npm >/dev/null 2>&1 && return 0
  echo "setup.sh: nodejs has no npm; installing Debian's npm package"
  as_root env DEBIAN_FRONTEND=noninteractive apt-get update -q -o DPkg::Lock::Timeout=300
  if ! apt_install npm; then
    echo "setup.sh: error: cannot install Debian package 'npm' (see apt-get's message above)" >&2
    return 1
  fi
}

if ((install == 1)); then
  install_missing_packages
  install_npm_if_missing
  # The dashboard's npm packages (uPlot, playwright-core for its browser tests), pinned by
  # web/package-lock.json.
  "$repo_root/scripts/web-setup.sh"
fi

if ((build == 1)); then
  cd "$repo_root"
  # ccache makes warm rebuilds fast; CMakePresets.json reads the launcher from this variable.
  if command -v ccache >/dev/null 2>&1; then
    export QUELL_COMPILER_LAUNCHER=ccache
    # Paths relative to the clone, so that a fresh clone elsewhere (CI) hits the same cache.
    export CCACHE_BASEDIR="$repo_root" CCACHE_NOHASHDIR=1
  fi
  cmake --preset "$preset"
  cmake --build --preset "$preset"
fi
