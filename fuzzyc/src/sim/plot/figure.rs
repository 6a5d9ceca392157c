//! Drawing pieces every figure shares (`fuzzyc sim --svg` and `fuzzyc plot`).
//!
//! plotters draws the axes, ticks and texts. The data lines, markers, the plotting area's frame
//! and the legend's frame and keys are written here as SVG elements ([`Overlay`]) appended to
//! plotters' document, because plotters' SVG backend cannot express two things a control
//! engineer needs: dash patterns (it has no `stroke-dasharray`; its dashed series are hundreds
//! of separate segments) and lines cut at the border of the plotting area (it moves a point
//! outside the area onto the border, which draws a false line along it). Appended elements are
//! drawn over plotters' grid, so data is never hidden by a mesh line; the legend lives in a
//! margin of its own ([`Legend`]), so nothing drawn later can cover it or be covered by it.
//!
//! Every element written here carries a `class` (`plot-area`, `series`, `legend`,
//! `legend-key`, `colour-bar`, `start`, `end`), which is how the figure tests find them.

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::fmt::Write as _;

/// A chart of two `f64` axes on the SVG backend, as every figure builds it.
pub type Chart<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// How a line is stroked: references and second signals are told apart from their partner by
/// the pattern, not only by a paler colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dash {
    /// An unbroken line: a measured or simulated signal.
    Solid,
    /// Long dashes: a reference.
    Dashed,
    /// Short dashes: a second signal of the same quantity (p2 next to p1).
    ShortDashed,
}

impl Dash {
    /// The `stroke-dasharray` value, in pixels.
    fn pattern(self) -> Option<&'static str> {
        match self {
            Dash::Solid => None,
            Dash::Dashed => Some("9 5"),
            Dash::ShortDashed => Some("3 3"),
        }
    }
}

/// Colour, width (pixels) and pattern of a line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stroke {
    /// Line colour.
    pub color: RGBColor,
    /// Line width, pixels.
    pub width: f64,
    /// Dash pattern.
    pub dash: Dash,
}

impl Stroke {
    /// An unbroken line.
    pub fn solid(color: RGBColor, width: f64) -> Self {
        Stroke {
            color,
            width,
            dash: Dash::Solid,
        }
    }

    /// A line with a dash pattern.
    pub fn dashed(color: RGBColor, width: f64, dash: Dash) -> Self {
        Stroke { color, width, dash }
    }

    fn attributes(&self) -> String {
        let mut a = format!(
            "fill=\"none\" stroke=\"{}\" stroke-width=\"{}\" stroke-linejoin=\"round\"",
            hex(self.color),
            self.width
        );
        if let Some(p) = self.dash.pattern() {
            let _ = write!(a, " stroke-dasharray=\"{p}\"");
        }
        a
    }
}

/// A darker shade of `c` (same hue): the partner of a signal drawn in `c`.
pub fn darker(c: RGBColor) -> RGBColor {
    let f = |v: u8| (f64::from(v) * 0.6).round() as u8;
    RGBColor(f(c.0), f(c.1), f(c.2))
}

fn hex(c: RGBColor) -> String {
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}

/// Escapes text for an SVG attribute or element.
fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The data box of a chart and where it lies in pixels, taken from plotters' own mapping so
/// that lines written here meet plotters' axes exactly.
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    /// The x range of the data (increasing).
    pub x: (f64, f64),
    /// The y range of the data (increasing).
    pub y: (f64, f64),
    /// Pixel of (x.0, y.0).
    origin: (f64, f64),
    /// Pixel of (x.1, y.1).
    corner: (f64, f64),
}

impl Frame {
    /// The frame of `chart`, built over `x` × `y` (both increasing).
    pub fn of(chart: &Chart<'_, '_>, x: (f64, f64), y: (f64, f64)) -> Self {
        let px = |p: (i32, i32)| (f64::from(p.0), f64::from(p.1));
        Frame {
            x,
            y,
            origin: px(chart.backend_coord(&(x.0, y.0))),
            corner: px(chart.backend_coord(&(x.1, y.1))),
        }
    }

