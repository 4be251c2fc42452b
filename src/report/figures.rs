//! SVG figures (plotters, SVG backend, no system fonts): the paper's Fig. 3 and Fig. 4 from our simulations.

use crate::robot::algorithms::{forward_kinematics, frame_placement};
use crate::robot::data::Data;
use crate::robot::model::Model;
use crate::run::{CaseResult, Sample};
use nalgebra::DVector;
use plotters::prelude::*;
use std::path::Path;

/// Colour and label of a case's method, from the method table (the paper's colours for its five variants).
pub fn method_style(c: &CaseResult) -> (RGBColor, &'static str) {
    let (r, g, b) = c.method.colour;
    (RGBColor(r, g, b), c.method.label)
}
const GREEN: RGBColor = RGBColor(30, 160, 60);

type Res = Result<(), Box<dyn std::error::Error>>;

fn method_of(c: &CaseResult) -> &str {
    &c.key.method
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-6);
    (lo - pad, hi + pad)
}

/// Samples of segment `seg` (0-based): from its motion start until the next segment begins, time re-based.
fn segment_window(c: &CaseResult, seg: usize) -> Vec<Sample> {
    let start = c.samples.iter().position(|s| s.segment == seg && s.moving);
    let Some(start) = start else { return vec![] };
    let t0 = c.samples[start].t;
    c.samples[start..]
        .iter()
        .take_while(|s| s.segment == seg)
        .map(|s| Sample { t: s.t - t0, ..*s })
        .collect()
}

/// Fig. 3: for the chosen segments, H over σ with H_d, α over t and σ over t, every method.
pub fn fig3(path: &Path, cases: &[CaseResult], segments: &[usize]) -> Res {
    let root = SVGBackend::new(path, (1200, 900)).into_drawing_area();
    root.fill(&WHITE)?;
    let areas = root.split_evenly((3, segments.len()));
    for (col, &seg) in segments.iter().enumerate() {
        let windows: Vec<(&CaseResult, Vec<Sample>)> =
            cases.iter().map(|c| (c, segment_window(c, seg))).collect();
        let label = cases
            .first()
            .and_then(|c| c.segment_labels.get(seg))
            .cloned()
            .unwrap_or_default();
        let moving = |w: &Vec<Sample>| w.iter().filter(|s| s.moving).copied().collect::<Vec<_>>();
        // row 1: H over σ
        let (ylo, yhi) = range(
            windows
                .iter()
                .flat_map(|(_, w)| moving(w).into_iter().flat_map(|s| [s.h, s.hd])),
        );
        let mut chart = ChartBuilder::on(&areas[col])
            .caption(
                format!("motion {label}: reflected mass"),
                ("sans-serif", 16),
            )
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..1.0, ylo..yhi)?;
        chart
            .configure_mesh()
            .x_desc("path parameter σ")
            .y_desc("m_u [kg]")
            .draw()?;
        for (c, w) in &windows {
            let (color, name) = method_style(c);
            chart
                .draw_series(LineSeries::new(
                    moving(w).iter().map(|s| (s.sigma, s.h)),
                    color.stroke_width(2),
                ))?
                .label(name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2))
                });
        }
        if let Some((_, w)) = windows.iter().find(|(c, _)| method_of(c) == "ts_hd") {
            chart
                .draw_series(LineSeries::new(
                    moving(w).iter().map(|s| (s.sigma, s.hd)),
                    GREEN.stroke_width(2),
                ))?
                .label("m_u,d (TS_Hd run)")
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], GREEN.stroke_width(2))
                });
        }
        if col == 0 {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font(("sans-serif", 11))
                .draw()?;
        }
        let t_max = windows
            .iter()
            .flat_map(|(_, w)| w.last().map(|s| s.t))
            .fold(0.1, f64::max);
        // row 2: α over t
        let mut chart = ChartBuilder::on(&areas[segments.len() + col])
            .caption(format!("motion {label}: time scaling"), ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..t_max, 0.0..1.05)?;
        chart.configure_mesh().x_desc("t [s]").y_desc("α").draw()?;
        for (c, w) in &windows {
            let (color, _) = method_style(c);
            chart.draw_series(LineSeries::new(
                w.iter().map(|s| (s.t, s.alpha)),
                color.stroke_width(2),
            ))?;
        }
        // row 3: σ over t
        let mut chart = ChartBuilder::on(&areas[2 * segments.len() + col])
            .caption(
                format!("motion {label}: path parameter"),
                ("sans-serif", 16),
            )
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..t_max, -0.02..1.05)?;
        chart.configure_mesh().x_desc("t [s]").y_desc("σ").draw()?;
        for (c, w) in &windows {
            let (color, _) = method_style(c);
            chart.draw_series(LineSeries::new(
                w.iter().map(|s| (s.t, s.sigma)),
                color.stroke_width(2),
            ))?;
        }
    }
    root.present()?;
    Ok(())
}

