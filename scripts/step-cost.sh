#!/usr/bin/env bash
# Instructions per `step` of the generated 9x9 controllers, counted by callgrind (repeatable on
# shared machines, unlike wall time): (instructions of 3000 steps - of 1000 steps) / 2000,
# minus the same figure for the benchmark loop alone (input generation, black_box, sum).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --example step_cost >/dev/null
bin=target/release/examples/step_cost
count() {
    valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" "$1" "$2" 2>&1 \
        | sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
}
per_iter() {
    local a b
    a=$(count "$1" 1000)
    b=$(count "$1" 3000)
    echo $(( (b - a) / 2000 ))
}
base=$(per_iter loop)
echo "benchmark loop alone: $base instructions per iteration (subtracted below)"
for which in cog cogs cogs_rules cog1000 coa coa32; do
    echo "$which: $(( $(per_iter "$which") - base )) instructions per step"
done
