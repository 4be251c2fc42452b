//! What every claim check shares: the runs of one geometry, the verdict on it and the thresholds the claims'
//! texts state.

use crate::run::CaseResult;
use serde::Serialize;

/// The verdict of one claim on one geometry: its text, our numbers, whether it holds and its headline number.
#[derive(Clone, Debug, PartialEq)]
pub struct Eval {
    pub numbers: String,
    pub holds: Option<bool>,
    /// the number the verdict turns on (its meaning is in [`super::claims::Claim::headline`])
    pub headline: f64,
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
pub const PAPER_SEGMENTS: [&str; 2] = ["1→3", "3→4"];
pub const TS: [&str; 3] = ["ts_g", "ts_gh", "ts_hd"];
/// The runs of one geometry of one variant of one experiment.
pub struct Runs<'a> {
    pub cases: &'a [&'a CaseResult],
    /// labels of the segments claims 1 and 4 judge (None: every segment)
    pub segments: Option<&'a [String]>,
}

impl<'a> Runs<'a> {
    /// The 1-based segments of `c` that claims 1 and 4 judge.
    pub fn judged(&self, c: &CaseResult) -> Vec<usize> {
        (1..=c.segment_labels.len())
            .filter(|k| {
                self.segments
                    .is_none_or(|set| set.contains(&c.segment_labels[k - 1]))
            })
            .collect()
    }
    /// The run of a method at the file's (or the variant's) own parameters.
    pub fn base(&self, method: &str) -> Option<&'a CaseResult> {
        self.cases
            .iter()
            .copied()
            .find(|c| c.key.method == method && c.key.sweep.is_empty())
    }
    /// The base run and every sweep point of a method.
    pub fn all(&self, method: &str) -> Vec<&'a CaseResult> {
        self.cases
            .iter()
            .copied()
            .filter(|c| c.key.method == method)
            .collect()
    }
}

pub fn eval(numbers: String, holds: Option<bool>, headline: f64) -> Eval {
    Eval {
        numbers,
        holds,
        headline,
    }
}

pub fn missing() -> Eval {
    eval("cases not run".into(), None, f64::NAN)
}

/// 1-based segment number (the `@segK` suffix) of a labelled segment.
pub fn seg(c: &CaseResult, label: &str) -> Option<usize> {
    c.segment_labels
        .iter()
        .position(|l| l == label)
        .map(|i| i + 1)
}

/// The share of geometries where a claim holds at one value of one axis.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AxisValue {
    pub axis: String,
    pub value: String,
    /// the file's own choice on this axis
    pub own: bool,
    /// geometries judged (0: the claim cannot be judged there, e.g. claim 3 without sweeps)
    pub n: usize,
    pub fraction: f64,
    /// Wilson score interval, 95 %
    pub ci95: [f64; 2],
}

/// A claim across the design.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Across {
    /// "holds", "fails", "depends on ⟨axes⟩", "depends on the geometry", "by construction (checked)" or
    /// "by construction violated"
    pub verdict: String,
    /// settings of the design (the file's and each changed one) the claim is judged under
    pub settings: usize,
    /// mean over geometries of the share of settings under which the claim holds
    pub robustness: f64,
    /// percentile-bootstrap 95 % interval of `robustness` over geometries
    pub robustness_ci95: [f64; 2],
    pub sensitivity: Vec<AxisValue>,
    /// the calibrated setting (`[calibration]`) and the share of the out-of-sample geometries where the claim
    /// holds at it (axis: "calibrated", value: the setting)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub calibrated: Option<AxisValue>,
}
