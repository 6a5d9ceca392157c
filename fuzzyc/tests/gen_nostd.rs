//! The generated controllers of every `rules/*.fcl` (and the code generator's fixtures, `.fcl`
//! and MATLAB `.fis`) in a
//! nested release build: two small workspaces (the staticlibs need `panic = "abort"`, the
//! no-panic check needs unwinding) sharing one target directory:
//!
//! * `nostd`: a `#![no_std]` staticlib with a `#[panic_handler]` and no `alloc` holding every
//!   controller, wrappers of the drive law's parts (`fuzzy_runtime::{Pid, HybridSwitch}`,
//!   `fuzzy_runtime::{drive, force}`) and the whole firmware loop of `examples/firmware.rs`
//!   (`examples/firmware/control.rs`: `FixedLaw::step` on the constants `fuzzyc firmware`
//!   writes, with the generated regulator). From each exported entry point the check follows
//!   calls through the archive's relocations (across sections, into the runtime's functions
//!   LTO left out of line) and rejects floating-point arithmetic, float routines, any panic
//!   function or trap, and calls out of the archive other than `memcpy`/`memset`; two canary
//!   entry points (a float multiply, a slice index) show that it rejects them;
//! * `size9`: the 9×9 COG controller alone, whose code (every function its `step` reaches) plus
//!   tables (the object's read-only data) is ≤ 4 KiB and within 5 % of
//!   `tests/fixtures/gen_9x9.size`;
//! * `nopanic`: a std binary (release, unwinding) whose `#[no_panic]` wrappers of every `step`
//!   (and of the drive law's parts and the firmware loop) link only if the compiler proved that
//!   it cannot panic.
//!
//! The packages embed `fuzzyc gen` output (the tokens `fuzzy!` expands to), so the nested
//! build compiles only the runtime and `fixed`, not the compiler, and stays fast. Every
//! `rules/` and fixture file must generate.

use fuzzyc::back::{GenOptions, rust};
use fuzzyc::diag::SourceFile;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

struct Ctl {
    module: String,
    type_name: String,
    code: String,
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn controllers() -> Vec<Ctl> {
    let mut files = Vec::new();
    for dir in ["rules", "tests/fixtures"] {
        for entry in std::fs::read_dir(root().join(dir)).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "fcl" || e == "fis") {
                files.push(path);
            }
        }
    }
    files.sort();
    let mut out = Vec::new();
    for path in files {
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let text = std::fs::read_to_string(&path).unwrap();
        // Every controller the project ships generates: none may be skipped.
        let generated = rust::compile(&SourceFile::new(name.clone(), text), &GenOptions::default())
            .unwrap_or_else(|d| panic!("{name}: {d:?}"));
        for g in generated.controllers {
            out.push(Ctl {
                module: format!("{}_{}", name, g.block.to_lowercase()),
                type_name: g.type_name.clone(),
                code: rust::to_source(g.tokens, &name),
            });
        }
    }
    out
}

fn write(path: &Path, text: &str) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    // Unchanged files keep their mtime, so cargo rebuilds nothing on a rerun.
    if std::fs::read_to_string(path).ok().as_deref() != Some(text) {
        std::fs::write(path, text).unwrap();
    }
}

fn modules(ctls: &[&Ctl]) -> String {
    let mut s = String::new();
    for c in ctls {
        let _ = writeln!(
            s,
            "#[allow(dead_code, clippy::all)]\npub mod {} {{\n{}\n}}",
            c.module, c.code
        );
    }
    s
}

fn wrappers(ctls: &[&Ctl], attr: &str) -> String {
    let mut s = String::new();
    for c in ctls {
        let (m, t) = (&c.module, &c.type_name);
        let _ = writeln!(
            s,
            "#[allow(improper_ctypes_definitions)]\n{attr}\n#[unsafe(no_mangle)]\n\
             pub extern \"C\" fn fuzzy_step_{m}(ctl: &mut {m}::{t}, inputs: &{m}::{t}Inputs) -> {m}::{t}Outputs {{\n    ctl.step(inputs)\n}}"
        );
    }
    s
}

/// The parts of the firmware's drive law (`runtime::{pid, drive, force}`), each on its own: one
/// exported wrapper per step function, so the same float and panic checks cover them also in
/// configurations the firmware example's constants do not exercise (the whole law is
/// `fuzzy_firmware_step`, [`firmware_module`]).
const DRIVE_FNS: [&str; 11] = [
    "fuzzy_force_observe",
    "fuzzy_force_command",
    "fuzzy_drive_v_ref",
    "fuzzy_drive_brake_adapt",
    "fuzzy_drive_slow_average",
    "fuzzy_drive_near_field",
    "fuzzy_drive_observer",
    "fuzzy_drive_scheduled",
    "fuzzy_drive_pid_step",
    "fuzzy_drive_pid_track",
    "fuzzy_drive_switch",
];

