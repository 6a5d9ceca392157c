//! The 2 s reference PID scenario (spec §8 no. 2); the bar is ≤ 20 ms per run on one core.

use criterion::{Criterion, criterion_group, criterion_main};
use fuzzyc::sim::{self, ControllerRegistry, RunOptions, Scenario};
use std::hint::black_box;
use std::path::Path;

fn load(name: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../examples/sim")
        .join(format!("{name}.toml"));
    Scenario::load(&path).expect("reference scenario")
}

fn bench(c: &mut Criterion) {
    let registry = ControllerRegistry::default();
    let mut group = c.benchmark_group("sim");
    group.sample_size(30);
    for name in ["pid_step", "pid_polytropic", "pid_isothermal", "open_loop"] {
        let scenario = load(name);
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut ctrl = registry.build(&scenario).expect("controller");
                let trace =
                    sim::run(black_box(&scenario), &mut ctrl, RunOptions::default()).expect("run");
                black_box(trace.samples.len())
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
