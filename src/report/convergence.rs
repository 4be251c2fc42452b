//! `oracle_convergence_<experiment>.svg`: the oracle's best objective after each evaluation, one line per oracle
//! case (every start and refinement level in order, as `oracle_<experiment>.json` records them), so a reader sees
//! whether a search had flattened out when its budget ended.

use super::figures::{chart_on, draw_legend, mesh, range, Entry, Res, LEGEND_WIDTH, WIDTH};
use crate::run::CaseResult;
use plotters::prelude::*;
use std::path::Path;

/// Distinct colours for the oracle cases of one experiment, in case order.
const PALETTE: [RGBColor; 6] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(230, 159, 0),
];

/// Draw the convergence of every oracle case among `cases` into `path` (nothing without one).
pub fn oracle_convergence(path: &Path, cases: &[&CaseResult], objective: &str) -> Res {
    let runs: Vec<(&CaseResult, &[f64])> = cases
        .iter()
        .filter_map(|c| c.oracle.as_ref().map(|o| (*c, o.history.as_slice())))
        .filter(|(_, h)| !h.is_empty())
        .collect();
    if runs.is_empty() {
        return Ok(());
    }
    let root = SVGBackend::new(path, (WIDTH, 700)).into_drawing_area();
    root.fill(&WHITE)?;
    let (plot, legend) = root.split_horizontally(WIDTH - LEGEND_WIDTH);
    let longest = runs.iter().map(|(_, h)| h.len()).max().unwrap_or(1) as f64;
    // a search's history holds the infeasible objective until its first feasible schedule
    let feasible = |v: &f64| crate::run::block_search::feasible(*v);
    let y = range(
        runs.iter()
            .flat_map(|(_, h)| h.iter().copied().filter(feasible)),
    );
    let mut chart = chart_on(
        &plot,
        "oracle: best objective after each evaluation (every start and level in order)".into(),
        0.0..longest,
        y.0..y.1,
    )?;
    mesh(&mut chart, "evaluation", &format!("best {objective}"))?;
    let mut entries = Vec::new();
    for (i, (c, h)) in runs.iter().enumerate() {
        let colour = PALETTE[i % PALETTE.len()];
        chart.draw_series(LineSeries::new(
            h.iter()
                .enumerate()
                .filter(|(_, v)| feasible(v))
                .map(|(k, v)| ((k + 1) as f64, *v)),
            colour.stroke_width(2),
        ))?;
        let label = c.id.split_once('/').map(|(_, r)| r).unwrap_or(&c.id);
        entries.push(Entry {
            label: label.to_string(),
            colour,
            marker: false,
        });
    }
    draw_legend(&legend, &entries)?;
    root.present()?;
    Ok(())
}
