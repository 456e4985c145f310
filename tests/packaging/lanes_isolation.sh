#!/usr/bin/env bash
# The lane kernel's object files (src/dfmrac/sim/instances/lanes_<isa>.cpp, compiled with AVX2 or
# AVX-512) define no symbol that another object of the library could also define: every function they
# define names their instruction set (xsimd::avx2, xsimd::avx512f) or is their entry point. Otherwise
# the linker could keep one copy of an inline function compiled with wide instructions for every
# caller, and the library would fault on an x86-64 without them (src/dfmrac/sim/lanes.hpp).
# Usage: lanes_isolation.sh OBJECT_DIR (the library's object files, searched for lanes_*.o)
set -u
fail=0
checked=0
for obj in $(find "$1" -name 'lanes_avx*.cpp.o' | sort); do
  case "$obj" in *lanes_avx2.cpp.o) isa=avx2 ;; *lanes_avx512.cpp.o) isa=avx512f ;; *) continue ;; esac
  checked=$((checked + 1))
  # Defined symbols with external or weak linkage (nm's upper-case kinds, V and W), demangled.
  while IFS= read -r line; do
    name=${line#* ? }
    case "$name" in
      *"xsimd::$isa"*) ;;                          # an instantiation for this instruction set
      "dfmrac::detail::run_group_${isa%f}("*) ;;   # the entry point
      DW.ref.__gxx_personality_v0) ;;              # data: the exception personality reference
      *) echo "FAIL: $(basename "$obj") defines '$name', which another object may define too"; fail=1 ;;
    esac
  done < <(nm -C --defined-only "$obj" | grep -E '^[0-9a-f]+ [A-Z] ')
done
[ "$checked" = 2 ] || { echo "FAIL: expected the two lane objects, found $checked"; fail=1; }
[ "$fail" = 0 ] && echo "lanes_isolation: the lane objects define only their own symbols"
exit "$fail"
