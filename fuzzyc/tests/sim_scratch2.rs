use fuzzyc::sim::{self, ControllerRegistry, RunOptions, Scenario};
use std::path::Path;
#[test]
fn scratch2() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/sim");
    let base = std::fs::read_to_string(dir.join("open_loop.toml")).unwrap();
    for d in [0.1, 0.2, 0.3, 0.35, 0.4, 0.45, 0.5, 0.6] {
        let txt = base.replace("duration = 0.6", &format!("duration = {d}"));
        let sc = Scenario::from_toml(&txt, "x", &dir).unwrap();
        let mut c = ControllerRegistry::default().build(&sc).unwrap();
        let tr = sim::run(&sc, &mut c, RunOptions::default()).unwrap();
        let l = tr.samples.last().unwrap();
        println!("d={d} steps={} rej={} x={} v={} p1={} p2={} ", tr.stats.steps, tr.stats.rejected, l.x, l.v, l.p1, l.p2);
    }
}
