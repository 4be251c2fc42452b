//! Per-step cost: `cargo bench --bench step`, then `scripts/bench_ratios.sh` for the
//! ratios against their targets. Numbers go to the README, never into tests.
//!
//! Fixed names: `lwr_terms` (every per-step dynamics term), `lwr_ts_hd_step`, `lwr_qp_scaling_step` and
//! `r4_hierarchy_step` (the controller part of a real control step of a running case, stepped through
//! `run::Runner` exactly as a run does, the plant integration excluded as in `timings.json`), `planar64_terms`
//! (CRBA + RNEA + Jacobian + Cholesky on a 64-DOF planar chain), `lwr_oracle_eval_step` (a step of an oracle
//! evaluation: the LWR run by a schedule, H_d searches off); the rest are components.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{DVector, Vector3};
use std::hint::black_box;
use std::time::Duration;
use tsbench::control::criteria::{Criterion as _, ReflectedMass};
use tsbench::control::hd_search::{HdSearch, HdSettings};
use tsbench::control::redundancy::NullSpace;
use tsbench::control::{TaskSpace, TaskTerms};
use tsbench::robot::algorithms;
use tsbench::run::{Runner, StepStatus};
use tsbench::scaling::laws::LawInputs;
use tsbench::scaling::laws::TimeScalingLaw;
use tsbench::scaling::{sync_error, ScalingParams};
use tsbench_baselines::qp_relax::{QpRelax, QpRelaxParams, SlackBasis};
use tsbench_baselines::qp_scaling::{QpScaling, QpScalingParams};
use tsbench_baselines::{QpSettings, Snapshot};

fn lwr() -> tsbench::Model {
    let mut m = tsbench::robot::urdf::load_robot("lwr4").unwrap();
    m.armature = vec![0.01; 7];
    m
}

fn q0() -> DVector<f64> {
    DVector::from_vec(
        vec![-25f64, -30.0, 10.0, 75.0, 5.0, -75.0, 3.0]
            .into_iter()
            .map(|d| d.to_radians())
            .collect(),
    )
}

fn load(file: &str, method: &str) -> tsbench::study::LoadedExperiment {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("experiments")
        .join(file);
    let sets = [
        format!(r#"methods=["{method}"]"#),
        "sweeps=[]".to_string(),
        "variants=[]".to_string(),
    ];
    let overrides: Vec<tsbench::study::Override> =
        sets.iter().map(|s| s.parse().unwrap()).collect();
    tsbench::study::load_with(&[path], &Default::default(), &overrides)
        .unwrap()
        .remove(0)
}

/// Time `iters` control steps of the runs `start` makes (restarting, untimed, when one finishes).
fn step_runs<'a>(iters: u64, start: impl Fn() -> Runner<'a>) -> Duration {
    let mut runner = start();
    let mut total = Duration::ZERO;
    let mut done = 0;
    while done < iters {
        if runner.step().unwrap() == StepStatus::Finished {
            runner = start();
            continue;
        }
        total += runner.last_step_cost();
        done += 1;
    }
    total
}

/// Time `iters` control steps of the case's run.
fn step_case(l: &tsbench::study::LoadedExperiment, iters: u64) -> Duration {
    let case = &l.cases[0];
    step_runs(iters, || Runner::new(&l.model, case, &case.driver).unwrap())
}

/// Time `iters` control steps of an oracle evaluation: the LWR case run by a schedule (TS_Hd's own α command
/// through the α filter, as the oracle's start) with the H_d searches off, as the oracle's evaluations run.
fn oracle_eval_steps(l: &tsbench::study::LoadedExperiment, iters: u64) -> Duration {
    use std::sync::Arc;
    use tsbench::scaling::schedule::{RecordedCommand, Schedule};
    let case = &l.cases[0];
    let mut reference = Runner::new(&l.model, case, &case.driver)
        .unwrap()
        .recording_commands();
    while reference.step().unwrap() == StepStatus::Running {}
    let command = reference.take_commands();
    let clock: Vec<f64> = reference.samples().iter().map(|s| s.clock).collect();
    let path = tsbench::run::setup::build_path(&case.settings, &l.model);
    let schedule = Schedule::around(
        &case.settings.clock_model(&path),
        8,
        Arc::new(RecordedCommand { clock, command }),
    );
    let driver = tsbench::methods::table::Driver::Schedule(Arc::new(schedule));
    step_runs(iters, || {
        Runner::new(&l.model, case, &driver)
            .unwrap()
            .without_hd_search()
    })
}

