//! Diagnostics as data: every stage reports [`Diagnostic`]s with codes and spans, and one
//! renderer turns them into rustc-like text or JSON for the command line, the macro and the
//! tests alike.

use crate::ir::Span;
use codespan_reporting::diagnostic as cs;
use codespan_reporting::files::SimpleFile;
use serde::Serialize;

/// How bad a diagnostic is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    /// How the file was read (its dialect, when guessed); nothing is wrong.
    Note,
    /// Worth knowing; the file is still usable.
    Warning,
    /// The file cannot be used.
    Error,
}

/// A labelled span inside the file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Label {
    /// Where.
    pub span: Span,
    /// What to say there (may be empty).
    pub message: String,
    /// The primary label gets the carets `^^^`; secondary ones get `---`.
    pub primary: bool,
}

/// One problem found in a source file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Diagnostic {
    /// Error or warning.
    pub severity: Severity,
    /// A stable code such as `E0001` or `W0003` (documented in the front end).
    pub code: &'static str,
    /// One line saying what is wrong.
    pub message: String,
    /// The primary span first, then any secondary ones.
    pub labels: Vec<Label>,
    /// An optional `help:` line saying how to fix it.
    pub help: Option<String>,
    /// Extra `note:` lines.
    pub notes: Vec<String>,
}

impl Diagnostic {
    /// An error with its primary span.
    pub fn error(code: &'static str, message: impl Into<String>, span: Span) -> Self {
        Self::new(Severity::Error, code, message, span)
    }
    /// A warning with its primary span.
    pub fn warning(code: &'static str, message: impl Into<String>, span: Span) -> Self {
        Self::new(Severity::Warning, code, message, span)
    }
    /// A note with its primary span.
    pub fn note(code: &'static str, message: impl Into<String>, span: Span) -> Self {
        Self::new(Severity::Note, code, message, span)
    }
    fn new(severity: Severity, code: &'static str, message: impl Into<String>, span: Span) -> Self {
        Self {
            severity,
            code,
            message: message.into(),
            labels: vec![Label {
                span,
                message: String::new(),
                primary: true,
            }],
            help: None,
            notes: Vec::new(),
        }
    }
    /// Sets the primary label's text.
    pub fn with_label(mut self, message: impl Into<String>) -> Self {
        if let Some(label) = self.labels.first_mut() {
            label.message = message.into();
        }
        self
    }
    /// Adds a secondary label.
    pub fn with_secondary(mut self, span: Span, message: impl Into<String>) -> Self {
        self.labels.push(Label {
            span,
            message: message.into(),
            primary: false,
        });
        self
    }
    /// Sets the help line.
    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }
    /// Adds a note line.
    pub fn with_note(mut self, note: impl Into<String>) -> Self {
        self.notes.push(note.into());
        self
    }
    /// The primary span.
    pub fn span(&self) -> Span {
        self.labels
            .iter()
            .find(|l| l.primary)
            .map_or(Span::default(), |l| l.span)
    }
    /// True for errors.
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }
}

/// A source text with the name to show for it (a path, or `<stdin>`).
#[derive(Debug, Clone)]
pub struct SourceFile {
    /// Display name.
    pub name: String,
    /// The text (after BOM removal; spans index into this).
    pub text: String,
}

// ---------------------------------------------------------------------------------------------
// Decoding
// ---------------------------------------------------------------------------------------------

/// Code of the error for a file that is not UTF-8 (from the registry [`crate::codes`]).
pub const E_INVALID_UTF8: &str = crate::codes::INVALID_UTF8;
/// Code of the error for a file that contains NUL bytes (a binary file).
pub const E_BINARY: &str = crate::codes::BINARY;

/// The outcome of [`decode`]: always a [`SourceFile`] to render against, plus the error that
/// makes it unusable, if any.
#[derive(Debug, Clone)]
pub struct Decoded {
    /// The text: BOM removed; invalid sequences replaced by U+FFFD when `error` is set.
    pub source: SourceFile,
    /// Why the bytes are not an FCL text (invalid UTF-8, NUL bytes), located in `source`.
    pub error: Option<Diagnostic>,
}

