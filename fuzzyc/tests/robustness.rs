//! The front end never panics, never hangs, and every diagnostic it returns points inside the
//! file — on random bytes, on every truncation of every corpus file, and on token-level
//! mutations (delete, duplicate, swap, replace) of every corpus file.
//!
//! Case counts (at least 100 000 in all): truncations at every byte of every distinct corpus
//! file (197 702 bytes in 122 files), `MUTATIONS_PER_FILE` mutation sets per file (36 600),
//! and `RANDOM_CASES` random byte strings and random keyword soups (20 000). About 60 CPU
//! seconds at the test profile's opt-level 1, nearly all of it parsing.

mod common;

use common::{compile_bytes, corpus, render_all, result_problems};
use fuzzyc::front::FrontOptions;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};

const MUTATIONS_PER_FILE: u32 = 300;
const RANDOM_CASES: u32 = 10_000;
/// One input taking longer than this is a hang.
const HANG: Duration = Duration::from_secs(20);

/// A process-wide watchdog: each case records what it is running; if one case runs longer
/// than [`HANG`], the process exits with the input named, instead of blocking CI.
struct Watchdog {
    started_ms: AtomicU64,
    current: Mutex<String>,
    epoch: Instant,
}

fn watchdog() -> &'static Arc<Watchdog> {
    static DOG: OnceLock<Arc<Watchdog>> = OnceLock::new();
    DOG.get_or_init(|| {
        let dog = Arc::new(Watchdog {
            started_ms: AtomicU64::new(u64::MAX),
            current: Mutex::new(String::new()),
            epoch: Instant::now(),
        });
        let watched = Arc::clone(&dog);
        std::thread::spawn(move || {
            loop {
                std::thread::sleep(Duration::from_millis(500));
                let started = watched.started_ms.load(Ordering::SeqCst);
                let now = watched.epoch.elapsed().as_millis() as u64;
                if started != u64::MAX && now.saturating_sub(started) > HANG.as_millis() as u64 {
                    let what = watched
                        .current
                        .lock()
                        .map(|s| s.clone())
                        .unwrap_or_default();
                    eprintln!("HANG: the front end ran over {HANG:?} on: {what}");
                    std::process::exit(3);
                }
            }
        });
        dog
    })
}

/// Compiles one input under the watchdog and returns what is wrong with the result.
fn check_case(label: &dyn Fn() -> String, bytes: &[u8]) -> Result<(), String> {
    check_named(label, "case.fcl", bytes)
}

/// [`check_case`] for a file called `file_name` (its extension chooses `.fll` or `.fis`).
fn check_named(label: &dyn Fn() -> String, file_name: &str, bytes: &[u8]) -> Result<(), String> {
    let dog = watchdog();
    if let Ok(mut current) = dog.current.lock() {
        current.clear();
        current.push_str(&label());
    }
    dog.started_ms
        .store(dog.epoch.elapsed().as_millis() as u64, Ordering::SeqCst);
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        let (source, result) = compile_bytes(file_name, bytes, &FrontOptions::default());
        let mut problems = result_problems(&source, &result);
        let rendered = render_all(&source, &result);
        if result.is_err() && !rendered.contains("error[") {
            problems.push(format!("rendering shows no error:\n{rendered}"));
        }
        problems
    }));
    dog.started_ms.store(u64::MAX, Ordering::SeqCst);
    match outcome {
        Ok(problems) if problems.is_empty() => Ok(()),
        Ok(problems) => Err(format!("{}: {}", label(), problems.join("; "))),
        Err(panic) => {
            let message = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| (*s).to_owned()))
                .unwrap_or_default();
            Err(format!("{}: PANIC {message}", label()))
        }
    }
}

