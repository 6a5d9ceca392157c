//! `fuzzyc identify --svg`: each recording overlaid with the identified model's prediction, one
//! panel each: the charge curves (the pressure the identified dead volume gives for the air
//! that entered, at the wall temperature, against the measured one), the friction
//! characteristic (the measured force less the inertial part, against the fitted map), and
//! every response run (recorded against replayed position).

use super::Identification;
use plotters::prelude::*;

/// Most points drawn of one series (the rest are thinned out evenly).
const MAX_POINTS: usize = 3000;

const WIDTH: u32 = 1000;
const PANEL: u32 = 300;
const MEASURED: RGBColor = RGBColor(31, 119, 180);
const MODEL: RGBColor = RGBColor(214, 39, 40);

struct Panel {
    title: String,
    x_label: &'static str,
    y_label: &'static str,
    measured: Vec<(f64, f64)>,
    model: Vec<(f64, f64)>,
    dots: bool,
}

fn thin(points: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    let step = points.len().div_ceil(MAX_POINTS).max(1);
    points.into_iter().step_by(step).collect()
}

fn range(points: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = points
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9 * hi.abs().max(1.0));
    (lo - pad, hi + pad)
}

fn panels(id: &Identification) -> Vec<Panel> {
    let mut out = Vec::new();
    let p = &id.model;
    for (c, rec) in id.charge.iter().zip(&id.charge_recs) {
        let (Some(c), Some(rec)) = (c, rec) else {
            continue;
        };
        let (t, q, pm) = (rec.col("t"), rec.col("q"), rec.col("p"));
        let mut litres = 0.0;
        let mut model = vec![(t[0], c.p0 / 1e3)];
        for k in 1..t.len() {
            litres += 0.5 * (q[k] + q[k - 1]) * (t[k] - t[k - 1]) / 60.0;
            let mass = p.rho0 * litres * 1e-3;
            model.push((t[k], (c.p0 + mass * p.r_gas * p.t_s / c.v0) / 1e3));
        }
        out.push(Panel {
            title: format!(
                "charge test, chamber {} ({}): V0{} = {:.3e} m³",
                c.chamber, rec.name, c.chamber, c.v0
            ),
            x_label: "t (s)",
            y_label: "p (kPa abs.)",
            measured: thin(t.iter().zip(pm).map(|(a, b)| (*a, b / 1e3)).collect()),
            model: thin(model),
            dots: false,
        });
    }
    if let (Some(f), Some(rec)) = (&id.friction, &id.friction_rec) {
        let (t, v, force) = (rec.col("t"), rec.col("v"), rec.col("f"));
        let n = t.len();
        let m = f.values[0];
        let measured: Vec<(f64, f64)> = (1..n.saturating_sub(1))
            .filter(|&k| v[k].abs() > super::friction::V_MIN)
            .map(|k| {
                let a = (v[k + 1] - v[k - 1]) / (t[k + 1] - t[k - 1]);
                (v[k], force[k] - m * a)
            })
            .collect();
        let vmax = v.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        let model: Vec<(f64, f64)> = (-400..=400)
            .map(|i| i as f64 / 400.0 * vmax)
            .filter(|x| x.abs() > super::friction::V_MIN)
            .map(|x| (x, super::friction::force(&f.values, x, 0.0)))
            .collect();
        out.push(Panel {
            title: format!(
                "force stand ({}): F_s = {:.2} N, F_c = {:.2} N, v_s = {:.4} m/s, b_v = {:.1} N s/m, m = {:.3} kg",
                rec.name, f.values[1], f.values[2], f.values[3], f.values[4], f.values[0]
            ),
            x_label: "v (m/s)",
            y_label: "f − m·dv/dt (N)",
            measured: thin(measured),
            model,
            dots: true,
        });
    }
    if let Some(r) = &id.response {
        for (run, rep) in id.runs.iter().zip(&r.replays) {
            out.push(Panel {
                title: format!("response ({})", run.name),
                x_label: "t (s)",
                y_label: "x (mm)",
                measured: thin(
                    run.t
                        .iter()
                        .zip(&run.x)
                        .map(|(a, b)| (*a, b * 1e3))
                        .collect(),
                ),
                model: thin(
                    run.t
                        .iter()
                        .zip(&rep.x)
                        .map(|(a, b)| (*a, b * 1e3))
                        .collect(),
                ),
                dots: false,
            });
        }
    }
    out
}

/// The figure as SVG text.
pub fn svg(id: &Identification) -> Result<String, String> {
    let panels = panels(id);
    let mut out = String::new();
    {
        let height = PANEL * panels.len().max(1) as u32;
        let root = SVGBackend::with_string(&mut out, (WIDTH, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let areas = root.split_evenly((panels.len().max(1), 1));
        for (panel, area) in panels.iter().zip(&areas) {
            let (x0, x1) = range(panel.measured.iter().chain(&panel.model).map(|p| p.0));
            let (y0, y1) = range(panel.measured.iter().chain(&panel.model).map(|p| p.1));
            let mut chart = ChartBuilder::on(area)
                .caption(&panel.title, ("sans-serif", 15))
                .margin(8)
                .x_label_area_size(35)
                .y_label_area_size(60)
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .x_desc(panel.x_label)
                .y_desc(panel.y_label)
                .light_line_style(RGBColor(235, 235, 235))
                .draw()
                .map_err(|e| e.to_string())?;
            if panel.dots {
                chart
                    .draw_series(
                        panel
                            .measured
                            .iter()
                            .map(|p| Circle::new(*p, 1, MEASURED.mix(0.5).filled())),
                    )
                    .map_err(|e| e.to_string())?
                    .label("measured")
                    .legend(|(x, y)| Circle::new((x + 10, y), 3, MEASURED.filled()));
            } else {
                chart
                    .draw_series(LineSeries::new(panel.measured.iter().copied(), MEASURED))
                    .map_err(|e| e.to_string())?
                    .label("measured")
                    .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], MEASURED));
            }
            chart
                .draw_series(LineSeries::new(
                    panel.model.iter().copied(),
                    MODEL.stroke_width(2),
                ))
                .map_err(|e| e.to_string())?
                .label("identified model")
                .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], MODEL.stroke_width(2)));
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperLeft)
                .draw()
                .map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(out)
}
