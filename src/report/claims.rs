//! The paper's claims, each evaluated from the simulated runs of one experiment (never asserted): claim, our
//! numbers, verdict. Every experiment that declares `claims = "single_task"` (claims 1–6) or
//! `claims = "hierarchy"` (claims 5 and 7) is evaluated with its own α_min and segment labels. Thresholds are
//! stated in the claim text so that a reader can disagree with them; every verdict can be recomputed from
//! `metrics.json` (and, for claims 4 and 5, the traces).

use super::fronts;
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

/// The verdict of one claim on one geometry: its text, our numbers, whether it holds and its headline number.
#[derive(Clone, Debug, PartialEq)]
struct Eval {
    numbers: String,
    holds: Option<bool>,
    /// the number the verdict turns on (its meaning is in [`Claim::headline`])
    headline: f64,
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
    pub across: Option<super::multiverse::Across>,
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

/// Share of the NS gap to H_d that a law must close on a segment for claim 2 to count it as a decrease.
pub const MIN_GAP_CLOSED: f64 = 0.25;
/// Relative difference of segment durations above which TS_G and TS_GH "differ" (claim 4).
pub const DURATION_TOL: f64 = 0.01;
/// Largest per-step change of α that counts as continuous (claim 5).
pub const MAX_ALPHA_STEP: f64 = 0.05;
/// Multiples of a level's ε over which claim 7 judges the convergence instant.
pub const EPS_SWEEP: [f64; 5] = [0.1, 0.3, 1.0, 3.0, 10.0];
/// Segments the paper discusses in claims 1–2.
const PAPER_SEGMENTS: [&str; 2] = ["1→3", "3→4"];
const TS: [&str; 3] = ["ts_g", "ts_gh", "ts_hd"];

/// The runs of one geometry of one variant of one experiment.
struct Runs<'a> {
    cases: &'a [&'a CaseResult],
    /// labels of the segments claims 1 and 4 judge (None: every segment)
    segments: Option<&'a [String]>,
}

impl<'a> Runs<'a> {
    /// The 1-based segments of `c` that claims 1 and 4 judge.
    fn judged(&self, c: &CaseResult) -> Vec<usize> {
        (1..=c.segment_labels.len())
            .filter(|k| {
                self.segments
                    .is_none_or(|set| set.contains(&c.segment_labels[k - 1]))
            })
            .collect()
    }
    /// The run of a method at the file's (or the variant's) own parameters.
    fn base(&self, method: &str) -> Option<&'a CaseResult> {
        self.cases
            .iter()
            .copied()
            .find(|c| c.key.method == method && c.key.sweep.is_empty())
    }
    /// The base run and every sweep point of a method.
    fn all(&self, method: &str) -> Vec<&'a CaseResult> {
        self.cases
            .iter()
            .copied()
            .filter(|c| c.key.method == method)
            .collect()
    }
}

fn eval(numbers: String, holds: Option<bool>, headline: f64) -> Eval {
    Eval {
        numbers,
        holds,
        headline,
    }
}

fn missing() -> Eval {
    eval("cases not run".into(), None, f64::NAN)
}

/// 1-based segment number (the `@segK` suffix) of a labelled segment.
fn seg(c: &CaseResult, label: &str) -> Option<usize> {
    c.segment_labels
        .iter()
        .position(|l| l == label)
        .map(|i| i + 1)
}

/// A claim's fixed parts: id, text, evidence kind, headline meaning and whether a higher headline is better.
struct Spec {
    id: &'static str,
    text: &'static str,
    evidence: Evidence,
    headline: &'static str,
    higher_is_better: bool,
    run: fn(&Runs, f64) -> Eval,
}

fn specs(set: ClaimSet) -> Vec<Spec> {
    let all = [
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
    ];
    let ids: &[&str] = match set {
        ClaimSet::SingleTask => &["1", "2", "3", "3_2pct", "3_5pct", "4", "5", "6"],
        ClaimSet::Hierarchy => &["5", "7"],
    };
    all.into_iter().filter(|s| ids.contains(&s.id)).collect()
}