fn whole_steps(c: &mut Criterion) {
    let l = load("lwr_pick_place.toml", "ts_hd");
    c.bench_function("lwr_oracle_eval_step", |b| {
        b.iter_custom(|iters| oracle_eval_steps(&l, iters))
    });
    for (name, file, method) in [
        ("lwr_ts_hd_step", "lwr_pick_place.toml", "ts_hd"),
        ("lwr_qp_scaling_step", "lwr_pick_place.toml", "qp_scaling"),
        ("r4_hierarchy_step", "planar4r_hierarchy.toml", "ts_hd"),
    ] {
        let l = load(file, method);
        c.bench_function(name, |b| b.iter_custom(|iters| step_case(&l, iters)));
    }
    let text = tsbench::robot::chains::planar_chain_urdf(64);
    let model =
        tsbench::robot::urdf::load_urdf_str(&text, std::path::Path::new("planar64.urdf")).unwrap();
    let frame = model.frame_id("ee").unwrap();
    let n = model.nv;
    let q = DVector::from_fn(n, |i, _| 0.3 * (i as f64 + 1.0).sin());
    let qd = DVector::from_fn(n, |i, _| 0.2 * (i as f64 + 1.0).cos());
    let qdd = DVector::from_fn(n, |i, _| 0.1 * (2.0 * i as f64 + 1.0).sin());
    let mut data = tsbench::Data::new(&model);
    let mut jac = nalgebra::DMatrix::zeros(6, n);
    c.bench_function("planar64_terms", |b| {
        b.iter(|| {
            // the whole pass at this fixed q each time (rnea below reuses CRBA's placements, as in a run)
            data.forget_kinematics();
            algorithms::crba(&model, &mut data, black_box(&q));
            algorithms::rnea(&model, &mut data, &q, &qd, &qdd);
            algorithms::frame_jacobian(&model, &data, frame, &mut jac);
            algorithms::factor_mass_matrix(&mut data).unwrap();
            black_box(&data.mass_factor);
        })
    });
}

