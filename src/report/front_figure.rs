//! The trade-off fronts figure: the mean criterion over σ against cycle time and against path deviation, and
//! the gap to the local minimum against cycle time with each method's lower envelope.

use super::figures::{
    axis_title, chart_on, draw_legend, mesh, method_entries, method_style, range, Entry, Res,
};
use super::figures::{LEGEND_WIDTH, WIDTH};
use crate::run::CaseResult;
use plotters::prelude::*;
use std::path::Path;

/// `fronts_<name>.svg` of one experiment: its criterion level, named and in its unit.
pub fn experiment_fronts(
    dir: &Path,
    name: &str,
    settings: &crate::run::case::CaseSettings,
    cases: &[&CaseResult],
) -> Res {
    let (key, what) = match &settings.hierarchy {
        Some(h) => (
            format!("h{}_mean_sigma", h.levels.len() + 2),
            "mean m_u over σ (last level)",
        ),
        None => ("h_mean_sigma".to_string(), "mean m_u over σ"),
    };
    let (what, unit) = if settings.criterion == "reflected_mass" {
        (what.to_string(), "kg")
    } else {
        (what.replace("m_u", "H"), "units of H")
    };
    fronts(
        &dir.join(format!("fronts_{name}.svg")),
        cases,
        &key,
        &what,
        unit,
    )
}

/// Trade-off fronts of one experiment: the mean criterion over σ against cycle time and against geometric path
/// deviation. Each method's cases (its base run and sweep points) form a line ordered by the x value, points
/// marked; the Pareto front of all cases is a black step line.
pub fn fronts(
    path: &Path,
    cases: &[&CaseResult],
    criterion_key: &str,
    criterion_what: &str,
    criterion_unit: &str,
) -> Res {
    let root = SVGBackend::new(path, (WIDTH, 650)).into_drawing_area();
    root.fill(&WHITE)?;
    let (plots, legend) = root.split_horizontally(WIDTH - LEGEND_WIDTH);
    let areas = plots.split_evenly((1, 3));
    let y_title = format!("{criterion_what} [{criterion_unit}]");
    gap_envelopes(&areas[2], cases, criterion_key, criterion_unit)?;
    for (area, (xkey, xwhat)) in areas.iter().zip([
        ("cycle_time", "cycle time"),
        ("path_dev_max", "max path deviation"),
    ]) {
        let pts: Vec<(f64, f64)> = cases
            .iter()
            .map(|c| (c.metric(xkey), c.metric(criterion_key)))
            .collect();
        // the bounds of a `floor` case: the shortest cycle time along the H_d track, and the manifold floor
        let floor = cases.iter().find(|c| c.key.method == "floor");
        let left_end = floor
            .map(|c| c.metric("min_cycle_time_hd_track"))
            .filter(|t| t.is_finite() && xkey == "cycle_time");
        let bottom = floor
            .map(|c| c.metric("floor_h_mean_sigma"))
            .filter(|v| v.is_finite() && criterion_key == "h_mean_sigma");
        let (xlo, xhi) = range(pts.iter().map(|p| p.0).chain(left_end));
        let (ylo, yhi) = range(pts.iter().map(|p| p.1).chain(bottom));
        let x_title = axis_title(xkey, xwhat);
        let mut chart = chart_on(
            area,
            format!("{criterion_what} vs {xwhat}"),
            xlo..xhi,
            ylo..yhi,
        )?;
        mesh(&mut chart, &x_title, &y_title)?;
        let mut methods: Vec<&str> = cases.iter().map(|c| c.key.method.as_str()).collect();
        methods.dedup();
        let mut seen = std::collections::BTreeSet::new();
        methods.retain(|m| seen.insert(*m));
        for m in methods {
            let mut mine: Vec<(f64, f64, RGBColor)> = cases
                .iter()
                .zip(&pts)
                .filter(|(c, p)| c.key.method == m && p.0.is_finite() && p.1.is_finite())
                .map(|(c, p)| (p.0, p.1, method_style(c).0))
                .collect();
            mine.sort_by(|a, b| a.0.total_cmp(&b.0));
            let Some(&(_, _, color)) = mine.first() else {
                continue;
            };
            chart.draw_series(LineSeries::new(
                mine.iter().map(|p| (p.0, p.1)),
                color.stroke_width(2),
            ))?;
            chart.draw_series(
                mine.iter()
                    .map(|p| Circle::new((p.0, p.1), 5, color.filled())),
            )?;
        }
        let mut front: Vec<(f64, f64)> = crate::report::tables::pareto(&pts)
            .into_iter()
            .map(|i| pts[i])
            .collect();
        front.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut steps = Vec::new();
        for (k, p) in front.iter().enumerate() {
            if k > 0 {
                steps.push((p.0, front[k - 1].1));
            }
            steps.push(*p);
        }
        chart.draw_series(LineSeries::new(steps, BLACK.stroke_width(1)))?;
        let bound = RGBColor(120, 120, 120);
        if let Some(t) = left_end {
            chart.draw_series(DashedLineSeries::new(
                [(t, ylo), (t, yhi)],
                6,
                4,
                bound.stroke_width(2),
            ))?;
        }
        if let Some(v) = bottom {
            chart.draw_series(DashedLineSeries::new(
                [(xlo, v), (xhi, v)],
                6,
                4,
                bound.stroke_width(2),
            ))?;
        }
    }
    let mut entries = method_entries(cases, true);
    entries.push(Entry {
        label: "Pareto front (all cases)".into(),
        colour: BLACK,
        marker: false,
    });
    if cases.iter().any(|c| c.key.method == "floor") {
        entries.push(Entry {
            label: "dashed: floor, shortest T on H_d track".into(),
            colour: RGBColor(120, 120, 120),
            marker: false,
        });
    }
    draw_legend(&legend, &entries)?;
    root.present()?;
    Ok(())
}

