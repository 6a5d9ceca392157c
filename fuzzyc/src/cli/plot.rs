//! `fuzzyc plot FILE.fcl --terms | --surface [--svg OUT]` and
//! `fuzzyc plot SCENARIO.toml… --phase [--svg OUT]`: design figures as SVG.
//!
//! `--terms`: the membership functions of every variable. `--surface`: the control surface of
//! a 2-input block (first output) as a heat map, with the rule grid (the peaks of the terms).
//! `--phase`: simulated `fuzzy`/`hybrid` runs in the regulator's phase plane (normalised
//! error vs error rate, as the law computed them: the trace's `regulator` inputs), over the
//! same rule grid; several
//! scenarios are overlaid (they must share the regulator's scales, so the axes mean the same).

use super::eval::{SemanticsArg, pick_block, resolution_arg};
use super::outputs::Outputs;
use super::{DialectArg, FAILURE, FormatArg, JsonTo, SUCCESS, error_line, exit, load, report};
use fuzzyc::diag::Diagnostic;
use fuzzyc::drive::{self, DriveParams};
use fuzzyc::front::{self, FrontOptions};
use fuzzyc::interp::{Engine, EngineOptions, estimated_universe, membership};
use fuzzyc::ir::{FunctionBlock, Handle, Semantics, VarKind, Variable};
use fuzzyc::sim::plot::PALETTE;
use fuzzyc::sim::plot::figure::{
    Chart, Frame, Key, Legend, Marker, Overlay, Stroke, clip_polyline,
};
use fuzzyc::sim::{self, RunOptions, Scenario};
use plotters::prelude::*;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `fuzzyc plot`.
#[derive(Debug, clap::Args)]
#[command(group(clap::ArgGroup::new("what").required(true).args(["terms", "surface", "phase"])))]
pub struct Args {
    /// An FCL file (`--terms`, `--surface`) or scenario files (`--phase`, overlaid).
    #[arg(value_name = "FILE", required = true, num_args = 1..)]
    pub files: Vec<PathBuf>,
    /// Membership functions of every variable.
    #[arg(long)]
    pub terms: bool,
    /// Control surface of a 2-input block, with the rule grid.
    #[arg(long)]
    pub surface: bool,
    /// Phase plane of simulated `fuzzy`/`hybrid` runs (the files are scenarios).
    #[arg(long)]
    pub phase: bool,
    /// Write the SVG here instead of stdout.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
    /// The FUNCTION_BLOCK to plot (`--terms`, `--surface`; required when the file has several).
    #[arg(long)]
    pub block: Option<String>,
    /// Read the FCL file as this dialect instead of detecting it.
    #[arg(long, value_enum)]
    pub dialect: Option<DialectArg>,
    /// Semantics profile of `--terms` and `--surface` (default: the dialect's peer, as `eval`).
    #[arg(long, value_enum)]
    pub semantics: Option<SemanticsArg>,
    /// Samples of the output universe for integral defuzzifiers of `--surface` (overrides
    /// OPTION RESOLUTION; 2 to 10000000).
    #[arg(long, value_name = "N", value_parser = resolution_arg)]
    pub resolution: Option<u32>,
}

/// Why an FCL figure is not drawn.
enum Failure {
    /// Print this line.
    Message(String),
    /// Already reported as diagnostics.
    Reported,
}

impl From<String> for Failure {
    fn from(m: String) -> Self {
        Failure::Message(m)
    }
}

/// Runs `fuzzyc plot`.
pub fn run(args: &Args) -> ExitCode {
    let result = if args.phase {
        phase(args).map_err(Failure::Message)
    } else {
        fcl_figure(args)
    };
    let svg = match result {
        Ok(svg) => svg,
        Err(Failure::Message(message)) => {
            error_line(&message);
            return exit(FAILURE);
        }
        Err(Failure::Reported) => return exit(FAILURE),
    };
    let mut outputs = Outputs::default();
    outputs.add("--svg", args.svg.as_deref(), svg);
    match outputs.commit() {
        Ok(()) => exit(SUCCESS),
        Err(e) => e.report(),
    }
}

