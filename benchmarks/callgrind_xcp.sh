#!/usr/bin/env bash
# Instructions per period that XCP adds to the controller node (callgrind), from xcp_count:
# the node and the plant node in lock step without a slave (mode 0), with a connected slave and
# no DAQ (1), and with a DAQ list of tick, x1, p, supply, exhaust at 1 ms (2). Two period counts
# N1 < N2: (Ir(N2) - Ir(N1)) / (N2 - N1) removes start-up; the modes differ only by XCP, so
# the difference of their per-period figures is XCP's cost (the plant's RK4 is in all three).
#   benchmarks/callgrind_xcp.sh BUILD_DIR      (BUILD_DIR/benchmarks/xcp_count must exist)
set -euo pipefail
bin="${1:?usage: callgrind_xcp.sh BUILD_DIR}/benchmarks/xcp_count"
n1=2000 n2=12000
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
ir() {  # ir N MODE -> total instructions
  valgrind --tool=callgrind --callgrind-out-file="$out/cg" "$bin" "$1" "$2" 2>&1 |
    sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
}
printf '%-5s %14s %14s %12s %14s\n' mode "Ir(N=$n1)" "Ir(N=$n2)" "Ir/period" "XCP Ir/period"
base=""
for mode in 0 1 2; do
  a=$(ir $n1 $mode); b=$(ir $n2 $mode)
  per=$(python3 -c "print(f'{($b - $a) / ($n2 - $n1):.1f}')")
  [ -z "$base" ] && base=$per
  printf '%-5s %14s %14s %12s %14s\n' $mode $a $b $per "$(python3 -c "print(f'{$per - $base:.1f}')")"
done
