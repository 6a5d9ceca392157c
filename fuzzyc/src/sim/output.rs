//! Formatting traces and metrics: CSV rows and JSON metrics.

use super::metrics::{Metrics, metrics};
use super::run::Trace;
use serde::Serialize;
use std::io::Write;

/// The CSV columns, in order.
pub const CSV_COLUMNS: [&str; 9] = ["t", "x_ref", "x", "x_meas", "v", "p1", "p2", "spool", "u"];

/// The columns after [`CSV_COLUMNS`] when a controller reports its fuzzy regulator's inputs
/// (`fuzzy`, `hybrid`): the normalised error and rate the law fed it (empty in the rows of a
/// trace without them).
pub const REGULATOR_COLUMNS: [&str; 2] = ["reg_error", "reg_rate"];

/// Writes the traces as CSV: one row per control period, SI units, shortest round-trip
/// numbers. With more than one trace a first column `scenario` holds each trace's label.
pub fn write_csv<W: Write>(traces: &[Trace], out: W) -> Result<(), csv::Error> {
    let mut w = csv::Writer::from_writer(out);
    let many = traces.len() > 1;
    let regulator = traces
        .iter()
        .any(|t| t.samples.iter().any(|s| s.regulator.is_some()));
    let mut header: Vec<&str> = Vec::new();
    if many {
        header.push("scenario");
    }
    header.extend(CSV_COLUMNS);
    if regulator {
        header.extend(REGULATOR_COLUMNS);
    }
    w.write_record(&header)?;
    let mut row: Vec<String> = Vec::with_capacity(10);
    for tr in traces {
        for s in &tr.samples {
            row.clear();
            if many {
                row.push(tr.label.clone());
            }
            for v in [s.t, s.x_ref, s.x, s.x_meas, s.v, s.p1, s.p2, s.spool, s.u] {
                row.push(format!("{v}"));
            }
            if regulator {
                match s.regulator {
                    Some(inputs) => row.extend(inputs.map(|v| format!("{v}"))),
                    None => row.extend([String::new(), String::new()]),
                }
            }
            w.write_record(&row)?;
        }
    }
    w.flush()?;
    Ok(())
}

/// The metrics of one trace, labelled.
#[derive(Debug, Clone, Serialize)]
pub struct LabelledMetrics {
    /// The scenario label.
    pub scenario: String,
    /// Its metrics.
    #[serde(flatten)]
    pub metrics: Metrics,
}

/// JSON of the metrics: one object for one trace, an array of objects for several.
pub fn metrics_json(traces: &[Trace]) -> String {
    let all: Vec<LabelledMetrics> = traces
        .iter()
        .map(|t| LabelledMetrics {
            scenario: t.label.clone(),
            metrics: metrics(t),
        })
        .collect();
    let text = if all.len() == 1 {
        serde_json::to_string_pretty(&all[0])
    } else {
        serde_json::to_string_pretty(&all)
    };
    // Serialising plain structs of numbers, strings and options cannot fail; non-finite
    // numbers never reach here (a run with one is an error).
    text.unwrap_or_default() + "\n"
}
