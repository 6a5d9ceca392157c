//! `fuzzyc firmware`: the hybrid's constants for firmware, as Rust source. One
//! [`DriveConstants`] (the law's own constants, the speed observer's gains, the force near
//! field's constants with its flow-function and Stribeck tables, the near and far fields')
//! that [`super::fixed::drive_constants`] derives for the scenario, written as exact
//! `from_bits` values, so firmware that instantiates `fuzzy_runtime::law::FixedLaw` with it
//! runs the simulated `backend = "fixed"` controller's arithmetic.

use super::{DriveParams, Mode, ObserverDesign, fixed};
use crate::sim::{Card, Scenario, ScenarioError};
use fuzzy_runtime::PidGains;
use fuzzy_runtime::drive::{BrakingCurve, ObserverGains};
use fuzzy_runtime::fixed::types::{I16F16, I32F32};
use fuzzy_runtime::force::{ChamberConstants, ForceConstants};
use fuzzy_runtime::law::{DriveConstants, LawConstants, NearConstants};
use proc_macro2::{Literal, TokenStream};
use quote::quote;

/// A constant as the tokens of its Rust expression.
trait Emit {
    fn emit(&self) -> TokenStream;
}

/// A signed integer literal (a negative one as a negation, the form Rust source writes).
fn signed(v: i64) -> TokenStream {
    let abs = Literal::u64_unsuffixed(v.unsigned_abs());
    if v < 0 { quote!(-#abs) } else { quote!(#abs) }
}

impl Emit for I32F32 {
    fn emit(&self) -> TokenStream {
        let bits = signed(self.to_bits());
        quote!(I32F32::from_bits(#bits))
    }
}

impl Emit for I16F16 {
    fn emit(&self) -> TokenStream {
        let bits = signed(i64::from(self.to_bits()));
        quote!(I16F16::from_bits(#bits))
    }
}

macro_rules! emit_unsigned {
    ($($t:ty),*) => {$(
        impl Emit for $t {
            fn emit(&self) -> TokenStream {
                let v = Literal::u64_unsuffixed(u64::from(*self));
                quote!(#v)
            }
        }
    )*};
}
emit_unsigned!(u8, u16, u32);

impl Emit for bool {
    fn emit(&self) -> TokenStream {
        quote!(#self)
    }
}

impl<T: Emit, const N: usize> Emit for [T; N] {
    fn emit(&self) -> TokenStream {
        let items = self.iter().map(Emit::emit);
        quote!([#(#items),*])
    }
}

/// `Name { field: value, … }` of the listed fields of `$s`.
macro_rules! emit_struct {
    ($name:ident, $s:expr; $($f:ident),* $(,)?) => {{
        let s = $s;
        $(let $f = s.$f.emit();)*
        quote!($name { $($f: #$f),* })
    }};
}

impl Emit for ObserverGains {
    fn emit(&self) -> TokenStream {
        emit_struct!(ObserverGains, self; t, t2h, f_av, f_aa, g_u, d, l_x, l_v, l_a)
    }
}

impl Emit for ChamberConstants {
    fn emit(&self) -> TokenStream {
        emit_struct!(ChamberConstants, self; steps, inv_steps, h, h_over_tau, dz, inv_open, area,
            v0, stroke, p_supply, p_exhaust, t_supply, inv_sqrt_t_supply, flow_gain, flow,
            flow_scale, one_minus_r_lam, lam_slope, leak, energy, c_flow, c_out, k, c_heat, heat, c_temp,
            force_per_bar)
    }
}

impl Emit for ForceConstants {
    fn emit(&self) -> TokenStream {
        emit_struct!(ForceConstants, self; ts, steps, h, f_static, f_coulomb, f_stribeck,
            stribeck_scale, stribeck, b_viscous, l_x, l_v, n_avg, inv_n_avg, lag, mass, mass_min,
            mass_max, mass_window, load_band, load_max, load, f_scale, inv_model_mass, force_gain,
            force_step, hold, hold_force, hold_u, release, stall_band, stall, stick_speed,
            patience, sure_speed, trust_speed, trust_ratio)
    }
}

impl Emit for LawConstants<I16F16> {
    fn emit(&self) -> TokenStream {
        emit_struct!(LawConstants, self; hybrid, obs_near, rate_window, inv_e_scale, rate_gain,
            inv_window_ts, inv_de_scale, force_inv_e_scale, u_scale, schedule_floor, threshold,
            restart_speed, ka_over_kv, dz_comp, inv_dz_eps, new_target, near_band, stroke, stop_band,
            shape_max, shape_gain, shape_speed, shape_accel_ts, ts, shape_lead, shape_gap, shape_breakaway, shape_snap, force_inv_de_scale,
            reversal_pause, reversal_speed)
    }
}

impl Emit for NearConstants {
    fn emit(&self) -> TokenStream {
        emit_struct!(NearConstants, self; ki_ts, fallback_ki_ts, i_lim, hold, release, hold_speed,
            release_guard)
    }
}

impl Emit for BrakingCurve {
    fn emit(&self) -> TokenStream {
        emit_struct!(BrakingCurve, self; v_max, two_a, k_pos)
    }
}

impl Emit for PidGains {
    fn emit(&self) -> TokenStream {
        emit_struct!(PidGains, self; kp, ki_ts, kd_over_ts, out_min, out_max)
    }
}

/// The constants of `scenario`'s `kind = "hybrid"` controller, checked like the simulator's.
fn scenario_constants(scenario: &Scenario) -> Result<(DriveParams, DriveConstants), ScenarioError> {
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
    let model = super::model::DriveModel::of_controller(&spec.params, &scenario.base_dir)?;
    let p = DriveParams::of_model(&spec.params, model.params())?;
    p.validate(Mode::Hybrid, &spec.params)?;
    let plant = super::controller_plant(&p, &model, Card::of(&scenario.plant));
    if p.obs_q > 0.0 {
        ObserverDesign::new(&p, &plant).check(&plant)?;
    }
    let chambers = [scenario.initial.p1, scenario.initial.p2].map(|p| p.unwrap_or(plant.p_atm));
    let k = fixed::drive_constants(&p, Mode::Hybrid, &plant, chambers)?;
    Ok((p, k))
}

/// The Rust source of the constants of `scenario`'s `kind = "hybrid"` controller.
pub fn constants(scenario: &Scenario) -> Result<String, ScenarioError> {
    let (p, k) = scenario_constants(scenario)?;
    let window = Literal::usize_unsuffixed(p.rate_window as usize);
    let mut items = vec![quote! {
        #[allow(unused_imports)]
        use fuzzy_runtime::drive::{BrakingCurve, ObserverGains};
        use fuzzy_runtime::fixed::types::{I16F16, I32F32};
        #[allow(unused_imports)]
        use fuzzy_runtime::force::{ChamberConstants, ForceConstants};
        use fuzzy_runtime::law::{DriveConstants, ForceSetup, LawConstants, NearConstants};
        use fuzzy_runtime::PidGains;
        /// The rate window (`rate_window`, periods): the capacity to give `FixedLaw`.
        pub const RATE_WINDOW: usize = #window;
    }];
    let observer = match &k.observer {
        Some(g) => {
            let g = g.emit();
            items.push(quote! {
                /// The speed observer (`obs_q`, `obs_mass`).
                pub const OBSERVER: ObserverGains = #g;
            });
            quote!(Some(OBSERVER))
        }
        None => quote!(None),
    };
    let force = match &k.force {
        Some(f) => {
            let (p_start, chambers, force) = (f.p_start.emit(), f.chambers.emit(), f.force.emit());
            let inv_de_scale = f.inv_de_scale.emit();
            items.push(quote! {
                /// The chambers' pressures when the controller starts, bar (the pre-charge).
                pub const P_START: [I32F32; 2] = #p_start;
                /// The chamber model (`fuzzy_runtime::force::ChamberModel`).
                pub const CHAMBERS: ChamberConstants = #chambers;
                /// The motion model, payload fit and force law (`fuzzy_runtime::force::ForceField`).
                pub const FORCE: ForceConstants = #force;
            });
            quote!(Some(ForceSetup {
                force: FORCE,
                chambers: CHAMBERS,
                p_start: P_START,
                inv_de_scale: #inv_de_scale,
            }))
        }
        None => quote!(None),
    };
    let force_doc = if k.force.is_some() {
        " The force near field is the regulator's."
    } else {
        " No force near field: `near = \"valve\"` or a control period above 2 ms."
    };
    let (law, near, curve, pid) = (k.law.emit(), k.near.emit(), k.curve.emit(), k.pid.emit());
    let (avg_window, snap, brake, decay) = (
        k.avg_window.emit(),
        k.snap.emit(),
        k.brake.emit(),
        k.decay.emit(),
    );
    items.push(quote! {
        /// The whole law's constants (`fuzzy_runtime::law::FixedLaw::fixed`).
        #[doc = #force_doc]
        pub const DRIVE: DriveConstants = DriveConstants {
            law: #law,
            observer: #observer,
            force: #force,
            near: #near,
            avg_window: #avg_window,
            snap: #snap,
            curve: #curve,
            brake: #brake,
            pid: #pid,
            decay: #decay,
        };
    });
    let header = format!(
        "The hybrid drive law's constants for `{}` (written by `fuzzyc firmware`; do not edit).\n\
         Exact bits of what `backend = \"fixed\"` runs.",
        scenario.label
    );
    Ok(crate::back::rust::to_source(quote!(#(#items)*), &header))
}
