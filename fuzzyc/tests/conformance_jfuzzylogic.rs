//! The jFuzzyLogic corpus (`docs/language.md` §9) under the `jfuzzylogic` profile:
//! `generated/**/<file>.fcl.tsv` (outputs and input memberships, 1e-12 relative), `tipper.txt`
//! bit-exact, and the ×100 JUnit tables by round(100·v). Rows in order on one engine.

mod conformance_support;

use conformance_support::*;
use fuzzyc::interp::{Engine, EngineOptions, membership};
use fuzzyc::ir::{FunctionBlock, Semantics};

/// |Δ| ≤ 1e-12 · max(1, |a|, |b|): relative, with an absolute floor near zero.
fn close(a: f64, b: f64) -> bool {
    (a.is_nan() && b.is_nan()) || a == b || (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0)
}

fn engine(block: &FunctionBlock) -> Result<Engine, String> {
    Engine::new(
        block,
        &EngineOptions {
            semantics: Semantics::Jfuzzylogic,
            resolution: None,
        },
    )
    .map_err(|e| e[0].to_string())
}

fn find(names: &[String], name: &str) -> Option<usize> {
    names.iter().position(|n| n == name)
}

/// One generated table: every row in order, outputs and `<input>.<term>` memberships.
fn generated(file: &str) -> Result<String, String> {
    let root = corpus().join("jfuzzylogic");
    let module = compile(&root.join(file))?;
    let block = module.blocks.first().ok_or("no FUNCTION_BLOCK")?;
    let mut engine = engine(block)?;
    let table = read_table(&root.join(format!("generated/{file}.tsv")), true)?;
    let inputs = engine.input_names().to_vec();
    let outputs = engine.output_names().to_vec();
    let mut in_cols = Vec::new();
    for n in &inputs {
        in_cols.push(find(&table.header, n).ok_or(format!("input `{n}` not in the table"))?);
    }
    let mut out_cols = Vec::new();
    for (k, n) in outputs.iter().enumerate() {
        if let Some(c) = find(&table.header, n) {
            out_cols.push((k, c));
        }
    }
    // Membership columns `var.term`.
    let mut mf_cols = Vec::new();
    for (c, h) in table.header.iter().enumerate() {
        if let Some((v, t)) = h.split_once('.') {
            let var = block
                .variable(v)
                .ok_or(format!("column `{h}`: no variable"))?;
            let term = block.variables[var]
                .terms
                .iter()
                .find(|t2| block.terms[**t2].name == t)
                .ok_or(format!("column `{h}`: no term"))?;
            mf_cols.push((c, var, *term));
        }
    }
    let mut x = vec![0.0; inputs.len()];
    let mut out = vec![0.0; outputs.len()];
    let mut values = vec![0.0; block.variables.len()];
    let (mut exact, mut total, mut bad) = (0usize, 0usize, 0usize);
    let mut first_bad = String::new();
    for (r, row) in table.rows.iter().enumerate() {
        for (k, &c) in in_cols.iter().enumerate() {
            x[k] = row[c];
        }
        engine.evaluate(&x, &mut out);
        let mut check = |what: &str, got: f64, want: f64| {
            total += 1;
            if got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()) {
                exact += 1;
            }
            if !close(got, want) {
                bad += 1;
                if first_bad.is_empty() {
                    first_bad = format!("row {}: {what} = {got:?}, expected {want:?}", r + 1);
                }
            }
        };
        for &(k, c) in &out_cols {
            check(&outputs[k], out[k], row[c]);
        }
        for (i, (_, v)) in block.inputs().enumerate() {
            let _ = v;
            values[i] = x[i];
        }
        for &(c, var, term) in &mf_cols {
            let t = &block.terms[term];
            let m = t.height
                * membership(
                    &t.shape,
                    values[var.index()],
                    &values,
                    var.index(),
                    Semantics::Jfuzzylogic,
                );
            check(&table.header[c], m, row[c]);
        }
    }
    let detail = format!(
        "{} rows, {exact}/{total} values bit-exact, {bad} off",
        table.rows.len()
    );
    if bad == 0 {
        Ok(detail)
    } else {
        Err(format!("{detail}; first: {first_bad}"))
    }
}

fn outcome(name: &str, r: Result<String, String>) -> Outcome {
    let (pass, detail) = match r {
        Ok(d) => (true, d),
        Err(d) => (false, d),
    };
    Outcome {
        name: name.to_string(),
        pass,
        detail,
    }
}

/// Files of MANIFEST.tsv (ok or ok after error recovery) expected not to pass; each is listed
/// with its reason in docs/conformance.md.
const GENERATED_EXPECTED_FAIL: &[&str] = &[];

