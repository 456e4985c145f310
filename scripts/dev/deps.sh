#!/usr/bin/env bash
# Installs the build and run dependencies from Debian 12's packages (needs root). Idempotent:
# does nothing when every package is already installed.
set -euo pipefail
pkgs=(g++ cmake make git libeigen3-dev libnlopt-cxx-dev libceres-dev libtomlplusplus-dev
      libcli11-dev nlohmann-json3-dev libgsl-dev libgtest-dev libbenchmark-dev gnuplot-nox
      clang-14 libclang-rt-14-dev libomp-14-dev
      python3-dev pybind11-dev python3-numpy python3-pandas python3-pytest python3-hypothesis
      python3-matplotlib jupyter-nbconvert python3-ipykernel libopenmpi-dev openmpi-bin
      libmuparser-dev librapidcheck-dev  # the last: property tests (tests/unit/test_properties.cpp)
      libxsimd-dev  # the lane kernel (src/dfmrac/sim/lanes.hpp)
      clang-format pyflakes3 clang-tidy-14  # the lint gate (scripts/dev/lint.sh)
      ninja-build ccache)  # the last two: the mutation harness (scripts/dev/mutate.py)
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
