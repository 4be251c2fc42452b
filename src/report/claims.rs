//! The paper's claims, each evaluated from the simulated runs of one experiment (never asserted): claim, our
//! numbers, verdict. Every experiment that declares `claims = "single_task"` (claims 1–6) or
//! `claims = "hierarchy"` (claims 5 and 7) is evaluated with its own α_min and segment labels. Thresholds are
//! stated in the claim text so that a reader can disagree with them; every verdict can be recomputed from
//! `metrics.json` (and, for claims 4 and 5, the traces).

use super::claim_core::{Eval, Runs};
use super::claims_hierarchy::*;
use super::claims_single::*;
use crate::run::CaseResult;
use serde::Serialize;
use std::collections::BTreeMap;

pub use crate::study::experiment::ClaimSet;

/// How a claim's verdict counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Evidence {
    /// a simulated outcome that could have gone either way
    Outcome,
    /// true by construction of the method (checked, never counted as evidence)
    ByConstruction,
}

/// One row of a claims table: a claim on one experiment and one variant, over one geometry or a family of them.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Claim {
    /// "1" … "7", the paper's order
    pub id: String,
    pub claim: String,
    /// the declared variant (`[[variants]]`) the row is about; None for the file's own choices
    pub variant: Option<String>,
    pub evidence: Evidence,
    /// the numbers of the one geometry, or of the family's worst geometry
    pub numbers: String,
    /// what the headline number is, and which way is better for the claim
    pub headline: String,
    /// one geometry: `Some(true)` holds, `Some(false)` does not; a family: whether the 95 % interval of
    /// `fraction` lies above ½ (`Some(true)`), below ½ (`Some(false)`) or straddles it (`None`), and for a claim
    /// true by construction whether it holds on every geometry; `None` also when the cases are missing
    pub holds: Option<bool>,
    /// a family of geometries (`[scenarios]`): the share of geometries where the claim holds and its spread
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub family: Option<Family>,
    /// the claim across the file's `[multiverse]` design (file rows of a family with a design)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub across: Option<super::claim_core::Across>,
}

/// A claim over a family of geometries.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Family {
    /// geometries evaluated (those with every case the claim needs)
    pub n: usize,
    /// share of them where the claim holds
    pub fraction: f64,
    /// Wilson score interval of `fraction`, 95 %
    pub ci95: [f64; 2],
    /// median of the headline number over the geometries
    pub median: f64,
    /// the scenario whose headline number is worst for the claim (`scenario=<k>`)
    pub worst: String,
}

pub use super::claim_core::{DURATION_TOL, EPS_SWEEP, MAX_ALPHA_STEP, MIN_GAP_CLOSED};

/// A claim's fixed parts: id, text, evidence kind, headline meaning and whether a higher headline is better.
struct Spec {
    id: &'static str,
    text: &'static str,
    evidence: Evidence,
    headline: &'static str,
    higher_is_better: bool,
    run: fn(&Runs, f64) -> Eval,
}

