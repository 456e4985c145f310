#!/usr/bin/env bash
# Installs the build and run dependencies from Debian 12's packages (needs root). Idempotent:
# does nothing when every package is already installed.
# Usage: bash scripts/dev/deps.sh [main]
#   main: only what the program and its figures need (scripts/results/main.sh: the main job)
#   (nothing): everything, with the tests, the sanitizer build, the Python module, MPI and the lint gate
set -euo pipefail
# The program: the library's dependencies, the compiler and gnuplot for the figures.
pkgs=(g++ cmake make git libeigen3-dev libnlopt-cxx-dev libceres-dev libtomlplusplus-dev
      libcli11-dev nlohmann-json3-dev libgsl-dev libmuparser-dev gnuplot-nox
      libxsimd-dev)  # the last: the lane kernel (src/dfmrac/sim/lanes.hpp)
case "${1:-}" in
  main) ;;
  "")
    pkgs+=(libgtest-dev libbenchmark-dev
           clang-14 libclang-rt-14-dev libomp-14-dev  # the sanitizer and fuzz build (scripts/dev/sanitize.sh)
           python3-dev pybind11-dev python3-numpy python3-pandas python3-pytest python3-hypothesis
           python3-matplotlib jupyter-nbconvert python3-ipykernel libopenmpi-dev openmpi-bin
           librapidcheck-dev  # property tests (tests/unit/test_properties.cpp)
           clang-format pyflakes3 clang-tidy-14  # the lint gate (scripts/dev/lint.sh)
           ninja-build ccache)  # the last two: the mutation harness (scripts/dev/mutate.py)
    ;;
  *) echo "deps: unknown set '$1': need 'main' or nothing (every dependency)" >&2; exit 2 ;;
esac
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "deps: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
