#!/usr/bin/env bash
# fuzzyc vs fuzzylite's C++ engine (Debian: apt-get install libfuzzylite-dev valgrind g++) on
# the same files and the same grid (floor(1024^(1/n)) points per input), at equal results:
#
#   * instructions per evaluation, counted with callgrind (repeatable on a shared machine):
#     the cost of one pass over the grid (a run with 1 pass minus a run with 0 passes) / rows;
#   * fuzzylite's wall time per evaluation (fl_bench's own timer; fuzzyc's is `cargo bench`);
#   * max |Δ| between the two engines' outputs on that grid (fuzzyc: `--semantics fuzzylite`).
#
#   fuzzyc/benches/peer/run.sh [FILE.fcl …]     (default: the two 9×9 tables + the 39 examples)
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

if [[ $# -gt 0 ]]; then
    files=("$@")
else
    files=("$here/bench_9x9.fuzzylite.fcl" "$here/bench_9x9_cogs.fuzzylite.fcl")
    while IFS=$'\t' read -r example fcl _; do
        [[ "$fcl" == fcl ]] && continue
        files+=("$root/tests/conformance/fuzzylite/$fcl")
    done < "$root/tests/conformance/fuzzylite/INDEX.tsv"
fi

instructions() { # command… → total instructions
    valgrind --tool=callgrind --callgrind-out-file=/dev/null "$@" 2>&1 >/dev/null |
        sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
}

printf '%-58s %12s %12s %7s %11s  %s\n' file "fl instr" "fuzzyc instr" ratio "fl ns" "fl vs fuzzyc"
for f in "${files[@]}"; do
    name="${f#"$root/"}"
    if ! ns=$("$out/fl_bench" "$f" 2>/dev/null); then
        printf '%-58s %s\n' "$name" "fuzzylite cannot import it"
        continue
    fi
    rows=$("$out/fl_bench" "$f" --passes 0 | awk '{print $2}')
    # fuzzylite 6 spells the unbounded sum by its class name, fuzzyc by its FCL name.
    sed 's/UnboundedSum/SUM/' "$f" > "$out/us.fcl"
    if ! "$counter" "$out/us.fcl" fuzzylite 0 >/dev/null 2>&1; then
        printf '%-58s %s\n' "$name" "fuzzyc rejects it: $("$fuzzyc" check "$out/us.fcl" 2>&1 | grep -m1 '^error' || true)"
        continue
    fi
    fl=$(( ($(instructions "$out/fl_bench" "$f" --passes 1) - $(instructions "$out/fl_bench" "$f" --passes 0)) / rows ))
    us=$(( ($(instructions "$counter" "$out/us.fcl" fuzzylite 1) - $(instructions "$counter" "$out/us.fcl" fuzzylite 0)) / rows ))
    "$out/fl_bench" "$f" --dump > "$out/fl.txt"
    n_in=$(sed -n '/VAR_INPUT/,/END_VAR/p' "$f" | grep -c ':')
    points=$(python3 -c "import math; print(int(math.floor(1024 ** (1 / $n_in) + 1e-9)))")
    if "$fuzzyc" eval "$out/us.fcl" --semantics fuzzylite --grid "$points" > "$out/us.csv" 2>/dev/null; then
        cmp=$(python3 "$here/compare.py" "$out/fl.txt" "$out/us.csv" "$n_in")
    else
        cmp="fuzzyc cannot read it"
    fi
    ratio=$(python3 -c "print(f'{$fl / max($us, 1):.1f}x')")
    printf '%-58s %12s %12s %7s %11s  %s\n' "$name" "$fl" "$us" "$ratio" "${ns#ns_per_eval }" "$cmp"
done
