//! `fuzzyc sweep` and `fuzzyc plot` end to end.

use std::path::Path;
use std::process::Command;

const SCENARIO: &str = r#"
[initial]
x = 0.1
p1 = 4e5
p2 = 4e5
[controller]
kind = "hybrid"
[reference]
x_ref = 0.2
[run]
duration = 0.02
"#;

fn fuzzyc(args: &[&str], dir: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_fuzzyc"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

#[test]
fn sweep_shards_concatenate_into_the_full_table() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.toml"), SCENARIO).unwrap();
    let vary = [
        "s.toml",
        "--vary",
        "m=1,4",
        "--vary",
        "reference.x_ref=0.15:0.25:3",
        "--vary",
        "controller.backend=f64,fixed",
    ];
    let full = fuzzyc(&[&["sweep"][..], &vary].concat(), dir.path());
    assert!(
        full.status.success(),
        "{}",
        String::from_utf8_lossy(&full.stderr)
    );
    let full = String::from_utf8(full.stdout).unwrap();
    assert_eq!(full.lines().count(), 1 + 12);
    assert!(full.starts_with("run,plant.m,reference.x_ref,controller.backend,step_m,"));
    assert!(full.contains("\n5,1,0.25,fixed,0.15"), "{full}");
    let mut joined = String::new();
    for i in 1..=5 {
        let shard = format!("{i}/5");
        let mut args = [&["sweep"][..], &vary].concat();
        args.extend(["--shard", &shard]);
        let out = fuzzyc(&args, dir.path());
        assert!(out.status.success());
        joined.push_str(&String::from_utf8(out.stdout).unwrap());
    }
    assert_eq!(joined, full);
}

#[test]
fn sweep_errors_name_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.toml"), SCENARIO).unwrap();
    // The command line's own mistakes are usage errors (exit 2); a value the scenario
    // rejects names the --vary argument it came from (exit 1).
    let cases: [(&[&str], i32, &str); 11] = [
        (&["s.toml", "--shard", "0/2"], 2, "--shard"),
        (&["s.toml", "--vary", "m"], 2, "KEY=VALUES"),
        (&["s.toml", "--vary", "m=1:2"], 2, "a range is from:to:n"),
        (
            &["s.toml", "--vary", "m=1:2:0"],
            2,
            "the count `0` must be 1..=100000",
        ),
        (
            &["s.toml", "--vary", "m=1,2", "--vary", "plant.m=3"],
            2,
            "--vary `plant.m=3`: plant.m is already varied by --vary `m=1,2`",
        ),
        (
            &[
                "s.toml",
                "--vary",
                "m=1:2:1000",
                "--vary",
                "D=0.02:0.03:1000",
            ],
            2,
            "1000 x 1000 runs; a sweep has at most 100000",
        ),
        (
            &[
                "s.toml",
                "--vary",
                "m=1:2:65536",
                "--vary",
                "k=1.1:1.3:65536",
                "--vary",
                "D=0.01:0.03:65536",
                "--vary",
                "L=0.3:0.6:65536",
            ],
            2,
            "65536 x 65536 x 65536 x 65536 runs; a sweep has at most 100000",
        ),
        (
            &["s.toml", "--vary", "run.duration=1e6"],
            1,
            "--vary `run.duration=1e6`: the value 1000000 (run 0): run.duration = 1000000: 1.000e9 control periods",
        ),
        (
            &["s.toml", "--vary", "m=-1"],
            1,
            "--vary `m=-1`: the value -1 (run 0): plant.m = -1: must lie in [0.001, 10000]",
        ),
        (
            &["s.toml", "--vary", "controller.Kv=x"],
            1,
            "--vary `controller.Kv=x`: the value x (run 0): controller.Kv: invalid type: string \"x\", expected f64",
        ),
        (
            &["s.toml", "--vary", "m=-1e308:1e308:3"],
            1,
            "the value -1e308 (run 0): plant.m = -1e308: must lie in",
        ),
    ];
    for (args, code, needle) in cases {
        let out = fuzzyc(&[&["sweep"][..], args].concat(), dir.path());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(out.stdout.is_empty());
    }
    // A key of another section is suggested.
    let out = fuzzyc(&["sweep", "s.toml", "--vary", "Kv=3"], dir.path());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.starts_with("error: --vary `Kv=3`: the value 3 (run 0): plant.Kv: unknown field `Kv`")
            && err.trim_end().ends_with("(did you mean `controller.Kv`?)"),
        "{err}"
    );
    // --help says how keys are written and how shards merge.
    let out = fuzzyc(&["sweep", "--help"], dir.path());
    let help = String::from_utf8_lossy(&out.stdout);
    assert!(help.contains("a bare key is a `[plant]` key"), "{help}");
    assert!(
        help.contains("Only shard 1 writes the CSV header"),
        "{help}"
    );
    // A value range is spaced in decimal, as written.
    let out = fuzzyc(
        &["sweep", "s.toml", "--vary", "noise_sd=1e-14:4e-13:3"],
        dir.path(),
    );
    let csv = String::from_utf8_lossy(&out.stdout);
    let values: Vec<&str> = csv
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').nth(1))
        .collect();
    assert_eq!(values, ["1e-14", "2.05e-13", "4e-13"], "{csv}");
}