    /// The pixel of a data point.
    pub fn pixel(&self, (x, y): (f64, f64)) -> (f64, f64) {
        let fx = (x - self.x.0) / (self.x.1 - self.x.0);
        let fy = (y - self.y.0) / (self.y.1 - self.y.0);
        (
            self.origin.0 + fx * (self.corner.0 - self.origin.0),
            self.origin.1 + fy * (self.corner.1 - self.origin.1),
        )
    }

    /// Left, top, right, bottom of the plotting area in pixels.
    pub fn pixel_box(&self) -> (f64, f64, f64, f64) {
        (
            self.origin.0.min(self.corner.0),
            self.origin.1.min(self.corner.1),
            self.origin.0.max(self.corner.0),
            self.origin.1.max(self.corner.1),
        )
    }
}

/// Cuts the segment `a`–`b` to the box `x` × `y` (Liang–Barsky); `None` when no part of it
/// lies in the box. An end inside the box is returned unchanged, so consecutive pieces join.
fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    x: (f64, f64),
    y: (f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    if !(dx.is_finite() && dy.is_finite()) {
        return None;
    }
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for (p, q) in [
        (-dx, a.0 - x.0),
        (dx, x.1 - a.0),
        (-dy, a.1 - y.0),
        (dy, y.1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    // A crossing is computed, so rounding may put it a hair outside: it belongs on the border.
    let at = |t: f64, end: (f64, f64)| {
        if t == 0.0 {
            a
        } else if t == 1.0 {
            end
        } else {
            (
                (a.0 + t * dx).clamp(x.0, x.1),
                (a.1 + t * dy).clamp(y.0, y.1),
            )
        }
    };
    Some((at(t0, b), at(t1, b)))
}

/// The parts of a polyline inside the box `x` × `y`: the line is split where it leaves the box
/// and resumes where it comes back, each crossing at the border, so nothing is drawn along
/// the border. A non-finite point ends the current part.
pub fn clip_polyline(points: &[(f64, f64)], x: (f64, f64), y: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let inside = |p: (f64, f64)| p.0 >= x.0 && p.0 <= x.1 && p.1 >= y.0 && p.1 <= y.1;
    let mut parts: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    if let [only] = points
        && inside(*only)
    {
        return vec![vec![*only]];
    }
    for pair in points.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        match clip_segment(a, b, x, y) {
            Some((p, q)) => {
                if current.last() != Some(&p) {
                    if !current.is_empty() {
                        parts.push(std::mem::take(&mut current));
                    }
                    current.push(p);
                }
                current.push(q);
                if q != b {
                    parts.push(std::mem::take(&mut current));
                }
            }
            None => {
                if !current.is_empty() {
                    parts.push(std::mem::take(&mut current));
                }
            }
        }
    }
    if !current.is_empty() {
        parts.push(current);
    }
    parts
}

/// A point marker.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Marker {
    /// Hollow circle: where a trajectory starts.
    Start,
    /// Filled square: where it ends.
    End,
}

/// SVG elements written over plotters' drawing, in pixel coordinates of the whole document.
#[derive(Default)]
pub struct Overlay {
    elements: String,
}

impl Overlay {
    /// A frame around the plotting area (`class="plot-area"`).
    pub fn plot_area(&mut self, frame: &Frame) {
        self.outline("plot-area", frame);
    }

    /// A frame around a colour bar (`class="colour-bar"`).
    pub fn colour_bar(&mut self, frame: &Frame) {
        self.outline("colour-bar", frame);
    }

