//! The fixed-point controller against the f64 interpreter at the same resolution: max |error|
//! ≤ 0.1 % of the output range on a grid of ≥ 10⁵ points, for every `rules/*.fcl` and every
//! code-generator fixture (`.fcl` and MATLAB `.fis`, the latter under the `matlab` profile).

use fuzzyc::back::{FixedEngine, GenOptions, accuracy};
use fuzzyc::diag::SourceFile;
use fuzzyc::front::{self, FrontOptions};
use fuzzyc::interp::{Engine, EngineOptions};
use fuzzyc::ir::{DefaultValue, DefuzzMethod, Semantics};
use std::path::{Path, PathBuf};

/// The files the controllers are read from: FCL and MATLAB `.fis`.
fn is_controller(path: &Path) -> bool {
    path.extension().is_some_and(|e| e == "fcl" || e == "fis")
}

fn files() -> Vec<PathBuf> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut files = Vec::new();
    for dir in ["rules", "tests/fixtures"] {
        for entry in std::fs::read_dir(root.join(dir)).unwrap() {
            let path = entry.unwrap().path();
            if is_controller(&path) {
                files.push(path);
            }
        }
    }
    files.sort();
    files
}

#[test]
fn every_controller_within_a_thousandth_of_its_range() {
    let files = files();
    assert!(files.len() >= 5, "{files:?}");
    let mut report = String::new();
    let mut failed = false;
    for path in files {
        let text = std::fs::read_to_string(&path).unwrap();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let checked = front::compile(
            &SourceFile::new(name.clone(), text),
            &FrontOptions::default(),
        )
        .unwrap_or_else(|d| panic!("{name}: {d:?}"));
        let options = GenOptions {
            semantics: Some(checked.module.dialect.into()),
            ..GenOptions::default()
        };
        for block in &checked.module.blocks {
            let acc =
                accuracy::measure(block, &options).unwrap_or_else(|d| panic!("{name}: {d:?}"));
            assert!(acc.points >= 100_000);
            for o in &acc.outputs {
                report.push_str(&format!(
                    "{name} {}.{}: {:.2e} of range over {} points\n",
                    block.name, o.name, o.max_rel, acc.points
                ));
                failed |= o.max_rel > 1e-3;
            }
        }
    }
    eprintln!("{report}");
    assert!(!failed, "{report}");
}

/// 24 inputs: 2^24 grid points would take hours, so the measure samples (and finishes).
#[test]
fn many_inputs_are_sampled_not_gridded() {
    let n = 24;
    let mut text = String::from("FUNCTION_BLOCK wide\nVAR_INPUT\n");
    for i in 0..n {
        text += &format!("  x{i} : REAL;\n");
    }
    text += "END_VAR\nVAR_OUTPUT y : REAL; END_VAR\n";
    for i in 0..n {
        text += &format!(
            "FUZZIFY x{i} RANGE := (0 .. 1); TERM lo := (0, 1) (1, 0); TERM hi := (0, 0) (1, 1); END_FUZZIFY\n"
        );
    }
    text += "DEFUZZIFY y RANGE := (0 .. 10); TERM a := (0, 0) (2, 1) (4, 0); TERM b := (6, 0) (8, 1) (10, 0);\n    METHOD : COG; DEFAULT := 0; END_DEFUZZIFY\nRULEBLOCK r AND : MIN; ACT : MIN; ACCU : MAX;\n";
    for i in 0..n {
        text += &format!("  RULE {} : IF x{i} IS lo THEN y IS a;\n", 2 * i + 1);
        text += &format!("  RULE {} : IF x{i} IS hi THEN y IS b;\n", 2 * i + 2);
    }
    text += "END_RULEBLOCK\nEND_FUNCTION_BLOCK\n";
    let checked = front::compile(&SourceFile::new("wide.fcl", text), &FrontOptions::default())
        .unwrap_or_else(|d| panic!("{d:?}"));
    let acc = accuracy::measure(&checked.module.blocks[0], &GenOptions::default()).unwrap();
    assert_eq!((acc.points, acc.per_axis), (accuracy::GRID_POINTS, 0));
    assert!(acc.outputs[0].max_rel <= 1e-3, "{:?}", acc.outputs);
}

