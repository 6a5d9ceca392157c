//! The figures of `fuzzyc plot` and `fuzzyc sim --svg`, checked on their SVG text: the
//! surface's colour bar has values and the output's name, every axis is labelled (with its
//! unit where the quantity has one), legends lie outside the plotting areas, references and
//! second signals are dashed, a reference several scenarios share is drawn once, the phase
//! plot marks start and end and cuts its lines at the border.
//!
//! The figures mark what they draw with `class` attributes (`plot-area`, `colour-bar`,
//! `legend`, `series`, `start`, `end`); these tests read those elements' coordinates.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Runs fuzzyc in `dir` and returns its stdout (the SVG), failing on a non-zero exit.
fn figure(args: &[&str], dir: &Path) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_fuzzyc"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// The opening tags `<tag …>` of `svg`.
fn tags<'a>(svg: &'a str, tag: &str) -> Vec<&'a str> {
    let open = format!("<{tag} ");
    svg.match_indices(&open)
        .map(|(i, _)| {
            let rest = &svg[i..];
            &rest[..rest.find('>').unwrap() + 1]
        })
        .collect()
}

fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let start = tag.find(&key)? + key.len();
    Some(&tag[start..start + tag[start..].find('"')?])
}

fn num(tag: &str, name: &str) -> f64 {
    attr(tag, name)
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no number {name} in {tag}"))
}

/// A pixel box: left, top, right, bottom.
#[derive(Clone, Copy, Debug)]
struct PixelBox {
    l: f64,
    t: f64,
    r: f64,
    b: f64,
}

impl PixelBox {
    /// Whether `p` lies in the box, allowing the half pixel the figures round to.
    fn holds(&self, (x, y): (f64, f64)) -> bool {
        x >= self.l - 0.51 && x <= self.r + 0.51 && y >= self.t - 0.51 && y <= self.b + 0.51
    }

    fn overlaps(&self, o: &PixelBox) -> bool {
        self.l < o.r && o.l < self.r && self.t < o.b && o.t < self.b
    }
}

/// The `<rect>`s of a class.
fn boxes(svg: &str, class: &str) -> Vec<PixelBox> {
    tags(svg, "rect")
        .into_iter()
        .filter(|t| attr(t, "class") == Some(class))
        .map(|t| {
            let (l, t_, w, h) = (num(t, "x"), num(t, "y"), num(t, "width"), num(t, "height"));
            PixelBox {
                l,
                t: t_,
                r: l + w,
                b: t_ + h,
            }
        })
        .collect()
}

/// Every `<text>`: its anchor pixel and its content.
fn texts(svg: &str) -> Vec<((f64, f64), String)> {
    svg.match_indices("<text ")
        .map(|(i, _)| {
            let rest = &svg[i..];
            let tag = &rest[..rest.find('>').unwrap() + 1];
            let body = &rest[tag.len()..rest.find("</text>").unwrap()];
            ((num(tag, "x"), num(tag, "y")), body.trim().to_owned())
        })
        .collect()
}

/// Every data series: its title (the legend's label) and its polylines' opening tags.
fn series(svg: &str) -> Vec<(String, Vec<&str>)> {
    let open = "<g class=\"series\"><title>";
    svg.match_indices(open)
        .map(|(i, _)| {
            let rest = &svg[i + open.len()..];
            let title = rest[..rest.find("</title>").unwrap()].to_owned();
            let group = &rest[..rest.find("</g>").unwrap()];
            (title, tags(group, "polyline"))
        })
        .collect()
}

fn points(polyline: &str) -> Vec<(f64, f64)> {
    attr(polyline, "points")
        .unwrap()
        .split_whitespace()
        .map(|p| {
            let (x, y) = p.split_once(',').unwrap();
            (x.parse().unwrap(), y.parse().unwrap())
        })
        .collect()
}

/// Each legend lies outside every plotting area, every series point inside one, and every
/// label of `labels` is written inside a legend.
fn assert_legends_clear_of_data(svg: &str, labels: &[&str]) {
    let areas = boxes(svg, "plot-area");
    let legends = boxes(svg, "legend");
    assert!(
        !areas.is_empty() && !legends.is_empty(),
        "{areas:?} {legends:?}"
    );
    for legend in &legends {
        for area in &areas {
            assert!(!legend.overlaps(area), "legend {legend:?} over {area:?}");
        }
    }
    for (title, lines) in series(svg) {
        for line in lines {
            for p in points(line) {
                assert!(
                    areas.iter().any(|a| a.holds(p)),
                    "{title}: {p:?} outside {areas:?}"
                );
            }
        }
    }
    let texts = texts(svg);
    for label in labels {
        let placed = texts
            .iter()
            .filter(|(_, t)| t == label)
            .any(|(p, _)| legends.iter().any(|l| l.holds(*p)));
        assert!(placed, "legend label {label} not inside a legend");
    }
}