/// Every claim, in the paper's order, with the tuned-gains rows of claim 3 ([`super::claims_tuned`]) last.
fn all_specs() -> Vec<Spec> {
    vec![
        Spec {
            id: "1",
            text: CLAIM1,
            evidence: Evidence::Outcome,
            headline: "smallest share of a segment's σ with Ḣ > 0 under NS (higher supports the claim)",
            higher_is_better: true,
            run: |r, _| claim1(r),
        },
        Spec {
            id: "2",
            text: CLAIM2,
            evidence: Evidence::Outcome,
            headline: "smallest share of NS's gap to H_d closed by a law on 1→3 or 3→4 (higher supports)",
            higher_is_better: true,
            run: |r, _| claim2(r),
        },
        Spec {
            id: "3",
            text: CLAIM3,
            evidence: Evidence::Outcome,
            headline: "smallest share of the common cycle times where TS_Hd's gap is lower (higher supports)",
            higher_is_better: true,
            run: |r, _| claim3(r),
        },
        Spec {
            id: "3_2pct",
            text: CLAIM3_TOLERANT,
            evidence: Evidence::Outcome,
            headline: "smallest share of the common cycle times where TS_Hd's gap is lower or within 2 % of NS's gap (higher supports)",
            higher_is_better: true,
            run: |r, _| claim3_within(r, 0.02),
        },
        Spec {
            id: "3_5pct",
            text: CLAIM3_TOLERANT,
            evidence: Evidence::Outcome,
            headline: "smallest share of the common cycle times where TS_Hd's gap is lower or within 5 % of NS's gap (higher supports)",
            higher_is_better: true,
            run: |r, _| claim3_within(r, 0.05),
        },
        Spec {
            id: "4",
            text: CLAIM4,
            evidence: Evidence::Outcome,
            headline: "segments other than 3→4 where TS_G and TS_GH differ (lower supports)",
            higher_is_better: false,
            run: |r, _| claim4(r),
        },
        Spec {
            id: "5",
            text: CLAIM5,
            evidence: Evidence::ByConstruction,
            headline: "largest per-step change of α (lower supports)",
            higher_is_better: false,
            run: claim5,
        },
        Spec {
            id: "6",
            text: CLAIM6,
            evidence: Evidence::Outcome,
            headline: "largest path_dev_max of a TS law over NS's (lower supports)",
            higher_is_better: false,
            run: |r, _| claim6(r),
        },
        Spec {
            id: "7",
            text: CLAIM7,
            evidence: Evidence::Outcome,
            headline: "largest ratio TS / NS of a level's worst gap over σ ∈ [0.2, 0.95] (lower supports)",
            higher_is_better: false,
            run: |r, _| claim7(r),
        },
        Spec {
            id: "2_tuned",
            text: CLAIM2_TUNED,
            evidence: Evidence::Outcome,
            headline: "smallest share of NS's gap closed on 1→3 or 3→4 by a law's best run of its grid (higher supports)",
            higher_is_better: true,
            run: |r, _| claim2_tuned(r),
        },
        Spec {
            id: "3_tuned",
            text: CLAIM3_TUNED,
            evidence: Evidence::Outcome,
            headline: "smallest share of the common cycle times where TS_Hd's per-geometry envelope is lower (higher supports)",
            higher_is_better: true,
            run: |r, _| claim3(r),
        },
        Spec {
            id: "3_tuned_2pct",
            text: CLAIM3_TOLERANT,
            evidence: Evidence::Outcome,
            headline: "as 3_tuned, lower or within 2 % of NS's gap (higher supports)",
            higher_is_better: true,
            run: |r, _| claim3_within(r, 0.02),
        },
        Spec {
            id: "3_tuned_5pct",
            text: CLAIM3_TOLERANT,
            evidence: Evidence::Outcome,
            headline: "as 3_tuned, lower or within 5 % of NS's gap (higher supports)",
            higher_is_better: true,
            run: |r, _| claim3_within(r, 0.05),
        },
    ]
}

/// The claims of `set`, in the paper's order.
fn specs(set: ClaimSet) -> Vec<Spec> {
    let ids: &[&str] = match set {
        ClaimSet::SingleTask => &["1", "2", "3", "3_2pct", "3_5pct", "4", "5", "6"],
        ClaimSet::Hierarchy => &["5", "7"],
    };
    specs_with(ids)
}

fn specs_with(ids: &[&str]) -> Vec<Spec> {
    all_specs()
        .into_iter()
        .filter(|s| ids.contains(&s.id))
        .collect()
}

/// How claim `id` counts (an outcome when the id is unknown).
pub fn evidence_of(id: &str) -> Evidence {
    all_specs()
        .iter()
        .find(|s| s.id == id)
        .map_or(Evidence::Outcome, |s| s.evidence)
}

/// Wilson score interval (95 %) of `k` successes in `n` trials.
pub fn wilson(k: usize, n: usize) -> [f64; 2] {
    if n == 0 {
        return [f64::NAN; 2];
    }
    let (z, nf) = (1.959963984540054, n as f64);
    let p = k as f64 / nf;
    let denom = 1.0 + z * z / nf;
    let centre = (p + z * z / (2.0 * nf)) / denom;
    let half = z / denom * (p * (1.0 - p) / nf + z * z / (4.0 * nf * nf)).sqrt();
    [(centre - half).max(0.0), (centre + half).min(1.0)]
}

