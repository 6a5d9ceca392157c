//! The fuzzylite corpus (`docs/language.md` §9): every FCL example against pyfuzzylite 8.0.6's
//! `.fld`, on the regenerated input grid, to 5e-10, rows in order on one engine; the derived
//! one-term-type files likewise; juggler rejected as `docs/language.md` §9 says; fuzzylite's
//! own `.fis` exports of the same examples under `--semantics fuzzylite`.

mod conformance_support;

use conformance_support::*;
use fuzzyc::interp::{Engine, EngineOptions};
use fuzzyc::ir::Semantics;
use std::path::Path;

const TOLERANCE: f64 = 5e-10;

/// Compares one FCL with one FLD; `Err` says why it does not conform.
fn compare(fcl: &Path, fld: &Path) -> Result<String, String> {
    compare_module(&compile(fcl)?, fld).map_err(|(e, _)| e)
}

/// Compares a read file with one FLD; `Err` says why it does not conform, with its max |Δ|
/// and values off when it evaluates.
fn compare_module(
    module: &fuzzyc::ir::Module,
    fld: &Path,
) -> Result<String, (String, Option<(f64, usize)>)> {
    let plain = |e: String| (e, None);
    let block = module
        .blocks
        .first()
        .ok_or_else(|| plain("no FUNCTION_BLOCK".into()))?;
    let mut engine = Engine::new(
        block,
        &EngineOptions {
            semantics: Semantics::Fuzzylite,
            resolution: None,
        },
    )
    .map_err(|e| plain(e[0].to_string()))?;
    let table = read_table(fld, true).map_err(plain)?;
    let ni = engine.input_names().len();
    let no = engine.output_names().len();
    // FLD columns: inputs then outputs, by name.
    let col = |name: &str| table.header.iter().position(|h| h == name);
    let in_cols: Vec<usize> = engine
        .input_names()
        .iter()
        .map(|n| col(n).ok_or(format!("input `{n}` not in the FLD header")))
        .collect::<Result<_, _>>()
        .map_err(plain)?;
    let out_cols: Vec<usize> = engine
        .output_names()
        .iter()
        .map(|n| col(n).ok_or(format!("output `{n}` not in the FLD header")))
        .collect::<Result<_, _>>()
        .map_err(plain)?;
    // The exact grid: r = floor(1024^(1/n)) − 1 steps per input, the last input fastest.
    let ranges: Vec<(f64, f64)> = block
        .inputs()
        .map(|(_, v)| v.range.map(|r| (r.min, r.max)).ok_or("input without RANGE"))
        .collect::<Result<_, _>>()
        .map_err(|e: &str| plain(e.into()))?;
    // Points per input; the small epsilon guards 1024^(1/n) computed just below an integer.
    let r = ((1024f64).powf(1.0 / ni as f64) + 1e-9).floor() as usize;
    let steps = r - 1;
    let total = r.pow(ni as u32);
    if total != table.rows.len() {
        return Err(plain(format!(
            "grid of {total} rows, FLD has {}",
            table.rows.len()
        )));
    }
    let mut idx = vec![0usize; ni];
    let mut inputs = vec![0.0; ni];
    let mut out = vec![0.0; no];
    let (mut max_diff, mut bad) = (0.0f64, 0usize);
    for row in &table.rows {
        for k in 0..ni {
            let (lo, hi) = ranges[k];
            inputs[k] = lo + idx[k] as f64 * (hi - lo) / steps as f64;
            let printed = row[in_cols[k]];
            if (inputs[k] - printed).abs() > 1e-6 * (1.0 + printed.abs()) {
                return Err(plain(format!(
                    "grid mismatch: {} vs printed {printed}",
                    inputs[k]
                )));
            }
        }
        for k in (0..ni).rev() {
            idx[k] += 1;
            if idx[k] < r {
                break;
            }
            idx[k] = 0;
        }
        engine.evaluate(&inputs, &mut out);
        for (k, &c) in out_cols.iter().enumerate() {
            let (y, e) = (out[k], row[c]);
            let ok = (y.is_nan() && e.is_nan()) || y == e || (y - e).abs() <= TOLERANCE;
            if !ok {
                bad += 1;
            }
            if !(y.is_nan() && e.is_nan()) && y != e {
                max_diff = max_diff.max(if y.is_nan() || e.is_nan() {
                    f64::INFINITY
                } else {
                    (y - e).abs()
                });
            }
        }
    }
    let detail = format!(
        "{} rows, max |Δ| {max_diff:.2e}, {bad} values off",
        table.rows.len()
    );
    if bad == 0 {
        Ok(detail)
    } else {
        Err((detail, Some((max_diff, bad))))
    }
}

