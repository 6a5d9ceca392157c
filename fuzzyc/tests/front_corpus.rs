//! Every file of the peers' corpus reads under its detected dialect; the known-defective ones
//! give their precise diagnostic (`docs/language.md` §9).

use fuzzyc::diag::Diagnostic;
use fuzzyc::front::{self, FrontOptions};
use std::path::{Path, PathBuf};

fn corpus_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/conformance")
}

fn fcl_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .expect("corpus folder")
        .flatten()
        .collect();
    entries.sort_by_key(|e| e.path());
    for e in entries {
        let p = e.path();
        if p.is_dir() {
            fcl_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "fcl") {
            out.push(p);
        }
    }
}

/// (path relative to the corpus root, code it must produce, whether that code is an error).
/// `jfuzzylogic/fcl/s2.fcl` (UTF-8 BOM) is not listed: it must read clean.
const DEFECTIVE: &[(&str, &str, bool)] = &[
    // `DEFAULT = 0` without `:=` or `;`: jFuzzyLogic recovers, so do we (read as `:= 0;`).
    ("jfuzzylogic/tests/junit_functions.fcl", "W0009", false),
    // `RULEBLOCK` without a name: jFuzzyLogic recovers.
    ("jfuzzylogic/fcl/cinthia.fcl", "W0008", false),
    // Singleton output terms with no METHOD, so COG: jFuzzyLogic refuses ("neither both
    // discrete nor both continuous").
    ("jfuzzylogic/tests/junit1.fcl", "E0304", true),
    // The same two blocks as junit1 (jFuzzyLogic stops earlier, at the second block).
    ("jfuzzylogic/tests/junit2.fcl", "E0304", true),
    // Nine output terms all called `out1mf`.
    (
        "fuzzylite/cpp/examples/takagi-sugeno/matlab/juggler.fcl",
        "E0104",
        true,
    ),
];

fn compile(path: &Path) -> Result<front::Checked, Vec<Diagnostic>> {
    let bytes = std::fs::read(path).expect("read corpus file");
    let decoded = fuzzyc::diag::decode(path.display().to_string(), &bytes);
    if let Some(error) = decoded.error {
        return Err(vec![error]);
    }
    front::compile(&decoded.source, &FrontOptions::default())
}

fn show(ds: &[Diagnostic]) -> String {
    ds.iter()
        .map(|d| format!("{} {} at {:?}", d.code, d.message, d.span()))
        .collect::<Vec<_>>()
        .join("\n    ")
}

#[test]
fn corpus_reads_clean_except_known_defects() {
    let root = corpus_root();
    let mut files = Vec::new();
    for sub in [
        "fuzzylite/cpp/examples",
        "fuzzylite/derived/terms",
        "jfuzzylogic",
    ] {
        fcl_files(&root.join(sub), &mut files);
    }
    assert!(files.len() > 120, "corpus not found: {} files", files.len());
    let mut failures = Vec::new();
    for path in &files {
        let rel = path
            .strip_prefix(&root)
            .expect("under root")
            .to_string_lossy()
            .replace('\\', "/");
        let result = compile(path);
        let defect = DEFECTIVE.iter().find(|(p, _, _)| *p == rel);
        match (defect, result) {
            (None, Ok(_)) => {}
            (None, Err(ds)) => {
                failures.push(format!("{rel}: unexpected errors\n    {}", show(&ds)))
            }
            (Some((_, code, true)), Err(ds)) => {
                if !ds.iter().any(|d| d.code == *code && d.is_error()) {
                    failures.push(format!("{rel}: expected {code}, got\n    {}", show(&ds)));
                }
            }
            (Some((_, code, true)), Ok(_)) => {
                failures.push(format!("{rel}: expected error {code}, read clean"))
            }
            (Some((_, code, false)), Ok(c)) => {
                if !c.warnings.iter().any(|d| d.code == *code) {
                    failures.push(format!(
                        "{rel}: expected warning {code}, got\n    {}",
                        show(&c.warnings)
                    ));
                }
            }
            (Some((_, code, false)), Err(ds)) => failures.push(format!(
                "{rel}: expected warning {code}, got errors\n    {}",
                show(&ds)
            )),
        }
    }
    assert!(
        failures.is_empty(),
        "{} corpus failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
