//! fuzzylite's own `.fll` files (`tests/conformance/fuzzylite/`, see its PROVENANCE.md) read by
//! the FLL front end and evaluated under the `fuzzylite` profile against the `.fld` files made
//! by fuzzylite from them: pyfuzzylite 8.0.6's for `pyfuzzylite/examples/**`, fuzzylite 6's
//! (C++) for `cpp/examples/**`, on the regenerated input grid, rows in order on one engine.
//! Tolerance: 1e-9 of the output's range, and never below the 5e-10 print rounding of the
//! `.fld`. `docs/conformance.md` has the table and the reason for every file that does not pass.

mod conformance_support;

use conformance_support::*;
use fuzzyc::interp::{Engine, EngineOptions};
use fuzzyc::ir::{Dialect, Semantics};
use std::path::{Path, PathBuf};

/// How one file compares with its `.fld`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Measure {
    rows: usize,
    /// The largest |Δ| over all rows and outputs (∞ for a NaN against a number).
    max_abs: f64,
    /// Values beyond the tolerance.
    bad: usize,
}

fn compare(fll: &Path, fld: &Path) -> Result<String, String> {
    let m = measure(fll, fld, |_| {})?;
    let detail = format!(
        "{} rows, max |Δ| {:.2e}, {} values off",
        m.rows, m.max_abs, m.bad
    );
    if m.bad == 0 { Ok(detail) } else { Err(detail) }
}

/// Compares `fll` (changed by `edit` first) with `fld` on the regenerated grid.
fn measure(
    fll: &Path,
    fld: &Path,
    edit: impl Fn(&mut fuzzyc::ir::FunctionBlock),
) -> Result<Measure, String> {
    let mut module = compile(fll)?;
    if module.dialect != Dialect::Fll {
        return Err(format!("read as {:?}, not FLL", module.dialect));
    }
    let block = module.blocks.first_mut().ok_or("no engine")?;
    edit(block);
    let block = &*block;
    let mut engine = Engine::new(
        block,
        &EngineOptions {
            semantics: Semantics::Fuzzylite,
            resolution: None,
        },
    )
    .map_err(|e| e[0].to_string())?;
    let table = read_table(fld, true)?;
    let ni = engine.input_names().len();
    let no = engine.output_names().len();
    let col = |name: &str| table.header.iter().position(|h| h == name);
    let in_cols: Vec<usize> = engine
        .input_names()
        .iter()
        .map(|n| col(n).ok_or(format!("input `{n}` not in the FLD header")))
        .collect::<Result<_, _>>()?;
    let out_cols: Vec<usize> = engine
        .output_names()
        .iter()
        .map(|n| col(n).ok_or(format!("output `{n}` not in the FLD header")))
        .collect::<Result<_, _>>()?;
    let tolerance: Vec<f64> = block
        .outputs()
        .map(|(_, v)| {
            let width = v.range.map_or(0.0, |r| r.max - r.min);
            if width.is_finite() {
                (1e-9 * width).max(5e-10)
            } else {
                5e-10
            }
        })
        .collect();
    let ranges: Vec<(f64, f64)> = block
        .inputs()
        .map(|(_, v)| v.range.map(|r| (r.min, r.max)).ok_or("input without range"))
        .collect::<Result<_, _>>()?;
    let r = ((1024f64).powf(1.0 / ni as f64) + 1e-9).floor() as usize;
    let steps = r - 1;
    if r.pow(ni as u32) != table.rows.len() {
        return Err(format!(
            "grid of {} rows, FLD has {}",
            r.pow(ni as u32),
            table.rows.len()
        ));
    }
    let mut idx = vec![0usize; ni];
    let mut inputs = vec![0.0; ni];
    let mut out = vec![0.0; no];
    let (mut max_abs, mut bad) = (0.0f64, 0usize);
    for row in &table.rows {
        for k in 0..ni {
            let (lo, hi) = ranges[k];
            inputs[k] = lo + idx[k] as f64 * (hi - lo) / steps as f64;
            let printed = row[in_cols[k]];
            if (inputs[k] - printed).abs() > 1e-6 * (1.0 + printed.abs()) {
                return Err(format!("grid mismatch: {} vs printed {printed}", inputs[k]));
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
            if (y.is_nan() && e.is_nan()) || y == e {
                continue;
            }
            let d = (y - e).abs();
            if d.is_nan() || d > tolerance[k] {
                bad += 1;
            }
            max_abs = max_abs.max(if d.is_nan() { f64::INFINITY } else { d });
        }
    }
    Ok(Measure {
        rows: table.rows.len(),
        max_abs,
        bad,
    })
}

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            files(&p, out);
        } else if p.extension().is_some_and(|e| e == "fll") {
            out.push(p);
        }
    }
}

