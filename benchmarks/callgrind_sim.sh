#!/usr/bin/env bash
# Instructions per simulated 1 ms period (callgrind) of the 9 s benchmark in bench_sim: the
# whole closed-loop period (ClosedLoop::run / 9 000), the plant's part (Plant::step, 3 x 9 000
# calls: the run, the replay check and one timed replay) and the controller tick.
#   benchmarks/callgrind_sim.sh BUILD_DIR [substeps valveset realistic]
#   (BUILD_DIR/benchmarks/bench_sim must exist)
set -euo pipefail
bin="${1:?usage: callgrind_sim.sh BUILD_DIR [substeps valveset realistic]}/benchmarks/bench_sim"
args=(1 "${2:-4}" "${3:-1}" "${4:-0}")
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
ir() {  # ir FUNCTION -> instructions inside FUNCTION (inclusive)
  valgrind --tool=callgrind --callgrind-out-file="$out/cg" --toggle-collect="$1" "$bin" "${args[@]}" 2>&1 |
    sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
}
loop=$(ir 'clutchctl::ClosedLoop::run*')
plant=$(ir 'clutchctl::Plant::step*')
tick=$(ir 'clutchctl::Controller::step*')
python3 - "$loop" "$plant" "$tick" <<'PY'
import sys
loop, plant, tick = map(int, sys.argv[1:])
print(f"Ir per period: closed loop {loop / 9000:.1f}, Plant::step {plant / 27000:.1f}, "
      f"Controller::step {tick / 9000:.1f}, rest of the loop (measure, log) "
      f"{loop / 9000 - plant / 27000 - tick / 9000:.1f}")
PY
