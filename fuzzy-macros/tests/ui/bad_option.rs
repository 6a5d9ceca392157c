fuzzy::fuzzy!(file = "rules/bench_9x9.fcl", fixed = "F16");

fuzzy::fuzzy!(file = "rules/bench_9x9.fcl", speed = 3);

fuzzy::fuzzy!(file = "rules/bench_9x9.fcl", resolution = 0);

fuzzy::fuzzy!(file = "rules/bench_9x9.fcl", runtime = "fuzzy-runtime");

fuzzy::fuzzy!();

fn main() {}
