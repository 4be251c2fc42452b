//! Simulation core: energy conservation of a passive swing, and the LWR holding a pose under Cartesian
//! impedance for 10 s at 1 kHz (stability of the chosen design; the naive design is shown unstable).

mod common;
use common::*;
use nalgebra::{DVector, Vector6};
use tsbench::control::impedance::TaskReference;
use tsbench::control::{ImpedanceGains, TaskSpace, TaskTerms};
use tsbench::robot::algorithms::{self, energy};
use tsbench::sim::{SimSettings, Simulator};
use tsbench::{Data, Model};

fn total_energy(model: &Model, data: &mut Data, q: &DVector<f64>, qd: &DVector<f64>) -> f64 {
    algorithms::crba(model, data, q);
    energy::kinetic_energy(data, qd) + energy::potential_energy(model, data, q)
}

/// Relative energy drift of an unactuated swing over `seconds`.
fn passive_drift(
    model: &Model,
    q0: DVector<f64>,
    seconds: f64,
    settings: SimSettings,
) -> (f64, f64) {
    let n = model.nv;
    let dt = settings.control_dt;
    let mut sim = Simulator::new(model, settings, q0, DVector::zeros(n));
    let mut data = Data::new(model);
    let e0 = total_energy(model, &mut data, &sim.state.q, &sim.state.qd);
    let tau = DVector::zeros(n);
    let mut max_dev: f64 = 0.0;
    let mut max_kinetic: f64 = 0.0;
    for _ in 0..(seconds / dt).round() as usize {
        sim.step(&tau).unwrap();
        let e = total_energy(model, &mut data, &sim.state.q, &sim.state.qd);
        max_dev = max_dev.max((e - e0).abs());
        max_kinetic = max_kinetic.max(energy::kinetic_energy(&data, &sim.state.qd));
    }
    (max_dev, max_kinetic)
}

#[test]
fn passive_swing_conserves_energy() {
    // Planar 4R falling from q0: drift relative to the peak kinetic energy.
    let (dev, kin) = passive_drift(
        &robot("planar4r"),
        deg(&[135.0, -90.0, -45.0, -45.0]),
        5.0,
        SimSettings {
            control_dt: 1e-3,
            substeps: 2,
        },
    );
    println!(
        "planar4r: max |ΔE| = {dev:.3e} J over 5 s, peak T = {kin:.3} J, ratio {:.2e}",
        dev / kin
    );
    assert!(
        kin > 1.0 && dev / kin < 1e-4,
        "4R energy drift {dev:e} J (peak kinetic {kin} J)"
    );
    // LWR swinging down from a horizontal arm, all 7 joints moving.
    let (dev, kin) = passive_drift(
        &robot("lwr4"),
        deg(&[20.0, 80.0, 10.0, -30.0, 20.0, 40.0, 10.0]),
        2.0,
        SimSettings::default(),
    );
    println!(
        "lwr4: max |ΔE| = {dev:.3e} J over 2 s, peak T = {kin:.3} J, ratio {:.2e}",
        dev / kin
    );
    assert!(
        kin > 1.0 && dev / kin < 1e-4,
        "LWR energy drift {dev:e} J (peak kinetic {kin} J)"
    );
}

struct HoldResult {
    max_err: f64,
    final_err: f64,
    max_speed: f64,
    diverged: bool,
}

/// Hold the pose of q_goal from a perturbed start for `seconds` at 1 kHz, with null-space damping
/// null-space damping `tau_ns = -d_ns M q̇` designed in the M metric.
fn hold_pose(model: &Model, gains: ImpedanceGains, d_ns: f64, seconds: f64) -> HoldResult {
    let n = model.nv;
    let q_goal = deg(&[0.0, 30.0, 0.0, -60.0, 0.0, 60.0, 0.0]);
    let frame = ee(model);
    let mut terms = TaskTerms::new(model, frame, TaskSpace::Pose);
    terms.update(model, &q_goal, &DVector::zeros(n)).unwrap();
    let goal = TaskReference {
        position: terms.pose.translation,
        rotation: terms.pose.rotation,
        velocity: Vector6::zeros(),
        acceleration: Vector6::zeros(),
    };
    let q0 = &q_goal + deg(&[3.0, -2.0, 4.0, 3.0, -5.0, 4.0, 6.0]);
    let mut sim = Simulator::new(model, SimSettings::default(), q0, DVector::zeros(n));
    let (mut tau, mut tau_ns) = (DVector::zeros(n), DVector::zeros(n));
    let mut r = HoldResult {
        max_err: 0.0,
        final_err: 0.0,
        max_speed: 0.0,
        diverged: false,
    };
    for _ in 0..(seconds * 1000.0) as usize {
        if terms.update(model, &sim.state.q, &sim.state.qd).is_err() {
            r.diverged = true;
            break;
        }
        for j in 0..n {
            tau_ns[j] = -d_ns
                * (0..n)
                    .map(|k| terms.data.mass_matrix[(j, k)] * sim.state.qd[k])
                    .sum::<f64>();
        }
        let e = gains.torque(&terms, &goal, &mut tau_ns, &mut tau);
        r.final_err = e.error_full.norm();
        r.max_err = r.max_err.max(r.final_err);
        r.max_speed = r.max_speed.max(sim.state.qd.amax());
        if sim.step(&tau).is_err() || r.max_speed > 1e3 {
            r.diverged = true;
            break;
        }
    }
    r
}