fn bench(c: &mut Criterion) {
    let model = lwr();
    let frame = model.frame_id("ee").unwrap();
    let q = q0();
    let qd = DVector::from_element(7, 0.3);
    let mut terms = TaskTerms::new(&model, frame, TaskSpace::Pose);
    c.bench_function("lwr_terms", |b| {
        b.iter(|| {
            // the whole update at this fixed q each time, not the kinematics skip of an unchanged q
            terms.data.forget_kinematics();
            terms.update(&model, black_box(&q), black_box(&qd)).unwrap()
        })
    });

    let mut ns = NullSpace::new(7, 6);
    let mut grad = DVector::zeros(7);
    let mut h_n = DVector::zeros(1);
    let params = ScalingParams::default();
    let law = tsbench::scaling::laws::ts_g::Gradient;
    c.bench_function(
        "TS_G step (terms + ∇m_u + Z + h_n + Ḣ split + law)",
        |b| {
            b.iter(|| {
                terms.data.forget_kinematics();
                terms.update(&model, black_box(&q), black_box(&qd)).unwrap();
                let h = ReflectedMass
                    .evaluate(&model, &mut terms, &Vector3::y(), &mut grad)
                    .unwrap();
                ns.update(&terms).unwrap();
                ns.minimal_gradient(&grad, &mut h_n);
                let (hx, hns) = ns.hdot_split(&terms, &grad, &qd);
                let x = LawInputs {
                    h,
                    h_d: f64::NAN,
                    minimal_gradient_norm: h_n.norm(),
                    e_hdot: sync_error(hx, hns),
                    curvature: 0.0,
                    ..Default::default()
                };
                black_box(law.command(&params, &x))
            })
        },
    );

    terms.update(&model, &q, &qd).unwrap();
    let pose = terms.pose;
    let mut search = HdSearch::new(&model, &terms, HdSettings::default());
    search.find(&model, &ReflectedMass, &q, &pose, &Vector3::y());
    let mut k = 0u32;
    c.bench_function("H_d search, warm-started, moving configuration", |b| {
        b.iter(|| {
            // a slowly changing configuration, as in a run: the warm start is one control step old
            k = k.wrapping_add(1);
            let mut qk = q.clone();
            qk[0] += 1e-4 * (k % 100) as f64;
            terms.update_configuration(&model, &qk).unwrap();
            let p = terms.pose;
            black_box(search.find(&model, &ReflectedMass, &qk, &p, &Vector3::y()))
        })
    });

    let mut snap = Snapshot::zeros(7, 6);
    terms.update(&model, &q, &qd).unwrap();
    ReflectedMass
        .evaluate(&model, &mut terms, &Vector3::y(), &mut grad)
        .unwrap();
    snap.mass.copy_from(&terms.data.mass_matrix);
    snap.jac.copy_from(&terms.jac);
    snap.grad_h.copy_from(&grad);
    snap.h = 3.0;
    snap.h_d = 2.8;
    snap.q.copy_from(&q);
    snap.q_min = DVector::from_column_slice(&model.lower_limits);
    snap.q_max = DVector::from_column_slice(&model.upper_limits);
    snap.qd_max = DVector::from_column_slice(&model.velocity_limits);
    snap.path_tangent = DVector::from_vec(vec![0.0, 0.5, 0.0, 0.0, 0.0, 0.0]);
    snap.task_velocity = snap.path_tangent.clone();
    snap.task_error = DVector::from_vec(vec![1e-4, -2e-4, 0.0, 1e-3, 0.0, 0.0]);
    snap.previous_scale = 0.8;
    let mut scaling = QpScaling::new(7, 6, QpScalingParams::default(), &QpSettings::default());
    c.bench_function("QP scaling step (Clarabel, reused solver)", |b| {
        b.iter(|| black_box(scaling.solve(black_box(&snap))))
    });
    let mut relax = QpRelax::new(
        7,
        6,
        SlackBasis::Full,
        QpRelaxParams::default(),
        &QpSettings::default(),
    );
    c.bench_function("QP relaxation step (Clarabel, reused solver)", |b| {
        b.iter(|| black_box(relax.solve(black_box(&snap))))
    });
}

/// The joint-space inertia matrix of the generated planar chain with n joints at a fixed configuration.
fn planar_mass(n: usize) -> (tsbench::Model, nalgebra::DMatrix<f64>) {
    let text = tsbench::robot::chains::planar_chain_urdf(n);
    let model =
        tsbench::robot::urdf::load_urdf_str(&text, std::path::Path::new("planar.urdf")).unwrap();
    let q = DVector::from_fn(n, |i, _| 0.3 * (i as f64 + 1.0).sin());
    let mut data = tsbench::Data::new(&model);
    let m = algorithms::crba(&model, &mut data, &q).clone();
    (model, m)
}

/// Dense Cholesky of M: ours (scalar, nalgebra storage) against faer's in-place LLᵀ, per DOF, for the crossover.
fn cholesky_crossover(c: &mut Criterion) {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::cholesky::llt::factor::{cholesky_in_place, cholesky_in_place_scratch};
    let mut g = c.benchmark_group("cholesky");
    for n in [4usize, 8, 16, 32, 64, 96, 128] {
        let (_, m) = planar_mass(n);
        let mut l = nalgebra::DMatrix::zeros(n, n);
        g.bench_function(format!("tsbench/{n}"), |b| {
            b.iter(|| algorithms::cholesky::cholesky_into(black_box(&m), &mut l).unwrap())
        });
        let src = faer::Mat::<f64>::from_fn(n, n, |i, j| m[(i, j)]);
        let mut a = src.clone();
        let mut buf = MemBuffer::new(cholesky_in_place_scratch::<f64>(
            n,
            faer::Par::Seq,
            Default::default(),
        ));
        g.bench_function(format!("faer/{n}"), |b| {
            b.iter(|| {
                a.copy_from(&src);
                cholesky_in_place(
                    a.as_mut(),
                    Default::default(),
                    faer::Par::Seq,
                    MemStack::new(&mut buf),
                    Default::default(),
                )
                .unwrap();
                // back into the nalgebra factor the solves use: the cost a switch inside
                // `factor_mass_matrix` would pay
                for j in 0..n {
                    for i in j..n {
                        l[(i, j)] = a[(i, j)];
                    }
                }
                black_box(&l);
            })
        });
    }
    g.finish();
}

