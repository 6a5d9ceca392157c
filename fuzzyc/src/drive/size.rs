//! The similarity rule: the `[controller]` defaults that are properties of the drive, derived
//! from the controller's drive model.
//!
//! The hybrid's defaults were tuned on the DGPL-25-500 with its MPYE valve (the nominal model,
//! `examples/drive/nominal_model.toml`). Some of them are numbers of that drive — forces in N,
//! masses in kg, speeds and accelerations — that do not fit an 18 or 40 mm bore, a
//! 1000 mm stroke or a 1400 l/min valve. Each such default is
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
//!   `force_de_scale`, `hold_speed`, `restart_speed`, `trust_speed`, `reversal_speed`): they
//!   are set by the tolerances of the bar (0.5 mm, ±2 mm) and the sensor's noise (0.5 mm
//!   behind the 8-sample filter), not by the drive; the regulator's universes are placed on
//!   them;
//! * the card's and the filter's counts and times (`rate_window`, `avg_window`,
//!   `sensor_window`, `mass_window`, `release_guard`, `force_stall`, `force_patience`,
//!   `reversal_pause`) and the dimensionless shape of the law (`u_scale`, `brake_ratio`, `decay`, `Ki`, `fallback_ki`,
//!   `i_lim`, `Kiv`, `dz_eps`, `schedule_floor`, `far_schedule`, `hold_u`, `motion_lx`,
//!   `motion_lv`, `obs_near`, `gain_schedule`, `trust_ratio`);
//! * `k_pos` (1/s): the braking curve's linear part meets its parabola at `2·a_brake/k_pos²`
//!   = 6 mm on the nominal model, inside `threshold`, where the curve is not used. On a model
//!   whose derived `a_brake` exceeds 75 m/s² (a light carriage on a large bore) it reaches into
//!   the far field and softens the last approach; kept nominal (`k_pos ∝ √a_brake` would keep
//!   the 6 mm, not measured);
//! * `a_min`, `obs_mass` and `obs_q`: measured worse scaled, see [`scale`]'s comments;
//! * the law's built-in lengths (the supervisor's bands) are the task's too.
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
    // (`max`/`min`, not `clamp`: a NaN bound given in `[controller]` is for `validate` to
    // name, not a panic here.)
    rule!(
        "obs_mass",
        obs_mass,
        p.obs_mass.max(p.mass_min).min(p.mass_max)
    );
}

