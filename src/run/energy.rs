//! Energy bookkeeping of the scaled closed loop (beyond the paper, which leaves stability under a time-varying α
//! open): the power the time scaling injects, an energy tank that pays for it, and the balance of the storage.
//!
//! **Balance.** With M q̈ + C q̇ + g = τ and Ṁ − 2C skew, the robot's kinetic energy T = ½ q̇ᵀM q̇ obeys
//! Ṫ = q̇ᵀ(τ − g) (gravity is compensated by the controller). The torque of a step, held over the step, is split
//! into ports whose work is the held torque against q̇, integrated by the trapezoid rule over the step:
//!
//!   τ − g = Jᵀ(K e + D ė) (impedance) + JᵀΛ(α² x″ − J̇q̇) (nominal feed-forward) + JᵀΛ α̇ x′ (scaling)
//!           + (C q̇ + g)_held − g(q(t)) (compensation) + τ_rest (null space, auxiliary levels, projector blend),
//!
//! so ΔT = Σ ports + the plant's integration error, which `tests/energy_balance.rs` bounds.
//!
//! **The scaling's port.** Time scaling gives ẋ_d = α x′ and ẍ_d = α² x″ + α̇ x′ (x′ = dx_p/dτ). The element it
//! adds to the controller is the feed-forward force Λ α̇ x′, a non-passive action whose power on the robot,
//! P_α = α̇ · ẋᵀΛx′, is what it injects (task-energy tanks: Schindlbeck & Haddadin, ICRA 2015; energy tanks:
//! Ferraguti, Secchi & Fantuzzi, ICRA 2013). Slowing down while moving returns energy (P_α < 0), resuming speed
//! takes it. The impedance's error storage ½ėᵀΛė + ½eᵀKe receives nothing from the scaling under exact
//! feed-forward (the continuous closed loop is Λë + Dė + Ke = 0 whatever α does), which is why the port is
//! defined on the physical energy, where the scaling does act.
//!
//! **Tank.** E_{k+1} = E_k − P_α,k Δt with E₀ = `scaling.tank_initial` \[J\] and P_α,k from the velocity measured
//! at step k: the causal form a controller can enforce. `ts_hd_tank` limits α̇ so that E never becomes
//! negative; every other clock method only monitors it. The ledger's `scaling` port is the same energy by the
//! trapezoid rule; the two differ by the change of ẋ within each step.

use super::Decision;
use crate::control::impedance::Wrench;
use crate::control::TaskTerms;
use crate::robot::algorithms::energy::kinetic_energy;
use nalgebra::{DVector, Vector6};

/// Work of the held torque's ports over a run (trapezoid rule over each step) \[J\].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PortLedger {
    /// Jᵀ(K e + D ė): the impedance spring and damper
    pub impedance: f64,
    /// JᵀΛ(α² x″ − J̇q̇): the feed-forward of the path's shape (zero without feed-forward)
    pub feedforward: f64,
    /// JᵀΛ α̇ x′: the scaling's feed-forward
    pub scaling: f64,
    /// the held C q̇ + g (or g) against the gravity of the moving robot
    pub compensation: f64,
    /// null space, auxiliary levels, projector blend
    pub rest: f64,
}

impl PortLedger {
    /// ∫ q̇ᵀ(τ − g) dt, the sum of the ports.
    pub fn sum(&self) -> f64 {
        self.impedance + self.feedforward + self.scaling + self.compensation + self.rest
    }
}

/// Held joint torques of the open step, one per port (compensation without its −g(q(t)) part).
#[derive(Clone, Debug)]
struct HeldPorts {
    impedance: DVector<f64>,
    feedforward: DVector<f64>,
    scaling: DVector<f64>,
    compensation: DVector<f64>,
    rest: DVector<f64>,
    /// q̇ and g at the start of the step
    qd: DVector<f64>,
    gravity: DVector<f64>,
}

/// The per-run monitor: tank, injected energy, port ledger and the kinetic-energy balance.
#[derive(Clone, Debug)]
pub struct EnergyMonitor {
    /// tank energy E \[J\]
    pub tank: f64,
    /// smallest E so far \[J\]
    pub tank_min: f64,
    /// Σ max(P_α,k, 0) Δt \[J\]
    pub injected: f64,
    pub ports: PortLedger,
    /// kinetic energy at the first and at the latest step \[J\]
    pub kinetic_start: f64,
    pub kinetic: f64,
    held: HeldPorts,
    steps: usize,
    /// steps whose reference did not come from the path clock (set-point methods): no P_α
    pub off_clock_steps: usize,
}

/// Λx′ in task coordinates (x′ in the task rows of a 6-vector): the scaling's feed-forward force per unit α̇.
fn lambda_tangent(terms: &TaskTerms, path_tangent: &Vector6<f64>) -> Vector6<f64> {
    let rows = terms.task.rows();
    let mut f = Vector6::zeros();
    for a in 0..rows.len() {
        for (b, &rb) in rows.iter().enumerate() {
            f[a] += terms.lambda[(a, b)] * path_tangent[rb];
        }
    }
    f
}

/// ẋᵀΛx′ for the force per unit α̇ `force`: P_α per unit α̇ [J/s per 1/s].
fn port_coefficient(terms: &TaskTerms, force: &Vector6<f64>) -> f64 {
    let rows = terms.task.rows();
    rows.iter()
        .enumerate()
        .fold(0.0, |c, (a, &ra)| c + terms.twist[ra] * force[a])
}

