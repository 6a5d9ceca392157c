#!/usr/bin/env bash
# Measures fuzzylite's C++ engine (Debian: apt-get install libfuzzylite-dev) on the same files
# and grid as `cargo bench -p fuzzyc --bench interp`, and checks its outputs against fuzzyc's
# (`fuzzyc eval --semantics fuzzylite`) so the comparison is at equal results.
#
#   fuzzyc/benches/peer/run.sh            → one line per file: ns/eval of fuzzylite, max |Δ|
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$here/../../.."
out="$root/target/peer"
mkdir -p "$out"
g++ -O2 -o "$out/fl_bench" "$here/fl_bench.cpp" -lfuzzylite
cargo build -q --release -p fuzzyc --manifest-path "$root/Cargo.toml"
fuzzyc="$root/target/release/fuzzyc"

files=("$here/bench_9x9.fuzzylite.fcl" "$here/bench_9x9_cogs.fuzzylite.fcl")
while IFS=$'\t' read -r example fcl _; do
    [[ "$example" == Example ]] && continue
    files+=("$root/tests/conformance/fuzzylite/$fcl")
done < "$root/tests/conformance/fuzzylite/INDEX.tsv"

printf '%-70s %14s  %s\n' file "fuzzylite ns" "fuzzylite vs fuzzyc"
for f in "${files[@]}"; do
    name="${f#"$root/"}"
    if ! ns=$("$out/fl_bench" "$f" 2>/dev/null); then
        printf '%-70s %14s\n' "$name" "import failed"
        continue
    fi
    "$out/fl_bench" "$f" --dump > "$out/fl.txt"
    n_in=$(grep -c '' <(sed -n '/VAR_INPUT/,/END_VAR/p' "$f" | grep ':'))
    points=$(python3 -c "import math; print(int(math.floor(1024 ** (1 / $n_in) + 1e-9)))")
    if "$fuzzyc" eval "$f" --semantics fuzzylite --dialect fuzzylite --grid "$points" > "$out/us.csv" 2>/dev/null; then
        cmp=$(python3 "$here/compare.py" "$out/fl.txt" "$out/us.csv" "$n_in")
    else
        cmp="fuzzyc cannot read it"
    fi
    printf '%-70s %14s  %s\n' "$name" "${ns#ns_per_eval }" "$cmp"
done
