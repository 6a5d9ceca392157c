//! `fuzzy-macros` builds the compiler alone: a firmware crate that uses `fuzzy!` compiles none
//! of the toolchain's dependencies (`cargo tree -p fuzzy-macros -e normal`).

use std::process::Command;

/// Crates of the `fuzzyc` command and simulator that firmware builds must not pull in.
const TOOLCHAIN_ONLY: [&str; 9] = [
    "clap",
    "rayon",
    "indicatif",
    "plotters",
    "nalgebra",
    "csv",
    "toml",
    "tempfile",
    "criterion",
];

#[test]
fn the_macro_depends_on_the_compiler_only() {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    let out = Command::new(cargo)
        .args([
            "tree",
            "--offline",
            "-p",
            "fuzzy-macros",
            "-e",
            "normal",
            "--prefix",
            "none",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo tree runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let tree = String::from_utf8_lossy(&out.stdout);
    let crates: Vec<&str> = tree.lines().filter_map(|l| l.split(' ').next()).collect();
    assert!(crates.contains(&"fuzzyc"), "{tree}");
    let found: Vec<&&str> = TOOLCHAIN_ONLY
        .iter()
        .filter(|name| crates.contains(name))
        .collect();
    assert!(found.is_empty(), "fuzzy-macros pulls in {found:?}:\n{tree}");
}
