//! SVG figure of one or more runs (plotters' SVG backend, no system libraries): position and
//! reference, error, valve command and chamber pressures against time; several traces are
//! overlaid, which is how controllers are compared.
//!
//! Each panel has its legend in a margin to the right of its plotting area, so the legend never
//! covers a line. A reference is dashed and a second signal (p2) short-dashed, in a darker
//! shade of its partner's colour, so both stay legible where they lie on top of each other.
//! Scenarios that follow the same reference share one reference line and one legend entry.

pub mod envelope;
pub mod figure;

use super::run::{Sample, Trace};
use figure::{Dash, Frame, Key, Legend, Overlay, Stroke, darker};
use plotters::coord::Shift;
use plotters::prelude::*;

/// The line colours of every overlaid figure (`fuzzyc sim --svg` and `fuzzyc plot`), in order.
pub const PALETTE: [RGBColor; 9] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
    RGBColor(127, 127, 127),
];

/// The colour of a reference that several scenarios share (it belongs to none of them).
const SHARED_REFERENCE: RGBColor = RGBColor(40, 40, 40);

/// Half-range of the error axis, mm.
const ERROR_ZOOM_MM: f64 = 10.0;

/// Width of the plotting column (axes and plotting area), pixels; the legends come on top.
const PLOT_WIDTH: u32 = 1000;
/// Height of one panel when its legend fits, pixels.
const PANEL_HEIGHT: u32 = 325;

/// A plotting failure (only possible with degenerate data; reported, never panicked).
#[derive(Debug, thiserror::Error)]
#[error("cannot draw the figure: {0}")]
pub struct PlotError(String);

fn err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError(e.to_string())
}

struct Series {
    label: String,
    stroke: Stroke,
    points: Vec<(f64, f64)>,
}

fn series(tr: &Trace, label: String, stroke: Stroke, f: impl Fn(&Sample) -> f64) -> Series {
    Series {
        label,
        stroke,
        points: tr.samples.iter().map(|s| (s.t, f(s))).collect(),
    }
}

/// One panel of the figure: its lines and how its y axis is labelled and ranged.
struct Panel {
    title: String,
    /// The y axis' quantity and unit.
    y_label: &'static str,
    /// A fixed y range; `None`: the data's range with a 5 % margin.
    y_range: Option<(f64, f64)>,
    data: Vec<Series>,
}

impl Panel {
    fn legend(&self) -> Legend {
        let mut legend = Legend::default();
        for s in &self.data {
            legend.add(s.label.clone(), Key::Line(s.stroke));
        }
        legend
    }

    fn y_range(&self) -> (f64, f64) {
        if let Some(r) = self.y_range {
            return r;
        }
        let (mut lo, mut hi) = self
            .data
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1))
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        if !(lo.is_finite() && hi.is_finite()) {
            (lo, hi) = (0.0, 1.0);
        }
        let pad = ((hi - lo) * 0.05).max(1e-9 * hi.abs().max(1.0));
        (lo - pad, hi + pad)
    }

    /// Draws the panel into `area`: the chart in its left `PLOT_WIDTH` pixels, the legend in
    /// the margin right of it.
    fn draw(
        &self,
        area: &DrawingArea<SVGBackend<'_>, Shift>,
        t_max: f64,
        overlay: &mut Overlay,
    ) -> Result<(), PlotError> {
        let (plot_area, legend_area) = area.split_horizontally(PLOT_WIDTH);
        let (lo, hi) = self.y_range();
        let mut chart = ChartBuilder::on(&plot_area)
            .caption(&self.title, ("sans-serif", 18))
            .margin(8)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..t_max, lo..hi)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .y_desc(self.y_label)
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(err)?;
        let frame = Frame::of(&chart, (0.0, t_max), (lo, hi));
        overlay.plot_area(&frame);
        for s in &self.data {
            overlay.line(&frame, &s.label, s.stroke, &s.points);
        }
        self.legend()
            .draw(&legend_area, frame.pixel_box().1, overlay)
    }
}

/// A reference as the instants its value changes at: (time, value) at the first sample and at
/// every sample where the value differs from the previous one.
fn reference_steps(tr: &Trace) -> Vec<(f64, f64)> {
    let mut steps: Vec<(f64, f64)> = Vec::new();
    for s in &tr.samples {
        if steps.last().is_none_or(|&(_, v)| v != s.x_ref) {
            steps.push((s.t, s.x_ref));
        }
    }
    steps
}

/// The longest interval between two samples of a trace, s.
fn sample_period(tr: &Trace) -> f64 {
    tr.samples
        .windows(2)
        .map(|w| w[1].t - w[0].t)
        .fold(0.0, f64::max)
}

/// The traces grouped by reference, in order of first appearance, each group the indices of
/// the traces that follow it. Two traces follow the same reference when it takes the same
/// values in the same order, each change and the end of the run at the same time up to the
/// longer of the two sample periods (scenarios sampled at different periods see a step at
/// slightly different instants).
fn references(traces: &[Trace]) -> Vec<Vec<usize>> {
    let steps: Vec<_> = traces.iter().map(reference_steps).collect();
    let periods: Vec<_> = traces.iter().map(sample_period).collect();
    let end = |i: usize| traces[i].samples.last().map_or(0.0, |s| s.t);
    let same = |i: usize, j: usize| {
        let tolerance = periods[i].max(periods[j]);
        steps[i].len() == steps[j].len()
            && (end(i) - end(j)).abs() <= tolerance
            && steps[i]
                .iter()
                .zip(&steps[j])
                .all(|(a, b)| a.1 == b.1 && (a.0 - b.0).abs() <= tolerance)
    };
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for i in 0..traces.len() {
        match groups.iter_mut().find(|g| same(g[0], i)) {
            Some(g) => g.push(i),
            None => groups.push(vec![i]),
        }
    }
    groups
}

