# Two entry points for a fresh machine: `make demo` (the benchmark on the simulated plant) and
# `make test` (every C++ and Python test). Each sets itself up in .venv.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
BUILD  := build/cpp
UNIVERSALMUTATOR := 1.14.1
SOURCES := $(shell find cpp python -name '*.cpp' -o -name '*.hpp' -o -name '*.py' -o -name '*.pyi') \
           CMakeLists.txt pyproject.toml $(wildcard cpp/*/CMakeLists.txt) $(wildcard can/*.dbc)

.PHONY: demo test install cpp cpp-test py-test vm-setup browser-setup wheel-check golden figures params-doc control-doc clean \
        sanitize fuzz fuzz-smoke fuzz-build fuzz-corpus consumer-check ecu ecu-test mutation mutation-ci

$(VENV)/.created:
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	touch $@

# The package is installed from the wheel a user gets: built in pip's isolated environment (so the
# build requirements are checked too; on a fresh clone from scratch). `make wheel-check` checks
# that same wheel in a fresh venv instead of compiling the extension a second time.
WHEEL_DIR := build/wheel
$(VENV)/.installed: $(VENV)/.created $(SOURCES)
	rm -f $(WHEEL_DIR)/clutchctl-*.whl
	CMAKE_BUILD_PARALLEL_LEVEL=2 $(PY) -m pip wheel -q --no-deps -w $(WHEEL_DIR) .
	$(PY) -m pip install -q --force-reinstall --no-deps $(WHEEL_DIR)/clutchctl-*.whl
	$(PY) -m pip install -q "$$(ls $(WHEEL_DIR)/clutchctl-*.whl)[test]"
	# universalmutator's engine for tests/python/test_mutation_tools.py: stdlib only; without
	# --no-deps it would pull the obsolete `typing` package (and comby, Levenshtein) into the venv.
	$(PY) -m pip install -q --no-deps "universalmutator==$(UNIVERSALMUTATOR)"
	touch $@

install: $(VENV)/.installed

demo: install
	$(VENV)/bin/clutchctl simulate --valveset 1 --controller III --plot benchmark.png

# The C++ tree (core library, ctest suite, deploy binaries) against the venv's Eigen wheel and
# Debian's toml++, CLI11 and nlohmann-json (tools/ensure_libs.sh installs them when missing).
cpp: install
	tools/ensure_libs.sh
	cmake -S . -B $(BUILD) -DPython_EXECUTABLE=$(abspath $(PY)) -DCMAKE_BUILD_TYPE=Release >/dev/null
	cmake --build $(BUILD) -j 2

# ctest on both cores but for the two programs whose cases assert tick counts on the real clock
# (test_loop, test_sim_port: a loaded machine would fail them), which then run alone.
REAL_CLOCK_TESTS := ^(test_loop|test_sim_port)$$
cpp-test: cpp
	ctest --test-dir $(BUILD) --output-on-failure -j 2 -E '$(REAL_CLOCK_TESTS)'
	ctest --test-dir $(BUILD) --output-on-failure --no-tests=error -R '$(REAL_CLOCK_TESTS)'

# The real SocketCAN tests need vcan: native where the kernel has it, else a QEMU guest
# (tools/vm: apt-installs QEMU, a stock kernel and can-utils once; needs root).
vm-setup:
	@if [ "$$CLUTCHCTL_SKIP_VM" = 1 ] || $(PYTHON) tools/vm/can_available.py >/dev/null 2>&1; then :; \
	else bash tools/vm/setup.sh; fi

# The browser test of clutchctl monitor (tests/python/test_monitor.py) drives Debian's chromium
# through Playwright (whose own browser download cannot work here); apt-installed when missing
# (needs root; measured: 84 s with apt-get update on a fresh machine).
browser-setup:
	@if [ -x /usr/bin/chromium ]; then :; \
	elif [ "$$(id -u)" != 0 ]; then echo "chromium is missing: apt-get install chromium (as root)" >&2; exit 1; \
	else apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
	    -o DPkg::Lock::Timeout=600 chromium >/dev/null && echo "installed chromium"; fi

# The Python suite drives the deploy binaries (clutchd, clutch-plant) too. It runs on
# PYTEST_WORKERS pytest-xdist workers (a test extra; 0: in this process, serially), whole files to
# a worker (--dist loadfile: a module's fixtures run once) in collection order, which puts the
# longest module first (tests/python/conftest.py; docs/TESTING.md, "CI time"); then the modules
# marked serial (the QEMU guests) alone.
PYTEST_WORKERS ?= 2
py-test: cpp vm-setup browser-setup
	tools/ensure_test_tools.sh
	$(PY) -m pytest -n $(PYTEST_WORKERS) --dist loadfile --no-loadscope-reorder -m "not serial"
	$(PY) -m pytest -m serial

test: cpp-test py-test

# The wheel as a user gets it (the one `make install` built and the test suite ran against),
# installed with its dependencies only (no extras) into a fresh venv, then `clutchctl --version`
# and the README's "Python in three lines" run against it.
WHEEL_CHECK := build/wheel-check
wheel-check: $(VENV)/.installed
	rm -rf $(WHEEL_CHECK)
	mkdir -p $(WHEEL_CHECK)
	$(PYTHON) -m venv $(WHEEL_CHECK)/venv
	$(WHEEL_CHECK)/venv/bin/python -m pip install -q $(WHEEL_DIR)/clutchctl-*.whl
	awk '/^## Python in three lines/ {s = 1} s && b && /^```$$/ {exit} b {print} s && /^```python/ {b = 1}' \
	    README.md > $(WHEEL_CHECK)/readme_example.py
	grep -q "cc.simulate" $(WHEEL_CHECK)/readme_example.py  # the example was found
	cd $(WHEEL_CHECK) && venv/bin/clutchctl --version
	cd $(WHEEL_CHECK) && venv/bin/python -c "import sys, clutchctl as cc; \
	    assert cc.__file__.startswith(sys.prefix), cc.__file__; print('dbc:', cc.dbc_path())"
	cd $(WHEEL_CHECK) && venv/bin/python readme_example.py
	# The FMU library is in the wheel, and the installed package exports both FMUs (docs/FMU.md).
	$(PY) -c "import glob, zipfile; n = zipfile.ZipFile(glob.glob('$(WHEEL_DIR)/clutchctl-*.whl')[0]).namelist(); \
	    assert 'clutchctl/clutchctl_fmu.so' in n, 'no FMU library in the wheel'"
	cd $(WHEEL_CHECK) && venv/bin/clutchctl fmu export ctl.fmu && venv/bin/clutchctl fmu export plant.fmu --plant
	# With the extras a user adds: to_pandas, MDF4 and PDF output, the FMUs under FMPy.
	$(WHEEL_CHECK)/venv/bin/python -m pip install -q "$$(ls $(WHEEL_DIR)/clutchctl-*.whl)[parquet,mdf,fmu]"
	cd $(WHEEL_CHECK) && venv/bin/clutchctl simulate --valveset 1 --controller III --mdf run.mf4 --plot run.pdf >/dev/null
	cd $(WHEEL_CHECK) && venv/bin/python $(abspath tools/wheel_extras_check.py)

# The installed C++ core as another project sees it: `cmake --install` of build/cpp into a fresh
# prefix, then tests/consumer configured against that prefix and the venv's Eigen only (no path
# into this tree), built, and its C++ closed loop and C API program run; the installed daemons
# start.
CONSUMER := build/consumer
CMEEL_PREFIX = $$($(PY) -c "import cmeel, os; print(os.path.join(os.path.dirname(cmeel.__path__[0]), 'cmeel.prefix'))")
consumer-check: cpp
	rm -rf $(CONSUMER)
	cmake --install $(BUILD) --prefix $(abspath $(CONSUMER))/prefix >/dev/null
	cmake -S tests/consumer -B $(CONSUMER)/build -DCMAKE_BUILD_TYPE=Release \
	    "-DCMAKE_PREFIX_PATH=$(abspath $(CONSUMER))/prefix;$(CMEEL_PREFIX)" >/dev/null
	cmake --build $(CONSUMER)/build -j 2
	ctest --test-dir $(CONSUMER)/build --output-on-failure
	$(CONSUMER)/prefix/bin/clutchd --help >/dev/null && $(CONSUMER)/prefix/bin/clutch-plant --help >/dev/null

# The ECU build: clutchd, clutch-plant, the C API library and the C++ tests cross-compiled for
# arm64 (cmake/toolchains/aarch64-linux-gnu.cmake; installs crossbuild-essential-arm64 and
# qemu-user when missing; not the benchmarks, which are measured on the host), staged as the
# runtime install and packed as ECU_TARBALL
# (docs/DEPLOY.md, "Installing on an arm64 board"). `make ecu-test` runs the C++ tests and a
# short `clutchd --can sim` loop under qemu-aarch64.
ECU_BUILD := build/ecu
ECU_TARBALL := $(ECU_BUILD)/clutchctl-aarch64-linux-gnu.tar.gz
QEMU_ARM64 := qemu-aarch64 -L /usr/aarch64-linux-gnu
ecu: install
	cmake/toolchains/ensure_aarch64.sh >/dev/null
	tools/ensure_libs.sh
	cmake -S . -B $(ECU_BUILD) -DCMAKE_TOOLCHAIN_FILE=$(abspath cmake/toolchains/aarch64-linux-gnu.cmake) \
	    -DPython_EXECUTABLE=$(abspath $(PY)) -DCMAKE_BUILD_TYPE=Release -DCLUTCHCTL_BENCHMARKS=OFF >/dev/null
	cmake --build $(ECU_BUILD) -j 2
	rm -rf $(ECU_BUILD)/stage
	cmake --install $(ECU_BUILD) --component runtime --prefix $(abspath $(ECU_BUILD))/stage >/dev/null
	aarch64-linux-gnu-readelf -h $(ECU_BUILD)/stage/bin/clutchd | grep -q "Machine:.*AArch64"
	tar -C $(ECU_BUILD)/stage -czf $(ECU_TARBALL) .
	@echo "ecu: $(ECU_TARBALL)"; tar -tzf $(ECU_TARBALL) | sed 's/^/  /'
	@echo "ecu: clutchd needs $$(aarch64-linux-gnu-objdump -T $(ECU_BUILD)/stage/bin/clutchd \
	    | grep -o 'GLIBC_[0-9.]*' | sort -uV | tail -1), $$(aarch64-linux-gnu-objdump -T \
	    $(ECU_BUILD)/stage/bin/clutchd | grep -o 'GLIBCXX_[0-9.]*' | sort -uV | tail -1) on the board"

# Under emulation: every ctest program but the two whose cases assert tick counts on the real
# clock (test_loop, test_sim_port: qemu translates each code path on its first run, and a
# loaded machine adds stalls, so a 30 ms run does not reach its 20 ticks; they run natively in
# `make test`). The real-clock loop on arm64 is the `clutchd --can sim` run after them: it must
# exit 0 with the shutdown frame sent, leave the start-up safe state, never trip, and tick at
# least half of its periods (overruns are counted and printed, not judged: emulation).
ecu-test: ecu
	ctest --test-dir $(ECU_BUILD) --output-on-failure -j 2 -E '$(REAL_CLOCK_TESTS)'
	$(QEMU_ARM64) $(ECU_BUILD)/stage/bin/clutchd --can sim --config tests/ecu/clutch-qemu.toml \
	    --duration 2 --quiet --stats-json $(ECU_BUILD)/sim.json
	$(PYTHON) -c "import json, sys; s = json.load(open('$(ECU_BUILD)/sim.json')); \
	    print('ecu sim loop (qemu-aarch64): %d ticks, %d overruns, p99 lateness %d us, %d trips, %d recoveries' \
	          % (s['ticks'], s['overruns'], s['lateness_us']['p99'], s['trips'], s['recoveries'])); \
	    sys.exit(0 if s['shutdown_sent'] and s['trips'] == 0 and s['recoveries'] >= 1 and s['ticks'] >= 1000 else 1)"

# Regenerates the golden trajectories on purpose (never part of `make test`); review the diff.
golden: install
	$(PY) -m clutchctl.regression --write tests/data/golden

# Regenerates every figure of docs/REPRODUCTION.md and docs/STABILITY.md.
figures: install
	CLUTCHCTL=$(VENV)/bin/clutchctl PYTHON=$(PY) tools/make_repro_figures.sh docs/figures

# Runs the evaluation matrix (docs/CONTROL.md) and copies its report into CONTROL.md (a test
# fails while the copy is stale). About a minute on 2 cores.
control-doc: install
	$(VENV)/bin/clutchctl evaluate --plot-dir docs/figures/control --markdown docs/figures/control/evaluation.md
	$(PY) tools/control_doc.py

# Regenerates docs/PARAMETERS.md from the C++ field descriptions (a test fails while it is stale).
params-doc: install
	$(PY) tools/gen_param_table.py docs/PARAMETERS.md

# The C++ tree under AddressSanitizer and UndefinedBehaviorSanitizer (clang, any report fatal)
# in its own build dir: ctest (on both cores, then test_loop and test_sim_port alone: they run on
# the real clock), then the closed loop in C++ (both valvesets, the realistic plant) and
# controller IV's tick stream. Installs clang when missing (docs/SAFETY.md).
SAN_BUILD := build/asan
SAN_FLAGS := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g -O1
sanitize: install
	fuzz/ensure_clang.sh
	tools/ensure_libs.sh
	cmake -S . -B $(SAN_BUILD) -DPython_EXECUTABLE=$(abspath $(PY)) -DCMAKE_CXX_COMPILER=clang++ \
	    -DCMAKE_BUILD_TYPE=Sanitize "-DCMAKE_CXX_FLAGS=$(SAN_FLAGS)" >/dev/null
	cmake --build $(SAN_BUILD) -j 2
	ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
	    ctest --test-dir $(SAN_BUILD) --output-on-failure -j 2 -E '$(REAL_CLOCK_TESTS)'
	ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
	    ctest --test-dir $(SAN_BUILD) --output-on-failure --no-tests=error -R '$(REAL_CLOCK_TESTS)'
	$(SAN_BUILD)/benchmarks/bench_sim 1 4 1 1
	$(SAN_BUILD)/benchmarks/bench_sim 1 4 2 0
	$(SAN_BUILD)/benchmarks/tick_count 9000 4 2

# libFuzzer targets (fuzz/): one per frame decoder, the config parser, the controller node
# with its safety oracle. The committed seeds (fuzz/corpus/<target>, `make fuzz-corpus`) are
# read; what the fuzzer adds goes to build/fuzz/corpus, crashes to build/fuzz/artifacts.
# `make fuzz` runs each target FUZZ_SECONDS, FUZZ_JOBS targets at a time (default one); `make
# fuzz-smoke` (CI) 8 s each, two at a time.
FUZZ_BUILD := build/fuzz
FUZZ_SECONDS ?= 600
FUZZ_JOBS ?= 1
FUZZ_TARGETS := fuzz_sensor fuzz_valve_cmd fuzz_reference fuzz_status fuzz_load_estimate fuzz_supervisor \
                fuzz_config fuzz_controller_node
fuzz-build: install
	fuzz/ensure_clang.sh
	tools/ensure_libs.sh
	cmake -S . -B $(FUZZ_BUILD) -DPython_EXECUTABLE=$(abspath $(PY)) -DCMAKE_CXX_COMPILER=clang++ \
	    -DCMAKE_BUILD_TYPE=Fuzz -DBUILD_TESTING=OFF -DCLUTCHCTL_FUZZ=ON \
	    "-DCMAKE_CXX_FLAGS=-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -g -O1" >/dev/null
	cmake --build $(FUZZ_BUILD) -j 2 --target fuzz_targets make_corpus

fuzz: fuzz-build
	@mkdir -p $(FUZZ_BUILD)/artifacts; : > $(FUZZ_BUILD)/summary.txt
	@printf '%s\n' $(FUZZ_TARGETS) | xargs -P $(FUZZ_JOBS) -I{} sh -c '\
	  t={}; mkdir -p $(FUZZ_BUILD)/corpus/$$t; \
	  echo "== $$t ($(FUZZ_SECONDS) s)"; \
	  $(FUZZ_BUILD)/fuzz/$$t -max_total_time=$(FUZZ_SECONDS) -max_len=4096 -print_final_stats=1 \
	      -artifact_prefix=$(FUZZ_BUILD)/artifacts/$$t- $(FUZZ_BUILD)/corpus/$$t fuzz/corpus/$$t \
	      > $(FUZZ_BUILD)/$$t.log 2>&1 || { tail -40 $(FUZZ_BUILD)/$$t.log; echo "fuzz: $$t failed" >&2; exit 1; }; \
	  echo "$$t $$(sed -n "s/^stat::number_of_executed_units: *//p" $(FUZZ_BUILD)/$$t.log) executions," \
	       "$$(sed -n "s/^stat::peak_rss_mb: *//p" $(FUZZ_BUILD)/$$t.log) MB" | tee -a $(FUZZ_BUILD)/summary.txt'

# CI's smoke run: 8 s a target, two targets at a time (one core each: the 2-core machine's
# fuzzing time halves, every target still gets its 8 s).
fuzz-smoke:
	$(MAKE) fuzz FUZZ_SECONDS=8 FUZZ_JOBS=2

# Regenerates the committed seed corpora from the encoders (fuzz/make_corpus.sh).
fuzz-corpus: fuzz-build
	fuzz/make_corpus.sh $(FUZZ_BUILD)/fuzz/make_corpus

# Mutation testing (docs/TESTING.md, "Mutation testing"): mutmut 3 over the Python result modules
# (in a staged tree, build/mutation/py, with the installed extension) and universalmutator's
# engine over cpp/controller, cpp/plant, cpp/node and cpp/can with the rules of
# tools/mutation/cpp.rules, each mutant rebuilt incrementally in build/cpp and judged by the
# ctest programs it changed. The C++ campaign writes each mutant over its file in the work tree
# and restores it (also on Ctrl-C): leave cpp/ alone while it runs. `make mutation` is the whole
# campaign (days on 2 cores, resumable: MUTATION_ARGS=--resume); `make mutation-ci` a
# deterministic sample with the score it must keep, in .ci/run (docs/TESTING.md has the
# measured numbers).
MUTATION_TOOLS := $(VENV)/.mutation-tools
$(MUTATION_TOOLS): $(VENV)/.created
	$(PY) -m pip install -q "mutmut==3.8.1"
	$(PY) -m pip install -q --no-deps "universalmutator==$(UNIVERSALMUTATOR)"
	touch $@

mutation: cpp $(MUTATION_TOOLS)
	nice $(PY) tools/mutation/py_mutants.py $(MUTATION_ARGS)
	nice $(PY) tools/mutation/cpp_mutants.py $(MUTATION_ARGS)

# The CI sample (.ci/run; docs/TESTING.md, "The CI sample"): the reviewed mutants of
# tools/mutation/ci_sample.toml, which must all be detected, and a draw seeded by the commit
# (the same mutants for the same commit, others for the next; MUTATION_SEED=<sha> redraws
# another commit's), whose pooled score must stay at the threshold. Python: the metrics and
# sequences rooms (their tests take seconds); C++: the E2E checks (cpp/node/e2e.cpp, one .cpp
# whose ctest programs are quick: 20-40 s a mutant on the loaded machine, one in cpp/controller
# relinks every test and took 72 s), judged by the programs they changed (make test has just run
# the unmutated suite; --baseline after checks the detecting programs again).
MUTATION_SEED ?= commit
MUTATION_CI_PY  := --rooms metrics sequences --sample 10 --seed $(MUTATION_SEED) \
                   --fixed tools/mutation/ci_sample.toml --min-score 0.70 --pooled
MUTATION_CI_CPP := --rooms node --files cpp/node/e2e.cpp --per-room 2 --seed $(MUTATION_SEED) \
                   --fixed tools/mutation/ci_sample.toml --baseline after --min-score 0.75 --pooled
mutation-ci: cpp $(MUTATION_TOOLS)
	nice $(PY) tools/mutation/py_mutants.py $(MUTATION_CI_PY)
	nice $(PY) tools/mutation/cpp_mutants.py $(MUTATION_CI_CPP)

clean:
	rm -rf build $(VENV)
