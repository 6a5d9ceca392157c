//! The controller's model of the drive: what the observers, the chamber model, the friction
//! model and the firmware constants are computed from. It is the controller's own input,
//! never the simulated plant: `[controller] model = "FILE.toml"` (relative to the scenario) or
//! an inline `[controller.model]` table, every key it omits taken from the nominal model
//! (`examples/drive/nominal_model.toml`, the datasheet-level DGPL-25-500). Its keys are the
//! physics keys of `[plant]`, same names and units, plus `noise_sd` as the controller's
//! estimate of the sensor noise; the control card's own settings (`Ts`, `n_avg`) are the
//! controller's and come from the scenario.

use crate::sim::PlantParams;
use crate::sim::scenario::ScenarioError;
use std::path::Path;

/// The nominal model, as shipped.
pub const NOMINAL_MODEL: &str = include_str!("../../../examples/drive/nominal_model.toml");

/// `[plant]` keys that are not the drive's physics: the card's timing and filter, and the
/// simulator's own (noise seed, quantisation, delay, integrator regularisation).
const NOT_MODEL_KEYS: [&str; 5] = ["Ts", "n_avg", "seed", "pot_resolution", "delay"];

/// The `[controller]` friction keys the model replaced, with their model names.
pub(crate) const RENAMED_KEYS: [(&str, &str); 4] = [
    ("f_static", "F_s"),
    ("f_coulomb", "F_c"),
    ("v_stribeck", "v_s"),
    ("b_viscous", "b_v"),
];

/// The controller's model of the drive, as plant parameters (the card's `Ts` and `n_avg` are
/// filled in by [`DriveModel::for_card`]).
#[derive(Debug, Clone, PartialEq)]
pub struct DriveModel {
    params: PlantParams,
}

impl DriveModel {
    /// The nominal model.
    pub fn nominal() -> Self {
        let table: toml::Table = NOMINAL_MODEL
            .parse()
            .expect("the shipped nominal model is TOML");
        Self::over(PlantParams::default(), &table, "nominal model")
            .expect("the shipped nominal model is valid")
    }

    /// The model a `[controller]` table names: its `model` key (a file relative to
    /// `base_dir`, or an inline table) over the nominal model.
    pub fn of_controller(table: &toml::Table, base_dir: &Path) -> Result<Self, ScenarioError> {
        let nominal = Self::nominal();
        match table.get("model") {
            None => Ok(nominal),
            Some(toml::Value::Table(inline)) => {
                Self::over(nominal.params, inline, "controller.model")
            }
            Some(toml::Value::String(file)) => {
                let path = base_dir.join(file);
                let text = crate::diag::read_source(&path)
                    .map_err(|e| model_error(&format!("cannot read `{}`: {e}", path.display())))?;
                let text = String::from_utf8(text)
                    .map_err(|_| model_error(&format!("`{}` is not UTF-8 text", path.display())))?;
                let inline: toml::Table = text.parse().map_err(|e: toml::de::Error| {
                    model_error(&format!("`{}`: {}", path.display(), e.message()))
                })?;
                let where_ = path.display().to_string();
                Self::over(nominal.params, &inline, &where_)
            }
            Some(other) => Err(model_error(&format!(
                "`model` is a file name or a table, not a {}",
                other.type_str()
            ))),
        }
    }

    /// `base` with the keys of `table` (named `section` in errors) set and checked.
    fn over(base: PlantParams, table: &toml::Table, section: &str) -> Result<Self, ScenarioError> {
        for key in table.keys() {
            if NOT_MODEL_KEYS.contains(&key.as_str()) {
                return Err(ScenarioError::Key {
                    section: section.into(),
                    key: key.clone(),
                    message: "is a setting of the control card or the simulator, not of the \
                              drive's model (give it in `[plant]`)"
                        .into(),
                });
            }
        }
        let mut merged = toml::Table::try_from(&base).map_err(|e| model_error(&e.to_string()))?;
        for (k, v) in table {
            merged.insert(k.clone(), v.clone());
        }
        let mut params: PlantParams = crate::sim::controller::parse_table(&merged, section)?;
        params.apply_f_c_ratio(section, table.contains_key("F_c"))?;
        params.validate_in(section)?;
        if params.f_c > params.f_s {
            return Err(ScenarioError::invalid(
                section,
                "F_c",
                params.f_c,
                format!("the Coulomb force must not exceed F_s ({})", params.f_s),
            ));
        }
        Ok(Self { params })
    }

    /// The model with the control card's period and filter: the parameters the controller's
    /// parts are computed from.
    pub fn for_card(&self, ts: f64, n_avg: usize) -> PlantParams {
        PlantParams {
            ts,
            n_avg,
            ..self.params.clone()
        }
    }

    /// The model's parameters (the card's keys at their defaults).
    pub fn params(&self) -> &PlantParams {
        &self.params
    }
}

fn model_error(message: &str) -> ScenarioError {
    ScenarioError::Key {
        section: "controller".into(),
        key: "model".into(),
        message: message.into(),
    }
}

/// An old `[controller]` friction key: the error names the model key that replaced it.
pub(crate) fn renamed_key_error(table: &toml::Table) -> Option<ScenarioError> {
    RENAMED_KEYS
        .iter()
        .find(|(old, _)| table.contains_key(*old))
        .map(|(old, new)| ScenarioError::Key {
            section: "controller".into(),
            key: (*old).into(),
            message: format!(
                "the friction estimate belongs to the drive model: set `{new}` in \
                 `[controller.model]` or in the model file"
            ),
        })
}
