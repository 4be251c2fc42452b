//! Extending tsbench. A criterion is one file plus one registry line (`src/control/criteria/joint_limits.rs`
//! was added that way); a law or a baseline is one file plus one line of the method table. Here the "file" is
//! this test and the "line" is [`MethodTable::with`]: a law with its own parameters, a baseline with its own
//! parameters, and a law on the hierarchy, each run through the unchanged pipeline. The experiments are the
//! shipped files with typed overrides (`--set` in the CLI), never edited as text.

mod common;
use common::*;
use nalgebra::{DVector, Vector3};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use tsbench::control::criteria::{criterion_by_name, names};
use tsbench::control::{TaskSpace, TaskTerms};
use tsbench::methods::table::{
    parse, to_json, Driver, Family, MethodInfo, MethodTable, ResolveInput, Resolved, Runs,
};
use tsbench::methods::{BaselineMethod, Context, Input};
use tsbench::run::CaseResult;
use tsbench::scaling::laws::{LawGains, LawInputs, TimeScalingLaw};
use tsbench::study::{load_with, run_cases, Override};

// ---- a law with its own parameter: TS_Hd with a dead band on e_H -------------------------------------------

/// e_H = max(0, H − H_d − dead_band): TS_Hd that tolerates a gap of `dead_band` before it slows down.
struct DeadBand {
    dead_band: f64,
}

impl TimeScalingLaw for DeadBand {
    fn criterion_error(&self, x: &LawInputs) -> f64 {
        if x.h_d.is_finite() {
            (x.h - x.h_d - self.dead_band).max(0.0)
        } else {
            0.0
        }
    }
}

/// `[scaling.laws.ts_deadband]`: the two gains every law has, plus its own `dead_band`.
#[derive(Clone, Copy, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct DeadBandParams {
    k_h: f64,
    k_hdot: f64,
    /// tolerated gap [units of H]
    dead_band: f64,
}

fn resolve_dead_band(r: &ResolveInput) -> Result<Resolved, String> {
    let p: DeadBandParams = parse(r.table)?;
    let gains = LawGains {
        k_h: p.k_h,
        k_hdot: p.k_hdot,
    };
    gains.validate()?;
    if !(p.dead_band.is_finite() && p.dead_band >= 0.0) {
        return Err(format!("dead_band = {}: allowed: ≥ 0", p.dead_band));
    }
    Ok(Resolved {
        driver: Driver::Law {
            law: Arc::new(DeadBand {
                dead_band: p.dead_band,
            }),
            gains,
            combine: None,
        },
        params: to_json(&p),
    })
}

const DEAD_BAND: MethodInfo = MethodInfo {
    name: "ts_deadband",
    family: Family::Clock,
    label: "TS_Hd with dead band",
    colour: (10, 200, 200),
    doc: "TS_Hd with e_H = max(0, H − H_d − dead_band)",
    params_key: Some("scaling.laws.ts_deadband"),
    runs: Runs::Everywhere,
    resolve: resolve_dead_band,
    defaults: || "k_h, k_hdot, dead_band (required)".into(),
};

// ---- a baseline with its own parameters: a constant slowdown that starts late --------------------------------

/// α = 1 until the clock reaches `after`, then α ≡ c.
struct LateConstant {
    c: f64,
    after: f64,
}

impl BaselineMethod for LateConstant {
    fn decide(&mut self, ctx: &mut Context) -> Input {
        Input::Clock {
            alpha: if ctx.clock >= self.after { self.c } else { 1.0 },
            alpha_dot: 0.0,
        }
    }
}

/// `[baselines.late_constant]`.
#[derive(Clone, Copy, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
struct LateConstantParams {
    /// the constant [-]
    c: f64,
    /// clock time at which it starts [s]
    after: f64,
}

impl Default for LateConstantParams {
    fn default() -> Self {
        Self { c: 0.7, after: 0.0 }
    }
}

fn resolve_late(r: &ResolveInput) -> Result<Resolved, String> {
    let p: LateConstantParams = parse(r.table)?;
    if !(p.c >= r.alpha_min && p.c <= 1.0 && p.after.is_finite() && p.after >= 0.0) {
        return Err(format!(
            "c = {}, after = {}: allowed: c ∈ [alpha_min, 1], after ≥ 0",
            p.c, p.after
        ));
    }
    Ok(Resolved {
        driver: Driver::Baseline(Arc::new(move |_, _| {
            Box::new(LateConstant {
                c: p.c,
                after: p.after,
            })
        })),
        params: to_json(&p),
    })
}

