#!/usr/bin/env bash
# The small IEC systems of docs/speed.md (rules/tipper_basic, tipper_classic, tipper_3in,
# table_3x3) against fuzzylite 6.0 reading their fuzzylite-dialect copies (*.fuzzylite.fcl here):
# instructions per evaluation (callgrind, one pass over the grid: a run with 2 passes minus one
# with 1, over the rows) under both of fuzzyc's profiles, wall time of both engines (their own
# timers, indicative on a shared machine), and max |Δ| of the outputs (fuzzyc: --semantics
# fuzzylite on the IEC file).
#
#   fuzzyc/benches/peer/small.sh [NAME …]     (needs libfuzzylite-dev, valgrind, g++)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
out="$root/target/peer"
mkdir -p "$out"
g++ -O2 -o "$out/fl_bench" "$here/fl_bench.cpp" -lfuzzylite
cargo build -q --release -p fuzzyc --manifest-path "$root/Cargo.toml"
cargo bench -q -p fuzzyc --bench interp_count --no-run --manifest-path "$root/Cargo.toml" 2>/dev/null
counter=$(ls -t "$root"/target/release/deps/interp_count-* | grep -v '\.d$' | head -1)
fuzzyc="$root/target/release/fuzzyc"
names=("$@")
[[ ${#names[@]} -gt 0 ]] || names=(tipper_basic tipper_classic tipper_3in table_3x3)
instructions() { # command… → total instructions
    valgrind --tool=callgrind --callgrind-out-file=/dev/null "$@" 2>&1 >/dev/null |
        sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
}
per_pass() { # rows command… (the pass count last) → instructions of one pass / rows
    local rows=$1; shift
    echo $(( ($(instructions "$@" 2) - $(instructions "$@" 1)) / rows ))
}
printf '%-16s %9s %9s %7s %9s %7s %8s %8s %8s  %s\n' file "fl instr" iec ratio fuzzylite ratio \
    "fl ns" "iec ns" "fl* ns" "max |Δ|"
for n in "${names[@]}"; do
    fcl="$root/rules/$n.fcl"
    peer="$here/$n.fuzzylite.fcl"
    rows=$("$out/fl_bench" "$peer" --passes 0 | awk '{print $2}')
    fl=$(per_pass "$rows" "$out/fl_bench" "$peer" --passes)
    iec=$(per_pass "$rows" "$counter" "$fcl" iec)
    flp=$(per_pass "$rows" "$counter" "$fcl" fuzzylite)
    n_in=$(sed -n '/VAR_INPUT/,/END_VAR/p' "$peer" | grep -c ':')
    points=$(python3 -c "import math; print(int(math.floor(1024 ** (1 / $n_in) + 1e-9)))")
    "$out/fl_bench" "$peer" --dump > "$out/fl.txt"
    "$fuzzyc" eval "$fcl" --semantics fuzzylite --grid "$points" > "$out/us.csv"
    cmp=$(python3 "$here/compare.py" "$out/fl.txt" "$out/us.csv" "$n_in" | sed 's/.*max_abs_diff \([^ ]*\).*/\1/')
    fl_ns=$("$out/fl_bench" "$peer" 2>/dev/null | awk '{print $2}')
    iec_ns=$("$counter" "$fcl" iec time 2>/dev/null | awk '{print $2}')
    flp_ns=$("$counter" "$fcl" fuzzylite time 2>/dev/null | awk '{print $2}')
    printf '%-16s %9s %9s %7s %9s %7s %8s %8s %8s  %s\n' "$n" "$fl" "$iec" \
        "$(python3 -c "print(f'{$fl / $iec:.1f}x')")" "$flp" "$(python3 -c "print(f'{$fl / $flp:.1f}x')")" \
        "$fl_ns" "$iec_ns" "$flp_ns" "$cmp"
done
