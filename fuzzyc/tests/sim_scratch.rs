use fuzzyc::sim::{self, ControllerRegistry, Method, RunOptions, Scenario};
use std::path::Path;

#[test]
fn scratch() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/sim");
    for name in ["open_loop", "pid_step", "pid_polytropic", "pid_isothermal"] {
        let sc = Scenario::load(&dir.join(format!("{name}.toml"))).unwrap();
        let reg = ControllerRegistry::default();
        let mut c = reg.build(&sc).unwrap();
        let rk = sim::run(&sc, &mut c, RunOptions { method: Some(Method::Rk4{dt:1e-6}), ..Default::default() }).unwrap();
        let rtols: Vec<f64> = std::env::var("RTOLS").unwrap_or("1e-6,5e-7,1e-7,5e-8".into()).split(',').map(|s| s.parse().unwrap()).collect();
        let mut prev: Option<sim::Trace> = None;
        for rtol in rtols {
            let mut c = reg.build(&sc).unwrap();
            let tr = sim::run(&sc, &mut c, RunOptions { method: Some(Method::Ros34pw2{rtol}), ..Default::default() }).unwrap();
            let d = tr.samples.iter().zip(&rk.samples).map(|(a, b)| (a.x - b.x).abs()).fold(0.0, f64::max);
            let dp = prev.as_ref().map(|p| tr.samples.iter().zip(&p.samples).map(|(a, b)| (a.x - b.x).abs()).fold(0.0, f64::max)).unwrap_or(0.0);
            println!("{name:16} rtol={rtol:e} steps={} rej={} evals={} jac={} | vs rk4 {d:.3e} vs prev {dp:.3e}", tr.stats.steps, tr.stats.rejected, tr.stats.rhs_evals, tr.stats.jacobians);
            prev = Some(tr);
        }
    }
}