fn drive_wrappers(attr: &str) -> String {
    let head = "#[allow(improper_ctypes_definitions)]";
    format!(
        "pub mod drive_law {{\n\
         use fuzzy_runtime::drive::{{BrakeAdapt, BrakingCurve, Motion, NearCommand, NearField, SlowAverage, SpeedObserver, scheduled}};\n\
         use fuzzy_runtime::fixed::types::I16F16;\n\
         use fuzzy_runtime::{{HybridSwitch, Pid}};\n\
         {head}\n{attr}\n#[unsafe(no_mangle)]\n\
         pub extern \"C\" fn fuzzy_drive_v_ref(c: &BrakingCurve, e: I16F16) -> I16F16 {{ c.v_ref(e) }}\n\
         {head}\n{attr}\n#[unsafe(no_mangle)]\n\
         pub extern \"C\" fn fuzzy_drive_brake_adapt(b: &mut BrakeAdapt, a: I16F16, restart: bool) -> I16F16 {{ b.update(a, restart) }}\n\
         {head}\n{attr}\n#[unsafe(no_mangle)]\n\
         pub extern \"C\" fn fuzzy_drive_slow_average(s: &mut SlowAverage, x: I16F16) -> I16F16 {{ s.update(x) }}\n\
         {head}\n{attr}\n#[unsafe(no_mangle)]\n\
         pub extern \"C\" fn fuzzy_drive_near_field(n: &mut NearField, e: I16F16, u: I16F16) -> NearCommand {{ n.step(e, u) }}\n\
         {head}\n{attr}\n#[unsafe(no_mangle)]\n\
         pub extern \"C\" fn fuzzy_drive_observer(o: &mut SpeedObserver, z: I16F16, u: I16F16) -> Motion {{ o.update(z, u) }}\n\
         {head}\n{attr}\n#[unsafe(no_mangle)]\n\
         pub extern \"C\" fn fuzzy_drive_scheduled(u: I16F16, gain: I16F16, floor: I16F16) -> I16F16 {{ scheduled(u, gain, floor) }}\n\
         {head}\n{attr}\n#[unsafe(no_mangle)]\n\
         pub extern \"C\" fn fuzzy_drive_pid_step(p: &mut Pid, e: I16F16) -> I16F16 {{ p.step(e) }}\n\
         {head}\n{attr}\n#[unsafe(no_mangle)]\n\
         pub extern \"C\" fn fuzzy_drive_pid_track(p: &mut Pid, e: I16F16, u: I16F16) {{ p.track(e, u) }}\n\
         {head}\n{attr}\n#[unsafe(no_mangle)]\n\
         pub extern \"C\" fn fuzzy_drive_switch(s: &mut HybridSwitch, near: bool, e: I16F16, p: &mut Pid, u: I16F16) -> I16F16 {{ s.step_on(near, e, p, u) }}\n\
         {head}\n{attr}\n#[unsafe(no_mangle)]\n\
         pub extern \"C\" fn fuzzy_force_observe(f: &mut fuzzy_runtime::force::ForceField, u: I16F16, z: I16F16, v: I16F16, start: bool) -> fuzzy_runtime::fixed::types::I32F32 {{ f.observe(u, z, v, start) }}\n\
         {head}\n{attr}\n#[unsafe(no_mangle)]\n\
         pub extern \"C\" fn fuzzy_force_command(f: &mut fuzzy_runtime::force::ForceField, e: I16F16, avg: I16F16, r: I16F16) -> fuzzy_runtime::force::ForceCommand {{ f.command(e, avg, r) }}\n\
         }}\n"
    )
}

