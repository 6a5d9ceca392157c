//! A standing hostile-input campaign: seeded mutations of every example scenario (in process),
//! of CSV inputs to `fuzzyc eval`, and of command options (`eval --grid/--resolution`,
//! `sweep --vary/--shard`, `plot`), through the binary.
//!
//! Assertions, per case:
//! * scenarios: no panic; no case over [`SLOW_CASE`]; an error from loading or building names
//!   its place (`case.toml:LINE:COL`, or toml's own "line N, column M"); the period count of an
//!   accepted scenario is at most [`MAX_PERIODS`]; an accepted scenario runs (50 ms of simulated
//!   time) to a trace and metrics of finite numbers only (a runtime `SimError` is a failure);
//! * processes: no signal, exit code 0, 1 or 2 only, done within the case's time bound (killed
//!   after it), exit 0 only with complete output of finite numbers, a non-zero exit writes an
//!   error naming its line (CSV) or its argument (options).
//!
//! Deterministic: the seed is [`SEED`] (override with `CAMPAIGN_SEED=N`); `CAMPAIGN_PART=
//! scenarios|csv|options` runs one part; `CAMPAIGN_CASES=N` changes the scenario case count.
//! Every case's input is written under `target/tmp/campaign/`, and the full failure list to
//! `target/tmp/campaign/failures.txt`; the assertion message lists up to [`SHOWN`] of them,
//! grouped by kind, one reproducer per group.
//!
//! Case counts and cost: [`SCENARIO_CASES`] (20 000) mutated + 26 unmutated load/build cases,
//! of which about 2 500 are accepted and up to [`MAX_SIMS`] simulated (about 780: the first
//! accepted case of each key × mutation × controller kind, and every original), [`CSV_CASES`]
//! CSV files plus one of 10^5 rows, and 370 command cases; about 25–35 s of wall time on two
//! cores at the test profile (the commands spawn the test-profile binary).

use rand::rngs::SmallRng;
use rand::{RngExt, SeedableRng};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::RefCell;
use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The campaign's seed (printed; `CAMPAIGN_SEED` overrides it).
const SEED: u64 = 0x00C0_FFEE_2024_0001;
/// Load/build cases of mutated scenarios.
const SCENARIO_CASES: usize = 20_000;
/// Most accepted mutations that are also simulated (the first of each key × mutation × kind).
const MAX_SIMS: usize = 1_500;
/// Simulated time of a run, s.
const SIM_DURATION: f64 = 0.05;
/// The most control periods a loader may accept.
const MAX_PERIODS: usize = 10_000_000;
/// An in-process case slower than this is a hang.
const SLOW_CASE: Duration = Duration::from_secs(5);
/// An in-process case running this long stops the whole campaign (it cannot be killed).
const ABORT_CASE: Duration = Duration::from_secs(120);
/// Random CSV files given to `fuzzyc eval`.
const CSV_CASES: usize = 300;
/// Failures listed in the assertion message.
const SHOWN: usize = 40;
/// Address-space limit of the spawned commands (a huge allocation fails instead of swapping).
const CHILD_MEMORY: u64 = 4 << 30;
/// An in-process allocation above this is refused (and named) before it can exhaust the machine.
const MAX_ALLOCATION: usize = 2 << 30;

// ---------------------------------------------------------------------------------------------
// Harness: failures, the current case, panics, allocations, the watchdog.

/// One failed case.
#[derive(Debug, Clone)]
struct Failure {
    /// `panic`, `hang`, `no-location`, `sim-error`, `non-finite`, `signal`, …
    kind: &'static str,
    /// What makes two failures the same (one reproducer is shown per group).
    group: String,
    /// The reproducer.
    input: String,
    /// What happened.
    detail: String,
}

fn fail(
    kind: &'static str,
    group: impl Into<String>,
    input: &str,
    detail: impl Into<String>,
) -> Failure {
    Failure {
        kind,
        group: group.into(),
        input: input.to_owned(),
        detail: detail.into(),
    }
}

