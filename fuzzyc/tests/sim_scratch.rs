use fuzzyc::sim::{self, ControllerRegistry, Method, RunOptions, Scenario};
use std::path::Path;

#[test]
fn scratch() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/sim");
    for name in ["open_loop", "pid_step", "pid_polytropic", "pid_isothermal"] {
        let sc = Scenario::load(&dir.join(format!("{name}.toml"))).unwrap();
        let reg = ControllerRegistry::default();
        let mut res = vec![];
        for (rtol, mm) in [(1e-6, Method::Ros34pw2{rtol:1e-6}), (5e-7, Method::Ros34pw2{rtol:5e-7}), (1e-7, Method::Ros34pw2{rtol:1e-7}), (5e-8, Method::Ros34pw2{rtol:5e-8}), (1.0, Method::Rk4{dt:1e-6})] {
            let mut c = reg.build(&sc).unwrap();
            let t0 = std::time::Instant::now();
            let tr = sim::run(&sc, &mut c, RunOptions { method: Some(mm), ..Default::default() }).unwrap();
            let el = t0.elapsed();
            let m = sim::metrics(&tr);
            println!("{name} rtol={rtol:e} {:?} {:?} xend={} {:?}", el, tr.stats, tr.samples.last().unwrap().x, m);
            res.push(tr);
        }
        let best = res.last().unwrap();
        for tr in &res {
            let d = tr.samples.iter().zip(&best.samples).map(|(a, b)| (a.x - b.x).abs()).fold(0.0, f64::max);
            println!("   maxdiff vs tightest: {d:e}");
        }
    }
}