/// Calls every drive wrapper on opaque values (so `no_panic` sees them linked).
const DRIVE_MAIN: &str = "    {
        use fuzzy_runtime::drive::{BrakeAdapt, BrakingCurve, NearField, ObserverGains, SlowAverage, SpeedObserver};
        use fuzzy_runtime::fixed::types::{I16F16, I32F32};
        use fuzzy_runtime::{HybridSwitch, Pid, PidGains};
        use std::hint::black_box as bb;
        let x = bb(I16F16::from_bits(12345));
        let c = bb(BrakingCurve { v_max: x, two_a: x, k_pos: x });
        bb(drive_law::fuzzy_drive_v_ref(&c, x));
        let mut b = bb(BrakeAdapt::new(x, x, x));
        bb(drive_law::fuzzy_drive_brake_adapt(&mut b, x, bb(true)));
        let mut s = bb(SlowAverage::new(bb(32), x));
        bb(drive_law::fuzzy_drive_slow_average(&mut s, x));
        let w = bb(I32F32::from_bits(1 << 20));
        let mut n = bb(NearField::new(w, w, x, x));
        bb(drive_law::fuzzy_drive_near_field(&mut n, x, x));
        let g = bb(ObserverGains { t: w, t2h: w, f_av: w, f_aa: w, g_u: w, d: w, l_x: w, l_v: w, l_a: w });
        let mut o = bb(SpeedObserver::new(g));
        bb(drive_law::fuzzy_drive_observer(&mut o, x, x));
        bb(drive_law::fuzzy_drive_scheduled(x, x, x));
        let mut p = bb(Pid::new(PidGains { kp: x, ki_ts: x, kd_over_ts: x, out_min: -x, out_max: x }));
        bb(drive_law::fuzzy_drive_pid_step(&mut p, x));
        drive_law::fuzzy_drive_pid_track(&mut p, x, x);
        let mut h = bb(HybridSwitch::new(x, x));
        bb(drive_law::fuzzy_drive_switch(&mut h, bb(false), x, &mut p, x));
        use fuzzy_runtime::force::{ChamberConstants, ForceConstants, ForceField};
        let c = bb(ChamberConstants { steps: 8, inv_steps: w, h: w, h_over_tau: w, dz: w, inv_open: w, area: w, v0: [w; 2], stroke: w, p_supply: w, p_exhaust: w, t_supply: w, inv_sqrt_t_supply: w, flow_gain: w, flow: [w; 33], flow_scale: w, one_minus_r_lam: w, lam_slope: w, leak: w, energy: bb(true), c_flow: w, c_out: w, k: w, c_heat: w, heat: [w; 2], c_temp: w, force_per_bar: w });
        let k = bb(ForceConstants { ts: w, steps: 4, h: w, f_static: w, f_coulomb: w, f_stribeck: w, stribeck_scale: w, stribeck: [w; 33], b_viscous: w, l_x: w, l_v: w, n_avg: 8, inv_n_avg: w, lag: w, mass: w, mass_min: w, mass_max: w, mass_window: 150, load_band: w, load_max: w, load: w, f_scale: w, inv_model_mass: w, force_gain: w, force_step: w, hold: x, hold_force: w, hold_u: x, release: x, stall_band: x, stall: 150, stick_speed: w, patience: 400, sure_speed: w, trust_speed: w, trust_ratio: w });
        let mut f = bb(ForceField::new(k, c, [w; 2]));
        bb(drive_law::fuzzy_force_observe(&mut f, x, x, x, bb(true)));
        bb(drive_law::fuzzy_force_command(&mut f, x, x, x));
    }
";

/// The firmware's whole control loop, `examples/firmware/control.rs` (which
/// `examples/firmware.rs` runs), on the constants `fuzzyc firmware` wrote for the bar
/// (`examples/firmware/drive_constants.rs`) and the generated `rules/drive.fcl`: the law's
/// `FixedLaw::step` with every part it composes, as the example calls it. One exported entry,
/// `fuzzy_firmware_step`, on a board of two fields.
fn firmware_module(attr: &str) -> String {
    let example = root().join("examples/firmware");
    let constants = example.join("drive_constants.rs");
    let control = example.join("control.rs");
    format!(
        "pub mod firmware_example {{\n\
         use fuzzy_runtime::fixed::types::I16F16;\n\
         mod controller {{ pub use super::super::drive_drive::*; }}\n\
         mod constants {{ include!({constants:?}); }}\n\
         pub mod firmware {{ include!({control:?}); }}\n\
         /// The board: the position it read, the command it was given.\n\
         pub struct Pins {{ pub x: I16F16, pub u: I16F16 }}\n\
         impl firmware::Hal for Pins {{\n\
             fn read_position(&mut self) -> I16F16 {{ self.x }}\n\
             fn write_valve(&mut self, command: I16F16) {{ self.u = command; }}\n\
         }}\n\
         #[allow(improper_ctypes_definitions)]\n{attr}\n#[unsafe(no_mangle)]\n\
         pub extern \"C\" fn fuzzy_firmware_step(fw: &mut firmware::Firmware, pins: &mut Pins, reference: I16F16) {{ fw.step(pins, reference) }}\n\
         }}\n"
    )
}

/// Calls the firmware's step on opaque values.
const FIRMWARE_MAIN: &str = "    {
        use firmware_example::{Pins, firmware::Firmware};
        use fuzzy_runtime::fixed::types::I16F16;
        use std::hint::black_box as bb;
        let mut fw = bb(Firmware::new());
        let mut pins = bb(Pins { x: bb(I16F16::from_bits(1234)), u: I16F16::ZERO });
        firmware_example::fuzzy_firmware_step(&mut fw, &mut pins, bb(I16F16::from_bits(30000)));
        bb(pins.u);
    }
