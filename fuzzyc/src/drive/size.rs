//! The similarity rule: the `[controller]` defaults that are properties of the drive, derived
//! from the controller's drive model.
//!
//! The hybrid's defaults were tuned on the DGPL-25-500 with its MPYE valve (the nominal model,
//! `examples/drive/nominal_model.toml`). Some of them are numbers of that drive — forces in N,
//! masses in kg, speeds and accelerations — and fit a 40 mm bore or a 1400 l/min valve no
//! better than they fit a truck. Each such default is
//!
//! ```text
//! value = nominal value × (the model's quantity / the nominal model's quantity)
//! ```
//!
//! for the one quantity of the drive it is a multiple of ([`Ratios`]); on the nominal model
//! every ratio is exactly 1 (the same computation on the same numbers, `x / x`), so every
//! derived value is today's default bit for bit. A key the scenario gives in `[controller]`
//! is used as given ([`DriveParams::of_model`]).
//!
//! What is not scaled, and why:
//! * the task's lengths (`threshold`, `e_scale`, `force_e_scale`, `hold`, `release`, `snap`,
//!   `force_hold`, `force_release`) and the near field's speeds (`de_scale`,
//!   `force_de_scale`, `hold_speed`, `restart_speed`): they are set by the tolerances of the
//!   bar (0.5 mm, ±2 mm) and the sensor's noise (0.5 mm behind the 8-sample filter), not by
//!   the drive; the regulator's universes are placed on them;
//! * the card's and the filter's counts and times (`rate_window`, `avg_window`,
//!   `sensor_window`, `mass_window`, `release_guard`, `force_stall`, `force_patience`) and the
//!   dimensionless shape of the law (`u_scale`, `brake_ratio`, `decay`, `Ki`, `i_lim`, `Kiv`,
//!   `dz_eps`, `schedule_floor`, `far_schedule`, `hold_u`, `motion_lx`, `motion_lv`,
//!   `obs_near`, `gain_schedule`);
//! * `k_pos` (1/s): the braking curve's linear part meets its parabola at `2·a_brake/k_pos²`
//!   = 6 mm, inside `threshold`, so it is only reached in the near field, where the curve is
//!   not used; it would matter only above `a_brake` = 75 m/s²;
//! * `a_min`, `obs_mass` and `obs_q`: measured worse scaled, see [`scale`]'s comments;
//! * `threshold`'s far field hand-over and the law's built-in lengths (the supervisor's bands)
//!   are the task's.
//!
//! The counts quoted below are from `scripts/sizes.py` (each drive with the true drive as its
//! model, 28 moves in both backends) over three seeded samples of 20 random drives (bore
//! 18–40 mm, stroke 250–1000 mm, valve ∝ bore², 0.5–5 kg): 1 463 of 1 680 runs met the bar
//! with every key nominal, 1 525 with this rule.

use super::{DriveParams, LinearDrive};
use crate::sim::PlantParams;

/// The quantities of a drive model that drive-dependent defaults scale with, each as the
/// model's value over the nominal model's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ratios {
    /// The piston's force at full supply, `A·(p_s − p_atm)` (bore², supply pressure).
    pub force: f64,
    /// The breakaway friction `F_s`.
    pub friction: f64,
    /// The moving mass `m`.
    pub mass: f64,
    /// The acceleration at full force, `A·(p_s − p_atm) / m`.
    pub accel: f64,
    /// The speed per unit valve opening, `b / k_air` of the observer's linear model: the
    /// valve's flow over the piston's area (the chambers' volume cancels).
    pub speed: f64,
    /// The flow gain `b`, the pneumatic force's rate per unit valve opening (valve area over
    /// the chambers' volume at mid stroke, times the piston's area).
    pub flow_gain: f64,
    /// The valve's dead zone `dz`.
    pub dead_zone: f64,
}

/// The model's quantities, in the order of [`Ratios`]' fields.
fn quantities(m: &PlantParams) -> [f64; 7] {
    let area = std::f64::consts::PI * m.d * m.d / 4.0;
    let force = area * (m.p_s - m.p_atm);
    let lin = LinearDrive::of(m);
    [
        force,
        m.f_s,
        m.m,
        force / m.m,
        lin.b / lin.k_air,
        lin.b,
        m.dz,
    ]
}

impl Ratios {
    /// The ratios of `model` to the nominal model (all exactly 1 on the nominal model).
    pub fn of(model: &PlantParams) -> Self {
        let nominal = super::model::DriveModel::nominal();
        let n = quantities(nominal.params());
        let q = quantities(model);
        let r: [f64; 7] = std::array::from_fn(|i| q[i] / n[i]);
        Self {
            force: r[0],
            friction: r[1],
            mass: r[2],
            accel: r[3],
            speed: r[4],
            flow_gain: r[5],
            dead_zone: r[6],
        }
    }
}

