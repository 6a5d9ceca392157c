//! `.fis` files against Octave's fuzzy-logic-toolkit 0.4.6 (`tests/conformance/octave/`,
//! `PROVENANCE.md` there; `docs/conformance.md` has the table): every table row within 1e-9 of
//! the reference, relative to the output's range, under `--semantics octave` (tables `octave/`)
//! and `--semantics matlab` (tables `matlab/`), or the understood reason listed in [`KNOWN`].

use fuzzyc::diag::SourceFile;
use fuzzyc::front::{FrontOptions, compile};
use fuzzyc::interp::{Engine, EngineOptions};
use fuzzyc::ir::Semantics;
use std::path::{Path, PathBuf};

const TOLERANCE: f64 = 1e-9;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/conformance/octave")
}

/// Files that do not conform, each with its reason (checked: the file must fail as said).
const KNOWN: &[(&str, &str, Known)] = &[
    // The toolkit's own bisector returns the sample index of its search, not an x value
    // (`defuzz.m`, `bisector`: `crisp_x = midpoint`): the table holds indices 1 … 101.
    ("octave", "ops_prod", Known::BisectorIndex),
];

#[derive(Debug, Clone, Copy, PartialEq)]
enum Known {
    BisectorIndex,
}

struct Table {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

fn read_table(path: &Path) -> Table {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split('\t')
        .map(str::to_owned)
        .collect();
    let rows = lines
        .map(|l| {
            l.split('\t')
                .map(|v| match v {
                    "NaN" | "nan" => f64::NAN,
                    "Inf" => f64::INFINITY,
                    "-Inf" => f64::NEG_INFINITY,
                    v => v.parse().unwrap(),
                })
                .collect()
        })
        .collect();
    Table { header, rows }
}

fn fis_path(name: &str) -> PathBuf {
    for dir in ["toolkit", "own"] {
        let p = root().join("fis").join(dir).join(format!("{name}.fis"));
        if p.exists() {
            return p;
        }
    }
    panic!("no .fis for table {name}");
}

/// Largest |fuzzyc − reference| / output range over the table, and rows beyond tolerance.
fn compare(profile: &str, name: &str) -> Result<(f64, usize, usize), String> {
    let path = fis_path(name);
    let source = SourceFile::new(
        path.display().to_string(),
        std::fs::read_to_string(&path).unwrap(),
    );
    let checked = compile(&source, &FrontOptions::default())
        .map_err(|d| format!("{} diagnostics, first {}", d.len(), d[0].code))?;
    let block = &checked.module.blocks[0];
    let semantics = if profile == "octave" {
        Semantics::Octave
    } else {
        Semantics::Matlab
    };
    let mut engine = Engine::new(
        block,
        &EngineOptions {
            semantics,
            resolution: None,
        },
    )
    .map_err(|e| e[0].to_string())?;
    let table = read_table(&root().join(profile).join(format!("{name}.tsv")));
    let (ni, no) = (engine.input_names().len(), engine.output_names().len());
    assert_eq!(table.header.len(), ni + no, "{name}: columns");
    let ranges: Vec<f64> = block
        .outputs()
        .map(|(_, v)| v.range.map_or(1.0, |r| r.max - r.min))
        .collect();
    let mut out = vec![0.0; no];
    let (mut worst, mut bad) = (0.0f64, 0);
    for row in &table.rows {
        engine.evaluate(&row[..ni], &mut out);
        let mut row_bad = false;
        for o in 0..no {
            let (got, want) = (out[o], row[ni + o]);
            let err = if got.is_nan() && want.is_nan() {
                0.0
            } else {
                ((got - want) / ranges[o]).abs()
            };
            let err = if err.is_nan() { f64::INFINITY } else { err };
            worst = worst.max(err);
            row_bad |= err > TOLERANCE;
        }
        bad += row_bad as usize;
    }
    Ok((worst, bad, table.rows.len()))
}

fn tables(profile: &str) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(root().join(profile))
        .unwrap()
        .filter_map(|e| {
            let p = e.ok()?.path();
            if p.extension()? != "tsv" {
                return None;
            }
            Some(p.file_stem()?.to_string_lossy().into_owned())
        })
        .collect();
    names.sort();
    names
}

fn check_profile(profile: &str) {
    let mut failures = Vec::new();
    for name in tables(profile) {
        let known = KNOWN
            .iter()
            .find(|(p, n, _)| *p == profile && *n == name)
            .map(|k| k.2);
        let result = compare(profile, &name);
        eprintln!("{profile}\t{name}\t{result:?}");
        match (result, known) {
            (Ok((_, 0, _)), None) => {}
            (Ok((_, bad, _)), Some(Known::BisectorIndex)) if bad > 0 => {
                // Understood only if the reference really is an index.
                let t = read_table(&root().join(profile).join(format!("{name}.tsv")));
                let last = t.header.len() - 1;
                assert!(
                    t.rows
                        .iter()
                        .all(|r| r[last].fract() == 0.0 && (1.0..=101.0).contains(&r[last])),
                    "{name}: the toolkit's bisector was expected to give indices"
                );
            }
            (r, k) => failures.push(format!("{profile}/{name}: {r:?} (known: {k:?})")),
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn octave_profile_reproduces_the_toolkit() {
    check_profile("octave");
    // Every table is compared: the toolkit's six files and the project's nine.
    assert_eq!(tables("octave").len(), 15);
}

#[test]
fn matlab_profile_reproduces_fis_c() {
    check_profile("matlab");
    assert_eq!(tables("matlab").len(), 15);
}
