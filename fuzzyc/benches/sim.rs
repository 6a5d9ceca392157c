//! The reference scenarios of `docs/drive-model.md` §9; the bar is ≤ 20 ms per 2 s PID run on one core.
//!
//! Two measurements: wall time (criterion's default) and the CPU time of the benchmark
//! thread, which does not grow when other processes share the machine's cores.

use criterion::measurement::{Measurement, ValueFormatter};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use fuzzyc::sim::{self, ControllerRegistry, RunOptions, Scenario};
use std::hint::black_box;
use std::path::Path;

fn load(name: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../examples/sim")
        .join(format!("{name}.toml"));
    Scenario::load(&path).expect("reference scenario")
}

fn bench<M: Measurement>(c: &mut Criterion<M>, group: &str) {
    let registry = ControllerRegistry::default();
    let mut group = c.benchmark_group(group);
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

fn wall(c: &mut Criterion) {
    bench(c, "sim_wall");
}

fn cpu(c: &mut Criterion<ThreadCpu>) {
    bench(c, "sim_cpu");
}

/// CPU time consumed by the calling thread (`CLOCK_THREAD_CPUTIME_ID`), in ns.
struct ThreadCpu;

fn thread_cpu_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; the clock id is a constant of the platform.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID) failed");
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

impl Measurement for ThreadCpu {
    type Intermediate = u64;
    type Value = u64;
    fn start(&self) -> u64 {
        thread_cpu_ns()
    }
    fn end(&self, start: u64) -> u64 {
        thread_cpu_ns() - start
    }
    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }
    fn zero(&self) -> u64 {
        0
    }
    fn to_f64(&self, v: &u64) -> f64 {
        *v as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &NsFormatter
    }
}

struct NsFormatter;

impl ValueFormatter for NsFormatter {
    fn scale_values(&self, ns: f64, values: &mut [f64]) -> &'static str {
        let (factor, unit) = if ns < 1e3 {
            (1.0, "ns (cpu)")
        } else if ns < 1e6 {
            (1e-3, "µs (cpu)")
        } else if ns < 1e9 {
            (1e-6, "ms (cpu)")
        } else {
            (1e-9, "s (cpu)")
        };
        for v in values {
            *v *= factor;
        }
        unit
    }

    fn scale_throughputs(
        &self,
        _typical: f64,
        _t: &Throughput,
        _values: &mut [f64],
    ) -> &'static str {
        "ns (cpu)"
    }

    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

criterion_group!(
    name = wall_time;
    config = Criterion::default().sample_size(20);
    targets = wall
);
criterion_group!(
    name = cpu_time;
    config = Criterion::default().with_measurement(ThreadCpu).sample_size(20);
    targets = cpu
);
criterion_main!(wall_time, cpu_time);
