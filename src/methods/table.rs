//! The method table: every law and baseline described once. Validation, `tsbench list`, the figures, the reports,
//! the claims and the duration-matched reference all read it.
//!
//! An entry ([`MethodInfo`]) names the method, its [`Family`] (which input of the shared controller it changes),
//! its label and colour in figures, a one-line doc with its equation or source, the dotted key of the parameter
//! table it reads, where it runs ([`Runs`]) and how its parameters resolve into a [`Driver`] (its parameter
//! struct, with serde defaults and `validate()`). Adding a method is one file plus one line of [`builtin`]; a
//! study can also run a table of its own ([`MethodTable::with`]), which is how `tests/extending.rs` adds
//! methods from outside.

pub use super::spec::*;
use crate::scaling::laws::{ts_g, ts_gh, ts_hd, ts_hd_tank, ts_sync, Combine, LawGains};
use std::sync::Arc;

/// The methods a study may run.
#[derive(Clone, Debug)]
pub struct MethodTable {
    entries: Vec<MethodInfo>,
}

impl Default for MethodTable {
    fn default() -> Self {
        builtin()
    }
}

impl MethodTable {
    /// This table plus one more entry (replacing one of the same name).
    pub fn with(mut self, entry: MethodInfo) -> Self {
        self.entries.retain(|e| e.name != entry.name);
        self.entries.push(entry);
        self
    }

    pub fn entries(&self) -> &[MethodInfo] {
        &self.entries
    }

    pub fn get(&self, name: &str) -> Option<&MethodInfo> {
        self.entries.iter().find(|e| e.name == name)
    }

    pub fn names(&self) -> Vec<&'static str> {
        self.entries.iter().map(|e| e.name).collect()
    }

    /// Names allowed on a single-task (`hierarchy = false`) or hierarchy experiment.
    pub fn allowed(&self, hierarchy: bool) -> Vec<&'static str> {
        self.entries
            .iter()
            .filter(|e| e.runs_on(hierarchy).is_ok())
            .map(|e| e.name)
            .collect()
    }

    /// The entry of `name` if it runs on this kind of experiment, else why not.
    pub fn check(&self, name: &str, hierarchy: bool) -> Result<&MethodInfo, String> {
        let e = self.get(name).ok_or_else(|| {
            format!(
                "unknown method `{name}`; allowed: {}",
                self.allowed(hierarchy).join(", ")
            )
        })?;
        e.runs_on(hierarchy)
            .map_err(|why| format!("`{name}` cannot run on this experiment: {why}"))?;
        Ok(e)
    }

    /// Dotted parameter keys of every entry under `prefix` (e.g. "baselines."), for checking open tables.
    pub fn parameter_tables(&self, prefix: &str) -> Vec<&'static str> {
        let mut v: Vec<&'static str> = self
            .entries
            .iter()
            .filter_map(|e| e.params_key)
            .filter_map(|k| k.strip_prefix(prefix))
            .collect();
        v.sort();
        v.dedup();
        v
    }

    /// Style of a method in figures: (colour, label); methods outside the table get a neutral grey.
    pub fn style(&self, name: &str) -> ((u8, u8, u8), &'static str) {
        self.get(name)
            .map(|e| (e.colour, e.label))
            .unwrap_or(((90, 90, 90), "unlisted method"))
    }
}

/// `[scaling.laws.ts_deadline]`: TS_Hd's gains and the cycle-time budget.
#[derive(Clone, Copy, Debug, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
struct DeadlineParams {
    k_h: f64,
    k_hdot: f64,
    /// cycle-time budget [s]
    #[serde(default, skip_serializing_if = "Option::is_none")]
    budget: Option<f64>,
    /// budget as a percentage over the nominal cycle time [%]
    #[serde(default, skip_serializing_if = "Option::is_none")]
    budget_pct: Option<f64>,
}

