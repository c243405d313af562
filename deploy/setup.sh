#!/usr/bin/env bash
# Installs every Debian package dmu-agents needs to build, test and run (Debian 12).
# Idempotent, and quick when everything is there: apt is not touched then.
# Usage: deploy/setup.sh [--tests]   (--tests: also the browser the viewer's tests drive)
set -euo pipefail
tests=false
[[ ${1:-} == --tests ]] && tests=true

packages=(
  g++ cmake ninja-build pkg-config
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools   # eProsima Fast DDS 2.9 + code generator
  libyaml-cpp-dev                                           # scenario files
  libeigen3-dev libfcl-dev libccd-dev                       # geometry, bounding-volume hierarchies
  libassimp-dev                                             # mesh files
  liburdfdom-dev                                            # kinematic trees (URDF)
  libcli11-dev                                              # command lines
  libsqlite3-dev                                            # the session journal (SQLite, WAL)
  libspnav-dev                                              # SpaceMouse (spacenavd client)
  libboost-dev nlohmann-json3-dev                           # viewer: HTTP/WebSocket (Beast), JSON
  libgtest-dev                                              # tests
  libompl-dev                                               # tests: plans OMPL.app problems
  iproute2 nftables                                         # tests: hosts as network namespaces
)
# The viewer's page is bundled with npm (three.js, uPlot from the npm registry). A Node.js the
# machine already has (e.g. NodeSource's) is kept: Debian's nodejs package would conflict.
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  packages+=(nodejs npm)
fi
# The viewer's browser tests: Debian's chromium, driven headless by playwright-core.
$tests && packages+=(chromium)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} == 0)); then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

sudo=()
if [[ $(id -u) -ne 0 ]]; then
  command -v sudo >/dev/null || { echo "setup: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; }
  sudo=(sudo)
fi
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -q
"${sudo[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
