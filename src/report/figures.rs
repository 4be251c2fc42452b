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

pub(crate) type Res = Result<(), Box<dyn std::error::Error>>;

pub(crate) fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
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

/// Width of every figure [px]; text sizes below are for this width (README width: ≥ 11 px).
pub(crate) const WIDTH: u32 = 1600;
/// Width of the legend panel beside the data [px].
pub(crate) const LEGEND_WIDTH: u32 = 330;
const CAPTION: u32 = 22;
const AXIS: u32 = 17;
const TICKS: u32 = 15;
const LEGEND: u32 = 16;

/// The paper's variants of Fig. 3 (LWR) and Fig. 4 (4R); every other method goes to the baselines figure.
const PAPER_FIG3: [&str; 5] = ["nominal", "ns", "ts_g", "ts_gh", "ts_hd"];
pub const PAPER_FIG4: [&str; 4] = ["nominal", "ns", "ts_hd", "ts_hd_weighted"];

/// One legend line: a label with its colour, drawn as a line or a marker.
pub(crate) struct Entry {
    pub label: String,
    pub colour: RGBColor,
    pub marker: bool,
}

/// The legend panel outside the data: one entry per line.
pub(crate) fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    entries: &[Entry],
) -> Res
where
    DB::ErrorType: 'static,
{
    let style = ("sans-serif", LEGEND).into_font().color(&BLACK);
    area.draw(&Text::new(
        "legend",
        (12, 20),
        ("sans-serif", AXIS).into_font(),
    ))?;
    for (i, e) in entries.iter().enumerate() {
        let y = 50 + 26 * i as i32;
        if e.marker {
            area.draw(&Circle::new((24, y), 5, e.colour.filled()))?;
        } else {
            area.draw(&PathElement::new(
                vec![(10, y), (40, y)],
                e.colour.stroke_width(3),
            ))?;
        }
        area.draw(&Text::new(e.label.clone(), (50, y - 8), style.clone()))?;
    }
    Ok(())
}

/// Legend entries of `cases` (one per method, in case order).
pub(crate) fn method_entries(cases: &[&CaseResult], marker: bool) -> Vec<Entry> {
    let mut seen = std::collections::BTreeSet::new();
    cases
        .iter()
        .filter(|c| seen.insert(c.key.method.clone()))
        .map(|c| {
            let (colour, label) = method_style(c);
            Entry {
                label: label.to_string(),
                colour,
                marker,
            }
        })
        .collect()
}

pub(crate) fn chart_on<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, plotters::coord::Shift>,
    caption: String,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
) -> Result<
    ChartContext<
        'a,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    Box<dyn std::error::Error>,
>
where
    DB::ErrorType: 'static,
{
    Ok(ChartBuilder::on(area)
        .caption(caption, ("sans-serif", CAPTION))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x, y)?)
}

pub(crate) fn mesh<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    x: &str,
    y: &str,
) -> Res
where
    DB::ErrorType: 'static,
{
    let xr = chart.plotting_area().get_x_range();
    let yr = chart.plotting_area().get_y_range();
    // one x label per 70 px at most, so that a narrow panel's labels never run into each other
    let width = chart.plotting_area().dim_in_pixel().0 as usize;
    let (fx, fy) = (
        super::ticks::tick_format(xr.start, xr.end),
        super::ticks::tick_format(yr.start, yr.end),
    );
    chart
        .configure_mesh()
        .x_desc(x)
        .y_desc(y)
        .x_labels((width / 70).clamp(3, 10))
        .x_label_formatter(&|v: &f64| fx(*v))
        .y_label_formatter(&|v: &f64| fy(*v))
        .axis_desc_style(("sans-serif", AXIS))
        .label_style(("sans-serif", TICKS))
        .draw()?;
    Ok(())
}

