//! The `.fis` reader (`fuzzyc/src/front/fis.rs`): the toolkit's files and fuzzylite's exports
//! read clean; defective files give precise diagnostics, all at once, inside the file.

use fuzzyc::diag::{SourceFile, decode};
use fuzzyc::front::{FrontOptions, compile};
use fuzzyc::ir::{Antecedent, Dialect, Hedge, Shape};
use std::path::Path;

const TIPPER: &str = "[System]
Name='tip'
Type='mamdani'
Version=2.0
NumInputs=2
NumOutputs=1
NumRules=3
AndMethod='min'
OrMethod='max'
ImpMethod='min'
AggMethod='max'
DefuzzMethod='centroid'

[Input1]
Name='service'
Range=[0 10]
NumMFs=2
MF1='poor':'gaussmf',[1.5 0]
MF2='good':'gaussmf',[1.5 10]

[Input2]
Name='food'
Range=[0 10]
NumMFs=2
MF1='rancid':'trapmf',[0 0 1 3]
MF2='delicious':'trapmf',[7 9 10 10]

[Output1]
Name='tip'
Range=[0 30]
NumMFs=2
MF1='cheap':'trimf',[0 5 10]
MF2='generous':'trimf',[20 25 30]

[Rules]
1 1, 1 (1) : 2
2 0, 2 (0.5) : 1
-1 2, 2 (1) : 1
";

fn read(name: &str, text: &str) -> Result<fuzzyc::front::Checked, Vec<fuzzyc::diag::Diagnostic>> {
    compile(&SourceFile::new(name, text), &FrontOptions::default())
}

fn codes(text: &str) -> Vec<&'static str> {
    read("x.fis", text)
        .err()
        .unwrap()
        .iter()
        .map(|d| d.code)
        .collect()
}

#[test]
fn a_tipper_lowers_to_the_ir() {
    let m = read("tip.fis", TIPPER).unwrap().module;
    assert_eq!(m.dialect, Dialect::Fis);
    let b = &m.blocks[0];
    assert_eq!(b.inputs().count(), 2);
    let rb = &b.rule_blocks.as_slice()[0];
    assert_eq!(rb.rules.len(), 3);
    assert!(matches!(rb.rules[0].antecedent, Antecedent::Or { .. }));
    // `2 0`: the don't-care input is left out.
    assert!(matches!(rb.rules[1].antecedent, Antecedent::Is { .. }));
    assert_eq!(rb.rules[1].consequents[0].weight, 0.5);
    let Antecedent::And { lhs, .. } = &rb.rules[2].antecedent else {
        panic!()
    };
    assert!(matches!(&**lhs, Antecedent::Is { hedges, .. } if hedges == &[Hedge::Not]));
    let t = &b.terms.as_slice()[0];
    assert!(matches!(t.shape, Shape::Gaussian { .. }));
}

#[test]
fn detected_by_content_and_forced_by_dialect() {
    assert!(read("noext", TIPPER).is_ok());
    assert_eq!(fuzzyc::front::detect_dialect(TIPPER), Dialect::Fis);
    let forced = compile(
        &SourceFile::new("x.txt", "% comment\n".to_owned() + TIPPER),
        &FrontOptions {
            dialect: Some(Dialect::Fis),
        },
    );
    assert!(forced.is_ok());
}

#[test]
fn every_toolkit_and_own_file_reads_or_is_refused_precisely() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/conformance/octave/fis");
    for dir in ["toolkit", "own"] {
        for e in std::fs::read_dir(root.join(dir)).unwrap() {
            let p = e.unwrap().path();
            let text = std::fs::read_to_string(&p).unwrap();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            match read(&name, &text) {
                Ok(_) => {}
                Err(d) => assert!(
                    ["sugeno_tip_calculator.fis", "investment_portfolio.fis"].contains(&&*name)
                        && d.iter().all(|d| d.code == "E0121"),
                    "{name}: {d:?}"
                ),
            }
        }
    }
}

#[test]
fn fuzzylite_exports_read() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/conformance/fuzzylite/cpp/examples/mamdani/AllTerms.fis");
    let Ok(text) = std::fs::read_to_string(&root) else {
        return; // the shared corpus is not everywhere
    };
    let m = read("AllTerms.fis", &text).unwrap().module;
    assert_eq!(m.blocks[0].terms.len(), 40);
}

#[test]
fn truncated_files_report_what_is_missing() {
    let cut = &TIPPER[..TIPPER.find("[Rules]").unwrap()];
    assert_eq!(codes(cut), ["E0020"]);
    let cut = &TIPPER[..TIPPER.find("[Output1]").unwrap()];
    let c = codes(cut);
    assert!(c.contains(&"E0020"), "{c:?}");
    // A rule line cut short.
    let c = codes(&TIPPER.replace("-1 2, 2 (1) : 1", "-1 2, 2"));
    assert!(c.contains(&"E0001"), "{c:?}");
}

#[test]
fn binary_and_wrong_section_files() {
    let decoded = decode("x.fis", b"[System]\nName='a\0b'\n");
    assert!(decoded.error.is_some());
    assert_eq!(
        codes(&TIPPER.replace("[Input2]", "[Inputs2]")).first(),
        Some(&"E0020")
    );
    assert!(codes("FUNCTION_BLOCK x END_FUNCTION_BLOCK").contains(&"E0020"));
}

#[test]
fn out_of_range_indices_and_every_problem_at_once() {
    let bad = TIPPER
        .replace("1 1, 1 (1) : 2", "3 1, 1 (1) : 2")
        .replace("2 0, 2 (0.5) : 1", "2 0, 4 (1.5) : 3")
        .replace("'trimf',[0 5 10]", "'trimf',[10 5 0]")
        .replace("'gaussmf',[1.5 10]", "'mymf',[1.5 10]");
    let diags = read("x.fis", &bad).err().unwrap();
    let c: Vec<_> = diags.iter().map(|d| d.code).collect();
    for want in ["E0102", "E0207", "E0121", "E0201", "E0109"] {
        assert!(c.contains(&want), "{want} in {c:?}");
    }
    for d in &diags {
        assert!((d.span().end as usize) <= bad.len());
    }
    let custom = diags.iter().find(|d| d.code == "E0109").unwrap();
    assert!(custom.message.contains("mymf"));
}

#[test]
fn custom_methods_are_named() {
    let d = read("x.fis", &TIPPER.replace("'centroid'", "'mydefuzz'"))
        .err()
        .unwrap();
    assert_eq!(d[0].code, "E0301");
    assert!(d[0].message.contains("mydefuzz") && d[0].message.contains("M-file"));
}