/// The `[controller]` keys derived from the drive model, with the quantity each scales with
/// (docs/drive.md, *The controller's keys on other drives*).
pub const DERIVED_KEYS: [(&str, &str); 14] = [
    ("f_scale", "friction"),
    ("hold_force", "friction"),
    ("load_band", "friction"),
    ("force_rate", "friction"),
    ("force_mass", "mass"),
    ("mass_min", "mass"),
    ("mass_max", "mass"),
    ("a_brake", "accel"),
    ("v_max", "speed"),
    ("Kv", "1 / speed"),
    ("Ka", "1 / speed"),
    ("force_gain", "1 / flow_gain"),
    ("dz_comp", "dead_zone"),
    ("obs_mass", "none: clamped into [mass_min, mass_max]"),
];

/// The bound of the force near field's load estimate on the nominal model, N: a third of the
/// piston's force at full supply. Not a key; it scales with [`Ratios::force`].
pub(crate) const LOAD_MAX: f64 = 100.0;

/// Sets every derived key of `p` for which `derive(key)` holds (a key the scenario did not
/// give) to its nominal default times its ratio ([`DERIVED_KEYS`]).
pub(crate) fn scale(p: &mut DriveParams, r: &Ratios, derive: impl Fn(&str) -> bool) {
    let n = DriveParams::default();
    macro_rules! rule {
        ($key:literal, $field:ident, $value:expr) => {
            if derive($key) {
                p.$field = $value;
            }
        };
    }
    // The force near field's forces are all measured against friction, because the last
    // millimetre is decided at breakaway: the demand per unit of the regulator's output (the
    // regulator's full output is 17.5 × F_s), the hold's residual force (0.6 × F_s, "well
    // inside static friction"), the fitted load taken for the friction model's error
    // (0.2 × F_s), the ramp to breakaway while the carriage sticks (F_s in 40 ms). Scaled with
    // the piston's force `A·(p_s − p_atm)` instead, `f_scale` cost 35 of the 1 680 runs of
    // `scripts/sizes.py`'s random drives (seeds 2026, 7, 99), with the model's mass 56.
    rule!("f_scale", f_scale, n.f_scale * r.friction);
    rule!("hold_force", hold_force, n.hold_force * r.friction);
    rule!("load_band", load_band, n.load_band * r.friction);
    rule!("force_rate", force_rate, n.force_rate * r.friction);
    // The payload fit's bounds and its starting guess are multiples of the model's moving
    // mass (1/3, 20/3 and 2/3 of it): the fit looks for the carriage near the model's.
    rule!("force_mass", force_mass, n.force_mass * r.mass);
    rule!("mass_min", mass_min, n.mass_min * r.mass);
    rule!("mass_max", mass_max, n.mass_max * r.mass);
    // The highest braking deceleration: the drive's force over its mass. (`a_min`, the
    // floor of the payload adaptation, is the task's: the softest braking that still settles
    // within the bar's 0.5–0.8 s. Scaled with `accel` too, it cost 46 of the 1 680 runs.)
    rule!("a_brake", a_brake, n.a_brake * r.accel);
    // The top speed follows the valve's flow over the piston's area; the velocity loop's
    // gains (command per m/s, per m/s²) its inverse, so the loop's gain in speed and its lead
    // `Ka/Kv` (11 ms) are the nominal ones.
    rule!("v_max", v_max, n.v_max * r.speed);
    rule!("Kv", kv, n.kv / r.speed);
    rule!("Ka", ka, n.ka / r.speed);
    // The inner force loop (command per newton of force error) closes through the flow
    // gain, so its bandwidth stays the nominal 2 ms.
    rule!("force_gain", force_gain, n.force_gain / r.flow_gain);
    // The dead-zone inverse: 0.975 × the model's dead zone. With the scalings above this
    // helps (kept at 0.039: the identify example 19 instead of 23 of 28, 6 fewer of the 1 680);
    // alone, with the other keys nominal, it hurt (23 → 18 of 28, docs/identify.md).
    rule!("dz_comp", dz_comp, n.dz_comp * r.dead_zone);
    // The observer's payload is part of its filter design with `obs_q` (the bandwidth), not
    // the carriage's (2.5 kg for the nominal model's 1.5 kg and the bar's 1–4 kg): it is not
    // scaled (scaled with the mass it cost 30 of the 1 680 runs, with `obs_q` ∝ (b/m)² as
    // well 26), only kept inside the payload fit's bounds.
    rule!(
        "obs_mass",
        obs_mass,
        p.obs_mass.clamp(p.mass_min, p.mass_max.max(p.mass_min))
    );
}

/// The force near field's load bound for the model of `r`, N.
pub(crate) fn load_max(r: &Ratios) -> f64 {
    LOAD_MAX * r.force
}
