//! `STAND.toml` (what is known without measuring, and where the recordings are) and the CSV
//! recordings it names. Every problem is a [`Problem`] naming the file, and the line and column
//! where there is one, so a user can go to the cell.

use super::Problem;
use crate::sim::FlowModel;
use crate::sim::scenario::line_column;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Largest recording read, bytes.
pub const MAX_RECORDING_BYTES: u64 = 256 << 20;

/// `[drive]`: the datasheet and the set-up.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Drive {
    /// Bore, m.
    #[serde(rename = "D")]
    pub d: f64,
    /// Stroke, m.
    #[serde(rename = "L")]
    pub l: f64,
    /// The valve's nominal orifice area, m² (omitted: the nominal model's).
    #[serde(rename = "A_valve")]
    pub a_valve: Option<f64>,
    /// Supply pressure (the manometer's reading), Pa absolute.
    pub p_s: f64,
    /// Atmospheric pressure, Pa absolute.
    #[serde(default = "default_p_atm")]
    pub p_atm: f64,
    /// Supply = ambient = wall temperature, K.
    #[serde(rename = "T_s", default = "default_t_s")]
    pub t_s: f64,
    /// The control card's period: the response recordings' sample time, s.
    #[serde(rename = "Ts")]
    pub ts: f64,
    /// The controller's averaging filter, samples (in the report's `card`; the card's setting,
    /// not a model key).
    pub n_avg: Option<usize>,
    /// The flow law the valve is identified for (`"sanville"`: `k_conn`; `"iso6358"`:
    /// `C_iso`, `b_iso`).
    #[serde(default)]
    pub flow_model: FlowModel,
}

fn default_p_atm() -> f64 {
    1.013e5
}

fn default_t_s() -> f64 {
    293.15
}

/// `[recordings]`: the files, relative to the stand file. Any may be missing.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RecordingsSection {
    standstill: Option<toml::Spanned<String>>,
    charge_1: Option<toml::Spanned<String>>,
    charge_2: Option<toml::Spanned<String>>,
    friction: Option<toml::Spanned<String>>,
    /// A file name or an array of them.
    response: Option<toml::Spanned<toml::Value>>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct StandFile {
    drive: Drive,
    #[serde(default)]
    recordings: RecordingsSection,
}

/// A recording the stand file names: the path as resolved and where the stand file names it.
#[derive(Debug, Clone, PartialEq)]
pub struct Named {
    /// The path as written in the stand file.
    pub written: String,
    /// The path resolved against the stand file's folder.
    pub path: PathBuf,
    /// Line and column of the name in the stand file.
    pub at: (usize, usize),
}

/// A loaded stand file.
#[derive(Debug, Clone)]
pub struct Stand {
    /// The stand file.
    pub file: PathBuf,
    /// `[drive]`.
    pub drive: Drive,
    /// The recordings by their key (`standstill`, `charge_1`, `charge_2`, `friction`).
    pub single: BTreeMap<&'static str, Named>,
    /// The response recordings, in order.
    pub response: Vec<Named>,
}

impl Stand {
    /// Reads and checks a stand file.
    pub fn load(path: &Path) -> Result<Self, Problem> {
        let name = path.display().to_string();
        let bytes = crate::diag::read_source(path)
            .map_err(|e| Problem::file(&name, format!("cannot read the stand file: {e}")))?;
        let text = String::from_utf8(bytes)
            .map_err(|_| Problem::file(&name, "the stand file is not UTF-8 text"))?;
        let base = path.parent().unwrap_or(Path::new("."));
        Self::parse(&text, &name, base)
    }