/// The cases a variant's claims are judged on, by geometry: the variant's own runs, and the file's own runs of
/// the methods the variant did not run (`variant` None: the file's own runs).
pub fn geometries<'a>(
    cases: &[&'a CaseResult],
    variant: Option<&str>,
) -> Vec<(Option<usize>, Vec<&'a CaseResult>)> {
    let own: Vec<&CaseResult> = cases.iter().copied().filter(|c| !c.is_variant()).collect();
    let mine = match variant {
        None => own,
        Some(v) => {
            let changed: Vec<&CaseResult> = cases
                .iter()
                .copied()
                .filter(|c| c.key.variant.as_deref() == Some(v))
                .collect();
            let methods: Vec<&str> = changed.iter().map(|c| c.key.method.as_str()).collect();
            let mut mine = changed.clone();
            mine.extend(
                own.iter()
                    .copied()
                    .filter(|c| !methods.contains(&c.key.method.as_str())),
            );
            mine
        }
    };
    by_scenario(mine)
}

/// Whether a claim holds, by geometry (scenario; `None` inside: not judged there).
pub type Verdicts = BTreeMap<Option<usize>, Option<bool>>;

/// Cases grouped by geometry (scenario), in scenario order.
pub fn by_scenario(mine: Vec<&CaseResult>) -> Vec<(Option<usize>, Vec<&CaseResult>)> {
    let mut scenarios: Vec<Option<usize>> = mine.iter().map(|c| c.key.scenario).collect();
    scenarios.sort();
    scenarios.dedup();
    scenarios
        .into_iter()
        .map(|k| {
            let g = mine
                .iter()
                .copied()
                .filter(|c| c.key.scenario == k)
                .collect();
            (k, g)
        })
        .collect()
}

/// Per claim id of `set`, whether it holds on each geometry (`None`: not judged there), judging claims 1 and 4
/// on `segments` only (None: every segment).
pub fn verdicts(
    set: ClaimSet,
    alpha_min: f64,
    groups: &[(Option<usize>, Vec<&CaseResult>)],
    segments: Option<&[String]>,
) -> Vec<(&'static str, Verdicts)> {
    specs(set)
        .iter()
        .map(|spec| {
            let holds = groups
                .iter()
                .map(|(k, g)| {
                    (
                        *k,
                        (spec.run)(&Runs { cases: g, segments }, alpha_min).holds,
                    )
                })
                .collect();
            (spec.id, holds)
        })
        .collect()
}

/// The claims `ids` judged on `groups` (cases by geometry, possibly gathered across variants): each claim's
/// row (the file's, `variant` None) and whether it holds on each geometry.
pub fn judge_groups(
    ids: &[&str],
    alpha_min: f64,
    groups: &[(Option<usize>, Vec<&CaseResult>)],
    segments: Option<&[String]>,
) -> Vec<(Claim, Verdicts)> {
    specs_with(ids)
        .iter()
        .map(|spec| {
            let evals: Vec<(Option<usize>, Eval)> = groups
                .iter()
                .map(|(k, g)| (*k, (spec.run)(&Runs { cases: g, segments }, alpha_min)))
                .collect();
            let holds = evals.iter().map(|(k, e)| (*k, e.holds)).collect();
            (summarise(spec, None, evals), holds)
        })
        .collect()
}

/// Evaluate the claims `set` on the cases of one experiment: one row per claim for the file's own choices, then
/// for each variant in `variants` (methods a variant did not run are taken from the file's own runs); an
/// experiment with scenarios gets family rows. Claims 1 and 4 judge the segments labelled in `segments`
/// (None: every segment).
pub fn evaluate(
    set: ClaimSet,
    alpha_min: f64,
    cases: &[&CaseResult],
    variants: &[String],
    segments: Option<&[String]>,
) -> Vec<Claim> {
    let mut rows = Vec::new();
    let all = std::iter::once(None).chain(variants.iter().map(|v| Some(v.as_str())));
    for variant in all {
        let groups = geometries(cases, variant);
        for spec in specs(set) {
            let evals: Vec<(Option<usize>, Eval)> = groups
                .iter()
                .map(|(k, g)| (*k, (spec.run)(&Runs { cases: g, segments }, alpha_min)))
                .collect();
            rows.push(summarise(&spec, variant.map(String::from), evals));
        }
    }
    rows
}