fn fcl_files_under(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            fcl_files_under(&path, out);
        } else if is_controller(&path) {
            out.push(path);
        }
    }
}

/// fuzzylite's `.fis` exports of MATLAB's ANFIS and Sugeno examples whose `linear` conclusions
/// lie far outside the output's range, so that the μ tolerance of the input tables (2^-13)
/// moves the weighted average by more than 0.1 % of the range (both copies of each, in
/// `takagi-sugeno/matlab/` and `original/takagi-sugeno/matlab/`; `slcpp1` only in the former,
/// the latter is defective). Tighter input tables shrink it in proportion (2^-18: `invkine1`
/// 0.73 %, `slcpp1` 0.21 %, `fpeaks` 0.010 %).
const AMPLIFIED: &[&str] = &[
    "takagi-sugeno/matlab/fpeaks.fis",
    "takagi-sugeno/matlab/invkine1.fis",
    "takagi-sugeno/matlab/invkine2.fis",
    "takagi-sugeno/matlab/slcpp1.fis",
    "takagi-sugeno/matlab/sugeno1.fis",
];

/// One file, one meaning: every corpus and `rules/` file (`.fcl` and `.fis`) the fixed-point
/// back end builds gives what the f64 interpreter gives under the same profile, at resolution
/// 1000, within 0.1 % of the output's range (plus one sample, range / 1000, or range / 999 on
/// the toolbox's grid with both ends, for the defuzzifiers that pick a sample: COA and the
/// maxima). What it cannot build it refuses with a diagnostic, never silently.
#[test]
fn every_corpus_file_means_the_same_in_both_backends() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut paths = Vec::new();
    for dir in ["rules", "tests/conformance", "tests/fixtures"] {
        fcl_files_under(&root.join(dir), &mut paths);
    }
    let (mut built, mut refused) = (0, 0);
    let mut report = String::new();
    let mut failed = false;
    let mut amplified = Vec::new();
    for path in &paths {
        let text = std::fs::read_to_string(path).unwrap();
        let name = path.strip_prefix(&root).unwrap().display().to_string();
        let Ok(checked) = front::compile(
            &SourceFile::new(name.clone(), text),
            &FrontOptions::default(),
        ) else {
            continue; // known-defective peer files: front_corpus checks their diagnostics
        };
        let options = GenOptions {
            resolution: Some(1000),
            semantics: Some(checked.module.dialect.into()),
            ..GenOptions::default()
        };
        for block in &checked.module.blocks {
            let acc = match accuracy::measure_on(block, &options, 2000) {
                Ok(acc) => acc,
                Err(diags) => {
                    assert!(
                        diags
                            .iter()
                            .any(|d| d.is_error() && d.code.starts_with("E0")),
                        "{name}: refused without an error: {diags:?}"
                    );
                    refused += 1;
                    report.push_str(&format!(
                        "refused {name} {}: {}\n",
                        block.name, diags[0].message
                    ));
                    continue;
                }
            };
            built += 1;
            for o in &acc.outputs {
                let var = block
                    .variables
                    .iter()
                    .find(|(_, v)| v.name == o.name)
                    .unwrap()
                    .1;
                let picks_a_sample = var.defuzz.as_ref().and_then(|d| d.method).is_some_and(|m| {
                    matches!(
                        m,
                        DefuzzMethod::Coa | DefuzzMethod::Mm | DefuzzMethod::Lm | DefuzzMethod::Rm
                    )
                });
                let toolbox = checked.module.dialect == fuzzyc::ir::Dialect::Fis;
                let bound = if picks_a_sample {
                    1e-3 + 1.0 / if toolbox { 999.0 } else { 1000.0 }
                } else {
                    1e-3
                };
                let mut bad = o.max_rel.is_nan() || o.max_rel > bound;
                if bad && toolbox && picks_a_sample {
                    // A near tie between two maxima (or at the half-area point) picks the other
                    // sample: allowed at no more than 0.1 % of the points (see
                    // `every_fis_design_matches_the_matlab_profile_at_the_default_resolution`).
                    let k = acc.outputs.iter().position(|x| x.name == o.name).unwrap();
                    let (errors, points) = grid_errors(block, &options, 2000, |_| bound);
                    bad = errors[k].2 * 1000 > points;
                    report.push_str(&format!(
                        "  near ties: {} of {points} points beyond {bound:.1e}\n",
                        errors[k].2
                    ));
                }
                // Sugeno `linear` conclusions far outside the output's range (fitted models
                // extrapolated where their rule barely fires) multiply the 2^-13 μ tolerance of
                // the piecewise-linear input tables: `Σ w·z / Σ w` moves by Δw·|z − result| / Σ w.
                let known = AMPLIFIED.iter().any(|k| name.ends_with(k));
                if bad && known {
                    amplified.push(name.clone());
                }
                failed |= bad && !known;
                report.push_str(&format!(
                    "{}{name} {}.{}: {:.2e} of range\n",
                    if bad && !known {
                        "FAIL "
                    } else if bad {
                        "known "
                    } else {
                        ""
                    },
                    block.name,
                    o.name,
                    o.max_rel
                ));
            }
        }
    }
    eprintln!("{built} blocks built, {refused} refused\n{report}");
    assert!(!failed, "{report}");
    amplified.sort();
    amplified.dedup();
    // Each one in both copies (the `original/` ones are the toolbox's zero-padded files).
    let matched = |k: &&str| amplified.iter().filter(|n| n.ends_with(k)).count();
    let counts: Vec<usize> = AMPLIFIED.iter().map(matched).collect();
    assert_eq!(
        counts,
        [2, 2, 2, 2, 2],
        "the known amplified files changed: {amplified:?}\n{report}"
    );
    // The back end must build most of what the project ships, not refuse its way to green.
    assert!(built >= 20, "only {built} blocks built ({refused} refused)");
}