/// The force near field's load bound for the model of `r`, N.
pub(crate) fn load_max(r: &Ratios) -> f64 {
    LOAD_MAX * r.force
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::drive::model::DriveModel;

    /// The identify example's drive (examples/identify/plan_run.toml): 40 mm bore, 1000 mm
    /// stroke, 1400 l/min valve, 5.5 bar gauge, 3.2 kg, F_s = 32 N.
    fn forty_mm() -> PlantParams {
        PlantParams {
            d: 0.04,
            l: 1.0,
            v01: 3.0e-5,
            v02: 3.6e-5,
            m: 3.2,
            f_s: 32.0,
            f_c: 22.0,
            v_s: 0.015,
            b_v: 60.0,
            a_valve: 2.3e-5,
            k_conn: 0.55,
            dz: 0.05,
            tau_v: 2.0e-3,
            p_s: 6.513e5,
            ..DriveModel::nominal().params().clone()
        }
    }

    /// On the nominal model every derived default is the documented nominal number, bit for
    /// bit (docs/drive.md; `docs/bar.csv` and `docs/robust.csv` depend on it).
    #[test]
    fn the_nominal_models_defaults_are_the_documented_numbers() {
        let nominal = DriveModel::nominal();
        let r = Ratios::of(nominal.params());
        for v in [
            r.force,
            r.friction,
            r.mass,
            r.accel,
            r.speed,
            r.flow_gain,
            r.dead_zone,
        ] {
            assert_eq!(v, 1.0);
        }
        let p = DriveParams::for_model(nominal.params());
        assert_eq!(p, DriveParams::default());
        // Spelled out, so a changed default is a deliberate edit of this list and the docs.
        let documented = [
            ("f_scale", p.f_scale, 350.0f64),
            ("hold_force", p.hold_force, 12.0),
            ("load_band", p.load_band, 4.0),
            ("force_rate", p.force_rate, 15000.0),
            ("force_mass", p.force_mass, 1.0),
            ("mass_min", p.mass_min, 0.5),
            ("mass_max", p.mass_max, 10.0),
            ("a_brake", p.a_brake, 30.0),
            ("v_max", p.v_max, 4.0),
            ("Kv", p.kv, 0.35),
            ("Ka", p.ka, 0.004),
            ("force_gain", p.force_gain, 0.06),
            ("dz_comp", p.dz_comp, 0.039),
            ("obs_mass", p.obs_mass, 2.5),
        ];
        assert_eq!(documented.len(), DERIVED_KEYS.len());
        for ((key, got, want), (derived, _)) in documented.iter().zip(DERIVED_KEYS) {
            assert_eq!(key, &derived);
            assert_eq!(got.to_bits(), want.to_bits(), "{key}");
        }
        assert_eq!(load_max(&r).to_bits(), 100.0f64.to_bits());
        // The card does not enter the rule: another period and filter, the same defaults.
        let card = nominal.for_card(2e-3, 8);
        assert_eq!(DriveParams::for_model(&card), DriveParams::default());
    }

    /// A 40 mm model: the force near field's forces scale with its breakaway friction, the
    /// masses with its mass, the braking with force over mass, the velocity loop with the
    /// valve's flow over the piston's area; each ratio recomputed here from its formula.
    #[test]
    fn a_40_mm_model_scales_each_key_by_its_ratio() {
        let m = forty_mm();
        let n = DriveModel::nominal().params().clone();
        let p = DriveParams::for_model(&m);
        let d = DriveParams::default();
        let close = |key: &str, got: f64, want: f64| {
            assert!(
                ((got - want) / want).abs() < 1e-12,
                "{key}: {got} vs {want}"
            );
        };
        let friction = 32.0 / 20.0;
        close("f_scale", p.f_scale, 350.0 * friction);
        close("hold_force", p.hold_force, 12.0 * friction);
        close("load_band", p.load_band, 4.0 * friction);
        close("force_rate", p.force_rate, 15000.0 * friction);
        let mass = 3.2 / 1.5;
        close("force_mass", p.force_mass, 1.0 * mass);
        close("mass_min", p.mass_min, 0.5 * mass);
        close("mass_max", p.mass_max, 10.0 * mass);
        // Piston force at full supply: bore² × gauge supply.
        let force = (0.04f64 / 0.025).powi(2) * (6.513e5 - 1.013e5) / (7.013e5 - 1.013e5);
        close("load_max", load_max(&Ratios::of(&m)), 100.0 * force);
        close("a_brake", p.a_brake, 30.0 * force / mass);
        // Speed per unit opening: effective valve area × (p_s + p0)/p0 over the piston's area.
        let speed_of = |q: &PlantParams| {
            let p0 = 0.5 * (q.p_s + q.p_atm);
            q.k_conn * q.a_valve * (q.p_s + p0) / p0 / (q.d * q.d)
        };
        let speed = speed_of(&m) / speed_of(&n);
        close("v_max", p.v_max, 4.0 * speed);
        close("Kv", p.kv, 0.35 / speed);
        close("Ka", p.ka, 0.004 / speed);
        // Flow gain: piston area × effective valve area × (p_s + p0) over the mid-stroke volume.
        let gain_of = |q: &PlantParams| {
            let p0 = 0.5 * (q.p_s + q.p_atm);
            let a = q.d * q.d;
            let vol = q.v01.max(q.v02) + std::f64::consts::PI * a / 4.0 * q.l / 2.0;
            a * q.k_conn * q.a_valve * (q.p_s + p0) / vol
        };
        close("force_gain", p.force_gain, 0.06 * gain_of(&n) / gain_of(&m));
        close("dz_comp", p.dz_comp, 0.039 * 0.05 / 0.04);
        // The observer's payload and everything not derived stay nominal.
        assert_eq!(p.obs_mass, 2.5);
        let derived: Vec<&str> = DERIVED_KEYS.iter().map(|(k, _)| *k).collect();
        let untouched = DriveParams {
            f_scale: d.f_scale,
            hold_force: d.hold_force,
            load_band: d.load_band,
            force_rate: d.force_rate,
            force_mass: d.force_mass,
            mass_min: d.mass_min,
            mass_max: d.mass_max,
            a_brake: d.a_brake,
            v_max: d.v_max,
            kv: d.kv,
            ka: d.ka,
            force_gain: d.force_gain,
            dz_comp: d.dz_comp,
            ..p.clone()
        };
        assert_eq!(untouched, d, "only {derived:?} may change");
    }

    /// A key the scenario gives is used as given; the others are derived.
    #[test]
    fn an_explicit_key_overrides_the_derived_value() {
        let m = forty_mm();
        let table: toml::Table = "f_scale = 300.0\nKv = 0.5\n".parse().unwrap();
        let p = DriveParams::of_model(&table, &m).unwrap();
        let derived = DriveParams::for_model(&m);
        assert_eq!(p.f_scale, 300.0);
        assert_eq!(p.kv, 0.5);
        assert_eq!(p.ka, derived.ka);
        assert_eq!(p.hold_force, derived.hold_force);
        assert_ne!(p.hold_force, DriveParams::default().hold_force);
    }

    /// A light carriage's model: the payload bounds follow it, and the observer's 2.5 kg is
    /// brought inside them rather than refused.
    #[test]
    fn a_light_model_keeps_the_observers_mass_inside_the_bounds() {
        let m = PlantParams {
            m: 0.3,
            ..DriveModel::nominal().params().clone()
        };
        let p = DriveParams::for_model(&m);
        assert!((p.mass_max - 2.0).abs() < 1e-12, "{}", p.mass_max);
        assert_eq!(p.obs_mass, p.mass_max);
        p.validate(super::super::Mode::Hybrid, &toml::Table::new())
            .unwrap();
    }
}
