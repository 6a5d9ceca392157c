// The hybrid drive law's constants for `bar` (written by `fuzzyc firmware`; do not edit).
// Exact bits of what `backend = "fixed"` runs; the comments give the values.

use fuzzy_runtime::drive::ObserverGains;
use fuzzy_runtime::fixed::types::I32F32;
#[allow(unused_imports)]
use fuzzy_runtime::force::{ChamberConstants, ForceConstants};

/// The speed observer (`obs_q`, `obs_mass`).
pub const OBSERVER: ObserverGains = ObserverGains {
    t: I32F32::from_bits(4294967) /* 0.001 */,
    t2h: I32F32::from_bits(2147) /* 0.0000005 */,
    f_av: I32F32::from_bits(-3504737516) /* -0.8160102917 */,
    f_aa: I32F32::from_bits(-68719477) /* -0.016 */,
    g_u: I32F32::from_bits(13593821844) /* 3.1650582897 */,
    d: I32F32::from_bits(15032386) /* 0.0035 */,
    l_x: I32F32::from_bits(2463316157) /* 0.5735354864 */,
    l_v: I32F32::from_bits(317434946588) /* 73.9085829323 */,
    l_a: I32F32::from_bits(17670871419905) /* 4114.3203666213 */,
};

/// The chambers' pressures when the controller starts, bar (the pre-charge).
pub const P_START: [I32F32; 2] = [I32F32::from_bits(17179869184), I32F32::from_bits(17179869184)];

/// The chamber model (`fuzzy_runtime::force::ChamberModel`).
pub const CHAMBERS: ChamberConstants = ChamberConstants {
    steps: 8,
    inv_steps: I32F32::from_bits(536870912) /* 0.125 */,
    h: I32F32::from_bits(536871) /* 0.000125 */,
    h_over_tau: I32F32::from_bits(337325943) /* 0.0785398164 */,
    dz: I32F32::from_bits(171798692) /* 0.04 */,
    inv_open: I32F32::from_bits(4473924267) /* 1.0416666667 */,
    area: I32F32::from_bits(2108287141332) /* 490.8738521235 */,
    v0: [I32F32::from_bits(42949672960), I32F32::from_bits(42949672960)],
    stroke: I32F32::from_bits(2147483648) /* 0.5 */,
    p_supply: I32F32::from_bits(30120605647) /* 7.013 */,
    p_exhaust: I32F32::from_bits(4350801871) /* 1.013 */,
    t_supply: I32F32::from_bits(1259069662822) /* 293.15 */,
    inv_sqrt_t_supply: I32F32::from_bits(250850466) /* 0.0584056755 */,
    flow_gain: I32F32::from_bits(121135143379205) /* 28203.973402084 */,
    flow: [I32F32::from_bits(0), I32F32::from_bits(129152996), I32F32::from_bits(380405501), I32F32::from_bits(569902339), I32F32::from_bits(758550121), I32F32::from_bits(946062542), I32F32::from_bits(1132150437), I32F32::from_bits(1316521017), I32F32::from_bits(1498877070), I32F32::from_bits(1678916109), I32F32::from_bits(1856329480), I32F32::from_bits(2030801390), I32F32::from_bits(2202007869), I32F32::from_bits(2369615634), I32F32::from_bits(2533280844), I32F32::from_bits(2692647736), I32F32::from_bits(2847347093), I32F32::from_bits(2996994552), I32F32::from_bits(3141188688), I32F32::from_bits(3279508851), I32F32::from_bits(3411512702), I32F32::from_bits(3536733388), I32F32::from_bits(3654676287), I32F32::from_bits(3764815221), I32F32::from_bits(3866588025), I32F32::from_bits(3959391332), I32F32::from_bits(4042574363), I32F32::from_bits(4115431493), I32F32::from_bits(4177193251), I32F32::from_bits(4227015324), I32F32::from_bits(4263964966), I32F32::from_bits(4287004006), I32F32::from_bits(4294967296)],
    flow_scale: I32F32::from_bits(200109873569) /* 46.5917106646 */,
    one_minus_r_lam: I32F32::from_bits(4294967) /* 0.001 */,
    lam_slope: I32F32::from_bits(280363709106) /* 65.2772628483 */,
    c_flow: I32F32::from_bits(17257179) /* 0.004018 */,
    k: I32F32::from_bits(6012954214) /* 1.4 */,
    c_heat: I32F32::from_bits(17179869184) /* 4 */,
    heat: [I32F32::from_bits(126497228), I32F32::from_bits(20615843)],
    c_temp: I32F32::from_bits(1496504284321) /* 348.4320557492 */,
    force_per_bar: I32F32::from_bits(210828714133) /* 49.0873852123 */,
};