#[test]
fn plot_writes_terms_surface_and_phase_figures() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let fcl = root.join("rules/drive_3x3.fcl");
    std::fs::write(dir.path().join("s.toml"), SCENARIO).unwrap();
    for (file, flag) in [
        (fcl.to_str().unwrap(), "--terms"),
        (fcl.to_str().unwrap(), "--surface"),
        ("s.toml", "--phase"),
    ] {
        let out = fuzzyc(&["plot", file, flag], dir.path());
        assert!(
            out.status.success(),
            "{flag}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let svg = String::from_utf8(out.stdout).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{flag}"
        );
    }
    // Several scenarios are overlaid, with a legend.
    std::fs::write(
        dir.path().join("t.toml"),
        SCENARIO.replace("[run]", "[run]\nlabel = \"second run\""),
    )
    .unwrap();
    let out = fuzzyc(&["plot", "s.toml", "t.toml", "--phase"], dir.path());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("second run"));
    std::fs::write(
        dir.path().join("u.toml"),
        SCENARIO.replace(
            "kind = \"hybrid\"",
            "kind = \"hybrid\"\nforce_e_scale = 0.05",
        ),
    )
    .unwrap();
    // Runs on different scales are overlaid too; the error axis says which run used which.
    let out = fuzzyc(&["plot", "s.toml", "u.toml", "--phase"], dir.path());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let svg = String::from_utf8_lossy(&out.stdout);
    assert!(
        svg.contains("(1 = 0.021875 m in ") && svg.contains("; 1 = 0.05 m in "),
        "{svg}"
    );
    // The valve near field's scales are not the ones the default hybrid's regulator reads.
    std::fs::write(
        dir.path().join("w.toml"),
        SCENARIO.replace("kind = \"hybrid\"", "kind = \"hybrid\"\ne_scale = 0.05"),
    )
    .unwrap();
    let out = fuzzyc(&["plot", "s.toml", "w.toml", "--phase"], dir.path());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = fuzzyc(&["plot", "s.toml", "t.toml", "--terms"], dir.path());
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("one FCL file"));
    // A PID scenario has no regulator to draw.
    std::fs::write(
        dir.path().join("p.toml"),
        SCENARIO.replace("kind = \"hybrid\"", "kind = \"pid\""),
    )
    .unwrap();
    let out = fuzzyc(&["plot", "p.toml", "--phase"], dir.path());
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("fuzzy"));
}

