//! The one output layer of every subcommand: what a command writes is collected first and
//! committed together, so a failure leaves nothing half-done, and no output ever replaces the
//! device or link its path names.
//!
//! What happens to a target depends on what the path is when the outputs are committed:
//!
//! | target | written how |
//! |---|---|
//! | absent, or a regular file | atomically: a temporary file in the same folder, fsync, rename over it (an existing file's permissions and owner are kept; a new file gets 0666 less the umask) |
//! | a symbolic link | resolved (up to 40 links); its final target is written as above, the link stays |
//! | `-`, or a path that is the process's own stdout or stderr (`/dev/stdout`, `/dev/fd/2`) | written to that open stream, so a shell's `>>` appends and a pipe gets it |
//! | a character device (`/dev/null`, a tty), a FIFO | written through, never replaced |
//! | a folder, a block device, a socket | refused before anything is written |
//!
//! [`Outputs::commit`] first classifies every target and stages every atomic file (any failure
//! deletes the staged files and writes nothing), then writes the streams, then renames the
//! staged files into place. Two outputs naming the same file (by path, or through a link or a
//! second name of one file) are a usage error, found by [`Outputs::distinct`] before a command
//! does its work.

use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// Links followed before a path counts as a loop (Linux's own limit).
const MAX_LINKS: usize = 40;

/// Why outputs could not be written.
#[derive(Debug)]
pub enum OutputError {
    /// The command line names one file twice (exit 2).
    Usage(String),
    /// A target cannot be written (exit 1); nothing was written.
    Io(String),
}

impl OutputError {
    /// Prints the message and returns the exit code that goes with it.
    pub fn report(&self) -> std::process::ExitCode {
        match self {
            Self::Usage(m) => {
                super::error_line(m);
                super::exit(super::USAGE)
            }
            Self::Io(m) => {
                super::error_line(m);
                super::exit(super::FAILURE)
            }
        }
    }
}

/// One output: the option that named it, where it goes, its bytes.
struct Output {
    flag: String,
    path: Option<PathBuf>,
    bytes: Vec<u8>,
}

/// The outputs of one command, written together by [`Outputs::commit`].
#[derive(Default)]
pub struct Outputs {
    items: Vec<Output>,
}

/// Where one output goes once its path is looked at.
enum Target {
    /// Standard output.
    Stdout,
    /// Standard error.
    Stderr,
    /// A character device or FIFO, opened for writing without creating or truncating.
    Stream(PathBuf),
    /// A regular file (absent or present) at this resolved path, replaced atomically.
    File(PathBuf),
}

impl Outputs {
    /// Checks, before a command does its work, that no two of `paths` (each with the option
    /// that named it) are the same file. `None` means stdout, which only one output may use.
    pub fn distinct<'a>(
        paths: impl IntoIterator<Item = (&'a str, Option<&'a Path>)>,
    ) -> Result<(), OutputError> {
        let mut seen: Vec<(&str, Identity)> = Vec::new();
        for (flag, path) in paths {
            let id = identity(path)?;
            if let Some((first, _)) = seen.iter().find(|(_, other)| *other == id) {
                let what = path.map_or_else(
                    || "standard output".to_owned(),
                    |p| format!("`{}`", p.display()),
                );
                return Err(OutputError::Usage(format!(
                    "{first} and {flag} both write {what}; give each output its own file"
                )));
            }
            seen.push((flag, id));
        }
        Ok(())
    }

    /// Adds an output named by `flag`: to `path`, or to stdout when `path` is `None` or `-`.
    pub fn add(&mut self, flag: &str, path: Option<&Path>, bytes: impl Into<Vec<u8>>) {
        self.items.push(Output {
            flag: flag.to_owned(),
            path: path.map(Path::to_owned),
            bytes: bytes.into(),
        });
    }

    /// Writes every output, or none of the files when any of them cannot be written.
    pub fn commit(self) -> Result<(), OutputError> {
        Self::distinct(
            self.items
                .iter()
                .map(|o| (o.flag.as_str(), o.path.as_deref())),
        )?;
        let mut targets = Vec::with_capacity(self.items.len());
        for item in &self.items {
            let target = classify(item.path.as_deref())
                .map_err(|e| OutputError::Io(cannot_write(item, &e)))?;
            targets.push(target);
        }
        // Stage every file; a staged file that is dropped unpersisted is deleted.
        let mut staged = Vec::new();
        for (item, target) in self.items.iter().zip(&targets) {
            if let Target::File(path) = target {
                let tmp = stage(path, &item.bytes)
                    .map_err(|e| OutputError::Io(cannot_write(item, &e)))?;
                staged.push((tmp, path, item));
            }
        }
        for (item, target) in self.items.iter().zip(&targets) {
            let written = match target {
                Target::Stdout => {
                    let mut out = io::stdout().lock();
                    out.write_all(&item.bytes).and_then(|()| out.flush())
                }
                Target::Stderr => io::stderr().lock().write_all(&item.bytes),
                Target::Stream(path) => fs::OpenOptions::new()
                    .write(true)
                    .open(path)
                    .and_then(|mut f| f.write_all(&item.bytes)),
                Target::File(_) => Ok(()),
            };
            written.map_err(|e| OutputError::Io(cannot_write(item, &e)))?;
        }
        let mut dirs: Vec<PathBuf> = Vec::new();
        for (tmp, path, item) in staged {
            tmp.persist(path)
                .map_err(|e| OutputError::Io(cannot_write(item, &e.error)))?;
            let dir = folder(path).to_owned();
            if !dirs.contains(&dir) {
                dirs.push(dir);
            }
        }
        // The renames themselves reach the disk with their folders (best effort: not every
        // file system lets a folder be opened for fsync).
        for dir in dirs {
            if let Ok(d) = fs::File::open(&dir) {
                let _ = d.sync_all();
            }
        }
        Ok(())
    }
}