/// ẋᵀΛx′ in task coordinates: P_α per unit α̇ [J/s per 1/s].
pub fn scaling_port_coefficient(terms: &TaskTerms, path_tangent: &Vector6<f64>) -> f64 {
    port_coefficient(terms, &lambda_tangent(terms, path_tangent))
}

/// The rate change (α, α̇) of one step such that the tank E stays ≥ 0: if the filtered α̇ would draw more
/// than E in this step, α̇ is lowered to E / (c Δt) and α follows it from its previous value.
pub fn limit_to_tank(
    tank: f64,
    coefficient: f64,
    dt: f64,
    alpha_previous: f64,
    (alpha, alpha_dot): (f64, f64),
) -> (f64, f64) {
    let power = alpha_dot * coefficient;
    if power * dt <= tank.max(0.0) {
        return (alpha, alpha_dot);
    }
    let limited = tank.max(0.0) / (coefficient * dt);
    (alpha_previous + limited * dt, limited)
}

impl EnergyMonitor {
    pub fn new(n: usize, tank_initial: f64) -> Self {
        let z = || DVector::zeros(n);
        Self {
            tank: tank_initial,
            tank_min: tank_initial,
            injected: 0.0,
            ports: PortLedger::default(),
            kinetic_start: f64::NAN,
            kinetic: f64::NAN,
            held: HeldPorts {
                impedance: z(),
                feedforward: z(),
                scaling: z(),
                compensation: z(),
                rest: z(),
                qd: z(),
                gravity: z(),
            },
            steps: 0,
            off_clock_steps: 0,
        }
    }

    /// Record one control step after its torque: `terms` at the step's state, `wrench` and `tau` of the step,
    /// `path_tangent` x′ at the step's clock (task rows of a 6-vector), `decision` the step's scaling. Closes
    /// the previous step's port work with this step's velocity.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn record(
        &mut self,
        terms: &TaskTerms,
        wrench: &Wrench,
        decision: &Decision,
        path_tangent: &Vector6<f64>,
        qd: &DVector<f64>,
        tau: &DVector<f64>,
        feedforward: bool,
        dt: f64,
    ) {
        let data = &terms.data;
        let n = qd.len();
        self.kinetic = kinetic_energy(data, qd);
        let h = &mut self.held;
        if self.steps > 0 {
            let work = |t: &DVector<f64>| 0.5 * (h.qd.dot(t) + qd.dot(t)) * dt;
            let p = &mut self.ports;
            p.impedance += work(&h.impedance);
            p.feedforward += work(&h.feedforward);
            p.scaling += work(&h.scaling);
            p.rest += work(&h.rest);
            let start: f64 = (0..n)
                .map(|j| h.qd[j] * (h.compensation[j] - h.gravity[j]))
                .sum();
            let end: f64 = (0..n)
                .map(|j| qd[j] * (h.compensation[j] - data.gravity[j]))
                .sum();
            p.compensation += 0.5 * (start + end) * dt;
        } else {
            self.kinetic_start = self.kinetic;
        }
        self.steps += 1;

        // open this step: the held torques of its ports
        let on_clock = decision.on_clock && feedforward;
        let per_rate = if on_clock {
            lambda_tangent(terms, path_tangent)
        } else {
            Vector6::zeros()
        };
        let coefficient = port_coefficient(terms, &per_rate);
        let scaling_force = per_rate * decision.alpha_dot;
        let m = terms.task.dim();
        for j in 0..n {
            let jt = |f: &Vector6<f64>| (0..m).map(|a| terms.jac[(a, j)] * f[a]).sum::<f64>();
            h.impedance[j] = jt(&(wrench.spring + wrench.damper));
            h.scaling[j] = jt(&scaling_force);
            h.feedforward[j] = jt(&wrench.feedforward) - h.scaling[j];
            h.compensation[j] = if feedforward {
                data.nle[j]
            } else {
                data.gravity[j]
            };
            h.rest[j] = tau[j] - h.compensation[j] - jt(&wrench.total);
        }
        h.qd.copy_from(qd);
        h.gravity.copy_from(&data.gravity);

        if !decision.on_clock {
            self.off_clock_steps += 1;
            return;
        }
        let power = decision.alpha_dot * coefficient;
        self.injected += power.max(0.0) * dt;
        self.tank -= power * dt;
        self.tank_min = self.tank_min.min(self.tank);
    }

    /// ΔT over the run minus the ports' work \[J\]: the plant's integration error (the last step is still open).
    pub fn balance_residual(&self) -> f64 {
        (self.kinetic - self.kinetic_start) - self.ports.sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tank_limit_holds_the_rate_at_what_the_tank_can_pay() {
        // enough energy: unchanged
        assert_eq!(
            limit_to_tank(1.0, 2.0, 1e-3, 0.5, (0.51, 10.0)),
            (0.51, 10.0)
        );
        // slowing down always passes (it fills the tank)
        assert_eq!(
            limit_to_tank(0.0, 2.0, 1e-3, 0.5, (0.49, -10.0)),
            (0.49, -10.0)
        );
        // 0.01 J for a step that wants 0.02 J: half the rate
        let (a, ad) = limit_to_tank(0.01, 2.0, 1e-3, 0.5, (0.51, 10.0));
        assert!((ad - 5.0).abs() < 1e-12 && (a - 0.505).abs() < 1e-12);
        // empty tank: α is held
        assert_eq!(limit_to_tank(0.0, 2.0, 1e-3, 0.5, (0.51, 10.0)), (0.5, 0.0));
    }
}
