//! The per-step functions never touch the heap: counted with a global allocator wrapper.

mod common;
use nalgebra::{DVector, Vector3, Vector6};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use tsbench::algorithms;
use tsbench::control::impedance::TaskReference;
use tsbench::control::{ImpedanceGains, TaskSpace, TaskTerms};
use tsbench::sim::{SimSettings, Simulator};

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn control_step_and_physics_step_do_not_allocate() {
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
    let before = ALLOCATIONS.load(Ordering::SeqCst);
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
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    assert!(sink.is_finite());
    assert_eq!(
        after - before,
        0,
        "{} heap allocations in 100 control steps",
        after - before
    );
}
