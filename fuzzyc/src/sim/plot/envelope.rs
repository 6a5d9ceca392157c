//! The SVG summary of an envelope sweep (`fuzzyc sweep --envelope --svg`): per row of the
//! summary's two tables (the corners, the random sample's axis thirds) the share of runs that
//! meet the whole bar, one bar per group (backend), with the 98 % line of issue 15.

use super::{PALETTE, PlotError, err};
use plotters::prelude::*;

/// Width of one panel, pixels (label column included).
const PANEL_WIDTH: u32 = 700;
/// Width of the row labels, pixels.
const LABEL_WIDTH: i32 = 260;
/// Height of one row, pixels.
const ROW_HEIGHT: u32 = 20;
/// Space above and below the rows (caption, legend, x axis), pixels.
const CHROME: u32 = 120;

/// One panel: its title, row names and per row and group the share meeting the bar
/// (`None`: no runs).
pub type Panel = (String, Vec<String>, Vec<Vec<Option<f64>>>);

/// The figure of `panels` side by side, bars coloured by `groups`.
pub fn envelope_svg(panels: &[Panel], groups: &[String]) -> Result<String, PlotError> {
    let rows = panels.iter().map(|p| p.1.len()).max().unwrap_or(1).max(1);
    let size = (
        PANEL_WIDTH * panels.len().max(1) as u32,
        CHROME + ROW_HEIGHT * rows as u32,
    );
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let areas = root.split_evenly((1, panels.len().max(1)));
        for (p, ((title, names, shares), area)) in panels.iter().zip(&areas).enumerate() {
            let n = names.len().max(1) as f64;
            let height = ROW_HEIGHT as f64 * names.len().max(1) as f64;
            let mut chart = ChartBuilder::on(area)
                .caption(title, ("sans-serif", 16))
                .margin_top(10)
                .margin_right(20)
                .margin_left(LABEL_WIDTH as u32)
                .margin_bottom((size.1 as f64 - height - 10.0 - 30.0 - 45.0).max(0.0) as u32)
                .x_label_area_size(45)
                .build_cartesian_2d(0f64..100f64, 0f64..n)
                .map_err(err)?;
            chart
                .configure_mesh()
                .disable_y_mesh()
                .disable_y_axis()
                .x_desc("runs meeting the whole bar, %")
                .x_labels(11)
                .x_label_formatter(&|x| format!("{x:.0}"))
                .light_line_style(WHITE)
                .draw()
                .map_err(err)?;
            let g = groups.len().max(1) as f64;
            let band = 0.8 / g;
            for (i, row) in shares.iter().enumerate() {
                // Row 0 at the top.
                let top = n - i as f64 - 0.1;
                for (j, share) in row.iter().enumerate() {
                    if let Some(s) = share {
                        let y1 = top - j as f64 * band;
                        let colour = PALETTE[j % PALETTE.len()];
                        chart
                            .draw_series(std::iter::once(Rectangle::new(
                                [(0.0, y1 - band), (s * 100.0, y1)],
                                colour.filled(),
                            )))
                            .map_err(err)?;
                    }
                }
            }
            chart
                .draw_series(LineSeries::new(
                    [(98.0, 0.0), (98.0, n)],
                    ShapeStyle::from(&BLACK).stroke_width(1),
                ))
                .map_err(err)?;
            let x0 = PANEL_WIDTH as i32 * p as i32;
            for (i, name) in names.iter().enumerate() {
                let (_, y) = chart.backend_coord(&(0.0, n - i as f64 - 0.5));
                root.draw(&Text::new(
                    name.clone(),
                    (x0 + 8, y - 6),
                    ("sans-serif", 12).into_font(),
                ))
                .map_err(err)?;
            }
            if p == 0 {
                for (j, name) in groups.iter().enumerate() {
                    let x = LABEL_WIDTH + 120 * j as i32;
                    let y = size.1 as i32 - 22;
                    let colour = PALETTE[j % PALETTE.len()];
                    root.draw(&Rectangle::new([(x, y), (x + 14, y + 12)], colour.filled()))
                        .map_err(err)?;
                    root.draw(&Text::new(
                        name.clone(),
                        (x + 20, y),
                        ("sans-serif", 13).into_font(),
                    ))
                    .map_err(err)?;
                }
                root.draw(&Text::new(
                    "line: 98 %",
                    (LABEL_WIDTH + 120 * groups.len() as i32, size.1 as i32 - 22),
                    ("sans-serif", 13).into_font(),
                ))
                .map_err(err)?;
            }
        }
        root.present().map_err(err)?;
    }
    Ok(out)
}