/// Joint positions (base, joints…, end-effector) in the x/y plane.
fn planar_chain(model: &Model, q: &[f64], ee: usize) -> Vec<(f64, f64)> {
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, &DVector::from_column_slice(q));
    let mut pts = vec![(0.0, 0.0)];
    pts.extend(
        data.joint_world
            .iter()
            .map(|x| (x.translation.x, x.translation.y)),
    );
    let p = frame_placement(model, &data, ee).translation;
    pts.push((p.x, p.y));
    pts
}

/// Fig. 4: the 4R at start and end, p_{3,y} and m_u over t with desired values, α over t.
pub fn fig4(path: &Path, model: &Model, ee: usize, cases: &[CaseResult], plane_y: f64) -> Res {
    let root = SVGBackend::new(path, (1600, 400)).into_drawing_area();
    root.fill(&WHITE)?;
    let areas = root.split_evenly((1, 4));
    // sketch
    let mut chart = ChartBuilder::on(&areas[0])
        .caption("planar 4R: start (thin) and end", ("sans-serif", 16))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(40)
        .build_cartesian_2d(-0.6..1.2, -0.4..1.1)?;
    chart
        .configure_mesh()
        .x_desc("x0 [m]")
        .y_desc("y0 [m]")
        .draw()?;
    chart.draw_series(LineSeries::new(
        vec![(-0.6, plane_y), (1.2, plane_y)],
        GREEN.stroke_width(1),
    ))?;
    if let Some(first) = cases.first() {
        let start = planar_chain(model, &first.q_start, ee);
        chart.draw_series(LineSeries::new(start.clone(), BLACK.stroke_width(1)))?;
        chart.draw_series(start.iter().map(|&p| Circle::new(p, 3, BLACK.filled())))?;
    }
    for c in cases {
        let (color, _) = method_style(c);
        let end = planar_chain(model, &c.q_end, ee);
        chart.draw_series(LineSeries::new(end.clone(), color.stroke_width(3)))?;
        chart.draw_series(end.iter().map(|&p| Circle::new(p, 3, color.filled())))?;
    }
    let t_max = cases
        .iter()
        .flat_map(|c| c.samples.last().map(|s| s.t))
        .fold(0.1, f64::max);
    // p_{3,y}
    let (lo, hi) = range(
        cases
            .iter()
            .flat_map(|c| c.samples.iter().map(|s| s.x2))
            .chain([plane_y]),
    );
    let mut chart = ChartBuilder::on(&areas[1])
        .caption("level 2: height of joint 3", ("sans-serif", 16))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..t_max, lo..hi)?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc("p3,y [m]")
        .draw()?;
    for c in cases {
        let (color, name) = method_style(c);
        chart
            .draw_series(LineSeries::new(
                c.samples.iter().map(|s| (s.t, s.x2)),
                color.stroke_width(2),
            ))?
            .label(name)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2))
            });
    }
    chart
        .draw_series(LineSeries::new(
            vec![(0.0, plane_y), (t_max, plane_y)],
            GREEN.stroke_width(2),
        ))?
        .label("p3,y,d")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], GREEN.stroke_width(2)));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 11))
        .draw()?;
    // m_u
    let (lo, hi) = range(
        cases
            .iter()
            .flat_map(|c| c.samples.iter().flat_map(|s| [s.h, s.hd])),
    );
    let mut chart = ChartBuilder::on(&areas[2])
        .caption("level 3: reflected mass", ("sans-serif", 16))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..t_max, lo..hi)?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc("m_u [kg]")
        .draw()?;
    for c in cases {
        let (color, _) = method_style(c);
        chart.draw_series(LineSeries::new(
            c.samples.iter().map(|s| (s.t, s.h)),
            color.stroke_width(2),
        ))?;
        chart.draw_series(LineSeries::new(
            c.samples
                .iter()
                .filter(|s| s.hd.is_finite())
                .map(|s| (s.t, s.hd)),
            GREEN.mix(0.7).stroke_width(1),
        ))?;
    }
    // α
    let mut chart = ChartBuilder::on(&areas[3])
        .caption("time scaling", ("sans-serif", 16))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..t_max, 0.0..1.05)?;
    chart.configure_mesh().x_desc("t [s]").y_desc("α").draw()?;
    for c in cases {
        let (color, _) = method_style(c);
        chart.draw_series(LineSeries::new(
            c.samples.iter().map(|s| (s.t, s.alpha)),
            color.stroke_width(2),
        ))?;
    }
    root.present()?;
    Ok(())
}

