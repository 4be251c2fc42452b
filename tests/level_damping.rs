//! The damping of a task level (paper Sec. V) as a switch: `hierarchy.level_damping = "local"` damps the local
//! velocity v₂ = J̄₂q̇ (eq. 19), `"task"` the task velocity ṗ = J₂q̇.
//!
//! With F₂ = −k e − d Λ̄₂ v and the coupling compensated, level 2 obeys Λ̄₂ v̇₂ = F₂ while its coordinate moves as
//! ė = w + v₂, where w = (J₂ − J̄₂) q̇ is what the primary task induces at joint 3. Under local damping the
//! two combine to ë + d ė + (k/Λ̄₂) e = ẇ + d w, whose quasi-steady state (ë, ė ≈ 0) is the lag
//! e = Λ̄₂ (d w + ẇ) / k (≈ d Λ̄₂ w / k while w changes slowly): a lag that does not vanish while the
//! task moves. Under task damping (F₂ = −k e − d Λ̄₂ ė) the same balance is ë + d ė + (k/Λ̄₂) e = ẇ: the d w
//! term, which dominates, is gone and the lag is Λ̄₂ ẇ / k.

use std::path::Path;
use tsbench::control::criteria::criterion_by_name;
use tsbench::control::levels::Levels;
use tsbench::control::TaskTerms;
use tsbench::methods::table::MethodTable;
use tsbench::run::{Runner, StepStatus};
use tsbench::study::{load_experiment_with, Override};

/// Level 2 at one state: (e₂ [m], w [m/s], Λ̄₂ [kg]).
fn level2(
    model: &tsbench::Model,
    case: &tsbench::run::Case,
    state: &tsbench::sim::State,
) -> (f64, f64, f64) {
    let h = case.settings.hierarchy.as_ref().unwrap();
    let aux = vec![tsbench::control::levels::AuxLevel {
        frame: h.levels[0].frame,
        axis: h.levels[0].axis,
        target: h.levels[0].target,
        form: h.levels[0].form,
    }];
    let st = &case.settings;
    let mut lv = Levels::new(model, TaskTerms::new(model, st.frame, st.task), aux);
    let crit = criterion_by_name(&st.criterion).unwrap();
    let u = nalgebra::Vector3::new(0.0, -1.0, 0.0);
    lv.evaluate(model, crit.as_ref(), &state.q, Some(&state.qd), &u)
        .unwrap();
    let task_velocity = (&lv.hier.jac[1] * &state.qd)[0];
    let local_velocity = (&lv.hier.jbar[1] * &state.qd)[0];
    (
        lv.x[1] - h.levels[0].target,
        task_velocity - local_velocity,
        lv.hier.lambda_bar[1][(0, 0)],
    )
}

/// The band of σ where the lag is measured: after the start transient (e₀ = 0.21 m decays with ζ ≈ 0.6,
/// ω ≈ 7 rad/s, so by t ≈ 0.9 s, σ ≈ 0.45), before the end of the motion.
const BAND: (f64, f64) = (0.45, 0.95);

/// The `ns` case of the 4R hierarchy with level 3 switched off (only levels 1 and 2 act): (largest measured
/// |e₂| over [`BAND`], largest |d Λ̄₂ w / k| and largest |Λ̄₂ ẇ / k| over the motion) [m]. The lag follows its
/// quasi-steady value with the level's own delay, so peaks are compared, not instants.
fn band_lag(damping: &str) -> (f64, f64, f64) {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/planar4r_hierarchy.toml");
    let overrides: Vec<Override> = [
        format!("hierarchy.level_damping=\"{damping}\""),
        "nullspace.k_ns=0.0".to_string(),
        "methods=[\"ns\"]".to_string(),
    ]
    .iter()
    .map(|s| s.parse().unwrap())
    .collect();
    let l = load_experiment_with(&file, &MethodTable::default(), &overrides).unwrap();
    let case = l.cases.iter().find(|c| c.key.method == "ns").unwrap();
    let h = case.settings.hierarchy.as_ref().unwrap();
    let (k, d, dt) = (h.levels[0].k, h.levels[0].d, case.settings.dt);
    let mut runner = Runner::new(&l.model, case, &case.driver).unwrap();
    let (mut measured, mut from_w, mut from_w_dot) = (0.0f64, 0.0f64, 0.0f64);
    let mut last_w = f64::NAN;
    loop {
        let (e, w, lambda) = level2(&l.model, case, runner.state());
        let w_dot = (w - last_w) / dt;
        last_w = w;
        let status = runner.step().unwrap();
        let s = *runner.samples().last().unwrap();
        if s.moving && (BAND.0..=BAND.1).contains(&s.sigma) {
            measured = measured.max(e.abs());
        }
        if s.moving && w_dot.is_finite() {
            from_w = from_w.max((d * lambda * w / k).abs());
            from_w_dot = from_w_dot.max((lambda * w_dot / k).abs());
        }
        if status == StepStatus::Finished {
            return (measured, from_w, from_w_dot);
        }
    }
}

#[test]
fn local_damping_lags_by_d_lambda_w_over_k_and_task_damping_does_not() {
    let (local, predicted, _) = band_lag("local");
    eprintln!("local damping: largest lag {local} m, d Λ̄ w / k up to {predicted} m");
    assert!(
        predicted > 0.01,
        "the case must induce a lag worth measuring ({predicted} m)"
    );
    assert!(
        (local - predicted).abs() <= 0.15 * predicted,
        "local damping lags by up to {local} m, predicted {predicted} m"
    );
    let (task, _, predicted_task) = band_lag("task");
    eprintln!("task damping: largest lag {task} m, Λ̄ ẇ / k up to {predicted_task} m");
    assert!(
        (task - predicted_task).abs() <= 0.3 * predicted_task,
        "task damping lags by up to {task} m, predicted {predicted_task} m"
    );
    assert!(
        task <= 0.35 * local,
        "task damping lags by up to {task} m against local damping's {local} m"
    );
}