/// Runs `cases` on two threads (CI has two cores) and fails listing the first bad ones.
fn run_all(name: &str, cases: Vec<(String, Vec<u8>)>) {
    let total = cases.len();
    let chunks: Vec<&[(String, Vec<u8>)]> = cases.chunks(total.div_ceil(2).max(1)).collect();
    let failures: Vec<String> = std::thread::scope(|scope| {
        let handles: Vec<_> = chunks
            .into_iter()
            .map(|chunk| {
                scope.spawn(move || {
                    chunk
                        .iter()
                        .filter_map(|(label, bytes)| check_case(&|| label.clone(), bytes).err())
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("worker thread"))
            .collect()
    });
    assert!(
        failures.is_empty(),
        "{name}: {} of {total} cases failed; first ones:\n{}",
        failures.len(),
        failures
            .iter()
            .take(15)
            .cloned()
            .collect::<Vec<_>>()
            .join("\n")
    );
    eprintln!("{name}: {total} cases passed");
}

#[test]
fn truncations_at_every_byte_of_every_corpus_file() {
    let mut cases = Vec::new();
    for (name, bytes) in corpus() {
        for cut in 0..bytes.len() {
            cases.push((
                format!("{name} truncated to {cut} bytes"),
                bytes[..cut].to_vec(),
            ));
        }
    }
    assert!(cases.len() > 100_000, "only {} truncations", cases.len());
    run_all("truncations", cases);
}

/// A token of the simple lexer used for mutations: identifiers/numbers, single punctuation
/// characters (and `:=`, `..`, `(*`, `*)`), or runs of whitespace.
fn tokens(text: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(c) = rest.chars().next() {
        let len = if c.is_alphanumeric()
            || c == '_'
            || c == '.' && rest[1..].starts_with(|d: char| d.is_ascii_digit())
        {
            rest.find(|d: char| !(d.is_alphanumeric() || d == '_' || d == '.'))
                .unwrap_or(rest.len())
        } else if c.is_whitespace() {
            rest.find(|d: char| !d.is_whitespace())
                .unwrap_or(rest.len())
        } else if [":=", "..", "(*", "*)", "/*", "*/", "//"]
            .iter()
            .any(|p| rest.starts_with(p))
        {
            2
        } else {
            c.len_utf8()
        };
        out.push(&rest[..len]);
        rest = &rest[len..];
    }
    out
}

const VOCABULARY: &[&str] = &[
    "FUNCTION_BLOCK",
    "END_FUNCTION_BLOCK",
    "VAR_INPUT",
    "VAR_OUTPUT",
    "END_VAR",
    "FUZZIFY",
    "END_FUZZIFY",
    "DEFUZZIFY",
    "END_DEFUZZIFY",
    "RULEBLOCK",
    "END_RULEBLOCK",
    "RULETABLE",
    "END_RULETABLE",
    "OPTION",
    "END_OPTION",
    "TERM",
    "RULE",
    "IF",
    "THEN",
    "IS",
    "IZ",
    "AND",
    "OR",
    "NOT",
    "WITH",
    "METHOD",
    "DEFAULT",
    "RANGE",
    "ACCU",
    "ACT",
    "COG",
    "COGS",
    "MIN",
    "MAX",
    "NC",
    "REAL",
    "TRIAN",
    "TRAPE",
    "GAUSS",
    "GBELL",
    "SIGM",
    "Triangle",
    "Ramp",
    "Function",
    "Linear",
    "very",
    "if",
    "is",
    "then",
    "and",
    "nan",
    "inf",
    "-inf",
    "1.2.3",
    "0",
    "-1",
    "1e309",
    "1e",
    "0.5",
    "99999999999999999999",
    ":=",
    ":",
    ";",
    ",",
    "(",
    ")",
    "..",
    "(*",
    "*)",
    "/*",
    "*/",
    "//",
    "#",
    "%",
    "_",
    "\n",
    " ",
    "é",
    "\u{0}",
    "\"",
];

#[derive(Debug, Clone)]
enum Mutation {
    Delete(usize),
    Duplicate(usize),
    Swap(usize, usize),
    Replace(usize, usize),
    ReplaceWithOwn(usize, usize),
}

fn mutate(toks: &[&str], m: &Mutation) -> String {
    let n = toks.len().max(1);
    let mut t: Vec<&str> = toks.to_vec();
    if t.is_empty() {
        return String::new();
    }
    match *m {
        Mutation::Delete(i) => {
            t.remove(i % n);
        }
        Mutation::Duplicate(i) => {
            let tok = t[i % n];
            t.insert(i % n, tok);
        }
        Mutation::Swap(i, j) => t.swap(i % n, j % n),
        Mutation::Replace(i, v) => t[i % n] = VOCABULARY[v % VOCABULARY.len()],
        Mutation::ReplaceWithOwn(i, j) => t[i % n] = toks[j % n],
    }
    t.concat()
}

fn mutation() -> impl Strategy<Value = Vec<Mutation>> {
    let one = prop_oneof![
        any::<usize>().prop_map(Mutation::Delete),
        any::<usize>().prop_map(Mutation::Duplicate),
        (any::<usize>(), any::<usize>()).prop_map(|(i, j)| Mutation::Swap(i, j)),
        (any::<usize>(), any::<usize>()).prop_map(|(i, j)| Mutation::Replace(i, j)),
        (any::<usize>(), any::<usize>()).prop_map(|(i, j)| Mutation::ReplaceWithOwn(i, j)),
    ];
    prop::collection::vec(one, 1..4)
}

fn proptest_config(cases: u32) -> Config {
    Config {
        cases,
        // Deterministic in CI: no persisted regressions, fixed seed from the test name.
        failure_persistence: None,
        rng_algorithm: proptest::test_runner::RngAlgorithm::ChaCha,
        max_shrink_iters: 2_000,
        ..Config::default()
    }
}

/// Runs `per_file` seeded token mutations of each of `files` on two threads, each read as a file
/// called `file_name(name)`; the number of cases run.
fn mutate_files(
    files: Vec<(String, Vec<u8>)>,
    per_file: u32,
    file_name: fn(&str) -> &'static str,
) -> u32 {
    let work: Vec<(String, String)> = files
        .into_iter()
        .map(|(name, bytes)| (name, String::from_utf8_lossy(&bytes).into_owned()))
        .collect();
    std::thread::scope(|scope| {
        let handles: Vec<_> = work
            .chunks(work.len().div_ceil(2))
            .map(|chunk| {
                scope.spawn(move || {
                    let mut done = 0u32;
                    for (name, text) in chunk {
                        let toks = tokens(text);
                        assert_eq!(toks.concat(), *text, "the lexer must split losslessly");
                        let mut runner = TestRunner::new_with_rng(
                            proptest_config(per_file),
                            proptest::test_runner::TestRng::deterministic_rng(
                                proptest::test_runner::RngAlgorithm::ChaCha,
                            ),
                        );
                        let result = runner.run(&mutation(), |ms| {
                            let mut text: String = text.clone();
                            for m in &ms {
                                text = mutate(&tokens(&text), m);
                            }
                            let label = || format!("{name} mutated by {ms:?}");
                            check_named(&label, file_name(name), text.as_bytes())
                                .map_err(TestCaseError::fail)
                        });
                        if let Err(e) = result {
                            panic!("{name}: {e}");
                        }
                        done += per_file;
                    }
                    done
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("worker thread"))
            .sum::<u32>()
    })
}

#[test]
fn token_mutations_of_every_corpus_file() {
    let files = corpus();
    let expected = files.len() as u32 * MUTATIONS_PER_FILE;
    let total = mutate_files(files, MUTATIONS_PER_FILE, |_| "case.fcl");
    eprintln!("token mutations: {total} cases passed");
    assert_eq!(total, expected);
    assert!(total >= 30_000, "only {total} mutations");
}

/// The `.fll` and `.fis` corpus files, mutated as the FCL ones and read under their own names
/// (and so their own readers, while a mutation leaves them recognisable): at least 10⁵ cases,
/// no panic, no hang, every diagnostic inside the file.
#[test]
fn token_mutations_of_every_fll_and_fis_file() {
    let files = common::corpus_of(&["fll", "fis"]);
    assert!(files.len() >= 150, "only {} .fll/.fis files", files.len());
    let name = |path: &str| {
        if path.ends_with(".fis") {
            "case.fis"
        } else {
            "case.fll"
        }
    };
    let total = mutate_files(files, 500, name);
    eprintln!("fll/fis token mutations: {total} cases passed");
    assert!(total >= 100_000, "only {total} mutations");
}

proptest! {
    #![proptest_config(proptest_config(RANDOM_CASES))]

    #[test]
    fn random_bytes(bytes in prop::collection::vec(any::<u8>(), 0..512)) {
        check_case(&|| format!("random bytes {bytes:?}"), &bytes).map_err(TestCaseError::fail)?;
    }

    #[test]
    fn random_fcl_like_text(words in prop::collection::vec(prop::sample::select(VOCABULARY), 0..80)) {
        let text = words.join(" ");
        check_case(&|| format!("text {text:?}"), text.as_bytes()).map_err(TestCaseError::fail)?;
    }
}

#[test]
fn the_lexer_splits_losslessly() {
    let text = "TERM a := (0, 1) (2.5, 0);(* c *) x:=1.2.3 é";
    let toks = tokens(text);
    assert_eq!(toks.concat(), text);
    assert!(toks.contains(&":="));
    assert!(toks.contains(&"2.5"));
    assert!(toks.contains(&"(*"));
}