const LATE_CONSTANT: MethodInfo = MethodInfo {
    name: "late_constant",
    family: Family::Clock,
    label: "constant α after a delay",
    colour: (200, 200, 10),
    doc: "α = 1 until the clock reaches `after`, then α ≡ c",
    params_key: Some("baselines.late_constant"),
    runs: Runs::Everywhere,
    resolve: resolve_late,
    defaults: || to_json(&LateConstantParams::default()).to_string(),
};

// ---- helpers ----------------------------------------------------------------------------------------------

fn experiment(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("experiments/{name}.toml"))
}

fn set(s: &str) -> Override {
    s.parse().unwrap()
}

fn run(file: &Path, table: &MethodTable, overrides: &[&str]) -> Vec<CaseResult> {
    let overrides: Vec<Override> = overrides.iter().map(|s| set(s)).collect();
    let loaded =
        load_with(&[file.to_path_buf()], table, &overrides).unwrap_or_else(|e| panic!("{e}"));
    run_cases(&loaded, false).unwrap()
}

fn assert_same_metrics(a: &CaseResult, b: &CaseResult) {
    assert_eq!(a.metrics.len(), b.metrics.len());
    for (k, v) in &a.metrics {
        assert_eq!(
            v.to_bits(),
            b.metrics[k].to_bits(),
            "{k}: {} vs {}",
            a.id,
            b.id
        );
    }
}

// ---- tests ------------------------------------------------------------------------------------------------

#[test]
fn joint_limit_criterion_is_registered_with_a_correct_gradient() {
    assert!(names().contains(&"joint_limits"));
    let crit = criterion_by_name("joint_limits").unwrap();
    let model = robot("lwr4");
    let mut terms = TaskTerms::new(&model, ee(&model), TaskSpace::Pose);
    let mut rng = Rng::new(61);
    let mut grad = DVector::zeros(7);
    let mut g2 = DVector::zeros(7);
    for _ in 0..5 {
        let q = rng.vector(7, -1.5, 1.5);
        terms.update_configuration(&model, &q).unwrap();
        let h = crit
            .evaluate(&model, &mut terms, &Vector3::x(), &mut grad)
            .unwrap();
        assert!(h > 0.0);
        for k in 0..7 {
            let eps = 1e-6;
            let mut hs = [0.0; 2];
            for (s, sign) in [-1.0, 1.0].iter().enumerate() {
                let mut qk = q.clone();
                qk[k] += sign * eps;
                terms.update_configuration(&model, &qk).unwrap();
                hs[s] = crit
                    .evaluate(&model, &mut terms, &Vector3::x(), &mut g2)
                    .unwrap();
            }
            assert!((grad[k] - (hs[1] - hs[0]) / (2.0 * eps)).abs() < 1e-8);
        }
    }
}

#[test]
fn an_experiment_runs_the_laws_on_the_new_criterion() {
    let cases = run(
        &experiment("lwr_pick_place"),
        &MethodTable::default(),
        &[
            r#"criterion="joint_limits""#,
            "path.start_at_minimum=false",
            r#"methods=["ns","ts_hd"]"#,
            "sweeps=[]",
            "variants=[]",
        ],
    );
    assert_eq!(cases.len(), 2);
    for c in &cases {
        assert!(
            c.metrics["h_mean_sigma"].is_finite() && c.metrics["hd_fail_count"] == 0.0,
            "{}",
            c.id
        );
    }
    assert!(
        cases[1].metrics["hd_gap_mean_sigma"] <= cases[0].metrics["hd_gap_mean_sigma"],
        "TS_Hd keeps closer to H_d"
    );
}

