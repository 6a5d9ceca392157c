//! Shared helpers of the integration tests: the corpus, and the checks every result must pass.
#![allow(dead_code)]

pub mod constructs;

use fuzzyc::diag::{self, Diagnostic, SourceFile};
use fuzzyc::front::{self, FrontOptions};
use std::path::{Path, PathBuf};

/// `tests/conformance` at the workspace root.
pub fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/conformance")
}

/// Every `.fcl` file of the corpus, sorted, as (path relative to the corpus, bytes). Identical
/// copies (the corpus has a few) are kept once.
pub fn corpus() -> Vec<(String, Vec<u8>)> {
    let files = corpus_of(&["fcl"]);
    assert!(files.len() >= 100, "corpus has only {} files", files.len());
    files
}

/// Every corpus file with one of the `extensions`, as [`corpus`] gives the `.fcl` ones.
pub fn corpus_of(extensions: &[&str]) -> Vec<(String, Vec<u8>)> {
    fn walk(dir: &Path, extensions: &[&str], out: &mut Vec<PathBuf>) {
        let mut entries: Vec<_> = std::fs::read_dir(dir)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", dir.display()))
            .map(|e| e.expect("directory entry").path())
            .collect();
        entries.sort();
        for path in entries {
            if path.is_dir() {
                walk(&path, extensions, out);
            } else if path
                .extension()
                .is_some_and(|e| extensions.iter().any(|x| e == *x))
            {
                out.push(path);
            }
        }
    }
    let root = corpus_dir();
    let mut paths = Vec::new();
    walk(&root, extensions, &mut paths);
    let mut files: Vec<(String, Vec<u8>)> = Vec::new();
    for path in paths {
        let bytes = std::fs::read(&path).expect("corpus file");
        if files.iter().any(|(_, b)| *b == bytes) {
            continue;
        }
        let rel = path
            .strip_prefix(&root)
            .expect("inside the corpus")
            .to_string_lossy()
            .replace('\\', "/");
        files.push((rel, bytes));
    }
    files
}

/// Decodes and compiles bytes the way `fuzzyc check` does.
pub fn compile_bytes(
    name: &str,
    bytes: &[u8],
    options: &FrontOptions,
) -> (SourceFile, Result<front::Checked, Vec<Diagnostic>>) {
    let decoded = diag::decode(name, bytes);
    match decoded.error {
        Some(error) => (decoded.source, Err(vec![error])),
        None => {
            let result = front::compile(&decoded.source, options);
            (decoded.source, result)
        }
    }
}

/// Problems with a result: an `Err` without an error, an error or warning whose span is outside
/// the text or not on character boundaries, a warning among `Ok`'s errors.
pub fn result_problems(
    source: &SourceFile,
    result: &Result<front::Checked, Vec<Diagnostic>>,
) -> Vec<String> {
    let mut problems = Vec::new();
    let diagnostics: &[Diagnostic] = match result {
        Ok(checked) => {
            if checked.warnings.iter().any(Diagnostic::is_error) {
                problems.push("Ok(..) carries an error among its warnings".to_owned());
            }
            &checked.warnings
        }
        Err(diagnostics) => {
            if !diagnostics.iter().any(Diagnostic::is_error) {
                problems.push(format!("Err(..) without any error: {diagnostics:?}"));
            }
            diagnostics
        }
    };
    let len = source.text.len();
    for d in diagnostics {
        if d.labels.iter().filter(|l| l.primary).count() == 0 {
            problems.push(format!("{} `{}` has no primary label", d.code, d.message));
        }
        for label in &d.labels {
            let (s, e) = (label.span.start as usize, label.span.end as usize);
            if s > e
                || e > len
                || !source.text.is_char_boundary(s)
                || !source.text.is_char_boundary(e)
            {
                problems.push(format!(
                    "{} `{}`: span {s}..{e} is not a valid range of the {len}-byte text",
                    d.code, d.message
                ));
            }
        }
    }
    problems
}

/// The rendered text of every diagnostic of a result (no colour).
pub fn render_all(source: &SourceFile, result: &Result<front::Checked, Vec<Diagnostic>>) -> String {
    let diagnostics = match result {
        Ok(checked) => &checked.warnings,
        Err(diagnostics) => diagnostics,
    };
    diag::render_text(source, diagnostics, &diag::RenderOptions::default())
}