/// Fig. 3 layout: for the chosen segments, H over σ with H_d (from `desired`), α over t and σ over t.
pub fn fig3(
    path: &Path,
    cases: &[&CaseResult],
    desired: Option<&CaseResult>,
    segments: &[usize],
) -> Res {
    let root = SVGBackend::new(path, (WIDTH, 1150)).into_drawing_area();
    root.fill(&WHITE)?;
    let (plots, legend) = root.split_horizontally(WIDTH - LEGEND_WIDTH);
    let areas = plots.split_evenly((3, segments.len()));
    let moving = |w: &Vec<Sample>| w.iter().filter(|s| s.moving).copied().collect::<Vec<_>>();
    for (col, &seg) in segments.iter().enumerate() {
        let windows: Vec<(&CaseResult, Vec<Sample>)> =
            cases.iter().map(|c| (*c, segment_window(c, seg))).collect();
        let label = cases
            .first()
            .and_then(|c| c.segment_labels.get(seg))
            .cloned()
            .unwrap_or_default();
        let desired_window = desired.map(|d| moving(&segment_window(d, seg)));
        let (ylo, yhi) = range(
            windows
                .iter()
                .flat_map(|(_, w)| moving(w).into_iter().map(|s| s.h))
                .chain(desired_window.iter().flatten().map(|s| s.hd)),
        );
        let mut chart = chart_on(
            &areas[col],
            format!("{label}: reflected mass"),
            0.0..1.0,
            ylo..yhi,
        )?;
        mesh(&mut chart, "path parameter σ", "m_u [kg]")?;
        for (c, w) in &windows {
            let (color, _) = method_style(c);
            chart.draw_series(LineSeries::new(
                moving(w).iter().map(|s| (s.sigma, s.h)),
                color.stroke_width(2),
            ))?;
        }
        if let Some(w) = &desired_window {
            chart.draw_series(LineSeries::new(
                w.iter()
                    .filter(|s| s.hd.is_finite())
                    .map(|s| (s.sigma, s.hd)),
                GREEN.stroke_width(2),
            ))?;
        }
        let t_max = windows
            .iter()
            .flat_map(|(_, w)| w.last().map(|s| s.t))
            .fold(0.1, f64::max);
        let mut chart = chart_on(
            &areas[segments.len() + col],
            format!("{label}: time scaling"),
            0.0..t_max,
            0.0..1.05,
        )?;
        mesh(&mut chart, "t [s]", "α")?;
        for (c, w) in &windows {
            let (color, _) = method_style(c);
            chart.draw_series(LineSeries::new(
                w.iter().map(|s| (s.t, s.alpha)),
                color.stroke_width(2),
            ))?;
        }
        let mut chart = chart_on(
            &areas[2 * segments.len() + col],
            format!("{label}: path parameter"),
            0.0..t_max,
            -0.02..1.05,
        )?;
        mesh(&mut chart, "t [s]", "σ")?;
        for (c, w) in &windows {
            let (color, _) = method_style(c);
            chart.draw_series(LineSeries::new(
                w.iter().map(|s| (s.t, s.sigma)),
                color.stroke_width(2),
            ))?;
        }
    }
    let mut entries = method_entries(cases, false);
    if let Some(d) = desired {
        entries.push(Entry {
            label: format!("m_u,d ({} run)", d.method.label),
            colour: GREEN,
            marker: false,
        });
    }
    draw_legend(&legend, &entries)?;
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

/// Fig. 4 layout: the 4R at start and end, p_{3,y} and m_u over t with desired values, α over t.
pub fn fig4(path: &Path, model: &Model, ee: usize, cases: &[&CaseResult], plane_y: f64) -> Res {
    let root = SVGBackend::new(path, (WIDTH, 900)).into_drawing_area();
    root.fill(&WHITE)?;
    let (plots, legend) = root.split_horizontally(WIDTH - LEGEND_WIDTH);
    let areas = plots.split_evenly((2, 2));
    let mut chart = chart_on(
        &areas[0],
        "planar 4R: start (thin) and end".into(),
        -0.6..1.2,
        -0.4..1.1,
    )?;
    mesh(&mut chart, "x0 [m]", "y0 [m]")?;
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
    let (lo, hi) = range(
        cases
            .iter()
            .flat_map(|c| c.samples.iter().filter_map(|s| s.x2))
            .chain([plane_y]),
    );
    let mut chart = chart_on(
        &areas[1],
        "level 2: height of joint 3".into(),
        0.0..t_max,
        lo..hi,
    )?;
    mesh(&mut chart, "t [s]", "p3,y [m]")?;
    for c in cases {
        let (color, _) = method_style(c);
        chart.draw_series(LineSeries::new(
            c.samples.iter().filter_map(|s| s.x2.map(|x| (s.t, x))),
            color.stroke_width(2),
        ))?;
    }
    chart.draw_series(LineSeries::new(
        vec![(0.0, plane_y), (t_max, plane_y)],
        GREEN.stroke_width(2),
    ))?;
    let (lo, hi) = range(
        cases
            .iter()
            .flat_map(|c| c.samples.iter().flat_map(|s| [s.h, s.hd])),
    );
    let mut chart = chart_on(
        &areas[2],
        "level 3: reflected mass".into(),
        0.0..t_max,
        lo..hi,
    )?;
    mesh(&mut chart, "t [s]", "m_u [kg]")?;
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
            color.mix(0.6).stroke_width(1),
        ))?;
    }
    let mut chart = chart_on(&areas[3], "time scaling".into(), 0.0..t_max, 0.0..1.05)?;
    mesh(&mut chart, "t [s]", "α")?;
    for c in cases {
        let (color, _) = method_style(c);
        chart.draw_series(LineSeries::new(
            c.samples.iter().map(|s| (s.t, s.alpha)),
            color.stroke_width(2),
        ))?;
    }
    let mut entries = method_entries(cases, false);
    entries.push(Entry {
        label: "green: desired p3,y,d".into(),
        colour: GREEN,
        marker: false,
    });
    entries.push(Entry {
        label: "thin: each method's m_u,d".into(),
        colour: RGBColor(128, 128, 128),
        marker: false,
    });
    draw_legend(&legend, &entries)?;
    root.present()?;
    Ok(())
}