fn outcome(name: String, r: Result<String, String>) -> Outcome {
    match r {
        Ok(detail) => Outcome {
            name,
            pass: true,
            detail,
        },
        Err(detail) => Outcome {
            name,
            pass: false,
            detail,
        },
    }
}

/// The examples that are expected not to pass, each with its reason in docs/conformance.md.
const EXAMPLES_EXPECTED_FAIL: &[&str] = &[
    // Nine output terms named `out1mf`: rejected by the front end (E0104), as `docs/language.md` §9 requires.
    "takagi-sugeno/matlab/juggler",
];

#[test]
fn fuzzylite_examples_match_pyfuzzylite() {
    let root = corpus().join("fuzzylite");
    let index = std::fs::read_to_string(root.join("INDEX.tsv")).unwrap();
    let mut outcomes = Vec::new();
    for line in index.lines().skip(1) {
        let cols: Vec<&str> = line.split('\t').collect();
        let (example, fcl, fld) = (cols[0], cols[1], cols[3]);
        let r = compare(&root.join(fcl), &root.join(fld));
        outcomes.push(outcome(example.to_string(), r));
    }
    assert_eq!(outcomes.len(), 39);
    check("fuzzylite examples", &outcomes, EXAMPLES_EXPECTED_FAIL);
}

/// `discrete` is not usable (its FLD does not match its own FLL, see PROVENANCE.md).
const TERMS_EXPECTED_FAIL: &[&str] = &["discrete"];

#[test]
fn fuzzylite_term_examples_match_pyfuzzylite() {
    let root = corpus().join("fuzzylite");
    let mut names: Vec<String> = std::fs::read_dir(root.join("derived/terms"))
        .unwrap()
        .filter_map(|e| {
            let p = e.ok()?.path();
            (p.extension()? == "fcl").then(|| p.file_stem()?.to_str().map(str::to_string))?
        })
        .collect();
    names.sort();
    let mut outcomes = Vec::new();
    for name in &names {
        let fcl = root.join(format!("derived/terms/{name}.fcl"));
        let fld = root.join(format!("pyfuzzylite/examples/terms/{name}.fld"));
        outcomes.push(outcome(name.clone(), compare(&fcl, &fld)));
    }
    assert_eq!(outcomes.len(), 22);
    check("fuzzylite terms", &outcomes, TERMS_EXPECTED_FAIL);
}

#[test]
fn juggler_duplicate_term_names_are_rejected() {
    let path = corpus().join("fuzzylite/cpp/examples/takagi-sugeno/matlab/juggler.fcl");
    let err = compile(&path).unwrap_err();
    assert!(err.contains("E0104") && err.contains("out1mf"), "{err}");
}

/// fuzzylite's FCL importer makes `(x, y)` points a `Discrete` term, which pyfuzzylite
/// evaluates with numpy's `interp`: at a vertical edge (two points with one x) it takes the
/// later point's degree. The expected values were computed with pyfuzzylite 8.0.6 on the same
/// engine written as FLL (`Discrete 0 0 0 1 50 0`, `Discrete 50 0 100 1 100 0`).
#[test]
fn points_are_fuzzylite_discrete_terms_with_vertical_edges() {
    let fcl = "FUNCTION_BLOCK dummy
VAR_INPUT
    h : REAL;
END_VAR
VAR_OUTPUT
    agg : REAL;
END_VAR
FUZZIFY h
    RANGE := (0 .. 100);
    TERM near_death := (0, 0) (0, 1) (50, 0);
    TERM excellent := (50, 0) (100, 1) (100, 0);
END_FUZZIFY
DEFUZZIFY agg
    RANGE := (0 .. 4);
    TERM run := 1;
    TERM attack := 3;
    ACCU : MAX;
    METHOD : COGS;
    DEFAULT := 0;
END_DEFUZZIFY
RULEBLOCK first
    AND : MIN;
    ACT : MIN;
    RULE 1 : if h is near_death then agg is run
    RULE 2 : if h is excellent then agg is attack
END_RULEBLOCK
END_FUNCTION_BLOCK
";
    let checked = fuzzyc::front::compile(
        &fuzzyc::diag::SourceFile::new("edges.fcl", fcl),
        &fuzzyc::front::FrontOptions::default(),
    )
    .unwrap();
    assert_eq!(checked.module.dialect, fuzzyc::ir::Dialect::Fuzzylite);
    let options = EngineOptions {
        semantics: Semantics::Fuzzylite,
        resolution: None,
    };
    let mut engine = Engine::new(&checked.module.blocks[0], &options).unwrap();
    let mut out = [0.0];
    for (h, pyfuzzylite) in [(0.0, 1.0), (0.001, 1.0), (99.999, 3.0), (100.0, 0.0)] {
        engine.evaluate(&[h], &mut out);
        assert_eq!(out[0], pyfuzzylite, "h = {h}");
    }
}

