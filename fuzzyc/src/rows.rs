//! Rows of input values from CSV text, as `fuzzyc eval --input` reads them: a header naming
//! the input variables (any order, any case), then one finite number per cell.
//!
//! A cell that is not a finite number (empty, `nan`, `inf`, text) is an error naming its line
//! and column, so both back ends see the same rows; the interpreter keeps its own NaN handling
//! (pyfuzzylite's, under the fuzzylite profile) for library callers.

/// Largest CSV input read, bytes (`--input /dev/zero` would otherwise read until memory runs
/// out).
pub const MAX_INPUT_BYTES: u64 = 1 << 30;

/// Rows as given: the header to echo, and per row the text of each column plus the engine's
/// input vector.
#[derive(Debug)]
pub struct Rows {
    /// The input vectors, `n` rows of the engine's input count, in the engine's order.
    pub inputs: Vec<f64>,
    /// Each cell's text, row by row in the header's order (echoed beside the outputs).
    pub echo: Vec<String>,
    /// Rows read.
    pub n: usize,
}

/// Parses CSV `bytes` (named `name` in messages) against the engine's `inputs`: the header as
/// written, and the rows.
pub fn parse_rows(
    name: &str,
    bytes: &[u8],
    inputs: &[String],
) -> Result<(Vec<String>, Rows), String> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_reader(bytes);
    let header: Vec<String> = match reader.headers() {
        Ok(h) => h.iter().map(str::to_string).collect(),
        Err(e) => return Err(format!("{name}: {e}")),
    };
    if header.is_empty() || header.iter().all(String::is_empty) {
        return Err(format!(
            "{name}: line 1: empty input: expected a header naming the input variables ({})",
            inputs.join(", ")
        ));
    }
    // Column → input index.
    let mut column_input = Vec::with_capacity(header.len());
    for (c, h) in header.iter().enumerate() {
        let Some(k) = inputs.iter().position(|i| i.eq_ignore_ascii_case(h)) else {
            return Err(format!(
                "{name}: line 1, column {}: unknown column `{h}`: not an input variable (inputs: {})",
                c + 1,
                inputs.join(", ")
            ));
        };
        if column_input.contains(&k) {
            return Err(format!(
                "{name}: line 1, column {}: input `{h}` appears twice",
                c + 1
            ));
        }
        column_input.push(k);
    }
    let missing: Vec<&str> = inputs
        .iter()
        .enumerate()
        .filter(|(k, _)| !column_input.contains(k))
        .map(|(_, n)| n.as_str())
        .collect();
    if !missing.is_empty() {
        return Err(format!(
            "{name}: line 1: missing input column(s): {}",
            missing.join(", ")
        ));
    }
    let ni = inputs.len();
    let mut rows = Rows {
        inputs: Vec::new(),
        echo: Vec::new(),
        n: 0,
    };
    for record in reader.records() {
        let record = record.map_err(|e| match e.position() {
            Some(p) => format!("{name}: line {}: {}", p.line(), csv_error(&e)),
            None => format!("{name}: {e}"),
        })?;
        let line = record.position().map_or(0, |p| p.line());
        let start = rows.inputs.len();
        rows.inputs.resize(start + ni, 0.0);
        for (c, field) in record.iter().enumerate() {
            let x = parse_number(field).ok_or_else(|| {
                let why = if field.is_empty() {
                    "empty cell: every input needs a finite number".to_string()
                } else if field.parse::<f64>().is_ok() {
                    format!("`{field}` is not a finite number")
                } else {
                    format!("cannot read `{field}` as a number")
                };
                format!(
                    "{name}: line {line}, column {} (`{}`): {why}",
                    c + 1,
                    header[c]
                )
            })?;
            rows.inputs[start + column_input[c]] = x;
            rows.echo.push(field.to_string());
        }
        rows.n += 1;
    }
    Ok((header, rows))
}

fn csv_error(e: &csv::Error) -> String {
    match e.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => format!("expected {expected_len} fields like the header, found {len}"),
        _ => e.to_string(),
    }
}

/// A cell as an input value: a finite number in Rust's float syntax (`nan`, `inf` and empty
/// cells are refused, see the module's doc).
fn parse_number(s: &str) -> Option<f64> {
    s.parse::<f64>().ok().filter(|x| x.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn columns_in_any_order() {
        let (h, rows) = parse_rows("t", b"b,a\n1,2\n3, 4\n", &names(&["a", "b"])).unwrap();
        assert_eq!(h, ["b", "a"]);
        assert_eq!(rows.inputs, [2.0, 1.0, 4.0, 3.0]);
        assert_eq!(rows.n, 2);
    }

    #[test]
    fn bad_csv_is_a_located_error() {
        let i = names(&["a", "b"]);
        let e = parse_rows("t", b"a,b,c\n", &i).unwrap_err();
        assert!(
            e.contains("unknown column `c`") && e.contains("column 3"),
            "{e}"
        );
        let e = parse_rows("t", b"a\n1\n", &i).unwrap_err();
        assert!(e.contains("missing input column(s): b"), "{e}");
        let e = parse_rows("t", b"a,b\n1,2\n3,x\n", &i).unwrap_err();
        assert!(e.contains("line 3, column 2") && e.contains("`x`"), "{e}");
        let e = parse_rows("t", b"", &i).unwrap_err();
        assert!(e.contains("empty input"), "{e}");
        let e = parse_rows("t", b"a,b\n1\n", &i).unwrap_err();
        assert!(e.contains("line 2"), "{e}");
        let e = parse_rows("t", b"a,a\n", &i).unwrap_err();
        assert!(e.contains("twice"), "{e}");
    }

    #[test]
    fn only_finite_numbers_are_inputs() {
        let (_, rows) = parse_rows("t", b"a\n1e3\n-0.5\n", &names(&["a"])).unwrap();
        assert_eq!(rows.inputs, [1000.0, -0.5]);
        for cell in ["nan", "NaN", "inf", "-inf", "infinity"] {
            let text = format!("a\n1\n{cell}\n");
            let e = parse_rows("t", text.as_bytes(), &names(&["a"])).unwrap_err();
            assert!(
                e.contains("line 3, column 1 (`a`)") && e.contains("not a finite number"),
                "{e}"
            );
        }
        let e = parse_rows("t", b"a,b\n1,\n", &names(&["a", "b"])).unwrap_err();
        assert!(e.contains("line 2, column 2 (`b`): empty cell"), "{e}");
    }
}