/// `fuzzyc firmware` writes the hybrid's constants as Rust; another kind, a broken key and a
/// missing file are errors that say what, with nothing on stdout and nothing written.
#[test]
fn firmware_writes_the_constants_or_says_why_not() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.toml"), SCENARIO).unwrap();
    let ok = fuzzyc(&["firmware", "s.toml", "-o", "c.rs"], dir.path());
    assert!(ok.status.success(), "{ok:?}");
    let code = std::fs::read_to_string(dir.path().join("c.rs")).unwrap();
    for name in ["OBSERVER", "P_START", "CHAMBERS", "FORCE", "RATE_WINDOW"] {
        assert!(
            code.contains(&format!("pub const {name}")),
            "{name}\n{code}"
        );
    }
    // P_START is the scenario's 4 bar.
    let flat: String = code.split_whitespace().collect();
    assert!(flat.contains("[I32F32::from_bits(17179869184),I32F32::from_bits(17179869184),]"));
    assert!(code.contains("pub const DRIVE: DriveConstants"), "{code}");

    let valve = SCENARIO.replace("kind = \"hybrid\"", "kind = \"hybrid\"\nnear = \"valve\"");
    std::fs::write(dir.path().join("v.toml"), valve).unwrap();
    let out = fuzzyc(&["firmware", "v.toml"], dir.path());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        out.status.success() && text.contains("No force near field"),
        "{text}"
    );
    assert!(!text.contains("pub const FORCE"));

    for (text, what) in [
        (
            SCENARIO.replace("\"hybrid\"", "\"pid\""),
            "kind = \"hybrid\"",
        ),
        (
            SCENARIO.replace("kind = \"hybrid\"", "kind = \"hybrid\"\nf_static = 5.0"),
            "set `F_s` in `[controller.model]`",
        ),
    ] {
        std::fs::write(dir.path().join("bad.toml"), text).unwrap();
        let out = fuzzyc(&["firmware", "bad.toml", "-o", "bad.rs"], dir.path());
        let err = String::from_utf8(out.stderr).unwrap();
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(err.contains("bad.toml") && err.contains(what), "{err}");
        assert!(out.stdout.is_empty() && !dir.path().join("bad.rs").exists());
    }
    let out = fuzzyc(&["firmware", "missing.toml"], dir.path());
    assert_eq!(out.status.code(), Some(1));
    assert!(
        String::from_utf8(out.stderr)
            .unwrap()
            .contains("missing.toml")
    );
}

/// The README's first command: the rule table checked and measured, the hybrid in both
/// backends as a table; a figure only when asked.
#[test]
fn demo_shows_the_main_job_as_a_table() {
    let dir = tempfile::tempdir().unwrap();
    let out = fuzzyc(&["demo"], dir.path());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        text.starts_with("rules/drive.fcl: block `drive`, 2 inputs, 1 output, 81 rules: checked\n"),
        "{text}"
    );
    assert!(text.contains("fixed point (I16F16) against f64"), "{text}");
    let rows: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with("| f64 |") || l.starts_with("| fixed |"))
        .collect();
    assert_eq!(rows.len(), 6, "{text}");
    // Every move of the default drive meets the bar's 0.5 mm.
    for row in rows {
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        for cell in [cells[4], cells[5]] {
            let mm: f64 = cell.trim_end_matches(" mm").parse().unwrap();
            assert!(mm <= 0.5, "{row}");
        }
    }
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "no file unless asked"
    );
    let out = fuzzyc(&["demo", "--svg", "demo.svg"], dir.path());
    assert!(out.status.success());
    let svg = std::fs::read_to_string(dir.path().join("demo.svg")).unwrap();
    assert!(svg.starts_with("<svg"));
}

/// `--sample N --seed S`: N runs, each drawing every varied key from its values; the same
/// seed gives the same table (shards included), another seed another one, and a step past the
/// stroke is drawn again.
#[test]
fn sweep_samples_are_seeded_and_redraw_refused_steps() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = SCENARIO.replace("x_ref = 0.2", "step = 0.01");
    std::fs::write(dir.path().join("s.toml"), scenario).unwrap();
    let args = |seed: &str, shard: Option<&str>| {
        let mut a: Vec<String> = [
            "sweep",
            "s.toml",
            "--sample",
            "12",
            "--seed",
            seed,
            "--vary",
            "initial.x=0.01:0.49:49",
            "--vary",
            "reference.step=-0.3,-0.001,0.001,0.3",
            "--vary",
            "controller.backend=f64,fixed",
        ]
        .iter()
        .map(|s| (*s).to_owned())
        .collect();
        if let Some(s) = shard {
            a.extend(["--shard".to_owned(), s.to_owned()]);
        }
        a
    };
    let run = |a: Vec<String>| {
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        let out = fuzzyc(&a, dir.path());
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).unwrap()
    };
    let one = run(args("7", None));
    assert_eq!(one.lines().count(), 1 + 12, "{one}");
    assert!(one.starts_with("run,initial.x,reference.step,controller.backend,step_m,"));
    assert_eq!(run(args("7", None)), one);
    assert_ne!(run(args("8", None)), one);
    let joined: String = (1..=3)
        .map(|i| run(args("7", Some(&format!("{i}/3")))))
        .collect();
    assert_eq!(joined, one);
    // Every target lies in the stroke (a refused draw was drawn again), both signs occur.
    let mut signs = [false; 2];
    for line in one.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let (x, step): (f64, f64) = (f[1].parse().unwrap(), f[2].parse().unwrap());
        assert!((0.0..=0.5).contains(&(x + step)), "{line}");
        // The target is the initial x plus the step.
        let step_m: f64 = f[4].parse().unwrap();
        assert!((step_m - step).abs() < 1e-6, "{line}");
        signs[usize::from(step > 0.0)] = true;
    }
    assert_eq!(signs, [true, true], "{one}");
    // --sample needs --seed and a variation; a step past the stroke in a plain sweep is an
    // error naming the key.
    let out = fuzzyc(&["sweep", "s.toml", "--sample", "3"], dir.path());
    assert_eq!(out.status.code(), Some(2));
    let out = fuzzyc(
        &["sweep", "s.toml", "--sample", "3", "--seed", "1"],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(2));
    let out = fuzzyc(
        &["sweep", "s.toml", "--vary", "reference.step=0.6"],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("step"));
}

