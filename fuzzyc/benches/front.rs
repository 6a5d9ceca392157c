//! Parse + check of every corpus file (`tests/conformance/**/*.fcl`), one benchmark per file and
//! one for the whole corpus. Run with `cargo bench -p fuzzyc --bench front`.

use criterion::{Criterion, criterion_group, criterion_main};
use fuzzyc::diag::SourceFile;
use fuzzyc::front::{self, FrontOptions};
use std::hint::black_box;
use std::path::{Path, PathBuf};

fn corpus() -> Vec<(String, SourceFile)> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        let mut entries: Vec<_> = entries.filter_map(|e| e.ok()).map(|e| e.path()).collect();
        entries.sort();
        for path in entries {
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|e| e == "fcl") {
                out.push(path);
            }
        }
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/conformance");
    let mut paths = Vec::new();
    walk(&root, &mut paths);
    paths
        .into_iter()
        .filter_map(|path| {
            let bytes = std::fs::read(&path).ok()?;
            let rel = path
                .strip_prefix(&root)
                .ok()?
                .to_string_lossy()
                .into_owned();
            let decoded = fuzzyc::diag::decode(rel.clone(), &bytes);
            Some((rel, decoded.source))
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let files = corpus();
    assert!(!files.is_empty(), "corpus not found");
    let options = FrontOptions::default();
    c.bench_function("corpus (all files)", |b| {
        b.iter(|| {
            for (_, source) in &files {
                let _ = black_box(front::compile(black_box(source), &options));
            }
        })
    });
    let mut group = c.benchmark_group("file");
    for (name, source) in &files {
        group.bench_function(name.as_str(), |b| {
            b.iter(|| black_box(front::compile(black_box(source), &options)))
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(std::time::Duration::from_millis(300))
        .measurement_time(std::time::Duration::from_secs(1))
        .sample_size(20);
    targets = bench
}
criterion_main!(benches);
