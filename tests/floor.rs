//! The manifold floor (`floor`): its multistart minimum at each pose against a brute-force grid over the planar
//! 4R's two-dimensional self-motion manifold (joints 3 and 4 in closed form), below every method's run on the
//! LWR, resolved in its starts, and independent of the thread count.

mod common;
use common::*;
use nalgebra::{DVector, Vector3};
use std::path::PathBuf;
use tsbench::methods::floor::FloorParams;
use tsbench::robot::algorithms;
use tsbench::run::floor::manifold_floor;
use tsbench::study::{load_with, LoadedExperiment, Override};
use tsbench::{Data, Model};

const PLANAR: &str = r#"
name = "floor_4r"
robot = "planar4r"
ee = "ee"
dt = 0.001
task = "planar_xy"
criterion = "reflected_mass"
settle_time = 0.1
methods = ["floor"]

[path]
points = [
  { name = "a", position = [0.8535533905932737, 0.3535533905932738, 0.0] },
  { name = "b", position = [0.6, -0.2, 0.0] },
]
sequence = ["a", "b"]
peak_speed = 0.8
rest = 0.0
initial_q_deg = [135.0, -90.0, -45.0, -45.0]

[impedance]
k_pos = 500.0
k_rot = 0.0
zeta = 0.7
feedforward = true

[nullspace]
k_ns = 0.5
d_ns = 5.0

[scaling]
alpha_min = 0.3
filter_time_constant = 0.02

[hd_search]
tol = 1e-7

[baselines.floor]
samples_per_segment = 2
starts = 16
"#;

fn load_text(text: &str, name: &str) -> LoadedExperiment {
    let dir = std::env::temp_dir().join(format!("tsbench_floor_{}_{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(&file, text).unwrap();
    load_with(&[file], &Default::default(), &[])
        .unwrap()
        .remove(0)
}

fn load_lwr(sets: &[&str]) -> LoadedExperiment {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("experiments/lwr_pick_place.toml");
    let overrides: Vec<Override> = sets.iter().map(|s| s.parse().unwrap()).collect();
    load_with(&[path], &Default::default(), &overrides)
        .unwrap()
        .remove(0)
}

/// m_u at q along u (the criterion's definition: 1 / uᵀ J_v M⁻¹ J_vᵀ u).
fn reflected(model: &Model, data: &mut Data, q: &DVector<f64>, u: &Vector3<f64>) -> f64 {
    algorithms::crba(model, data, q);
    algorithms::factor_mass_matrix(data).unwrap();
    let j = jacobian(model, q, ee(model));
    algorithms::reflected_mass(data, &j, u).unwrap()
}

/// The lowest m_u over the 4R's configurations that put the end-effector at `target` (the joint limits
/// ignored, as the floor's default does): (q1, q2) on a grid of `step` [rad] around `centre` (± `half`
/// per axis), q3 and q4 from the two-link inverse kinematics of the 0.5 m links (both elbows).
fn grid_minimum(
    model: &Model,
    target: &Vector3<f64>,
    u: &Vector3<f64>,
    centre: (f64, f64),
    half: f64,
    step: f64,
) -> (f64, DVector<f64>) {
    let mut data = Data::new(model);
    let mut best = (f64::INFINITY, DVector::zeros(4));
    let n = (2.0 * half / step).round() as i64;
    for a in 0..=n {
        let q1 = centre.0 - half + a as f64 * step;
        for b in 0..=n {
            let q2 = centre.1 - half + b as f64 * step;
            let p = Vector3::new(
                0.5 * q1.cos() + 0.5 * (q1 + q2).cos(),
                0.5 * q1.sin() + 0.5 * (q1 + q2).sin(),
                0.0,
            );
            let d = target - p;
            let c4 = (d.norm_squared() - 0.5) / 0.5;
            if c4.abs() > 1.0 {
                continue;
            }
            for q4 in [c4.acos(), -c4.acos()] {
                let q3 = d.y.atan2(d.x) - (q1 + q2) - (0.5 * q4.sin()).atan2(0.5 + 0.5 * q4.cos());
                let q3 = (q3 + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                    - std::f64::consts::PI;
                let q = DVector::from_vec(vec![q1, q2, q3, q4]);
                let h = reflected(model, &mut data, &q, u);
                if h < best.0 {
                    best = (h, q);
                }
            }
        }
    }
    best
}

#[test]
fn the_floor_at_each_pose_is_the_grid_minimum_of_the_planar_4r() {
    let l = load_text(PLANAR, "planar");
    let case = &l.cases[0];
    let params = FloorParams {
        samples_per_segment: 2,
        ..FloorParams::default()
    };
    let floor = manifold_floor(&l.model, case, &params);
    let (a, b) = (
        Vector3::new(0.8535533905932737, 0.3535533905932738, 0.0),
        Vector3::new(0.6, -0.2, 0.0),
    );
    let u = (b - a).normalize();
    for (j, &found) in floor.per_pose[0].iter().enumerate() {
        let target = a + (b - a) * (j as f64 / 2.0);
        // a 0.5° grid over the whole manifold, then a 0.005° grid around its best point
        let pi = std::f64::consts::PI;
        let coarse = grid_minimum(&l.model, &target, &u, (0.0, 0.0), pi, 0.5_f64.to_radians());
        let c = (coarse.1[0], coarse.1[1]);
        let fine = grid_minimum(
            &l.model,
            &target,
            &u,
            c,
            1.0_f64.to_radians(),
            0.005_f64.to_radians(),
        );
        assert!(
            found <= fine.0 + 1e-7,
            "pose {j}: the multistart's {found} is above the grid's {} at {:?} (failed {} unreached {} of {})",
            fine.0, fine.1.as_slice(), floor.failed, floor.unreached, floor.searches
        );
        assert!(
            fine.0 <= found + 1e-5,
            "pose {j}: the grid's {} is above the multistart's {found}: the grid missed it",
            fine.0
        );
    }
    assert_eq!(floor.failed, 0, "every descent converges on the 4R");
}

#[test]
fn the_lwr_floor_lies_below_every_run_and_is_resolved_in_its_starts() {
    let l = load_lwr(&[
        r#"methods=["ns","ts_hd","floor"]"#,
        "sweeps=[]",
        "variants=[]",
    ]);
    let results: Vec<_> = l
        .cases
        .iter()
        .map(|c| tsbench::run::run(&l.model, c).unwrap())
        .collect();
    let floor = results.iter().find(|r| r.key.method == "floor").unwrap();
    let j_floor = floor.metric("floor_h_mean_sigma");
    assert!(j_floor.is_finite() && j_floor > 0.0);
    for r in &results {
        // the runs track the path to within millimetres: none may go below the best the path allows
        let j = r.metric("h_mean_sigma");
        assert!(j > j_floor, "{}: {j} kg below the floor {j_floor} kg", r.id);
    }
    let sensitivity = floor.metric("floor_start_sensitivity");
    assert!(
        (0.0..1e-4).contains(&sensitivity),
        "half the starts give a floor {sensitivity} kg higher: the default starts do not resolve it"
    );
}

#[test]
fn the_floor_does_not_depend_on_the_thread_count() {
    let l = load_lwr(&[r#"methods=["floor"]"#, "sweeps=[]", "variants=[]"]);
    let params = FloorParams {
        samples_per_segment: 3,
        starts: 8,
        seed: 3,
        ..FloorParams::default()
    };
    let with = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| manifold_floor(&l.model, &l.cases[0], &params))
    };
    let (one, three) = (with(1), with(3));
    assert_eq!(one, three);
    assert_eq!(one.value.to_bits(), three.value.to_bits());
}
