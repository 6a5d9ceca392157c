//! What identification writes: the drive model file (`MODEL.toml`, read by `[controller]
//! model = …`; every key with where it comes from, identified keys with their ± in a comment)
//! and the JSON report (values, standard errors, residuals, the recordings used).

use super::{Identification, Source};
use crate::drive::model::DriveModel;
use crate::sim::{FlowModel, Friction, Thermo};
use serde_json::{Value, json};

/// The model file's keys in the order written, with their units.
fn keys(flow: FlowModel) -> Vec<(&'static str, &'static str)> {
    let mut k = vec![
        ("D", "m"),
        ("L", "m"),
        ("V01", "m³"),
        ("V02", "m³"),
        ("m", "kg"),
        ("F_load", "N"),
        ("p_s", "Pa"),
        ("p_atm", "Pa"),
        ("T_s", "K"),
        ("k", "–"),
        ("R", "J/(kg K)"),
        ("h_w", "W/(m² K)"),
        ("A_valve", "m²"),
    ];
    match flow {
        FlowModel::Sanville => k.push(("k_conn", "–")),
        FlowModel::Iso6358 => {
            k.push(("C_iso", "m³/(s Pa)"));
            k.push(("b_iso", "–"));
        }
    }
    k.extend([
        ("dz", "–"),
        ("tau_v", "s"),
        ("F_s", "N"),
        ("F_c", "N"),
        ("v_s", "m/s"),
        ("b_v", "N s/m"),
        ("noise_sd", "m"),
    ]);
    k
}

fn value_of(id: &Identification, key: &str) -> f64 {
    let p = &id.model;
    match key {
        "D" => p.d,
        "L" => p.l,
        "V01" => p.v01,
        "V02" => p.v02,
        "m" => p.m,
        "F_load" => p.f_load,
        "p_s" => p.p_s,
        "p_atm" => p.p_atm,
        "T_s" => p.t_s,
        "k" => p.k,
        "R" => p.r_gas,
        "h_w" => p.h_w,
        "A_valve" => p.a_valve,
        "k_conn" => p.k_conn,
        "C_iso" => p.c_iso,
        "b_iso" => p.b_iso,
        "dz" => p.dz,
        "tau_v" => p.tau_v,
        "F_s" => p.f_s,
        "F_c" => p.f_c,
        "v_s" => p.v_s,
        "b_v" => p.b_v,
        _ => p.noise_sd,
    }
}

/// `v` to 5 significant digits, as TOML writes a float.
fn num(v: f64) -> String {
    if v == 0.0 {
        return "0.0".into();
    }
    let s = format!("{v:.4e}");
    let parsed: f64 = s.parse().unwrap_or(v);
    let plain = format!("{parsed}");
    if plain.len() <= 10 {
        if plain.contains('.') || plain.contains('e') {
            plain
        } else {
            format!("{plain}.0")
        }
    } else {
        s
    }
}

/// `v` to 2 significant digits (an uncertainty).
fn unc(v: f64) -> String {
    if !v.is_finite() {
        return "∞ (not determined by the recordings)".into();
    }
    let s = format!("{v:.1e}");
    let parsed: f64 = s.parse().unwrap_or(v);
    let plain = format!("{parsed}");
    if plain.len() <= 8 { plain } else { s }
}