/// Largest source file read, bytes: beyond it a path is not an FCL file (`/dev/zero`, a disk
/// image) and reading on would only exhaust memory.
pub const MAX_SOURCE_BYTES: u64 = 16 << 20;

/// Reads a source file of at most [`MAX_SOURCE_BYTES`].
pub fn read_source(path: &std::path::Path) -> std::io::Result<Vec<u8>> {
    read_limited(std::fs::File::open(path)?, MAX_SOURCE_BYTES)
}

/// Reads `reader` to its end, or fails once it gives more than `limit` bytes.
pub fn read_limited(reader: impl std::io::Read, limit: u64) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    let mut bytes = Vec::new();
    reader.take(limit + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(std::io::Error::other(format!(
            "larger than {} MiB",
            limit >> 20
        )));
    }
    Ok(bytes)
}

/// Turns the bytes of a file into a [`SourceFile`]: strips a UTF-8 BOM, and reports invalid
/// UTF-8 or NUL bytes with the line and column where they first occur.
pub fn decode(name: impl Into<String>, bytes: &[u8]) -> Decoded {
    let name = name.into();
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    match std::str::from_utf8(bytes) {
        Ok(text) => {
            let error = text.find('\0').map(|at| {
                Diagnostic::error(
                    E_BINARY,
                    "file contains a NUL byte: this looks like a binary file, not FCL text",
                    Span::new(at, at + 1),
                )
                .with_label("NUL byte here")
            });
            Decoded {
                source: SourceFile {
                    name,
                    text: text.to_owned(),
                },
                error,
            }
        }
        Err(e) => {
            let at = e.valid_up_to();
            let bad_len = e.error_len().unwrap_or(bytes.len() - at);
            let shown: Vec<String> = bytes[at..at + bad_len]
                .iter()
                .map(|b| format!("0x{b:02X}"))
                .collect();
            let invalid = bytes.len()
                - String::from_utf8_lossy(bytes)
                    .chars()
                    .filter(|&c| c != char::REPLACEMENT_CHARACTER)
                    .map(char::len_utf8)
                    .sum::<usize>();
            let text = String::from_utf8_lossy(bytes).into_owned();
            // The valid prefix is unchanged by the lossy decoding, and the first bad sequence
            // became one U+FFFD (3 bytes) right after it.
            let error = Diagnostic::error(
                E_INVALID_UTF8,
                "file is not valid UTF-8",
                Span::new(at, at + char::REPLACEMENT_CHARACTER.len_utf8()),
            )
            .with_label(format!("invalid byte sequence {} here", shown.join(" ")))
            .with_note(format!(
                "{invalid} byte(s) in the file are not UTF-8; FCL files must be UTF-8 (or ASCII) text"
            ))
            .with_help("re-save the file as UTF-8");
            Decoded {
                source: SourceFile { name, text },
                error: Some(error),
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Rendering
// ---------------------------------------------------------------------------------------------

/// How [`render_text`] renders.
#[derive(Debug, Clone, Default)]
pub struct RenderOptions {
    /// ANSI colours (the command line sets this when stderr is a terminal; tests leave it off).
    pub color: bool,
}

/// A resolved position in a [`SourceFile`]: 1-based line and column (in characters, like
/// rustc), and the clamped byte offset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Location {
    /// 1-based line.
    pub line: usize,
    /// 1-based column, counted in characters.
    pub column: usize,
    /// Byte offset into the text.
    pub byte: usize,
}

impl SourceFile {
    /// A source from a name and a text (no decoding: see [`decode`] for bytes).
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            text: text.into(),
        }
    }

    /// `span` clamped into the text and widened to character boundaries, so that any span —
    /// past the end, reversed, or inside a multi-byte character — can be sliced and rendered.
    pub fn clamp(&self, span: Span) -> std::ops::Range<usize> {
        let text = &self.text;
        let mut start = (span.start as usize).min(text.len());
        let mut end = (span.end as usize).clamp(start, text.len());
        while !text.is_char_boundary(start) {
            start -= 1;
        }
        while !text.is_char_boundary(end) {
            end += 1;
        }
        start..end
    }

    /// The line and column of byte `offset` (clamped to the text and to a char boundary).
    pub fn location(&self, offset: usize) -> Location {
        let byte = self.clamp(Span::new(offset, offset)).start;
        let before = &self.text[..byte];
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        Location {
            line: before.bytes().filter(|&b| b == b'\n').count() + 1,
            column: before[line_start..].chars().count() + 1,
            byte,
        }
    }
}

fn to_codespan(diagnostic: &Diagnostic, source: &SourceFile) -> cs::Diagnostic<()> {
    let base = match diagnostic.severity {
        Severity::Error => cs::Diagnostic::error(),
        Severity::Warning => cs::Diagnostic::warning(),
        Severity::Note => cs::Diagnostic::note(),
    };
    // Primary label first so that ` --> path:line:col` names it.
    let mut labels: Vec<&Label> = diagnostic.labels.iter().filter(|l| l.primary).collect();
    labels.extend(diagnostic.labels.iter().filter(|l| !l.primary));
    let labels = labels
        .into_iter()
        .map(|l| {
            let range = source.clamp(l.span);
            let label = if l.primary {
                cs::Label::primary((), range)
            } else {
                cs::Label::secondary((), range)
            };
            label.with_message(l.message.clone())
        })
        .collect();
    let mut notes: Vec<String> = diagnostic
        .notes
        .iter()
        .map(|n| format!("note: {n}"))
        .collect();
    if let Some(help) = &diagnostic.help {
        notes.push(format!("help: {help}"));
    }
    base.with_code(diagnostic.code)
        .with_message(diagnostic.message.clone())
        .with_labels(labels)
        .with_notes(notes)
}

/// Renders `diagnostics` like rustc: `error[E0001]: message`, ` --> path:line:col`, the source
/// line with carets under the primary span and dashes under secondary ones, then `= note:` and
/// `= help:` lines. Diagnostics are separated by a blank line. Never panics, whatever the spans.
pub fn render_text(
    source: &SourceFile,
    diagnostics: &[Diagnostic],
    options: &RenderOptions,
) -> String {
    use codespan_reporting::term::{self, termcolor};
    let shown = printable(&source.text);
    let file = SimpleFile::new(source.name.as_str(), shown.as_ref());
    let config = term::Config {
        chars: term::Chars::ascii(),
        ..term::Config::default()
    };
    let styles = term::Styles::default();
    let mut out = String::new();
    for diagnostic in diagnostics {
        let mut buffer = if options.color {
            termcolor::Buffer::ansi()
        } else {
            termcolor::Buffer::no_color()
        };
        // Long lines (minified files) are shown as a window around the labels.
        let windowed = Window::new(source, diagnostic);
        let result = {
            let mut writer = term::StylesWriter::new(&mut buffer, &styles);
            match &windowed {
                Some(w) => {
                    let file = SimpleFile::new(source.name.as_str(), w.source.text.as_str());
                    let cs_diag = to_codespan(&w.diagnostic, &w.source);
                    term::emit_to_write_style(&mut writer, &config, &file, &cs_diag)
                }
                None => {
                    let cs_diag = to_codespan(diagnostic, source);
                    term::emit_to_write_style(&mut writer, &config, &file, &cs_diag)
                }
            }
        };
        let mut text = String::from_utf8_lossy(buffer.as_slice()).into_owned();
        if let Err(e) = result {
            // Only reachable if the clamping above is wrong; say so rather than lose the error.
            let loc = source.location(diagnostic.span().start as usize);
            text = format!(
                "{}[{}]: {}\n --> {}:{}:{}\n (could not render the snippet: {e})\n\n",
                match diagnostic.severity {
                    Severity::Error => "error",
                    Severity::Warning => "warning",
                    Severity::Note => "note",
                },
                diagnostic.code,
                diagnostic.message,
                source.name,
                loc.line,
                loc.column
            );
        } else if let Some(w) = &windowed {
            // The ` --> path:line:col` header was computed on the windowed text: put the true
            // column back.
            let shown = w.source.location(w.diagnostic.span().start as usize);
            let real = source.location(source.clamp(diagnostic.span()).start);
            let from = format!("{}:{}:{}", source.name, shown.line, shown.column);
            let to = format!("{}:{}:{}", source.name, real.line, real.column);
            text = text.replacen(&from, &to, 1);
        }
        out.push_str(&text);
    }
    out
}

/// A diagnostic re-targeted at a copy of its source in which the long lines it points into are
/// cut down to a window around its labels (`…` marks the cuts).
struct Window {
    source: SourceFile,
    diagnostic: Diagnostic,
}

impl Window {
    /// Lines longer than this many bytes are windowed.
    const MAX_LINE: usize = 160;
    /// Bytes of context kept on each side of the labels.
    const CONTEXT: usize = 50;
    const ELLIPSIS: &'static str = "…";

    fn new(source: &SourceFile, diagnostic: &Diagnostic) -> Option<Self> {
        let text = source.text.as_str();
        let line_of = |at: usize| {
            let start = text[..at].rfind('\n').map_or(0, |i| i + 1);
            let end = text[at..].find('\n').map_or(text.len(), |i| at + i);
            (start, end)
        };
        // (line start, line end, first label byte, last label byte) per long line.
        let mut lines: Vec<(usize, usize, usize, usize)> = Vec::new();
        for label in &diagnostic.labels {
            let r = source.clamp(label.span);
            let (ls, le) = line_of(r.start);
            if r.end > le {
                return None; // a multi-line label: show it whole
            }
            if le - ls <= Self::MAX_LINE {
                continue;
            }
            match lines.iter_mut().find(|l| l.0 == ls) {
                Some(l) => {
                    l.2 = l.2.min(r.start);
                    l.3 = l.3.max(r.end);
                }
                None => lines.push((ls, le, r.start, r.end)),
            }
        }
        // Cuts `[a, b)` replaced by the ellipsis, in text order.
        let mut cuts: Vec<(usize, usize)> = Vec::new();
        for &(ls, le, lo, hi) in &lines {
            let mut ws = lo.saturating_sub(Self::CONTEXT).max(ls);
            while !text.is_char_boundary(ws) {
                ws -= 1;
            }
            let mut we = (hi + Self::CONTEXT).min(le);
            while !text.is_char_boundary(we) {
                we += 1;
            }
            if ws > ls + Self::ELLIPSIS.len() {
                cuts.push((ls, ws));
            }
            if we + Self::ELLIPSIS.len() < le {
                cuts.push((we, le));
            }
        }
        if cuts.is_empty() {
            return None;
        }
        cuts.sort_unstable();
        let mut shown = String::with_capacity(text.len());
        let mut at = 0;
        for &(a, b) in &cuts {
            shown.push_str(&text[at..a]);
            shown.push_str(Self::ELLIPSIS);
            at = b;
        }
        shown.push_str(&text[at..]);
        let map = |p: usize| {
            let removed: usize = cuts
                .iter()
                .filter(|&&(_, b)| b <= p)
                .map(|&(a, b)| b - a)
                .sum();
            let added = cuts.iter().filter(|&&(_, b)| b <= p).count() * Self::ELLIPSIS.len();
            p - removed + added
        };
        let mut diagnostic = diagnostic.clone();
        for label in &mut diagnostic.labels {
            let r = source.clamp(label.span);
            label.span = Span::new(map(r.start), map(r.end));
        }
        Some(Self {
            source: SourceFile::new(source.name.clone(), printable(&shown).into_owned()),
            diagnostic,
        })
    }
}

/// The text as shown in snippets: control characters (NUL, ESC, a lone CR …) become `?`, so a
/// binary file cannot drive the terminal and every byte keeps a visible column. One byte for
/// one byte, so spans stay valid.
fn printable(text: &str) -> std::borrow::Cow<'_, str> {
    let bytes = text.as_bytes();
    let bad = |i: usize, b: u8| {
        (b < 0x20 && b != b'\n' && b != b'\t' && !(b == b'\r' && bytes.get(i + 1) == Some(&b'\n')))
            || b == 0x7F
    };
    if !bytes.iter().enumerate().any(|(i, &b)| bad(i, b)) {
        return std::borrow::Cow::Borrowed(text);
    }
    let cleaned: String = text
        .char_indices()
        .map(|(i, c)| {
            if c.is_ascii() && bad(i, c as u8) {
                '?'
            } else {
                c
            }
        })
        .collect();
    std::borrow::Cow::Owned(cleaned)
}