/// Worst errors of the fixed-point engine against the interpreter on a grid of at least
/// `min_points` over the inputs' ranges (inputs rounded to the fixed type first), per output:
/// (name, max |error| / range, points beyond `sample_bound(output)` of the range, points).
fn grid_errors(
    block: &fuzzyc::ir::FunctionBlock,
    options: &GenOptions,
    min_points: usize,
    bound: impl Fn(usize) -> f64,
) -> (Vec<(String, f64, usize)>, usize) {
    let mut fixed = FixedEngine::new(block, options).unwrap_or_else(|d| panic!("{d:?}"));
    let tables = fixed.tables().clone();
    let mut oracle = Engine::new(
        block,
        &EngineOptions {
            semantics: options.semantics.unwrap_or_default(),
            resolution: Some(tables.resolution),
        },
    )
    .unwrap();
    let fx = tables.fixed;
    let ranges: Vec<(f64, f64)> = tables
        .input_vars
        .iter()
        .map(|&v| {
            let r = block.variables[v].range.unwrap();
            (r.min, r.max)
        })
        .collect();
    let spans: Vec<f64> = tables
        .output_vars
        .iter()
        .map(|&v| {
            let r = block.variables[v].range.unwrap();
            r.max - r.min
        })
        .collect();
    let n = ranges.len() as u32;
    let mut per_axis = 2usize;
    while per_axis.pow(n) < min_points {
        per_axis += 1;
    }
    let points = per_axis.pow(n);
    let mut worst: Vec<(String, f64, usize)> = tables
        .output_vars
        .iter()
        .map(|&v| (block.variables[v].name.clone(), 0.0, 0))
        .collect();
    let (mut x, mut a, mut b) = (
        vec![0.0; ranges.len()],
        vec![0.0; worst.len()],
        vec![0.0; worst.len()],
    );
    for p in 0..points {
        let mut rest = p;
        for (d, xd) in x.iter_mut().enumerate().rev() {
            let (lo, hi) = ranges[d];
            let t = (rest % per_axis) as f64 / (per_axis - 1) as f64;
            rest /= per_axis;
            *xd = fx.from_raw(fx.to_raw(lo + (hi - lo) * t));
        }
        fixed.evaluate(&x, &mut a);
        oracle.evaluate(&x, &mut b);
        for (k, w) in worst.iter_mut().enumerate() {
            let rel = (a[k] - b[k]).abs() / spans[k];
            let rel = if rel.is_nan() { f64::INFINITY } else { rel };
            w.1 = w.1.max(rel);
            w.2 += usize::from(rel > bound(k));
        }
    }
    (worst, points)
}