fn run(set: &str, under: &str, expected_fail: &[&str], count: usize) {
    let root = corpus().join("fuzzylite");
    let mut all = Vec::new();
    files(&root.join(under), &mut all);
    let mut outcomes = Vec::new();
    for fll in &all {
        let name = fll
            .strip_prefix(root.join(under))
            .unwrap()
            .with_extension("")
            .display()
            .to_string();
        let fld = fll.with_extension("fld");
        let r = if fld.exists() {
            compare(fll, &fld)
        } else {
            compile(fll).map(|_| "reads clean; no .fld upstream".to_owned())
        };
        outcomes.push(match r {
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
        });
    }
    assert_eq!(outcomes.len(), count, "{set}: number of .fll files");
    check(set, &outcomes, expected_fail);
}

/// pyfuzzylite's examples against pyfuzzylite 8.0.6's `.fld` (the reference).
#[test]
fn pyfuzzylite_fll_match_pyfuzzylite_fld() {
    run(
        "pyfuzzylite .fll",
        "pyfuzzylite/examples",
        &[
            // Nine output terms named `out1mf` (E0104), as docs/language.md §9 requires.
            "takagi_sugeno/matlab/juggler",
            // Its FLD does not match its own FLL (PROVENANCE.md: parameters rounded later).
            "terms/discrete",
        ],
        61,
    );
}

/// This project's own engines against pyfuzzylite 8.0.6's values for them (`own/`, see
/// PROVENANCE.md): which activation methods conclude a rule of degree 0.
#[test]
fn own_fll_match_pyfuzzylite_fld() {
    run("own .fll", "own", &[], 2);
}

/// fuzzylite 6's C++ examples against their own (C++) `.fld`; `original/` has no `.fld`.
#[test]
fn cpp_fll_match_cpp_fld() {
    run("cpp .fll", "cpp/examples", CPP_EXPECTED_FAIL, 73);
}

/// Each with its reason in docs/conformance.md.
const CPP_EXPECTED_FAIL: &[&str] = &[
    // Nine output terms named `out1mf` (E0104).
    "takagi-sugeno/matlab/juggler",
    "original/takagi-sugeno/matlab/juggler",
    // fuzzylite 6's C++ quirks (PROVENANCE.md, INDEX.tsv `fll_cpp6_vs_fld_cpp6_v6emu`): rules
    // with an activation degree ≤ 1e-6 do not fire; MeanOfMaximum is the middle of the first
    // plateau. The same files pass against pyfuzzylite's `.fld` (the pyfuzzylite set).
    "mamdani/Laundry",
    "mamdani/matlab/tank",
    "mamdani/matlab/tipper",
    "mamdani/matlab/tipper1",
    "mamdani/octave/investment_portfolio",
    "takagi-sugeno/matlab/invkine1",
    "takagi-sugeno/matlab/invkine2",
    "takagi-sugeno/matlab/tanksg",
    "takagi-sugeno/matlab/tippersg",
    "takagi-sugeno/octave/sugeno_tip_calculator",
];

#[test]
fn juggler_fll_duplicate_term_names_are_rejected() {
    let path = corpus().join("fuzzylite/pyfuzzylite/examples/takagi_sugeno/matlab/juggler.fll");
    let err = compile(&path).unwrap_err();
    assert!(err.contains("E0104") && err.contains("out1mf"), "{err}");
}

