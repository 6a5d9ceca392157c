//! Every Markdown document a file of the repository cites (`docs/language.md`, `speed.md`,
//! `../examples/sim/README.md` …, in comments, docs and strings alike) is in the repository.
//!
//! A citation is a word of path characters ending in `.md`; it is found when some `.md` file of
//! the repository ends with the same path components (after dropping `./` and `../`), so a
//! document cited by its name alone, relative to its folder or from the repository root all
//! count. Web addresses are not citations. The files scanned are those git tracks (outside a
//! checkout, every file but `target/` and `.git/`).

use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn files(dir: &Path, root: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("read_dir") {
        let path = entry.expect("entry").path();
        let rel = path.strip_prefix(root).unwrap_or(&path);
        if rel == Path::new("target") || rel == Path::new(".git") {
            continue;
        }
        if path.is_dir() {
            files(&path, root, out);
        } else {
            out.push(path);
        }
    }
}

/// The files git tracks (untracked output such as a local fuzzing corpus is not the
/// repository's); `None` outside a git checkout, where every file counts.
fn tracked(root: &Path) -> Option<Vec<PathBuf>> {
    let out = std::process::Command::new("git")
        .args(["ls-files", "-z"])
        .current_dir(root)
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    let list = String::from_utf8(out.stdout).ok()?;
    Some(
        list.split('\0')
            .filter(|p| !p.is_empty())
            .map(|p| root.join(p))
            .filter(|p| p.is_file())
            .collect(),
    )
}

fn path_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.' | '/')
}

/// The `.md` paths a text cites, with their line numbers.
fn citations(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let mut rest = line;
        while let Some(at) = rest.find(".md") {
            let end = at + 3;
            let after_ok =
                !rest[end..].starts_with(|c: char| c.is_ascii_alphanumeric() || c == '_');
            let start = rest[..at]
                .char_indices()
                .rev()
                .take_while(|&(_, c)| path_char(c))
                .last()
                .map_or(at, |(i, _)| i);
            let word = &rest[start..end];
            let url = rest[..start].ends_with(':') || word.starts_with("//");
            if after_ok && !url && word.len() > 3 && !word.starts_with(".md") {
                out.push((n + 1, word.to_owned()));
            }
            rest = &rest[end..];
        }
    }
    out
}

/// The path components of a citation that must match, without `.` and `..`.
fn components(cited: &str) -> Vec<&str> {
    cited
        .split('/')
        .filter(|c| !c.is_empty() && *c != "." && *c != "..")
        .collect()
}

/// Whether one of `documents` (paths relative to the root, `/`-separated) is the cited one.
fn resolves(cited: &str, documents: &[String]) -> bool {
    let want = components(cited);
    documents.iter().any(|doc| {
        let have: Vec<&str> = doc.split('/').collect();
        have.len() >= want.len() && have[have.len() - want.len()..] == want[..]
    })
}

#[test]
fn every_cited_document_exists() {
    let root = repo();
    let all = tracked(&root).unwrap_or_else(|| {
        let mut all = Vec::new();
        files(&root, &root, &mut all);
        all
    });
    let rel = |p: &Path| {
        p.strip_prefix(&root)
            .unwrap_or(p)
            .to_string_lossy()
            .replace('\\', "/")
    };
    let documents: Vec<String> = all
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .map(|p| rel(p))
        .collect();
    assert!(documents.iter().any(|d| d == "docs/language.md"));
    let mut missing = Vec::new();
    for path in &all {
        let Ok(text) = std::fs::read_to_string(path) else {
            continue; // not text
        };
        for (line, cited) in citations(&text) {
            if !resolves(&cited, &documents) {
                missing.push(format!("{}:{line}: {cited}", rel(path)));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "cited documents that are not in the repository: {missing:#?}"
    );
}

#[test]
fn the_check_tells_present_from_missing_documents() {
    let docs = [
        "docs/language.md".to_owned(),
        "examples/sim/README.md".to_owned(),
    ];
    let absent = format!("design-{}.md", "notes");
    let text = format!(
        "see `docs/language.md` §4 and {absent} §1,\n ../examples/sim/README.md, docs/{absent}; \
         https://example.org/x.md, foo.mdx"
    );
    let found = citations(&text);
    let names: Vec<&str> = found.iter().map(|(_, c)| c.as_str()).collect();
    let docs_absent = format!("docs/{absent}");
    assert_eq!(
        names,
        [
            "docs/language.md",
            absent.as_str(),
            "../examples/sim/README.md",
            docs_absent.as_str()
        ]
    );
    let missing: Vec<&str> = names
        .iter()
        .copied()
        .filter(|c| !resolves(c, &docs))
        .collect();
    assert_eq!(missing, [absent.as_str(), docs_absent.as_str()]);
    assert!(resolves("README.md", &docs) && resolves("sim/README.md", &docs));
    let elsewhere = format!("docs/{}", "README.md");
    assert!(!resolves(&elsewhere, &docs));
}
