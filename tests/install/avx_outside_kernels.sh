#!/usr/bin/env bash
# Fails if a static library holds an AVX instruction (VEX or EVEX encoded: a mnemonic starting
# with v, or a ymm/zmm register) in a function outside the dispatched kernels' namespaces
# (isa_avx2, isa_avx512): such code would run on CPUs without AVX, where it is SIGILL. This is the
# ODR trap of compiling one source for several levels (detail/isa_begin.h); a portable build only.
# Usage: avx_outside_kernels.sh LIBRARY.a...
set -euo pipefail
status=0
for lib in "$@"; do
  bad=$(objdump -d --no-show-raw-insn -C "$lib" | awk '
    /^[0-9a-f]+ <.*>:$/ { fn = $0; next }
    ($2 ~ /^v/ && $2 !~ /^(verr|verw)$/) || /%[yz]mm/ {
      if (fn !~ /isa_avx2|isa_avx512/) bad[fn]++
    }
    END { for (f in bad) print bad[f], f }')
  kernels=$(objdump -d --no-show-raw-insn -C "$lib" | grep -c '<tetcast::.*isa_avx[0-9]*::' || true)
  if [ -n "$bad" ]; then
    echo "$lib: AVX instructions outside the kernels:"
    echo "$bad" | sort -rn | head -20
    status=1
  else
    echo "$lib: no AVX outside the kernels ($kernels kernel symbol lines)"
  fi
done
exit $status