/// `--terms` or `--surface` of one block of an FCL file, read as `eval` reads it: its
/// diagnostics rendered with their place, the block's own semantics profile unless
/// `--semantics` says otherwise.
fn fcl_figure(args: &Args) -> Result<String, Failure> {
    let [file] = args.files.as_slice() else {
        return Err(format!(
            "--terms and --surface take one FCL file, got {}",
            args.files.len()
        )
        .into());
    };
    let decoded = load(file)?.decoded;
    let source = decoded.source;
    let reported = |d: &[Diagnostic]| {
        report(&source, d, FormatArg::Text, JsonTo::Stderr);
        Failure::Reported
    };
    if let Some(e) = decoded.error {
        return Err(reported(&[e]));
    }
    let options = FrontOptions {
        dialect: args.dialect.map(Into::into),
    };
    let checked = front::compile(&source, &options).map_err(|d| reported(&d))?;
    report(
        &source,
        &checked.reported(),
        FormatArg::Text,
        JsonTo::Stderr,
    );
    let module = checked.module;
    let (index, block) = pick_block(&module, args.block.as_deref())?;
    let semantics = args
        .semantics
        .map(Semantics::from)
        .unwrap_or_else(|| module.dialect.into());
    if args.terms {
        return Ok(terms(block, semantics)?);
    }
    check_surface(block)?;
    let engine_options = EngineOptions {
        semantics,
        resolution: args.resolution,
    };
    let engine = Engine::new(block, &engine_options).map_err(|errs| {
        let spans = module.spans.get(index);
        let d: Vec<Diagnostic> = errs.iter().map(|e| e.to_diagnostic(spans)).collect();
        reported(&d)
    })?;
    Ok(surface(block, engine, semantics)?)
}

fn err<E: std::fmt::Display>(e: E) -> String {
    format!("cannot draw the figure: {e}")
}

/// The `var`-th variable of `block` (an index below `block.variables.len()`, which the arena's
/// `u32` handles hold).
fn variable(block: &FunctionBlock, var: usize) -> &Variable {
    &block.variables[Handle::new(var as u32)]
}

/// Samples of each membership curve: a figure costs the same per term whatever the file says.
const CURVE_SAMPLES: u32 = 400;

/// The universe of a variable: its RANGE, else the hull jFuzzyLogic estimates from its terms,
/// else (−1, 1). The front end rejects a RANGE whose width is not finite in f64, so the
/// sampling steps are finite.
fn universe(block: &FunctionBlock, var: usize) -> (f64, f64) {
    let v = variable(block, var);
    match v.range {
        Some(r) if r.max > r.min => (r.min, r.max),
        _ => {
            let (lo, hi) = estimated_universe(block, v);
            if lo.is_finite() && hi.is_finite() && (hi - lo).is_finite() && hi > lo {
                (lo, hi)
            } else {
                (-1.0, 1.0)
            }
        }
    }
}

/// The sampled membership functions of variable `var`, evaluated under `semantics` with every
/// other variable at 0 (`values`, one per variable).
fn mu_curves(
    block: &FunctionBlock,
    var: usize,
    values: &[f64],
    semantics: Semantics,
) -> Vec<(String, Vec<(f64, f64)>)> {
    let (lo, hi) = universe(block, var);
    let v = variable(block, var);
    v.terms
        .iter()
        .map(|&h| {
            let t = &block.terms[h];
            let pts = (0..=CURVE_SAMPLES)
                .map(|i| {
                    let x = lo + (hi - lo) * (f64::from(i) / f64::from(CURVE_SAMPLES));
                    let m = membership(&t.shape, x, values, var, semantics) * t.height;
                    (x, if m.is_finite() { m } else { 0.0 })
                })
                .collect();
            (t.name.clone(), pts)
        })
        .collect()
}

/// The x of each term's peak (first maximum of the sampled curve): the rule grid.
fn peaks(block: &FunctionBlock, var: usize, semantics: Semantics) -> Vec<f64> {
    let values = vec![0.0; block.variables.len()];
    mu_curves(block, var, &values, semantics)
        .iter()
        .map(|(_, pts)| {
            pts.iter()
                .fold(
                    (f64::NAN, -1.0),
                    |(bx, bm), &(x, m)| {
                        if m > bm { (x, m) } else { (bx, bm) }
                    },
                )
                .0
        })
        .collect()
}

