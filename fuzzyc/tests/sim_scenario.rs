//! Scenario files: bad input gets a clear error naming the key; the controller table is
//! extensible without touching the plant.

use fuzzyc::sim::{
    self, ControlInput, Controller, ControllerRegistry, RunOptions, Scenario, ScenarioError,
    parse_table,
};
use std::path::Path;

const BASE: &str = r#"
[initial]
x = 0.1
p1 = 4e5
p2 = 4e5
[reference]
x_ref = 0.3
[run]
duration = 0.01
"#;

fn parse(text: &str) -> Result<Scenario, ScenarioError> {
    Scenario::from_toml(text, "t", Path::new("."))
}

/// The error's message without its place in the text (the places have their own test).
fn err(text: &str) -> String {
    match parse(text) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.without_place().to_string(),
    }
}

/// `BASE` with `line` added to `[section]`.
fn with(section: &str, line: &str) -> String {
    if BASE.contains(&format!("[{section}]")) {
        BASE.replace(&format!("[{section}]\n"), &format!("[{section}]\n{line}\n"))
    } else {
        format!("{BASE}\n[{section}]\n{line}\n")
    }
}

#[test]
fn physically_impossible_values_name_their_key() {
    let cases = [
        ("plant", "m = 0", "plant.m = 0: must lie in [0.001, 10000]"),
        (
            "plant",
            "m = -1.5",
            "plant.m = -1.5: must lie in [0.001, 10000]",
        ),
        ("plant", "L = 0", "plant.L = 0: must lie in [0.001, 10]"),
        (
            "plant",
            "D = -0.025",
            "plant.D = -0.025: must lie in [0.001, 1]",
        ),
        (
            "plant",
            "p_s = 1.0e5",
            "plant.p_s = 100000: must lie in (101300, 1e7]",
        ),
        ("plant", "Ts = 0", "plant.Ts = 0: must lie in [1e-5, 1]"),
        (
            "plant",
            "n_avg = 0",
            "plant.n_avg = 0: must lie in [1, 1000] samples",
        ),
        ("plant", "k = 1.0", "plant.k = 1: must lie in (1, 2]"),
        ("plant", "dz = 1.0", "plant.dz = 1: must lie in [0, 1)"),
        (
            "plant",
            "r_lam = 1.0",
            "plant.r_lam = 1: must lie in [0.9, 0.999999]",
        ),
        (
            "plant",
            "pot_resolution = 0.0",
            "plant.pot_resolution = 0: must lie in [1e-9, 0.5]",
        ),
        (
            "plant",
            "noise_sd = -1e-3",
            "plant.noise_sd = -0.001: must lie in [0, 0.5]",
        ),
        ("plant", "V01 = 0", "plant.V01 = 0: must lie in [1e-9, 1]"),
        (
            "plant",
            "delay = -0.001",
            "plant.delay = -0.001: must lie in [0, 1]",
        ),
        (
            "plant",
            "m = nan",
            "plant.m = NaN: must lie in [0.001, 10000]",
        ),
        (
            "plant",
            "friction = \"lugre\"\nF_c = 0",
            "plant.F_c = 0: must lie in (0, 100000]",
        ),
        ("run", "rtol = 0.5", "run.rtol = 0.5: must lie in"),
        (
            "controller",
            "kind = \"pid\"\ndz_eps = 0",
            "controller.dz_eps = 0: must be > 0",
        ),
    ];
    for (section, line, expected) in cases {
        let text = with(section, line);
        let e = if section == "controller" {
            // Controller keys are checked by the kind's constructor.
            let sc = parse(&text).unwrap();
            ControllerRegistry::default()
                .build(&sc)
                .err()
                .unwrap()
                .without_place()
                .to_string()
        } else {
            err(&text)
        };
        assert!(e.starts_with(expected), "{line}: {e}");
    }
}

