//! Instruction counting with callgrind (repeatable on a shared machine, unlike wall time):
//!
//! ```sh
//! cargo bench -p fuzzyc --bench interp_count --no-run
//! valgrind --tool=callgrind target/release/deps/interp_count-* FILE.fcl iec 1
//! valgrind --tool=callgrind target/release/deps/interp_count-* FILE.fcl iec 2
//! ```
//! The difference of the two totals is the cost of one pass over the grid
//! (`floor(1024^(1/n))` points per input); `benches/peer/run.sh` does this for both engines.
//! With `time` for the passes it prints the wall time per evaluation instead, timed as
//! `fl_bench` times fuzzylite (a warm-up pass, then doubling pass counts until ≥ 0.5 s), for
//! `benches/peer/walltime.sh`.
//! Without arguments (as `cargo bench` runs it) it does nothing.

use fuzzyc::diag::SourceFile;
use fuzzyc::front::{self, FrontOptions};
use fuzzyc::interp::{Engine, EngineOptions};
use fuzzyc::ir::Semantics;
use std::hint::black_box;

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    let [file, sem, passes] = args.as_slice() else {
        return;
    };
    let semantics = match sem.as_str() {
        "iec" => Semantics::Iec,
        "jfuzzylogic" => Semantics::Jfuzzylogic,
        _ => Semantics::Fuzzylite,
    };
    let timed = passes == "time";
    let passes: usize = passes.parse().unwrap_or(1);
    let text = std::fs::read_to_string(file).unwrap_or_default();
    let source = SourceFile {
        name: file.clone(),
        text,
    };
    let Ok(checked) = front::compile(&source, &FrontOptions::default()) else {
        eprintln!("{file}: does not compile");
        std::process::exit(1);
    };
    let block = &checked.module.blocks[0];
    let Ok(mut engine) = Engine::new(
        block,
        &EngineOptions {
            semantics,
            resolution: None,
        },
    ) else {
        eprintln!("{file}: does not build");
        std::process::exit(1);
    };
    let ranges: Vec<(f64, f64)> = block
        .inputs()
        .map(|(_, v)| v.range.map_or((0.0, 1.0), |r| (r.min, r.max)))
        .collect();
    let n = ranges.len();
    let points = ((1024f64).powf(1.0 / n as f64) + 1e-9).floor() as usize;
    let rows = points.pow(n as u32);
    let mut grid = Vec::with_capacity(rows * n);
    let mut idx = vec![0usize; n];
    for _ in 0..rows {
        for (k, (lo, hi)) in ranges.iter().enumerate() {
            grid.push(lo + idx[k] as f64 * (hi - lo) / (points - 1) as f64);
        }
        for k in (0..n).rev() {
            idx[k] += 1;
            if idx[k] < points {
                break;
            }
            idx[k] = 0;
        }
    }
    let mut out = vec![0.0; engine.output_names().len()];
    let mut pass = || {
        let mut sink = 0.0;
        // The same rows as `&grid[r * n..(r + 1) * n]`, without a bounds check each.
        for row in grid.chunks_exact(n.max(1)) {
            engine.evaluate(black_box(row), &mut out);
            sink += out[0];
        }
        sink
    };
    if timed {
        let mut sink = pass();
        let mut reps = 1u32;
        loop {
            let t0 = std::time::Instant::now();
            for _ in 0..reps {
                sink += pass();
            }
            let s = t0.elapsed().as_secs_f64();
            if s > 0.5 || reps > 1000 {
                println!(
                    "ns_per_eval {:.1}",
                    s * 1e9 / (f64::from(reps) * rows as f64)
                );
                break;
            }
            reps *= 2;
        }
        eprintln!("(sink {})", black_box(sink));
        return;
    }
    let mut sink = 0.0;
    for _ in 0..passes {
        sink += pass();
    }
    println!("rows {rows} sink {}", black_box(sink));
}
