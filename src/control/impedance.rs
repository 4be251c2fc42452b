//! Cartesian impedance with operational-space feed-forward (Khatib 1987; damping by the factorisation design of
//! Albu-Schäffer et al. 2003):
//!
//!   τ = C(q,q̇)q̇ + g(q) + Jᵀ [Λ(ẍ_d − J̇q̇) + K e + D ė] + Nᵀ τ_ns,
//!   e = [p_d − p; log(R_d Rᵀ)],  ė = ẋ_d − J q̇,  D = Λ^{½} D_ζ K^{½} + K^{½} D_ζ Λ^{½}.
//!
//! With this law the task error obeys Λ ë + D ė + K e = 0 independently of τ_ns, and D gives every
//! Λ-eigenmode the damping ratio ζ. Without feed-forward (`feedforward = false`) the law is the plain
//! impedance τ = g + Jᵀ(K e + D ė) + Nᵀ τ_ns.

use super::terms::TaskTerms;
use nalgebra::{DVector, Matrix3, Matrix6, Rotation3, UnitQuaternion, Vector3, Vector6};

/// Impedance parameters (all per experiment).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImpedanceGains {
    /// translational stiffness [N/m]
    pub k_pos: f64,
    /// rotational stiffness [N·m/rad]
    pub k_rot: f64,
    /// damping ratio of every task-space mode [-]
    pub zeta: f64,
    /// operational-space feed-forward and Coriolis/centrifugal compensation
    pub feedforward: bool,
}

impl Default for ImpedanceGains {
    fn default() -> Self {
        Self {
            k_pos: 1000.0,
            k_rot: 100.0,
            zeta: 0.7,
            feedforward: true,
        }
    }
}

/// World-frame rotation vector θ·a of R_d Rᵀ (log map), robust for small angles. Closed form: the quaternion of
/// the (orthonormal) relative rotation by Shepperd's method, no iteration; non-finite input gives NaN.
pub fn orientation_error(r_desired: &Matrix3<f64>, r: &Matrix3<f64>) -> Vector3<f64> {
    let relative = r_desired * r.transpose();
    if !relative.iter().all(|x| x.is_finite()) {
        return Vector3::repeat(f64::NAN);
    }
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(relative));
    let (w, v) = (q.w, q.vector().into_owned());
    let (w, v) = if w < 0.0 { (-w, -v) } else { (w, v) };
    let s = v.norm();
    if s < 1e-12 {
        return v * 2.0;
    }
    v * (2.0 * s.atan2(w) / s)
}

/// Desired task state for the impedance law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskReference {
    pub position: Vector3<f64>,
    pub rotation: Matrix3<f64>,
    /// desired twist [m/s; rad/s]
    pub velocity: Vector6<f64>,
    /// desired acceleration [m/s²; rad/s²]
    pub acceleration: Vector6<f64>,
}

/// The task wrench of one step and its parts, in task coordinates (entry a is task row a; entries ≥ m are 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wrench {
    /// F = K e + D ė (+ Λ(ẍ_d − J̇q̇) with feed-forward) [N; N·m]
    pub total: Vector6<f64>,
    /// K e
    pub spring: Vector6<f64>,
    /// D ė
    pub damper: Vector6<f64>,
    /// Λ(ẍ_d − J̇q̇) (zero without feed-forward)
    pub feedforward: Vector6<f64>,
    /// e in task coordinates [m; rad]
    pub error: Vector6<f64>,
    /// ė = ẋ_d − J q̇ in task coordinates [m/s; rad/s]
    pub error_rate: Vector6<f64>,
    /// the full 6-D pose error [p_d − p; log(R_d Rᵀ)]
    pub error_full: Vector6<f64>,
}

impl ImpedanceGains {
    pub fn validate(&self) -> Result<(), String> {
        for (k, v) in [
            ("k_pos", self.k_pos),
            ("k_rot", self.k_rot),
            ("zeta", self.zeta),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{k} = {v} must be a finite number ≥ 0"));
            }
        }
        Ok(())
    }

    /// Task wrench F and its parts (task coordinates, first m entries) for reference `r` at the state in `terms`.
    pub fn wrench(&self, terms: &TaskTerms, r: &TaskReference) -> Wrench {
        let rows = terms.task.rows();
        let m = rows.len();
        let ep = r.position - terms.pose.translation;
        let eo = orientation_error(&r.rotation, &terms.pose.rotation);
        let e_full = Vector6::new(ep.x, ep.y, ep.z, eo.x, eo.y, eo.z);
        let mut e = Vector6::zeros();
        let mut ed = Vector6::zeros();
        let mut acc = Vector6::zeros();
        let mut k = Vector6::zeros();
        for (a, &row) in rows.iter().enumerate() {
            e[a] = e_full[row];
            ed[a] = r.velocity[row] - terms.twist[row];
            acc[a] = r.acceleration[row] - terms.jdot_qdot[row];
            k[a] = if row < 3 { self.k_pos } else { self.k_rot };
        }
        let d = self.damping(&terms.lambda, &k, m);
        let spring = Vector6::from_fn(|i, _| k[i] * e[i]);
        let damper = d * ed;
        let mut total = spring + damper;
        let mut feedforward = Vector6::zeros();
        if self.feedforward {
            feedforward = terms.lambda * acc;
            total += feedforward;
        }
        for i in m..6 {
            total[i] = 0.0;
            feedforward[i] = 0.0;
        }
        Wrench {
            total,
            spring,
            damper,
            feedforward,
            error: e,
            error_rate: ed,
            error_full: e_full,
        }
    }

    /// D = A D_ζ K½ + K½ D_ζ A with A = Λ^{½} (symmetric square root of the m×m task block; unused rows have
    /// K = 0).
    pub fn damping(&self, lambda: &Matrix6<f64>, k: &Vector6<f64>, m: usize) -> Matrix6<f64> {
        let a = super::task_matrices::sqrt_psd(lambda, m);
        let k_half = Matrix6::from_diagonal(&k.map(|x| x.sqrt()));
        (a * k_half + k_half * a) * self.zeta
    }

    /// Full control torque into `tau`: gravity (or C q̇ + g with feed-forward), the task wrench through Jᵀ,
    /// and `tau_ns` projected into the dynamically consistent null space (`tau_ns` is overwritten).
    pub fn torque(
        &self,
        terms: &TaskTerms,
        r: &TaskReference,
        tau_ns: &mut DVector<f64>,
        tau: &mut DVector<f64>,
    ) -> Wrench {
        let w = self.wrench(terms, r);
        let f = &w.total;
        terms.project_null_space(tau_ns);
        let n = tau.len();
        let m = terms.task.dim();
        for j in 0..n {
            let jt_f: f64 = (0..m).map(|a| terms.jac[(a, j)] * f[a]).sum();
            let comp = if self.feedforward {
                terms.data.nle[j]
            } else {
                terms.data.gravity[j]
            };
            tau[j] = comp + jt_f + tau_ns[j];
        }
        w
    }
}