#[test]
fn surface_has_a_colour_bar_with_values_and_the_output_name() {
    let fcl = root().join("rules/drive.fcl");
    let svg = figure(
        &["plot", fcl.to_str().unwrap(), "--surface"],
        &std::env::temp_dir(),
    );
    let [map] = boxes(&svg, "plot-area")[..] else {
        panic!("one plotting area")
    };
    let [bar] = boxes(&svg, "colour-bar")[..] else {
        panic!("one colour bar")
    };
    assert!(bar.l > map.r, "the bar {bar:?} is right of the map {map:?}");
    assert!((bar.t - map.t).abs() <= 1.0 && (bar.b - map.b).abs() <= 1.0);
    // Tick values right of the bar, higher values higher up, spanning valve's RANGE -1 .. 1.
    let mut ticks: Vec<(f64, f64)> = texts(&svg)
        .into_iter()
        .filter(|((x, y), _)| *x >= bar.r && *y >= bar.t - 1.0 && *y <= bar.b + 1.0)
        .filter_map(|((_, y), t)| t.parse::<f64>().ok().map(|v| (y, v)))
        .collect();
    ticks.sort_by(|a, b| a.0.total_cmp(&b.0));
    assert!(ticks.len() >= 3, "{ticks:?}");
    assert!(ticks.windows(2).all(|w| w[0].1 > w[1].1), "{ticks:?}");
    assert_eq!((ticks[0].1, ticks[ticks.len() - 1].1), (1.0, -1.0));
    assert!(
        texts(&svg)
            .iter()
            .any(|((x, _), t)| t == "valve" && *x > bar.r),
        "the output's name labels the bar"
    );
    for axis in ["error", "derror"] {
        assert!(texts(&svg).iter().any(|(_, t)| t == axis), "axis {axis}");
    }
}

#[test]
fn terms_label_every_axis_and_keep_the_legend_off_the_curves() {
    let dir = std::env::temp_dir();
    let drive = root().join("rules/drive.fcl");
    let tipper = root().join("tests/conformance/jfuzzylogic/fcl/tipper.fcl");
    for (file, variables, terms) in [
        (
            &drive,
            &["error", "derror", "valve"][..],
            &["NL", "ZE", "PL"][..],
        ),
        (
            &tipper,
            &["service", "food", "tip"][..],
            &["poor", "excellent", "rancid", "delicious", "generous"][..],
        ),
    ] {
        let svg = figure(
            &[
                "plot",
                file.to_str().unwrap(),
                "--terms",
                "--semantics",
                "iec",
            ],
            &dir,
        );
        let texts = texts(&svg);
        for v in variables {
            // The x axis is labelled with the variable's name (FCL has no units).
            assert!(texts.iter().any(|(_, t)| t == v), "axis label {v}");
        }
        let mu = texts.iter().filter(|(_, t)| t.starts_with("μ")).count();
        assert_eq!(mu, variables.len(), "a μ axis per variable");
        assert_eq!(boxes(&svg, "plot-area").len(), variables.len());
        assert_legends_clear_of_data(&svg, terms);
    }
}