/// The drive model file, checked by the controller's own reader before it is returned.
pub fn model_toml(id: &Identification) -> Result<String, String> {
    let mut out = String::new();
    out.push_str(&format!(
        "# The drive model identified by `fuzzyc identify` from {} ({}).\n\
         # Read by a scenario's `[controller] model = \"FILE\"`. Each key says where it comes\n\
         # from: identified (± one standard error, from the named recording), the stand file's\n\
         # [drive], or nominal (not identified: the nominal model's value).\n\n",
        id.stand.file.display(),
        id.used
            .iter()
            .map(|u| u.file.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    ));
    for (key, unit) in keys(id.model.flow_model) {
        let v = value_of(id, key);
        let note = match id.sources.get(key) {
            Some(Source::Identified { se, from }) => {
                format!("± {} {unit}, identified from {from}", unc(*se))
            }
            Some(Source::Stand) => format!("{unit}, from the stand file"),
            Some(Source::Nominal) | None => format!("{unit}, nominal (not identified)"),
        };
        out.push_str(&format!("{key} = {}  # {note}\n", num(v)));
    }
    let thermo = match id.model.thermo {
        Thermo::Energy => "energy",
        Thermo::Polytropic => "polytropic",
        Thermo::Isothermal => "isothermal",
    };
    let friction = match id.model.friction {
        Friction::Tanh => "tanh",
        Friction::Lugre => "lugre",
    };
    let flow = match id.model.flow_model {
        FlowModel::Sanville => "sanville",
        FlowModel::Iso6358 => "iso6358",
    };
    out.push_str(&format!(
        "thermo = \"{thermo}\"  # nominal\nfriction = \"{friction}\"  # the map the friction was fitted with\nflow_model = \"{flow}\"  # the law the valve was fitted with\n"
    ));
    // The controller's reader must take it as written.
    let table: toml::Table = out.parse().map_err(|e: toml::de::Error| e.to_string())?;
    let mut controller = toml::Table::new();
    controller.insert("model".into(), toml::Value::Table(table));
    DriveModel::of_controller(&controller, std::path::Path::new("."))
        .map_err(|e| format!("the identified model is not a valid drive model: {e}"))?;
    Ok(out)
}

/// The JSON report.
pub fn json(id: &Identification, elapsed_s: Option<f64>) -> Value {
    let mut values = serde_json::Map::new();
    let mut nominal = Vec::new();
    for (key, unit) in keys(id.model.flow_model) {
        let v = value_of(id, key);
        let entry = match id.sources.get(key) {
            Some(Source::Identified { se, from }) => json!({
                "value": v, "se": finite(*se), "unit": unit, "source": "identified", "from": from
            }),
            Some(Source::Stand) => json!({"value": v, "unit": unit, "source": "stand"}),
            Some(Source::Nominal) | None => {
                nominal.push(key);
                json!({"value": v, "unit": unit, "source": "nominal"})
            }
        };
        values.insert(key.to_owned(), entry);
    }
    let charge: Vec<Value> = id
        .charge
        .iter()
        .flatten()
        .map(|c| {
            json!({
                "chamber": c.chamber,
                "V0_mass_balance_m3": c.v0,
                "se_m3": c.se,
                "V0_eq2_m3": c.v0_eq2,
                "eq2_vs_mass_balance": c.v0_eq2 / c.v0 - 1.0,
                "p0_pa": c.p0,
                "p_end_pa": c.p_end,
                "standard_litres": c.standard_litres,
                "samples": c.n,
            })
        })
        .collect();
    let friction = id.friction.as_ref().map(|f| {
        json!({
            "rms_residual_n": f.rms_n,
            "force_noise_sd_n": f.force_sd_n,
            "breakaway_peaks_n": {"plus_x": f.breakaway_n[0], "minus_x": f.breakaway_n[1]},
            "samples_fitted": f.n_fitted,
            "v_min_mps": super::friction::V_MIN,
        })
    });
    let response = id.response.as_ref().map(|r| {
        let runs: Vec<Value> = id
            .runs
            .iter()
            .zip(&r.rms_x_m)
            .zip(&r.rms_p_pa)
            .map(|((run, x), p)| {
                // Named as the stand file names it (relative to its folder), like `recordings`.
                let base = id.stand.file.parent().unwrap_or(std::path::Path::new(""));
                let path = std::path::Path::new(&run.name);
                let file = path
                    .strip_prefix(base)
                    .unwrap_or(path)
                    .display()
                    .to_string();
                json!({"file": file, "samples": run.t.len(), "rms_x_m": x, "rms_p_pa": p})
            })
            .collect();
        // A key the runs do not determine was fitted but stays nominal (`undetermined`).
        let (fitted, open): (Vec<&str>, Vec<&str>) = r
            .keys
            .iter()
            .partition(|k| matches!(id.sources.get(*k), Some(Source::Identified { .. })));
        let mut out = json!({
            "fitted": fitted,
            "held": ["noise_sd", "V01", "V02", "m", "F_s", "F_c", "v_s", "b_v"],
            "simulator_runs": r.evaluations,
            "converged": r.converged,
            "runs": runs,
        });
        if !open.is_empty() {
            out["undetermined"] = json!(open);
        }
        out
    });
    let noise = id.noise.as_ref().map(|n| {
        json!({
            "noise_sd_m": n.noise_sd, "se_m": n.se, "mean_m": n.mean, "drift_mps": n.drift,
            "resolution_m": n.resolution, "samples": n.n,
        })
    });
    let d = &id.stand.drive;
    let mut out = json!({
        "stand": id.stand.file.display().to_string(),
        "card": {"Ts": d.ts, "n_avg": d.n_avg},
        "recordings": id.used,
        "values": values,
        "nominal": nominal,
        "noise": noise,
        "charge": charge,
        "friction": friction,
        "response": response,
        "warnings": id.warnings.iter().map(ToString::to_string).collect::<Vec<_>>(),
    });
    if let Some(s) = elapsed_s {
        out["elapsed_s"] = json!(s);
    }
    out
}

fn finite(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}
