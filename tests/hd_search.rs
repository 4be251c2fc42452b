//! H_d search against a dense scan along the self-motion manifold, and TS_GH's curvature test at a
//! constructed constrained local maximum.

mod common;
use common::*;
use nalgebra::{DVector, Vector3};
use tsbench::control::criteria::{Criterion, ReflectedMass};
use tsbench::control::hd_search::{HdSearch, HdSettings, HdStatus};
use tsbench::control::redundancy::NullSpace;
use tsbench::control::{orientation_error, TaskSpace, TaskTerms};
use tsbench::error::NumericError;
use tsbench::robot::spatial::Se3;
use tsbench::scaling::laws::{ts_g, ts_gh, LawInputs, TimeScalingLaw};
use tsbench::scaling::{CurvatureProbe, MinimalCurvature, ScalingParams};
use tsbench::Model;

/// −H: turns minima into maxima.
struct Negated;
impl Criterion for Negated {
    fn name(&self) -> &'static str {
        "negated_reflected_mass"
    }
    fn evaluate(
        &self,
        m: &Model,
        t: &mut TaskTerms,
        u: &Vector3<f64>,
        g: &mut DVector<f64>,
    ) -> Result<f64, NumericError> {
        let h = ReflectedMass.evaluate(m, t, u, g)?;
        *g *= -1.0;
        Ok(-h)
    }
}

fn lwr() -> Model {
    let mut m = robot("lwr4");
    m.armature = vec![0.01; 7];
    m
}

/// A search with a budget large enough for a cold start (2000 trials).
fn patient_search(model: &Model, terms: &TaskTerms) -> HdSearch {
    HdSearch::new(
        model,
        terms,
        HdSettings {
            max_iter: 2000,
            ..Default::default()
        },
    )
}

/// H along the manifold: fixed Euclidean steps along ±Z (sign chosen by descent), projected back onto the pose,
/// until H rises. Independent of the search's step control and warm start.
fn scan_to_minimum(model: &Model, q0: &DVector<f64>, u: &Vector3<f64>) -> f64 {
    let mut terms = TaskTerms::new(model, ee(model), TaskSpace::Pose);
    let mut ns = NullSpace::new(7, 6);
    let mut grad = DVector::zeros(7);
    terms.update_configuration(model, q0).unwrap();
    let target = terms.pose;
    let mut q = q0.clone();
    let h_at = |q: &DVector<f64>, terms: &mut TaskTerms, grad: &mut DVector<f64>| {
        terms.update_configuration(model, q).unwrap();
        ReflectedMass.evaluate(model, terms, u, grad).unwrap()
    };
    let mut h = h_at(&q, &mut terms, &mut grad);
    ns.update(&terms).unwrap();
    // first direction: downhill; afterwards keep Z oriented like the previous step
    let mut prev: DVector<f64> = ns.z.row(0).transpose();
    if prev.dot(&grad) > 0.0 {
        prev *= -1.0;
    }
    for _ in 0..20000 {
        ns.update(&terms).unwrap();
        let mut z: DVector<f64> = ns.z.row(0).transpose();
        if z.dot(&prev) < 0.0 {
            z *= -1.0;
        }
        prev.copy_from(&z);
        let mut next = &q + z * 5e-4;
        for _ in 0..6 {
            terms.update_configuration(model, &next).unwrap();
            let ep = target.translation - terms.pose.translation;
            let eo = orientation_error(&target.rotation, &terms.pose.rotation);
            let e = nalgebra::Vector6::new(ep.x, ep.y, ep.z, eo.x, eo.y, eo.z);
            let f = terms.lambda * e;
            next += &terms.minv_jt * DVector::from_column_slice(f.as_slice());
        }
        let hn = h_at(&next, &mut terms, &mut grad);
        if hn > h {
            return h;
        }
        q = next;
        h = hn;
    }
    panic!("scan did not reach a minimum");
}