thread_local! {
    /// The case this thread runs (for the allocation guard and the watchdog).
    static CURRENT: RefCell<String> = const { RefCell::new(String::new()) };
    /// The last panic of this thread, with its location.
    static LAST_PANIC: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// Refuses single allocations above [`MAX_ALLOCATION`], naming the case first.
struct Guard;

unsafe impl GlobalAlloc for Guard {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if layout.size() > MAX_ALLOCATION {
            refused(layout.size());
            return std::ptr::null_mut();
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if layout.size() > MAX_ALLOCATION {
            refused(layout.size());
            return std::ptr::null_mut();
        }
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if new_size > MAX_ALLOCATION {
            refused(new_size);
            return std::ptr::null_mut();
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GUARD: Guard = Guard;

/// Names the case that asked for `size` bytes (without allocating).
fn refused(size: usize) {
    let _ = CURRENT.try_with(|c| {
        if let Ok(case) = c.try_borrow() {
            let mut err = std::io::stderr().lock();
            let _ = err.write_all(
                b"\ncampaign: FAILURE (allocation): an allocation of more than 2 GiB was refused (",
            );
            let mut digits = [0u8; 20];
            let mut n = size;
            let mut i = digits.len();
            loop {
                i -= 1;
                digits[i] = b'0' + (n % 10) as u8;
                n /= 10;
                if n == 0 {
                    break;
                }
            }
            let _ = err.write_all(&digits[i..]);
            let _ = err.write_all(b" bytes) in case: ");
            let _ = err.write_all(case.as_bytes());
            let _ = err.write_all(b"\n");
        }
    });
}

/// Per worker slot: when its case started and what it is.
static RUNNING: Mutex<Vec<Option<(Instant, String)>>> = Mutex::new(Vec::new());

fn watchdog() {
    static STARTED: std::sync::Once = std::sync::Once::new();
    STARTED.call_once(|| {
        std::thread::spawn(|| {
            loop {
                std::thread::sleep(Duration::from_secs(1));
                let running = RUNNING.lock().map(|r| r.clone()).unwrap_or_default();
                for (since, case) in running.into_iter().flatten() {
                    if since.elapsed() > ABORT_CASE {
                        eprintln!(
                            "campaign: FAILURE (hang): a case ran over {ABORT_CASE:?}, stopping \
                             the campaign: {case}"
                        );
                        std::process::exit(3);
                    }
                }
            }
        });
    });
}

fn install_panic_hook() {
    std::panic::set_hook(Box::new(|info| {
        let message = info.to_string();
        LAST_PANIC.with(|p| *p.borrow_mut() = Some(message));
    }));
}

/// Runs `f` as case `label` on worker `slot`: panics are caught (with their message and
/// place), slow cases reported.
fn guarded<T>(slot: usize, label: &str, f: impl FnOnce() -> T) -> (Result<T, String>, Duration) {
    CURRENT.with(|c| {
        let mut c = c.borrow_mut();
        c.clear();
        c.push_str(label);
    });
    if let Ok(mut r) = RUNNING.lock() {
        if r.len() <= slot {
            r.resize(slot + 1, None);
        }
        r[slot] = Some((Instant::now(), label.to_owned()));
    }
    let start = Instant::now();
    let outcome = catch_unwind(AssertUnwindSafe(f)).map_err(|payload| {
        LAST_PANIC
            .with(|p| p.borrow_mut().take())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .or_else(|| payload.downcast_ref::<&str>().map(|s| (*s).to_owned()))
            .unwrap_or_else(|| "(no message)".into())
            .replace('\n', " ")
    });
    let took = start.elapsed();
    if let Ok(mut r) = RUNNING.lock() {
        r[slot] = None;
    }
    (outcome, took)
}

/// Runs `work(slot, item)` over `items` on two threads (item `i` on thread `i % 2`) and returns
/// the results in item order.
fn parallel<I: Sync, R: Send>(items: &[I], work: impl Fn(usize, &I) -> R + Sync) -> Vec<R> {
    let threads = 2;
    let mut results: Vec<(usize, R)> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let work = &work;
                scope.spawn(move || {
                    (t..items.len())
                        .step_by(threads)
                        .map(|i| (i, work(t, &items[i])))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("campaign worker"))
            .collect()
    });
    results.sort_by_key(|(i, _)| *i);
    results.into_iter().map(|(_, r)| r).collect()
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .canonicalize()
        .expect("workspace root")
}

/// `target/tmp/campaign/<part>`, emptied.
fn work_dir(part: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("campaign")
        .join(part);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("campaign work dir");
    dir
}

/// Whether `text` holds `NAME:DIGITS:DIGITS` (NAME given) or "line N, column M".
fn names_place(text: &str, file: &str) -> bool {
    let digits = |s: &str| s.bytes().take_while(u8::is_ascii_digit).count();
    for (i, _) in text.match_indices(file) {
        let rest = &text[i + file.len()..];
        if let Some(rest) = rest.strip_prefix(':') {
            let n = digits(rest);
            if n > 0
                && let Some(rest) = rest[n..].strip_prefix(':')
                && digits(rest) > 0
            {
                return true;
            }
        }
    }
    for (i, _) in text.match_indices("line ") {
        let rest = &text[i + 5..];
        let n = digits(rest);
        if n > 0 && rest[n..].starts_with(", column ") && digits(&rest[n + 9..]) > 0 {
            return true;
        }
    }
    false
}

/// Whether `text` names a line: `:N`, `line N` or `row N`.
fn names_line(text: &str) -> bool {
    let digits = |s: &str| s.bytes().take_while(u8::is_ascii_digit).count();
    text.match_indices(':')
        .any(|(i, _)| digits(&text[i + 1..]) > 0)
        || ["line ", "row "].iter().any(|w| {
            text.match_indices(w)
                .any(|(i, _)| digits(&text[i + w.len()..]) > 0)
        })
}

fn short(s: &str, n: usize) -> String {
    let s = s.trim().replace('\n', " ⏎ ").replace('\r', "␍");
    if s.chars().count() <= n {
        s
    } else {
        format!("{}…", s.chars().take(n).collect::<String>())
    }
}

// ---------------------------------------------------------------------------------------------
// Part 1: scenarios, in process.

const PLANT_KEYS: [&str; 43] = [
    "R",
    "k",
    "T_s",
    "p_atm",
    "p_s",
    "thermo",
    "h_w",
    "alpha_in",
    "alpha_out",
    "alpha_v",
    "D",
    "L",
    "V01",
    "V02",
    "m",
    "F_load",
    "friction",
    "F_s",
    "F_c",
    "v_s",
    "b_v",
    "v_eps",
    "sigma0",
    "sigma1",
    "k_stop",
    "c_stop",
    "flow_model",
    "A_valve",
    "k_conn",
    "C_iso",
    "b_iso",
    "rho0",
    "T0",
    "r_lam",
    "tau_v",
    "dz",
    "leak",
    "Ts",
    "noise_sd",
    "n_avg",
    "seed",
    "pot_resolution",
    "delay",
];
const INITIAL_KEYS: [&str; 6] = ["x", "v", "p1", "p2", "spool", "z"];
const REFERENCE_KEYS: [&str; 3] = ["x_ref", "steps", "step"];
const RUN_KEYS: [&str; 5] = ["duration", "integrator", "rtol", "rk4_dt", "label"];
/// `[controller]` keys of the examples, for every kind.
const CONTROLLER_KEYS: [&str; 9] = [
    "kind",
    "e_scale",
    "u_scale",
    "de_scale",
    "file",
    "rate_window",
    "Kp",
    "u",
    "steps",
];
const PID_KEYS: [&str; 8] = [
    "Kp", "Ki", "Kd", "tau_d", "dz_comp", "dz_eps", "i_lim", "i_zone",
];
const OPEN_LOOP_KEYS: [&str; 2] = ["u", "steps"];
const FUZZY_KEYS: [&str; 17] = [
    "file",
    "backend",
    "e_scale",
    "de_scale",
    "u_scale",
    "rate_window",
    "avg_window",
    "sensor_window",
    "snap",
    "hold",
    "release",
    "Ki",
    "i_lim",
    "dz_comp",
    "dz_eps",
    "gain_schedule",
    "resolution",
];
const HYBRID_KEYS: [&str; 45] = [
    "threshold",
    "v_max",
    "a_brake",
    "k_pos",
    "brake_ratio",
    "a_min",
    "restart_speed",
    "Kv",
    "Kiv",
    "Ka",
    "decay",
    "hold_speed",
    "obs_q",
    "obs_mass",
    "obs_near",
    "near",
    "force_e_scale",
    "force_de_scale",
    "f_scale",
    "force_gain",
    "force_rate",
    "force_hold",
    "hold_force",
    "hold_u",
    "force_release",
    "force_stall",
    "force_mass",
    "motion_lx",
    "motion_lv",
    "mass_window",
    "mass_min",
    "mass_max",
    "load_band",
    "force_patience",
    "trust_speed",
    "trust_ratio",
    "fallback_ki",
    "reversal_pause",
    "reversal_speed",
    "release_guard",
    "far_schedule",
    "schedule_floor",
    "sensor_window",
    "resolution",
    "backend",
];

/// A replacement value.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Mutation {
    Int(i64),
    Float(f64),
    /// An integer beyond i64 (written into the text).
    HugeInt,
    Str,
    Bool,
    Array,
    Array2,
    EmptyTable,
    /// The original value times this.
    Scale(f64),
}

const MUTATIONS: [Mutation; 23] = [
    Mutation::Int(0),
    Mutation::Float(0.0),
    Mutation::Int(-1),
    Mutation::Float(1e300),
    Mutation::Float(-1e300),
    Mutation::Float(1e-300),
    Mutation::Float(5e-324),
    Mutation::Float(f64::NAN),
    Mutation::Float(f64::INFINITY),
    Mutation::Float(f64::NEG_INFINITY),
    Mutation::Int(i64::MAX),
    Mutation::Float(1e9),
    Mutation::Int(1_000_000_000),
    Mutation::HugeInt,
    Mutation::Str,
    Mutation::Bool,
    Mutation::Array,
    Mutation::Array2,
    Mutation::EmptyTable,
    Mutation::Scale(0.5),
    Mutation::Scale(2.0),
    Mutation::Scale(10.0),
    Mutation::Scale(1e-3),
];

const HUGE_SENTINEL: &str = "CAMPAIGN_HUGE_INT_SENTINEL";
const HUGE_INT: &str = "18446744073709551616";

impl Mutation {
    /// As written in TOML (for reproducers).
    fn show(self) -> String {
        match self {
            Mutation::Int(i) => i.to_string(),
            Mutation::Float(x) if x.is_nan() => "nan".into(),
            Mutation::Float(x) if x.is_infinite() => if x > 0.0 { "inf" } else { "-inf" }.into(),
            Mutation::Float(x) => format!("{x:?}"),
            Mutation::HugeInt => HUGE_INT.into(),
            Mutation::Str => "\"x\"".into(),
            Mutation::Bool => "true".into(),
            Mutation::Array => "[1, 2, 3]".into(),
            Mutation::Array2 => "[[0.1, 0.2, 0.3]]".into(),
            Mutation::EmptyTable => "{}".into(),
            Mutation::Scale(f) => format!("(original × {f})"),
        }
    }

    /// The value replacing `original`, or None (scaling a missing or non-numeric value).
    fn value(self, original: Option<&toml::Value>) -> Option<toml::Value> {
        use toml::Value as V;
        Some(match self {
            Mutation::Int(i) => V::Integer(i),
            Mutation::Float(x) => V::Float(x),
            Mutation::HugeInt => V::String(HUGE_SENTINEL.into()),
            Mutation::Str => V::String("x".into()),
            Mutation::Bool => V::Boolean(true),
            Mutation::Array => V::Array(vec![V::Integer(1), V::Integer(2), V::Integer(3)]),
            Mutation::Array2 => V::Array(vec![V::Array(vec![
                V::Float(0.1),
                V::Float(0.2),
                V::Float(0.3),
            ])]),
            Mutation::EmptyTable => V::Table(toml::Table::new()),
            Mutation::Scale(f) => scale(original?, f)?,
        })
    }
}

fn scale(v: &toml::Value, f: f64) -> Option<toml::Value> {
    use toml::Value as V;
    match v {
        V::Integer(i) => Some(V::Integer((*i as f64 * f).round() as i64)),
        V::Float(x) => Some(V::Float(x * f)),
        V::Array(items) => items
            .iter()
            .map(|x| scale(x, f))
            .collect::<Option<Vec<_>>>()
            .map(V::Array),
        _ => None,
    }
}

struct Example {
    /// Path relative to the workspace root.
    rel: String,
    dir: PathBuf,
    table: toml::Table,
}

fn examples() -> Vec<Example> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", dir.display()))
            .map(|e| e.expect("directory entry").path())
            .collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|e| e == "toml")
                // A drive model (`*_model.toml`) is a controller's input, not a scenario.
                && !p.to_string_lossy().ends_with("_model.toml")
            {
                out.push(p);
            }
        }
    }
    let root = root();
    let mut paths = Vec::new();
    for sub in ["examples/sim", "examples/drive"] {
        walk(&root.join(sub), &mut paths);
    }
    let examples: Vec<Example> = paths
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p).expect("example scenario");
            Example {
                rel: p
                    .strip_prefix(&root)
                    .expect("under the root")
                    .display()
                    .to_string(),
                dir: p.parent().expect("a folder").to_owned(),
                table: toml::from_str(&text)
                    .unwrap_or_else(|e| panic!("{}: not TOML: {e}", p.display())),
            }
        })
        .collect();
    assert!(
        examples.len() >= 20,
        "only {} example scenarios",
        examples.len()
    );
    examples
}

