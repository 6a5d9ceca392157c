//! The output layer of every command, end to end: what each kind of target gets (a new or
//! existing file, a symbolic link, a character device, a FIFO, `-`, a folder), that a failure
//! leaves no output behind, and that two outputs naming one file are a usage error.
//!
//! Every case runs as the test's own user and, when that is root (as in CI), also as `nobody`
//! through `setpriv`, since root may replace what a normal user cannot.

use std::os::unix::fs::{FileTypeExt, MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

const NOBODY: u32 = 65534;

fn is_root() -> bool {
    std::fs::metadata("/proc/self").is_ok_and(|m| m.uid() == 0)
}

/// Who a case runs as: the test's user, and `nobody` too when that is root.
#[derive(Debug, Clone, Copy, PartialEq)]
enum User {
    Me,
    Nobody,
}

fn users() -> Vec<User> {
    if is_root() {
        vec![User::Me, User::Nobody]
    } else {
        vec![User::Me]
    }
}

/// The binary and the input files the cases read, hard-linked (or copied) into a folder any
/// user may read: the checkout itself may be private to its owner (a clone in a 0700 temp
/// folder), which `nobody` could not enter. Shared by the test process's cases.
struct Stage {
    dir: PathBuf,
}

fn stage() -> &'static Stage {
    static STAGE: std::sync::OnceLock<Stage> = std::sync::OnceLock::new();
    STAGE.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("fuzzyc-output-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("stage folder");
        std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o755)).expect("chmod");
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let files = [
            (PathBuf::from(env!("CARGO_BIN_EXE_fuzzyc")), "fuzzyc", 0o755),
            (root.join("rules/drive.fcl"), "drive.fcl", 0o644),
            (
                root.join("examples/sim/pid_step.toml"),
                "pid_step.toml",
                0o644,
            ),
        ];
        for (from, name, mode) in files {
            let to = dir.join(name);
            let _ = std::fs::remove_file(&to);
            if std::fs::hard_link(&from, &to).is_err() {
                std::fs::copy(&from, &to).expect("stage a file");
            }
            std::fs::set_permissions(&to, std::fs::Permissions::from_mode(mode)).expect("chmod");
        }
        Stage { dir }
    })
}

/// A staged input by its repository path (`rules/drive.fcl`, `examples/sim/pid_step.toml`).
fn repo(path: &str) -> String {
    let name = Path::new(path).file_name().expect("a file");
    stage().dir.join(name).display().to_string()
}

fn command(user: User, dir: &Path, args: &[&str]) -> Command {
    let bin = stage().dir.join("fuzzyc").display().to_string();
    let mut c = match user {
        User::Me => Command::new(&bin),
        User::Nobody => {
            let mut c = Command::new("setpriv");
            c.args([
                format!("--reuid={NOBODY}"),
                format!("--regid={NOBODY}"),
                "--clear-groups".to_owned(),
                bin,
            ]);
            c
        }
    };
    c.args(args).current_dir(dir);
    c
}

fn fuzzyc(user: User, dir: &Path, args: &[&str]) -> Output {
    command(user, dir, args)
        .stdin(Stdio::null())
        .output()
        .expect("runs")
}

