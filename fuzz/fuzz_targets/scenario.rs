//! Bytes → text → `Scenario::from_toml` → `drive::registry().build` → a run of at most 5
//! control periods: no panic; an accepted scenario runs (no `SimError`) to finite samples and
//! metrics; every load/build error names `case.toml:LINE:COL` (or toml's "line N, column M").
#![no_main]

use fuzzyc::sim::{self, RunOptions, Scenario};
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fn located(m: &str) -> bool {
    let d = |s: &str| s.bytes().take_while(u8::is_ascii_digit).count();
    m.match_indices("case.toml:").any(|(i, _)| {
        let r = &m[i + 10..];
        let n = d(r);
        n > 0 && r[n..].strip_prefix(':').is_some_and(|r| d(r) > 0)
    }) || m.contains(", column ")
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    // Controller files resolve against examples/drive (so `file = "../../rules/…"` works).
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/drive");
    let mut scenario = match Scenario::from_toml(text, "case", &dir) {
        Ok(s) => s,
        Err(e) => {
            let m = e.in_file(Path::new("case.toml"));
            if std::env::var_os("FUZZ_STRICT_LOCATION").is_some() {
                assert!(located(&m), "load error without a place: {m}");
            }
            return;
        }
    };
    assert!(
        scenario.periods() <= 10_000_000,
        "accepted {} periods",
        scenario.periods()
    );
    let mut controller = match fuzzyc::drive::registry().build(&scenario) {
        Ok(c) => c,
        Err(e) => {
            let m = e.in_file(Path::new("case.toml"));
            if std::env::var_os("FUZZ_STRICT_LOCATION").is_some() {
                assert!(located(&m), "build error without a place: {m}");
            }
            return;
        }
    };
    scenario.run.duration = scenario.run.duration.min(5.0 * scenario.plant.ts);
    let trace = match sim::run(&scenario, controller.as_mut(), RunOptions::default()) {
        Ok(t) => t,
        Err(e) => panic!("an accepted scenario must run: {e}"),
    };
    for s in &trace.samples {
        let v = [
            s.t,
            s.x_ref,
            s.x,
            s.x_meas,
            s.v,
            s.p1,
            s.p2,
            s.spool,
            s.u,
            s.air_mass_kg,
        ];
        assert!(v.iter().all(|x| x.is_finite()), "non-finite sample {s:?}");
    }
    let m = sim::metrics(&trace);
    let v = [
        m.overshoot_m,
        m.steady_state_error_m,
        m.max_tail_error_m,
        m.iae,
        m.peak_speed_mps,
        m.air_mass_kg,
    ];
    assert!(v.iter().all(|x| x.is_finite()), "non-finite metrics {m:?}");
});