/// One mutation of one example: `section.key = mutation`.
#[derive(Debug, Clone)]
struct ScenarioCase {
    index: usize,
    example: usize,
    section: &'static str,
    key: String,
    mutation: Option<Mutation>,
    /// The mutated file.
    text: String,
    /// `examples/… with section.key = value`.
    label: String,
    /// The controller kind of the original.
    kind: String,
}

fn kind_of(table: &toml::Table) -> String {
    table
        .get("controller")
        .and_then(|c| c.get("kind"))
        .and_then(|k| k.as_str())
        .unwrap_or("pid")
        .to_owned()
}

fn make_scenario_cases(examples: &[Example], n: usize, rng: &mut SmallRng) -> Vec<ScenarioCase> {
    let mut cases = Vec::with_capacity(n + examples.len());
    // The originals first: each must load, build and run.
    for (e, ex) in examples.iter().enumerate() {
        let text = toml::to_string(&ex.table).expect("serialise an example");
        cases.push(ScenarioCase {
            index: cases.len(),
            example: e,
            section: "-",
            key: "-".into(),
            mutation: None,
            text,
            label: format!("{} (unmutated)", ex.rel),
            kind: kind_of(&ex.table),
        });
    }
    while cases.len() < n + examples.len() {
        let e = rng.random_range(0..examples.len());
        let ex = &examples[e];
        let kind = kind_of(&ex.table);
        let r = rng.random_range(0..100);
        let section: &'static str = match r {
            0..45 => "plant",
            45..57 => "initial",
            57..67 => "reference",
            67..80 => "run",
            _ => "controller",
        };
        let present: Vec<String> = ex
            .table
            .get(section)
            .and_then(|s| s.as_table())
            .map(|t| t.keys().cloned().collect())
            .unwrap_or_default();
        let mut keys: BTreeSet<String> = present.into_iter().collect();
        let known: &[&str] = match section {
            "plant" => &PLANT_KEYS,
            "initial" => &INITIAL_KEYS,
            "reference" => &REFERENCE_KEYS,
            "run" => &RUN_KEYS,
            _ => &CONTROLLER_KEYS,
        };
        keys.extend(known.iter().map(|k| (*k).to_owned()));
        if section == "controller" {
            let extra: &[&str] = match kind.as_str() {
                "pid" => &PID_KEYS,
                "open_loop" => &OPEN_LOOP_KEYS,
                "fuzzy" => &FUZZY_KEYS,
                _ => &HYBRID_KEYS,
            };
            keys.extend(extra.iter().map(|k| (*k).to_owned()));
            if kind == "hybrid" {
                keys.extend(FUZZY_KEYS.iter().map(|k| (*k).to_owned()));
            }
        }
        let keys: Vec<String> = keys.into_iter().collect();
        let key = keys[rng.random_range(0..keys.len())].clone();
        let original = ex
            .table
            .get(section)
            .and_then(|s| s.get(key.as_str()))
            .cloned();
        let mut mutation = MUTATIONS[rng.random_range(0..MUTATIONS.len())];
        let mut value = mutation.value(original.as_ref());
        while value.is_none() {
            mutation = MUTATIONS[rng.random_range(0..MUTATIONS.len() - 4)];
            value = mutation.value(original.as_ref());
        }
        let value = value.expect("a value");
        let mut table = ex.table.clone();
        let sect = table
            .entry(section)
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        let toml::Value::Table(sect) = sect else {
            continue;
        };
        let shown = match (mutation, &value) {
            (Mutation::Scale(_), v) => v.to_string(),
            _ => mutation.show(),
        };
        sect.insert(key.clone(), value);
        let Ok(text) = toml::to_string(&table) else {
            continue;
        };
        let text = text.replace(&format!("\"{HUGE_SENTINEL}\""), HUGE_INT);
        cases.push(ScenarioCase {
            index: cases.len(),
            example: e,
            section,
            key: key.clone(),
            mutation: Some(mutation),
            text,
            label: format!("{} with {section}.{key} = {shown}", ex.rel),
            kind,
        });
    }
    cases
}

/// What loading and building a case gave: `Ok` (a candidate for a run) or the rendered error.
type Loaded = Result<(), String>;

fn check_error(case: &ScenarioCase, stage: &str, rendered: &str, out: &mut Vec<Failure>) {
    if !names_place(rendered, "case.toml") {
        out.push(fail(
            "no-location",
            format!("{stage}: {}.{}", case.section, case.key),
            &case.label,
            format!(
                "{stage} error without `case.toml:LINE:COL`: {}",
                short(rendered, 160)
            ),
        ));
        return;
    }
    // An error about the mutated key must point at its line.
    let (Some(expected), Some(line)) = (key_line(case), reported_line(rendered)) else {
        return;
    };
    let about_key = !rendered.contains("exactly one of")
        && (rendered.contains(&format!("{}.{}", case.section, case.key))
            || rendered.contains(&format!("`{}`", case.key)));
    if about_key && line != expected {
        out.push(fail(
            "wrong-line",
            format!("{stage}: {}.{}", case.section, case.key),
            &case.label,
            format!(
                "names line {line}, the key is on line {expected}: {}",
                short(rendered, 160)
            ),
        ));
    }
}

/// The 1-based line of the mutated key in the case text (`key = …` under `[section]`, or a
/// `[section.key]` header).
fn key_line(case: &ScenarioCase) -> Option<usize> {
    let header = format!("[{}]", case.section);
    let sub = format!("[{}.{}]", case.section, case.key);
    let mut in_section = false;
    for (i, line) in case.text.lines().enumerate() {
        let t = line.trim();
        if t == sub {
            return Some(i + 1);
        }
        if t.starts_with('[') {
            in_section = t == header;
            continue;
        }
        if in_section
            && let Some((k, _)) = t.split_once('=')
            && k.trim().trim_matches('"') == case.key
        {
            return Some(i + 1);
        }
    }
    None
}

/// LINE of the first `case.toml:LINE:COL`.
fn reported_line(rendered: &str) -> Option<usize> {
    let i = rendered.find("case.toml:")?;
    let rest = &rendered[i + "case.toml:".len()..];
    let n = rest.bytes().take_while(u8::is_ascii_digit).count();
    rest[..n].parse().ok()
}

fn load_case(case: &ScenarioCase, ex: &Example, out: &mut Vec<Failure>) -> Loaded {
    let scenario = match fuzzyc::sim::Scenario::from_toml(&case.text, "case", &ex.dir) {
        Ok(s) => s,
        Err(e) => {
            let rendered = e.in_file(Path::new("case.toml"));
            check_error(case, "load", &rendered, out);
            if case.mutation.is_none() {
                out.push(fail(
                    "original-rejected",
                    &case.label,
                    &case.label,
                    rendered.clone(),
                ));
            }
            return Err(rendered);
        }
    };
    let periods = scenario.periods();
    if periods > MAX_PERIODS {
        out.push(fail(
            "periods",
            format!("{}.{}", case.section, case.key),
            &case.label,
            format!(
                "accepted with {periods} control periods (duration {} s, Ts {} s; bound \
                 {MAX_PERIODS})",
                scenario.run.duration, scenario.plant.ts
            ),
        ));
    }
    match fuzzyc::drive::registry().build(&scenario) {
        Ok(_) => Ok(()),
        Err(e) => {
            let rendered = e.in_file(Path::new("case.toml"));
            check_error(case, "build", &rendered, out);
            if case.mutation.is_none() {
                out.push(fail(
                    "original-rejected",
                    &case.label,
                    &case.label,
                    rendered.clone(),
                ));
            }
            Err(rendered)
        }
    }
}