/// The `.fis` designs the fixed-point back end builds: the conformance set's and the fixture.
fn fis_designs() -> Vec<PathBuf> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut paths = Vec::new();
    fcl_files_under(&root.join("tests/conformance/octave/fis"), &mut paths);
    paths.push(root.join("tests/fixtures/gen_tipper.fis"));
    paths.retain(|p| p.extension().is_some_and(|e| e == "fis"));
    paths
}

/// Firmware from a MATLAB design: every conformance `.fis` under the `matlab` profile at its
/// default resolution (101 samples, both ends included), on ≥ 10⁵ grid points. Centroid and
/// wtaver outputs stay within 0.1 % of the range everywhere. The defuzzifiers that pick a
/// sample (bisector, mom, som, lom) stay within 0.1 % plus one sample (1 % of the range at 101
/// samples) except at near ties between two maxima or across the half-area point, where the
/// μ quantization (2^-24) and the piecewise-linear input tables (μ within 2^-13) pick the other
/// plateau: at most 0.1 % of the points. The files it cannot build are listed with the
/// construct it names.
#[test]
fn every_fis_design_matches_the_matlab_profile_at_the_default_resolution() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut report = String::new();
    let (mut failed, mut built, mut refused) = (false, Vec::new(), Vec::new());
    for path in fis_designs() {
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let text = std::fs::read_to_string(&path).unwrap();
        let shown = path.strip_prefix(&root).unwrap().display().to_string();
        let checked = match front::compile(&SourceFile::new(shown, text), &FrontOptions::default())
        {
            Ok(c) => c,
            Err(d) => {
                let code = d.iter().find(|d| d.is_error()).unwrap().code;
                refused.push(format!("{name}: {code}"));
                continue;
            }
        };
        assert_eq!(checked.module.dialect, fuzzyc::ir::Dialect::Fis);
        let options = GenOptions {
            semantics: Some(Semantics::Matlab),
            ..GenOptions::default()
        };
        let block = &checked.module.blocks[0];
        if let Err(d) = FixedEngine::new(block, &options) {
            let e = d.iter().find(|d| d.is_error()).unwrap();
            assert_eq!(e.code, "E0701", "{name}: {d:?}");
            refused.push(format!("{name}: {}", e.code));
            report.push_str(&format!("refused {name}: {}\n", e.message));
            continue;
        }
        assert_eq!(
            FixedEngine::new(block, &options)
                .unwrap()
                .tables()
                .resolution,
            101
        );
        let pickers: Vec<bool> = block
            .outputs()
            .map(|(_, v)| {
                v.defuzz.as_ref().and_then(|d| d.method).is_some_and(|m| {
                    matches!(
                        m,
                        DefuzzMethod::Coa | DefuzzMethod::Mm | DefuzzMethod::Lm | DefuzzMethod::Rm
                    )
                })
            })
            .collect();
        let bound = |k: usize| {
            if pickers[k] { 1e-3 + 1.0 / 100.0 } else { 1e-3 }
        };
        let (errors, points) = grid_errors(block, &options, 100_000, bound);
        built.push(name.clone());
        for (k, (out, max_rel, over)) in errors.iter().enumerate() {
            let bad = if pickers[k] {
                *over * 1000 > points
            } else {
                *over > 0
            };
            failed |= bad;
            report.push_str(&format!(
                "{}{name}.{out}: max {max_rel:.2e} of range, {over} of {points} points beyond {:.1e}\n",
                if bad { "FAIL " } else { "" },
                bound(k)
            ));
        }
    }
    eprintln!("{report}");
    assert!(!failed, "{report}");
    built.sort();
    refused.sort();
    assert_eq!(
        built,
        [
            "cubic_approximator",
            "defuzz_lom",
            "defuzz_mom",
            "defuzz_som",
            "dsigmf",
            "gen_tipper",
            "heart_disease_risk",
            "linear_tip_calculator",
            "mamdani_tip_calculator",
            "mf_all",
            "negated",
            "ops_prod",
            "sugeno_const",
            "sugeno_linear",
        ],
        "{report}"
    );
    assert_eq!(
        refused,
        [
            "investment_portfolio: E0701",
            "multi_out: E0701",
            "sugeno_multi: E0701",
            "sugeno_tip_calculator: E0701",
        ],
        "{report}"
    );
}