    fn outline(&mut self, class: &str, frame: &Frame) {
        let (l, t, r, b) = frame.pixel_box();
        let _ = writeln!(
            self.elements,
            "<rect class=\"{class}\" x=\"{l}\" y=\"{t}\" width=\"{}\" height=\"{}\" fill=\"none\" \
             stroke=\"#000000\" stroke-width=\"1\"/>",
            r - l,
            b - t
        );
    }

    /// A data line in `frame`, cut at its border, as one group titled `label` (a tooltip in a
    /// browser) with one polyline per part inside the plotting area.
    pub fn line(&mut self, frame: &Frame, label: &str, stroke: Stroke, points: &[(f64, f64)]) {
        let _ = write!(
            self.elements,
            "<g class=\"series\"><title>{}</title>",
            escape(label)
        );
        for part in clip_polyline(points, frame.x, frame.y) {
            let mut coords = String::with_capacity(part.len() * 14);
            let mut last = String::new();
            for p in part {
                let (px, py) = frame.pixel(p);
                let here = format!("{px:.1},{py:.1}");
                if here != last {
                    coords.push_str(&here);
                    coords.push(' ');
                    last = here;
                }
            }
            let _ = write!(
                self.elements,
                "<polyline {} points=\"{}\"/>",
                stroke.attributes(),
                coords.trim_end()
            );
        }
        self.elements.push_str("</g>\n");
    }

    /// A marker of the data at a pixel (`class="start"` or `class="end"`).
    pub fn marker(&mut self, marker: Marker, at: (f64, f64), color: RGBColor) {
        let class = match marker {
            Marker::Start => "start",
            Marker::End => "end",
        };
        self.marker_element(class, marker, at, color);
    }

    fn marker_element(&mut self, class: &str, marker: Marker, (x, y): (f64, f64), color: RGBColor) {
        let c = hex(color);
        let _ = match marker {
            Marker::Start => writeln!(
                self.elements,
                "<circle class=\"{class}\" cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"5\" fill=\"#FFFFFF\" \
                 stroke=\"{c}\" stroke-width=\"2\"/>"
            ),
            Marker::End => writeln!(
                self.elements,
                "<rect class=\"{class}\" x=\"{:.1}\" y=\"{:.1}\" width=\"9\" height=\"9\" fill=\"{c}\" \
                 stroke=\"#000000\" stroke-width=\"1\"/>",
                x - 4.5,
                y - 4.5
            ),
        };
    }

    fn raw(&mut self, element: &str) {
        self.elements.push_str(element);
        self.elements.push('\n');
    }

    /// Writes the elements into `svg` (a complete document), before its closing tag.
    pub fn write_into(self, svg: &mut String) -> Result<(), super::PlotError> {
        let end = svg
            .rfind("</svg>")
            .ok_or_else(|| super::PlotError("the SVG document has no closing tag".into()))?;
        svg.insert_str(end, &self.elements);
        Ok(())
    }
}

/// What a legend entry shows next to its label.
#[derive(Clone, Copy, Debug)]
pub enum Key {
    /// A short line stroked as the series.
    Line(Stroke),
    /// A marker in a colour.
    Marker(Marker, RGBColor),
}

/// A legend drawn in a margin reserved for it beside the plotting area, so it never covers data.
#[derive(Default)]
pub struct Legend {
    entries: Vec<(String, Key)>,
}

/// Legend text size, pixels.
const LEGEND_FONT: u32 = 13;
/// Height of one legend row, pixels.
const LEGEND_ROW: u32 = 18;
/// Length of a line key, pixels.
const LEGEND_KEY: u32 = 28;

impl Legend {
    /// Appends an entry.
    pub fn add(&mut self, label: impl Into<String>, key: Key) {
        self.entries.push((label.into(), key));
    }