fn finite_trace(trace: &fuzzyc::sim::Trace) -> Result<(), String> {
    for (i, s) in trace.samples.iter().enumerate() {
        let fields = [
            ("t", s.t),
            ("x_ref", s.x_ref),
            ("x", s.x),
            ("x_meas", s.x_meas),
            ("v", s.v),
            ("p1", s.p1),
            ("p2", s.p2),
            ("spool", s.spool),
            ("u", s.u),
            ("air_mass_kg", s.air_mass_kg),
        ];
        if let Some((name, v)) = fields.iter().find(|(_, v)| !v.is_finite()) {
            return Err(format!("sample {i}: {name} = {v}"));
        }
    }
    let m = fuzzyc::sim::metrics(trace);
    let values = [
        ("rise_time_s", m.rise_time_s.unwrap_or(0.0)),
        ("settling 2mm", m.settling_time_s.band_2mm.unwrap_or(0.0)),
        (
            "settling 0.5mm",
            m.settling_time_s.band_0_5mm.unwrap_or(0.0),
        ),
        ("overshoot_m", m.overshoot_m),
        ("steady_state_error_m", m.steady_state_error_m),
        ("max_tail_error_m", m.max_tail_error_m),
        ("iae", m.iae),
        ("peak_speed_mps", m.peak_speed_mps),
        ("air_mass_kg", m.air_mass_kg),
    ];
    if let Some((name, v)) = values.iter().find(|(_, v)| !v.is_finite()) {
        return Err(format!("metrics: {name} = {v}"));
    }
    Ok(())
}

fn run_case(case: &ScenarioCase, ex: &Example, out: &mut Vec<Failure>) {
    let group = format!("{}.{} ({})", case.section, case.key, case.kind);
    let Ok(mut scenario) = fuzzyc::sim::Scenario::from_toml(&case.text, "case", &ex.dir) else {
        return;
    };
    scenario.run.duration = scenario.run.duration.min(SIM_DURATION);
    let periods = scenario.periods();
    if periods > 100_000 {
        out.push(fail(
            "periods",
            &group,
            &case.label,
            format!(
                "{periods} periods in {SIM_DURATION} s (Ts = {})",
                scenario.plant.ts
            ),
        ));
        return;
    }
    let Ok(mut controller) = fuzzyc::drive::registry().build(&scenario) else {
        return;
    };
    match fuzzyc::sim::run(
        &scenario,
        controller.as_mut(),
        fuzzyc::sim::RunOptions::default(),
    ) {
        Ok(trace) => {
            if trace.samples.len() != periods + 1 {
                out.push(fail(
                    "bad-trace",
                    &group,
                    &case.label,
                    format!("{} samples for {periods} periods", trace.samples.len()),
                ));
            }
            if let Err(what) = finite_trace(&trace) {
                out.push(fail("non-finite", &group, &case.label, what));
            }
        }
        Err(e) => out.push(fail(
            "sim-error",
            &group,
            &case.label,
            format!("an accepted scenario must run: {e}"),
        )),
    }
}

fn scenario_part(seed: u64, n: usize, failures: &mut Vec<Failure>, summary: &mut Vec<String>) {
    let start = Instant::now();
    let dir = work_dir("scenario");
    let examples = examples();
    let mut rng = SmallRng::seed_from_u64(seed);
    let cases = make_scenario_cases(&examples, n, &mut rng);

    // Load and build every case.
    let loaded: Vec<(Vec<Failure>, Loaded)> = parallel(&cases, |slot, case| {
        let mut out = Vec::new();
        let (outcome, took) = guarded(slot, &case.label, || {
            let mut out = Vec::new();
            let l = load_case(case, &examples[case.example], &mut out);
            (out, l)
        });
        let built = match outcome {
            Ok((f, built)) => {
                out.extend(f);
                built
            }
            Err(panic) => {
                out.push(fail(
                    "panic",
                    format!("load/build: {}.{}", case.section, case.key),
                    &case.label,
                    panic.clone(),
                ));
                Err(format!("PANIC {panic}"))
            }
        };
        if took > SLOW_CASE {
            out.push(fail(
                "hang",
                "load/build",
                &case.label,
                format!("took {took:?}"),
            ));
        }
        (out, built)
    });
    let load_time = start.elapsed();

    // The runs: every original, then the first accepted case of each key × mutation × kind.
    let mut seen = BTreeSet::new();
    let mut sims = Vec::new();
    let mut accepted = 0;
    let mut outcomes = String::new();
    for (case, (_, built)) in cases.iter().zip(&loaded) {
        outcomes.push_str(&format!(
            "{:05}\t{}\t{}\n",
            case.index,
            case.label,
            built
                .as_ref()
                .err()
                .map_or("accepted".into(), |e| e.replace('\n', " ⏎ "))
        ));
        if built.is_err() {
            continue;
        }
        accepted += 1;
        let id = (
            case.section,
            case.key.clone(),
            case.mutation.map(|m| m.show()),
            case.kind.clone(),
        );
        if case.mutation.is_none() || (sims.len() < MAX_SIMS && seen.insert(id)) {
            sims.push(case.clone());
        }
    }
    let ran: Vec<Vec<Failure>> = parallel(&sims, |slot, case| {
        let mut out = Vec::new();
        let (outcome, took) = guarded(slot, &case.label, || {
            let mut out = Vec::new();
            run_case(case, &examples[case.example], &mut out);
            out
        });
        match outcome {
            Ok(f) => out.extend(f),
            Err(panic) => out.push(fail(
                "panic",
                format!("run: {}.{} ({})", case.section, case.key, case.kind),
                &case.label,
                panic,
            )),
        }
        if took > SLOW_CASE {
            out.push(fail("hang", "run", &case.label, format!("took {took:?}")));
        }
        out
    });
    let _ = std::fs::write(dir.join("outcomes.txt"), outcomes);
    let mut n_failed = 0;
    for (case, (f, _)) in cases.iter().zip(&loaded) {
        if !f.is_empty() {
            n_failed += 1;
            let _ = std::fs::write(dir.join(format!("case-{:05}.toml", case.index)), &case.text);
        }
        failures.extend(f.iter().cloned());
    }
    for (case, f) in sims.iter().zip(&ran) {
        if !f.is_empty() {
            let _ = std::fs::write(dir.join(format!("case-{:05}.toml", case.index)), &case.text);
        }
        failures.extend(f.iter().cloned());
    }
    summary.push(format!(
        "scenarios: {} load/build cases ({} examples unmutated + {n} mutations), {accepted} \
         accepted, {} simulated ({SIM_DURATION} s each); {n_failed} load/build cases failed; \
         {:.1?} load/build, {:.1?} in all (failing case files: {})",
        cases.len(),
        examples.len(),
        sims.len(),
        load_time,
        start.elapsed(),
        dir.display()
    ));
}

// ---------------------------------------------------------------------------------------------
// Processes.

struct Outcome {
    /// None: killed by a signal (or by us).
    code: Option<i32>,
    signal: Option<i32>,
    timed_out: bool,
    took: Duration,
    stdout: Vec<u8>,
    stderr: String,
}