/// Axis title of a metric from its definition: "<what> [<unit>]".
pub(crate) fn axis_title(key: &str, what: &str) -> String {
    let unit = crate::run::metrics::definition_of(key)
        .map(|d| d.unit)
        .unwrap_or("–");
    format!("{what} [{unit}]")
}

/// Every figure of one experiment into `dir`: the paper's Fig. 3 (single task: segments 1→2, 1→3, 3→4 if present,
/// else the first three) or Fig. 4 (hierarchy) with the paper's variants only (and the oracle at its base
/// budget, if the experiment has it), the same layout for the
/// baselines and ablations (`baselines_<name>.svg`), and the trade-off fronts.
pub fn experiment_figures(
    dir: &Path,
    name: &str,
    settings: &crate::run::case::CaseSettings,
    model: &Model,
    cases: &[&CaseResult],
) -> Res {
    // the figures show the methods at the file's own parameters, not the sweep points
    let base: Vec<&CaseResult> = cases.iter().copied().filter(|c| c.is_base()).collect();
    let paper: &[&str] = if settings.hierarchy.is_some() {
        &PAPER_FIG4
    } else {
        &PAPER_FIG3
    };
    // the paper's methods, and the oracle's α(t) over them as the bound when the experiment has one
    let of_paper: Vec<&CaseResult> = base
        .iter()
        .copied()
        .filter(|c| paper.contains(&c.key.method.as_str()) || c.key.method == "oracle")
        .collect();
    // the baselines figure keeps NS as the reference
    let others: Vec<&CaseResult> = base
        .iter()
        .copied()
        .filter(|c| c.key.method == "ns" || !paper.contains(&c.key.method.as_str()))
        .collect();
    fn find<'a>(set: &[&'a CaseResult], m: &str) -> Option<&'a CaseResult> {
        set.iter().copied().find(|c| c.key.method == m)
    }
    if let Some(h) = &settings.hierarchy {
        let plane = h.levels.first().map(|l| l.target).unwrap_or(0.0);
        fig4(
            &dir.join(format!("fig4_{name}.svg")),
            model,
            settings.frame,
            &of_paper,
            plane,
        )?;
        fig4(
            &dir.join(format!("baselines_{name}.svg")),
            model,
            settings.frame,
            &others,
            plane,
        )?;
    } else if let Some(first) = base.first() {
        let wanted = ["1→2", "1→3", "3→4"];
        let mut segs: Vec<usize> = wanted
            .iter()
            .filter_map(|w| first.segment_labels.iter().position(|l| l == w))
            .collect();
        if segs.len() < wanted.len() {
            segs = (0..first.segment_labels.len().min(3)).collect();
        }
        fig3(
            &dir.join(format!("fig3_{name}.svg")),
            &of_paper,
            find(&of_paper, "ts_hd"),
            &segs,
        )?;
        fig3(
            &dir.join(format!("baselines_{name}.svg")),
            &others,
            find(&others, "ns"),
            &segs,
        )?;
    }
    Ok(())
}

