//! The fixed-point controller against the f64 interpreter at the same resolution: max |error|
//! ≤ 0.1 % of the output range on a grid of ≥ 10⁵ points, for every `rules/*.fcl` and every
//! code-generator fixture.

use fuzzyc::back::{GenOptions, accuracy};
use fuzzyc::diag::SourceFile;
use fuzzyc::front::{self, FrontOptions};
use std::path::PathBuf;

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
        for block in &checked.module.blocks {
            let acc = accuracy::measure(block, &GenOptions::default())
                .unwrap_or_else(|d| panic!("{name}: {d:?}"));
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