/// Runs `fuzzyc ARGS` in `cwd` with a memory limit; killed after `limit`.
fn spawn(args: &[String], cwd: &Path, out_dir: &Path, tag: &str, limit: Duration) -> Outcome {
    use std::os::unix::process::{CommandExt, ExitStatusExt};
    let out_path = out_dir.join(format!("{tag}.stdout"));
    let err_path = out_dir.join(format!("{tag}.stderr"));
    let stdout = std::fs::File::create(&out_path).expect("stdout file");
    let stderr = std::fs::File::create(&err_path).expect("stderr file");
    let mut command = Command::new(env!("CARGO_BIN_EXE_fuzzyc"));
    command
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::null())
        .stdout(stdout)
        .stderr(stderr);
    // SAFETY: setrlimit is async-signal-safe and touches nothing of the parent.
    unsafe {
        command.pre_exec(|| {
            let lim = libc::rlimit {
                rlim_cur: CHILD_MEMORY as libc::rlim_t,
                rlim_max: CHILD_MEMORY as libc::rlim_t,
            };
            libc::setrlimit(libc::RLIMIT_AS, &lim);
            Ok(())
        });
    }
    let start = Instant::now();
    let mut child = command.spawn().expect("spawn fuzzyc");
    let mut timed_out = false;
    let status = loop {
        match child.try_wait() {
            Ok(Some(status)) => break status,
            Ok(None) if start.elapsed() > limit => {
                timed_out = true;
                let _ = child.kill();
                break child.wait().expect("wait for the killed child");
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(5)),
            Err(e) => panic!("waiting for fuzzyc: {e}"),
        }
    };
    let took = start.elapsed();
    let stdout = std::fs::read(&out_path).unwrap_or_default();
    let stderr =
        String::from_utf8_lossy(&std::fs::read(&err_path).unwrap_or_default()).into_owned();
    Outcome {
        code: status.code(),
        signal: status.signal(),
        timed_out,
        took,
        stdout,
        stderr,
    }
}

fn command_line(args: &[String]) -> String {
    let quoted: Vec<String> = args
        .iter()
        .map(|a| {
            if !a.is_empty()
                && a.chars()
                    .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+".contains(c))
            {
                a.clone()
            } else {
                format!("'{}'", a.replace('\'', "'\\''"))
            }
        })
        .collect();
    format!("fuzzyc {}", quoted.join(" "))
}

/// The checks every command outcome must pass (exit status, signal, time); true if the exit
/// status is one the other checks can look at.
fn check_status(
    o: &Outcome,
    group: &str,
    input: &str,
    limit: Duration,
    out: &mut Vec<Failure>,
) -> bool {
    if o.timed_out {
        out.push(fail(
            "timeout",
            group,
            input,
            format!("killed after {limit:?}"),
        ));
        return false;
    }
    if let Some(sig) = o.signal {
        out.push(fail(
            "signal",
            group,
            input,
            format!("killed by signal {sig}; stderr: {}", short(&o.stderr, 200)),
        ));
        return false;
    }
    if o.stderr.contains("memory allocation of") || o.stderr.contains("out of memory") {
        out.push(fail(
            "memory",
            group,
            input,
            format!(
                "ran into the {} GiB address-space limit: {}",
                CHILD_MEMORY >> 30,
                short(&o.stderr, 200)
            ),
        ));
    }
    match o.code {
        Some(0..=2) => true,
        other => {
            out.push(fail(
                "exit-code",
                group,
                input,
                format!("exit code {other:?}; stderr: {}", short(&o.stderr, 240)),
            ));
            false
        }
    }
}

/// Splits CSV text into records of cells (the output of `eval` and `sweep`, which quote only
/// what needs quoting).
fn csv_records(bytes: &[u8]) -> Result<Vec<Vec<String>>, String> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(bytes);
    reader
        .records()
        .map(|r| {
            r.map(|r| r.iter().map(str::to_owned).collect())
                .map_err(|e| e.to_string())
        })
        .collect()
}

/// The first cell of `records` (after the header) that is not a finite number, with its place.
fn non_finite_cell(
    records: &[Vec<String>],
    allow_empty: bool,
    skip_columns: usize,
) -> Option<String> {
    for (r, record) in records.iter().enumerate().skip(1) {
        for (c, cell) in record.iter().enumerate().skip(skip_columns) {
            if allow_empty && cell.is_empty() {
                continue;
            }
            match cell.trim().parse::<f64>() {
                Ok(x) if x.is_finite() => {}
                _ => {
                    let head = records[0].get(c).map_or("?", String::as_str);
                    return Some(format!("output row {r}, column `{head}`: `{cell}`"));
                }
            }
        }
    }
    None
}

// ---------------------------------------------------------------------------------------------
// Part 2: CSV inputs to `fuzzyc eval`.

const CELLS: [&str; 34] = [
    "0",
    "-0",
    "0.5",
    "-1",
    "1",
    "",
    " ",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "+inf",
    "infinity",
    "1e308",
    "1e309",
    "-1e309",
    "5e-324",
    "1e-400",
    "abc",
    "0x10",
    "1_000",
    "1.5.2",
    "\"0.5\"",
    "∞",
    "\u{0}",
    "9223372036854775807",
    "18446744073709551616",
    "1e",
    ".",
    "-",
    "+",
    "1e+",
    "\"1\"\"2\"",
    "１",
];

struct CsvCase {
    label: String,
    bytes: Vec<u8>,
    fixed: bool,
    /// Data lines after the header (non-empty ones), if a header was written.
    data_lines: usize,
}

fn random_cell(rng: &mut SmallRng) -> String {
    if rng.random_bool(0.5) {
        format!("{}", (rng.random::<f64>() * 4.0 - 2.0 + 0.0) as f32)
    } else if rng.random_bool(0.1) {
        format!("1{}", "0".repeat(rng.random_range(300..420)))
    } else {
        CELLS[rng.random_range(0..CELLS.len())].to_owned()
    }
}

fn make_csv_cases(rng: &mut SmallRng) -> Vec<CsvCase> {
    let headers: [Option<&str>; 13] = [
        Some("error,derror"),
        Some("error,derror"),
        Some("error,derror"),
        Some("derror,error"),
        Some("ERROR,Derror"),
        Some(" error , derror "),
        Some("error"),
        Some("error,derror,extra"),
        Some("error,error"),
        Some(""),
        Some("error;derror"),
        Some("\"error\",\"derror\""),
        None,
    ];
    let mut cases = Vec::new();
    for i in 0..CSV_CASES {
        let header = headers[rng.random_range(0..headers.len())];
        let eol = ["\n", "\n", "\r\n", "\r"][rng.random_range(0..4)];
        let bom = rng.random_bool(0.15);
        let ncols = header.map_or(2, |h| h.split([',', ';']).count().max(1));
        let nrows = rng.random_range(0..8);
        let clean = rng.random_bool(0.3);
        let mut lines: Vec<String> = Vec::new();
        if let Some(h) = header {
            lines.push(h.to_owned());
        }
        for _ in 0..nrows {
            let n = if rng.random_bool(0.1) {
                rng.random_range(0..5)
            } else {
                ncols
            };
            let cells: Vec<String> = (0..n)
                .map(|_| {
                    if clean {
                        format!("{}", (rng.random::<f64>() * 2.0 - 1.0) as f32)
                    } else {
                        random_cell(rng)
                    }
                })
                .collect();
            lines.push(cells.join(","));
        }
        let mut text = lines.join(eol);
        if rng.random_bool(0.7) {
            text.push_str(eol);
        }
        let mut bytes = Vec::new();
        if bom {
            bytes.extend_from_slice("\u{feff}".as_bytes());
        }
        bytes.extend_from_slice(text.as_bytes());
        let data_lines = lines.iter().skip(1).filter(|l| !l.is_empty()).count();
        cases.push(CsvCase {
            label: format!("csv-{i:03}"),
            bytes,
            fixed: rng.random_bool(0.3),
            data_lines,
        });
    }
    // Once: 10^5 rows.
    let mut big = String::from("error,derror\r\n");
    for k in 0..100_000u32 {
        let x = (k as f64 / 50_000.0) - 1.0;
        big.push_str(&format!("{x},{}\r\n", -x));
    }
    cases.push(CsvCase {
        label: "csv-100k-rows".into(),
        bytes: big.into_bytes(),
        fixed: false,
        data_lines: 100_000,
    });
    cases
}

