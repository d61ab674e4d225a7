#!/usr/bin/env bash
# Installs the Debian packages itasc needs, and only those that are missing (idempotent).
# Usage: scripts/install-deps.sh            (as root, or with sudo available)
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libeigen3-dev            # linear algebra (the library)
  liburdfdom-dev           # robot models (the library)
  libyaml-cpp-dev          # task files (the library)
  nlohmann-json3-dev       # summary.json (the tool)
  libcli11-dev             # command line (the tool)
  libtinyxml-dev libconsole-bridge-dev  # line numbers in URDF errors, urdfdom messages
  libgtest-dev libgmock-dev  # tests
  libbenchmark-dev         # benchmarks
  liborocos-kdl-dev        # reference kinematics (tests and benchmarks only)
  liborocos-bfl-dev        # reference EKF (benchmarks and tests only)
  libalglib-dev            # reference QP solver (tests only: the bounded solve's cross-check)
  python3-matplotlib python3-numpy  # `itasc plot`
  chromium                 # the viewer's tests (headless, driven by puppeteer-core)
  pybind11-dev python3-dev python3-pytest  # the Python module `itasc` (python/) and its tests
  python3-pykdl            # reference kinematics for the Python tests (tests/python)
)
# The viewer's bundle (npm ci at build time): node and npm from Debian, only where the commands
# are missing. Some machines have a nodejs package (nodesource) that already provides npm and
# conflicts with Debian's npm package: there, nothing is installed.
command -v node > /dev/null 2>&1 || packages+=(nodejs)
command -v npm > /dev/null 2>&1 || packages+=(npm)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