/// Every figure of one experiment into `dir`: Fig. 3 for single-task path experiments (segments 1→2, 1→3,
/// 3→4 if present, else the first three), Fig. 4 for hierarchy experiments.
pub fn experiment_figures(
    dir: &Path,
    name: &str,
    settings: &crate::run::case::CaseSettings,
    model: &Model,
    cases: &[&CaseResult],
) -> Res {
    // Fig. 3 / Fig. 4 show the methods at the file's own parameters, not the sweep points
    let owned: Vec<CaseResult> = cases
        .iter()
        .filter(|c| c.is_base())
        .map(|c| (*c).clone())
        .collect();
    if let Some(h) = &settings.hierarchy {
        let ee = settings.frame;
        let plane = h.levels.first().map(|l| l.target).unwrap_or(0.0);
        fig4(
            &dir.join(format!("fig4_{name}.svg")),
            model,
            ee,
            &owned,
            plane,
        )?;
    } else if let Some(first) = owned.first() {
        let wanted = ["1→2", "1→3", "3→4"];
        let mut segs: Vec<usize> = wanted
            .iter()
            .filter_map(|w| first.segment_labels.iter().position(|l| l == w))
            .collect();
        if segs.len() < wanted.len() {
            segs = (0..first.segment_labels.len().min(3)).collect();
        }
        fig3(&dir.join(format!("fig3_{name}.svg")), &owned, &segs)?;
    }
    let key = if let Some(h) = &settings.hierarchy {
        format!("h{}_mean_sigma", h.levels.len() + 2)
    } else {
        "h_mean_sigma".to_string()
    };
    fronts(&dir.join(format!("fronts_{name}.svg")), cases, &key)?;
    Ok(())
}

/// Trade-off fronts of one experiment: mean criterion over σ against cycle time and against geometric path
/// deviation, one point per case, Pareto-optimal points ringed.
pub fn fronts(path: &Path, cases: &[&CaseResult], criterion_key: &str) -> Res {
    let root = SVGBackend::new(path, (1100, 450)).into_drawing_area();
    root.fill(&WHITE)?;
    let areas = root.split_evenly((1, 2));
    for (area, (xkey, xdesc)) in areas.iter().zip([
        ("cycle_time", "cycle time [s]"),
        ("path_dev_max", "max path deviation [m]"),
    ]) {
        let pts: Vec<(f64, f64)> = cases
            .iter()
            .map(|c| {
                (
                    c.metrics.get(xkey).copied().unwrap_or(f64::NAN),
                    c.metrics.get(criterion_key).copied().unwrap_or(f64::NAN),
                )
            })
            .collect();
        let (xlo, xhi) = range(pts.iter().map(|p| p.0));
        let (ylo, yhi) = range(pts.iter().map(|p| p.1));
        let mut chart = ChartBuilder::on(area)
            .caption(
                format!("mean criterion over σ vs {xdesc}"),
                ("sans-serif", 16),
            )
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(60)
            .build_cartesian_2d(xlo..xhi, ylo..yhi)?;
        chart
            .configure_mesh()
            .x_desc(xdesc)
            .y_desc(criterion_key)
            .draw()?;
        let mut seen = std::collections::BTreeSet::new();
        for (c, p) in cases.iter().zip(&pts) {
            let method = c.key.method.as_str();
            let (color, name) = method_style(c);
            let series = chart.draw_series(std::iter::once(Circle::new(*p, 4, color.filled())))?;
            if seen.insert(method.to_string()) {
                series
                    .label(name)
                    .legend(move |(x, y)| Circle::new((x + 8, y), 4, color.filled()));
            }
        }
        for i in crate::report::tables::pareto(&pts) {
            chart.draw_series(std::iter::once(Circle::new(
                pts[i],
                8,
                BLACK.stroke_width(1),
            )))?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 11))
            .draw()?;
    }
    root.present()?;
    Ok(())
}
