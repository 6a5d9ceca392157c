//! The README's commands do what it says: every `cargo run --release -p fuzzyc -- …` line of
//! its `sh` blocks runs (with the built binary, in a temp folder that sees the repository's
//! `rules/`, `tests/` and `examples/`) and succeeds, and every command of its command table is
//! a subcommand with `--help`.

use std::path::{Path, PathBuf};
use std::process::Command;

const RUN: &str = "cargo run --release -p fuzzyc -- ";

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn readme() -> String {
    std::fs::read_to_string(repo().join("README.md")).expect("README.md")
}

/// The lines of the README's ```sh blocks, without trailing `# …` comments.
fn shell_lines(text: &str) -> Vec<String> {
    let mut lines = Vec::new();
    let mut inside = false;
    for line in text.lines() {
        match line.trim() {
            "```sh" => inside = true,
            "```" => inside = false,
            l if inside => {
                let code = l.split("   #").next().unwrap_or(l).trim_end();
                lines.push(code.to_owned());
            }
            _ => {}
        }
    }
    lines
}

#[test]
fn every_readme_command_runs() {
    let dir = tempfile::tempdir().unwrap();
    for folder in ["rules", "tests", "examples"] {
        std::os::unix::fs::symlink(repo().join(folder), dir.path().join(folder)).unwrap();
    }
    let bin = env!("CARGO_BIN_EXE_fuzzyc");
    let commands: Vec<String> = shell_lines(&readme())
        .into_iter()
        .filter(|l| l.contains(RUN))
        .map(|l| l.replace(RUN, &format!("'{bin}' ")))
        .collect();
    assert!(commands.len() >= 7, "{commands:?}");
    for command in &commands {
        let out = Command::new("sh")
            .args(["-c", command])
            .current_dir(dir.path())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "`{command}` failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let wrote_file = command.contains("--svg ") || command.contains(" -o ");
        assert!(
            !out.stdout.is_empty() || wrote_file,
            "`{command}` printed nothing"
        );
    }
    // The one command that writes a file wrote it.
    assert!(dir.path().join("step.svg").exists());
}

#[test]
fn every_command_of_the_table_is_a_subcommand() {
    let text = readme();
    let names: Vec<&str> = text
        .lines()
        .filter_map(|l| l.strip_prefix("| `fuzzyc "))
        .filter_map(|l| l.split([' ', '`']).next())
        .collect();
    assert!(names.len() >= 9, "{names:?}");
    for name in names {
        let out = Command::new(env!("CARGO_BIN_EXE_fuzzyc"))
            .args([name, "--help"])
            .output()
            .unwrap();
        assert!(out.status.success(), "`fuzzyc {name} --help` failed");
    }
}
