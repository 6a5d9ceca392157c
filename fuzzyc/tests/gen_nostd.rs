//! The generated controllers of every `rules/*.fcl` (and the code generator's fixtures) in a
//! nested release build: two small workspaces (the staticlibs need `panic = "abort"`, the
//! no-panic check needs unwinding) sharing one target directory:
//!
//! * `nostd`: a `#![no_std]` staticlib with a `#[panic_handler]` and no `alloc` holding every
//!   controller and wrappers of the firmware's drive law (`fuzzy_runtime::{Pid, HybridSwitch}`,
//!   `fuzzy_runtime::drive`); their step functions are disassembled and must contain no
//!   floating-point instruction;
//! * `size9`: the 9×9 COG controller alone, whose code (every function its `step` reaches) plus
//!   tables (the object's read-only data) is ≤ 4 KiB and within 5 % of
//!   `tests/fixtures/gen_9x9.size`;
//! * `nopanic`: a std binary (release, unwinding) whose `#[no_panic]` wrappers of every `step`
//!   (and of the drive law's) link only if the compiler proved that it cannot panic.
//!
//! The packages embed `fuzzyc gen` output (the tokens `fuzzy!` expands to), so the nested
//! build compiles only the runtime and `fixed`, not the compiler, and stays fast.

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
            if path.extension().is_some_and(|e| e == "fcl") {
                files.push(path);
            }
        }
    }
    files.sort();
    let mut out = Vec::new();
    for path in files {
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let text = std::fs::read_to_string(&path).unwrap();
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

/// The firmware's drive law besides the generated regulator (`runtime::{pid, drive}`): one
/// exported wrapper per step function, so the same float and panic checks cover them.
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
        let c = bb(ChamberConstants { steps: 8, inv_steps: w, h: w, h_over_tau: w, dz: w, inv_open: w, area: w, v0: [w; 2], stroke: w, p_supply: w, p_exhaust: w, t_supply: w, inv_sqrt_t_supply: w, flow_gain: w, flow: [w; 33], flow_scale: w, one_minus_r_lam: w, lam_slope: w, c_flow: w, k: w, c_heat: w, heat: [w; 2], c_temp: w, force_per_bar: w });
        let k = bb(ForceConstants { ts: w, steps: 4, h: w, f_static: w, f_coulomb: w, f_stribeck: w, stribeck_scale: w, stribeck: [w; 33], b_viscous: w, l_x: w, l_v: w, n_avg: 8, inv_n_avg: w, lag: w, mass: w, mass_min: w, mass_max: w, mass_window: 150, load_band: w, load_max: w, f_scale: w, force_gain: w, force_step: w, hold: x, hold_force: w, stick_speed: w, patience: 400, sure_speed: w });
        let mut f = bb(ForceField::new(k, c, [w; 2]));
        bb(drive_law::fuzzy_force_observe(&mut f, x, x, x, bb(true)));
        bb(drive_law::fuzzy_force_command(&mut f, x, x, x));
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
            "{header}{}\n{}\n{}",
            modules(&all),
            wrappers(&all, ""),
            drive_wrappers("")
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
    main.push_str("}\n");
    write(
        &dir.join("nopanic/src/main.rs"),
        &format!(
            "{}\n{}\n{}\n{main}",
            modules(&all),
            wrappers(&all, "#[no_panic::no_panic]"),
            drive_wrappers("#[no_panic::no_panic]")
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

/// x86-64 floating-point arithmetic, conversions and compares (SSE/AVX scalar and packed
/// single/double, x87). Plain SSE moves and integer SIMD (`movups`, `pxor`, `paddq` …) that the
/// compiler uses for copies and zeroing are not floating point and are allowed, as is the
/// register-zeroing idiom `xorps %xmm0,%xmm0` (same source and destination: no FP value is read).
fn is_float(mnemonic: &str, operands: &str) -> bool {
    let m = mnemonic.strip_prefix('v').unwrap_or(mnemonic);
    if matches!(m, "xorps" | "xorpd") {
        let regs: Vec<&str> = operands.split(',').map(str::trim).collect();
        if regs.len() >= 2 && regs.iter().all(|r| *r == regs[0]) {
            return false;
        }
    }
    is_float_instruction(mnemonic)
}

fn is_float_instruction(mnemonic: &str) -> bool {
    let m = mnemonic.strip_prefix('v').unwrap_or(mnemonic);
    let arith = [
        "add", "sub", "mul", "div", "sqrt", "min", "max", "rcp", "rsqrt", "round", "cmp", "and",
        "andn", "or", "xor", "hadd", "hsub", "dp", "fmadd", "fmsub", "fnmadd", "fnmsub",
    ];
    let fp_suffix = ["ss", "sd", "ps", "pd"];
    let typed = fp_suffix.iter().any(|s| {
        m.strip_suffix(s).is_some_and(|stem| {
            arith
                .iter()
                .any(|a| stem == *a || stem.starts_with("fm") || stem.starts_with("fnm"))
        })
    });
    // `xorps`/`andps` zero or mask registers, but only FP code needs them: they count too.
    typed
        || m.starts_with("cvt")
        || m.starts_with("ucomis")
        || m.starts_with("comis")
        || (mnemonic.starts_with('f') && !mnemonic.starts_with("fence"))
}

/// Disassembly of `lib`: function name → its instructions (mnemonic, operands).
fn disassemble(lib: &Path) -> BTreeMap<String, Vec<(String, String)>> {
    let out = Command::new("objdump")
        .args(["-d", "--no-show-raw-insn", "-M", "att"])
        .arg(lib)
        .output()
        .expect("objdump is installed");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let mut funcs: BTreeMap<String, Vec<(String, String)>> = BTreeMap::new();
    let mut cur: Option<String> = None;
    for line in text.lines() {
        if let Some(name) = line
            .strip_suffix(">:")
            .and_then(|l| l.split_once(" <"))
            .map(|(_, n)| n)
        {
            cur = Some(name.to_owned());
            funcs.entry(name.to_owned()).or_default();
        } else if let (Some(f), Some((_, insn))) = (&cur, line.split_once(":\t")) {
            let insn = insn.trim();
            let (mnemonic, operands) = insn.split_once(char::is_whitespace).unwrap_or((insn, ""));
            funcs
                .get_mut(f)
                .unwrap()
                .push((mnemonic.to_owned(), operands.trim().to_owned()));
        }
    }
    funcs
}

/// Every function reachable by `call`/`jmp` from `start`.
fn reachable(funcs: &BTreeMap<String, Vec<(String, String)>>, start: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    let mut todo = vec![start.to_owned()];
    while let Some(f) = todo.pop() {
        if !seen.insert(f.clone()) {
            continue;
        }
        for (m, ops) in funcs.get(&f).into_iter().flatten() {
            let target = ops
                .split_once('<')
                .and_then(|(_, t)| t.split(['>', '+']).next());
            if (m.starts_with("call") || m.starts_with("jmp"))
                && let Some(target) = target
                && funcs.contains_key(target)
            {
                todo.push(target.to_owned());
            }
        }
    }
    seen
}

#[test]
fn no_std_no_panic_no_float_and_size() {
    let ctls = controllers();
    assert!(ctls.len() >= 5);
    let release = build_workspace(&ctls);

    // No floating point in any step, nor in anything it calls.
    let funcs = disassemble(&release.join("libnostd.a"));
    for c in &ctls {
        let start = format!("fuzzy_step_{}", c.module);
        assert!(funcs.contains_key(&start), "{start} not in the staticlib");
        let reach = reachable(&funcs, &start);
        let count: usize = reach.iter().map(|f| funcs[f].len()).sum();
        assert!(count > 20, "{start}: only {count} instructions");
        for f in &reach {
            for (m, ops) in &funcs[f] {
                assert!(
                    !is_float(m, ops),
                    "{start} → {f}: floating point `{m} {ops}`"
                );
            }
        }
    }
    // Nor in the firmware's drive law.
    for start in DRIVE_FNS {
        assert!(funcs.contains_key(start), "{start} not in the staticlib");
        let reach = reachable(&funcs, start);
        let count: usize = reach.iter().map(|f| funcs[f].len()).sum();
        assert!(count > 5, "{start}: only {count} instructions");
        for f in &reach {
            for (m, ops) in &funcs[f] {
                assert!(
                    !is_float(m, ops),
                    "{start} → {f}: floating point `{m} {ops}`"
                );
            }
        }
    }
    assert!(is_float_instruction("mulsd") && is_float_instruction("cvtsi2sd"));
    assert!(is_float_instruction("fld") && is_float_instruction("vaddps"));
    assert!(!is_float_instruction("movups") && !is_float_instruction("pxor"));
    assert!(!is_float_instruction("imul") && !is_float_instruction("movaps"));
    assert!(!is_float("xorps", "%xmm0,%xmm0") && is_float("xorps", "%xmm1,%xmm0"));

    // Code + tables of the 9×9 COG controller, alone in the size9 staticlib: every function
    // `step` reaches (LTO merges the runtime into it; sizes from `nm`) plus the read-only data
    // of its object (`size -A`: the tables).
    let lib9 = release.join("libsize9.a");
    let funcs9 = disassemble(&lib9);
    let start = "fuzzy_step_gen_9x9_gen_9x9";
    let reach = reachable(&funcs9, start);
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