/// Every text of an SVG with its font size (for the readability test).
pub fn svg_texts(svg: &str) -> Vec<(f64, String)> {
    let mut out = Vec::new();
    let mut rest = svg;
    while let Some(i) = rest.find("<text") {
        rest = &rest[i..];
        let Some(end_tag) = rest.find('>') else { break };
        let tag = &rest[..end_tag];
        let size = tag
            .split("font-size=\"")
            .nth(1)
            .and_then(|s| s.split('"').next())
            .and_then(|s| s.trim_end_matches("px").parse::<f64>().ok())
            .unwrap_or(f64::NAN);
        let Some(close) = rest.find("</text>") else {
            break;
        };
        let text = rest[end_tag + 1..close]
            .trim()
            .replace("&amp;", "&")
            .replace("&lt;", "<")
            .replace("&gt;", ">");
        out.push((size, text));
        rest = &rest[close..];
    }
    out
}

/// Forest plot of a scenario study: for each headline metric, the mean difference `lead` − other with its 95 %
/// interval, one row per other method.
pub fn forest(path: &Path, pairs: &[crate::report::comparisons::Pair], lead: &str) -> Res {
    let root = SVGBackend::new(path, (WIDTH, 700)).into_drawing_area();
    root.fill(&WHITE)?;
    let metrics = crate::report::comparisons::HEADLINE;
    let areas = root.split_evenly((2, 2));
    for (area, metric) in areas.iter().zip(metrics) {
        let rows: Vec<(String, f64, f64, f64)> = pairs
            .iter()
            .filter(|p| p.metric == metric && (p.a == lead || p.b == lead))
            .map(|p| {
                if p.a == lead {
                    (p.b.clone(), p.mean_diff, p.ci95[0], p.ci95[1])
                } else {
                    (p.a.clone(), -p.mean_diff, -p.ci95[1], -p.ci95[0])
                }
            })
            .collect();
        if rows.is_empty() {
            continue;
        }
        let (lo, hi) = range(rows.iter().flat_map(|r| [r.2, r.3, 0.0]));
        let unit = crate::run::metrics::definition_of(metric)
            .map(|d| d.unit)
            .unwrap_or("–");
        let n = rows.len() as f64;
        let mut chart = ChartBuilder::on(area)
            .caption(
                format!("{lead} − other: {metric} [{unit}]"),
                ("sans-serif", CAPTION),
            )
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(230)
            .build_cartesian_2d(lo..hi, -0.5..n - 0.5)?;
        let names: Vec<String> = rows.iter().map(|r| r.0.clone()).collect();
        chart
            .configure_mesh()
            .y_labels(rows.len())
            .y_label_formatter(&|y: &f64| {
                let i = y.round();
                if (y - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < names.len() {
                    names[i as usize].clone()
                } else {
                    String::new()
                }
            })
            .x_desc(format!("difference [{unit}] (negative: {lead} lower)"))
            .axis_desc_style(("sans-serif", AXIS))
            .label_style(("sans-serif", TICKS))
            .draw()?;
        chart.draw_series(LineSeries::new(
            vec![(0.0, -0.5), (0.0, n - 0.5)],
            BLACK.stroke_width(1),
        ))?;
        for (i, r) in rows.iter().enumerate() {
            let y = i as f64;
            chart.draw_series(LineSeries::new(
                vec![(r.2, y), (r.3, y)],
                BLUE.stroke_width(3),
            ))?;
            chart.draw_series(std::iter::once(Circle::new((r.1, y), 6, BLUE.filled())))?;
        }
    }
    root.present()?;
    Ok(())
}