/// Width of a terms or surface chart (axes and plotting area), pixels; legends and the colour
/// bar come on top.
const CHART_WIDTH: u32 = 760;
/// Height of one variable's panel of `--terms` when its legend fits, pixels.
const TERMS_PANEL_HEIGHT: u32 = 260;

/// `--terms`: one panel per variable, its terms' membership functions over its universe
/// (x labelled with the variable's name: FCL gives no unit), the legend in a margin right of
/// the plotting area.
fn terms(block: &FunctionBlock, semantics: Semantics) -> Result<String, String> {
    let n = block.variables.len();
    if n == 0 {
        return Err(format!("block `{}` has no variables to plot", block.name));
    }
    let values = vec![0.0; n];
    let panels: Vec<_> = (0..n)
        .map(|var| {
            let curves = mu_curves(block, var, &values, semantics);
            let mut legend = Legend::default();
            let strokes: Vec<Stroke> = (0..curves.len())
                .map(|k| Stroke::solid(PALETTE[k % PALETTE.len()], 2.0))
                .collect();
            for ((name, _), stroke) in curves.iter().zip(&strokes) {
                legend.add(name.clone(), Key::Line(*stroke));
            }
            (var, curves, strokes, legend)
        })
        .collect();
    let legend_width = panels.iter().map(|p| p.3.width()).max().unwrap_or(0);
    let panel_height = panels
        .iter()
        .map(|p| p.3.height().saturating_add(80))
        .fold(TERMS_PANEL_HEIGHT, u32::max);
    let height = u32::try_from(n)
        .ok()
        .and_then(|n| n.checked_mul(panel_height))
        .filter(|&h| h <= 1_000_000)
        .ok_or_else(|| format!("block `{}` has too many variables to plot", block.name))?;
    let mut svg = String::new();
    let mut overlay = Overlay::default();
    {
        let root = SVGBackend::with_string(&mut svg, (CHART_WIDTH + legend_width, height))
            .into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let areas = root.split_evenly((n, 1));
        for ((var, curves, strokes, legend), area) in panels.iter().zip(&areas) {
            let (plot_area, legend_area) = area.split_horizontally(CHART_WIDTH);
            let v = variable(block, *var);
            let (lo, hi) = universe(block, *var);
            let kind = if v.kind == VarKind::Input {
                "input"
            } else {
                "output"
            };
            let mut chart = ChartBuilder::on(&plot_area)
                .caption(format!("{} ({kind})", v.name), ("sans-serif", 18))
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(50)
                .build_cartesian_2d(lo..hi, 0.0..1.05)
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc(v.name.as_str())
                .y_desc("μ (membership degree)")
                .light_line_style(RGBColor(235, 235, 235))
                .draw()
                .map_err(err)?;
            let frame = Frame::of(&chart, (lo, hi), (0.0, 1.05));
            overlay.plot_area(&frame);
            for ((name, pts), stroke) in curves.iter().zip(strokes) {
                overlay.line(&frame, name, *stroke, pts);
            }
            legend
                .draw(&legend_area, frame.pixel_box().1, &mut overlay)
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    overlay.write_into(&mut svg).map_err(err)?;
    Ok(svg)
}

/// Blue (−1) → white (0) → red (+1).
fn heat(u: f64, lo: f64, hi: f64) -> RGBColor {
    let mid = 0.5 * (lo + hi);
    let half = (0.5 * (hi - lo)).max(1e-300);
    let s = ((u - mid) / half).clamp(-1.0, 1.0);
    let f = |a: f64| (255.0 * (1.0 - a)).round() as u8;
    if s >= 0.0 {
        RGBColor(255, f(s), f(s))
    } else {
        RGBColor(f(-s), f(-s), 255)
    }
}

fn grid_lines(block: &FunctionBlock, semantics: Semantics) -> (Vec<f64>, Vec<f64>) {
    (peaks(block, 0, semantics), peaks(block, 1, semantics))
}

/// A surface is drawn over two inputs (the block's first two variables) for its first output.
fn check_surface(block: &FunctionBlock) -> Result<(), String> {
    let n_in = block.inputs().count();
    if n_in != 2 {
        return Err(format!(
            "plot --surface needs a block with exactly 2 inputs; `{}` has {n_in}",
            block.name
        ));
    }
    if block.outputs().count() == 0 {
        return Err(format!(
            "plot --surface needs a block with an output; `{}` has none",
            block.name
        ));
    }
    Ok(())
}

/// Width of the surface's colour bar column (bar, tick labels and the output's name), pixels.
const COLOUR_BAR_WIDTH: u32 = 150;
/// Steps of the colour bar (each a band of [`heat`] colour).
const COLOUR_BAR_STEPS: usize = 100;

/// `--surface`: the first output over the two inputs as a heat map, the rule grid over it and
/// a colour bar right of it, its ticks the output's values and its axis the output's name
/// (the heat map's colours are the bar's, over the output's universe).
fn surface(
    block: &FunctionBlock,
    mut engine: Engine,
    semantics: Semantics,
) -> Result<String, String> {
    let (x0, x1) = universe(block, 0);
    let (y0, y1) = universe(block, 1);
    let out_var = block.inputs().count();
    let (u0, u1) = universe(block, out_var);
    let names: Vec<String> = block
        .variables
        .iter()
        .map(|(_, v)| v.name.clone())
        .collect();
    const N: usize = 80;
    let mut out = vec![0.0; engine.output_names().len()];
    let mut cells = Vec::with_capacity(N * N);
    for i in 0..N {
        for j in 0..N {
            let x = x0 + (x1 - x0) * ((i as f64 + 0.5) / N as f64);
            let y = y0 + (y1 - y0) * ((j as f64 + 0.5) / N as f64);
            engine.evaluate(&[x, y], &mut out);
            cells.push((i, j, out[0]));
        }
    }
    let (gx, gy) = grid_lines(block, semantics);
    let mut svg = String::new();
    let mut overlay = Overlay::default();
    {
        let root = SVGBackend::with_string(&mut svg, (CHART_WIDTH + COLOUR_BAR_WIDTH, 700))
            .into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let (map_area, bar_area) = root.split_horizontally(CHART_WIDTH);
        let mut chart = ChartBuilder::on(&map_area)
            .caption(
                format!(
                    "{}: {} over ({}, {})",
                    block.name, names[out_var], names[0], names[1]
                ),
                ("sans-serif", 18),
            )
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(names[0].as_str())
            .y_desc(names[1].as_str())
            .draw()
            .map_err(err)?;
        let (dx, dy) = ((x1 - x0) / N as f64, (y1 - y0) / N as f64);
        chart
            .draw_series(cells.iter().map(|&(i, j, u)| {
                let (x, y) = (x0 + dx * i as f64, y0 + dy * j as f64);
                Rectangle::new([(x, y), (x + dx, y + dy)], heat(u, u0, u1).filled())
            }))
            .map_err(err)?;
        draw_grid(&mut chart, &gx, &gy, (x0, x1), (y0, y1))?;
        let frame = Frame::of(&chart, (x0, x1), (y0, y1));
        overlay.plot_area(&frame);
        colour_bar(&bar_area, &frame, &names[out_var], (u0, u1), &mut overlay)?;
        root.present().map_err(err)?;
    }
    overlay.write_into(&mut svg).map_err(err)?;
    Ok(svg)
}

/// The colour bar of the surface in `area`, as tall as the heat map's plotting area (`map`):
/// [`COLOUR_BAR_STEPS`] bands of the output's universe `(u0, u1)`, value ticks on its right
/// and the output's name along them.
fn colour_bar(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    map: &Frame,
    output: &str,
    (u0, u1): (f64, f64),
    overlay: &mut Overlay,
) -> Result<(), String> {
    let (_, top, _, bottom) = map.pixel_box();
    let (_, base_y) = area.get_base_pixel();
    let (_, area_height) = area.dim_in_pixel();
    let margin_top = (top - f64::from(base_y)).max(0.0).round() as u32;
    let margin_bottom = (f64::from(base_y) + f64::from(area_height) - bottom)
        .max(0.0)
        .round() as u32;
    let mut bar = ChartBuilder::on(area)
        .margin_top(margin_top)
        .margin_bottom(margin_bottom)
        .margin_left(20)
        .margin_right(30)
        .right_y_label_area_size(70)
        .build_cartesian_2d(0.0..1.0, u0..u1)
        .map_err(err)?;
    // Sizes in pixels: plotters scales its default text to the (narrow) area.
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(11)
        .y_label_style(("sans-serif", 12))
        .axis_desc_style(("sans-serif", 14))
        .y_desc(output)
        .draw()
        .map_err(err)?;
    let step = (u1 - u0) / COLOUR_BAR_STEPS as f64;
    bar.draw_series((0..COLOUR_BAR_STEPS).map(|k| {
        let lo = u0 + step * k as f64;
        Rectangle::new(
            [(0.0, lo), (1.0, lo + step)],
            heat(lo + 0.5 * step, u0, u1).filled(),
        )
    }))
    .map_err(err)?;
    overlay.colour_bar(&Frame::of(&bar, (0.0, 1.0), (u0, u1)));
    Ok(())
}

fn draw_grid(
    chart: &mut Chart<'_, '_>,
    gx: &[f64],
    gy: &[f64],
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Result<(), String> {
    let style = BLACK.mix(0.35).stroke_width(1);
    for &x in gx.iter().filter(|x| x.is_finite()) {
        chart
            .draw_series(std::iter::once(PathElement::new([(x, y0), (x, y1)], style)))
            .map_err(err)?;
    }
    for &y in gy.iter().filter(|y| y.is_finite()) {
        chart
            .draw_series(std::iter::once(PathElement::new([(x0, y), (x1, y)], style)))
            .map_err(err)?;
    }
    Ok(())
}

/// One scenario's run in the phase plane.
struct PhaseRun {
    label: String,
    kind: String,
    block: FunctionBlock,
    points: Vec<(f64, f64)>,
    /// The regulator's input scales (error, m; rate, m/s) as the law used them, and the time
    /// from which each held: a hybrid's force near field hands over to the valve near field.
    scales: Vec<(f64, [f64; 2])>,
}

fn phase_run(file: &std::path::Path) -> Result<PhaseRun, String> {
    let name = file.display();
    let scenario = Scenario::load(file).map_err(|e| e.in_file(file))?;
    let kind = scenario.controller.kind.clone();
    if kind != "fuzzy" && kind != "hybrid" {
        return Err(format!(
            "{name}: --phase needs a `fuzzy` or `hybrid` controller, found `{kind}`"
        ));
    }
    let params = DriveParams::of_table(&scenario.controller.params).map_err(|e| e.to_string())?;
    // The controller's loader checks the block: two inputs (error, rate) and an output.
    let (_, block) = drive::load_block(params.file.as_deref(), &scenario.base_dir)
        .map_err(|e| format!("{name}: {e}"))?;
    let mut controller = drive::registry()
        .build(&scenario)
        .map_err(|e| format!("{name}: {e}"))?;
    let trace = sim::run(&scenario, &mut controller, RunOptions::default())
        .map_err(|e| format!("{name}: {e}"))?;
    // The regulator's inputs as the law computed them (the trace records them), before the
    // regulator clamps them into the universe: the figure cuts what lies outside at the border
    // of the plotting area.
    let points = trace
        .samples
        .iter()
        .filter_map(|s| s.regulator.map(|[e, de]| (e, de)))
        .collect();
    let mut scales: Vec<(f64, [f64; 2])> = Vec::new();
    for s in trace.samples.iter().filter(|s| s.regulator.is_some()) {
        let Some(k) = s.regulator_scales else {
            return Err(format!(
                "{name}: the controller does not say its regulator's scales"
            ));
        };
        if scales.last().is_none_or(|(_, last)| *last != k) {
            scales.push((s.t, k));
        }
    }
    Ok(PhaseRun {
        label: scenario.label,
        kind,
        block,
        points,
        scales,
    })
}

/// An axis title: the variable and what 1 is (`axis` 0: the error, m; 1: the rate, m/s), for
/// each scale the law used: plain when every run used it from its start, else with the runs
/// (when several) and the time from which they did.
fn scale_desc(name: &str, runs: &[PhaseRun], axis: usize, unit: &str) -> String {
    let mut distinct: Vec<[f64; 2]> = Vec::new();
    for (_, k) in runs.iter().flat_map(|r| &r.scales) {
        if !distinct.contains(k) {
            distinct.push(*k);
        }
    }
    let parts: Vec<String> = distinct
        .iter()
        .map(|k| {
            // Each run that used `k`: its label, since when, and whether from its start.
            let users: Vec<(&str, f64, bool)> = runs
                .iter()
                .filter_map(|r| {
                    let i = r.scales.iter().position(|(_, s)| s == k)?;
                    Some((r.label.as_str(), r.scales[i].0, i == 0))
                })
                .collect();
            let mut text = format!("1 = {} {unit}", k[axis]);
            if users.len() < runs.len() || users.iter().any(|u| !u.2) {
                let whom: Vec<String> = users
                    .iter()
                    .map(|&(label, t, start)| {
                        let who = if runs.len() > 1 {
                            format!(" in {label}")
                        } else {
                            String::new()
                        };
                        let when = if start {
                            String::new()
                        } else {
                            format!(" from {} s", (t * 1e6).round() / 1e6)
                        };
                        format!("{who}{when}")
                    })
                    .collect();
                text.push_str(&whom.join(","));
            }
            text
        })
        .collect();
    if parts.is_empty() {
        return name.to_owned();
    }
    format!("{name} ({})", parts.join("; "))
}

fn phase(args: &Args) -> Result<String, String> {
    let runs = args
        .files
        .iter()
        .map(|f| phase_run(f))
        .collect::<Result<Vec<_>, _>>()?;
    let Some(first) = runs.first() else {
        return Err("--phase needs a scenario file".into());
    };
    let block = &first.block;
    let (x0, x1) = universe(block, 0);
    let (y0, y1) = universe(block, 1);
    let (gx, gy) = grid_lines(block, Semantics::Iec);
    let names: Vec<String> = block
        .variables
        .iter()
        .map(|(_, v)| v.name.clone())
        .collect();
    let caption = if runs.len() == 1 {
        format!(
            "{}: phase plane of the regulator ({})",
            first.label, first.kind
        )
    } else {
        format!("phase plane of the regulator, {} runs", runs.len())
    };
    let mut legend = Legend::default();
    for (i, run) in runs.iter().enumerate() {
        legend.add(
            run.label.clone(),
            Key::Line(Stroke::solid(PALETTE[i % PALETTE.len()], 1.5)),
        );
    }
    legend.add("start (or entry)", Key::Marker(Marker::Start, BLACK));
    legend.add("end (or exit)", Key::Marker(Marker::End, BLACK));
    let mut svg = String::new();
    let mut overlay = Overlay::default();
    {
        let root = SVGBackend::with_string(&mut svg, (CHART_WIDTH + legend.width(), 700))
            .into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let (plot_area, legend_area) = root.split_horizontally(CHART_WIDTH);
        let mut chart = ChartBuilder::on(&plot_area)
            .caption(caption, ("sans-serif", 18))
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(scale_desc(&names[0], &runs, 0, "m"))
            .y_desc(scale_desc(&names[1], &runs, 1, "m/s"))
            .draw()
            .map_err(err)?;
        draw_grid(&mut chart, &gx, &gy, (x0, x1), (y0, y1))?;
        let frame = Frame::of(&chart, (x0, x1), (y0, y1));
        overlay.plot_area(&frame);
        for (i, run) in runs.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            overlay.line(&frame, &run.label, Stroke::solid(color, 1.5), &run.points);
            // Where the trajectory starts and ends in the plotting area: its first and last
            // points, or where it first enters and last leaves the area when they lie outside.
            let parts = clip_polyline(&run.points, frame.x, frame.y);
            let first = parts.first().and_then(|p| p.first());
            let last = parts.last().and_then(|p| p.last());
            if let (Some(&first), Some(&last)) = (first, last) {
                overlay.marker(Marker::Start, frame.pixel(first), color);
                overlay.marker(Marker::End, frame.pixel(last), color);
            }
        }
        legend
            .draw(&legend_area, frame.pixel_box().1, &mut overlay)
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    overlay.write_into(&mut svg).map_err(err)?;
    Ok(svg)
}
