//! The per-step functions never touch the heap: counted with a global allocator wrapper.

mod common;
use nalgebra::{DVector, Vector3, Vector6};
use tsbench::control::criteria::{Criterion, ReflectedMass};
use tsbench::control::hd_search::{HdSearch, HdSettings};
use tsbench::control::impedance::TaskReference;
use tsbench::control::redundancy::NullSpace;
use tsbench::control::{ImpedanceGains, TaskSpace, TaskTerms};
use tsbench::robot::algorithms;
use tsbench::scaling::laws::{ts_g, ts_gh, ts_hd, LawInputs, TimeScalingLaw};
use tsbench::scaling::{sync_error, AlphaFilter, CurvatureProbe, MinimalCurvature, ScalingParams};
use tsbench::sim::{SimSettings, Simulator};

#[path = "common/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations;

#[test]
fn control_step_and_physics_step_do_not_allocate() {
    // the counter is live: an allocation of this thread is seen
    let seen = allocations();
    std::hint::black_box(vec![0u8; 16]);
    assert!(
        allocations() > seen,
        "the counting allocator is not installed"
    );
    let mut model = common::robot("lwr4");
    model.armature = vec![0.01; 7];
    let n = model.nv;
    let frame = common::ee(&model);
    let q0 = common::deg(&[0.0, 30.0, 0.0, -60.0, 0.0, 60.0, 0.0]);
    let mut terms = TaskTerms::new(&model, frame, TaskSpace::Pose);
    let mut sim = Simulator::new(
        &model,
        SimSettings {
            control_dt: 1e-3,
            substeps: 2,
        },
        q0.clone(),
        DVector::zeros(n),
    );
    let gains = ImpedanceGains::default();
    let (mut tau, mut tau_ns, mut grad) = (DVector::zeros(n), DVector::zeros(n), DVector::zeros(n));
    terms.update(&model, &q0, &DVector::zeros(n)).unwrap();
    let goal = TaskReference {
        position: terms.pose.translation + Vector3::new(0.01, 0.0, 0.0),
        rotation: terms.pose.rotation,
        velocity: Vector6::zeros(),
        acceleration: Vector6::zeros(),
    };
    let mut sink = 0.0;
    let before = allocations();
    for _ in 0..100 {
        terms.update(&model, &sim.state.q, &sim.state.qd).unwrap();
        sink += algorithms::reflected_mass_gradient(
            &model,
            &mut terms.data,
            frame,
            &terms.jac_full,
            &Vector3::y(),
            &mut grad,
        )
        .unwrap();
        tau_ns.copy_from(&grad);
        tau_ns *= -1.0;
        gains.torque(&terms, &goal, &mut tau_ns, &mut tau);
        sim.step(&tau).unwrap();
    }
    let after = allocations();
    assert!(sink.is_finite());
    assert_eq!(
        after - before,
        0,
        "{} heap allocations in 100 control steps",
        after - before
    );
}

#[test]
fn the_paper_laws_step_does_not_allocate() {
    // everything a TS_* step computes: terms, ∇m_u, Z, h_n, Ḣ split, warm H_d search, h′_n, law, α filter
    let mut model = common::robot("lwr4");
    model.armature = vec![0.01; 7];
    let frame = common::ee(&model);
    let mut q = common::deg(&[-25.0, -30.0, 10.0, 75.0, 5.0, -75.0, 3.0]);
    let qd = DVector::from_element(7, 0.1);
    let mut terms = TaskTerms::new(&model, frame, TaskSpace::Pose);
    let mut ns = NullSpace::new(7, 6);
    let (mut grad, mut h_n) = (DVector::zeros(7), DVector::zeros(1));
    terms.update(&model, &q, &qd).unwrap();
    let mut search = HdSearch::new(&model, &terms, HdSettings::default());
    let mut curvature = MinimalCurvature::new(&model, &terms);
    let mut filter = AlphaFilter::new(0.02);
    let params = ScalingParams::default();
    let laws: [Box<dyn TimeScalingLaw>; 3] = [
        Box::new(ts_g::Gradient),
        Box::new(ts_gh::GradientHessian),
        Box::new(ts_hd::DesiredValue),
    ];
    let u = Vector3::y();
    let mut sink = 0.0;
    let before = allocations();
    for k in 0..50 {
        q[0] += 1e-4;
        terms.update(&model, &q, &qd).unwrap();
        let h = ReflectedMass
            .evaluate(&model, &mut terms, &u, &mut grad)
            .unwrap();
        ns.update(&terms).unwrap();
        ns.minimal_gradient(&grad, &mut h_n);
        let (hx, hns) = ns.hdot_split(&terms, &grad, &qd);
        let pose = terms.pose;
        let hd = search.find(&model, &ReflectedMass, &q, &pose, &u);
        let c = curvature
            .evaluate(
                &model,
                &ReflectedMass,
                &ns,
                &h_n,
                &q,
                &pose,
                h,
                CurvatureProbe::Fixed(0.01),
                &u,
            )
            .unwrap();
        let x = LawInputs {
            h,
            h_d: hd.value,
            minimal_gradient_norm: h_n.norm(),
            e_hdot: sync_error(hx, hns),
            curvature: c,
            ..Default::default()
        };
        sink += filter
            .step(laws[k % 3].command(&params, &x), 1e-3, 0.3, 1.0)
            .0;
    }
    let after = allocations();
    assert!(sink.is_finite());
    assert_eq!(
        after - before,
        0,
        "{} heap allocations in 50 TS steps",
        after - before
    );
}
