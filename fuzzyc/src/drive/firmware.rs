//! `fuzzyc firmware`: the hybrid's constants for firmware, as Rust source. The speed observer's
//! gains and the force near field's constants (its flow-function and Stribeck tables included)
//! are what `backend = "fixed"` builds for the scenario, written as exact `from_bits` values,
//! so firmware that includes the file runs the simulated controller's arithmetic.

use super::{DriveParams, Mode, ObserverDesign, fixed, force_params};
use crate::sim::{Scenario, ScenarioError, parse_table};
use fuzzy_runtime::fixed::types::I32F32;
use std::fmt::Write as _;

fn bits(x: I32F32) -> String {
    format!("I32F32::from_bits({}) /* {x} */", x.to_bits())
}

fn list(xs: &[I32F32]) -> String {
    let items: Vec<String> = xs
        .iter()
        .map(|x| format!("I32F32::from_bits({})", x.to_bits()))
        .collect();
    format!("[{}]", items.join(", "))
}

/// The Rust source of the constants of `scenario`'s `kind = "hybrid"` controller.
pub fn constants(scenario: &Scenario) -> Result<String, ScenarioError> {
    let spec = &scenario.controller;
    if spec.kind != "hybrid" {
        return Err(ScenarioError::section(
            "controller",
            &format!(
                "`fuzzyc firmware` writes the constants of kind = \"hybrid\", not `{}`",
                spec.kind
            ),
        ));
    }
    let p: DriveParams = parse_table(&spec.params, "controller")?;
    p.validate(Mode::Hybrid, &spec.params)?;
    let plant = super::controller_plant(&p, &scenario.plant);
    let design = ObserverDesign::new(&p, &plant);
    if p.obs_q > 0.0 {
        design.check(&plant)?;
    }
    let chambers = [
        scenario.initial.p1.unwrap_or(plant.p_atm),
        scenario.initial.p2.unwrap_or(plant.p_atm),
    ];
    let mut out = String::new();
    let w = &mut out;
    let _ = writeln!(
        w,
        "// The hybrid drive law's constants for `{}` (written by `fuzzyc firmware`; do not edit).\n\
         // Exact bits of what `backend = \"fixed\"` runs; the comments give the values.\n",
        scenario.label
    );
    let _ = writeln!(
        w,
        "use fuzzy_runtime::drive::ObserverGains;\nuse fuzzy_runtime::fixed::types::I32F32;\n\
         #[allow(unused_imports)]\nuse fuzzy_runtime::force::{{ChamberConstants, ForceConstants}};\n"
    );
    if p.obs_q > 0.0 {
        let g = fixed::observer_gains(&design)?;
        let _ = writeln!(w, "/// The speed observer (`obs_q`, `obs_mass`).");
        let _ = writeln!(w, "pub const OBSERVER: ObserverGains = ObserverGains {{");
        for (name, v) in [
            ("t", g.t),
            ("t2h", g.t2h),
            ("f_av", g.f_av),
            ("f_aa", g.f_aa),
            ("g_u", g.g_u),
            ("d", g.d),
            ("l_x", g.l_x),
            ("l_v", g.l_v),
            ("l_a", g.l_a),
        ] {
            let _ = writeln!(w, "    {name}: {},", bits(v));
        }
        let _ = writeln!(w, "}};\n");
    }
    let Some(k) = force_params(&p, Mode::Hybrid, &plant, chambers, &design) else {
        let _ = writeln!(
            w,
            "// No force near field: `near = \"valve\"` or a control period above 2 ms."
        );
        return Ok(out);
    };
    let (f, c, p_start) = fixed::force_constants(&k, &plant)?;
    let _ = writeln!(
        w,
        "/// The chambers' pressures when the controller starts, bar (the pre-charge)."
    );
    let _ = writeln!(w, "pub const P_START: [I32F32; 2] = {};\n", list(&p_start));
    let _ = writeln!(
        w,
        "/// The chamber model (`fuzzy_runtime::force::ChamberModel`)."
    );
    let _ = writeln!(
        w,
        "pub const CHAMBERS: ChamberConstants = ChamberConstants {{"
    );
    let _ = writeln!(w, "    steps: {},", c.steps);
    for (name, v) in [
        ("inv_steps", c.inv_steps),
        ("h", c.h),
        ("h_over_tau", c.h_over_tau),
        ("dz", c.dz),
        ("inv_open", c.inv_open),
        ("area", c.area),
    ] {
        let _ = writeln!(w, "    {name}: {},", bits(v));
    }
    let _ = writeln!(w, "    v0: {},", list(&c.v0));
    for (name, v) in [
        ("stroke", c.stroke),
        ("p_supply", c.p_supply),
        ("p_exhaust", c.p_exhaust),
        ("t_supply", c.t_supply),
        ("inv_sqrt_t_supply", c.inv_sqrt_t_supply),
        ("flow_gain", c.flow_gain),
    ] {
        let _ = writeln!(w, "    {name}: {},", bits(v));
    }
    let _ = writeln!(w, "    flow: {},", list(&c.flow));
    for (name, v) in [
        ("flow_scale", c.flow_scale),
        ("one_minus_r_lam", c.one_minus_r_lam),
        ("lam_slope", c.lam_slope),
        ("c_flow", c.c_flow),
        ("k", c.k),
        ("c_heat", c.c_heat),
    ] {
        let _ = writeln!(w, "    {name}: {},", bits(v));
    }
    let _ = writeln!(w, "    heat: {},", list(&c.heat));
    for (name, v) in [("c_temp", c.c_temp), ("force_per_bar", c.force_per_bar)] {
        let _ = writeln!(w, "    {name}: {},", bits(v));
    }
    let _ = writeln!(w, "}};\n");
    let _ = writeln!(
        w,
        "/// The motion model, payload fit and force law (`fuzzy_runtime::force::ForceField`)."
    );
    let _ = writeln!(w, "pub const FORCE: ForceConstants = ForceConstants {{");
    let _ = writeln!(w, "    ts: {},", bits(f.ts));
    let _ = writeln!(w, "    steps: {},", f.steps);
    for (name, v) in [
        ("h", f.h),
        ("f_static", f.f_static),
        ("f_coulomb", f.f_coulomb),
        ("f_stribeck", f.f_stribeck),
        ("stribeck_scale", f.stribeck_scale),
    ] {
        let _ = writeln!(w, "    {name}: {},", bits(v));
    }
    let _ = writeln!(w, "    stribeck: {},", list(&f.stribeck));
    for (name, v) in [("b_viscous", f.b_viscous), ("l_x", f.l_x), ("l_v", f.l_v)] {
        let _ = writeln!(w, "    {name}: {},", bits(v));
    }
    let _ = writeln!(w, "    n_avg: {},", f.n_avg);
    for (name, v) in [
        ("inv_n_avg", f.inv_n_avg),
        ("lag", f.lag),
        ("mass", f.mass),
        ("mass_min", f.mass_min),
        ("mass_max", f.mass_max),
    ] {
        let _ = writeln!(w, "    {name}: {},", bits(v));
    }
    let _ = writeln!(w, "    mass_window: {},", f.mass_window);
    for (name, v) in [
        ("load_band", f.load_band),
        ("load_max", f.load_max),
        ("f_scale", f.f_scale),
        ("force_gain", f.force_gain),
        ("force_step", f.force_step),
    ] {
        let _ = writeln!(w, "    {name}: {},", bits(v));
    }
    let _ = writeln!(
        w,
        "    hold: fuzzy_runtime::fixed::types::I16F16::from_bits({}),",
        f.hold.to_bits()
    );
    for (name, v) in [
        ("hold_force", f.hold_force),
        ("stick_speed", f.stick_speed),
        ("sure_speed", f.sure_speed),
    ] {
        let _ = writeln!(w, "    {name}: {},", bits(v));
    }
    let _ = writeln!(w, "    patience: {},", f.patience);
    let _ = writeln!(w, "}};");
    Ok(out)
}
