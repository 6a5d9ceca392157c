//! Interpreter speed: ns per evaluation of the 9×9 rule table (COG at 1000 samples, and COGS),
//! and of every fuzzylite example over its conformance grid.
//!
//! `cargo bench -p fuzzyc --bench interp`

use criterion::{Criterion, criterion_group, criterion_main};
use fuzzyc::diag::SourceFile;
use fuzzyc::front::{self, FrontOptions};
use fuzzyc::interp::{Engine, EngineOptions};
use fuzzyc::ir::{FunctionBlock, Semantics};
use std::hint::black_box;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn load(path: &Path) -> Result<(FunctionBlock, Semantics), String> {
    // The peer's COGS table spells the unbounded sum fuzzylite 6's way (see run.sh).
    let text = std::fs::read_to_string(path)
        .map_err(|e| e.to_string())?
        .replace("UnboundedSum", "SUM");
    let source = SourceFile {
        name: path.display().to_string(),
        text,
    };
    let checked = front::compile(&source, &FrontOptions::default())
        .map_err(|d| format!("{} diagnostics", d.len()))?;
    let sem = checked.module.dialect.into();
    let block = checked.module.blocks.into_iter().next().ok_or("no block")?;
    Ok((block, sem))
}

/// The conformance grid of `docs/language.md` §9: 1024 values in all.
fn grid(block: &FunctionBlock) -> Vec<f64> {
    let ranges: Vec<(f64, f64)> = block
        .inputs()
        .map(|(_, v)| v.range.map_or((0.0, 1.0), |r| (r.min, r.max)))
        .collect();
    let n = ranges.len().max(1);
    let r = ((1024f64).powf(1.0 / n as f64) + 1e-9).floor() as usize - 1;
    let r = r.max(1);
    let total = (r + 1).pow(ranges.len() as u32);
    let mut out = Vec::with_capacity(total * ranges.len());
    let mut idx = vec![0usize; ranges.len()];
    for _ in 0..total {
        for (k, (lo, hi)) in ranges.iter().enumerate() {
            out.push(lo + idx[k] as f64 * ((hi - lo) / r as f64));
        }
        for k in (0..ranges.len()).rev() {
            idx[k] += 1;
            if idx[k] <= r {
                break;
            }
            idx[k] = 0;
        }
    }
    out
}

fn bench_block(c: &mut Criterion, name: &str, block: &FunctionBlock, sem: Semantics) {
    let Ok(mut engine) = Engine::new(
        block,
        &EngineOptions {
            semantics: sem,
            resolution: None,
        },
    ) else {
        eprintln!("{name}: does not build under {sem:?}; skipped");
        return;
    };
    let ni = engine.input_names().len().max(1);
    let rows = grid(block);
    let n_rows = rows.len() / ni;
    let mut out = vec![0.0; engine.output_names().len()];
    let mut k = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            let row = &rows[k * ni..(k + 1) * ni];
            engine.evaluate(black_box(row), &mut out);
            k = (k + 1) % n_rows;
            black_box(out[0])
        })
    });
}

fn nine_by_nine(c: &mut Criterion) {
    for file in ["bench_9x9.fcl", "bench_9x9_cogs.fcl"] {
        let path = root().join("rules").join(file);
        match load(&path) {
            Ok((block, _)) => bench_block(c, file, &block, Semantics::Iec),
            Err(e) => eprintln!("{file}: front end cannot read it ({e}); skipped"),
        }
    }
    // The same tables in fuzzylite's dialect, as `benches/peer/run.sh` times fuzzylite on them.
    for file in ["bench_9x9.fuzzylite.fcl", "bench_9x9_cogs.fuzzylite.fcl"] {
        let path = root().join("fuzzyc/benches/peer").join(file);
        match load(&path) {
            Ok((block, _)) => bench_block(c, file, &block, Semantics::Fuzzylite),
            Err(e) => eprintln!("{file}: front end cannot read it ({e}); skipped"),
        }
    }
}

fn fuzzylite_corpus(c: &mut Criterion) {
    let index = root().join("tests/conformance/fuzzylite/INDEX.tsv");
    let Ok(text) = std::fs::read_to_string(&index) else {
        return;
    };
    for line in text.lines().skip(1) {
        let cols: Vec<&str> = line.split('\t').collect();
        let (example, fcl) = (cols[0], cols[1]);
        let path = root().join("tests/conformance/fuzzylite").join(fcl);
        match load(&path) {
            Ok((block, _)) => bench_block(
                c,
                &format!("fuzzylite/{example}"),
                &block,
                Semantics::Fuzzylite,
            ),
            Err(e) => eprintln!("{example}: {e}; skipped"),
        }
    }
}

fn config() -> Criterion {
    // Many small benchmarks on a shared machine: short but repeatable windows.
    Criterion::default()
        .warm_up_time(std::time::Duration::from_millis(300))
        .measurement_time(std::time::Duration::from_millis(1000))
        .sample_size(20)
}

criterion_group! {
    name = benches;
    config = config();
    targets = nine_by_nine, fuzzylite_corpus
}
criterion_main!(benches);