/// A folder the user may write in.
fn folder(user: User) -> tempfile::TempDir {
    let d = tempfile::tempdir().expect("temp dir");
    if user == User::Nobody {
        std::fs::set_permissions(d.path(), std::fs::Permissions::from_mode(0o777)).expect("chmod");
    }
    d
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .expect("dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn gen_args(out: &str) -> Vec<String> {
    vec![
        "gen".into(),
        repo("rules/drive.fcl"),
        "-o".into(),
        out.to_owned(),
    ]
}

fn run_gen(user: User, dir: &Path, out: &str) -> Output {
    let args = gen_args(out);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    fuzzyc(user, dir, &args)
}

fn generated() -> Vec<u8> {
    let out = run_gen(User::Me, Path::new("."), "-");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The umask of a child process (the test's own, which `setpriv` keeps).
fn umask() -> u32 {
    let status = std::fs::read_to_string("/proc/self/status").expect("/proc/self/status");
    let line = status
        .lines()
        .find_map(|l| l.strip_prefix("Umask:"))
        .expect("Umask line");
    u32::from_str_radix(line.trim(), 8).expect("octal umask")
}

#[test]
fn new_and_existing_files_are_replaced_atomically_keeping_mode_and_owner() {
    let code = generated();
    for user in users() {
        let d = folder(user);
        let out = run_gen(user, d.path(), "new.rs");
        assert!(out.status.success(), "{user:?}: {}", stderr(&out));
        let new = d.path().join("new.rs");
        assert_eq!(std::fs::read(&new).expect("written"), code);
        let mode = std::fs::metadata(&new).expect("meta").mode() & 0o7777;
        assert_eq!(mode, 0o666 & !umask(), "{user:?}: mode {mode:o}");

        let old = d.path().join("old.rs");
        std::fs::write(&old, b"old").expect("write");
        std::fs::set_permissions(&old, std::fs::Permissions::from_mode(0o640)).expect("chmod");
        if user == User::Nobody {
            std::os::unix::fs::chown(&old, Some(NOBODY), Some(NOBODY)).expect("chown");
        }
        let out = run_gen(user, d.path(), "old.rs");
        assert!(out.status.success(), "{user:?}: {}", stderr(&out));
        assert_eq!(std::fs::read(&old).expect("written"), code);
        let meta = std::fs::metadata(&old).expect("meta");
        assert_eq!(meta.mode() & 0o7777, 0o640, "{user:?}");
        assert_eq!(
            names(d.path()),
            ["new.rs", "old.rs"],
            "{user:?}: no temp file left"
        );
    }
    // Root replacing a file it does not own keeps the owner.
    if is_root() {
        let d = folder(User::Me);
        let theirs = d.path().join("theirs.rs");
        std::fs::write(&theirs, b"old").expect("write");
        std::os::unix::fs::chown(&theirs, Some(NOBODY), Some(NOBODY)).expect("chown");
        assert!(run_gen(User::Me, d.path(), "theirs.rs").status.success());
        let meta = std::fs::metadata(&theirs).expect("meta");
        assert_eq!((meta.uid(), meta.gid()), (NOBODY, NOBODY));
    }
}

#[test]
fn a_symlink_is_followed_and_kept() {
    let code = generated();
    for user in users() {
        let d = folder(user);
        std::os::unix::fs::symlink("target.rs", d.path().join("link.rs")).expect("link");
        std::fs::create_dir(d.path().join("sub")).expect("mkdir");
        if user == User::Nobody {
            std::os::unix::fs::chown(d.path().join("sub"), Some(NOBODY), Some(NOBODY))
                .expect("chown");
        }
        // A dangling link, then one to an existing file, then a link to a link in a subfolder.
        std::os::unix::fs::symlink("../link.rs", d.path().join("sub/chain.rs")).expect("link");
        for out_name in ["link.rs", "link.rs", "sub/chain.rs"] {
            let out = run_gen(user, d.path(), out_name);
            assert!(
                out.status.success(),
                "{user:?} {out_name}: {}",
                stderr(&out)
            );
            let link = std::fs::symlink_metadata(d.path().join("link.rs")).expect("meta");
            assert!(
                link.file_type().is_symlink(),
                "{user:?}: the link stays a link"
            );
            assert_eq!(
                std::fs::read(d.path().join("target.rs")).expect("target"),
                code
            );
            assert!(
                std::fs::symlink_metadata(d.path().join("sub/chain.rs"))
                    .expect("meta")
                    .file_type()
                    .is_symlink()
            );
        }
        assert_eq!(names(d.path()), ["link.rs", "sub", "target.rs"]);
    }
}

#[test]
fn a_character_device_is_written_through_never_replaced() {
    for user in users() {
        let d = folder(user);
        // Root makes its own null device; any user can write /dev/null itself.
        let device: PathBuf = if is_root() {
            let path = d.path().join("mynull");
            let made = Command::new("mknod")
                .args(["-m", "666"])
                .arg(&path)
                .args(["c", "1", "3"])
                .status()
                .expect("mknod");
            assert!(made.success());
            path
        } else {
            PathBuf::from("/dev/null")
        };
        let dev = device.display().to_string();
        for args in [
            vec![
                "sim".to_owned(),
                repo("examples/sim/pid_step.toml"),
                "--json".into(),
                dev.clone(),
            ],
            gen_args(&dev),
            vec![
                "fmt".into(),
                repo("rules/drive.fcl"),
                "-o".into(),
                dev.clone(),
            ],
        ] {
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            let out = fuzzyc(user, d.path(), &args);
            assert!(out.status.success(), "{user:?} {args:?}: {}", stderr(&out));
            let meta = std::fs::symlink_metadata(&device).expect("meta");
            assert!(
                meta.file_type().is_char_device(),
                "{user:?} {args:?}: replaced"
            );
        }
        // The device's own /dev/null stays what it is too.
        let out = run_gen(user, d.path(), "/dev/null");
        assert!(out.status.success(), "{}", stderr(&out));
        let null = std::fs::metadata("/dev/null").expect("meta");
        assert!(null.file_type().is_char_device());
        if is_root() {
            assert_eq!(names(d.path()), ["mynull"]);
        }
    }
}

#[test]
fn a_full_device_is_an_error() {
    let out = run_gen(User::Me, Path::new("."), "/dev/full");
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("cannot write `/dev/full` (-o): No space left on device"));
    assert!(
        std::fs::metadata("/dev/full")
            .expect("meta")
            .file_type()
            .is_char_device()
    );
}

#[test]
fn a_fifo_is_written_through() {
    let code = generated();
    for user in users() {
        let d = folder(user);
        let fifo = d.path().join("pipe");
        let made = Command::new("mkfifo").arg(&fifo).status().expect("mkfifo");
        assert!(made.success());
        if user == User::Nobody {
            std::os::unix::fs::chown(&fifo, Some(NOBODY), Some(NOBODY)).expect("chown");
        }
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::read(fifo).expect("read the FIFO"))
        };
        let out = run_gen(user, d.path(), "pipe");
        assert!(out.status.success(), "{user:?}: {}", stderr(&out));
        assert_eq!(reader.join().expect("reader"), code);
        let meta = std::fs::symlink_metadata(&fifo).expect("meta");
        assert!(meta.file_type().is_fifo(), "{user:?}: replaced");
    }
}