fn csv_part(seed: u64, failures: &mut Vec<Failure>, summary: &mut Vec<String>) {
    let start = Instant::now();
    let dir = work_dir("csv");
    let mut rng = SmallRng::seed_from_u64(seed ^ 0x00C5_7000);
    let cases = make_csv_cases(&mut rng);
    let root = root();
    let limit = Duration::from_secs(20);
    let results: Vec<Vec<Failure>> = parallel(&cases, |slot, case| {
        let path = dir.join(format!("{}.csv", case.label));
        std::fs::write(&path, &case.bytes).expect("write a CSV case");
        let mut args: Vec<String> = vec![
            "eval".into(),
            "rules/drive.fcl".into(),
            "--input".into(),
            path.display().to_string(),
        ];
        if case.fixed {
            args.extend(["--backend".into(), "fixed".into()]);
        }
        let input = format!(
            "{} (file {})",
            command_line(&args),
            short(&String::from_utf8_lossy(&case.bytes), 100)
        );
        let (outcome, _) = guarded(slot, &input, || {
            let mut out = Vec::new();
            let o = spawn(&args, &root, &dir, &case.label, limit);
            if !check_status(&o, "eval --input", &input, limit, &mut out) {
                return out;
            }
            if o.code == Some(0) {
                match csv_records(&o.stdout) {
                    Err(e) => out.push(fail(
                        "bad-output",
                        "eval --input",
                        &input,
                        format!("stdout is not CSV: {e}"),
                    )),
                    Ok(records) => {
                        // Columns 0 and 1 echo the input, the rest are the block's outputs.
                        if let Some(cell) = non_finite_cell(&records, false, 2) {
                            out.push(fail("non-finite-output", "eval --input", &input, cell));
                        } else if let Some(cell) = non_finite_cell(&records, false, 0) {
                            out.push(fail(
                                "non-finite-input-accepted",
                                "eval --input",
                                &input,
                                format!("exit 0 with a non-finite input echoed: {cell}"),
                            ));
                        }
                        if records.len().saturating_sub(1) != case.data_lines {
                            out.push(fail(
                                "incomplete-output",
                                "eval --input",
                                &input,
                                format!(
                                    "{} data rows printed for {} data lines",
                                    records.len().saturating_sub(1),
                                    case.data_lines
                                ),
                            ));
                        }
                    }
                }
            } else if !names_line(&o.stderr) {
                out.push(fail(
                    "error-without-line",
                    "eval --input",
                    &input,
                    format!("exit {:?}: {}", o.code, short(&o.stderr, 200)),
                ));
            }
            if o.took > Duration::from_secs(10) {
                out.push(fail(
                    "slow",
                    "eval --input",
                    &input,
                    format!("took {:?}", o.took),
                ));
            }
            out
        });
        outcome.unwrap_or_else(|p| vec![fail("panic", "harness", &input, p)])
    });
    for f in results {
        failures.extend(f);
    }
    summary.push(format!(
        "csv: {} `fuzzyc eval --input` cases (one of 10^5 rows) in {:.1?} (files: {})",
        cases.len(),
        start.elapsed(),
        dir.display()
    ));
}

// ---------------------------------------------------------------------------------------------
// Part 3: command options.

#[derive(Clone)]
struct OptionCase {
    group: String,
    args: Vec<String>,
    limit: Duration,
    /// Words one of which a non-zero exit's message must contain (the argument at fault).
    names: Vec<String>,
    /// What exit 0 must print.
    expect: Expect,
}

#[derive(Clone, Copy, PartialEq)]
enum Expect {
    /// `eval`: CSV of finite numbers, this many data rows (if known).
    EvalCsv(Option<usize>),
    /// `sweep`: CSV of finite numbers (or empty cells) after the run and values columns.
    SweepCsv(Option<usize>, usize),
    /// `plot`: a complete SVG on stdout (or in the `--svg` file).
    Svg,
}

/// `n` as `--grid` would parse it, for the expected row count.
fn grid_rows(n: &str) -> Option<usize> {
    let n: usize = n.parse().ok()?;
    let rows = n.checked_mul(n)?;
    (n >= 1 && rows <= 10_000_000).then_some(rows)
}

/// The number of values of `--vary` text, as `fuzzyc sweep` would count them (None: unparseable).
fn vary_count(text: &str) -> Option<u128> {
    let (_, values) = text.split_once('=')?;
    let parts: Vec<&str> = values.trim().split(':').collect();
    if parts.len() == 3 {
        parts[2].trim().parse::<u128>().ok()
    } else {
        Some(values.split(',').count() as u128)
    }
}