#[test]
fn jfuzzylogic_generated_tables() {
    let manifest =
        std::fs::read_to_string(corpus().join("jfuzzylogic/generated/MANIFEST.tsv")).unwrap();
    let mut outcomes = Vec::new();
    for line in manifest.lines().skip(1) {
        let cols: Vec<&str> = line.split('\t').collect();
        if !cols[1].starts_with("ok") {
            continue;
        }
        outcomes.push(outcome(cols[0], generated(cols[0])));
    }
    assert_eq!(outcomes.len(), 61);
    check("jfuzzylogic generated", &outcomes, GENERATED_EXPECTED_FAIL);
}

#[test]
fn tipper_txt_is_bit_exact() {
    let root = corpus().join("jfuzzylogic/tests");
    let module = compile(&root.join("tipper.fcl")).unwrap();
    let block = &module.blocks[0];
    let mut engine = engine(block).unwrap();
    let table = read_table(&root.join("tipper.txt"), false).unwrap();
    let service = find(engine.input_names(), "service").unwrap();
    let food = find(engine.input_names(), "food").unwrap();
    let mut x = [0.0; 2];
    let mut out = [0.0];
    for (r, row) in table.rows.iter().enumerate() {
        x[service] = row[0];
        x[food] = row[1];
        engine.evaluate(&x, &mut out);
        assert_eq!(
            out[0].to_bits(),
            row[2].to_bits(),
            "row {}: {} vs {}",
            r + 1,
            out[0],
            row[2]
        );
    }
    assert_eq!(table.rows.len(), 121);
}

/// `round(100·v)` as Java's `Math.round`.
fn round100(v: f64) -> f64 {
    (100.0 * v + 0.5).floor()
}

/// A ×100 table: column 0 is `inVar`×100 (or the named inputs), the others memberships of its
/// terms or outputs, all ×100. `setup` names extra input values (on_line_variable).
fn times100(fcl: &str, txt: &str, setup: &[(&str, f64)]) -> Result<String, String> {
    let root = corpus().join("jfuzzylogic/tests");
    let module = compile(&root.join(fcl))?;
    let block = module.blocks.first().ok_or("no block")?;
    let mut engine = engine(block)?;
    let table = read_table(&root.join(txt), true)?;
    let names = engine.input_names().to_vec();
    let mut x = vec![0.0; names.len()];
    for (n, v) in setup {
        x[find(&names, n).ok_or(format!("no input {n}"))?] = *v;
    }
    let mut out = vec![0.0; engine.output_names().len()];
    let mut values = vec![0.0; block.variables.len()];
    let mut checked = 0;
    // The JUnit tests skip the first data row.
    for (r, row) in table.rows.iter().enumerate().skip(1) {
        let mut in_count = 0;
        for (c, h) in table.header.iter().enumerate() {
            if let Some(k) = find(&names, h) {
                x[k] = row[c] / 100.0;
                in_count += 1;
            }
        }
        if in_count == 0 {
            return Err("no input column".into());
        }
        engine.evaluate(&x, &mut out);
        for (k, (_, _)) in block.inputs().enumerate() {
            values[k] = x[k];
        }
        for (c, h) in table.header.iter().enumerate() {
            if find(&names, h).is_some() {
                continue;
            }
            let got = if let Some(k) = find(engine.output_names(), h) {
                out[k]
            } else {
                // A term of the (single) first input column's variable.
                let var = block.variable(&table.header[0]).ok_or("no variable")?;
                let term = block.variables[var]
                    .terms
                    .iter()
                    .find(|t| block.terms[**t].name == *h)
                    .ok_or(format!("no term {h}"))?;
                let t = &block.terms[*term];
                t.height
                    * membership(
                        &t.shape,
                        values[var.index()],
                        &values,
                        var.index(),
                        Semantics::Jfuzzylogic,
                    )
            };
            checked += 1;
            if round100(got) != row[c] {
                return Err(format!(
                    "row {}: {h} = {got} → {}, expected {}",
                    r + 1,
                    round100(got),
                    row[c]
                ));
            }
        }
    }
    Ok(format!("{checked} values"))
}

const TIMES100_EXPECTED_FAIL: &[&str] = &[];

#[test]
fn jfuzzylogic_times100_tables() {
    let mut outcomes = Vec::new();
    for shape in [
        "triang",
        "trape",
        "gauss",
        "gbell",
        "sigmoid",
        "dsigm",
        "cosine",
        "piecewise_linear",
        "singletons",
        "functions",
        "tipper",
    ] {
        let fcl = format!("junit_{shape}.fcl");
        let txt = format!("junit_{shape}.txt");
        outcomes.push(outcome(&txt, times100(&fcl, &txt, &[])));
    }
    for n in 4..=6 {
        let n_f = n as f64;
        let txt = format!("on_line_variable_{n}.txt");
        let setup = [
            ("inputZeroMin", n_f - 1.0),
            ("inputZeroMed", n_f),
            ("inputZeroMax", n_f + 1.0),
        ];
        outcomes.push(outcome(
            &txt,
            times100("on_line_variable.fcl", &txt, &setup),
        ));
    }
    check("jfuzzylogic x100 tables", &outcomes, TIMES100_EXPECTED_FAIL);
}