/// A negated Mamdani conclusion (`.fis` output index `−k`, the complement 1 − μ of output MF k)
/// concludes a term of the tables' own, tabulated as `1 − μ` at the output's samples, after the
/// block's terms: `negated.fis` negates five MFs. Its accuracy is measured with the other
/// designs above.
#[test]
fn a_negated_conclusion_is_a_table_of_its_own() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let path = root.join("tests/conformance/octave/fis/own/negated.fis");
    let text = std::fs::read_to_string(&path).unwrap();
    let checked = front::compile(
        &SourceFile::new("negated.fis", text),
        &FrontOptions::default(),
    )
    .unwrap();
    let block = &checked.module.blocks[0];
    let options = GenOptions {
        semantics: Some(Semantics::Matlab),
        ..GenOptions::default()
    };
    let fixed = FixedEngine::new(block, &options).unwrap();
    let tables = fixed.tables();
    let n = block.terms.len();
    assert_eq!(tables.n_terms, n + 5);
    // power: low mid high, then NOT low, NOT mid, NOT high; brake: off on, NOT off, NOT on.
    let power: Vec<usize> = tables.outputs[0]
        .terms
        .iter()
        .map(|&t| t as usize)
        .collect();
    let brake: Vec<usize> = tables.outputs[1]
        .terms
        .iter()
        .map(|&t| t as usize)
        .collect();
    assert_eq!(power.len(), 6, "{power:?}");
    assert_eq!(brake.len(), 4, "{brake:?}");
    assert!(power[3..].iter().chain(&brake[2..]).all(|&t| t >= n));
    // The complement of `high` (trapmf [60 80 100 101]) is 1 at the range's minimum.
    let o = &tables.outputs[0];
    let (start, off) = (o.starts[5] as usize, o.offsets[5] as usize);
    assert_eq!(start, 0);
    assert_eq!(o.mu[off], fuzzy_runtime::ONE);
}