#[test]
fn a_dash_is_stdout() {
    let code = generated();
    let d = folder(User::Me);
    let out = run_gen(User::Me, d.path(), "-");
    assert_eq!(out.stdout, code);
    assert!(names(d.path()).is_empty());
}

#[test]
fn the_own_stdout_and_stderr_by_name_are_written_to_their_open_streams() {
    let code = generated();
    for user in users() {
        // A shell's `>> log`: the file stdout has open for appending keeps what it held.
        let d = folder(user);
        let log = d.path().join("log");
        std::fs::write(&log, "kept\n").expect("write");
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(&log)
            .expect("open");
        let inode = file.metadata().expect("meta").ino();
        let args = gen_args("/dev/stdout");
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let status = command(user, d.path(), &args)
            .stdin(Stdio::null())
            .stdout(Stdio::from(file))
            .status()
            .expect("runs");
        assert!(status.success(), "{user:?}");
        let mut want = b"kept\n".to_vec();
        want.extend_from_slice(&code);
        let log_now = std::fs::read(&log).expect("read");
        assert!(
            log_now == want,
            "{user:?}: the log should hold its line and the output after it: {:?}…",
            String::from_utf8_lossy(&log_now[..log_now.len().min(40)])
        );
        assert_eq!(
            std::fs::metadata(&log).expect("meta").ino(),
            inode,
            "{user:?}"
        );
        // A pipe, which `/dev/stdout` reaches through `/proc/self/fd/1 -> pipe:[…]`.
        let out = run_gen(user, d.path(), "/dev/stdout");
        assert!(out.status.success(), "{user:?}: {}", stderr(&out));
        assert!(out.stdout == code, "{user:?}: stdout is not the output");
        let out = run_gen(user, d.path(), "/dev/stderr");
        assert!(out.status.success(), "{user:?}");
        assert!(out.stderr == code, "{user:?}: stderr is not the output");
        assert_eq!(names(d.path()), ["log"], "{user:?}");
    }
    // A `/proc` link another descriptor leads through: to a pipe it is written through, to a
    // file no path names (deleted) it is refused.
    let bin = stage().dir.join("fuzzyc").display().to_string();
    let gen_fd3 = format!("{bin} gen {} -o /proc/self/fd/3", repo("rules/drive.fcl"));
    let piped = Command::new("sh")
        .args(["-c", &format!("{gen_fd3} 3>&1 1>/dev/null")])
        .output()
        .expect("sh");
    assert!(piped.status.success(), "{}", stderr(&piped));
    assert!(piped.stdout == code, "fd 3's pipe is not the output");
    let d = folder(User::Me);
    let deleted = Command::new("sh")
        .args(["-c", &format!("exec 3>gone; rm gone; {gen_fd3}")])
        .current_dir(d.path())
        .output()
        .expect("sh");
    assert_eq!(deleted.status.code(), Some(1), "{}", stderr(&deleted));
    assert!(
        stderr(&deleted).contains("no path names"),
        "{}",
        stderr(&deleted)
    );
    assert!(names(d.path()).is_empty());
    // Two outputs reaching stdout, one by name, are the usage error of one file named twice.
    let out = fuzzyc(
        User::Me,
        Path::new("."),
        &[
            "sim",
            &repo("examples/drive/bar.toml"),
            "--json",
            "/dev/stdout",
            "--csv",
            "-",
        ],
    );
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("both write"), "{}", stderr(&out));
    assert!(out.stdout.is_empty());
}