";

/// Two entry points the checks must reject (only in the `nostd` library): floating-point
/// arithmetic, and a slice index that can fail. They show that the checks can fail.
const CANARIES: &str = "
#[unsafe(no_mangle)]
pub extern \"C\" fn fuzzy_canary_float(x: i32) -> i32 {
    (core::hint::black_box(x as f64) * 1.5) as i32
}
#[unsafe(no_mangle)]
pub extern \"C\" fn fuzzy_canary_panic(table: &[i32; 4], i: usize) -> i32 {
    table[i]
}
";

fn build_workspace(ctls: &[Ctl]) -> PathBuf {
    let dir = root().join("target/gen-nostd");
    let runtime = root().join("runtime");
    let runtime = runtime.display();
    write(
        &dir.join("Cargo.toml"),
        "[workspace]\nmembers = [\"nostd\", \"size9\"]\nresolver = \"3\"\n\n\
         [profile.release]\nopt-level = 3\ncodegen-units = 1\nlto = \"fat\"\ndebug = false\npanic = \"abort\"\n",
    );
    for (pkg, kind) in [("nostd", "staticlib"), ("size9", "staticlib")] {
        write(
            &dir.join(pkg).join("Cargo.toml"),
            &format!(
                "[package]\nname = \"{pkg}\"\nversion = \"0.0.0\"\nedition = \"2024\"\npublish = false\n\n\
                 [lib]\ncrate-type = [\"{kind}\"]\n\n[dependencies]\nfuzzy-runtime = {{ path = \"{runtime}\" }}\n"
            ),
        );
    }
    write(
        &dir.join("nopanic/Cargo.toml"),
        &format!(
            "[package]\nname = \"nopanic\"\nversion = \"0.0.0\"\nedition = \"2024\"\npublish = false\n\n\
             [dependencies]\nfuzzy-runtime = {{ path = \"{runtime}\" }}\nno-panic = \"0.1\"\n\n\
             [workspace]\n\n[profile.release]\nopt-level = 3\ncodegen-units = 1\ndebug = false\n"
        ),
    );
    let all: Vec<&Ctl> = ctls.iter().collect();
    let header = "#![no_std]\n\nuse core::panic::PanicInfo;\n\n#[panic_handler]\nfn panic(_: &PanicInfo<'_>) -> ! {\n    loop {}\n}\n\n";
    write(
        &dir.join("nostd/src/lib.rs"),
        &format!(
            "{header}{}\n{}\n{}\n{}\n{CANARIES}",
            modules(&all),
            wrappers(&all, ""),
            drive_wrappers(""),
            firmware_module("")
        ),
    );
    let nine: Vec<&Ctl> = ctls
        .iter()
        .filter(|c| c.module == "gen_9x9_gen_9x9")
        .collect();
    assert_eq!(nine.len(), 1);
    write(
        &dir.join("size9/src/lib.rs"),
        &format!("{header}{}\n{}", modules(&nine), wrappers(&nine, "")),
    );
    let mut main = String::from("fn main() {\n");
    for c in &all {
        let (m, t) = (&c.module, &c.type_name);
        let _ = writeln!(
            main,
            "    let mut c = {m}::{t}::new();\n    let i = std::hint::black_box({m}::{t}Inputs::default());\n    std::hint::black_box(fuzzy_step_{m}(&mut c, &i));"
        );
    }
    main.push_str(DRIVE_MAIN);
    main.push_str(FIRMWARE_MAIN);
    main.push_str("}\n");
    write(
        &dir.join("nopanic/src/main.rs"),
        &format!(
            "{}\n{}\n{}\n{}\n{main}",
            modules(&all),
            wrappers(&all, "#[no_panic::no_panic]"),
            drive_wrappers("#[no_panic::no_panic]"),
            firmware_module("#[no_panic::no_panic]")
        ),
    );
    for ws in [dir.clone(), dir.join("nopanic")] {
        cargo_build(&ws);
    }
    root().join("target/gen-nostd/target/release")
}

fn cargo_build(ws: &Path) {
    let run = |offline: bool| {
        let mut cmd = Command::new(env!("CARGO"));
        cmd.args(["build", "--release"]);
        if offline {
            cmd.arg("--offline");
        }
        cmd.current_dir(ws)
            .env("CARGO_TARGET_DIR", root().join("target/gen-nostd/target"))
            .env_remove("RUSTFLAGS")
            .output()
            .expect("run cargo")
    };
    // Offline first (the registry cache usually has everything); online if a crate is missing.
    let out = run(true);
    if !out.status.success() {
        let retry = run(false);
        assert!(
            retry.status.success(),
            "nested release build of {} failed:\n{}",
            ws.display(),
            String::from_utf8_lossy(&retry.stderr)
        );
    }
}