/// `cannot write `PATH` (--flag): reason`, with the reason free of temporary file names.
fn cannot_write(item: &Output, e: &io::Error) -> String {
    let what = item.path.as_deref().map_or_else(
        || "standard output".to_owned(),
        |p| format!("`{}`", p.display()),
    );
    format!("cannot write {what} ({}): {}", item.flag, reason(e))
}

/// The error's own words, without the path context `tempfile` adds to its errors (which names
/// the temporary file, not the user's): the operating system's message where there is one,
/// this module's own message, or else the kind of error.
fn reason(e: &io::Error) -> String {
    match e.raw_os_error() {
        Some(code) => io::Error::from_raw_os_error(code).to_string(),
        None if e.kind() == io::ErrorKind::Other => e.to_string(),
        None => e.kind().to_string(),
    }
}

/// What two outputs are compared by: stdout, an existing file's device and inode, or for an
/// absent file the resolved path (its folder canonical).
#[derive(Debug, PartialEq)]
enum Identity {
    Stdout,
    Stderr,
    Node(u64, u64),
    Absent(PathBuf),
}

fn identity(path: Option<&Path>) -> Result<Identity, OutputError> {
    let Some(path) = path.filter(|p| p.as_os_str() != "-") else {
        return Ok(Identity::Stdout);
    };
    match own_stream(path) {
        Some(Target::Stdout) => return Ok(Identity::Stdout),
        Some(_) => return Ok(Identity::Stderr),
        None => {}
    }
    let resolved = resolve_links(path).map_err(|e| {
        OutputError::Io(format!("cannot write `{}`: {}", path.display(), reason(&e)))
    })?;
    match fs::metadata(&resolved) {
        Ok(m) => Ok(node(&m)),
        Err(_) => {
            let dir =
                fs::canonicalize(folder(&resolved)).unwrap_or_else(|_| folder(&resolved).into());
            Ok(Identity::Absent(
                dir.join(resolved.file_name().unwrap_or_default()),
            ))
        }
    }
}

#[cfg(unix)]
fn node(m: &fs::Metadata) -> Identity {
    use std::os::unix::fs::MetadataExt;
    Identity::Node(m.dev(), m.ino())
}

#[cfg(not(unix))]
fn node(_: &fs::Metadata) -> Identity {
    Identity::Absent(PathBuf::new())
}

