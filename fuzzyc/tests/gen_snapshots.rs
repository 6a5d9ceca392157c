//! Golden files of `fuzzyc gen` output (prettyplease) for every `rules/*.fcl` and code-generator
//! fixture (`.fcl`, and `.fis` read under the `matlab` profile): CI fails when the generated code
//! drifts.

use fuzzyc::back::{GenOptions, rust};
use fuzzyc::diag::SourceFile;
use std::path::PathBuf;

#[test]
fn generated_code_of_every_controller() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut files = Vec::new();
    for dir in ["rules", "tests/fixtures"] {
        for entry in std::fs::read_dir(root.join(dir)).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "fcl" || e == "fis") {
                files.push(path);
            }
        }
    }
    files.sort();
    for path in files {
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let file = path.file_name().unwrap().to_string_lossy().into_owned();
        let text = std::fs::read_to_string(&path).unwrap();
        let out = rust::compile(&SourceFile::new(name.clone(), text), &GenOptions::default())
            .unwrap_or_else(|d| panic!("{name}: {d:?}"));
        let code = rust::to_source(out.tokens(), &file);
        insta::assert_snapshot!(format!("gen_{name}"), code);
    }
}