/// The legend label of a reference followed by the traces `group`: their labels, the first
/// and a count beyond two (a legend line, not a list).
fn reference_label(traces: &[Trace], group: &[usize]) -> String {
    let names: Vec<&str> = group.iter().map(|&i| traces[i].label.as_str()).collect();
    match names.as_slice() {
        [first, _, _, ..] => format!("{first} +{} more x_ref", names.len() - 1),
        _ => format!("{} x_ref", names.join(", ")),
    }
}

/// Renders the traces into one SVG document.
pub fn svg(traces: &[Trace]) -> Result<String, PlotError> {
    let t_max = traces
        .iter()
        .filter_map(|t| t.samples.last().map(|s| s.t))
        .filter(|t| t.is_finite())
        .fold(0.0, f64::max)
        .max(1e-6);
    let color = |i: usize| PALETTE[i % PALETTE.len()];

    let mut pos = Vec::new();
    for (i, tr) in traces.iter().enumerate() {
        pos.push(series(
            tr,
            format!("{} x", tr.label),
            Stroke::solid(color(i), 2.0),
            |s| s.x * 1e3,
        ));
    }
    // The references come last, so they are drawn over the positions that track them.
    let groups = references(traces);
    for group in &groups {
        let first = group[0];
        let (label, stroke_color) = if group.len() > 1 && groups.len() == 1 {
            ("x_ref (all runs)".to_owned(), SHARED_REFERENCE)
        } else {
            (reference_label(traces, group), darker(color(first)))
        };
        pos.push(series(
            &traces[first],
            label,
            Stroke::dashed(stroke_color, 2.0, Dash::Dashed),
            |s| s.x_ref * 1e3,
        ));
    }

    // The error near the set point is what tells controllers apart, so its axis is limited to
    // ±ERROR_ZOOM_MM; larger errors leave the plotting area (the line is cut at its border).
    let e_max = traces
        .iter()
        .flat_map(|t| t.samples.iter().map(|s| (s.x_ref - s.x).abs() * 1e3))
        .fold(0.0, f64::max);
    let zoom = e_max > ERROR_ZOOM_MM;
    let error = Panel {
        title: if zoom {
            format!("Error x_ref − x (axis limited to ±{ERROR_ZOOM_MM} mm)")
        } else {
            "Error x_ref − x".to_owned()
        },
        y_label: "e (mm)",
        y_range: zoom.then_some((-ERROR_ZOOM_MM, ERROR_ZOOM_MM)),
        data: traces
            .iter()
            .enumerate()
            .map(|(i, tr)| {
                series(tr, tr.label.clone(), Stroke::solid(color(i), 2.0), |s| {
                    (s.x_ref - s.x) * 1e3
                })
            })
            .collect(),
    };

    let command = Panel {
        title: "Valve command".to_owned(),
        y_label: "u (dimensionless, −1…1)",
        y_range: None,
        data: traces
            .iter()
            .enumerate()
            .map(|(i, tr)| series(tr, tr.label.clone(), Stroke::solid(color(i), 1.0), |s| s.u))
            .collect(),
    };

    let mut p = Vec::new();
    for (i, tr) in traces.iter().enumerate() {
        p.push(series(
            tr,
            format!("{} p1", tr.label),
            Stroke::solid(color(i), 2.0),
            |s| s.p1 / 1e5,
        ));
        p.push(series(
            tr,
            format!("{} p2", tr.label),
            Stroke::dashed(darker(color(i)), 2.0, Dash::ShortDashed),
            |s| s.p2 / 1e5,
        ));
    }

    let panels = [
        Panel {
            title: "Position and reference".to_owned(),
            y_label: "x (mm)",
            y_range: None,
            data: pos,
        },
        error,
        command,
        Panel {
            title: "Chamber pressures".to_owned(),
            y_label: "p (bar abs)",
            y_range: None,
            data: p,
        },
    ];
    let legend_width = panels.iter().map(|p| p.legend().width()).max().unwrap_or(0);
    // A panel grows when its legend is taller than the panel (many scenarios).
    let panel_height = panels
        .iter()
        .map(|p| p.legend().height().saturating_add(80))
        .fold(PANEL_HEIGHT, u32::max);
    let size = (
        PLOT_WIDTH + legend_width,
        panel_height.saturating_mul(panels.len() as u32),
    );
    let mut out = String::new();
    let mut overlay = Overlay::default();
    {
        let root = SVGBackend::with_string(&mut out, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let areas = root.split_evenly((panels.len(), 1));
        for (panel, area) in panels.iter().zip(&areas) {
            panel.draw(area, t_max, &mut overlay)?;
        }
        root.present().map_err(err)?;
    }
    overlay.write_into(&mut out)?;
    Ok(out)
}
