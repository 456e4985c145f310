#!/usr/bin/env bash
# The project works as a subproject (add_subdirectory): configuring an outer project records this
# checkout's commit, not "unknown" (which CMAKE_SOURCE_DIR, the outer project's folder, would give),
# and the version. Configure only (no build); everything is written under a temporary folder.
# Usage: cmake_subproject.sh SOURCE_DIR
set -euo pipefail
src=$1
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
mkdir "$tmp/outer"
cat > "$tmp/outer/CMakeLists.txt" <<CMAKE
cmake_minimum_required(VERSION 3.22)
project(outer LANGUAGES CXX)
add_subdirectory("$src" dfmrac)
CMAKE
cmake -S "$tmp/outer" -B "$tmp/build" -DDFMRAC_BUILD_TESTS=OFF -DDFMRAC_BUILD_BENCH=OFF > "$tmp/log" 2>&1 ||
  { cat "$tmp/log"; echo "cmake_subproject: configuring as a subproject failed"; exit 1; }
want=$(git -C "$src" rev-parse --short HEAD 2>/dev/null || echo unknown)
hdr="$tmp/build/dfmrac/generated/dfmrac/version.hpp"
grep -q "kGitCommit = \"$want\"" "$hdr" || { cat "$hdr"; echo "cmake_subproject: commit is not $want"; exit 1; }
grep -q 'kVersion = "[0-9]*\.[0-9]*\.[0-9]*"' "$hdr" || { cat "$hdr"; echo "cmake_subproject: no version"; exit 1; }
echo "cmake_subproject: commit $want recorded as a subproject"
