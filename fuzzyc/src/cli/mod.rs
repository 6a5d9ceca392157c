//! The subcommands of the `fuzzyc` command, one module each: a clap `Args` struct and a
//! `run(&Args) -> ExitCode`. To add one, add its module here and its variant and match arm to
//! `main.rs`.
//!
//! Exit status: 0 success (warnings allowed), 1 the input has errors (or a file could not be
//! read or written), 2 usage errors (clap's own). Nothing here may panic: write errors on stdout
//! (a closed pipe) are reported as failures, not unwrapped.

pub mod check;
pub mod eval;
pub mod firmware;
pub mod fmt;
pub mod r#gen;
pub mod plot;
pub mod sim;
pub mod sweep;

use fuzzyc::diag::{self, Decoded, Diagnostic, RenderOptions, SourceFile};
use fuzzyc::ir::Dialect;
use std::io::{IsTerminal, Read, Write};
use std::path::Path;
use std::process::ExitCode;

/// The input is fine.
pub const SUCCESS: u8 = 0;
/// The input has errors, or I/O failed.
pub const FAILURE: u8 = 1;

/// `--dialect` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DialectArg {
    /// IEC 61131-7 with this project's extensions.
    Iec,
    /// jFuzzyLogic 3.3.
    Jfuzzylogic,
    /// fuzzylite 6–8.
    Fuzzylite,
}

impl From<DialectArg> for Dialect {
    fn from(arg: DialectArg) -> Self {
        match arg {
            DialectArg::Iec => Dialect::Iec,
            DialectArg::Jfuzzylogic => Dialect::Jfuzzylogic,
            DialectArg::Fuzzylite => Dialect::Fuzzylite,
        }
    }
}

/// `--format` values for diagnostics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum FormatArg {
    /// rustc-like text on stderr.
    #[default]
    Text,
    /// JSON Lines on stdout, one object per diagnostic.
    Json,
}

/// A file as read: its bytes and their decoding.
pub struct Loaded {
    /// The raw bytes (for `fmt --check`, which must see a BOM as a difference).
    pub bytes: Vec<u8>,
    /// The decoded text, or why it is not text.
    pub decoded: Decoded,
}

/// Reads and decodes `path` (`-` is stdin). A read failure is a message for stderr.
pub fn load(path: &Path) -> Result<Loaded, String> {
    let (name, bytes) = if path.as_os_str() == "-" {
        let mut bytes = Vec::new();
        std::io::stdin()
            .read_to_end(&mut bytes)
            .map_err(|e| format!("cannot read standard input: {e}"))?;
        ("<stdin>".to_owned(), bytes)
    } else {
        let name = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| format!("cannot read `{name}`: {e}"))?;
        (name, bytes)
    };
    let decoded = diag::decode(name, &bytes);
    Ok(Loaded { bytes, decoded })
}

/// Prints a one-line error about the command itself (not about a file's contents).
pub fn error_line(message: &str) {
    let _ = writeln!(std::io::stderr().lock(), "error: {message}");
}

/// Where JSON diagnostics go.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JsonTo {
    /// The usual place, for tools.
    Stdout,
    /// When stdout carries something else (`--emit ir`), so each stream stays parseable.
    Stderr,
}

/// Renders diagnostics in `format`: text to stderr (coloured on a terminal), JSON to `json_to`.
/// False if writing failed.
pub fn report(
    source: &SourceFile,
    diagnostics: &[Diagnostic],
    format: FormatArg,
    json_to: JsonTo,
) -> bool {
    if diagnostics.is_empty() {
        return true;
    }
    match (format, json_to) {
        (FormatArg::Text, _) => {
            let options = RenderOptions {
                color: std::io::stderr().is_terminal(),
            };
            let text = diag::render_text(source, diagnostics, &options);
            std::io::stderr().lock().write_all(text.as_bytes()).is_ok()
        }
        (FormatArg::Json, JsonTo::Stdout) => stdout(&diag::render_json(source, diagnostics)),
        (FormatArg::Json, JsonTo::Stderr) => std::io::stderr()
            .lock()
            .write_all(diag::render_json(source, diagnostics).as_bytes())
            .is_ok(),
    }
}

/// Writes `text` to stdout; false if that failed (for example a closed pipe).
pub fn stdout(text: &str) -> bool {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .is_ok()
}

/// Writes `contents` to `path` atomically: a temporary file in the same directory, renamed over
/// the target, so a reader never sees a half-written file.
///
/// The file gets the permissions a plain write would give it: those of the file it replaces,
/// or for a new file 0666 less the umask (a temporary file alone would be 0600).
pub fn write_atomic(path: &Path, contents: &[u8]) -> std::io::Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let existing = std::fs::metadata(path).ok().map(|m| m.permissions());
    let mut builder = tempfile::Builder::new();
    #[cfg(unix)]
    if existing.is_none() {
        use std::os::unix::fs::PermissionsExt;
        // The mode is passed to open(2), so the umask applies as for any new file.
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let mut tmp = builder.tempfile_in(dir)?;
    tmp.write_all(contents)?;
    if let Some(permissions) = existing {
        tmp.as_file().set_permissions(permissions)?;
    }
    tmp.as_file().sync_all()?;
    tmp.persist(path).map_err(|e| e.error)?;
    Ok(())
}

/// `n thing` or `n things`.
pub fn plural(n: usize, thing: &str) -> String {
    if n == 1 {
        format!("1 {thing}")
    } else {
        format!("{n} {thing}s")
    }
}

/// Exit code helper.
pub fn exit(code: u8) -> ExitCode {
    ExitCode::from(code)
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    use super::write_atomic;
    use std::os::unix::fs::PermissionsExt;

    /// The process umask, read without changing it (tests run in parallel).
    fn umask() -> u32 {
        let status = std::fs::read_to_string("/proc/self/status").expect("/proc/self/status");
        let line = status
            .lines()
            .find_map(|l| l.strip_prefix("Umask:"))
            .expect("Umask line");
        u32::from_str_radix(line.trim(), 8).expect("octal umask")
    }

    fn mode(path: &std::path::Path) -> u32 {
        std::fs::metadata(path)
            .expect("written")
            .permissions()
            .mode()
            & 0o7777
    }

    #[test]
    fn new_files_get_the_umask_permissions() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("out.fcl");
        write_atomic(&path, b"new").expect("write");
        assert_eq!(std::fs::read(&path).expect("read"), b"new");
        assert_eq!(mode(&path), 0o666 & !umask(), "mode {:o}", mode(&path));
    }

    #[test]
    fn overwriting_keeps_the_permissions() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("out.fcl");
        for wanted in [0o640, 0o755] {
            std::fs::write(&path, b"old").expect("write");
            std::fs::set_permissions(&path, std::fs::Permissions::from_mode(wanted))
                .expect("chmod");
            write_atomic(&path, b"replaced").expect("write");
            assert_eq!(std::fs::read(&path).expect("read"), b"replaced");
            assert_eq!(mode(&path), wanted, "mode {:o}", mode(&path));
        }
    }
}