/// How claim `id` of `set` counts (an outcome when the id is unknown).
pub fn evidence_of(set: ClaimSet, id: &str) -> Evidence {
    specs(set)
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
    let mut scenarios: Vec<Option<usize>> = mine.iter().map(|c| c.key.scenario).collect();
    scenarios.sort();
    scenarios.dedup();
    scenarios
        .into_iter()
        .map(|k| {
            (
                k,
                mine.iter()
                    .copied()
                    .filter(|c| c.key.scenario == k)
                    .collect(),
            )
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
) -> Vec<(&'static str, Vec<Option<bool>>)> {
    specs(set)
        .iter()
        .map(|spec| {
            let holds = groups
                .iter()
                .map(|(_, g)| (spec.run)(&Runs { cases: g, segments }, alpha_min).holds)
                .collect();
            (spec.id, holds)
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

const CLAIM1: &str = "(1) NS without TS: m_u rises over the largest portion of the motion in all motion segments \
                      (Ḣ > 0 on more than half of each segment's path progress σ, `hdot_pos_frac_sigma@segK`)";

fn claim1(r: &Runs) -> Eval {
    let Some(ns) = r.base("ns") else {
        return missing();
    };
    let fracs: Vec<(String, f64)> = r
        .judged(ns)
        .into_iter()
        .map(|k| {
            (
                ns.segment_labels[k - 1].clone(),
                ns.metric(&format!("hdot_pos_frac_sigma@seg{k}")),
            )
        })
        .collect();
    let numbers = fracs
        .iter()
        .map(|(l, f)| format!("{l} {:.0} %", 100.0 * f))
        .collect::<Vec<_>>()
        .join(", ");
    let least = fracs.iter().map(|f| f.1).fold(f64::INFINITY, f64::min);
    eval(
        format!("Ḣ > 0 over σ: {numbers}"),
        Some(fracs.iter().all(|(_, f)| *f > 0.5)),
        least,
    )
}

const CLAIM2: &str = "(2) every TS law lowers m_u significantly on 1→3 and 3→4, at the price of extra cycle time: \
                      each law closes at least 25 % of NS's mean gap to H_d over σ on both segments \
                      ((h_NS − h_TS) / gap_NS with h the mean m_u over σ; a quarter of the way from NS to m_u,d is \
                      the least a reader of Fig. 3 would call a significant decrease, and a share does not \
                      depend on how close NS already is to H_d) and takes longer than NS (the decrease in grams, \
                      and each law's share at matched extra time read off its sweep, shown beside)";

fn claim2(r: &Runs) -> Eval {
    let (Some(ns), Some(ts)) = (
        r.base("ns"),
        TS.iter().map(|m| r.base(m)).collect::<Option<Vec<_>>>(),
    ) else {
        return missing();
    };
    let Some(segs) = PAPER_SEGMENTS
        .iter()
        .map(|l| seg(ns, l))
        .collect::<Option<Vec<_>>>()
    else {
        return missing();
    };
    let h = |c: &CaseResult, k: usize| c.metric(&format!("h_mean_sigma@seg{k}"));
    let gap = |c: &CaseResult, k: usize| c.metric(&format!("hd_gap_mean_sigma@seg{k}"));
    let mut nums = vec![format!(
        "NS: m_u {} kg, gap to H_d {} kg",
        segs.iter()
            .map(|k| format!("{:.3}", h(ns, *k)))
            .collect::<Vec<_>>()
            .join(" / "),
        segs.iter()
            .map(|k| format!("{:.4}", gap(ns, *k)))
            .collect::<Vec<_>>()
            .join(" / ")
    )];
    let mut short = Vec::new();
    let mut slower = true;
    let mut least = f64::INFINITY;
    for (m, t) in TS.iter().zip(&ts) {
        let mut parts = Vec::new();
        for (k, label) in segs.iter().zip(PAPER_SEGMENTS) {
            let closed = (h(ns, *k) - h(t, *k)) / gap(ns, *k);
            least = least.min(if closed.is_nan() {
                f64::NEG_INFINITY
            } else {
                closed
            });
            parts.push(format!(
                "{:.3} kg ({:.0} % closed, {:+.1} g)",
                h(t, *k),
                100.0 * closed,
                1e3 * (h(t, *k) - h(ns, *k))
            ));
            if closed.is_nan() || closed < MIN_GAP_CLOSED {
                short.push(format!("{m} on {label}"));
            }
        }
        slower &= t.metric("cycle_time") > ns.metric("cycle_time");
        nums.push(format!(
            "{m}: {}, +{:.0} % time",
            parts.join(" / "),
            t.metric("extra_time_pct")
        ));
    }
    if !short.is_empty() {
        nums.push(format!("below 25 %: {}", short.join(", ")));
    }
    nums.push(matched_time(r, ns, &ts, &segs));
    eval(nums.join("; "), Some(short.is_empty() && slower), least)
}

/// Claim 2 at matched extra time: each law's share of NS's gap closed on `segs`, read off the lower envelope of
/// its sweep (cycle time, mean m_u over σ on the segment) at the cycle time of the law whose own gains are the
/// fastest, so every law is compared at the same extra time (not part of the verdict).
fn matched_time(r: &Runs, ns: &CaseResult, ts: &[&CaseResult], segs: &[usize]) -> String {
    let at = ts
        .iter()
        .map(|c| c.metric("cycle_time"))
        .fold(f64::INFINITY, f64::min);
    let extra = 100.0 * (at / ns.metric("cycle_time") - 1.0);
    let mut parts = Vec::new();
    for m in TS {
        let mut each = Vec::new();
        for k in segs {
            let env =
                fronts::lower_envelope(&fronts::front(&r.all(m), &format!("h_mean_sigma@seg{k}")));
            let covered = env.len() >= 2 && env[0].0 <= at && at <= env[env.len() - 1].0;
            let gap = ns.metric(&format!("hd_gap_mean_sigma@seg{k}"));
            let h_ns = ns.metric(&format!("h_mean_sigma@seg{k}"));
            each.push(if covered {
                let h = fronts::interpolate(&env, at);
                format!(
                    "{:.0} % ({:+.1} g)",
                    100.0 * (h_ns - h) / gap,
                    1e3 * (h - h_ns)
                )
            } else {
                "outside its front".into()
            });
        }
        parts.push(format!("{m} {}", each.join(" / ")));
    }
    format!(
        "at matched extra time +{extra:.0} % (sweep envelopes): {}",
        parts.join(", ")
    )
}

const CLAIM3: &str = "(3) TS_Hd keeps m_u closest to H_d at equal cycle time: over every cycle time both gain-sweep \
                      fronts cover, its mean gap to H_d over σ is below TS_G's and TS_GH's (each front the lower \
                      envelope of its sweep points, linear between them; also given within 2 % and 5 % of NS's \
                      gap, and on the sweeps joined as they are)";

const CLAIM3_TOLERANT: &str =
    "(3) as above, with a tolerance: TS_Hd's envelope counts as lower where it is below the \
                               other law's plus the stated fraction of NS's mean gap to H_d over σ";

/// Claim (3) on the envelopes with a tolerance of `tol` × NS's gap.
fn claim3_within(r: &Runs, tol: f64) -> Eval {
    let ns_gap = r
        .base("ns")
        .map_or(f64::NAN, |c| c.metric("hd_gap_mean_sigma"));
    let raw = |m: &str| fronts::lower_envelope(&fronts::front(&r.all(m), "hd_gap_mean_sigma"));
    let hd = raw("ts_hd");
    let mut nums = Vec::new();
    let mut least = f64::INFINITY;
    for m in ["ts_g", "ts_gh"] {
        let Some((f, lo, hi)) = fronts::lower_fraction(&hd, &raw(m), tol * ns_gap) else {
            return missing();
        };
        least = least.min(f);
        nums.push(format!(
            "vs {m}: lower or within {:.4} kg on {:.0} % of {lo:.2}–{hi:.2} s",
            tol * ns_gap,
            100.0 * f
        ));
    }
    eval(nums.join("; "), Some(least == 1.0), least)
}

fn claim3(r: &Runs) -> Eval {
    let ns_gap = r
        .base("ns")
        .map_or(f64::NAN, |c| c.metric("hd_gap_mean_sigma"));
    let raw = |m: &str| fronts::front(&r.all(m), "hd_gap_mean_sigma");
    let hd = fronts::lower_envelope(&raw("ts_hd"));
    let mut nums = Vec::new();
    let mut holds = true;
    let mut least = f64::INFINITY;
    for m in ["ts_g", "ts_gh"] {
        let other = fronts::lower_envelope(&raw(m));
        let Some((f, lo, hi)) = fronts::lower_fraction(&hd, &other, 0.0) else {
            return missing();
        };
        let within =
            |tol: f64| fronts::lower_fraction(&hd, &other, tol * ns_gap).map_or(f64::NAN, |v| v.0);
        let joined = fronts::lower_fraction(&raw("ts_hd"), &raw(m), 0.0).map_or(f64::NAN, |v| v.0);
        holds &= f == 1.0;
        least = least.min(f);
        nums.push(format!(
            "vs {m}: lower on {:.0} % of {lo:.2}–{hi:.2} s (within 2 % of NS's gap {:.0} %, 5 % {:.0} %; sweeps \
             joined as they are {:.0} %)",
            100.0 * f,
            100.0 * within(0.02),
            100.0 * within(0.05),
            100.0 * joined
        ));
    }
    let rising: Vec<String> = ["ts_hd", "ts_g", "ts_gh"]
        .iter()
        .map(|m| format!("{m} {}", fronts::rising_points(&raw(m))))
        .collect();
    nums.push(format!(
        "sweep points above the envelope (a front that rises with cycle time): {}",
        rising.join(", ")
    ));
    let widest = ["ts_hd", "ts_g", "ts_gh"]
        .iter()
        .flat_map(|m| {
            raw(m)
                .windows(2)
                .map(|w| w[1].0 - w[0].0)
                .collect::<Vec<_>>()
        })
        .fold(0.0, f64::max);
    nums.push(format!(
        "widest gap between neighbouring sweep points {widest:.2} s"
    ));
    eval(nums.join("; "), Some(holds), least)
}

/// σ at which TS_GH first saw h′_n < 0 on segment k (0-based; 0 for its rest), if it did.
fn first_concave_sigma(gh: &CaseResult, k: usize) -> Option<f64> {
    gh.samples
        .iter()
        .find(|s| s.segment == k && s.curvature.is_some_and(|c| c < 0.0))
        .map(|s| s.sigma)
}

const CLAIM4: &str = "(4) the performance of TS_G and TS_GH is identical for all motion segments except 3→4 \
                      (segment durations within 1 %; where TS_GH's h′_n < 0 is shown as the mechanism)";

fn claim4(r: &Runs) -> Eval {
    let (Some(g), Some(gh)) = (r.base("ts_g"), r.base("ts_gh")) else {
        return missing();
    };
    let n = g.segment_labels.len();
    let differing: Vec<usize> = r
        .judged(g)
        .into_iter()
        .filter(|k| {
            let (a, b) = (
                g.metric(&format!("duration@seg{k}")),
                gh.metric(&format!("duration@seg{k}")),
            );
            (a - b).abs() > DURATION_TOL * a.max(b)
        })
        .collect();
    let concave: Vec<(usize, f64)> = (1..=n)
        .filter_map(|k| first_concave_sigma(gh, k - 1).map(|s| (k, s)))
        .collect();
    let label = |k: usize| g.segment_labels[k - 1].clone();
    let list = |v: Vec<String>| {
        if v.is_empty() {
            "none".to_string()
        } else {
            v.join(", ")
        }
    };
    let others = differing.iter().filter(|k| label(**k) != "3→4").count();
    eval(
        format!(
            "segments that differ: {}; h′_n < 0 on: {}; {:.2} s in all",
            list(differing.iter().map(|k| label(*k)).collect()),
            list(
                concave
                    .iter()
                    .map(|(k, s)| format!("{} (from σ = {s:.2})", label(*k)))
                    .collect()
            ),
            gh.metric("concave_time")
        ),
        Some(others == 0),
        others as f64,
    )
}

const CLAIM5: &str = "(5) α stays in [α_min, 1] and is continuous while the robot moves (largest per-step change \
                      between moving samples < 0.05; the paper's path has no rests, and under \
                      `scaling.in_rests = \"nominal\"` the clock steps between 1 and the law's α at a rest's ends, \
                      where the reference stands still) — by construction: the command is clipped and filtered, so \
                      this is a check, not evidence";

fn claim5(r: &Runs, alpha_min: f64) -> Eval {
    let ts: Vec<&CaseResult> = r
        .cases
        .iter()
        .copied()
        .filter(|c| c.key.method.starts_with("ts_"))
        .collect();
    if ts.is_empty() {
        return missing();
    }
    let alphas = || ts.iter().flat_map(|c| c.samples.iter().map(|s| s.alpha));
    let lo = alphas().fold(f64::INFINITY, f64::min);
    let hi = alphas().fold(f64::NEG_INFINITY, f64::max);
    let jump = ts
        .iter()
        .flat_map(|c| {
            c.samples
                .windows(2)
                .filter(|w| w[0].moving && w[1].moving)
                .map(|w| (w[1].alpha - w[0].alpha).abs())
        })
        .fold(0.0, f64::max);
    eval(
        format!(
            "by construction; α ∈ [{lo:.3}, {hi:.3}] over {} TS runs (α_min = {alpha_min}), largest step change {jump:.4}",
            ts.len()
        ),
        Some(lo >= alpha_min - 1e-12 && hi <= 1.0 && jump < MAX_ALPHA_STEP),
        jump,
    )
}

const CLAIM6: &str =
    "(6) time scaling leaves the geometry alone: path_dev_max of every TS law ≤ 2 × that of NS \
                      (along-path lag and its time shown beside)";

fn claim6(r: &Runs) -> Eval {
    let (Some(ns), Some(ts)) = (
        r.base("ns"),
        TS.iter().map(|m| r.base(m)).collect::<Option<Vec<_>>>(),
    ) else {
        return missing();
    };
    let show = |m: &str, c: &CaseResult| {
        format!(
            "{m} {:.1} µm (lag {:.1} mm, {:.1} ms)",
            c.metric("path_dev_max") * 1e6,
            c.metric("lag_max") * 1e3,
            c.metric("lag_time_max") * 1e3
        )
    };
    let base = ns.metric("path_dev_max");
    let mut nums = vec![show("NS", ns)];
    nums.extend(TS.iter().zip(&ts).map(|(m, c)| show(m, c)));
    let ratio = ts
        .iter()
        .map(|c| c.metric("path_dev_max") / base)
        .fold(0.0, f64::max);
    eval(
        nums.join("; "),
        Some(ts.iter().all(|c| c.metric("path_dev_max") <= 2.0 * base)),
        ratio,
    )
}

/// (σ, t) after which |H_l − H_{l,d}| stays within `eps` for the rest of the run, level 2 (`second`) or the
/// criterion level, from the samples; σ = 1 when that happens only after the motion, NaN if never.
fn settles(c: &CaseResult, second: bool, eps: f64) -> (f64, f64) {
    let gap = |s: &crate::run::Sample| if second { level2_gap(s) } else { s.h - s.hd };
    let last_moving = c.samples.iter().rposition(|s| s.moving);
    let mut at = None;
    for (i, s) in c.samples.iter().enumerate().rev() {
        if gap(s).abs() <= eps {
            at = Some((i, s));
        } else {
            break;
        }
    }
    match at {
        None => (f64::NAN, f64::NAN),
        Some((i, s)) => {
            let sigma = if s.moving {
                s.sigma
            } else if last_moving.is_some_and(|m| i > m) {
                1.0
            } else {
                0.0
            };
            (sigma, s.t)
        }
    }
}

/// H_2 − H_{2,d} of a sample (NaN without a second level).
fn level2_gap(s: &crate::run::Sample) -> f64 {
    match (s.h2, s.hd2) {
        (Some(h), Some(hd)) => h - hd,
        _ => f64::NAN,
    }
}

const CLAIM7: &str = "(7) both auxiliary levels converge to their local minima, and with time scaling they achieve \
                      better performance and converge faster: TS_Hd ends within ε of H_{l,d} on both levels, its \
                      mean gap over σ and its largest gap over σ ∈ [0.2, 0.95] are below NS's on both levels; \
                      the instant of convergence (in σ and in t) is shown for ε × 0.1 … 10";

fn claim7(r: &Runs) -> Eval {
    let (Some(n), Some(t)) = (r.base("ns"), r.base("ts_hd")) else {
        return missing();
    };
    let both =
        |c: &CaseResult, k: &str| [c.metric(&format!("h2_{k}")), c.metric(&format!("h3_{k}"))];
    let (gn, gt) = (both(n, "gap_mean_sigma"), both(t, "gap_mean_sigma"));
    let (bn, bt) = (both(n, "gap_max_band"), both(t, "gap_max_band"));
    let eps = [n.metric("h2_converge_eps"), n.metric("h3_converge_eps")];
    let ends_within = |c: &CaseResult| {
        c.samples
            .last()
            .is_some_and(|s| level2_gap(s).abs() <= eps[0] && (s.h - s.hd).abs() <= eps[1])
    };
    let closer = gt[0] < gn[0] && gt[1] < gn[1];
    let tighter = bt[0] < bn[0] && bt[1] < bn[1];
    // the convergence instant over an ε sweep: how often TS is earlier, in σ and in t
    let (mut earlier_sigma, mut earlier_time, mut total) = (0, 0, 0);
    for (level, second) in [(0, true), (1, false)] {
        for f in EPS_SWEEP {
            let (sn, tn) = settles(n, second, f * eps[level]);
            let (st, tt) = settles(t, second, f * eps[level]);
            total += 1;
            earlier_sigma += usize::from(st < sn || (st.is_finite() && sn.is_nan()));
            earlier_time += usize::from(tt < tn || (tt.is_finite() && tn.is_nan()));
        }
    }
    let ratio = (bt[0] / bn[0]).max(bt[1] / bn[1]);
    eval(
        format!(
            "mean gap over σ level 2: NS {:.2e} → TS {:.2e}, level 3: {:.4} → {:.4} kg; largest gap over σ ∈ [0.2, 0.95] level 2: {:.2e} → {:.2e}, level 3: {:.4} → {:.4} kg; both end within ε: NS {}, TS {}; TS converges earlier for {earlier_sigma} of {total} (level, ε) pairs in σ, {earlier_time} of {total} in t",
            gn[0], gt[0], gn[1], gt[1], bn[0], bt[0], bn[1], bt[1],
            if ends_within(n) { "yes" } else { "no" },
            if ends_within(t) { "yes" } else { "no" },
        ),
        Some(ends_within(t) && closer && tighter),
        ratio,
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