/// One row from the evaluations of every geometry of a variant.
fn summarise(spec: &Spec, variant: Option<String>, evals: Vec<(Option<usize>, Eval)>) -> Claim {
    let row = |numbers: String, holds: Option<bool>, family: Option<Family>| Claim {
        id: spec.id.into(),
        claim: spec.text.into(),
        variant: variant.clone(),
        evidence: spec.evidence,
        numbers,
        headline: spec.headline.into(),
        holds,
        family,
        across: None,
    };
    if let [(None, e)] = evals.as_slice() {
        return row(e.numbers.clone(), e.holds, None);
    }
    let judged: Vec<&(Option<usize>, Eval)> =
        evals.iter().filter(|(_, e)| e.holds.is_some()).collect();
    if judged.is_empty() {
        return row("cases not run".into(), None, None);
    }
    let n = judged.len();
    let k = judged.iter().filter(|(_, e)| e.holds == Some(true)).count();
    let ci95 = wilson(k, n);
    let mut heads: Vec<f64> = judged
        .iter()
        .map(|(_, e)| e.headline)
        .filter(|h| h.is_finite())
        .collect();
    heads.sort_by(f64::total_cmp);
    let median = super::median_of_sorted(&heads);
    // worst: a failing geometry first, then the headline furthest on the claim's losing side
    let worst = judged
        .iter()
        .min_by(|a, b| {
            let rank = |x: &(Option<usize>, Eval)| {
                let h = if spec.higher_is_better {
                    x.1.headline
                } else {
                    -x.1.headline
                };
                (
                    x.1.holds == Some(true),
                    if h.is_nan() { f64::INFINITY } else { h },
                )
            };
            let (ra, rb) = (rank(a), rank(b));
            ra.0.cmp(&rb.0).then(ra.1.total_cmp(&rb.1))
        })
        .expect("non-empty");
    let worst_id = worst.0.map(|k| format!("scenario={k}")).unwrap_or_default();
    let holds = if spec.evidence == Evidence::ByConstruction {
        Some(k == n)
    } else if ci95[0] > 0.5 {
        Some(true)
    } else if ci95[1] < 0.5 {
        Some(false)
    } else {
        None
    };
    row(
        format!("worst ({worst_id}): {}", worst.1.numbers),
        holds,
        Some(Family {
            n,
            fraction: k as f64 / n as f64,
            ci95,
            median,
            worst: worst_id,
        }),
    )
}

/// Markdown table of one experiment's claims.
pub fn markdown(claims: &[Claim]) -> String {
    let mut s = String::from(
        "| claim | variant | our numbers | geometries holding (95 % interval) | verdict |\n|---|---|---|---|---|\n",
    );
    for c in claims {
        let verdict = match (c.evidence, c.holds) {
            (Evidence::ByConstruction, Some(true)) => "by construction (checked)",
            (Evidence::ByConstruction, _) => "**construction violated**",
            (_, Some(true)) => "holds",
            (_, Some(false)) => "**fails**",
            (_, None) if c.family.is_some() => "undecided",
            (_, None) => "not evaluated",
        };
        let family = match &c.family {
            Some(f) => format!(
                "{:.0} % of {} [{:.0}, {:.0} %]; median headline {:.3}",
                100.0 * f.fraction,
                f.n,
                100.0 * f.ci95[0],
                100.0 * f.ci95[1],
                f.median
            ),
            None => "one geometry".into(),
        };
        s.push_str(&format!(
            "| {} | {} | {} | {family} | {verdict} |\n",
            c.claim,
            c.variant.as_deref().unwrap_or("file"),
            c.numbers
        ));
    }
    s
}

/// `claims.json`: `{"<experiment>": [{"id", "claim", "variant", "evidence", "numbers", "headline", "holds",
/// and for families "n", "fraction", "ci95", "median", "worst"}, …]}`, experiments sorted.
pub fn json(claims: &BTreeMap<String, Vec<Claim>>) -> String {
    serde_json::to_string_pretty(claims).unwrap_or_else(|_| "{}".into()) + "\n"
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_interval_matches_the_closed_form_values() {
        // k = 0 of n = 50: [0, z²/(n + z²)]
        let z2 = 1.959963984540054f64.powi(2);
        let [lo, hi] = wilson(0, 50);
        assert_eq!(lo, 0.0);
        assert!((hi - z2 / (50.0 + z2)).abs() < 1e-12, "{hi}");
        // symmetric about ½ for k = n/2, and the tabulated value for 25 of 50
        let [lo, hi] = wilson(25, 50);
        assert!((lo + hi - 1.0).abs() < 1e-12);
        assert!((lo - 0.3664).abs() < 1e-4, "{lo}");
        assert_eq!(wilson(50, 50)[1], 1.0);
        assert!(wilson(0, 0)[0].is_nan());
    }
}