/// Under `matlab`, a Sugeno output some rule leaves out (output index 0) is divided by every
/// rule's firing strength (fis.c): the runtime sums per output, so the generator refuses it,
/// naming the output; under `octave` (the toolkit: per output) that is not a reason (it needs a
/// `DEFAULT` there for the nothing-fired NaN, another refusal).
#[test]
fn a_sugeno_output_left_out_by_a_rule_is_refused_under_matlab() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let path = root.join("tests/conformance/octave/fis/own/sugeno_multi.fis");
    let text = std::fs::read_to_string(&path).unwrap();
    let checked = front::compile(
        &SourceFile::new("sugeno_multi.fis", text),
        &FrontOptions::default(),
    )
    .unwrap();
    let block = &checked.module.blocks[0];
    let matlab = GenOptions {
        semantics: Some(Semantics::Matlab),
        ..GenOptions::default()
    };
    let d = FixedEngine::new(block, &matlab).err().unwrap();
    let messages: Vec<&str> = d.iter().map(|d| d.message.as_str()).collect();
    assert_eq!(d.len(), 2, "{messages:#?}");
    for (d, out) in d.iter().zip(["steer", "gas"]) {
        assert_eq!(d.code, "E0701");
        assert!(
            d.message.contains(&format!(
                "under the matlab profile, a rule that leaves the Sugeno output `{out}` out"
            )) && d.message.contains("wtaver"),
            "{}",
            d.message
        );
    }
    let octave = GenOptions {
        semantics: Some(Semantics::Octave),
        ..GenOptions::default()
    };
    let d = FixedEngine::new(block, &octave).err().unwrap_or_default();
    assert!(d.iter().all(|d| !d.message.contains("leaves")), "{d:?}");
}

/// The `octave` profile's own defuzzifiers in the tables: the trapezoid-rule centroid (with a
/// `DEFAULT`, since the toolkit's nothing-fired NaN has no fixed-point value and is refused
/// without one) and the leftmost / rightmost maximum.
#[test]
fn the_octave_profile_is_tabulated_where_it_has_a_value() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let options = GenOptions {
        semantics: Some(Semantics::Octave),
        ..GenOptions::default()
    };
    let read = |file: &str| {
        let text = std::fs::read_to_string(root.join(file)).unwrap();
        front::compile(&SourceFile::new(file, text), &FrontOptions::default()).unwrap()
    };
    let mut tip = read("tests/conformance/octave/fis/toolkit/mamdani_tip_calculator.fis");
    let block = &mut tip.module.blocks[0];
    let diags = FixedEngine::new(block, &options).unwrap_err();
    assert!(
        diags[0]
            .message
            .contains("without DEFAULT under the octave profile"),
        "{diags:?}"
    );
    let outputs: Vec<_> = block.outputs().map(|(h, _)| h).collect();
    for h in outputs {
        block.variables.get_mut(h).defuzz.as_mut().unwrap().default = DefaultValue::Value(0.0);
    }
    let (errors, _) = grid_errors(block, &options, 20_000, |_| 1e-3);
    for (out, max_rel, over) in &errors {
        assert_eq!(*over, 0, "{out}: {max_rel:e}");
    }
    for file in ["defuzz_som", "defuzz_lom", "defuzz_mom"] {
        let c = read(&format!("tests/conformance/octave/fis/own/{file}.fis"));
        let (errors, points) = grid_errors(&c.module.blocks[0], &options, 20_000, |_| 1e-3 + 0.01);
        for (out, max_rel, over) in &errors {
            assert!(
                over * 1000 <= points,
                "{file}.{out}: {over} points, max {max_rel:e}"
            );
        }
    }
}

/// A `.fis` of two inputs, `rules` and the given `[System]` methods and output MFs.
fn fis_text(kind: &str, methods: &str, output: &str, rules: &str) -> String {
    format!(
        "[System]\nName='t'\nType='{kind}'\nNumInputs=2\nNumOutputs=1\nNumRules={}\n{methods}\n\n\
         [Input1]\nName='a'\nRange=[0 10]\nNumMFs=3\nMF1='lo':'trimf',[-5 0 5]\n\
         MF2='mid':'gaussmf',[2 5]\nMF3='hi':'trapmf',[5 8 10 12]\n\n\
         [Input2]\nName='b'\nRange=[-1 1]\nNumMFs=2\nMF1='neg':'zmf',[-1 0.5]\n\
         MF2='pos':'smf',[-0.5 1]\n\n[Output1]\nName='y'\nRange=[-20 40]\n{output}\n\n\
         [Rules]\n{rules}\n",
        rules.lines().count()
    )
}