    /// Parses stand-file text named `name`, with recordings relative to `base`.
    pub fn parse(text: &str, name: &str, base: &Path) -> Result<Self, Problem> {
        let form: StandFile = toml::from_str(text).map_err(|e| {
            let message = e.message().trim_end().to_owned();
            match e.span() {
                Some(span) => {
                    let (line, column) = line_column(text, span.start);
                    Problem::at(name, line, column, message)
                }
                None => Problem::file(name, message),
            }
        })?;
        let d = &form.drive;
        let place = |key: &str| locate(text, "drive", key).unwrap_or((1, 1));
        let checks: [(&str, f64, f64, f64); 6] = [
            ("D", d.d, 1e-3, 1.0),
            ("L", d.l, 1e-3, 10.0),
            ("p_s", d.p_s, d.p_atm, 1e7),
            ("p_atm", d.p_atm, 1e3, 1e6),
            ("T_s", d.t_s, 100.0, 1000.0),
            ("Ts", d.ts, 1e-5, 1.0),
        ];
        for (key, v, lo, hi) in checks {
            if !(v.is_finite() && v > lo && v <= hi) {
                let (line, column) = place(key);
                return Err(Problem::at(
                    name,
                    line,
                    column,
                    format!(
                        "drive.{key} = {v}: must lie in ({}, {}]",
                        crate::sim::number(lo),
                        crate::sim::number(hi)
                    ),
                ));
            }
        }
        if let Some(a) = d.a_valve
            && !(a.is_finite() && (1e-9..=1e-2).contains(&a))
        {
            let (line, column) = place("A_valve");
            return Err(Problem::at(
                name,
                line,
                column,
                format!("drive.A_valve = {a}: must lie in [1e-9, 0.01] m²"),
            ));
        }
        if let Some(n) = d.n_avg
            && !(1..=crate::sim::params::MAX_N_AVG).contains(&n)
        {
            let (line, column) = place("n_avg");
            return Err(Problem::at(
                name,
                line,
                column,
                format!(
                    "drive.n_avg = {n}: must lie in [1, {}]",
                    crate::sim::params::MAX_N_AVG
                ),
            ));
        }
        let named = |s: &toml::Spanned<String>| Named {
            written: s.get_ref().clone(),
            path: base.join(s.get_ref()),
            at: line_column(text, s.span().start),
        };
        let r = &form.recordings;
        let mut single = BTreeMap::new();
        for (key, value) in [
            ("standstill", &r.standstill),
            ("charge_1", &r.charge_1),
            ("charge_2", &r.charge_2),
            ("friction", &r.friction),
        ] {
            if let Some(v) = value {
                single.insert(key, named(v));
            }
        }
        let mut response = Vec::new();
        if let Some(value) = &r.response {
            let at = line_column(text, value.span().start);
            let bad = || {
                Problem::at(
                    name,
                    at.0,
                    at.1,
                    "recordings.response: expected a file name or an array of file names",
                )
            };
            let files: Vec<&toml::Value> = match value.get_ref() {
                toml::Value::Array(a) => a.iter().collect(),
                other => vec![other],
            };
            for f in files {
                let toml::Value::String(s) = f else {
                    return Err(bad());
                };
                response.push(Named {
                    written: s.clone(),
                    path: base.join(s),
                    at,
                });
            }
        }
        Ok(Self {
            file: PathBuf::from(name),
            drive: form.drive,
            single,
            response,
        })
    }
}

/// Line and column of `section.key`'s value in `text`.
fn locate(text: &str, section: &str, key: &str) -> Option<(usize, usize)> {
    let root = toml::de::DeTable::parse(text).ok()?;
    let (_, value) = root
        .get_ref()
        .iter()
        .find(|(k, _)| k.get_ref().as_ref() == section)?;
    match value.get_ref() {
        toml::de::DeValue::Table(t) => t
            .iter()
            .find(|(k, _)| k.get_ref().as_ref() == key)
            .map(|(_, v)| line_column(text, v.span().start)),
        _ => None,
    }
}

/// One CSV recording: the columns asked for, as numbers, with the text line of every row.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// The file as named in messages.
    pub name: String,
    /// The columns asked for (required and present optional ones), by name.
    pub columns: BTreeMap<String, Vec<f64>>,
    /// The text line (1-based) of each row.
    pub lines: Vec<usize>,
    /// The text column (1-based, characters) of each column's cells, by name: the header's.
    pub header_columns: BTreeMap<String, usize>,
}

impl Recording {
    /// The column `name` (asked for as required).
    pub fn col(&self, name: &str) -> &[f64] {
        self.columns.get(name).map_or(&[], Vec::as_slice)
    }

    /// The potentiometer's column `col` lies on the stroke `[0, l]` (± 5 % for its offset and
    /// noise): a reading in millimetres, or of another drive, is refused at its first sample
    /// off the stroke instead of fitting a model to it.
    pub fn check_on_stroke(&self, col: &str, l: f64) -> Result<(), Problem> {
        let margin = 0.05 * l;
        match self
            .col(col)
            .iter()
            .position(|x| !(-margin..=l + margin).contains(x))
        {
            Some(k) => Err(self.problem_at(
                k,
                col,
                format!(
                    "{col} = {}: off the stroke of the stand file (0 to {l} m); positions are \
                     in metres",
                    self.col(col)[k]
                ),
            )),
            None => Ok(()),
        }
    }

    /// Whether the optional column `name` is present.
    pub fn has(&self, name: &str) -> bool {
        self.columns.contains_key(name)
    }

    /// Rows.
    pub fn len(&self) -> usize {
        self.lines.len()
    }

    /// No rows.
    pub fn is_empty(&self) -> bool {
        self.lines.is_empty()
    }

    /// A problem at row `row`, column `col` (by name).
    pub fn problem_at(&self, row: usize, col: &str, message: impl Into<String>) -> Problem {
        let line = self.lines.get(row).copied().unwrap_or(1);
        let column = self.header_columns.get(col).copied().unwrap_or(1);
        Problem::at(&self.name, line, column, message)
    }
}