/// Clarabel's KKT backends on the QP scaling problem: the LWR's and a 64-DOF planar chain's.
fn kkt_backends(c: &mut Criterion) {
    use tsbench_baselines::KktSolver;
    let mut g = c.benchmark_group("qp_scaling_kkt");
    for (robot, snap) in [("lwr", lwr_snapshot()), ("planar64", planar_snapshot(64))] {
        let (n, m) = (snap.q.len(), snap.jac.nrows());
        for (name, kkt) in [("qdldl", KktSolver::Qdldl), ("faer", KktSolver::Faer)] {
            let settings = QpSettings {
                kkt_solver: kkt,
                ..QpSettings::default()
            };
            let mut qp = QpScaling::new(n, m, QpScalingParams::default(), &settings);
            g.bench_function(format!("{name}/{robot}"), |b| {
                b.iter(|| black_box(qp.solve(black_box(&snap))))
            });
        }
    }
    g.finish();
}

/// A QP-scaling snapshot of the LWR at the bench configuration.
fn lwr_snapshot() -> Snapshot {
    let model = lwr();
    let frame = model.frame_id("ee").unwrap();
    snapshot(&model, frame, TaskSpace::Pose, &q0(), &Vector3::y())
}

/// A QP-scaling snapshot of the planar chain with n joints (planar task, criterion along x).
fn planar_snapshot(n: usize) -> Snapshot {
    let (model, _) = planar_mass(n);
    let frame = model.frame_id("ee").unwrap();
    let q = DVector::from_fn(n, |i, _| 0.3 * (i as f64 + 1.0).sin());
    snapshot(&model, frame, TaskSpace::PlanarXY, &q, &Vector3::x())
}

fn snapshot(
    model: &tsbench::Model,
    frame: usize,
    task: TaskSpace,
    q: &DVector<f64>,
    u: &Vector3<f64>,
) -> Snapshot {
    let n = model.nv;
    let m = task.dim();
    let mut terms = TaskTerms::new(model, frame, task);
    let qd = DVector::from_element(n, 0.3 / n as f64);
    terms.update(model, q, &qd).unwrap();
    let mut grad = DVector::zeros(n);
    let h = ReflectedMass
        .evaluate(model, &mut terms, u, &mut grad)
        .unwrap();
    let mut snap = Snapshot::zeros(n, m);
    snap.mass.copy_from(&terms.data.mass_matrix);
    snap.jac.copy_from(&terms.jac);
    snap.grad_h.copy_from(&grad);
    snap.h = h;
    snap.h_d = 0.9 * h;
    snap.q.copy_from(q);
    snap.q_min = DVector::from_column_slice(&model.lower_limits);
    snap.q_max = DVector::from_column_slice(&model.upper_limits);
    snap.qd_max = DVector::from_column_slice(&model.velocity_limits);
    snap.path_tangent = DVector::from_fn(m, |i, _| if i == 1 { 0.5 } else { 0.0 });
    snap.task_velocity = snap.path_tangent.clone();
    snap.task_error = DVector::from_fn(m, |i, _| 1e-4 * (i as f64 + 1.0));
    snap.previous_scale = 0.8;
    snap
}

criterion_group!(
    benches,
    bench,
    whole_steps,
    cholesky_crossover,
    kkt_backends
);
criterion_main!(benches);
