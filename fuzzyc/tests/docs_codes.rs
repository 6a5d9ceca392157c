//! The diagnostic codes have one registry (`fuzzyc/src/codes.rs`) and one documented table
//! (`docs/language.md` §8): the table lists exactly the registry's codes, each once with its
//! summary, every constant of the registry is in `codes::ALL`, and no other source file defines
//! a code literal.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A code literal's body: `E`, `W` or `N` and four digits.
fn is_code(s: &str) -> bool {
    s.len() == 5
        && (s.starts_with('E') || s.starts_with('W') || s.starts_with('N'))
        && s[1..].bytes().all(|b| b.is_ascii_digit())
}

/// The `"E0123"` / `"W0123"` string literals on a line.
fn code_literals(line: &str) -> Vec<&str> {
    let mut found = Vec::new();
    let mut rest = line;
    while let Some(at) = rest.find('"') {
        let after = &rest[at + 1..];
        if after.len() >= 6 && after.as_bytes()[5] == b'"' && is_code(&after[..5]) {
            found.push(&after[..5]);
            rest = &after[6..];
        } else {
            rest = after;
        }
    }
    found
}

/// Rows `| CODE | summary |` of a Markdown text, in order.
fn table_rows(text: &str) -> Vec<(String, String)> {
    text.lines()
        .filter_map(|line| {
            let cells: Vec<&str> = line
                .trim()
                .strip_prefix('|')?
                .strip_suffix('|')?
                .split(" | ")
                .collect();
            let code = cells.first()?.trim();
            is_code(code).then(|| (code.to_owned(), cells[1..].join(" | ").trim().to_owned()))
        })
        .collect()
}

/// What is wrong between a documented table and the registry (empty when they agree).
fn table_problems(rows: &[(String, String)], registry: &[(&str, &str)]) -> Vec<String> {
    let mut problems = Vec::new();
    let mut seen: BTreeMap<&str, usize> = BTreeMap::new();
    for (code, summary) in rows {
        *seen.entry(code).or_default() += 1;
        match registry.iter().find(|(c, _)| c == code) {
            None => problems.push(format!("{code} is documented but not in the registry")),
            Some((_, s)) if s != summary => problems.push(format!(
                "{code}: the docs say `{summary}`, the registry `{s}`"
            )),
            Some(_) => {}
        }
    }
    for (code, n) in &seen {
        if *n > 1 {
            problems.push(format!("{code} is documented {n} times"));
        }
    }
    for (code, _) in registry {
        if !seen.contains_key(code) {
            problems.push(format!("{code} is in the registry but not documented"));
        }
    }
    problems
}

#[test]
fn language_md_lists_exactly_the_registry() {
    let text = std::fs::read_to_string(repo().join("docs/language.md")).expect("docs/language.md");
    let problems = table_problems(&table_rows(&text), fuzzyc::codes::ALL);
    assert!(problems.is_empty(), "docs/language.md §8: {problems:#?}");
}

#[test]
fn the_check_fails_on_a_missing_extra_duplicate_or_changed_row() {
    let registry = [("E0001", "syntax error"), ("W0001", "a warning")];
    let row = |c: &str, s: &str| (c.to_owned(), s.to_owned());
    assert!(
        table_problems(
            &[row("E0001", "syntax error"), row("W0001", "a warning")],
            &registry
        )
        .is_empty()
    );
    for rows in [
        vec![row("E0001", "syntax error")],
        vec![
            row("E0001", "syntax error"),
            row("W0001", "a warning"),
            row("E0002", "x"),
        ],
        vec![
            row("E0001", "syntax error"),
            row("W0001", "a warning"),
            row("W0001", "a warning"),
        ],
        vec![
            row("E0001", "syntax error"),
            row("W0001", "another warning"),
        ],
    ] {
        assert!(!table_problems(&rows, &registry).is_empty(), "{rows:?}");
    }
    assert_eq!(
        table_rows(
            "| code | summary |\n|---|---|\n| E0001 | syntax error (`a | b`) |\n| x | E0002 |\n"
        ),
        [row("E0001", "syntax error (`a | b`)")]
    );
}

#[test]
fn every_registry_constant_is_in_all() {
    let src = std::fs::read_to_string(repo().join("fuzzyc/src/codes.rs")).expect("codes.rs");
    let defined: Vec<&str> = src
        .lines()
        .filter(|l| l.starts_with("pub const ") && l.contains(": &str = "))
        .flat_map(code_literals)
        .collect();
    let listed: Vec<&str> = fuzzyc::codes::ALL.iter().map(|(c, _)| *c).collect();
    let mut sorted = defined.clone();
    sorted.sort_unstable();
    assert_eq!(
        sorted, listed,
        "codes.rs: each `pub const` once in ALL, in code order"
    );
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("read_dir") {
        let path = entry.expect("entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// Code literals in non-test source: `(line number, literal)`. A file's test module (from its
/// first `#[cfg(test)]` on) and files named `tests.rs` may spell codes out in assertions.
fn literals_outside_tests(path: &Path, text: &str) -> Vec<(usize, String)> {
    if path.file_name().is_some_and(|n| n == "tests.rs") {
        return Vec::new();
    }
    text.lines()
        .enumerate()
        .take_while(|(_, l)| l.trim() != "#[cfg(test)]")
        .flat_map(|(i, l)| {
            code_literals(l)
                .into_iter()
                .map(move |c| (i + 1, c.to_owned()))
        })
        .collect()
}

#[test]
fn no_code_literal_outside_the_registry() {
    let root = repo();
    let mut files = Vec::new();
    for dir in ["fuzzyc/src", "fuzzy-macros/src", "runtime/src", "src"] {
        if root.join(dir).is_dir() {
            rust_files(&root.join(dir), &mut files);
        }
    }
    let registry = root.join("fuzzyc/src/codes.rs");
    assert!(files.contains(&registry), "the scan reaches the registry");
    let mut found = Vec::new();
    for path in files.iter().filter(|p| **p != registry) {
        let text = std::fs::read_to_string(path).expect("read source");
        for (line, code) in literals_outside_tests(path, &text) {
            found.push(format!(
                "{}:{line}: \"{code}\"",
                path.strip_prefix(&root).unwrap_or(path).display()
            ));
        }
    }
    assert!(
        found.is_empty(),
        "define codes in fuzzyc/src/codes.rs and use the constant: {found:#?}"
    );
}

#[test]
fn the_scan_finds_a_literal() {
    let p = Path::new("fuzzyc/src/back/fixed.rs");
    let text =
        "pub const X: &str = \"E0799\";\nlet a = \"E07\";\n#[cfg(test)]\nmod tests { \"E0001\" }\n";
    assert_eq!(literals_outside_tests(p, text), [(1, "E0799".to_owned())]);
    assert!(literals_outside_tests(Path::new("interp/tests.rs"), text).is_empty());
    assert_eq!(
        code_literals("f(\"W0013\", \"x\", \"E0001\")"),
        ["W0013", "E0001"]
    );
}