/// Reads a recording with the `required` columns (and the `optional` ones where present), at
/// least `min_rows` rows, `t` strictly increasing.
///
/// The format: a header line naming the columns (any order, extra columns ignored), then
/// comma-separated numbers; blank lines and lines starting with `#` are skipped. Quoted fields
/// are not needed for numbers and are not accepted.
pub fn read_recording(
    named: &Named,
    required: &[&str],
    optional: &[&str],
    min_rows: usize,
) -> Result<Recording, Problem> {
    let name = named.path.display().to_string();
    let bytes = match std::fs::metadata(&named.path) {
        Ok(m) if m.len() > MAX_RECORDING_BYTES => {
            return Err(Problem::file(
                &name,
                format!("larger than {} MiB", MAX_RECORDING_BYTES >> 20),
            ));
        }
        _ => std::fs::read(&named.path),
    }
    .map_err(|e| Problem::file(&name, format!("cannot read the recording: {e}")))?;
    let text = String::from_utf8(bytes)
        .map_err(|_| Problem::file(&name, "the recording is not UTF-8 text"))?;
    parse_recording(&text, &name, required, optional, min_rows)
}

/// Fields of one line with the 1-based character column each starts at.
fn fields(line: &str) -> Vec<(usize, &str)> {
    let mut out = Vec::new();
    let mut start = 0usize;
    let mut field_col = 1usize;
    for (col, (i, ch)) in (1usize..).zip(line.char_indices()) {
        if ch == ',' {
            out.push((field_col, &line[start..i]));
            start = i + 1;
            field_col = col + 1;
        }
    }
    out.push((field_col, &line[start..]));
    out.into_iter()
        .map(|(c, f)| {
            let lead = f.len() - f.trim_start().len();
            (c + f[..lead].chars().count(), f.trim())
        })
        .collect()
}

/// [`read_recording`] on text already read.
pub fn parse_recording(
    text: &str,
    name: &str,
    required: &[&str],
    optional: &[&str],
    min_rows: usize,
) -> Result<Recording, Problem> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let Some((header_line, header)) = lines.next() else {
        return Err(Problem::at(
            name,
            1,
            1,
            format!(
                "empty recording: expected a header naming the columns ({})",
                required.join(", ")
            ),
        ));
    };
    let header = fields(header);
    // Wanted column name → index in the row, text column.
    let mut wanted: Vec<(String, usize, usize)> = Vec::new();
    for want in required.iter().chain(optional) {
        let found: Vec<_> = header
            .iter()
            .enumerate()
            .filter(|(_, (_, h))| h.eq_ignore_ascii_case(want))
            .collect();
        if found.len() > 1 {
            let (_, (col, _)) = found[1];
            return Err(Problem::at(
                name,
                header_line,
                *col,
                format!("the column `{want}` appears twice"),
            ));
        }
        if let Some((i, (col, _))) = found.first() {
            wanted.push(((*want).to_owned(), *i, *col));
        } else if required.contains(want) {
            let have: Vec<&str> = header.iter().map(|(_, h)| *h).collect();
            return Err(Problem::at(
                name,
                header_line,
                1,
                format!(
                    "no `{want}` column (this recording needs {}; the header has {})",
                    required.join(", "),
                    have.join(", ")
                ),
            ));
        }
    }
    let mut columns: BTreeMap<String, Vec<f64>> = wanted
        .iter()
        .map(|(w, _, _)| (w.clone(), Vec::new()))
        .collect();
    let mut row_lines = Vec::new();
    for (line_no, line) in lines {
        let cells = fields(line);
        for (want, index, header_col) in &wanted {
            let Some((col, cell)) = cells.get(*index) else {
                let end = line.chars().count() + 1;
                return Err(Problem::at(
                    name,
                    line_no,
                    end,
                    format!(
                        "the row has {} cells; the `{want}` column (column {header_col} of the \
                         header) is missing",
                        cells.len()
                    ),
                ));
            };
            let value = cell.parse::<f64>().ok().filter(|v| v.is_finite());
            let Some(value) = value else {
                return Err(Problem::at(
                    name,
                    line_no,
                    *col,
                    format!("`{want}` = `{cell}`: not a finite number"),
                ));
            };
            columns.get_mut(want).expect("wanted column").push(value);
        }
        row_lines.push(line_no);
    }
    let header_columns = wanted.iter().map(|(w, _, c)| (w.clone(), *c)).collect();
    let rec = Recording {
        name: name.to_owned(),
        columns,
        lines: row_lines,
        header_columns,
    };
    if rec.len() < min_rows {
        let line = rec.lines.last().copied().unwrap_or(header_line);
        return Err(Problem::at(
            name,
            line,
            1,
            format!(
                "{}: too few for this recording (at least {min_rows})",
                super::plural(rec.len(), "sample")
            ),
        ));
    }
    if let Some(t) = rec.columns.get("t") {
        for k in 1..t.len() {
            if t[k] <= t[k - 1] {
                return Err(rec.problem_at(
                    k,
                    "t",
                    format!(
                        "t = {} after {}: time must increase from row to row",
                        t[k],
                        t[k - 1]
                    ),
                ));
            }
        }
    }
    Ok(rec)
}