/// One label of a [`JsonDiagnostic`].
#[derive(Debug, Clone, Serialize)]
pub struct JsonLabel {
    /// Start line (1-based).
    pub line: usize,
    /// Start column (1-based, characters).
    pub column: usize,
    /// End line.
    pub end_line: usize,
    /// End column (exclusive).
    pub end_column: usize,
    /// Byte span `[start, end)` in the (BOM-stripped) text.
    pub byte_start: usize,
    /// End of the byte span.
    pub byte_end: usize,
    /// The label's text.
    pub message: String,
    /// Whether it is the primary label.
    pub primary: bool,
}

/// The machine-readable form of a [`Diagnostic`] (`--format json`).
#[derive(Debug, Clone, Serialize)]
pub struct JsonDiagnostic {
    /// Display name of the file.
    pub file: String,
    /// Line of the primary span (1-based).
    pub line: usize,
    /// Column of the primary span (1-based, characters).
    pub column: usize,
    /// Byte span start of the primary span (in the text after BOM removal).
    pub byte_start: usize,
    /// Byte span end of the primary span.
    pub byte_end: usize,
    /// `E0…` / `W0…`.
    pub code: &'static str,
    /// `error` or `warning`.
    pub severity: Severity,
    /// The one-line message.
    pub message: String,
    /// The help line, if any.
    pub help: Option<String>,
    /// Notes.
    pub notes: Vec<String>,
    /// All labels, primary first.
    pub labels: Vec<JsonLabel>,
}