/// Floating-point arithmetic on x86-64: SSE/AVX scalar and packed single/double arithmetic,
/// compares and conversions, and x87. What it leaves out, on evidence:
///
/// * moves (`movaps`, `movups`, `movss` …) and shuffles (`shufps`, `unpcklps` …): LLVM copies
///   and zeroes memory through SSE registers (`memcpy`/`memset`-like moves);
/// * the bitwise operations `xorps`/`xorpd`, `andps`, `andnps`, `orps` …: they compute no
///   floating-point value, and LLVM picks them for integer vectors whenever the value sits in
///   the floating-point domain. The `xorps` of `fuzzy_runtime::model::defuzzify` is such a
///   case: its vectorised loop is `aggregate`'s PROD/MAX accumulation,
///   `*d = max(*d, (m·a + 2²³) >> 24)` on `u32` lanes, which SSE2 (without an unsigned `max`)
///   computes with `pmuludq`, `shufps` packing the low halves of four `u64` products, `xorps`
///   with `0x80000000` in each lane so that the signed `pcmpgtd` compares unsigned values, and
///   `andps`/`pandn`/`por` selecting the larger one: integer arithmetic throughout. The
///   register-zeroing idiom `xorps %xmm0,%xmm0` (memset-like stores) is another.
///
/// Without arithmetic, compares or conversions a floating-point value can only be moved or
/// have its bits flipped or masked: it can neither come from the integers the code reads nor
/// turn into the integers it writes, so these classes are the ones that matter. Calls to
/// float routines (libm, the soft-float builtins) count too: [`is_float_symbol`].
fn is_float(mnemonic: &str) -> bool {
    let m = mnemonic.strip_prefix('v').unwrap_or(mnemonic);
    let arith = [
        "add", "sub", "mul", "div", "sqrt", "min", "max", "rcp", "rsqrt", "round", "cmp", "hadd",
        "hsub", "addsub", "dp", "rndscale", "getexp", "getmant", "scalef", "range", "reduce",
    ];
    let fma = ["fmadd", "fmsub", "fnmadd", "fnmsub", "fmaddsub", "fmsubadd"];
    let typed = ["ss", "sd", "ps", "pd"].iter().any(|s| {
        m.strip_suffix(s).is_some_and(|stem| {
            arith.contains(&stem)
                || fma.iter().any(|f| {
                    stem.strip_prefix(f)
                        .is_some_and(|n| n.bytes().all(|b| b.is_ascii_digit()))
                })
        })
    });
    typed
        || m.starts_with("cvt")
        || m.starts_with("ucomis")
        || m.starts_with("comis")
        || (mnemonic.starts_with('f') && !mnemonic.starts_with("fence"))
}

/// A routine of floating-point arithmetic by name: libm's, or the compiler's soft-float
/// builtins (`__adddf3`, `__floatsidf`, `__fixdfsi`, `__extendsfdf2` …), whose own code is
/// integer code.
fn is_float_symbol(name: &str) -> bool {
    const LIBM: [&str; 40] = [
        "sin",
        "cos",
        "tan",
        "asin",
        "acos",
        "atan",
        "atan2",
        "sinh",
        "cosh",
        "tanh",
        "asinh",
        "acosh",
        "atanh",
        "exp",
        "exp2",
        "exp10",
        "expm1",
        "log",
        "log2",
        "log10",
        "log1p",
        "pow",
        "sqrt",
        "cbrt",
        "hypot",
        "floor",
        "ceil",
        "round",
        "roundeven",
        "trunc",
        "fmod",
        "fma",
        "fmin",
        "fmax",
        "fdim",
        "rint",
        "lrint",
        "lround",
        "ldexp",
        "frexp",
    ];
    let name = name.split('@').next().unwrap_or(name);
    if LIBM
        .iter()
        .any(|f| name == *f || name.strip_suffix('f') == Some(f))
    {
        return true;
    }
    let Some(builtin) = name.strip_prefix("__") else {
        return false;
    };
    let ops = [
        "add", "sub", "mul", "div", "neg", "cmp", "eq", "ne", "lt", "le", "gt", "ge", "unord",
        "pow", "float", "fix", "extend", "trunc",
    ];
    ops.iter().any(|o| builtin.starts_with(o))
        && ["sf", "df", "tf", "hf", "xf"]
            .iter()
            .any(|t| builtin.contains(t))
}