/// `--envelope` runs the scenario's `[envelope]` (corners over the moves, then the sample)
/// times the `--vary` product: the CSV names every axis, the noise seed and the move, and ends
/// in the bar's verdict; the summary and the SVG are written beside it; misuse is refused.
#[test]
fn sweep_envelope_writes_the_table_the_summary_and_the_figure() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = SCENARIO.replace("x_ref = 0.2", "step = 0.01")
        + "[envelope]\naxes = [[\"F_s\", 12, 28], [\"thermo\", \"energy\", \"isothermal\"], \
           [\"controller.Kv\", 0.3, 0.4]]\nmoves = [[0.1, 0.05], [0.3, -0.01]]\ncombined = 1\n\
           sample = 3\nseed = 2\nspan = [0.05, 0.45]\nsteps = [0.005, 0.2]\n";
    std::fs::write(dir.path().join("e.toml"), &scenario).unwrap();
    let out = fuzzyc(
        &[
            "sweep",
            "e.toml",
            "--envelope",
            "--vary",
            "controller.backend=f64,fixed",
            "--csv",
            "e.csv",
            "--summary",
            "e.summary",
            "--svg",
            "e.svg",
        ],
        dir.path(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.stdout.is_empty());
    let csv = std::fs::read_to_string(dir.path().join("e.csv")).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert!(
        header.starts_with(
            "run,case,controller.backend,plant.F_s,plant.thermo,controller.Kv,plant.seed,\
             initial.x,reference.step,step_m,"
        ),
        "{header}"
    );
    assert!(
        header.ends_with(",stray_stop_periods,meets_bar"),
        "{header}"
    );
    // (nominal + 2 + 1 + 2 ends + 1 combined) × 2 moves + 3 draws, × 2 backends.
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), (7 * 2 + 3) * 2, "{csv}");
    assert_eq!(rows[0][1], "nominal x=0.1 step=0.05");
    assert_eq!(
        &rows[0][2..9],
        ["f64", "20", "energy", "", "1", "0.1", "0.05"]
    );
    assert_eq!(rows[1][2], "fixed");
    assert_eq!(rows[4][1], "F_s=12 x=0.1 step=0.05");
    assert_eq!(rows[4][3], "12");
    for r in &rows {
        assert!(["0", "1"].contains(r.last().unwrap()), "{r:?}");
        let (x, step): (f64, f64) = (r[7].parse().unwrap(), r[8].parse().unwrap());
        let step_m: f64 = r[9].parse().unwrap();
        assert!(
            (step_m - step).abs() < 1e-6 && (0.0..=0.5).contains(&(x + step)),
            "{r:?}"
        );
    }
    assert!(rows.last().unwrap()[1].starts_with("sample 3 "));
    let md = std::fs::read_to_string(dir.path().join("e.summary")).unwrap();
    for part in [
        "| F_s = 12 |",
        "| thermo = isothermal |",
        "| 1 combined corners |",
        "| all |",
        "Worst runs",
        "f64: meet",
    ] {
        assert!(md.contains(part), "{part} missing:\n{md}");
    }
    let svg = std::fs::read_to_string(dir.path().join("e.svg")).unwrap();
    assert!(
        svg.starts_with("<svg") && svg.contains("F_s = 28") && svg.trim_end().ends_with("</svg>")
    );

    // `--seed` draws another sample of the same envelope: the file's own seed (2) gives the
    // same table, another seed the same corners and other draws.
    let reseeded = |seed: &str, out: &str| {
        let run = fuzzyc(
            &[
                "sweep",
                "e.toml",
                "--envelope",
                "--seed",
                seed,
                "--vary",
                "controller.backend=f64,fixed",
                "--csv",
                out,
            ],
            dir.path(),
        );
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        std::fs::read_to_string(dir.path().join(out)).unwrap()
    };
    assert_eq!(reseeded("2", "e2.csv"), csv);
    let other = reseeded("7", "e7.csv");
    let (ours, theirs): (Vec<&str>, Vec<&str>) = (csv.lines().collect(), other.lines().collect());
    assert_eq!(ours.len(), theirs.len());
    let corners = 1 + 7 * 2 * 2;
    assert_eq!(ours[..corners], theirs[..corners]);
    let draw = |l: &str| l.split(',').skip(6).take(3).collect::<Vec<_>>().join(",");
    assert!(
        ours[corners..]
            .iter()
            .zip(&theirs[corners..])
            .all(|(a, b)| draw(a) != draw(b)),
        "{other}"
    );

    // Misuse: no [envelope], a varied key the envelope sets, --summary without --envelope,
    // --seed with neither --sample nor --envelope.
    std::fs::write(dir.path().join("s.toml"), SCENARIO).unwrap();
    for (args, code, says) in [
        (&["s.toml", "--envelope"][..], 2, "no [envelope]"),
        (
            &["e.toml", "--envelope", "--vary", "F_s=3"][..],
            2,
            "the envelope of",
        ),
        (
            &["e.toml", "--envelope", "--vary", "initial.x=0.2"][..],
            2,
            "the envelope of",
        ),
        (&["e.toml", "--summary", "x.summary"][..], 2, "--envelope"),
        (
            &["e.toml", "--envelope", "--sample", "3", "--seed", "1"][..],
            2,
            "--sample",
        ),
        (&["e.toml", "--seed", "1"][..], 2, "--envelope"),
    ] {
        let out = fuzzyc(&[&["sweep"][..], args].concat(), dir.path());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
    assert!(!dir.path().join("x.summary").exists());
    // A bad [envelope] is an error at its key, also for a plain run of the scenario.
    std::fs::write(
        dir.path().join("b.toml"),
        scenario.replace("[\"F_s\", 12, 28]", "[\"F_s\", 28, 12]"),
    )
    .unwrap();
    let out = fuzzyc(&["sweep", "b.toml", "--envelope"], dir.path());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("b.toml:") && err.contains("envelope.axes"),
        "{err}"
    );
    std::fs::write(
        dir.path().join("c.toml"),
        scenario.replace("combined = 1", "combined = \"x\""),
    )
    .unwrap();
    let out = fuzzyc(&["sim", "c.toml", "--json", "/dev/null"], dir.path());
    assert_eq!(out.status.code(), Some(1));
    // Located at the value: the line of `combined` in the file.
    let line = scenario
        .lines()
        .position(|l| l.starts_with("combined"))
        .unwrap()
        + 1;
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(&format!("c.toml:{line}:")) && err.contains("expected usize"),
        "{err}"
    );
}

/// A long sweep whose stderr is not a terminal reports its progress in lines, every tenth.
#[test]
fn a_long_sweep_reports_progress_on_stderr() {
    let dir = tempfile::tempdir().unwrap();
    let quick = "[initial]\nx = 0.1\n[reference]\nx_ref = 0.2\n[run]\nduration = 0.002\n";
    std::fs::write(dir.path().join("q.toml"), quick).unwrap();
    let out = fuzzyc(
        &["sweep", "q.toml", "--vary", "m=1:2:200", "--csv", "q.csv"],
        dir.path(),
    );
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 10, "{err}");
    assert_eq!(lines[9], "fuzzyc sweep: 200/200 runs");
    // A short one stays quiet.
    let out = fuzzyc(
        &["sweep", "q.toml", "--vary", "m=1:2:20", "--csv", "q.csv"],
        dir.path(),
    );
    assert!(out.status.success() && out.stderr.is_empty());
}