impl JsonDiagnostic {
    /// Resolves a diagnostic's spans against its source.
    pub fn new(source: &SourceFile, diagnostic: &Diagnostic) -> Self {
        let mut labels: Vec<&Label> = diagnostic.labels.iter().filter(|l| l.primary).collect();
        labels.extend(diagnostic.labels.iter().filter(|l| !l.primary));
        let labels: Vec<JsonLabel> = labels
            .into_iter()
            .map(|l| {
                let range = source.clamp(l.span);
                let start = source.location(range.start);
                let end = source.location(range.end);
                JsonLabel {
                    line: start.line,
                    column: start.column,
                    end_line: end.line,
                    end_column: end.column,
                    byte_start: range.start,
                    byte_end: range.end,
                    message: l.message.clone(),
                    primary: l.primary,
                }
            })
            .collect();
        let primary = source.clamp(diagnostic.span());
        let start = source.location(primary.start);
        Self {
            file: source.name.clone(),
            line: start.line,
            column: start.column,
            byte_start: primary.start,
            byte_end: primary.end,
            code: diagnostic.code,
            severity: diagnostic.severity,
            message: diagnostic.message.clone(),
            help: diagnostic.help.clone(),
            notes: diagnostic.notes.clone(),
            labels,
        }
    }
}