fn deadline(r: &ResolveInput) -> Result<Resolved, String> {
    use crate::scaling::laws::ts_deadline::Deadline;
    let table = r
        .table
        .ok_or("missing: needs k_h, k_hdot and budget (or budget_pct)")?;
    let p: DeadlineParams = table
        .clone()
        .try_into()
        .map_err(|e: toml::de::Error| e.message().trim().to_string())?;
    let gains = LawGains {
        k_h: p.k_h,
        k_hdot: p.k_hdot,
    };
    gains.validate()?;
    let nominal = r.nominal_duration;
    let budget = match (p.budget, p.budget_pct) {
        (Some(b), None) => b,
        (None, Some(pct)) => nominal * (1.0 + pct / 100.0),
        _ => return Err("give exactly one of `budget` [s] and `budget_pct` [%]".into()),
    };
    let margin = Deadline::margin(r.filter_time_constant, r.alpha_min, r.dt);
    if !(budget.is_finite() && budget >= nominal + margin) {
        return Err(format!(
            "budget = {budget} s is infeasible: allowed: at least the nominal cycle time {nominal:.4} s plus the \
             filter margin {margin:.4} s"
        ));
    }
    let resolved = DeadlineParams {
        budget: Some(budget),
        budget_pct: None,
        ..p
    };
    Ok(Resolved {
        driver: Driver::Law {
            law: Arc::new(Deadline { budget, margin }),
            gains,
            combine: None,
        },
        params: to_json(&resolved),
    })
}

fn no_parameters() -> String {
    String::new()
}

fn law_gains() -> String {
    "k_h, k_hdot (required)".into()
}

fn reference(criterion: bool) -> Result<Resolved, String> {
    Ok(Resolved {
        driver: Driver::Reference { criterion },
        params: serde_json::Value::Null,
    })
}

const NEEDS_SINGLE_NULL_SPACE: &str =
    "h′_n is a second difference along the null space of the primary task alone; with [hierarchy] the \
     criterion's manifold also keeps the auxiliary levels fixed, which this law does not model";
const EQ_24_NEEDS_LEVELS: &str =
    "eq. 24 weights the α_i of several auxiliary levels; a single auxiliary task has one";

/// The built-in methods: the paper's references and laws, the ablation, the baselines.
pub fn builtin() -> MethodTable {
    let mut entries = references_and_laws();
    entries.extend(baselines());
    MethodTable { entries }
}

