//! The fixed-point controller against the f64 interpreter at the same resolution: max |error|
//! ≤ 0.1 % of the output range on a grid of ≥ 10⁵ points, for every `rules/*.fcl` and every
//! code-generator fixture.

use fuzzyc::back::{GenOptions, accuracy};
use fuzzyc::diag::SourceFile;
use fuzzyc::front::{self, FrontOptions};
use fuzzyc::ir::DefuzzMethod;
use std::path::{Path, PathBuf};

fn files() -> Vec<PathBuf> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut files = Vec::new();
    for dir in ["rules", "tests/fixtures"] {
        for entry in std::fs::read_dir(root.join(dir)).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "fcl") {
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
        } else if path.extension().is_some_and(|e| e == "fcl") {
            out.push(path);
        }
    }
}

/// One file, one meaning: every corpus and `rules/` file the fixed-point back end builds gives
/// what the f64 interpreter gives under the same profile, at resolution 1000, within 0.1 % of
/// the output's range (one sample, range / 1000, for the defuzzifiers that pick a sample: COA
/// and the maxima). What it cannot build it refuses with a diagnostic, never silently.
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
                let bound = if picks_a_sample {
                    1e-3 + 1.0 / 1000.0
                } else {
                    1e-3
                };
                let bad = o.max_rel.is_nan() || o.max_rel > bound;
                failed |= bad;
                report.push_str(&format!(
                    "{}{name} {}.{}: {:.2e} of range\n",
                    if bad { "FAIL " } else { "" },
                    block.name,
                    o.name,
                    o.max_rel
                ));
            }
        }
    }
    eprintln!("{built} blocks built, {refused} refused\n{report}");
    assert!(!failed, "{report}");
    // The back end must build most of what the project ships, not refuse its way to green.
    assert!(built >= 20, "only {built} blocks built ({refused} refused)");
}