#[test]
fn initial_state_and_reference_outside_the_stroke_or_pressure_range_are_errors() {
    let e = err(&BASE.replace("x = 0.1", "x = 0.6"));
    assert_eq!(e, "initial.x = 0.6: must lie in [0, L] = [0, 0.5] m");
    let e = err(&BASE.replace("x = 0.1", "x = -0.01"));
    assert!(e.starts_with("initial.x = -0.01"), "{e}");
    let e = err(&BASE.replace("p1 = 4e5", "p1 = 8e5"));
    assert_eq!(
        e,
        "initial.p1 = 800000: must lie in [p_atm, p_s] = [101300, 701300] Pa"
    );
    let e = err(&BASE.replace("p2 = 4e5", "p2 = 0.5e5"));
    assert!(e.starts_with("initial.p2 = 50000"), "{e}");
    let e = err(&BASE.replace("x_ref = 0.3", "x_ref = 0.7"));
    assert!(e.starts_with("reference.x_ref = 0.7"), "{e}");
    let e = err(&BASE.replace("x_ref = 0.3", "x_ref = 0.3\nsteps = [[0.0, 0.2]]"));
    assert!(e.contains("exactly one of `x_ref`, `step`"), "{e}");
    let e = err(&BASE.replace("x_ref = 0.3", "x_ref = 0.3\nstep = 0.01"));
    assert!(e.contains("exactly one of `x_ref`, `step`"), "{e}");
    // A step is from the initial x and must stay in the stroke.
    let e = err(&BASE.replace("x_ref = 0.3", "step = 0.6"));
    assert!(e.starts_with("reference.step = 0.6"), "{e}");
    let e = err(&BASE.replace("x_ref = 0.3", "steps = [[0.5, 0.2], [0.1, 0.3]]"));
    assert!(
        e.starts_with("reference.steps: step 2: t = 0.1: step times must be finite"),
        "{e}"
    );
    let e = err(&BASE.replace("duration = 0.01", "duration = 0"));
    assert!(e.starts_with("run.duration = 0: must be > 0"), "{e}");
}

#[test]
fn invalid_toml_and_unknown_keys_say_where() {
    let placed = |text: &str| parse(text).err().unwrap().to_string();
    let e = placed("[plant]\nm = \n");
    assert!(e.contains("line 2"), "{e}");
    let e = placed(&with("plant", "mass = 2.0"));
    assert!(
        e.contains("unknown field `mass`") && e.contains("line "),
        "{e}"
    );
    let e = err(&format!("{BASE}\n[plnt]\nm = 1\n"));
    assert!(e.contains("unknown field `plnt`"), "{e}");
    let e = err(&with("plant", "thermo = \"adiabatic\""));
    assert!(e.contains("unknown variant `adiabatic`"), "{e}");
    let e = placed(&with("plant", "m = \"heavy\""));
    assert!(e.contains("invalid type") && e.contains("line "), "{e}");
    let e = err(&BASE.replace("[run]\nduration = 0.01", "[run]"));
    assert!(e.contains("missing field `duration`"), "{e}");
    // A missing `[run]` names the section (TOML alone would point at line 1 for it).
    let e = err("[plant]\nm = 2.0\n");
    assert!(
        e.starts_with("[run]: missing") && e.contains("duration"),
        "{e}"
    );
    let e = Scenario::load(Path::new("/nonexistent/scenario.toml"))
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.starts_with("cannot read /nonexistent/scenario.toml"),
        "{e}"
    );
}

#[test]
fn controller_tables_are_checked_by_their_kind() {
    let reg = ControllerRegistry::default();
    let build = |line: &str| {
        let sc = parse(&with("controller", line)).unwrap();
        reg.build(&sc).err().map(|e| e.without_place().to_string())
    };
    assert_eq!(build("kind = \"pid\"\nKp = 3.0"), None);
    let e = build("kind = \"pid\"\nKq = 3.0").unwrap();
    assert!(e.starts_with("controller.Kq: unknown field `Kq`"), "{e}");
    let e = build("kind = \"fuzzy\"").unwrap();
    assert_eq!(
        e,
        "controller.kind = \"fuzzy\": unknown controller kind (known: open_loop, pid)"
    );
    let e = build("kind = \"open_loop\"").unwrap();
    assert!(e.contains("exactly one of `u` or `steps"), "{e}");
    let e = build("kind = \"open_loop\"\nu = 1.5").unwrap();
    assert!(
        e.starts_with("controller.u = 1.5: the command must lie in [-1, 1]"),
        "{e}"
    );
    let e = err(&with("controller", "kind = 3"));
    assert!(e.contains("controller.kind: must be a string"), "{e}");
}

