//! The fidelity table: every choice of ours that the paper does not make (or leaves open), why, and what the
//! alternative changes. Rows with a switch come from the experiments' `[[variants]]` and their numbers from the
//! runs of this report, so they cannot go stale; choices that cannot be switched in an experiment file are
//! listed after them with the reason.

use crate::run::CaseResult;
use std::fmt::Write;

/// Choices without a switch in the experiment file, and why they have none.
const FIXED_CHOICES: &str = include_str!("fidelity.md");

/// What the report needs of one declared variant.
#[derive(Clone, Debug)]
pub struct VariantInfo {
    pub name: String,
    /// the overrides as `key = value` (TOML)
    pub set: Vec<String>,
    pub deviation: String,
    pub why: String,
    /// metrics shown with and without the variant
    pub show: Vec<String>,
    /// the variant follows the paper's text more closely than the file
    pub paper: bool,
    /// claims are evaluated under the variant
    pub claims: bool,
    /// the `[multiverse]` axis and value label it was generated for
    pub axis: Option<(String, String)>,
}

/// Metrics a variant shows when it names none.
const DEFAULT_SHOW: [&str; 2] = ["cycle_time", "hd_gap_mean_sigma"];

/// Mean of `metric` over the scenarios (or the one geometry) of `method` among `cases`, paired with `other`:
/// only geometries present in both count. (file value, variant value, geometries)
fn paired_mean(
    file: &[&CaseResult],
    variant: &[&CaseResult],
    method: &str,
    metric: &str,
) -> (f64, f64, usize) {
    let (mut a, mut b, mut n) = (0.0, 0.0, 0usize);
    for v in variant
        .iter()
        .filter(|c| c.key.method == method && c.key.sweep.is_empty())
    {
        let Some(f) = file.iter().find(|c| {
            c.key.method == method && c.key.sweep.is_empty() && c.key.scenario == v.key.scenario
        }) else {
            continue;
        };
        let (x, y) = (f.metric(metric), v.metric(metric));
        if x.is_finite() && y.is_finite() {
            a += x;
            b += y;
            n += 1;
        }
    }
    if n == 0 {
        return (f64::NAN, f64::NAN, 0);
    }
    (a / n as f64, b / n as f64, n)
}

fn short(v: f64) -> String {
    if v == 0.0 || (1e-3..1e4).contains(&v.abs()) {
        format!("{v:.4}")
    } else {
        format!("{v:.3e}")
    }
}

/// The numbers of one variant: per method it runs, each shown metric as file → variant.
fn numbers(file: &[&CaseResult], variant: &[&CaseResult], show: &[String]) -> String {
    let mut methods: Vec<&str> = variant
        .iter()
        .filter(|c| c.key.sweep.is_empty())
        .map(|c| c.key.method.as_str())
        .collect();
    methods.sort();
    methods.dedup();
    let show: Vec<&str> = if show.is_empty() {
        DEFAULT_SHOW.to_vec()
    } else {
        show.iter().map(String::as_str).collect()
    };
    let mut parts = Vec::new();
    for m in methods {
        let mut per = Vec::new();
        let mut geometries = 0;
        for metric in &show {
            let (a, b, n) = paired_mean(file, variant, m, metric);
            if n > 0 {
                geometries = n;
                per.push(format!("{metric} {} → {}", short(a), short(b)));
            }
        }
        if per.is_empty() {
            parts.push(format!("{m}: no result"));
        } else if geometries > 1 {
            parts.push(format!("{m} (mean of {geometries}): {}", per.join(", ")));
        } else {
            parts.push(format!("{m}: {}", per.join(", ")));
        }
    }
    parts.join("; ")
}

/// The fidelity section of `reports/README.md`.
pub fn markdown(experiments: &[(String, Vec<VariantInfo>)], cases: &[CaseResult]) -> String {
    let mut s = String::from(
        "## Fidelity: where the simulation deviates from the paper\n\n\
         Every choice of ours that the paper does not make or leaves open, why, and what the alternative changes. \
         The rows below come from the experiments' `[[variants]]`: each alternative ran in this report (case ids \
         `<experiment>/<method>/variant=<name>…`), and its numbers are file → variant (means over the scenarios of \
         a family). A variant marked *paper* follows the paper's text more closely than the file.\n\n\
         | experiment | our choice | why | alternative (`--set`) | file → alternative |\n|---|---|---|---|---|\n",
    );
    for (name, variants) in experiments {
        let file: Vec<&CaseResult> = cases
            .iter()
            .filter(|c| &c.key.experiment == name && !c.is_variant())
            .collect();
        for v in variants {
            let mine: Vec<&CaseResult> = cases
                .iter()
                .filter(|c| &c.key.experiment == name && c.key.variant.as_ref() == Some(&v.name))
                .collect();
            let set = v
                .set
                .iter()
                .map(|kv| format!("`{kv}`"))
                .collect::<Vec<_>>()
                .join(", ");
            let _ = writeln!(
                s,
                "| `{name}` | {} | {} | {}{set} | {} |",
                v.deviation,
                v.why,
                if v.paper { "*paper*: " } else { "" },
                numbers(&file, &mine, &v.show)
            );
        }
    }
    s.push('\n');
    s.push_str(FIXED_CHOICES);
    s
}