/// What a panic (or abort) reached from an entry point looks like: a `core` panic function
/// (`core::panicking::*`, `panic_bounds_check`, the slice index and `unwrap`/`expect`
/// failures …) or the handler, by name; or a trap instruction.
fn is_panic_symbol(name: &str) -> bool {
    [
        "panic",
        "slice_index",
        "slice_start_index",
        "slice_end_index",
        "index_len_fail",
        "unwrap_failed",
        "expect_failed",
        "assert_failed",
        "len_mismatch_fail",
        "rust_begin_unwind",
        "abort",
    ]
    .iter()
    .any(|p| name.contains(p))
}

/// Routines the code may call outside the archive: the memory moves LLVM emits.
const EXTERNAL_OK: [&str; 5] = ["memcpy", "memmove", "memset", "memcmp", "bcmp"];

/// The functions of an (unlinked) archive with their instructions, and what their relocations
/// name: the code's calls and tail calls, also those across sections (with
/// `-ffunction-sections`, every call from one function to another goes through a relocation,
/// against the callee or its `.text.NAME` section), the addresses it loads (GOT entries of
/// `memset`, `__divti3` … for indirect calls) and the data it reads (whose own relocations
/// are followed in turn: jump tables, tables of pointers).
#[derive(Default)]
struct Code {
    /// Function → its instructions (address, mnemonic, operands).
    funcs: BTreeMap<String, Vec<(String, String, String)>>,
    /// Function → the symbols its instructions' relocations name.
    refs: BTreeMap<String, BTreeSet<String>>,
    /// Data section → the symbols its relocations name.
    data_refs: BTreeMap<String, BTreeSet<String>>,
    /// Symbols defined in the archive.
    defined: BTreeSet<String>,
}

/// A relocation's target without its addend, a function's section as the function
/// (`.text.unlikely.NAME` → `NAME`).
fn target(sym: &str) -> String {
    let sym = match sym.rfind(['+', '-']) {
        Some(i) if sym[i + 1..].starts_with("0x") => &sym[..i],
        _ => sym,
    };
    let name = [".text.unlikely.", ".text.hot.", ".text.startup.", ".text."]
        .iter()
        .find_map(|p| sym.strip_prefix(p))
        .unwrap_or(sym);
    name.to_owned()
}

impl Code {
    fn read(lib: &Path) -> Self {
        let mut code = Code::default();
        let text = run(Command::new("objdump")
            .args(["-dr", "--no-show-raw-insn", "-M", "att"])
            .arg(lib));
        let mut cur: Option<String> = None;
        for line in text.lines() {
            if let Some(name) = line
                .strip_suffix(">:")
                .and_then(|l| l.split_once(" <"))
                .map(|(_, n)| n)
            {
                cur = Some(name.to_owned());
                code.funcs.entry(name.to_owned()).or_default();
            } else if let (Some(f), Some((_, reloc))) = (&cur, line.split_once(": R_")) {
                if let Some(sym) = reloc.split_whitespace().nth(1) {
                    code.refs.entry(f.clone()).or_default().insert(target(sym));
                }
            } else if let (Some(f), Some((_, insn))) = (&cur, line.split_once(":\t")) {
                let insn = insn.trim();
                let (mnemonic, operands) =
                    insn.split_once(char::is_whitespace).unwrap_or((insn, ""));
                let addr = line.split_once(':').map_or("", |(a, _)| a.trim());
                code.funcs.get_mut(f).unwrap().push((
                    addr.to_owned(),
                    mnemonic.to_owned(),
                    operands.trim().to_owned(),
                ));
            }
        }
        let relocs = run(Command::new("objdump").arg("-r").arg(lib));
        let mut section: Option<String> = None;
        for line in relocs.lines() {
            if let Some(s) = line
                .strip_prefix("RELOCATION RECORDS FOR [")
                .and_then(|l| l.strip_suffix("]:"))
            {
                let data = !s.starts_with(".text") && !s.starts_with(".debug") && s != ".eh_frame";
                section = data.then(|| s.to_owned());
            } else if let Some(s) = &section
                && let [_, kind, sym] = line.split_whitespace().collect::<Vec<_>>()[..]
                && kind.starts_with("R_")
            {
                code.data_refs
                    .entry(s.clone())
                    .or_default()
                    .insert(target(sym));
            }
        }
        let nm = run(Command::new("nm").args(["--defined-only"]).arg(lib));
        for line in nm.lines() {
            if let [_, _, name] = line.split_whitespace().collect::<Vec<_>>()[..] {
                code.defined.insert(name.to_owned());
            }
        }
        code
    }

