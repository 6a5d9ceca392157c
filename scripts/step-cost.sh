#!/usr/bin/env bash
# Instructions per `step` of the generated 9x9 controllers, counted by callgrind (repeatable on
# shared machines, unlike wall time): (instructions of 3000 steps - of 1000 steps) / 2000,
# including the benchmark loop's input generation (~20 instructions).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --example step_cost >/dev/null
bin=target/release/examples/step_cost
count() {
    valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" "$1" "$2" 2>&1 \
        | sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
}
for which in cog cogs cog1000; do
    a=$(count "$which" 1000)
    b=$(count "$which" 3000)
    echo "$which: $(( (b - a) / 2000 )) instructions per step"
done