/// Armature used by the LWR experiments: 0.01 kg·m² reflected rotor inertia per joint (a modelling choice,
/// see README "Stability of the 1 kHz loop"): it lifts M77 from 4.7e-5 to ~1e-2 kg·m².
const LWR_ARMATURE: f64 = 0.01;

#[test]
fn lwr_pose_hold_is_stable_and_converges() {
    let mut model = robot("lwr4");
    model.armature = vec![LWR_ARMATURE; 7];
    let gains = ImpedanceGains {
        k_pos: 1000.0,
        k_rot: 100.0,
        zeta: 0.7,
        feedforward: true,
    };
    let r = hold_pose(&model, gains, 5.0, 10.0);
    println!(
        "M-metric design: max err {:.3e}, final err {:.3e}, max |qd| {:.3}",
        r.max_err, r.final_err, r.max_speed
    );
    assert!(!r.diverged);
    assert!(r.final_err < 1e-6, "final pose error {}", r.final_err);
    assert!(
        r.max_speed < 3.0,
        "joint speeds stay bounded: {}",
        r.max_speed
    );
    // Without feed-forward (plain impedance + gravity compensation) the loop is stable too.
    let plain = ImpedanceGains {
        feedforward: false,
        ..gains
    };
    let r = hold_pose(&model, plain, 5.0, 10.0);
    assert!(
        !r.diverged && r.final_err < 1e-4,
        "plain impedance final error {}",
        r.final_err
    );
}

#[test]
fn without_armature_stiff_orientation_gains_diverge_at_1khz() {
    // The same gains without armature: the wrist mode ω = sqrt(K_rot/Λ) ≈ 1.4e3 rad/s exceeds what a 1 kHz
    // zero-order-hold loop can damp, and the simulation blows up.
    let model = robot("lwr4");
    let gains = ImpedanceGains {
        k_pos: 1000.0,
        k_rot: 100.0,
        zeta: 0.7,
        feedforward: true,
    };
    assert!(hold_pose(&model, gains, 5.0, 3.0).diverged);
    // With armature the same gains converge (previous test); softer gains converge without armature too.
    let soft = ImpedanceGains {
        k_rot: 10.0,
        ..gains
    };
    let r = hold_pose(&model, soft, 5.0, 3.0);
    assert!(!r.diverged && r.final_err < 1e-6);
}

/// `Simulator::step_with` and the controller's terms at the plant's state (`TaskTerms::state_terms`) step the
/// plant bit for bit as `step` does, with one and with two substeps; terms of another state are not used.
#[test]
fn the_controllers_terms_at_the_state_step_the_plant_bit_for_bit() {
    let model = robot("lwr4");
    let n = model.nv;
    let frame = ee(&model);
    let q0 = deg(&[20.0, 80.0, 10.0, -30.0, 20.0, 40.0, 10.0]);
    let qd0 = deg(&[10.0, -20.0, 5.0, 30.0, -10.0, 15.0, -25.0]);
    for substeps in [1, 2] {
        let settings = SimSettings {
            control_dt: 1e-3,
            substeps,
        };
        let mut plain = Simulator::new(&model, settings, q0.clone(), qd0.clone());
        let mut reusing = plain.clone();
        let mut stale = plain.clone();
        let mut terms = TaskTerms::new(&model, frame, TaskSpace::Pose);
        assert!(terms.state_terms().is_none());
        let mut elsewhere = TaskTerms::new(&model, frame, TaskSpace::Pose);
        for k in 0..300 {
            let tau = DVector::from_fn(n, |i, _| 3.0 * ((k * (i + 1)) as f64 * 0.01).sin());
            terms
                .update(&model, &reusing.state.q, &reusing.state.qd)
                .unwrap();
            let nudged = stale.state.qd.map(|v| v + 1e-9);
            elsewhere.update(&model, &stale.state.q, &nudged).unwrap();
            plain.step(&tau).unwrap();
            reusing.step_with(&tau, terms.state_terms()).unwrap();
            stale.step_with(&tau, elsewhere.state_terms()).unwrap();
            for s in [&reusing, &stale] {
                let bits = |v: &DVector<f64>| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&s.state.q), bits(&plain.state.q), "q at step {k}");
                assert_eq!(bits(&s.state.qd), bits(&plain.state.qd), "q̇ at step {k}");
            }
        }
    }
}