/// The paper's references (`nominal`, `ns`), its laws and the `ts_sync` ablation.
fn references_and_laws() -> Vec<MethodInfo> {
    vec![
            MethodInfo {
                name: "nominal",
                family: Family::Reference,
                label: "w/o NS, w/o TS",
                colour: (0, 0, 0),
                doc: "no null-space criterion (damping only), α = 1",
                params_key: None,
                runs: Runs::Everywhere,
                resolve: |_| reference(false),
                defaults: no_parameters,
            },
            MethodInfo {
                name: "ns",
                family: Family::Reference,
                label: "NS, w/o TS",
                colour: (150, 150, 150),
                doc: "null-space criterion control, α = 1 (gains: nullspace.k_ns, nullspace.d_ns)",
                params_key: None,
                runs: Runs::Everywhere,
                resolve: |_| reference(true),
                defaults: no_parameters,
            },
            MethodInfo {
                name: "ts_g",
                family: Family::Clock,
                label: "NS, TS_G",
                colour: (31, 90, 200),
                doc: "TS_G (eq. 12): e_H = |h_n|",
                params_key: Some("scaling.laws.ts_g"),
                runs: Runs::Everywhere,
                resolve: |r| law(r, Arc::new(ts_g::Gradient), None),
                defaults: law_gains,
            },
            MethodInfo {
                name: "ts_gh",
                family: Family::Clock,
                label: "NS, TS_GH",
                colour: (210, 40, 40),
                doc: "TS_GH (eq. 13–16): as TS_G, α = α_min where h′_n < 0 (probe distance scaling.hess_step)",
                params_key: Some("scaling.laws.ts_gh"),
                runs: Runs::SingleTaskOnly(NEEDS_SINGLE_NULL_SPACE),
                resolve: |r| law(r, Arc::new(ts_gh::GradientHessian), None),
                defaults: law_gains,
            },
            MethodInfo {
                name: "ts_hd",
                family: Family::Clock,
                label: "NS, TS_Hd",
                colour: (230, 180, 0),
                doc: "TS_Hd (eq. 17): e_H = H − H_d; with [hierarchy] one α_i per level, combined by hierarchy.combine (eq. 23/24)",
                params_key: Some("scaling.laws.ts_hd"),
                runs: Runs::Everywhere,
                resolve: |r| law(r, Arc::new(ts_hd::DesiredValue), None),
                defaults: law_gains,
            },
            MethodInfo {
                name: "ts_hd_weighted",
                family: Family::Clock,
                label: "NS, TS_Hd weighted",
                colour: (150, 80, 200),
                doc: "TS_Hd with α = Σ w_i α_i (eq. 24, hierarchy.weights); gains of scaling.laws.ts_hd",
                params_key: Some("scaling.laws.ts_hd"),
                runs: Runs::HierarchyOnly(EQ_24_NEEDS_LEVELS),
                resolve: |r| law(r, Arc::new(ts_hd::DesiredValue), Some(Combine::Weighted)),
                defaults: law_gains,
            },
            MethodInfo {
                name: "ts_deadline",
                family: Family::Clock,
                label: "TS_deadline (cycle-time budget)",
                colour: (90, 30, 120),
                doc: "beyond the paper: TS_Hd with α ≥ (T_nominal − τ + m)/(budget − t), so the cycle time meets a budget",
                params_key: Some("scaling.laws.ts_deadline"),
                runs: Runs::Everywhere,
                resolve: deadline,
                defaults: || "k_h, k_hdot (required); budget [s] or budget_pct [%] over nominal (one of the two)".into(),
            },
            MethodInfo {
                name: "ts_hd_tank",
                family: Family::Clock,
                label: "TS_Hd, energy tank",
                colour: (0, 110, 60),
                doc: "beyond the paper: TS_Hd with α̇ limited so the tank of the scaling's port P_α = α̇ẋᵀΛx′ never empties (initial energy scaling.tank_initial)",
                params_key: Some("scaling.laws.ts_hd_tank"),
                runs: Runs::Everywhere,
                resolve: |r| law(r, Arc::new(ts_hd_tank::TankLimited), None),
                defaults: law_gains,
            },
            MethodInfo {
                name: "ts_sync",
                family: Family::Clock,
                label: "TS_sync (ablation: e_Ḣ only)",
                colour: (240, 120, 20),
                doc: "ablation, not in the paper: e_H = 0, α from the synchronisation error (eq. 7) only",
                params_key: Some("scaling.laws.ts_sync"),
                runs: Runs::Everywhere,
                resolve: |r| law(r, Arc::new(ts_sync::SynchronisationOnly), None),
                defaults: law_gains,
            },
    ]
}

