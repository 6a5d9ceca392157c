//! Shared by the conformance tests: reading the corpus, compiling, comparing.
#![allow(dead_code)]

use fuzzyc::diag::{Diagnostic, SourceFile};
use fuzzyc::front::{self, FrontOptions};
use fuzzyc::ir::Module;
use std::path::{Path, PathBuf};

/// `tests/conformance/` of the workspace.
pub fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/conformance")
}

/// Reads (BOM-stripped) and compiles one corpus file.
pub fn compile(path: &Path) -> Result<Module, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let decoded = fuzzyc::diag::decode(path.display().to_string(), &bytes);
    if let Some(e) = decoded.error {
        return Err(first_error(&[e]));
    }
    let source: SourceFile = decoded.source;
    front::compile(&source, &FrontOptions::default())
        .map(|c| c.module)
        .map_err(|d| first_error(&d))
}

fn first_error(d: &[Diagnostic]) -> String {
    d.iter()
        .find(|d| d.is_error())
        .map_or("front end failed without an error".into(), |d| {
            format!("{}: {}", d.code, d.message)
        })
}

/// A whitespace-separated table with a header line.
pub struct Table {
    pub header: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

/// Parses numbers the way the peers print them (`nan`, `NaN`, `inf`, `-Infinity`, …).
pub fn number(s: &str) -> Option<f64> {
    match s {
        "nan" | "NaN" | "-nan" => Some(f64::NAN),
        "inf" | "Infinity" | "+inf" => Some(f64::INFINITY),
        "-inf" | "-Infinity" => Some(f64::NEG_INFINITY),
        _ => s.parse().ok(),
    }
}

pub fn read_table(path: &Path, has_header: bool) -> Result<Table, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header = if has_header {
        lines
            .next()
            .ok_or("empty table")?
            .split_whitespace()
            .map(str::to_string)
            .collect()
    } else {
        Vec::new()
    };
    let mut rows = Vec::new();
    for (k, line) in lines.enumerate() {
        let row: Option<Vec<f64>> = line.split_whitespace().map(number).collect();
        rows.push(row.ok_or_else(|| format!("{}: row {} unparsable", path.display(), k + 1))?);
    }
    Ok(Table { header, rows })
}

/// Result of one file.
#[derive(Debug, Clone)]
pub struct Outcome {
    pub name: String,
    pub pass: bool,
    pub detail: String,
}

/// Prints a summary and asserts the pass set is exactly `expected_pass`.
pub fn check(set: &str, outcomes: &[Outcome], expected_fail: &[&str]) {
    let pass: Vec<&Outcome> = outcomes.iter().filter(|o| o.pass).collect();
    eprintln!("{set}: {}/{} pass", pass.len(), outcomes.len());
    for o in outcomes {
        eprintln!(
            "  {} {}: {}",
            if o.pass { "ok  " } else { "FAIL" },
            o.name,
            o.detail
        );
    }
    let unexpected_fail: Vec<String> = outcomes
        .iter()
        .filter(|o| !o.pass && !expected_fail.contains(&o.name.as_str()))
        .map(|o| format!("{}: {}", o.name, o.detail))
        .collect();
    let unexpected_pass: Vec<&str> = outcomes
        .iter()
        .filter(|o| o.pass && expected_fail.contains(&o.name.as_str()))
        .map(|o| o.name.as_str())
        .collect();
    assert!(
        unexpected_fail.is_empty() && unexpected_pass.is_empty(),
        "{set}: regressions {unexpected_fail:#?}; now passing (update the expected list and docs/conformance.md) {unexpected_pass:?}"
    );
}
