//! Claims (2) and (3) with every law at its best on each geometry.
//!
//! The paper gives no gains, so a law tuned once may lose on a geometry only because its gains fit that
//! geometry worse (TS_G's K_H is per unit of |h_n|, whose scale moves with the geometry). Here a law's front on
//! a geometry is the lower envelope of one grid of its gains: the file's own K_H and its declared sweep, each run
//! at every value of the law's own axes in `[multiverse]` (a generated variant `mv_scaling_laws_<law>_<param>_<v>`
//! that also runs the sweeps). Every law gets the same grid size, so the same number of runs per geometry;
//! points added by front refinement differ in number between laws and count only under the claim's
//! `points = with refinement` value.

use super::claims::{self, Claim};
use crate::run::CaseResult;
use crate::study::experiment::SweepConfig;
use std::collections::BTreeMap;

/// The laws whose fronts claim (3) compares.
const LAWS: [&str; 3] = ["ts_hd", "ts_g", "ts_gh"];
/// The claim rows on the equal grid: claim 2's best runs, claim 3's envelopes at 0, 2 and 5 % tolerance.
pub const IDS: [&str; 4] = ["2_tuned", "3_tuned", "3_tuned_2pct", "3_tuned_5pct"];
/// Claims 2_tuned and 3_tuned with the refined points as well (sensitivity values, no rows), by claim.
pub const REFINED: [(&str, &str); 2] = [
    ("2_tuned", "2_tuned_refined"),
    ("3_tuned", "3_tuned_refined"),
];

/// Which runs make up each law's grid of gains.
pub struct Tuning {
    /// (law, generated variant) of every variant that changes only that law's parameters and runs the sweeps
    variants: Vec<(String, String)>,
    /// each law's declared sweep: dotted key → values
    grid: BTreeMap<String, BTreeMap<String, Vec<f64>>>,
}

impl Tuning {
    /// The tuning of a design's generated variants, (axis, value label, variant name): None unless each law
    /// has a declared sweep and the same number (≥ 1) of variants on its own `scaling.laws.<law>.*` axes
    /// among `swept` (the axes whose variants run the sweeps).
    pub fn of(
        generated: &[(String, String, String)],
        swept: &[String],
        sweeps: &[SweepConfig],
    ) -> Option<Tuning> {
        let variants: Vec<(String, String)> = generated
            .iter()
            .filter(|(axis, _, _)| swept.contains(axis))
            .filter_map(|(axis, _, name)| {
                let law = axis.strip_prefix("scaling.laws.")?.split('.').next()?;
                LAWS.contains(&law).then(|| (law.to_string(), name.clone()))
            })
            .collect();
        let per_law: Vec<usize> = LAWS
            .iter()
            .map(|l| variants.iter().filter(|(m, _)| m == l).count())
            .collect();
        if per_law[0] == 0 || per_law.iter().any(|n| *n != per_law[0]) {
            return None;
        }
        let mut grid: BTreeMap<String, BTreeMap<String, Vec<f64>>> = BTreeMap::new();
        for s in sweeps.iter().filter(|s| LAWS.contains(&s.method.as_str())) {
            let axes = grid.entry(s.method.clone()).or_default();
            for (k, v) in &s.axes {
                axes.entry(k.clone()).or_default().extend(v);
            }
        }
        LAWS.iter()
            .all(|l| grid.contains_key(*l))
            .then_some(Tuning { variants, grid })
    }

    /// A run at the file's gains or at a declared sweep point (not a refinement point).
    fn declared(&self, c: &CaseResult) -> bool {
        let Some(axes) = self.grid.get(&c.key.method) else {
            return c.key.sweep.is_empty();
        };
        c.key
            .sweep
            .iter()
            .all(|(k, v)| axes.get(k).is_some_and(|vals| vals.contains(v)))
    }

    /// The runs claim 3_tuned is judged on, by geometry: the file's own runs and those of the tuning variants,
    /// the declared grid only unless `refined`.
    pub fn groups<'a>(
        &self,
        cases: &[&'a CaseResult],
        refined: bool,
    ) -> Vec<(Option<usize>, Vec<&'a CaseResult>)> {
        let mine: Vec<&CaseResult> = cases
            .iter()
            .copied()
            .filter(|c| match &c.key.variant {
                None => true,
                Some(v) => self
                    .variants
                    .iter()
                    .any(|(law, name)| name == v && *law == c.key.method),
            })
            .filter(|c| refined || self.declared(c))
            .collect();
        claims::by_scenario(mine)
    }
}

/// The tuned claims' rows (on the equal grid) and, by id (with [`REFINED`]'s), whether each holds on each
/// geometry.
pub struct Tuned {
    pub rows: Vec<Claim>,
    pub verdicts: BTreeMap<&'static str, claims::Verdicts>,
}

/// Judge claims (2) and (3) with per-geometry tuned grids.
pub fn judge(
    tuning: &Tuning,
    alpha_min: f64,
    cases: &[&CaseResult],
    segments: Option<&[String]>,
) -> Tuned {
    let mut verdicts = BTreeMap::new();
    let mut rows = Vec::new();
    let grid = tuning.groups(cases, false);
    for (id, (row, holds)) in IDS
        .iter()
        .zip(claims::judge_groups(&IDS, alpha_min, &grid, segments))
    {
        verdicts.insert(*id, holds);
        rows.push(row);
    }
    let all = tuning.groups(cases, true);
    let ids: Vec<&str> = REFINED.iter().map(|(id, _)| *id).collect();
    for ((_, refined), (_, holds)) in REFINED
        .iter()
        .zip(claims::judge_groups(&ids, alpha_min, &all, segments))
    {
        verdicts.insert(*refined, holds);
    }
    Tuned { rows, verdicts }
}