    /// Everything `start` can reach: functions by direct calls and jumps and by relocations,
    /// data by relocations (and what its relocations name); and the undefined symbols it
    /// names. Every code address a function can form comes from a relocation (the entry points
    /// take no function pointers), so indirect calls are covered too.
    fn reach(&self, start: &str) -> Reach {
        let mut r = Reach::default();
        let mut seen = BTreeSet::new();
        let mut todo = vec![start.to_owned()];
        while let Some(s) = todo.pop() {
            if !seen.insert(s.clone()) {
                continue;
            }
            if let Some(insns) = self.funcs.get(&s) {
                r.funcs.insert(s.clone());
                for (_, m, ops) in insns {
                    let direct = ops
                        .split_once('<')
                        .and_then(|(_, t)| t.split(['>', '+']).next());
                    if (m.starts_with("call") || m.starts_with("jmp"))
                        && let Some(t) = direct
                    {
                        todo.push(t.to_owned());
                    }
                }
                todo.extend(self.refs.get(&s).into_iter().flatten().cloned());
            } else if let Some(targets) = self.data_refs.get(&s) {
                todo.extend(targets.iter().cloned());
            } else if !self.defined.contains(&s) && !s.starts_with('.') {
                r.external.insert(s);
            }
        }
        r
    }
}

#[derive(Default)]
struct Reach {
    funcs: BTreeSet<String>,
    external: BTreeSet<String>,
}

/// Whether the trap `insns[i]` is padding: after a `ret` or an unconditional `jmp`, and no jump
/// of the function lands on it (as `__divti3`'s `ud2` after its `ret`).
fn dead_trap(insns: &[(String, String, String)], i: usize) -> bool {
    let after_end = i
        .checked_sub(1)
        .is_some_and(|p| matches!(insns[p].1.as_str(), "ret" | "jmp"));
    let at = format!("{} <", insns[i].0);
    after_end && !insns.iter().any(|(_, _, ops)| ops.starts_with(&at))
}

/// What an entry point must not reach: floating-point instructions or routines, panics and
/// traps, calls out of the archive other than the memory moves.
fn violations(code: &Code, start: &str) -> (usize, Vec<String>) {
    assert!(
        code.funcs.contains_key(start),
        "{start} not in the staticlib"
    );
    let reach = code.reach(start);
    let mut bad = Vec::new();
    let mut count = 0;
    for f in &reach.funcs {
        if is_panic_symbol(f) {
            bad.push(format!("panic: reaches `{f}`"));
        }
        if is_float_symbol(f) {
            bad.push(format!("floating point: reaches `{f}`"));
        }
        let insns = &code.funcs[f];
        for (i, (_, m, ops)) in insns.iter().enumerate() {
            count += 1;
            if is_float(m) {
                bad.push(format!("floating point: `{m} {ops}` in `{f}`"));
            }
            if (m == "ud2" || m == "int3") && !dead_trap(insns, i) {
                bad.push(format!("panic: trap `{m}` in `{f}`"));
            }
        }
    }
    for e in &reach.external {
        if is_float_symbol(e) {
            bad.push(format!("floating point: calls `{e}`"));
        } else if is_panic_symbol(e) {
            bad.push(format!("panic: calls `{e}`"));
        } else if !EXTERNAL_OK.contains(&e.as_str()) {
            bad.push(format!("calls `{e}`, outside the archive"));
        }
    }
    (count, bad)
}