#[test]
fn a_law_with_its_own_parameters_is_one_table_line() {
    let table = MethodTable::default().with(DEAD_BAND);
    // dead band 0: exactly TS_Hd, bit for bit; a huge dead band and no K_Ḣ: never slows down
    let cases = run(
        &experiment("lwr_pick_place"),
        &table,
        &[
            r#"methods=["ns","ts_hd","ts_deadband"]"#,
            "scaling.laws.ts_deadband={k_h=2.0,k_hdot=0.5,dead_band=0.0}",
            "sweeps=[]",
            "variants=[]",
        ],
    );
    assert_same_metrics(&cases[1], &cases[2]);
    assert_eq!(cases[2].method.label, "TS_Hd with dead band");
    let wide = run(
        &experiment("lwr_pick_place"),
        &table,
        &[
            r#"methods=["ts_deadband"]"#,
            "scaling.laws.ts_deadband={k_h=2.0,k_hdot=0.0,dead_band=1e3}",
            "sweeps=[]",
            "variants=[]",
        ],
    );
    assert_eq!(
        wide[0].metrics["cycle_time"],
        cases[0].metrics["cycle_time"]
    );
    // its parameters are checked by its own struct, naming the table
    let bad = vec![
        set(r#"methods=["ts_deadband"]"#),
        set("scaling.laws.ts_deadband={k_h=2.0,k_hdot=0.5,dead_bnd=0.0}"),
    ];
    let err = load_with(&[experiment("lwr_pick_place")], &table, &bad)
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("scaling.laws.ts_deadband") && err.contains("dead_bnd"),
        "{err}"
    );
    // without the line, the table is unknown and the error lists the valid ones
    let err = load_with(
        &[experiment("lwr_pick_place")],
        &MethodTable::default(),
        &bad[1..],
    )
    .err()
    .unwrap()
    .to_string();
    assert!(
        err.contains(
            "unknown table; allowed: ts_deadline, ts_g, ts_gh, ts_hd, ts_hd_tank, ts_sync"
        ),
        "{err}"
    );
}

#[test]
fn a_baseline_with_its_own_parameters_is_one_table_line() {
    let table = MethodTable::default().with(LATE_CONSTANT);
    let cases = run(
        &experiment("lwr_pick_place"),
        &table,
        &[
            r#"methods=["constant","late_constant"]"#,
            "baselines.late_constant={c=0.7,after=0.0}",
            "sweeps=[]",
            "variants=[]",
        ],
    );
    // from the start it is the constant slowdown, bit for bit
    assert_same_metrics(&cases[0], &cases[1]);
    let late = run(
        &experiment("lwr_pick_place"),
        &table,
        &[
            r#"methods=["late_constant"]"#,
            "baselines.late_constant={c=0.7,after=3.0}",
            "sweeps=[]",
            "variants=[]",
        ],
    );
    let (full, part) = (
        cases[0].metrics["cycle_time"],
        late[0].metrics["cycle_time"],
    );
    assert!(
        part < full,
        "a later slowdown takes less time: {part} vs {full}"
    );
    assert!(
        late[0].samples.iter().any(|s| s.alpha == 1.0)
            && late[0].metrics["alpha_observed_min"] == 0.7
    );
}

#[test]
fn a_law_runs_on_the_hierarchy() {
    let table = MethodTable::default().with(DEAD_BAND);
    let cases = run(
        &experiment("planar4r_hierarchy"),
        &table,
        &[
            r#"methods=["ns","ts_hd","ts_deadband","ts_sync"]"#,
            "scaling.laws.ts_deadband={k_h=10.0,k_hdot=5.0,dead_band=0.0}",
            "scaling.laws.ts_sync={k_h=0.0,k_hdot=5.0}",
            "sweeps=[]",
            "variants=[]",
        ],
    );
    // one α per level, combined by min: the new law with a zero dead band is TS_Hd on every level
    assert_same_metrics(&cases[1], &cases[2]);
    let (ns, sync) = (&cases[0], &cases[3]);
    assert!(sync.metrics["h3_final"].is_finite() && sync.metrics["h2_final"].is_finite());
    assert!(sync.metrics["cycle_time"] >= ns.metrics["cycle_time"]);
    // a law that needs the single task's null space is refused at load, saying why
    let err = load_with(
        &[experiment("planar4r_hierarchy")],
        &table,
        &[
            set(r#"methods=["ts_gh"]"#),
            set("scaling.laws.ts_gh={k_h=1.0,k_hdot=0.0}"),
        ],
    )
    .err()
    .unwrap()
    .to_string();
    assert!(
        err.contains("`ts_gh` cannot run on this experiment: h′_n"),
        "{err}"
    );
}