    /// Whether the legend has no entry (and draws nothing).
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The width of the margin the legend needs (an estimate of the labels' width: the SVG
    /// backend measures no text).
    pub fn width(&self) -> u32 {
        let longest = self
            .entries
            .iter()
            .map(|(l, _)| l.chars().count())
            .max()
            .unwrap_or(0);
        let text = u32::try_from(longest)
            .unwrap_or(u32::MAX / 16)
            .saturating_mul(LEGEND_FONT * 6 / 10 + 1);
        text.saturating_add(LEGEND_KEY + 30).min(600)
    }

    /// The height the legend needs, pixels.
    pub fn height(&self) -> u32 {
        u32::try_from(self.entries.len())
            .unwrap_or(u32::MAX / LEGEND_ROW)
            .saturating_mul(LEGEND_ROW)
            .saturating_add(10)
    }

    /// Draws the legend into `area` (the reserved margin), its top level with `top` (a pixel
    /// row of the document, usually the plotting area's top): a frame (`class="legend"`),
    /// the keys and the labels.
    pub fn draw(
        &self,
        area: &DrawingArea<SVGBackend<'_>, Shift>,
        top: f64,
        overlay: &mut Overlay,
    ) -> Result<(), super::PlotError> {
        if self.entries.is_empty() {
            return Ok(());
        }
        let (base_x, base_y) = area.get_base_pixel();
        let (base_x, base_y) = (f64::from(base_x), f64::from(base_y));
        let left = base_x + 10.0;
        // As wide as the margin, so the legends of one figure line up.
        let width = f64::from(area.dim_in_pixel().0) - 16.0;
        overlay.raw(&format!(
            "<rect class=\"legend\" x=\"{left}\" y=\"{top}\" width=\"{width}\" height=\"{}\" \
             fill=\"none\" stroke=\"#000000\" stroke-width=\"1\"/>",
            self.height()
        ));
        let style = TextStyle::from(("sans-serif", LEGEND_FONT).into_font())
            .pos(Pos::new(HPos::Left, VPos::Center));
        for (row, (label, key)) in self.entries.iter().enumerate() {
            let y = top + 5.0 + (row as f64 + 0.5) * f64::from(LEGEND_ROW);
            let key_left = left + 6.0;
            match key {
                Key::Line(stroke) => overlay.raw(&format!(
                    "<polyline class=\"legend-key\" {} points=\"{key_left},{y} {},{y}\"/>",
                    stroke.attributes(),
                    key_left + f64::from(LEGEND_KEY)
                )),
                Key::Marker(marker, color) => overlay.marker_element(
                    "legend-key",
                    *marker,
                    (key_left + f64::from(LEGEND_KEY) / 2.0, y),
                    *color,
                ),
            }
            let text_x = key_left + f64::from(LEGEND_KEY) + 6.0;
            area.draw(&Text::new(
                label.clone(),
                (
                    (text_x - base_x).round() as i32,
                    (y - base_y).round() as i32,
                ),
                style.clone(),
            ))
            .map_err(super::err)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_leaving_the_box_is_split_at_the_border() {
        let parts = clip_polyline(
            &[(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.5, 0.5)],
            (-1.0, 1.0),
            (-1.0, 1.0),
        );
        assert_eq!(
            parts,
            [vec![(0.0, 0.0), (1.0, 0.0)], vec![(1.0, 1.0), (0.5, 0.5)]]
        );
    }

    #[test]
    fn a_line_entirely_outside_draws_nothing_and_nan_breaks_it() {
        assert!(clip_polyline(&[(2.0, 0.0), (3.0, 0.5)], (-1.0, 1.0), (-1.0, 1.0)).is_empty());
        let parts = clip_polyline(
            &[
                (0.0, 0.0),
                (0.5, 0.0),
                (f64::NAN, 0.0),
                (0.5, 0.5),
                (0.0, 0.5),
            ],
            (-1.0, 1.0),
            (-1.0, 1.0),
        );
        assert_eq!(
            parts,
            [vec![(0.0, 0.0), (0.5, 0.0)], vec![(0.5, 0.5), (0.0, 0.5)]]
        );
    }
}
