//! Per-step cost on the LWR (SPEC §12): dynamics terms, a TS step, a warm-started H_d search, QP baseline steps.
//! `cargo bench --bench step`; numbers go to the README, never into tests.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{DVector, Vector3};
use std::hint::black_box;
use tsbench::control::criteria::{Criterion as _, ReflectedMass};
use tsbench::control::redundancy::NullSpace;
use tsbench::control::{TaskSpace, TaskTerms};
use tsbench::scaling::laws::LawInputs;
use tsbench::scaling::laws::TimeScalingLaw;
use tsbench::scaling::search::{HdSearch, HdSettings};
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

fn bench(c: &mut Criterion) {
    let model = lwr();
    let frame = model.frame_id("ee").unwrap();
    let q = q0();
    let qd = DVector::from_element(7, 0.3);
    let mut terms = TaskTerms::new(&model, frame, TaskSpace::Pose);
    c.bench_function(
        "dynamics terms (CRBA, Cholesky, RNEA, g, J, J̇q̇, Λ)",
        |b| b.iter(|| terms.update(&model, black_box(&q), black_box(&qd)).unwrap()),
    );

    let mut ns = NullSpace::new(7, 6);
    let mut grad = DVector::zeros(7);
    let mut h_n = DVector::zeros(1);
    let params = ScalingParams::default();
    let law = tsbench::scaling::laws::ts_g::Gradient;
    c.bench_function(
        "TS_G step (terms + ∇m_u + Z + h_n + Ḣ split + law)",
        |b| {
            b.iter(|| {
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

criterion_group!(benches, bench);
criterion_main!(benches);
