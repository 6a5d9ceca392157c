//! Diagnostics as data: every stage reports [`Diagnostic`]s with codes and spans, and one
//! renderer turns them into rustc-like text or JSON for the command line, the macro and the
//! tests alike.

use crate::ir::Span;
use serde::Serialize;

/// How bad a diagnostic is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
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
