//! Build-time cost of the code generator: the whole expansion of `fuzzy!(file = …)` (read,
//! front end, table builder, token emission; what the proc-macro runs inside rustc) for the
//! 9×9 controllers and the drive controller.
//!
//! `cargo bench -p fuzzyc --bench gen`

use criterion::{Criterion, criterion_group, criterion_main};
use fuzzyc::back::expand::{MacroEnv, expand};
use proc_macro2::TokenStream;
use std::hint::black_box;
use std::path::PathBuf;

fn expansion(c: &mut Criterion) {
    let env = MacroEnv {
        manifest_dir: PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(".."),
    };
    let mut group = c.benchmark_group("fuzzy_macro_expansion");
    for file in [
        "rules/bench_9x9.fcl",
        "rules/bench_9x9_cogs.fcl",
        "tests/fixtures/gen_9x9.fcl",
        "rules/drive.fcl",
    ] {
        let input: TokenStream = format!("file = \"{file}\"").parse().expect("tokens");
        let out = expand(input.clone(), &env).to_string();
        assert!(!out.contains("compile_error"), "{file}: {out}");
        group.bench_function(file, |b| {
            b.iter(|| black_box(expand(black_box(input.clone()), &env)))
        });
    }
    group.finish();
}

criterion_group!(benches, expansion);
criterion_main!(benches);