/// The folder a path's file is in (`.` for a bare name).
fn folder(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Follows `path` while it is a symbolic link; the result may not exist (a link to a file
/// yet to be written).
fn resolve_links(path: &Path) -> io::Result<PathBuf> {
    let mut path = path.to_owned();
    for _ in 0..MAX_LINKS {
        match fs::symlink_metadata(&path) {
            Ok(m) if m.file_type().is_symlink() => {
                let link = fs::read_link(&path)?;
                path = folder(&path).join(link);
            }
            _ => return Ok(path),
        }
    }
    Err(io::Error::other(format!(
        "more than {MAX_LINKS} symbolic links (a loop?)"
    )))
}

/// `Target::Stdout` or `Target::Stderr` when `path`, followed as the kernel follows it, is the
/// file this process's stdout or stderr already has open (`/dev/stdout` is a link to
/// `/proc/self/fd/1`, whose target is a pipe, a socket or a file the shell opened, perhaps
/// for appending): writing to the open stream is what the user meant, where replacing the
/// file it names would drop what the shell appended to.
#[cfg(unix)]
fn own_stream(path: &Path) -> Option<Target> {
    use std::os::fd::AsFd;
    use std::os::unix::fs::MetadataExt;
    let meta = fs::metadata(path).ok()?;
    let same = |fd: std::os::fd::BorrowedFd<'_>| {
        fd.try_clone_to_owned()
            .ok()
            .and_then(|fd| fs::File::from(fd).metadata().ok())
            .is_some_and(|m| (m.dev(), m.ino()) == (meta.dev(), meta.ino()))
    };
    if same(io::stdout().as_fd()) {
        Some(Target::Stdout)
    } else if same(io::stderr().as_fd()) {
        Some(Target::Stderr)
    } else {
        None
    }
}

#[cfg(not(unix))]
fn own_stream(_: &Path) -> Option<Target> {
    None
}

fn classify(path: Option<&Path>) -> io::Result<Target> {
    let Some(path) = path.filter(|p| p.as_os_str() != "-") else {
        return Ok(Target::Stdout);
    };
    if let Some(stream) = own_stream(path) {
        return Ok(stream);
    }
    let resolved = resolve_links(path)?;
    let meta = match fs::metadata(&resolved) {
        Ok(m) => m,
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            // A link the kernel resolves but a path cannot name (`/proc/self/fd/3` of a pipe
            // reads `pipe:[…]`): write through a stream; a file has no name to replace.
            if let Ok(kernel) = fs::metadata(path) {
                if kernel.is_file() {
                    return Err(io::Error::other(
                        "it leads to a file no path names (a deleted file?); name the file itself",
                    ));
                }
                return stream_of(path, &kernel);
            }
            let dir = folder(&resolved);
            return match fs::metadata(dir) {
                Ok(d) if d.is_dir() => Ok(Target::File(resolved)),
                Ok(_) => Err(io::Error::other(format!(
                    "`{}` is not a folder",
                    dir.display()
                ))),
                Err(_) => Err(io::Error::other(format!(
                    "the folder `{}` does not exist",
                    dir.display()
                ))),
            };
        }
        Err(e) => return Err(e),
    };
    if meta.file_type().is_file() {
        return Ok(Target::File(resolved));
    }
    stream_of(&resolved, &meta)
}

/// A target that is not a regular file: a character device or FIFO is written through,
/// anything else refused.
fn stream_of(path: &Path, meta: &fs::Metadata) -> io::Result<Target> {
    let kind = meta.file_type();
    if kind.is_dir() {
        return Err(io::Error::other("it is a folder"));
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if kind.is_char_device() || kind.is_fifo() {
            return Ok(Target::Stream(path.to_owned()));
        }
    }
    Err(io::Error::other(
        "it is neither a regular file, a character device nor a FIFO",
    ))
}

/// Writes `bytes` to a temporary file in the folder of `path`, with the permissions (and,
/// where allowed, the owner) of the file it will replace, flushed to disk.
fn stage(path: &Path, bytes: &[u8]) -> io::Result<tempfile::NamedTempFile> {
    let existing = fs::metadata(path).ok();
    let mut builder = tempfile::Builder::new();
    let prefix = format!(
        ".{}.",
        path.file_name().unwrap_or_default().to_string_lossy()
    );
    builder.prefix(&prefix);
    #[cfg(unix)]
    if existing.is_none() {
        use std::os::unix::fs::PermissionsExt;
        // The mode is passed to open(2), so the umask applies as for any new file.
        builder.permissions(fs::Permissions::from_mode(0o666));
    }
    let mut tmp = builder.tempfile_in(folder(path))?;
    tmp.write_all(bytes)?;
    if let Some(meta) = &existing {
        tmp.as_file().set_permissions(meta.permissions())?;
        #[cfg(unix)]
        keep_owner(tmp.as_file(), meta);
    }
    tmp.as_file().sync_all()?;
    Ok(tmp)
}

/// Gives the staged file the owner of the file it replaces, where the process may (root may;
/// another user may only keep its own), so replacing a file does not change who owns it.
#[cfg(unix)]
fn keep_owner(file: &fs::File, meta: &fs::Metadata) {
    use std::os::unix::fs::MetadataExt;
    let Ok(mine) = file.metadata() else { return };
    if (mine.uid(), mine.gid()) != (meta.uid(), meta.gid()) {
        let _ = std::os::unix::fs::fchown(file, Some(meta.uid()), Some(meta.gid()));
    }
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    //! Each kind of target is tested end to end, as root and as `nobody`, in
    //! `fuzzyc/tests/output_files.rs`; here what a command line cannot reach.
    use super::Outputs;

    #[test]
    fn a_link_loop_is_an_error_and_writes_nothing() {
        let dir = tempfile::tempdir().expect("temp dir");
        let (a, b) = (dir.path().join("a"), dir.path().join("b"));
        std::os::unix::fs::symlink(&b, &a).expect("link");
        std::os::unix::fs::symlink(&a, &b).expect("link");
        let mut out = Outputs::default();
        out.add("--csv", Some(&a), "x");
        let err = out.commit().expect_err("a loop");
        assert!(format!("{err:?}").contains("symbolic links"), "{err:?}");
        assert_eq!(std::fs::read_dir(dir.path()).expect("dir").count(), 2);
    }
}
