//! Shared helpers for the integration tests.
#![allow(dead_code)]

pub mod cli;

use nalgebra::{DMatrix, DVector, Rotation3, Vector3};
use tsbench::robot::algorithms::{self, frame_jacobian, frame_placement};
use tsbench::{Data, Model};

pub fn robot(name: &str) -> Model {
    tsbench::robot::urdf::load_robot(name).unwrap_or_else(|e| panic!("{e}"))
}

pub fn fixture_robot(file: &str) -> Model {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("fixtures")
        .join(file);
    tsbench::robot::urdf::load_urdf_file(&p).unwrap_or_else(|e| panic!("{e}"))
}

/// All robots the dynamics tests run on.
pub fn all_robots() -> Vec<(String, Model)> {
    vec![
        ("lwr4".into(), robot("lwr4")),
        ("planar4r".into(), robot("planar4r")),
        ("skewed_tree".into(), fixture_robot("skewed_tree.urdf")),
        (
            "prismatic_tree".into(),
            fixture_robot("prismatic_tree.urdf"),
        ),
    ]
}

/// Deterministic pseudo-random numbers in [lo, hi) (SplitMix64).
pub struct Rng(u64);
impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        z ^= z >> 31;
        lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
    }
    pub fn vector(&mut self, n: usize, lo: f64, hi: f64) -> DVector<f64> {
        DVector::from_fn(n, |_, _| self.uniform(lo, hi))
    }
}

pub fn deg(v: &[f64]) -> DVector<f64> {
    DVector::from_iterator(v.len(), v.iter().map(|a| a.to_radians()))
}

pub fn mass_matrix(model: &Model, q: &DVector<f64>) -> DMatrix<f64> {
    let mut d = Data::new(model);
    algorithms::crba(model, &mut d, q).clone()
}

pub fn ee(model: &Model) -> usize {
    model.frame_id("ee").expect("frame ee")
}

pub fn jacobian(model: &Model, q: &DVector<f64>, frame: usize) -> DMatrix<f64> {
    let mut d = Data::new(model);
    algorithms::forward_kinematics(model, &mut d, q);
    let mut j = DMatrix::zeros(6, model.nv);
    frame_jacobian(model, &d, frame, &mut j);
    j
}

pub fn pose(model: &Model, q: &DVector<f64>, frame: usize) -> (Vector3<f64>, Rotation3<f64>) {
    let mut d = Data::new(model);
    algorithms::forward_kinematics(model, &mut d, q);
    let p = frame_placement(model, &d, frame);
    (p.translation, Rotation3::from_matrix_unchecked(p.rotation))
}

/// Max |a − b| over all entries.
pub fn max_abs_diff(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    assert_eq!(a.shape(), b.shape());
    a.iter()
        .zip(b.iter())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// An experiment file of `experiments/` with only `methods` (a TOML list) and no sweeps or variants.
pub fn load_experiment_with_methods(file: &str, methods: &str) -> tsbench::study::LoadedExperiment {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("experiments")
        .join(file);
    let overrides: Vec<tsbench::study::Override> = [
        format!("methods={methods}"),
        "sweeps=[]".into(),
        "variants=[]".into(),
    ]
    .iter()
    .map(|s| s.parse().unwrap())
    .collect();
    tsbench::study::load_with(&[path], &Default::default(), &overrides)
        .unwrap()
        .remove(0)
}