#[test]
fn search_agrees_with_a_dense_scan_and_stays_on_the_pose() {
    let model = lwr();
    let u = Vector3::new(0.0, 1.0, 0.0);
    for seed in [
        [0.0, 40.0, 0.0, -80.0, 0.0, 60.0, 0.0],
        [-25.0, 50.0, 20.0, -70.0, 10.0, 50.0, 0.0],
        [10.0, 30.0, -30.0, -90.0, 20.0, 45.0, 5.0],
    ] {
        let q0 = deg(&seed);
        let mut terms = TaskTerms::new(&model, ee(&model), TaskSpace::Pose);
        terms.update_configuration(&model, &q0).unwrap();
        let pose: Se3 = terms.pose;
        let mut search = patient_search(&model, &terms);
        let r = search.find(&model, &ReflectedMass, &q0, &pose, &u);
        assert_eq!(r.status, HdStatus::Converged, "{seed:?}");
        let scan = scan_to_minimum(&model, &q0, &u);
        assert!(
            (r.value - scan).abs() < 1e-4,
            "{seed:?}: search {} vs scan {scan}",
            r.value
        );
        // the minimiser keeps the task pose
        terms
            .update_configuration(&model, search.minimiser())
            .unwrap();
        assert!((terms.pose.translation - pose.translation).norm() < 1e-9);
        assert!(orientation_error(&pose.rotation, &terms.pose.rotation).norm() < 1e-9);
        // warm start from there converges at once to the same value
        let again = search.find(&model, &ReflectedMass, &q0, &pose, &u);
        assert!(
            (again.value - r.value).abs() < 1e-9 && again.iterations <= 2,
            "{again:?}"
        );
    }
}

#[test]
fn iteration_budget_is_reported_not_hidden() {
    let model = lwr();
    let q0 = deg(&[-25.0, 50.0, 20.0, -70.0, 10.0, 50.0, 0.0]);
    let mut terms = TaskTerms::new(&model, ee(&model), TaskSpace::Pose);
    terms.update_configuration(&model, &q0).unwrap();
    let pose = terms.pose;
    let mut search = HdSearch::new(
        &model,
        &terms,
        HdSettings {
            max_iter: 1,
            ..Default::default()
        },
    );
    let r = search.find(&model, &ReflectedMass, &q0, &pose, &Vector3::y());
    assert_eq!(r.status, HdStatus::MaxIterations);
    assert!(r.value.is_finite());
}

#[test]
fn gradient_hessian_law_commands_alpha_min_at_a_constrained_maximum() {
    let model = lwr();
    let u = Vector3::z();
    let q0 = deg(&[0.0, 40.0, 0.0, -80.0, 0.0, 60.0, 0.0]);
    let mut terms = TaskTerms::new(&model, ee(&model), TaskSpace::Pose);
    terms.update_configuration(&model, &q0).unwrap();
    let pose = terms.pose;
    // a constrained maximum of H = a constrained minimum of −H
    let mut search = patient_search(&model, &terms);
    let r = search.find(&model, &Negated, &q0, &pose, &u);
    assert_eq!(r.status, HdStatus::Converged);
    let q_max = search.minimiser().clone();
    // perturb slightly along the manifold so that h_n ≠ 0 (at the exact extremum there is no direction)
    let mut ns = NullSpace::new(7, 6);
    terms.update_configuration(&model, &q_max).unwrap();
    ns.update(&terms).unwrap();
    let q = &q_max + ns.z.row(0).transpose() * 2e-3;
    terms.update_configuration(&model, &q).unwrap();
    let mut grad = DVector::zeros(7);
    let h = ReflectedMass
        .evaluate(&model, &mut terms, &u, &mut grad)
        .unwrap();
    ns.update(&terms).unwrap();
    let mut h_n = DVector::zeros(1);
    ns.minimal_gradient(&grad, &mut h_n);
    let mut curvature = MinimalCurvature::new(&model, &terms);
    let at_q = terms.pose;
    let hess = curvature
        .evaluate(
            &model,
            &ReflectedMass,
            &ns,
            &h_n,
            &q,
            &at_q,
            h,
            CurvatureProbe::Fixed(1e-3),
            &u,
        )
        .unwrap();
    assert!(hess < 0.0, "h'_n = {hess} at a maximum");
    let p = ScalingParams::default();
    let x = LawInputs {
        h,
        h_d: f64::NAN,
        minimal_gradient_norm: h_n.norm(),
        e_hdot: 0.0,
        curvature: hess,
        ..Default::default()
    };
    assert_eq!(ts_gh::GradientHessian.command(&p, &x), p.alpha_min);
    // TS_G sees only a small gradient there and would not slow down much
    assert!(ts_g::Gradient.command(&p, &x) > 0.9);
    // at the minimum the curvature is positive
    let mut search = patient_search(&model, &terms);
    search.find(&model, &ReflectedMass, &q0, &pose, &u);
    let q_min = &search.minimiser().clone() + ns.z.row(0).transpose() * 2e-3;
    terms.update_configuration(&model, &q_min).unwrap();
    let h = ReflectedMass
        .evaluate(&model, &mut terms, &u, &mut grad)
        .unwrap();
    ns.update(&terms).unwrap();
    ns.minimal_gradient(&grad, &mut h_n);
    let at_min = terms.pose;
    assert!(
        curvature
            .evaluate(
                &model,
                &ReflectedMass,
                &ns,
                &h_n,
                &q_min,
                &at_min,
                h,
                CurvatureProbe::Fixed(1e-3),
                &u
            )
            .unwrap()
            > 0.0
    );
}