/// A controller kind registered from outside the simulator, with its own keys.
#[test]
fn new_controller_kinds_plug_in_through_the_registry() {
    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Keys {
        gain: f64,
    }
    struct Prop(f64);
    impl Controller for Prop {
        fn step(&mut self, i: &ControlInput) -> f64 {
            self.0 * (i.x_ref - i.x_meas)
        }
    }
    let mut reg = ControllerRegistry::default();
    reg.register("prop", |cfg| {
        let k: Keys = parse_table(cfg.table, "controller")?;
        Ok(Box::new(Prop(k.gain)))
    });
    let sc = parse(&with("controller", "kind = \"prop\"\ngain = 8.0")).unwrap();
    let mut c = reg.build(&sc).unwrap();
    let tr = sim::run(&sc, &mut c, RunOptions::default()).unwrap();
    assert!((tr.samples[0].u - 1.0).abs() < 1e-12); // 8 × 0.2 m, clamped
    let sc = parse(&with("controller", "kind = \"prop\"\ngian = 8.0")).unwrap();
    let e = reg.build(&sc).err().unwrap().to_string();
    assert!(e.contains("unknown field `gian`"), "{e}");
}

#[test]
fn a_non_finite_command_is_an_error_not_a_nan_in_the_trace() {
    struct Broken;
    impl Controller for Broken {
        fn step(&mut self, i: &ControlInput) -> f64 {
            if i.t > 0.004 { f64::NAN } else { 0.0 }
        }
    }
    let sc = parse(BASE).unwrap();
    let e = sim::run(&sc, &mut Broken, RunOptions::default()).unwrap_err();
    assert!(e.to_string().contains("non-finite command"), "{e}");
}

#[test]
fn every_error_names_its_line_and_column() {
    let file = Path::new("case.toml");
    let located = |text: &str| parse(text).err().unwrap().in_file(file);
    // The value of a key: line 12 is `m = 0` in `[plant]` after BASE's lines.
    let text = with("plant", "m = 0");
    let line = text.lines().position(|l| l == "m = 0").unwrap() + 1;
    assert_eq!(
        located(&text),
        format!("case.toml:{line}:5: plant.m = 0: must lie in [0.001, 10000]")
    );
    // A TOML syntax error, a wrong type and an unknown key.
    assert!(located("[plant]\nm = \n").starts_with("case.toml:2:5: "));
    assert!(located(&with("plant", "m = \"heavy\"")).contains(":5: invalid type: string"));
    assert!(located(&with("plant", "mass = 2.0")).contains(":1: unknown field `mass`"));
    // Extra numbers in a step, at the steps' value.
    let e = located(&BASE.replace("x_ref = 0.3", "steps = [[0.1, 0.2, 0.3]]"));
    assert_eq!(
        e,
        "case.toml:7:9: reference.steps: step 1 has 3 numbers; each step is one [t, value] pair"
    );
    // A section's own problem at its header.
    let e = located(&BASE.replace("x_ref = 0.3", "x_ref = 0.3\nsteps = [[0.0, 0.2]]"));
    assert!(
        e.starts_with("case.toml:6:2: [reference]: give exactly one"),
        "{e}"
    );
    // Errors found when the controller is built are located too.
    let sc = parse(&with(
        "controller",
        "kind = \"open_loop\"\nsteps = [[0.0, 0.3, 0.9]]",
    ))
    .unwrap();
    let e = ControllerRegistry::default()
        .build(&sc)
        .err()
        .unwrap()
        .in_file(file);
    assert!(
        e.starts_with("case.toml:") && e.contains(": controller.steps: step 1 has 3"),
        "{e}"
    );
    // Text that is not UTF-8, at the first byte that is not.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, b"[run]\nduration = 1\nlabel = \"\xff\"\n").unwrap();
    let e = Scenario::load(&path)
        .err()
        .unwrap()
        .in_file(Path::new("bad.toml"));
    assert_eq!(
        e,
        "bad.toml:3:10: not UTF-8 text (byte 29 of the file is 0xff)"
    );
}

