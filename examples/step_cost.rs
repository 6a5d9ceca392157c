//! Runs `step` of a generated controller N times on pseudo-random inputs: the workload that
//! `scripts/step-cost.sh` counts with `valgrind --tool=callgrind` (instructions per step are
//! the difference between two runs of different N, so start-up cost cancels out).
//!
//! `cargo run --release --example step_cost -- <cog|cogs|cogs_rules|cog1000|coa|coa32|loop> <N>`; `loop`
//! runs the same loop without `step`, so the script can subtract the loop's own cost.

use fuzzy_runtime::fixed::types::I16F16;
use std::hint::black_box;

mod cog {
    fuzzy::fuzzy!(file = "tests/fixtures/gen_9x9.fcl");
}
mod cogs {
    fuzzy::fuzzy!(file = "tests/fixtures/gen_9x9_cogs.fcl");
}
mod cog1000 {
    fuzzy::fuzzy!(file = "rules/bench_9x9.fcl");
}
mod coa {
    fuzzy::fuzzy!(file = "rules/drive_coa.fcl");
}
mod coa32 {
    fuzzy::fuzzy!(file = "rules/drive_coa.fcl", resolution = 32);
}
mod cogs_rules {
    fuzzy::fuzzy!(file = "rules/bench_9x9_cogs.fcl");
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let which = args.get(1).map_or("cog", String::as_str);
    let n: u32 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let mut seed = 0x2545_F491_4F6C_DD1Du64;
    let mut input = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        // Uniform over [-1, 1] in I16F16.
        I16F16::from_bits((seed % 131_073) as i32 - 65_536)
    };
    let mut sum = 0i64;
    match which {
        "cogs" => {
            let mut c = cogs::Gen9x9Cogs::new();
            for _ in 0..n {
                let i = cogs::Gen9x9CogsInputs {
                    error: input(),
                    derror: input(),
                };
                sum += black_box(c.step(black_box(&i))).valve.to_bits() as i64;
            }
        }
        "cogs_rules" => {
            let mut c = cogs_rules::Bench9x9Cogs::new();
            for _ in 0..n {
                let i = cogs_rules::Bench9x9CogsInputs {
                    error: input(),
                    derror: input(),
                };
                sum += black_box(c.step(black_box(&i))).valve.to_bits() as i64;
            }
        }
        "coa" => {
            let mut c = coa::DriveCoa::new();
            for _ in 0..n {
                let i = coa::DriveCoaInputs {
                    error: input(),
                    derror: input(),
                };
                sum += black_box(c.step(black_box(&i))).valve.to_bits() as i64;
            }
        }
        "coa32" => {
            let mut c = coa32::DriveCoa::new();
            for _ in 0..n {
                let i = coa32::DriveCoaInputs {
                    error: input(),
                    derror: input(),
                };
                sum += black_box(c.step(black_box(&i))).valve.to_bits() as i64;
            }
        }
        "loop" => {
            for _ in 0..n {
                let i = cogs::Gen9x9CogsOutputs {
                    valve: input() + input(),
                };
                sum += black_box(black_box(&i)).valve.to_bits() as i64;
            }
        }
        "cog1000" => {
            let mut c = cog1000::Bench9x9::new();
            for _ in 0..n {
                let i = cog1000::Bench9x9Inputs {
                    error: input(),
                    derror: input(),
                };
                sum += black_box(c.step(black_box(&i))).valve.to_bits() as i64;
            }
        }
        _ => {
            let mut c = cog::Gen9x9::new();
            for _ in 0..n {
                let i = cog::Gen9x9Inputs {
                    error: input(),
                    derror: input(),
                };
                sum += black_box(c.step(black_box(&i))).valve.to_bits() as i64;
            }
        }
    }
    println!("{which}: {n} steps, checksum {sum}");
}