/// Edge cases found by differential testing against pyfuzzylite 8.0.6 on random engines (the
/// expected values are pyfuzzylite's, from the same engines written as FLL): a disabled output
/// as a rule's first conclusion, NaN activation degrees (a NaN input, `seldom` of a degree above
/// 1), which pyfuzzylite's `Activated.degree` sets to 0, a zero-degree activation that changes a
/// bounded sum, `extremely` below the square root of the smallest double, an operator's class
/// name, and an Arc term under COGS.
/// Inputs and pyfuzzylite's outputs.
type Row = (&'static [f64], &'static [f64]);

#[test]
fn pyfuzzylite_edge_cases() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/pyfuzzylite_edges");
    const NAN: f64 = f64::NAN;
    let cases: &[(&str, &[Row])] = &[
        (
            "a_disabled_first_conclusion.fcl",
            &[
                (&[0.2], &[0.4541666666666666, NAN]),
                (&[0.8], &[0.4877192982456139, NAN]),
            ],
        ),
        (
            "a_disabled_first_conclusion_hedge.fcl",
            &[
                (&[0.2], &[0.4222222222222222, NAN]),
                (&[0.8], &[0.4759259259259258, NAN]),
            ],
        ),
        ("b_nan_input.fcl", &[(&[0.5], &[0.9995]), (&[NAN], &[NAN])]),
        (
            "b_nonfinite_degree.fcl",
            &[(&[0.25], &[0.5000000000000001]), (&[0.5], &[0.166667])],
        ),
        (
            "c_zero_degree_rule_skipped.fcl",
            &[(&[0.5], &[15.0]), (&[0.75], &[15.0]), (&[0.4], &[15.0])],
        ),
        (
            "e_extremely_underflow.fcl",
            &[(&[0.273], &[-1.0]), (&[0.2728], &[5e-323])],
        ),
        // `ACCU : UnboundedSum`, as fuzzylite's FclExporter writes it.
        (
            "r1_unboundedsum_name.fcl",
            &[(&[0.25], &[0.5]), (&[0.5], &[0.6666666666666666])],
        ),
        // An Arc (monotonic) term under COGS: a Tsukamoto output.
        (
            "r3_arc_tsukamoto_cogs.fcl",
            &[
                (&[0.25], &[0.33931639747704095]),
                (&[0.5], &[0.8333333333333334]),
                (&[0.75], &[0.20358983848622456]),
            ],
        ),
    ];
    let options = EngineOptions {
        semantics: Semantics::Fuzzylite,
        resolution: None,
    };
    let close = |a: f64, b: f64| (a.is_nan() && b.is_nan()) || (a - b).abs() <= 5e-10;
    for (file, rows) in cases {
        let path = dir.join(file);
        let module = compile(&path).unwrap_or_else(|e| panic!("{file}: {e}"));
        let mut engine = Engine::new(&module.blocks[0], &options).unwrap();
        let mut out = vec![0.0; engine.output_names().len()];
        for (inputs, expected) in rows.iter() {
            engine.evaluate(inputs, &mut out);
            assert!(
                out.iter().zip(expected.iter()).all(|(&a, &b)| close(a, b)),
                "{file} at {inputs:?}: {out:?}, pyfuzzylite {expected:?}"
            );
        }
    }
    // A corpus file with one input missing: pyfuzzylite gives 15 (rule 2 alone).
    let tipper = corpus().join("fuzzylite/cpp/examples/mamdani/matlab/tipper.fcl");
    let mut engine = Engine::new(&compile(&tipper).unwrap().blocks[0], &options).unwrap();
    let mut out = [0.0];
    engine.evaluate(&[5.0, NAN], &mut out);
    assert!(close(out[0], 14.999999999999998), "{out:?}");
}