#[test]
fn run_lengths_and_integrator_steps_are_bounded_before_anything_is_allocated() {
    let e = err(&BASE.replace("duration = 0.01", "duration = 1e6"));
    // The trace holds one `Sample` per period: 10⁹ of them.
    let gb = std::mem::size_of::<fuzzyc::sim::Sample>() as f64;
    assert_eq!(
        e,
        format!(
            "run.duration = 1000000: 1.000e9 control periods of Ts = 0.001 s (a {gb:.1} GB trace); at most 1e7"
        )
    );
    let rk4 = |dt: &str| {
        BASE.replace(
            "duration = 0.01",
            &format!("duration = 0.01\nintegrator = \"rk4\"\nrk4_dt = {dt}"),
        )
    };
    assert_eq!(
        err(&rk4("1e-300")),
        "run.rk4_dt = 1e-300: must lie in [1e-8, 1e-5]"
    );
    assert_eq!(
        err(&rk4("1e-4")),
        "run.rk4_dt = 0.0001: must lie in [1e-8, 1e-5]"
    );
    let long = rk4("1e-8").replace("duration = 0.01", "duration = 5");
    assert_eq!(
        err(&long),
        "run.rk4_dt = 1e-8: 5.000e8 RK4 steps over the 5 s run; at most 2e8"
    );
    assert!(err(&with("plant", "v_eps = 1e-300")).starts_with("plant.v_eps = 1e-300: must lie in"));
    assert!(
        err(&with("plant", "n_avg = 9223372036854775807"))
            .starts_with("plant.n_avg = 9223372036854775807: must lie in [1, 1000]")
    );
    assert!(err(&with("plant", "noise_sd = 1e308")).starts_with("plant.noise_sd = 1e308"));
    assert!(
        err(&with("plant", "pot_resolution = 5e-324")).starts_with("plant.pot_resolution = 5e-324")
    );
    assert!(
        err(&BASE.replace("[initial]", "[initial]\nv = 1e300"))
            .starts_with("initial.v = 1e300: must lie in [-10, 10]")
    );
}

#[test]
fn sweeps_can_edit_a_parsed_table_and_revalidate_it() {
    let mut table: toml::Table = toml::from_str(BASE).unwrap();
    let plant = table
        .entry("plant")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    plant
        .as_table_mut()
        .unwrap()
        .insert("m".into(), toml::Value::Float(2.5));
    let sc = Scenario::from_table(table.clone(), "sweep", Path::new(".")).unwrap();
    assert_eq!((sc.plant.m, sc.label.as_str()), (2.5, "sweep"));
    table["plant"]["m"] = toml::Value::Float(-1.0);
    let e = Scenario::from_table(table.clone(), "sweep", Path::new("."))
        .err()
        .unwrap();
    assert_eq!(e.to_string(), "plant.m = -1: must lie in [0.001, 10000]");
    let plant = table["plant"].as_table_mut().unwrap();
    plant.insert("mass".into(), toml::Value::Float(1.0));
    let e = Scenario::from_table(table, "sweep", Path::new("."))
        .err()
        .unwrap();
    assert!(e.to_string().contains("unknown field `mass`"), "{e}");
}

#[test]
fn a_scenario_edited_in_code_is_checked_again_before_it_runs() {
    let mut sc = parse(BASE).unwrap();
    sc.plant.m = 0.0;
    let mut c = ControllerRegistry::default().build(&sc).unwrap();
    let e = sim::run(&sc, &mut c, RunOptions::default()).unwrap_err();
    assert_eq!(e.to_string(), "plant.m = 0: must lie in [0.001, 10000]");
    let mut sc = parse(BASE).unwrap();
    sc.initial.p1 = Some(1e7);
    let e = sim::run(&sc, &mut c, RunOptions::default()).unwrap_err();
    assert!(e.to_string().starts_with("initial.p1 = 1e7"), "{e}");
}

/// The ranges table of `examples/sim/README.md` is the loader's: every `[plant]` row with
/// numeric bounds is what the error for a value far beyond them says.
#[test]
fn the_documented_plant_ranges_are_the_checked_ones() {
    let readme = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/sim/README.md"),
    )
    .unwrap();
    let table = readme.split("## Ranges").nth(1).expect("a Ranges section");
    let mut checked = 0;
    for row in table.lines().filter(|l| l.starts_with("| `")) {
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        let (keys, range) = (cells[1], cells[2]);
        let numeric =
            range.starts_with(['[', '(']) && range.ends_with([']', ')']) && !range.contains('`');
        if keys.starts_with("`[") || !numeric {
            continue;
        }
        for key in keys.split(", ").map(|k| k.trim_matches('`')) {
            let value = if key == "n_avg" { "100000" } else { "1e300" };
            let e = err(&with("plant", &format!("{key} = {value}")));
            assert!(
                e.starts_with(&format!("plant.{key} = "))
                    && e.contains(&format!("must lie in {range}")),
                "{key}: the README says {range}, the loader: {e}"
            );
            checked += 1;
        }
    }
    assert!(checked >= 35, "only {checked} keys checked");
}
