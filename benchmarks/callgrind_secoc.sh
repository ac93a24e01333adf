#!/usr/bin/env bash
# Instructions per 1 ms period in the controller node (ControllerNode::on_frame and ::tick,
# inclusive, via callgrind's --toggle-collect) without and with SecOC, from bench_secoc's
# count mode. Two period counts N1 < N2: (Ir(N2) - Ir(N1)) / (N2 - N1) removes start-up (the
# key schedule, OpenSSL's algorithm fetch).
#   benchmarks/callgrind_secoc.sh BUILD_DIR      (BUILD_DIR/benchmarks/bench_secoc must exist)
set -euo pipefail
bin="${1:?usage: callgrind_secoc.sh BUILD_DIR}/benchmarks/bench_secoc"
n1=2000 n2=12000
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
ir() {  # ir N SECURE -> instructions inside the controller node
  valgrind --tool=callgrind --callgrind-out-file="$out/cg" \
    --toggle-collect='clutchctl::node::ControllerNode::on_frame*' \
    --toggle-collect='clutchctl::node::ControllerNode::tick*' "$bin" count "$1" "$2" >/dev/null 2>&1
  callgrind_annotate "$out/cg" 2>/dev/null | sed -n 's/^ *\([0-9,]*\) .*PROGRAM TOTALS.*/\1/p' | tr -d ,
}
printf '%-6s %14s %14s %12s\n' mode "Ir(N=$n1)" "Ir(N=$n2)" "Ir/period"
for s in 0 1; do
  a=$(ir $n1 $s); b=$(ir $n2 $s)
  printf '%-6s %14s %14s %12s\n' "$([ $s = 1 ] && echo SecOC || echo plain)" "$a" "$b" \
    "$(python3 -c "print(f'{($b - $a) / ($n2 - $n1):.1f}')")"
done