/// fuzzylite's own `.fis` exports of the examples (`cpp/examples/**/*.fis`, next to each `.fcl`
/// of `INDEX.tsv`), read by the `.fis` front end and evaluated under `--semantics fuzzylite`
/// against the same pyfuzzylite `.fld` as the `.fcl`.
#[test]
fn fuzzylite_fis_exports_match_pyfuzzylite() {
    let root = corpus().join("fuzzylite");
    let index = std::fs::read_to_string(root.join("INDEX.tsv")).unwrap();
    let mut outcomes = Vec::new();
    for line in index.lines().skip(1) {
        let cols: Vec<&str> = line.split('\t').collect();
        let (example, fcl, fld) = (cols[0], cols[1], cols[3]);
        let fis = root.join(fcl).with_extension("fis");
        if !fis.exists() {
            continue;
        }
        let r = compare(&fis, &root.join(fld));
        outcomes.push(outcome(example.to_string(), r));
    }
    assert_eq!(outcomes.len(), 39);
    check("fuzzylite .fis exports", &outcomes, FIS_EXPECTED_FAIL);
}

/// The `.fis` exports expected not to pass, each with its reason (docs/conformance.md): what the
/// `.fis` format cannot say, so that fuzzylite's exporter writes something that means less.
const FIS_EXPECTED_FAIL: &[&str] = &[
    // `AggMethod='max'` written for a Sugeno output whose engine has `aggregation: none`: the
    // activations of one term are merged by max instead of summed (with 'sum': within 5e-10).
    "hybrid/tipper",
    "takagi-sugeno/octave/heart_disease_risk",
    "takagi-sugeno/octave/linear_tip_calculator",
    // Rules on an output variable (chained systems): `.fis` rules index inputs only, so the
    // export writes conditions of all zeros, a rule without a condition (E0121).
    "mamdani/Laundry",
    "mamdani/SimpleDimmerChained",
    "mamdani/SimpleDimmerInverse",
    // The toolkit's hedge digits (`.3`: μ³), read as the toolkit computes them; fuzzylite
    // reads them as its own hedges (`.3` extremely), as its `.fld` was made.
    "mamdani/octave/investment_portfolio",
    "takagi-sugeno/octave/sugeno_tip_calculator",
    // A `Function` term the exporter cannot write: `NumMFs=1` and no MF line (E0020).
    "takagi-sugeno/approximation",
    // `Range=[0 0]` written for the output (E0205).
    "takagi-sugeno/matlab/juggler",
];

/// How a `.fis` export that does not pass misses.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Miss {
    /// It does not read: the code and words of its first error.
    Refused(&'static str, &'static str),
    /// It evaluates: max |Δ| and values beyond 5e-10.
    Off(f64, usize),
}

/// Every `.fis` export of `FIS_EXPECTED_FAIL`, with what it gives (a change either way fails).
const FIS_MEASURED: &[(&str, Miss)] = &[
    ("hybrid/tipper", Miss::Off(3.2157258059999982, 320)),
    (
        "takagi-sugeno/octave/heart_disease_risk",
        Miss::Off(0.63508064516129, 48),
    ),
    (
        "takagi-sugeno/octave/linear_tip_calculator",
        Miss::Off(0.3582652415675689, 196),
    ),
    (
        "mamdani/Laundry",
        Miss::Refused("E0121", "rule with no condition"),
    ),
    (
        "mamdani/SimpleDimmerChained",
        Miss::Refused("E0121", "rule with no condition"),
    ),
    (
        "mamdani/SimpleDimmerInverse",
        Miss::Refused("E0121", "rule with no condition"),
    ),
    (
        "mamdani/octave/investment_portfolio",
        Miss::Off(1.185929289932858, 912),
    ),
    (
        "takagi-sugeno/octave/sugeno_tip_calculator",
        Miss::Off(3.801616668187501, 1904),
    ),
    (
        "takagi-sugeno/approximation",
        Miss::Refused("E0020", "NumMFs=1 but [Output2] defines 0 MFs"),
    ),
    (
        "takagi-sugeno/matlab/juggler",
        Miss::Refused("E0205", "`Range=[0 0]`: min must be below max"),
    ),
];