/// The baselines and the switch-triggered slowdown.
fn baselines() -> Vec<MethodInfo> {
    use super::{
        constant, floor, oracle, priority_switch, projector, qp_relax, qp_scaling, switch_slowdown,
    };
    vec![
            MethodInfo {
                name: "constant",
                family: Family::Clock,
                label: "constant α",
                colour: (140, 90, 40),
                doc: "α ≡ c, a uniform slowdown",
                params_key: Some("baselines.constant"),
                runs: Runs::Everywhere,
                resolve: constant::resolve,
                defaults: constant::defaults,
            },
            MethodInfo {
                name: "constant_matched",
                family: Family::Clock,
                label: "constant α, matched",
                colour: (90, 50, 10),
                doc: "α ≡ c with the cycle time of a reference method (Illinois regula falsi over whole runs)",
                params_key: Some("baselines.constant_matched"),
                runs: Runs::Everywhere,
                resolve: constant::resolve_matched,
                defaults: constant::matched_defaults,
            },
            MethodInfo {
                name: "constant_matched_moving",
                family: Family::Clock,
                label: "constant α while moving, matched",
                colour: (170, 120, 60),
                doc: "α ≡ c while the path moves, rests at their nominal time, with the cycle time of a reference method (none of its extra time is spent standing still)",
                params_key: Some("baselines.constant_matched"),
                runs: Runs::Everywhere,
                resolve: constant::resolve_matched_moving,
                defaults: constant::matched_defaults,
            },
            MethodInfo {
                name: "oracle",
                family: Family::Clock,
                label: "offline optimum",
                colour: (0, 190, 255),
                doc: "the best open-loop schedule α(τ) at a cycle-time budget (block-coordinate Nelder–Mead over whole runs; a bound, not a controller)",
                params_key: Some("baselines.oracle"),
                runs: Runs::Everywhere,
                resolve: oracle::resolve,
                defaults: oracle::defaults,
            },
            MethodInfo {
                name: "floor",
                family: Family::Clock,
                label: "floor (α ≡ α_min)",
                colour: (120, 120, 120),
                doc: "how low H can go at all: the mean over σ of the global minimum of H on each path pose's self-motion manifold (multistart), and the run at α ≡ α_min (a bound, not a controller)",
                params_key: Some("baselines.floor"),
                runs: Runs::SingleTaskOnly("the floor minimises over the primary task's self-motion manifold; a hierarchy's higher levels have no fixed values to hold there"),
                resolve: floor::resolve,
                defaults: floor::defaults,
            },
            MethodInfo {
                name: "qp_scaling",
                family: Family::Clock,
                label: "QP scaling",
                colour: (0, 150, 150),
                doc: "QP task scaling (Flacco/De Luca/Khatib SNS style); the clock advances by s*",
                params_key: Some("baselines.qp_scaling"),
                runs: Runs::Everywhere,
                resolve: qp_scaling::resolve,
                defaults: qp_scaling::defaults,
            },
            MethodInfo {
                name: "qp_relax",
                family: Family::SetPoint,
                label: "QP relaxation",
                colour: (200, 0, 150),
                doc: "QP task relaxation (soft primary task, NEO style); relaxed set-point x_r with ẋ_r = J q̇*",
                params_key: Some("baselines.qp_relax"),
                runs: Runs::Everywhere,
                resolve: qp_relax::resolve,
                defaults: qp_relax::defaults,
            },
            MethodInfo {
                name: "priority_switch",
                family: Family::SetPoint,
                label: "priority switching",
                colour: (100, 100, 255),
                doc: "P/C lexicographic 2-QP cascades blended by S(h) (Han & Park 2013; Kanoun 2011)",
                params_key: Some("baselines.priority_switch"),
                runs: Runs::Everywhere,
                resolve: priority_switch::resolve,
                defaults: priority_switch::defaults,
            },
            MethodInfo {
                name: "priority_switch_projector",
                family: Family::NullSpaceActivation,
                label: "priority switching (projector)",
                colour: (255, 120, 180),
                doc: "criterion torque through (1 − S(h))Nᵀ + S(h)I, same activation as priority_switch",
                params_key: Some("baselines.priority_switch"),
                runs: Runs::Everywhere,
                resolve: projector::resolve,
                defaults: priority_switch::defaults,
            },
            MethodInfo {
                name: "switch_slowdown",
                family: Family::Clock,
                label: "switch-triggered slowdown",
                colour: (128, 128, 0),
                doc: "the priority-switching activation drives the clock: α = 1 − S(h)(1 − α_min)",
                params_key: Some("baselines.priority_switch"),
                runs: Runs::Everywhere,
                resolve: switch_slowdown::resolve,
                defaults: priority_switch::defaults,
            },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_labels_and_colours_are_unique() {
        let t = builtin();
        let mut names = t.names();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), t.entries().len());
        let mut colours: Vec<_> = t.entries().iter().map(|e| e.colour).collect();
        colours.sort();
        colours.dedup();
        assert_eq!(colours.len(), t.entries().len());
        let mut labels: Vec<_> = t.entries().iter().map(|e| e.label).collect();
        labels.sort();
        labels.dedup();
        assert_eq!(labels.len(), t.entries().len());
    }

    #[test]
    fn unsupported_combinations_say_why() {
        let t = builtin();
        let e = t.check("ts_gh", true).unwrap_err();
        assert!(e.contains("h′_n"), "{e}");
        let e = t.check("ts_hd_weighted", false).unwrap_err();
        assert!(e.contains("eq. 24"), "{e}");
        let e = t.check("ts_bogus", false).unwrap_err();
        assert!(e.contains("allowed: nominal, ns"), "{e}");
        assert!(t.check("ts_hd", true).is_ok());
    }
}