#[test]
fn sim_figure_dashes_references_and_second_signals_and_draws_a_shared_reference_once() {
    let dir = tempfile::tempdir().unwrap();
    let example = |name: &str| root().join("examples/sim").join(name);
    let (step, noisy) = (example("pid_step.toml"), example("pid_noisy.toml"));
    figure(
        &[
            "sim",
            step.to_str().unwrap(),
            noisy.to_str().unwrap(),
            "--svg",
            "sim.svg",
        ],
        dir.path(),
    );
    let svg = std::fs::read_to_string(dir.path().join("sim.svg")).unwrap();
    let all = series(&svg);
    let dashed = |lines: &[&str]| {
        !lines.is_empty() && lines.iter().all(|l| attr(l, "stroke-dasharray").is_some())
    };
    let stroke = |lines: &[&str]| attr(lines[0], "stroke").unwrap().to_owned();
    let refs: Vec<_> = all.iter().filter(|(t, _)| t.contains("x_ref")).collect();
    assert_eq!(refs.len(), 1, "one shared reference: {refs:?}");
    assert!(dashed(&refs[0].1), "x_ref is dashed");
    for run in ["pid_step", "pid_noisy"] {
        let find = |name: String| {
            all.iter()
                .find(|(t, _)| *t == name)
                .unwrap_or_else(|| panic!("series {name}"))
                .1
                .clone()
        };
        let (x, p1, p2) = (
            find(format!("{run} x")),
            find(format!("{run} p1")),
            find(format!("{run} p2")),
        );
        assert!(!dashed(&x) && !dashed(&p1) && dashed(&p2), "{run}");
        assert_ne!(
            stroke(&p1),
            stroke(&p2),
            "{run}: p2 is a shade apart from p1"
        );
        assert_ne!(stroke(&x), stroke(&refs[0].1));
    }
    let texts = texts(&svg);
    for label in ["x (mm)", "e (mm)", "p (bar abs)", "u (dimensionless, −1…1)"] {
        assert!(texts.iter().any(|(_, t)| t == label), "axis label {label}");
    }
    assert_eq!(texts.iter().filter(|(_, t)| t == "t (s)").count(), 4);
    let legends = boxes(&svg, "legend");
    let ref_labels = texts
        .iter()
        .filter(|(p, t)| t.contains("x_ref") && legends.iter().any(|l| l.holds(*p)))
        .count();
    assert_eq!(ref_labels, 1, "the reference is in the legend once");
    assert_legends_clear_of_data(
        &svg,
        &[
            "pid_step x",
            "pid_noisy x",
            "pid_step p2",
            "x_ref (all runs)",
        ],
    );

    // Distinct references are drawn once each, named by the scenarios that follow them.
    let short = |x_ref: &str, label: &str| {
        format!(
            "[initial]\nx = 0.1\np1 = 4e5\np2 = 4e5\n[reference]\nx_ref = {x_ref}\n[run]\n\
             duration = 0.02\nlabel = \"{label}\"\n"
        )
    };
    std::fs::write(dir.path().join("a.toml"), short("0.3", "a")).unwrap();
    std::fs::write(dir.path().join("b.toml"), short("0.2", "b")).unwrap();
    std::fs::write(dir.path().join("c.toml"), short("0.3", "c")).unwrap();
    // The same reference seen at a 15 ms period instead of 1 ms is still the same.
    std::fs::write(
        dir.path().join("d.toml"),
        format!("[plant]\nTs = 0.015\n{}", short("0.3", "d")),
    )
    .unwrap();
    figure(
        &["sim", "a.toml", "b.toml", "c.toml", "--svg", "abc.svg"],
        dir.path(),
    );
    let svg = std::fs::read_to_string(dir.path().join("abc.svg")).unwrap();
    let refs: Vec<String> = series(&svg)
        .into_iter()
        .filter(|(t, _)| t.contains("x_ref"))
        .map(|(t, _)| t)
        .collect();
    assert_eq!(refs, ["a, c x_ref", "b x_ref"]);
    figure(
        &[
            "sim", "a.toml", "b.toml", "c.toml", "d.toml", "--svg", "abcd.svg",
        ],
        dir.path(),
    );
    let svg = std::fs::read_to_string(dir.path().join("abcd.svg")).unwrap();
    let refs: Vec<String> = series(&svg)
        .into_iter()
        .filter(|(t, _)| t.contains("x_ref"))
        .map(|(t, _)| t)
        .collect();
    assert_eq!(refs, ["a +2 more x_ref", "b x_ref"]);
}