/// fuzzylite's reading of the toolkit's hedge digits (its `FisImporter`): `.2` very, `.05`
/// somewhat, `.3` extremely, `.4` very very, in conclusions too, all on the degree. fuzzyc reads
/// them as the toolkit computes them (μ^h in a condition, degree^(1/h) in a Sugeno conclusion).
fn fuzzylite_digits(block: &mut fuzzyc::ir::FunctionBlock) {
    use fuzzyc::ir::{Antecedent, Hedge};
    fn cond(a: &mut Antecedent) {
        match a {
            Antecedent::Is { hedges, .. } => {
                *hedges = hedges
                    .iter()
                    .flat_map(|h| match h {
                        Hedge::Power(30) => vec![Hedge::Extremely],
                        Hedge::Power(40) => vec![Hedge::Very, Hedge::Very],
                        h => vec![*h],
                    })
                    .collect();
            }
            Antecedent::Not { arg } => cond(arg),
            Antecedent::And { lhs, rhs } | Antecedent::Or { lhs, rhs } => {
                cond(lhs);
                cond(rhs);
            }
        }
    }
    for (_, rb) in block.rule_blocks.iter_mut() {
        for r in &mut rb.rules {
            cond(&mut r.antecedent);
            for c in &mut r.consequents {
                c.hedges = c
                    .hedges
                    .iter()
                    .flat_map(|h| match h {
                        Hedge::Somewhat => vec![Hedge::Very],
                        Hedge::Very => vec![Hedge::Somewhat],
                        Hedge::Root(30) => vec![Hedge::Extremely],
                        Hedge::Root(40) => vec![Hedge::Very, Hedge::Very],
                        h => vec![*h],
                    })
                    .collect();
            }
        }
    }
}

/// Each miss as measured; the three whose exporter wrote `AggMethod='max'` for a summed Sugeno
/// output match once that output is summed, and the two with the toolkit's hedge digits match
/// once the digits are read as fuzzylite reads them.
#[test]
fn fis_export_misses_as_measured() {
    let root = corpus().join("fuzzylite");
    let index = std::fs::read_to_string(root.join("INDEX.tsv")).unwrap();
    let row = |example: &str| -> (std::path::PathBuf, std::path::PathBuf) {
        let line = index
            .lines()
            .find(|l| l.split('\t').next() == Some(example))
            .unwrap();
        let cols: Vec<&str> = line.split('\t').collect();
        (root.join(cols[1]).with_extension("fis"), root.join(cols[3]))
    };
    let mut wrong = Vec::new();
    for (example, want) in FIS_MEASURED {
        let (fis, fld) = row(example);
        let text = std::fs::read_to_string(&fis).unwrap();
        let read = fuzzyc::front::compile(
            &fuzzyc::diag::SourceFile::new(fis.display().to_string(), &text),
            &Default::default(),
        );
        let got = match &read {
            Err(d) => {
                let e = d.iter().find(|d| d.is_error()).unwrap();
                match want {
                    Miss::Refused(code, words) if e.code == *code && e.message.contains(words) => {
                        *want
                    }
                    _ => Miss::Refused(e.code, "(other words)"),
                }
            }
            Ok(c) => match compare_module(&c.module, &fld) {
                Ok(_) => Miss::Off(0.0, 0),
                Err((e, None)) => panic!("{example}: {e}"),
                Err((_, Some((max, bad)))) => Miss::Off(max, bad),
            },
        };
        eprintln!("    (\"{example}\", {got:?}),");
        let same = match (got, want) {
            (Miss::Off(gm, gb), Miss::Off(m, b)) => gb == *b && (gm - m).abs() <= 1e-3 * m,
            _ => got == *want,
        };
        if !same {
            wrong.push(format!("{example}: {got:?}, expected {want:?}"));
        }
        if matches!(want, Miss::Off(..)) {
            let mut module = read.as_ref().unwrap().module.clone();
            let digits = example.contains("investment_portfolio")
                || example.contains("sugeno_tip_calculator");
            assert!(digits || text.contains("AggMethod='max'"), "{example}");
            if digits {
                fuzzylite_digits(&mut module.blocks[0]);
            }
            // The Sugeno outputs summed, as their engine has them (a hybrid export's Mamdani
            // output keeps `max`): the output's own ACCU wins over the system's.
            for (_, v) in module.blocks[0].variables.iter_mut() {
                if let Some(d) = v.defuzz.as_mut()
                    && d.method.is_some_and(|m| !m.is_integral())
                {
                    d.accu = Some(fuzzyc::ir::SNorm::Sum);
                }
            }
            let r = compare_module(&module, &fld);
            assert!(
                r.is_ok(),
                "{example} with its Sugeno outputs summed (and fuzzylite's hedges: {digits}): {r:?}"
            );
        }
    }
    assert!(wrong.is_empty(), "{wrong:#?}");
    let listed: Vec<&str> = FIS_MEASURED.iter().map(|m| m.0).collect();
    assert_eq!(listed, FIS_EXPECTED_FAIL);
}