/// The fronts' third panel: the mean gap to the criterion's local minimum over σ against cycle time, each
/// method's sweep points marked and its lower envelope drawn (`crate::report::fronts`), which is what claim (3)
/// compares; points above their method's envelope (a front that rises with cycle time) are hollow.
fn gap_envelopes<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    cases: &[&CaseResult],
    criterion_key: &str,
    unit: &str,
) -> Result<(), Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    let gap_key = if criterion_key == "h_mean_sigma" {
        "hd_gap_mean_sigma".to_string()
    } else {
        criterion_key.replace("_mean_sigma", "_gap_mean_sigma")
    };
    let pts: Vec<(f64, f64)> = cases
        .iter()
        .map(|c| (c.metric("cycle_time"), c.metric(&gap_key)))
        .collect();
    let (xlo, xhi) = range(pts.iter().map(|p| p.0));
    let (ylo, yhi) = range(pts.iter().map(|p| p.1));
    let mut chart = chart_on(
        area,
        "gap to H_d vs cycle time (lower envelopes)".into(),
        xlo..xhi,
        ylo..yhi,
    )?;
    mesh(
        &mut chart,
        &axis_title("cycle_time", "cycle time"),
        &format!("mean gap over σ [{unit}]"),
    )?;
    let mut methods: Vec<&str> = Vec::new();
    for c in cases {
        if !methods.contains(&c.key.method.as_str()) {
            methods.push(c.key.method.as_str());
        }
    }
    for m in methods {
        let mine: Vec<&CaseResult> = cases
            .iter()
            .copied()
            .filter(|c| c.key.method == m)
            .collect();
        let color = method_style(mine[0]).0;
        let front = crate::report::fronts::front(&mine, &gap_key);
        let envelope = crate::report::fronts::lower_envelope(&front);
        chart.draw_series(LineSeries::new(
            envelope.iter().copied(),
            color.stroke_width(2),
        ))?;
        chart.draw_series(front.iter().map(|&p| {
            if envelope.contains(&p) {
                Circle::new(p, 5, color.filled())
            } else {
                Circle::new(p, 5, color.stroke_width(2))
            }
        }))?;
    }
    Ok(())
}
