#!/usr/bin/env bash
# The cost of one call from Python through pybind11 and through a raw METH_FASTCALL builtin, the
# same empty work behind both (benchmarks/call_probe.cpp; docs/PERFORMANCE.md section 6).
#   benchmarks/call_probe.sh            (uses .venv; pip-installs pybind11, a build requirement, if missing)
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
"$PY" -c "import pybind11" 2>/dev/null || "$PY" -m pip install -q pybind11
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
ext=$("$PY" -c "import sysconfig; print(sysconfig.get_config_var('EXT_SUFFIX'))")
c++ -O3 -DNDEBUG -std=c++17 -shared -fPIC -fvisibility=hidden $("$PY" -m pybind11 --includes) \
  benchmarks/call_probe.cpp -o "$out/call_probe$ext"
PYTHONPATH="$out" ${TASKSET:-taskset -c 1} "$PY" - <<'PY'
import os, timeit
import call_probe
import pybind11
pb, raw = call_probe.Pybind(), call_probe.raw
N = 1_000_000
print(f"pybind11 {pybind11.__version__}; ns per statement, best of 5 x {N}; load {os.getloadavg()[0]:.2f}")
print(f"{'statement':44s} {'pybind11':>9s} {'raw':>9s}")
for stmt in ["noop()", "a, b = xp()", "w3(x, p, r)", "take_int(1)", "a, b = xp(); take_int(w3(a, b, r))"]:
    t = []
    for o in (pb, raw):
        g = dict(noop=o.noop, xp=o.xp, w3=o.w3, take_int=o.take_int, x=0.001, p=1.2e5, r=0.002)
        t.append(min(timeit.repeat(stmt, globals=g, number=N, repeat=5)) / N * 1e9)
    print(f"{stmt:44s} {t[0]:9.1f} {t[1]:9.1f}")
PY
