//! The front end: FCL text in any dialect → checked [`crate::ir::Module`] plus every diagnostic.

use crate::diag::{Diagnostic, SourceFile};
use crate::ir::{Dialect, Module};

/// How to read a file.
#[derive(Debug, Clone, Default)]
pub struct FrontOptions {
    /// Force a dialect instead of detecting it from the text.
    pub dialect: Option<Dialect>,
}

/// A file that checked without errors: its IR and any warnings.
#[derive(Debug, Clone)]
pub struct Checked {
    /// The lowered, checked IR.
    pub module: Module,
    /// Warnings (never errors).
    pub warnings: Vec<Diagnostic>,
}

/// Parses, lowers and checks `source`. On failure returns every diagnostic found (errors and
/// warnings, in source order).
pub fn compile(source: &SourceFile, options: &FrontOptions) -> Result<Checked, Vec<Diagnostic>> {
    let _ = (source, options);
    Err(Vec::new())
}
