#!/usr/bin/env bash
# Regenerates the seed corpora in fuzz/corpus/<target>/ (committed; `make fuzz-corpus` runs
# this): valid frames and controller-node programs from fuzz/make_corpus.cpp (the real
# encoders), and the repository's own configuration files for the config parser.
# Usage: fuzz/make_corpus.sh <path of the built make_corpus binary>
set -euo pipefail
cd "$(dirname "$0")/.."
gen=$1
out=fuzz/corpus
for t in fuzz_sensor fuzz_valve_cmd fuzz_reference fuzz_status fuzz_load_estimate fuzz_supervisor \
         fuzz_config fuzz_controller_node; do
  # regress_*: inputs that once crashed a target (docs/SAFETY.md), kept.
  mkdir -p "$out/$t"
  find "$out/$t" -type f ! -name 'regress_*' -delete
done
"$gen" "$out"
cp deploy/clutch.toml "$out/fuzz_config/seed_deploy.toml"
cp tests/vm/clutch-vm.toml "$out/fuzz_config/seed_vm.toml"
printf '[controller]\nvalveset = 2\ntype = "IV"\n[safety]\nsafe_state = "exhaust"\n' \
    > "$out/fuzz_config/seed_small.toml"