#[test]
fn phase_plot_marks_start_and_end_and_cuts_lines_at_the_border() {
    let dir = tempfile::tempdir().unwrap();
    // The run starts 0.1 m from its reference, far outside the regulator's universe, and
    // comes in: the line must be cut where it enters, not drawn along the border.
    let scenario = "[initial]\nx = 0.1\np1 = 4e5\np2 = 4e5\n[controller]\nkind = \"hybrid\"\n\
                    [reference]\nx_ref = 0.2\n[run]\nduration = 0.3\n";
    std::fs::write(dir.path().join("s.toml"), scenario).unwrap();
    std::fs::write(
        dir.path().join("t.toml"),
        scenario.replace("[run]", "[run]\nlabel = \"second\""),
    )
    .unwrap();
    for (files, runs) in [(&["s.toml"][..], 1), (&["s.toml", "t.toml"][..], 2)] {
        let svg = figure(&[&["plot", "--phase"][..], files].concat(), dir.path());
        let [area] = boxes(&svg, "plot-area")[..] else {
            panic!("one plotting area")
        };
        let starts: Vec<(f64, f64)> = tags(&svg, "circle")
            .into_iter()
            .filter(|t| attr(t, "class") == Some("start"))
            .map(|t| (num(t, "cx"), num(t, "cy")))
            .collect();
        let ends = boxes(&svg, "end");
        assert_eq!((starts.len(), ends.len()), (runs, runs));
        for p in starts
            .iter()
            .copied()
            .chain(ends.iter().map(|e| ((e.l + e.r) / 2.0, (e.t + e.b) / 2.0)))
        {
            assert!(area.holds(p), "marker {p:?} outside {area:?}");
        }
        let on_edge = |(x, y): (f64, f64)| {
            [
                (x - area.l).abs() < 0.6,
                (x - area.r).abs() < 0.6,
                (y - area.t).abs() < 0.6,
                (y - area.b).abs() < 0.6,
            ]
        };
        let lines = series(&svg);
        assert_eq!(lines.len(), runs);
        for (title, polylines) in lines {
            assert!(!polylines.is_empty(), "{title} is drawn");
            for line in polylines {
                let pts = points(line);
                for pair in pts.windows(2) {
                    let (a, b) = (on_edge(pair[0]), on_edge(pair[1]));
                    let along = (0..4).any(|k| a[k] && b[k]);
                    let long = (pair[0].0 - pair[1].0).hypot(pair[0].1 - pair[1].1) > 1.0;
                    assert!(!(along && long), "{title}: {pair:?} runs along the border");
                }
            }
        }
        assert_legends_clear_of_data(&svg, &["start (or entry)", "end (or exit)"]);
    }
}

/// The phase plot's axes say the scales the law normalised the regulator's inputs by (the
/// trace records them): the valve near field's for a hybrid with `near = "force"` whose
/// control period is too long for the force near field, both in turn when the force near
/// field runs out of patience, and in an overlay which run used which.
#[test]
fn phase_plot_axes_follow_the_scales_the_law_used() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = |plant: &str, controller: &str, label: &str| {
        format!(
            "[plant]\n{plant}[initial]\nx = 0.1\np1 = 4e5\np2 = 4e5\n[controller]\nkind = \"hybrid\"\n\
             near = \"force\"\n{controller}[reference]\nx_ref = 0.2\n[run]\nduration = 0.3\n\
             label = \"{label}\"\n"
        )
    };
    let files = [
        ("force.toml", scenario("", "", "force")),
        ("slow.toml", scenario("Ts = 3e-3\n", "", "slow")),
        (
            "impatient.toml",
            scenario("", "force_patience = 0.01\n", "impatient"),
        ),
    ];
    for (name, text) in &files {
        std::fs::write(dir.path().join(name), text).unwrap();
    }
    // The axis titles, sorted (`derror` before `error`).
    let labels = |files: &[&str]| -> Vec<String> {
        let args = [&["plot", "--phase"][..], files].concat();
        let mut l: Vec<String> = texts(&figure(&args, dir.path()))
            .into_iter()
            .map(|(_, t)| t)
            .filter(|t| t.contains("(1 = "))
            .collect();
        l.sort();
        l
    };
    // The defaults: e_scale 0.03 m, de_scale 0.16 m/s; force_e_scale 0.021875 m,
    // force_de_scale 0.875 m/s.
    assert_eq!(
        labels(&["force.toml"]),
        ["derror (1 = 0.875 m/s)", "error (1 = 0.021875 m)"]
    );
    assert_eq!(
        labels(&["slow.toml"]),
        ["derror (1 = 0.16 m/s)", "error (1 = 0.03 m)"]
    );
    let impatient = labels(&["impatient.toml"]);
    assert_eq!(impatient.len(), 2, "{impatient:?}");
    for (label, (force, valve)) in impatient
        .iter()
        .zip([("0.875 m/s", "0.16 m/s"), ("0.021875 m", "0.03 m")])
    {
        let (first, then) = label
            .split_once("; ")
            .unwrap_or_else(|| panic!("{label}: one scale"));
        assert!(first.ends_with(&format!("(1 = {force}")), "{label}");
        assert!(then.starts_with(&format!("1 = {valve} from ")), "{label}");
        assert!(then.ends_with(" s)"), "{label}");
    }
    assert_eq!(
        labels(&["force.toml", "slow.toml"]),
        [
            "derror (1 = 0.875 m/s in force; 1 = 0.16 m/s in slow)",
            "error (1 = 0.021875 m in force; 1 = 0.03 m in slow)"
        ]
    );
}