/// The motion model, payload fit and force law (`fuzzy_runtime::force::ForceField`).
pub const FORCE: ForceConstants = ForceConstants {
    ts: I32F32::from_bits(4294967) /* 0.001 */,
    steps: 4,
    h: I32F32::from_bits(1073742) /* 0.00025 */,
    f_static: I32F32::from_bits(85899345920) /* 20 */,
    f_coulomb: I32F32::from_bits(60129542144) /* 14 */,
    f_stribeck: I32F32::from_bits(25769803776) /* 6 */,
    stribeck_scale: I32F32::from_bits(2290649224533) /* 533.3333333333 */,
    stribeck: [I32F32::from_bits(4294967296), I32F32::from_bits(4257383963), I32F32::from_bits(4146595727), I32F32::from_bits(3968318203), I32F32::from_bits(3731532253), I32F32::from_bits(3447734603), I32F32::from_bits(3130014669), I32F32::from_bits(2792060569), I32F32::from_bits(2447198598), I32F32::from_bits(2107557889), I32F32::from_bits(1783428599), I32F32::from_bits(1482852175), I32F32::from_bits(1211451153), I32F32::from_bits(972478199), I32F32::from_bits(767043083), I32F32::from_bits(594463999), I32F32::from_bits(452686223), I32F32::from_bits(338715377), I32F32::from_bits(249022429), I32F32::from_bits(179890379), I32F32::from_bits(127686012), I32F32::from_bits(89052195), I32F32::from_bits(61025571), I32F32::from_bits(41090837), I32F32::from_bits(27185921), I32F32::from_bits(17672949), I32F32::from_bits(11288596), I32F32::from_bits(7084949), I32F32::from_bits(4369175), I32F32::from_bits(2647452), I32F32::from_bits(1576241), I32F32::from_bits(922111), I32F32::from_bits(530041)],
    b_viscous: I32F32::from_bits(171798691840) /* 40 */,
    l_x: I32F32::from_bits(429496730) /* 0.1 */,
    l_v: I32F32::from_bits(42949672960) /* 10 */,
    n_avg: 8,
    inv_n_avg: I32F32::from_bits(536870912) /* 0.125 */,
    lag: I32F32::from_bits(15032386) /* 0.0035 */,
    mass: I32F32::from_bits(10737418240) /* 2.5 */,
    mass_min: I32F32::from_bits(2147483648) /* 0.5 */,
    mass_max: I32F32::from_bits(42949672960) /* 10 */,
    mass_window: 150,
    load_band: I32F32::from_bits(17179869184) /* 4 */,
    load_max: I32F32::from_bits(429496729600) /* 100 */,
    f_scale: I32F32::from_bits(1503238553600) /* 350 */,
    force_gain: I32F32::from_bits(257698038) /* 0.06 */,
    force_step: I32F32::from_bits(2147483648) /* 0.5 */,
    hold: fuzzy_runtime::fixed::types::I16F16::from_bits(13),
    hold_force: I32F32::from_bits(51539607552) /* 12 */,
    stick_speed: I32F32::from_bits(4294967) /* 0.001 */,
    sure_speed: I32F32::from_bits(214748365) /* 0.05 */,
    patience: 400,
};