/// Renders `diagnostics` as JSON Lines: one [`JsonDiagnostic`] object per line, so the output
/// of several files concatenates.
pub fn render_json(source: &SourceFile, diagnostics: &[Diagnostic]) -> String {
    let mut out = String::new();
    for diagnostic in diagnostics {
        let json = JsonDiagnostic::new(source, diagnostic);
        // Serialising plain strings and numbers cannot fail.
        out.push_str(&serde_json::to_string(&json).unwrap_or_default());
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn src(text: &str) -> SourceFile {
        SourceFile::new("t.fcl", text)
    }

    #[test]
    fn renders_like_rustc() {
        let s = src("FUZZIFY x\n  TERM a IZ 1;\nEND_FUZZIFY\n");
        let d = Diagnostic::error("E0002", "expected `:=`", Span::new(19, 21))
            .with_label("found `IZ`")
            .with_secondary(Span::new(0, 9), "in this block")
            .with_help("write `TERM a := 1;`")
            .with_note("terms are defined with `:=`");
        let out = render_text(&s, &[d], &RenderOptions::default());
        let expected = "\
error[E0002]: expected `:=`
  --> t.fcl:2:10
  |
1 | FUZZIFY x
  | --------- in this block
2 |   TERM a IZ 1;
  |          ^^ found `IZ`
  |
  = note: terms are defined with `:=`
  = help: write `TERM a := 1;`

";
        assert_eq!(out, expected);
    }

    #[test]
    fn warnings_and_no_colour_by_default() {
        let s = src("x");
        let d = Diagnostic::warning("W0001", "unused", Span::new(0, 1));
        let out = render_text(&s, &[d], &RenderOptions::default());
        assert!(out.starts_with("warning[W0001]: unused\n"), "{out}");
        assert!(!out.contains('\x1b'));
        let coloured = render_text(
            &s,
            &[Diagnostic::warning("W0001", "unused", Span::new(0, 1))],
            &RenderOptions { color: true },
        );
        assert!(coloured.contains('\x1b'));
    }

    #[test]
    fn wild_spans_never_panic() {
        let texts = ["", "é", "aé\n", "a\r\nb", "\n\n", "∀x"];
        for text in texts {
            let s = src(text);
            for start in 0..8u32 {
                for end in [0u32, 1, 2, 3, 7, 100, u32::MAX] {
                    let d = Diagnostic::error("E0000", "m", Span { start, end }).with_secondary(
                        Span {
                            start: end,
                            end: start,
                        },
                        "x",
                    );
                    let out = render_text(&s, std::slice::from_ref(&d), &RenderOptions::default());
                    assert!(
                        out.starts_with("error[E0000]"),
                        "{text:?} {start} {end}: {out}"
                    );
                    assert!(!out.contains("could not render"), "{out}");
                    let json = JsonDiagnostic::new(&s, &d);
                    assert!(json.byte_start <= json.byte_end && json.byte_end <= text.len());
                }
            }
        }
    }

    #[test]
    fn control_characters_are_shown_as_question_marks() {
        let s = src("a\0b\x1b[31m\r\nc\rd\n");
        let d = Diagnostic::error("E0901", "nul", Span::new(1, 2)).with_label("here");
        let out = render_text(&s, &[d], &RenderOptions::default());
        assert!(out.contains("1 | a?b?[31m\n"), "{out:?}");
        assert!(out.contains("  |  ^ here"), "{out:?}");
        let d = Diagnostic::error("E0000", "cr", Span::new(12, 13));
        let out = render_text(&s, &[d], &RenderOptions::default());
        assert!(out.contains("2 | c?d\n"), "{out:?}");
    }

    #[test]
    fn long_lines_are_windowed_around_the_labels() {
        let mut text = String::from("short line\n");
        for i in 0..100 {
            text.push_str(&format!("RULE {i} : IF x IS a THEN y IS b; "));
        }
        let at = text.find("RULE 50 ").unwrap() + 13;
        assert_eq!(&text[at..at + 6], "x IS a");
        text.push_str("\nlast");
        let s = src(&text);
        let d = Diagnostic::error("E0001", "bad", Span::new(at, at + 6))
            .with_label("here")
            .with_secondary(Span::new(0, 5), "first line");
        let out = render_text(&s, &[d], &RenderOptions::default());
        let loc = s.location(at);
        assert!(
            out.contains(&format!(" --> t.fcl:2:{}\n", loc.column)),
            "{out}"
        );
        assert!(out.contains("2 | … b; RULE 49"), "{out}");
        assert!(
            out.contains("RULE 51 : IF x IS a THEN y IS b; RUL…\n"),
            "{out}"
        );
        assert!(out.contains("RULE 50 : IF x IS a THEN"), "{out}");
        assert!(out.len() < 900, "{} bytes:\n{out}", out.len());
        let caret_line = out
            .lines()
            .find(|l| l.contains("^^^^^^ here"))
            .expect("carets");
        let source_line = out.lines().find(|l| l.contains("RULE 50")).expect("source");
        let caret_col = caret_line.find('^').unwrap();
        let under: String = source_line.chars().skip(caret_col).take(6).collect();
        assert_eq!(under, "x IS a", "{out}");
        assert!(out.contains("short line"), "{out}");
    }

    #[test]
    fn wild_spans_on_long_lines_never_panic() {
        let line = "aé∀".repeat(120);
        let text = format!("{line}\n{line}\n");
        let s = src(&text);
        let len = text.len() as u32;
        for start in (0..len + 4).step_by(13) {
            for end in [start, start + 1, start + 5, start + 400, len, u32::MAX] {
                let d = Diagnostic::error("E0000", "m", Span { start, end })
                    .with_secondary(Span::new(start as usize / 2, start as usize / 2 + 2), "x");
                let out = render_text(&s, &[d], &RenderOptions::default());
                assert!(out.starts_with("error[E0000]"), "{start} {end}: {out}");
                assert!(!out.contains("could not render"), "{out}");
                let loc = s.location(s.clamp(Span { start, end }).start);
                assert!(
                    out.contains(&format!("t.fcl:{}:{}\n", loc.line, loc.column)),
                    "{start} {end}: {out}"
                );
            }
        }
    }

    #[test]
    fn locations_count_characters() {
        let s = src("é = 1;\nüü x");
        assert_eq!(
            s.location(0),
            Location {
                line: 1,
                column: 1,
                byte: 0
            }
        );
        assert_eq!(
            s.location(2),
            Location {
                line: 1,
                column: 2,
                byte: 2
            }
        );
        // Inside the multi-byte `é`: moved back to its start.
        assert_eq!(
            s.location(1),
            Location {
                line: 1,
                column: 1,
                byte: 0
            }
        );
        assert_eq!(
            s.location(13),
            Location {
                line: 2,
                column: 4,
                byte: 13
            }
        );
        assert_eq!(s.location(999).byte, s.text.len());
    }

    #[test]
    fn json_has_every_field() {
        let s = src("a\nbc IZ d;\n");
        let d = Diagnostic::error("E0002", "expected `IS`", Span::new(5, 7)).with_help("use IS");
        let line = render_json(&s, &[d]);
        let v: serde_json::Value = serde_json::from_str(line.trim_end()).unwrap();
        assert_eq!(v["file"], "t.fcl");
        assert_eq!(v["line"], 2);
        assert_eq!(v["column"], 4);
        assert_eq!(v["byte_start"], 5);
        assert_eq!(v["byte_end"], 7);
        assert_eq!(v["code"], "E0002");
        assert_eq!(v["severity"], "error");
        assert_eq!(v["message"], "expected `IS`");
        assert_eq!(v["help"], "use IS");
        assert_eq!(v["labels"][0]["end_column"], 6);
    }

    #[test]
    fn decode_strips_bom_and_locates_bad_utf8() {
        let ok = decode("a", b"\xEF\xBB\xBFFUNCTION_BLOCK");
        assert!(ok.error.is_none());
        assert_eq!(ok.source.text, "FUNCTION_BLOCK");

        let bad = decode("a", b"ab\ncd\xFFe\xC3");
        let err = bad.error.expect("invalid UTF-8 is an error");
        assert_eq!(err.code, E_INVALID_UTF8);
        let loc = bad.source.location(err.span().start as usize);
        assert_eq!((loc.line, loc.column), (2, 3));
        let text = render_text(&bad.source, &[err], &RenderOptions::default());
        assert!(text.contains("invalid byte sequence 0xFF here"), "{text}");
        assert!(text.contains("2 byte(s)"), "{text}");

        let nul = decode("a", b"FUN\0");
        assert_eq!(nul.error.expect("NUL is an error").code, E_BINARY);
    }
}