fn make_option_cases(scen_dir: &Path, rng: &mut SmallRng) -> Vec<OptionCase> {
    let mut cases = Vec::new();
    let s = |x: &str| x.to_owned();
    // eval --grid N --resolution R.
    let grids = [
        "0",
        "1",
        "2",
        "3",
        "17",
        "3163",
        "4294967295",
        "18446744073709551615",
        "18446744073709551616",
        "-1",
        "abc",
    ];
    let resolutions = [
        None,
        Some("0"),
        Some("1"),
        Some("2"),
        Some("4097"),
        Some("65536"),
        Some("4294967295"),
        Some("4294967296"),
        Some("-1"),
    ];
    for n in grids {
        for r in resolutions {
            for fixed in [false, true] {
                let mut args = vec![s("eval"), s("rules/drive.fcl"), s("--grid"), s(n)];
                if let Some(r) = r {
                    args.extend([s("--resolution"), s(r)]);
                }
                if fixed {
                    args.extend([s("--backend"), s("fixed")]);
                }
                cases.push(OptionCase {
                    group: format!(
                        "eval --grid N{}{}",
                        r.map_or(String::new(), |r| format!(" --resolution {r}")),
                        if fixed { " --backend fixed" } else { "" }
                    ),
                    args,
                    limit: Duration::from_secs(20),
                    names: vec![
                        s("--grid"),
                        s("grid"),
                        s("--resolution"),
                        s("resolution"),
                        s(n),
                        s(r.unwrap_or("--grid")),
                    ],
                    expect: Expect::EvalCsv(grid_rows(n)),
                });
            }
        }
    }
    // sweep --vary / --shard on short copies of the examples.
    let pid = scen_dir.join("pid_step.toml").display().to_string();
    let hybrid = scen_dir.join("hybrid.toml").display().to_string();
    let varies: Vec<Vec<&str>> = vec![
        vec!["m=1:2:0"],
        vec!["m=1:2:100001"],
        vec!["x=1:2:65536", "x=1:2:65536", "x=1:2:65536", "x=1:2:65536"],
        vec!["m=-1e308:1e308:3"],
        vec!["m=abc"],
        vec!["noise_sd=1e-14:4e-13:3"],
        vec!["Kp=3"],
        vec!["m=1:2"],
        vec!["controller.Kp=3"],
        vec!["controller.Kp=nan"],
        vec!["controller.Kp=inf,-inf"],
        vec!["m=nan"],
        vec!["m=inf:1:3"],
        vec!["m=1:inf:3"],
        vec!["m="],
        vec!["=1"],
        vec![".m=1"],
        vec!["plant.=1"],
        vec!["a.b.c=1"],
        vec!["m=1,,2"],
        vec!["m=1:2:3:4"],
        vec!["m=1:2:-3"],
        vec!["m=1:2:1.5"],
        vec!["m=1e-300:1e-300:1"],
        vec!["initial.x=0.1,0.2"],
        vec!["initial.x=0.6"],
        vec!["reference.x_ref=-1,1e300"],
        vec!["reference.steps=[[0,0.2]]"],
        vec!["reference=1"],
        vec!["run.duration=1e9"],
        vec!["run.duration=100000"],
        vec!["run.duration=0.01,1e-9"],
        vec!["run.duration=5e-324"],
        vec!["Ts=1e-5"],
        vec!["Ts=0"],
        vec!["n_avg=0,1000,1001"],
        vec!["n_avg=18446744073709551616"],
        vec!["seed=-1"],
        vec!["controller.kind=x"],
        vec!["controller.kind=hybrid,fuzzy"],
        vec!["controller.backend=fixed"],
        vec!["controller.backend=fixed,float"],
        vec!["controller.rate_window=0,4294967296"],
        vec!["controller.sensor_window=4294967295"],
        vec!["controller.mass_window=4294967295"],
        vec!["controller.resolution=4294967295"],
        vec!["controller.file=x"],
        vec!["controller.file=../../nonexistent.fcl"],
        vec!["plant=1"],
        vec!["m=1,2", "m=3,4"],
        vec!["m=1:2:3", "initial.x=0.1:0.4:3"],
    ];
    for (k, vary) in varies.iter().enumerate() {
        for (base, file) in [("pid", &pid), ("hybrid", &hybrid)] {
            if base == "hybrid" && k % 3 != 0 && !vary[0].starts_with("controller.") {
                continue;
            }
            cases.push(sweep_case(file, base, vary, None));
        }
    }
    let devzero = scen_dir.join("devzero.toml").display().to_string();
    cases.push(sweep_case(&devzero, "file = /dev/zero", &["m=1"], None));
    for shard in [
        "0/3",
        "4/3",
        "1/0",
        "abc",
        "1/1/1",
        "18446744073709551615/18446744073709551615",
        "2/18446744073709551615",
        "-1/3",
        " 1 / 2 ",
        "3/3",
        "1/1",
    ] {
        cases.push(sweep_case(&pid, "pid", &["m=1:2:3"], Some(shard)));
    }
    // Random combinations of the variations.
    let pool: Vec<&str> = varies.iter().flatten().copied().collect();
    for _ in 0..30 {
        let n = rng.random_range(1..4);
        let vary: Vec<&str> = (0..n)
            .map(|_| pool[rng.random_range(0..pool.len())])
            .collect();
        let file = if rng.random_bool(0.5) { &pid } else { &hybrid };
        cases.push(sweep_case(file, "random", &vary, None));
    }
    // plot.
    let plots: Vec<Vec<String>> = vec![
        vec![s("rules/drive.fcl"), s("--terms")],
        vec![s("rules/drive.fcl"), s("--surface")],
        vec![s("rules/drive.fcl"), s("--terms"), s("--surface")],
        vec![s("rules/drive.fcl"), s("--phase")],
        vec![s("examples/sim/pid_step.toml"), s("--terms")],
        vec![s("nonexistent.fcl"), s("--terms")],
        vec![s("rules/drive.fcl"), s("rules/drive.fcl"), s("--terms")],
        vec![s("--terms")],
        vec![s(""), s("--terms")],
        vec![s("-"), s("--surface")],
        vec![s("rules"), s("--terms")],
        vec![hybrid.clone(), s("--phase")],
        vec![hybrid.clone(), hybrid.clone(), s("--phase")],
        vec![pid.clone(), s("--phase")],
        vec![
            hybrid.clone(),
            s("--phase"),
            s("--svg"),
            s("/nonexistent/dir/out.svg"),
        ],
        vec![hybrid.clone(), s("--phase"), s("--svg"), s("")],
        vec![s("rules/drive.fcl"), s("--terms"), s("--svg"), s("/")],
        vec![s("rules/drive.fcl"), s("--surface"), s("--svg"), s("rules")],
        vec![
            scen_dir.join("hostile_scales.toml").display().to_string(),
            s("--phase"),
        ],
        vec![
            scen_dir.join("hostile_file.toml").display().to_string(),
            s("--phase"),
        ],
        vec![
            scen_dir.join("not_toml.toml").display().to_string(),
            s("--phase"),
        ],
    ];
    for p in plots {
        let mut args = vec![s("plot")];
        args.extend(p);
        let mut names = args[1..].to_vec();
        names.push(s("<FILE>"));
        cases.push(OptionCase {
            group: format!("plot {}", args[1..].join(" ")),
            args,
            limit: Duration::from_secs(30),
            names,
            expect: Expect::Svg,
        });
    }
    // plot --terms/--surface over FCL files of the corpus (any dialect, any shape).
    let mut fcls = Vec::new();
    for sub in ["fuzzylite", "jfuzzylogic"] {
        let d = root().join("tests/conformance").join(sub);
        let mut entries: Vec<PathBuf> = walk_fcl(&d);
        entries.sort();
        fcls.extend(entries.into_iter().step_by(8));
    }
    for f in fcls {
        let rel = f
            .strip_prefix(root())
            .expect("under the root")
            .display()
            .to_string();
        for what in ["--terms", "--surface"] {
            cases.push(OptionCase {
                group: format!("plot {what} <corpus file>"),
                args: vec![s("plot"), rel.clone(), s(what)],
                limit: Duration::from_secs(30),
                names: vec![rel.clone(), s(what)],
                expect: Expect::Svg,
            });
        }
    }
    cases
}

fn walk_fcl(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    if let Ok(rd) = std::fs::read_dir(dir) {
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                out.extend(walk_fcl(&p));
            } else if p.extension().is_some_and(|x| x == "fcl") {
                out.push(p);
            }
        }
    }
    out
}

/// A sweep case; more than 40 runs are cut to a shard of at most about 40.
fn sweep_case(file: &str, base: &str, vary: &[&str], shard: Option<&str>) -> OptionCase {
    let mut args = vec!["sweep".to_owned(), file.to_owned()];
    for v in vary {
        args.push("--vary".into());
        args.push((*v).to_owned());
    }
    let total = vary
        .iter()
        .map(|v| vary_count(v))
        .try_fold(1u128, |acc, n| n.map(|n| acc.saturating_mul(n)));
    let mut expected = total.and_then(|t| usize::try_from(t).ok());
    let shard = match (shard, total) {
        (Some(s), _) => {
            expected = None;
            Some(s.to_owned())
        }
        (None, Some(t)) if t > 40 => {
            let n = (t / 20).min(u64::MAX as u128);
            expected = usize::try_from(t).ok().map(|t| t / n as usize);
            Some(format!("1/{n}"))
        }
        _ => None,
    };
    if let Some(s) = &shard {
        args.push("--shard".into());
        args.push(s.clone());
    }
    let mut names: Vec<String> = vec!["--vary".into(), "--shard".into()];
    for v in vary {
        names.push((*v).to_owned());
        let key = v.split_once('=').map_or(*v, |(k, _)| k);
        if !key.is_empty() {
            names.push(key.to_owned());
            if let Some((_, k)) = key.rsplit_once('.')
                && !k.is_empty()
            {
                names.push(k.to_owned());
            }
        }
    }
    OptionCase {
        group: format!(
            "sweep ({base}) {}{}",
            vary.iter()
                .map(|v| format!("--vary {v}"))
                .collect::<Vec<_>>()
                .join(" "),
            shard
                .as_ref()
                .map_or(String::new(), |s| format!(" --shard {s}"))
        ),
        args,
        limit: Duration::from_secs(30),
        names,
        expect: Expect::SweepCsv(expected, 1 + vary.len()),
    }
}

/// Short copies of two examples (20 ms runs) and a few hostile scenarios, in `dir`.
fn write_short_scenarios(dir: &Path) {
    let root = root();
    for (src, name) in [
        ("examples/sim/pid_step.toml", "pid_step.toml"),
        ("examples/drive/hybrid.toml", "hybrid.toml"),
    ] {
        let text = std::fs::read_to_string(root.join(src)).expect("example");
        let mut t: toml::Table = toml::from_str(&text).expect("example TOML");
        if let Some(toml::Value::Table(run)) = t.get_mut("run") {
            run.insert("duration".into(), toml::Value::Float(0.02));
        }
        std::fs::write(dir.join(name), toml::to_string(&t).expect("TOML")).expect("write");
    }
    std::fs::write(
        dir.join("hostile_scales.toml"),
        "[initial]\nx = 0.1\n[controller]\nkind = \"hybrid\"\ne_scale = 1e-300\nde_scale = 1e300\n\
         force_e_scale = 5e-324\n[reference]\nx_ref = 0.4\n[run]\nduration = 0.02\n",
    )
    .expect("write");
    std::fs::write(
        dir.join("hostile_file.toml"),
        "[controller]\nkind = \"fuzzy\"\nfile = \"/\"\n[run]\nduration = 0.02\n",
    )
    .expect("write");
    std::fs::write(
        dir.join("devzero.toml"),
        "[controller]\nkind = \"fuzzy\"\nfile = \"/dev/zero\"\n[run]\nduration = 0.02\n",
    )
    .expect("write");
    std::fs::write(dir.join("not_toml.toml"), "[run\nduration = = 1\n\u{feff}").expect("write");
}

