#!/usr/bin/env bash
# Wall time per evaluation of fuzzyc and of fuzzylite's C++ engine on the same files and grid
# (see run.sh), each timed by its own harness the same way (a warm-up pass, then doubling pass
# counts until >= 0.5 s). The two are run alternately ROUNDS times (default 5) and the fastest
# run of each is kept: on a shared machine the minimum is the least disturbed estimate.
#
#   fuzzyc/benches/peer/walltime.sh [FILE.fcl …]   (default: the 21 weighted examples)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
out="$root/target/peer"
rounds="${ROUNDS:-5}"
mkdir -p "$out"
g++ -O2 -o "$out/fl_bench" "$here/fl_bench.cpp" -lfuzzylite
cargo bench -q -p fuzzyc --bench interp_count --no-run --manifest-path "$root/Cargo.toml" 2>/dev/null
counter=$(ls -t "$root"/target/release/deps/interp_count-* | grep -v '\.d$' | head -1)

if [[ $# -gt 0 ]]; then
    files=("$@")
else
    mapfile -t files < <(ls "$root"/tests/conformance/fuzzylite/cpp/examples/{takagi-sugeno,tsukamoto}/*.fcl \
        "$root"/tests/conformance/fuzzylite/cpp/examples/takagi-sugeno/*/*.fcl)
fi

printf '%-58s %10s %10s %7s\n' file "fl ns" "fuzzyc ns" ratio
for f in "${files[@]}"; do
    name="${f#"$root/"}"
    sed 's/UnboundedSum/SUM/' "$f" > "$out/wt.fcl"
    if ! "$out/fl_bench" "$f" --passes 0 >/dev/null 2>&1 || ! "$counter" "$out/wt.fcl" fuzzylite 0 >/dev/null 2>&1; then
        printf '%-58s %s\n' "$name" "not read by both engines"
        continue
    fi
    fl=inf us=inf
    for _ in $(seq "$rounds"); do
        a=$("$out/fl_bench" "$f" 2>/dev/null | awk '{print $2}')
        b=$("$counter" "$out/wt.fcl" fuzzylite time 2>/dev/null | awk '{print $2}')
        fl=$(python3 -c "print(min(float('$fl'), $a))")
        us=$(python3 -c "print(min(float('$us'), $b))")
    done
    printf '%-58s %10.1f %10.1f %6.1fx\n' "$name" "$fl" "$us" "$(python3 -c "print($fl / $us)")"
done
