//! SVG figure of one or more runs (plotters' SVG backend, no system libraries): position and
//! reference, error, valve command and chamber pressures against time; several traces are
//! overlaid with a legend, which is how controllers are compared.

use super::run::{Sample, Trace};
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

/// Half-range of the error axis, mm.
const ERROR_ZOOM_MM: f64 = 10.0;

/// A plotting failure (only possible with degenerate data; reported, never panicked).
#[derive(Debug, thiserror::Error)]
#[error("cannot draw the figure: {0}")]
pub struct PlotError(String);

fn err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError(e.to_string())
}

struct Series {
    label: String,
    color: RGBColor,
    width: u32,
    points: Vec<(f64, f64)>,
}

fn series(
    tr: &Trace,
    label: String,
    color: RGBColor,
    width: u32,
    f: impl Fn(&Sample) -> f64,
) -> Series {
    Series {
        label,
        color,
        width,
        points: tr.samples.iter().map(|s| (s.t, f(s))).collect(),
    }
}

fn panel(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    title: &str,
    y_label: &str,
    t_max: f64,
    data: &[Series],
) -> Result<(), PlotError> {
    let (mut lo, mut hi) = data
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !(lo.is_finite() && hi.is_finite()) {
        (lo, hi) = (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9 * hi.abs().max(1.0));
    let (lo, hi) = (lo - pad, hi + pad);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(8)
        .x_label_area_size(30)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..t_max, lo..hi)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc(y_label)
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(err)?;
    for s in data {
        let color = s.color;
        let width = s.width;
        chart
            .draw_series(LineSeries::new(
                s.points.iter().copied(),
                color.stroke_width(width),
            ))
            .map_err(err)?
            .label(s.label.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(width))
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(err)?;
    Ok(())
}

fn light(c: RGBColor) -> RGBColor {
    let f = |v: u8| ((v as u16 + 2 * 255) / 3) as u8;
    RGBColor(f(c.0), f(c.1), f(c.2))
}

/// Renders the traces into one SVG document.
pub fn svg(traces: &[Trace]) -> Result<String, PlotError> {
    let t_max = traces
        .iter()
        .filter_map(|t| t.samples.last().map(|s| s.t))
        .fold(0.0, f64::max)
        .max(1e-6);
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (1000, 1300)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let panels = root.split_evenly((4, 1));
        let color = |i: usize| PALETTE[i % PALETTE.len()];

        let mut pos = Vec::new();
        for (i, tr) in traces.iter().enumerate() {
            pos.push(series(
                tr,
                format!("{} x_ref", tr.label),
                light(color(i)),
                2,
                |s| s.x_ref * 1e3,
            ));
            pos.push(series(tr, format!("{} x", tr.label), color(i), 2, |s| {
                s.x * 1e3
            }));
        }
        panel(&panels[0], "Position and reference", "x (mm)", t_max, &pos)?;

        // The error near the set point is what tells controllers apart, so its axis is
        // limited to ±ERROR_ZOOM_MM; larger errors run along the border.
        let e_max = traces
            .iter()
            .flat_map(|t| t.samples.iter().map(|s| (s.x_ref - s.x).abs() * 1e3))
            .fold(0.0, f64::max);
        let zoom = e_max > ERROR_ZOOM_MM;
        let e: Vec<_> = traces
            .iter()
            .enumerate()
            .map(|(i, tr)| {
                series(tr, tr.label.clone(), color(i), 2, |s| {
                    ((s.x_ref - s.x) * 1e3).clamp(-ERROR_ZOOM_MM, ERROR_ZOOM_MM)
                })
            })
            .collect();
        let title = if zoom {
            format!("Error x_ref − x (clipped to ±{ERROR_ZOOM_MM} mm)")
        } else {
            "Error x_ref − x".to_owned()
        };
        panel(&panels[1], &title, "e (mm)", t_max, &e)?;

        let u: Vec<_> = traces
            .iter()
            .enumerate()
            .map(|(i, tr)| series(tr, tr.label.clone(), color(i), 1, |s| s.u))
            .collect();
        panel(&panels[2], "Valve command", "u (−1…1)", t_max, &u)?;

        let mut p = Vec::new();
        for (i, tr) in traces.iter().enumerate() {
            p.push(series(tr, format!("{} p1", tr.label), color(i), 2, |s| {
                s.p1 / 1e5
            }));
            p.push(series(
                tr,
                format!("{} p2", tr.label),
                light(color(i)),
                2,
                |s| s.p2 / 1e5,
            ));
        }
        panel(&panels[3], "Chamber pressures", "p (bar abs)", t_max, &p)?;
        root.present().map_err(err)?;
    }
    Ok(out)
}