#[test]
fn no_std_no_panic_no_float_and_size() {
    let ctls = controllers();
    assert!(ctls.len() >= 5);
    let release = build_workspace(&ctls);

    // No floating point, no panic in any step, nor in anything it calls (across sections:
    // the archive's relocations are followed).
    let code = Code::read(&release.join("libnostd.a"));
    let entries = ctls
        .iter()
        .map(|c| (format!("fuzzy_step_{}", c.module), 20))
        .chain(DRIVE_FNS.iter().map(|f| (f.to_string(), 5)))
        // The whole firmware law, `FixedLaw::step` with the generated regulator, as
        // `examples/firmware.rs` runs it: observer, force near field (motion and chamber
        // models, payload fit), valve near field, braking curve, velocity loop, switch.
        .chain([("fuzzy_firmware_step".to_owned(), 2000)]);
    let mut failures = String::new();
    for (start, least) in entries {
        let (count, bad) = violations(&code, &start);
        assert!(count > least, "{start}: only {count} instructions");
        for b in bad {
            let _ = writeln!(failures, "{start}: {b}");
        }
    }
    assert!(failures.is_empty(), "{failures}");
    // The firmware step reaches the runtime's parts, not only inlined code.
    let firmware = code.reach("fuzzy_firmware_step");
    for part in ["ForceField7observe", "model4step"] {
        assert!(
            firmware.funcs.iter().any(|f| f.contains(part)),
            "fuzzy_firmware_step does not reach `{part}`: {:?}",
            firmware.funcs
        );
    }
    // The checks fail where they should: on the canaries, and on the instruction classes.
    let (_, bad) = violations(&code, "fuzzy_canary_float");
    assert!(
        bad.iter()
            .any(|b| b.starts_with("floating point: `cvtsi2sd")),
        "{bad:?}"
    );
    let (_, bad) = violations(&code, "fuzzy_canary_panic");
    assert!(
        bad.iter().any(|b| b.contains("panic_bounds_check")),
        "{bad:?}"
    );
    assert!(is_float("mulsd") && is_float("cvtsi2sd") && is_float("cvttsd2si"));
    assert!(is_float("fld") && is_float("vaddps") && is_float("vfmadd213sd"));
    assert!(is_float("ucomisd") && is_float("sqrtss") && is_float("maxsd"));
    assert!(!is_float("movups") && !is_float("pxor") && !is_float("pmaxsd"));
    assert!(!is_float("imul") && !is_float("movaps") && !is_float("xorps"));
    assert!(!is_float("andps") && !is_float("shufps") && !is_float("fence"));
    assert!(is_float_symbol("floor") && is_float_symbol("sqrtf") && is_float_symbol("__adddf3"));
    assert!(is_float_symbol("__floatsidf") && is_float_symbol("__fixdfsi"));
    assert!(!is_float_symbol("__divti3") && !is_float_symbol("memset"));
    assert!(!is_float_symbol(
        "_ZN13fuzzy_runtime5force10ForceField7observe17hE"
    ));

    // Code + tables of the 9×9 COG controller, alone in the size9 staticlib: every function
    // `step` reaches (LTO merges the runtime into it; sizes from `nm`) plus the read-only data
    // of its object (`size -A`: the tables).
    let lib9 = release.join("libsize9.a");
    let start = "fuzzy_step_gen_9x9_gen_9x9";
    let reach = Code::read(&lib9).reach(start).funcs;
    let nm = run(Command::new("nm").args(["-S", "--defined-only"]).arg(&lib9));
    let mut sizes: BTreeMap<String, u64> = BTreeMap::new();
    for line in nm.lines() {
        let cols: Vec<&str> = line.split_whitespace().collect();
        if let [_, size, kind, name] = cols[..]
            && matches!(kind, "T" | "t")
        {
            sizes.insert(name.to_owned(), u64::from_str_radix(size, 16).unwrap());
        }
    }
    let code: u64 = reach
        .iter()
        .map(|f| *sizes.get(f).unwrap_or_else(|| panic!("no size for {f}")))
        .sum();
    let sections = run(Command::new("size").arg("-A").arg(&lib9));
    let mut tables = 0u64;
    let mut in_size9 = false;
    for line in sections.lines() {
        if line.contains("(ex ") {
            in_size9 = line.starts_with("size9");
        } else if in_size9 && line.starts_with(".rodata") {
            tables += line
                .split_whitespace()
                .nth(1)
                .unwrap()
                .parse::<u64>()
                .unwrap();
        }
    }
    let total = code + tables;
    eprintln!(
        "9x9 COG controller: {code} bytes of code ({} functions) + {tables} bytes of tables = {total}",
        reach.len()
    );
    assert!(code > 200 && tables > 200, "{code} {tables}\n{sections}");
    assert!(
        total <= 4096,
        "{total} bytes: over the 4 KiB budget\n{sections}"
    );

    // The golden figures (quoted in the README) follow the code: within 5 %, or rewrite them
    // with FUZZY_UPDATE_GOLDEN=1.
    let golden_path = root().join("tests/fixtures/gen_9x9.size");
    let golden = std::fs::read_to_string(&golden_path).unwrap();
    let value = |key: &str| -> u64 {
        golden
            .lines()
            .find_map(|l| l.strip_prefix(key)?.trim().parse().ok())
            .unwrap_or_else(|| panic!("no `{key}` in {}", golden_path.display()))
    };
    if std::env::var_os("FUZZY_UPDATE_GOLDEN").is_some() {
        let header: String = golden
            .lines()
            .filter(|l| l.starts_with('#'))
            .map(|l| format!("{l}\n"))
            .collect();
        std::fs::write(
            &golden_path,
            format!("{header}code {code}\ntables {tables}\n"),
        )
        .unwrap();
    } else {
        let want = value("code ") + value("tables ");
        assert!(
            total.abs_diff(want) * 20 <= want,
            "code + tables = {total} bytes, golden {want} ({}): update it with \
             FUZZY_UPDATE_GOLDEN=1 cargo test -p fuzzyc --test gen_nostd, and the README",
            golden_path.display()
        );
    }
}

fn run(cmd: &mut Command) -> String {
    let out = cmd.output().expect("binutils are installed");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}
