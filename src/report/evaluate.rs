//! What the reports are made of, evaluated once from the cases: each experiment as the reports see it, and its
//! comparisons, headroom, calibration and claims (rendered by `tables` and written by `write`).

use crate::report::claims;
use crate::run::CaseResult;

/// One experiment as the reports see it.
pub struct ExperimentInfo {
    pub name: String,
    /// its file, relative to the crate root where possible
    pub file: String,
    pub hierarchy: bool,
    /// the claims it tests
    pub claims: Option<claims::ClaimSet>,
    /// its `scaling.alpha_min`
    pub alpha_min: f64,
    /// whether it is a scenario study (paired comparisons)
    pub scenarios: bool,
    /// its robot (built-in name or URDF path)
    pub robot: String,
    /// its declared variants (`[[variants]]`)
    pub variants: Vec<super::fidelity::VariantInfo>,
    /// the joints it simulates, in order
    pub joints: Vec<String>,
    /// the movable URDF joints it holds still, with their values and why
    pub held: Vec<crate::robot::select::HeldJoint>,
    /// its design over the choices the paper leaves open
    pub multiverse: Option<crate::study::experiment::MultiverseConfig>,
    /// its predicates from the paper's description of its figures
    pub calibration: Option<crate::study::experiment::CalibrationConfig>,
    /// its declared gain sweeps
    pub sweeps: Vec<crate::study::experiment::SweepConfig>,
}

/// The calibration of one experiment's runs (None without `[calibration]` and `[multiverse]`).
pub fn calibrate(
    e: &ExperimentInfo,
    mine: &[&CaseResult],
) -> Option<super::calibration::Calibration> {
    let (cal, mv) = (e.calibration.as_ref()?, e.multiverse.as_ref()?);
    let design = super::multiverse::design(mv, &e.variants);
    Some(super::calibration::calibrate(cal, mine, &design.variants))
}

/// Every experiment's calibration, by name.
pub fn evaluate_calibrations(
    ctx: &ReportContext,
    cases: &[CaseResult],
) -> std::collections::BTreeMap<String, super::calibration::Calibration> {
    ctx.experiments
        .iter()
        .filter_map(|e| {
            let mine: Vec<&CaseResult> = cases
                .iter()
                .filter(|c| c.key.experiment == e.name)
                .collect();
            Some((e.name.clone(), calibrate(e, &mine)?))
        })
        .collect()
}

/// The claims of a file row set that carry a design, by id.
pub fn across_of(
    rows: &[claims::Claim],
) -> std::collections::BTreeMap<String, super::multiverse::Across> {
    rows.iter()
        .filter_map(|r| r.across.clone().map(|a| (r.id.clone(), a)))
        .collect()
}

impl ExperimentInfo {
    /// The segment labels claims 1 and 4 judge at the file's setting (None: every segment).
    pub fn judged_segments(&self) -> Option<&[String]> {
        let m = self.multiverse.as_ref()?;
        m.segments.get(m.judged.as_ref()?).map(|v| v.as_slice())
    }
}

/// What `reports/README.md` needs besides the cases.
pub struct ReportContext<'a> {
    pub command: &'a str,
    /// the tool's version (`CARGO_PKG_VERSION`)
    pub version: &'static str,
    pub experiments: Vec<ExperimentInfo>,
}

/// The paired comparisons of every study (over its scenarios, or its one path), by experiment name.
pub fn evaluate_comparisons(
    ctx: &ReportContext,
    cases: &[CaseResult],
) -> std::collections::BTreeMap<String, Vec<super::comparisons::Pair>> {
    ctx.experiments
        .iter()
        .map(|e| {
            let mine: Vec<&CaseResult> = cases
                .iter()
                .filter(|c| c.key.experiment == e.name && !c.is_variant())
                .collect();
            let mut pairs = super::comparisons::compare(&mine);
            pairs.extend(super::comparisons::compare_equal_time(&mine));
            (e.name.clone(), pairs)
        })
        .filter(|(_, pairs)| !pairs.is_empty())
        .collect()
}

/// Whether any pair of a study has an interval (its forest plot is drawn).
pub fn has_intervals(pairs: &[super::comparisons::Pair]) -> bool {
    pairs
        .iter()
        .any(|p| p.n >= super::comparisons::MIN_INTERVAL_N)
}

/// The headroom summary of every scenario study that has oracle cases, by experiment name.
pub fn evaluate_study_headroom(
    ctx: &ReportContext,
    cases: &[CaseResult],
) -> std::collections::BTreeMap<String, Vec<super::headroom_study::HeadroomSummary>> {
    ctx.experiments
        .iter()
        .filter(|e| e.scenarios)
        .filter_map(|e| {
            let mine: Vec<&CaseResult> = cases
                .iter()
                .filter(|c| c.key.experiment == e.name)
                .collect();
            let rows = super::headroom_study::evaluate_study(&mine);
            (!rows.is_empty()).then(|| (e.name.clone(), rows))
        })
        .collect()
}

/// The cross-robot rows of the scenario studies in `comparisons`.
pub fn across_robots(
    ctx: &ReportContext,
    comparisons: &std::collections::BTreeMap<String, Vec<super::comparisons::Pair>>,
) -> Vec<super::comparisons::RobotRow> {
    let studies: std::collections::BTreeMap<String, Vec<super::comparisons::Pair>> = comparisons
        .iter()
        .filter(|(name, _)| {
            ctx.experiments
                .iter()
                .any(|e| &e.name == *name && e.scenarios)
        })
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
    super::comparisons::across_robots(&studies, |name| {
        ctx.experiments
            .iter()
            .find(|e| e.name == name)
            .map(|e| e.robot.clone())
            .unwrap_or_default()
    })
}

/// The claims of every experiment that declares some, by experiment name (judged at the calibrated setting of
/// `calibrations`, [`evaluate_calibrations`], where an experiment has one).
pub fn evaluate_claims(
    ctx: &ReportContext,
    cases: &[CaseResult],
    calibrations: &std::collections::BTreeMap<String, super::calibration::Calibration>,
) -> std::collections::BTreeMap<String, Vec<claims::Claim>> {
    ctx.experiments
        .iter()
        .filter_map(|e| {
            let set = e.claims?;
            let mine: Vec<&CaseResult> = cases
                .iter()
                .filter(|c| c.key.experiment == e.name)
                .collect();
            let variants: Vec<String> = e
                .variants
                .iter()
                .filter(|v| v.claims && !v.generated)
                .map(|v| v.name.clone())
                .collect();
            let mut rows =
                claims::evaluate(set, e.alpha_min, &mine, &variants, e.judged_segments());
            if let Some(cfg) = &e.multiverse {
                let design = super::multiverse::design(cfg, &e.variants);
                let tuned =
                    super::claims_tuned::Tuning::of(&design.variants, &cfg.sweeps, &e.sweeps).map(
                        |t| super::claims_tuned::judge(&t, e.alpha_min, &mine, e.judged_segments()),
                    );
                let across = super::multiverse::judge(
                    set,
                    e.alpha_min,
                    &mine,
                    &design,
                    calibrations.get(&e.name),
                    tuned.as_ref(),
                );
                rows.extend(tuned.into_iter().flat_map(|t| t.rows));
                for r in rows.iter_mut().filter(|r| r.variant.is_none()) {
                    r.across = across.get(&r.id).cloned();
                }
            }
            Some((e.name.clone(), rows))
        })
        .collect()
}