#[test]
fn a_failed_output_leaves_no_output_behind() {
    for user in users() {
        let d = folder(user);
        std::fs::create_dir(d.path().join("adir")).expect("mkdir");
        let out = fuzzyc(
            user,
            d.path(),
            &[
                "sim",
                &repo("examples/sim/pid_step.toml"),
                "--csv",
                "out.csv",
                "--svg",
                "out.svg",
                "--json",
                "adir",
            ],
        );
        assert_eq!(out.status.code(), Some(1), "{user:?}");
        assert_eq!(
            stderr(&out).trim(),
            "error: cannot write `adir` (--json): it is a folder"
        );
        assert!(out.stdout.is_empty());
        assert_eq!(names(d.path()), ["adir"], "{user:?}");

        // A folder that does not exist, and one the user may not write in.
        for svg in ["missing/out.svg", "locked/out.svg"] {
            std::fs::create_dir_all(d.path().join("locked")).expect("mkdir");
            std::fs::set_permissions(
                d.path().join("locked"),
                std::fs::Permissions::from_mode(0o555),
            )
            .expect("chmod");
            let out = fuzzyc(
                user,
                d.path(),
                &[
                    "sim",
                    &repo("examples/sim/pid_step.toml"),
                    "--csv",
                    "out.csv",
                    "--svg",
                    svg,
                ],
            );
            let text = stderr(&out);
            if svg.starts_with("locked") && user == User::Me && is_root() {
                // Root may write anywhere.
                assert!(out.status.success(), "{text}");
                std::fs::remove_file(d.path().join(svg)).expect("rm");
                std::fs::remove_file(d.path().join("out.csv")).expect("rm");
                continue;
            }
            assert_eq!(out.status.code(), Some(1), "{user:?} {svg}: {text}");
            assert!(
                text.contains(&format!("cannot write `{svg}` (--svg)")),
                "{text}"
            );
            assert!(
                !text.contains(".tmp") && !text.contains(".out.svg."),
                "{text}"
            );
            assert!(out.stdout.is_empty(), "no metrics printed for a failed run");
            assert_eq!(names(d.path()), ["adir", "locked"], "{user:?} {svg}");
        }
        std::fs::set_permissions(
            d.path().join("locked"),
            std::fs::Permissions::from_mode(0o755),
        )
        .expect("chmod");
    }
}

#[test]
fn two_outputs_naming_one_file_are_a_usage_error() {
    let d = folder(User::Me);
    std::os::unix::fs::symlink("f", d.path().join("alias")).expect("link");
    std::fs::write(d.path().join("g"), b"keep").expect("write");
    std::fs::hard_link(d.path().join("g"), d.path().join("g2")).expect("hard link");
    let pid = repo("examples/sim/pid_step.toml");
    for (args, first, second, file) in [
        (
            vec!["--csv", "f", "--json", "f", "--svg", "f"],
            "--csv",
            "--json",
            "f",
        ),
        (
            vec!["--csv", "f", "--svg", "alias"],
            "--csv",
            "--svg",
            "alias",
        ),
        (vec!["--csv", "g", "--json", "g2"], "--csv", "--json", "g2"),
        (
            vec!["--svg", "./f", "--json", "f"],
            "--json",
            "--svg",
            "./f",
        ),
    ] {
        let mut all = vec!["sim", pid.as_str()];
        all.extend(&args);
        let out = fuzzyc(User::Me, d.path(), &all);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert_eq!(
            stderr(&out).trim(),
            format!(
                "error: {first} and {second} both write `{file}`; give each output its own file"
            ),
            "{args:?}"
        );
        assert_eq!(names(d.path()), ["alias", "g", "g2"], "{args:?}");
        assert_eq!(std::fs::read(d.path().join("g")).expect("read"), b"keep");
    }
    // Metrics to stdout and the CSV to `-` would interleave.
    let out = fuzzyc(User::Me, d.path(), &["sim", &pid, "--csv", "-"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("--csv and --json both write standard output"));
}