#[test]
fn gradient_hessian_curvature_is_positive_through_the_first_rest_at_the_start_minimum() {
    // lwr_pick_place starts at the constrained minimum of m_u: along the manifold H curves upwards there, so
    // TS_GH must not hold α at α_min during the first rest (it did when q± left the manifold)
    let file =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/lwr_pick_place.toml");
    let overrides: Vec<tsbench::study::Override> = [r#"methods=["ts_gh"]"#, "sweeps=[]"]
        .iter()
        .map(|s| s.parse().unwrap())
        .collect();
    let loaded = tsbench::study::load_with(&[file], &Default::default(), &overrides).unwrap();
    let l = &loaded[0];
    let r = tsbench::run::run(&l.model, &l.cases[0]).unwrap();
    let rest: Vec<f64> = r
        .samples
        .iter()
        .take_while(|s| s.segment == 0 && !s.moving && s.sigma == 0.0)
        .map(|s| s.curvature.expect("TS_GH computes h′_n at every step"))
        .collect();
    assert!(rest.len() >= 250, "first rest has {} samples", rest.len());
    let worst = rest.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(worst > 0.0, "h'_n = {worst} during the first rest");
    assert!(r.samples[..rest.len()].iter().all(|s| s.alpha > 0.9));
}

#[test]
fn warm_started_search_tracks_a_moving_pose_in_about_one_iteration_per_step() {
    // The control loop's use: the pose moves 0.1 mm per step; each step's search starts from the previous
    // minimiser. The quadratic-model step control must converge at every step within a few trials (the
    // earlier doubling/halving control oscillated around the minimum and hit its budget at most steps).
    let model = lwr();
    let u = Vector3::new(0.0, 1.0, 0.0);
    let mut q = deg(&[-25.0, 50.0, 20.0, -70.0, 10.0, 50.0, 0.0]);
    let mut terms = TaskTerms::new(&model, ee(&model), TaskSpace::Pose);
    terms.update_configuration(&model, &q).unwrap();
    let mut pose: Se3 = terms.pose;
    let mut search = patient_search(&model, &terms);
    let cold = search.find(&model, &ReflectedMass, &q, &pose, &u);
    assert_eq!(cold.status, HdStatus::Converged);
    search.settings = HdSettings::default();
    let steps = 200;
    let mut iterations = 0;
    let mut last = cold;
    for k in 0..steps {
        pose.translation.y += 1e-4;
        // the robot follows the pose (one Newton step per control step, like a tracking controller)
        terms.update_configuration(&model, &q).unwrap();
        let ep = pose.translation - terms.pose.translation;
        let eo = orientation_error(&pose.rotation, &terms.pose.rotation);
        let f = terms.lambda * nalgebra::Vector6::new(ep.x, ep.y, ep.z, eo.x, eo.y, eo.z);
        q += &terms.minv_jt * DVector::from_column_slice(f.as_slice());
        let r = search.find(&model, &ReflectedMass, &q, &pose, &u);
        assert_eq!(r.status, HdStatus::Converged, "step {k}: {r:?}");
        iterations += r.iterations;
        last = r;
    }
    let mean = iterations as f64 / steps as f64;
    assert!(mean <= 1.5, "{mean} iterations per step");
    // and the tracked value is the minimum a dense scan finds at the final pose
    let scan = scan_to_minimum(&model, search.minimiser(), &u);
    assert!(
        (last.value - scan).abs() < 1e-4,
        "tracked {} vs scan {scan}",
        last.value
    );
}

/// A probe on a toy problem: H = |q − c|² over all joints, descent −∇H, and a "projection" that reports
/// failure beyond q₀ = `wall` (as a Newton projection that does not reach the task values would).
struct WalledProbe {
    c: DVector<f64>,
    wall: f64,
    dq: DVector<f64>,
    grad: DVector<f64>,
}

impl tsbench::control::hd_search::Probe for WalledProbe {
    fn eval(
        &mut self,
        _: &Model,
        _: &dyn Criterion,
        q: &DVector<f64>,
        _: &Vector3<f64>,
    ) -> Result<f64, NumericError> {
        self.grad = (q - &self.c) * 2.0;
        self.dq = -&self.grad;
        Ok((q - &self.c).norm_squared())
    }
    fn direction(&self) -> &DVector<f64> {
        &self.dq
    }
    fn stationarity(&self) -> f64 {
        self.grad.norm()
    }
    fn slope(&self) -> f64 {
        self.grad.dot(&self.dq)
    }
    fn fix_task(&mut self, _: &Se3, _: Option<&[f64]>) {}
    fn project(
        &mut self,
        _: &Model,
        _: &dyn Criterion,
        _: &Vector3<f64>,
        q: &mut DVector<f64>,
    ) -> Result<bool, NumericError> {
        Ok(q[0] <= self.wall)
    }
}

#[test]
fn trials_the_projection_cannot_bring_back_are_rejected() {
    let model = lwr();
    let q0 = DVector::zeros(7);
    let mut c = DVector::zeros(7);
    c[0] = 1.0; // the minimum lies beyond the wall at q₀ = 0.5
    let probe = WalledProbe {
        c,
        wall: 0.5,
        dq: DVector::zeros(7),
        grad: DVector::zeros(7),
    };
    let mut search = tsbench::control::hd_search::ManifoldSearch::with_probe(
        &model,
        probe,
        HdSettings {
            max_iter: 200,
            max_step: 0.3,
            ..Default::default()
        },
    );
    let r = search.find(&model, &ReflectedMass, &q0, &Se3::identity(), &Vector3::y());
    assert!(
        search.minimiser()[0] <= 0.5,
        "{r:?} at {}",
        search.minimiser()[0]
    );
    assert!(
        search.minimiser()[0] > 0.45,
        "stalled early at {}",
        search.minimiser()[0]
    );
}

#[test]
fn level_searches_do_not_stall_on_a_kept_curvature() {
    // planar4r_scenarios, scenario 5: `nominal` leaves the null space undriven, so its criterion-level search
    // starts far from the minimum at every step. An early line-search version kept a curvature fitted to
    // rounding noise (κ ≈ 1e64) across control steps, every first trial then moved 1e-68 rad and the search
    // stopped at once as "stationary": H_d = H along the whole run (gap 5e-5 kg instead of 0.13 kg). H_d is
    // the constrained minimum of the same manifolds for every method, so it must agree with `ns`'s.
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("experiments/planar4r_scenarios.toml");
    let overrides: Vec<tsbench::study::Override> = [
        r#"methods=["nominal","ns"]"#,
        "sweeps=[]",
        "scenarios.count=6",
    ]
    .iter()
    .map(|s| s.parse().unwrap())
    .collect();
    let mut loaded = tsbench::study::load_with(&[file], &Default::default(), &overrides).unwrap();
    tsbench::study::select(&mut loaded, &["*/scenario=5".to_string()], None).unwrap();
    let l = &loaded[0];
    assert_eq!(l.cases.len(), 2);
    let hd = |method: &str| {
        let case = l.cases.iter().find(|c| c.key.method == method).unwrap();
        let m = tsbench::run::run(&l.model, case).unwrap().metrics;
        m["h_mean_sigma"] - m["hd_gap_mean_sigma"]
    };
    let (nominal, ns) = (hd("nominal"), hd("ns"));
    assert!(
        (nominal - ns).abs() < 0.1 * ns,
        "mean H_d over σ: nominal {nominal} vs ns {ns}"
    );
}
