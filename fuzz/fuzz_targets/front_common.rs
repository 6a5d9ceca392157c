//! What every front-end fuzz target checks: bytes named `name` → `diag::decode` →
//! `front::compile` (as `fuzzyc check` reads a file of that name): no panic, and every label of
//! every diagnostic (errors of an `Err`, warnings of an `Ok`) lies inside the decoded text on
//! character boundaries; an `Err` holds at least one error; rendering never panics.

use fuzzyc::diag::{self, Diagnostic, RenderOptions};
use fuzzyc::front::{self, FrontOptions};

/// Reads `data` as a file called `name` and checks the result.
pub fn check(name: &str, data: &[u8]) {
    let decoded = diag::decode(name, data);
    let source = decoded.source;
    let diagnostics: Vec<Diagnostic> = match decoded.error {
        Some(e) => vec![e],
        None => match front::compile(&source, &FrontOptions::default()) {
            Ok(checked) => {
                assert!(
                    !checked.warnings.iter().any(Diagnostic::is_error),
                    "an error among Ok's warnings"
                );
                checked.warnings
            }
            Err(d) => {
                assert!(
                    d.iter().any(Diagnostic::is_error),
                    "Err without an error: {d:?}"
                );
                d
            }
        },
    };
    let text = &source.text;
    for d in &diagnostics {
        assert!(
            d.labels.iter().any(|l| l.primary),
            "{} has no primary label",
            d.code
        );
        for l in &d.labels {
            let (s, e) = (l.span.start as usize, l.span.end as usize);
            assert!(
                s <= e && e <= text.len() && text.is_char_boundary(s) && text.is_char_boundary(e),
                "{} `{}`: span {s}..{e} outside the {}-byte text",
                d.code,
                d.message,
                text.len()
            );
        }
    }
    let _ = diag::render_text(&source, &diagnostics, &RenderOptions::default());
    let _ = diag::render_json(&source, &diagnostics);
}