/// What no conformance file the back end builds uses: `wtsum` over constants (the sum may
/// leave the range), `probor` aggregation (one rule per term), `sum` aggregation under `prod`,
/// and a rule weight; all within 0.1 % of the range at the default resolution.
#[test]
fn toolbox_methods_beyond_the_conformance_files() {
    let sugeno =
        "NumMFs=3\nMF1='n':'constant',[-20]\nMF2='z':'constant',[5]\nMF3='p':'constant',[40]";
    let mamdani = "NumMFs=3\nMF1='n':'trimf',[-20 -10 5]\nMF2='z':'gaussmf',[6 10]\n\
                   MF3='p':'trapmf',[20 30 40 45]";
    let rules = "1 1, 1 (1) : 1\n2 0, 2 (0.6) : 1\n3 2, 3 (1) : 2\n-1 2, 2 (1) : 1";
    let one_rule_per_term = "1 1, 1 (1) : 1\n2 0, 2 (0.6) : 1\n3 2, 3 (1) : 2";
    let cases = [
        (
            "wtsum",
            fis_text(
                "sugeno",
                "AndMethod='prod'\nOrMethod='probor'\nImpMethod='prod'\nAggMethod='sum'\nDefuzzMethod='wtsum'",
                sugeno,
                rules,
            ),
        ),
        (
            "probor",
            fis_text(
                "mamdani",
                "AndMethod='min'\nOrMethod='max'\nImpMethod='prod'\nAggMethod='probor'\nDefuzzMethod='centroid'",
                mamdani,
                one_rule_per_term,
            ),
        ),
        (
            "sum",
            fis_text(
                "mamdani",
                "AndMethod='min'\nOrMethod='max'\nImpMethod='prod'\nAggMethod='sum'\nDefuzzMethod='centroid'",
                mamdani,
                rules,
            ),
        ),
    ];
    let options = GenOptions {
        semantics: Some(Semantics::Matlab),
        ..GenOptions::default()
    };
    for (name, text) in cases {
        let checked = front::compile(
            &SourceFile::new(format!("{name}.fis"), text),
            &FrontOptions::default(),
        )
        .unwrap_or_else(|d| panic!("{name}: {d:?}"));
        let block = &checked.module.blocks[0];
        let (errors, points) = grid_errors(block, &options, 100_000, |_| 1e-3);
        eprintln!("{name}: {errors:?} over {points} points");
        assert_eq!(errors[0].2, 0, "{name}: {errors:?}");
    }
    // wtsum leaves the range: two rules on `p` can give 80 (inside I16F16, outside [-20, 40]).
    let text = fis_text(
        "sugeno",
        "AndMethod='prod'\nOrMethod='probor'\nImpMethod='prod'\nAggMethod='sum'\nDefuzzMethod='wtsum'",
        sugeno,
        "3 0, 3 (1) : 1\n0 2, 3 (1) : 1",
    );
    let checked =
        front::compile(&SourceFile::new("wide.fis", text), &FrontOptions::default()).unwrap();
    let mut fixed = FixedEngine::new(&checked.module.blocks[0], &options).unwrap();
    let mut y = [0.0];
    fixed.evaluate(&[10.0, 1.0], &mut y);
    assert!((y[0] - 80.0).abs() < 1e-3, "{y:?}");
    // ... and beyond the fixed type it is refused, naming the sum.
    let text = fis_text(
        "sugeno",
        "AndMethod='prod'\nOrMethod='probor'\nImpMethod='prod'\nAggMethod='sum'\nDefuzzMethod='wtsum'",
        "NumMFs=1\nMF1='big':'constant',[20000]",
        "1 0, 1 (1) : 1\n2 0, 1 (1) : 1",
    );
    let text = text.replace("Range=[-20 40]", "Range=[0 30000]");
    let checked =
        front::compile(&SourceFile::new("huge.fis", text), &FrontOptions::default()).unwrap();
    let diags = FixedEngine::new(&checked.module.blocks[0], &options).unwrap_err();
    assert!(diags[0].message.contains("wtsum"), "{diags:?}");
}