fn option_part(seed: u64, failures: &mut Vec<Failure>, summary: &mut Vec<String>) {
    let start = Instant::now();
    let dir = work_dir("options");
    write_short_scenarios(&dir);
    let mut rng = SmallRng::seed_from_u64(seed ^ 0x0097_1000);
    let cases = make_option_cases(&dir, &mut rng);
    let root = root();
    let results: Vec<Vec<Failure>> = parallel(
        &cases.iter().enumerate().collect::<Vec<_>>(),
        |slot, (i, case)| {
            let input = command_line(&case.args);
            let (outcome, _) = guarded(slot, &input, || {
                let mut out = Vec::new();
                let tag = format!("opt-{i:03}");
                let o = spawn(&case.args, &root, &dir, &tag, case.limit);
                if !check_status(&o, &case.group, &input, case.limit, &mut out) {
                    return out;
                }
                if o.code == Some(0) {
                    check_success(case, &o, &input, &mut out);
                } else if !case
                    .names
                    .iter()
                    .any(|n| !n.trim().is_empty() && o.stderr.contains(n.as_str()))
                {
                    out.push(fail(
                        "error-without-argument",
                        &case.group,
                        &input,
                        format!("exit {:?}: {}", o.code, short(&o.stderr, 200)),
                    ));
                }
                out
            });
            outcome.unwrap_or_else(|p| vec![fail("panic", "harness", &input, p)])
        },
    );
    for f in results {
        failures.extend(f);
    }
    summary.push(format!(
        "options: {} command cases (eval --grid/--resolution, sweep --vary/--shard, plot) in {:.1?}",
        cases.len(),
        start.elapsed()
    ));
}

fn check_success(case: &OptionCase, o: &Outcome, input: &str, out: &mut Vec<Failure>) {
    match case.expect {
        Expect::EvalCsv(rows) | Expect::SweepCsv(rows, _) => {
            let (allow_empty, skip) = match case.expect {
                Expect::SweepCsv(_, skip) => (true, skip),
                _ => (false, 0),
            };
            match csv_records(&o.stdout) {
                Err(e) => out.push(fail(
                    "bad-output",
                    &case.group,
                    input,
                    format!("stdout is not CSV: {e}"),
                )),
                Ok(records) => {
                    let header = records
                        .first()
                        .is_some_and(|r| r.first().is_some_and(|c| c == "run" || c == "error"));
                    let data = records.len() - usize::from(header);
                    if !header && !case.args.iter().any(|a| a == "--shard") {
                        out.push(fail(
                            "bad-output",
                            &case.group,
                            input,
                            "no header".to_string(),
                        ));
                    }
                    let body: Vec<Vec<String>> = if header {
                        records.clone()
                    } else {
                        std::iter::once(Vec::new())
                            .chain(records.iter().cloned())
                            .collect()
                    };
                    if let Some(cell) = non_finite_cell(&body, allow_empty, skip) {
                        out.push(fail("non-finite-output", &case.group, input, cell));
                    }
                    if let Some(rows) = rows
                        && rows != data
                    {
                        out.push(fail(
                            "incomplete-output",
                            &case.group,
                            input,
                            format!("{data} data rows, expected {rows}"),
                        ));
                    }
                }
            }
        }
        Expect::Svg => {
            let svg_file = case
                .args
                .iter()
                .position(|a| a == "--svg")
                .and_then(|i| case.args.get(i + 1));
            let text = match svg_file {
                Some(f) => std::fs::read_to_string(root().join(f)).unwrap_or_default(),
                None => String::from_utf8_lossy(&o.stdout).into_owned(),
            };
            if !(text.contains("<svg") && text.trim_end().ends_with("</svg>")) {
                out.push(fail(
                    "bad-output",
                    &case.group,
                    input,
                    format!("exit 0 without a complete SVG ({} bytes)", text.len()),
                ));
            } else if let Some(bad) = ["NaN", "=\"inf", "=\"-inf", " inf", ",inf", "-inf"]
                .iter()
                .find(|b| text.contains(**b))
            {
                out.push(fail(
                    "non-finite-output",
                    &case.group,
                    input,
                    format!("the SVG holds `{bad}`"),
                ));
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------

/// A group of failures: its key, how many, one reproducer.
type Group<'a> = (&'a str, usize, &'a Failure);

fn report(failures: &[Failure]) -> String {
    let mut by_kind: BTreeMap<&str, Vec<&Failure>> = BTreeMap::new();
    for f in failures {
        by_kind.entry(f.kind).or_default().push(f);
    }
    let mut groups_by_kind: Vec<(&str, usize, Vec<Group<'_>>)> = Vec::new();
    for (kind, fs) in &by_kind {
        let mut groups: BTreeMap<&str, (usize, &Failure)> = BTreeMap::new();
        for f in fs {
            groups.entry(f.group.as_str()).or_insert((0, f)).0 += 1;
        }
        let mut groups: Vec<Group<'_>> = groups.into_iter().map(|(g, (n, f))| (g, n, f)).collect();
        groups.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(b.0)));
        groups_by_kind.push((kind, fs.len(), groups));
    }
    // Up to SHOWN lines, shared fairly among the kinds.
    let mut quota: Vec<usize> = vec![0; groups_by_kind.len()];
    let mut left = SHOWN;
    while left > 0 {
        let mut given = false;
        for (k, (_, _, groups)) in groups_by_kind.iter().enumerate() {
            if left > 0 && quota[k] < groups.len() {
                quota[k] += 1;
                left -= 1;
                given = true;
            }
        }
        if !given {
            break;
        }
    }
    let mut text = String::new();
    for (k, (kind, n, groups)) in groups_by_kind.iter().enumerate() {
        text.push_str(&format!(
            "\n== {kind}: {n} cases in {} groups\n",
            groups.len()
        ));
        for (group, count, f) in groups.iter().take(quota[k]) {
            text.push_str(&format!(
                "  [{group}] ×{count}: {}\n      → {}\n",
                f.input,
                short(&f.detail, 260)
            ));
        }
        if groups.len() > quota[k] {
            let rest: Vec<&str> = groups[quota[k]..].iter().map(|g| g.0).collect();
            text.push_str(&format!(
                "  … {} more groups: {}\n",
                rest.len(),
                short(&rest.join("; "), 400)
            ));
        }
    }
    text
}

fn full_report(failures: &[Failure]) -> String {
    let mut text = String::new();
    let mut sorted: Vec<&Failure> = failures.iter().collect();
    sorted.sort_by(|a, b| (a.kind, &a.group).cmp(&(b.kind, &b.group)));
    for f in sorted {
        text.push_str(&format!(
            "{}\t[{}]\t{}\t{}\n",
            f.kind,
            f.group,
            f.input,
            f.detail.replace('\n', " ")
        ));
    }
    text
}

#[test]
fn hostile_input_campaign() {
    let seed = std::env::var("CAMPAIGN_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(SEED);
    let n = std::env::var("CAMPAIGN_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(SCENARIO_CASES);
    let part = std::env::var("CAMPAIGN_PART").unwrap_or_default();
    eprintln!("campaign: seed {seed} (CAMPAIGN_SEED={seed} reproduces it)");
    install_panic_hook();
    watchdog();
    let start = Instant::now();
    let mut failures = Vec::new();
    let mut summary = Vec::new();
    if part.is_empty() || part == "scenarios" {
        scenario_part(seed, n, &mut failures, &mut summary);
    }
    if part.is_empty() || part == "csv" {
        csv_part(seed, &mut failures, &mut summary);
    }
    if part.is_empty() || part == "options" {
        option_part(seed, &mut failures, &mut summary);
    }
    let _ = std::panic::take_hook();
    summary.push(format!(
        "campaign: {:.1?} in all, {} failures",
        start.elapsed(),
        failures.len()
    ));
    let file = Path::new(env!("CARGO_TARGET_TMPDIR")).join("campaign/failures.txt");
    let _ = std::fs::create_dir_all(file.parent().expect("a folder"));
    let _ = std::fs::write(&file, full_report(&failures));
    for line in &summary {
        eprintln!("{line}");
    }
    assert!(
        failures.is_empty(),
        "hostile-input campaign (seed {seed}): {} failures; every one in {}\n{}\n{}",
        failures.len(),
        file.display(),
        summary.join("\n"),
        report(&failures)
    );
}