/// fuzzylite 6 fires a rule only when `Op::isGt(degree, 0)`, i.e. when its degree is at least
/// fuzzylite's 1e-6 tolerance: the `.fll` activation `Threshold >= 1e-6` computes that.
fn fuzzylite6_threshold(block: &mut fuzzyc::ir::FunctionBlock) {
    for (_, rb) in block.rule_blocks.iter_mut() {
        assert!(rb.activation.is_general());
        rb.activation = fuzzyc::ir::Activation::Threshold {
            comparison: fuzzyc::ir::Comparison::Ge,
            value: 1e-6,
        };
    }
}

/// The C++ files that do not match their C++ `.fld` (`CPP_EXPECTED_FAIL` but juggler), with
/// what each measures as read (max |Δ|, values beyond the tolerance) and once fuzzylite 6's
/// rule threshold is emulated (values off then): every one but `Laundry` then matches.
/// `Laundry` (two `MeanOfMaximum 500` outputs, rules on an output) is not explained by the
/// threshold alone: fuzzylite 6 also takes a maximum's middle on the first maximal plateau,
/// which the interpreter does not compute (INDEX.tsv's emulation of both matches it to
/// 1.4e-14; docs/conformance.md).
const CPP_MEASURED: &[(&str, f64, usize, usize)] = &[
    ("mamdani/Laundry", 16.06938053097347, 44, 1036),
    ("mamdani/matlab/tank", 2.638321079939665e-6, 540, 0),
    ("mamdani/matlab/tipper", 2.0281525357823682e-5, 264, 0),
    ("mamdani/matlab/tipper1", 3.7179472208492825e-5, 376, 0),
    (
        "mamdani/octave/investment_portfolio",
        7.078199146803854e-6,
        26,
        0,
    ),
    (
        "takagi-sugeno/matlab/invkine1",
        1.5826923722386255e-3,
        1024,
        0,
    ),
    (
        "takagi-sugeno/matlab/invkine2",
        2.0088188437057397e-3,
        1011,
        0,
    ),
    ("takagi-sugeno/matlab/tanksg", 2.6448155481251234e-6, 542, 0),
    (
        "takagi-sugeno/matlab/tippersg",
        1.6820716347787368e-5,
        220,
        0,
    ),
    (
        "takagi-sugeno/octave/sugeno_tip_calculator",
        4.60017156811432e-6,
        30,
        0,
    ),
];

#[test]
fn cpp_misses_are_fuzzylite6s_quirks_as_measured() {
    let root = corpus().join("fuzzylite/cpp/examples");
    let mut got = Vec::new();
    for (name, ..) in CPP_MEASURED {
        let fll = root.join(format!("{name}.fll"));
        let fld = fll.with_extension("fld");
        let as_read = measure(&fll, &fld, |_| {}).unwrap();
        let emulated = measure(&fll, &fld, fuzzylite6_threshold).unwrap();
        eprintln!(
            "(\"{name}\", {:e}, {}, {}),",
            as_read.max_abs, as_read.bad, emulated.bad
        );
        got.push((*name, as_read.max_abs, as_read.bad, emulated.bad));
    }
    for ((name, max, bad, after), (_, gmax, gbad, gafter)) in CPP_MEASURED.iter().zip(&got) {
        assert!(
            (gmax - max).abs() <= 1e-3 * max && gbad == bad && gafter == after,
            "{name}: measured max |Δ| {gmax:e}, {gbad} off, {gafter} off emulated; expected \
             {max:e}, {bad}, {after}"
        );
    }
    let listed: Vec<&str> = CPP_MEASURED.iter().map(|m| m.0).collect();
    let expected: Vec<&str> = CPP_EXPECTED_FAIL
        .iter()
        .copied()
        .filter(|f| !f.contains("juggler"))
        .collect();
    assert_eq!(listed, expected);
}

/// pyfuzzylite's `terms/discrete.fld` was made before the `.fll`'s parameters were rounded to
/// three decimals (PROVENANCE.md): the difference it measures is that rounding's.
#[test]
fn discrete_differs_from_its_fld_by_the_rounding_of_its_parameters() {
    let fll = corpus().join("fuzzylite/pyfuzzylite/examples/terms/discrete.fll");
    let m = measure(&fll, &fll.with_extension("fld"), |_| {}).unwrap();
    assert!(
        m.bad == 681 && (m.max_abs - 7.575161392125995e-5).abs() <= 1e-3 * 7.6e-5,
        "{m:?}"
    );
}
