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
    // The toolkit's `evalfis` stops with an error on a row where no rule concluding a Sugeno
    // output fired (`aggregate_output_sugeno.m` leaves it empty: "next_agg_output(1,_): out of
    // bound"); `fis_octave.m` writes NaN for the whole row there. fuzzyc gives that output its
    // 0/0 = NaN and the others their values: those rows are checked for the NaN, the rest
    // within tolerance.
    ("octave", "sugeno_multi", Known::ToolkitStops(32)),
];

#[derive(Debug, Clone, Copy, PartialEq)]
enum Known {
    BisectorIndex,
    /// This many rows the toolkit could not evaluate (all NaN in the table).
    ToolkitStops(usize),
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

/// Largest |fuzzyc − reference| / output range over the table, rows beyond tolerance, and rows.
fn compare(profile: &str, name: &str) -> Result<(f64, usize, usize), String> {
    compare_rows(profile, name).map(|(worst, bad, _, rows)| (worst, bad, rows))
}

/// [`compare`], and the rows the toolkit did not evaluate (all NaN in the table), where fuzzyc
/// must give NaN for some output (and is not compared otherwise).
fn compare_rows(profile: &str, name: &str) -> Result<(f64, usize, usize, usize), String> {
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
    let (mut worst, mut bad, mut stopped) = (0.0f64, 0, 0);
    for row in &table.rows {
        engine.evaluate(&row[..ni], &mut out);
        if row[ni..].iter().all(|v| v.is_nan()) && out.iter().any(|v| !v.is_nan()) {
            stopped += 1;
            bad += usize::from(out.iter().all(|v| !v.is_nan()));
            continue;
        }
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
    Ok((worst, bad, stopped, table.rows.len()))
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
            (Ok((_, 0, _)), Some(Known::ToolkitStops(n))) => {
                let (_, _, stopped, _) = compare_rows(profile, &name).unwrap();
                assert_eq!(stopped, n, "{name}: rows the toolkit stopped on");
            }
            (r, k) => failures.push(format!("{profile}/{name}: {r:?} (known: {k:?})")),
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn octave_profile_reproduces_the_toolkit() {
    check_profile("octave");
    // Every table is compared: the toolkit's six files and the project's eleven.
    assert_eq!(tables("octave").len(), 17);
}

#[test]
fn matlab_profile_reproduces_fis_c() {
    check_profile("matlab");
    assert_eq!(tables("matlab").len(), 17);
}

/// `sugeno_multi`'s rules leave outputs out (index 0). The toolkit divides each output's
/// `wtaver` by the strengths of the rules concluding it, fis.c by those of every rule (its
/// `matlab/` table is made by `scripts/conformance/fis_matlab/fisc_sugeno.m`, PROVENANCE.md):
/// the two tables, each matched by its profile above, differ by a tenth of the range or more.
/// Where only rules leaving `steer` out fire, fis.c gives 0 (Σ w·z = 0 over a total that is
/// not), not the middle of the range (2), and the toolkit NaN (0/0).
#[test]
fn fis_c_divides_a_sugeno_output_by_every_rule() {
    let read = |p: &str| read_table(&root().join(p).join("sugeno_multi.tsv"));
    let (octave, matlab) = (read("octave"), read("matlab"));
    for (col, range) in [(2, 24.0), (3, 5.0)] {
        let (mut worst, mut differ) = (0.0f64, 0);
        for (a, b) in octave.rows.iter().zip(&matlab.rows) {
            let d = (a[col] - b[col]).abs() / range;
            if d.is_finite() {
                worst = worst.max(d);
            }
            differ += usize::from(d.is_nan() || d > TOLERANCE);
        }
        eprintln!(
            "{}: max {worst:.3} of the range, {differ} rows",
            octave.header[col]
        );
        assert!(worst > 0.1 && differ >= 300, "{}", octave.header[col]);
    }
    let zero = octave
        .rows
        .iter()
        .zip(&matlab.rows)
        .filter(|(a, b)| a[2].is_nan() && b[2] == 0.0)
        .count();
    eprintln!("steer: {zero} rows NaN in the toolkit, 0 in fis.c");
    assert!(zero >= 10, "{zero}");
}
