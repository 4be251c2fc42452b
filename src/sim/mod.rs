//! Fixed-step simulation of M(q)q̈ + C(q,q̇)q̇ + g(q) = τ under a torque held constant over each control period
//! (zero-order hold), integrated with classical RK4 in `substeps` physics steps per control period.

use crate::error::NumericError;
use crate::robot::algorithms::forward_dynamics::{forward_dynamics, forward_dynamics_with};
use crate::robot::data::{same_bits, Data};
use crate::robot::model::Model;
use nalgebra::{DMatrix, DVector};

/// Simulation settings. Defaults: 1 kHz control, 1 physics substep, RK4.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimSettings {
    /// control period Δt \[s\] (default 1e-3)
    pub control_dt: f64,
    /// physics substeps per control period (default 1)
    pub substeps: usize,
}

impl Default for SimSettings {
    fn default() -> Self {
        Self {
            control_dt: 1e-3,
            substeps: 1,
        }
    }
}

impl SimSettings {
    /// Check the settings; the message names the offending key and the allowed values.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.control_dt.is_finite() && self.control_dt > 0.0) {
            return Err(format!(
                "dt = {} must be a finite number > 0 [s]",
                self.control_dt
            ));
        }
        if self.substeps == 0 {
            return Err("substeps must be ≥ 1".into());
        }
        Ok(())
    }
}

/// Robot state.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// joint angles \[rad\]
    pub q: DVector<f64>,
    /// joint velocities [rad/s]
    pub qd: DVector<f64>,
    /// simulated time \[s\]
    pub t: f64,
}

/// Terms of the plant's model already computed at one state (q, q̇) by the same code the plant runs (CRBA, the
/// Cholesky factor of M, RNEA's n(q, q̇)): the controller's, at the state it measured. When (q, q̇) is the plant's
/// state bit for bit, the first RK4 stage solves with them instead of computing them again (the same bits: the
/// same functions of the same inputs).
#[derive(Clone, Copy, Debug)]
pub struct StateTerms<'a> {
    /// joint angles of the terms \[rad\]
    pub q: &'a [f64],
    /// joint velocities of the terms [rad/s]
    pub qd: &'a [f64],
    /// lower Cholesky factor of M(q) (armature included)
    pub mass_factor: &'a DMatrix<f64>,
    /// n(q, q̇) = C(q, q̇)q̇ + g(q) [N·m]
    pub nle: &'a DVector<f64>,
}

/// The plant: owns its own `Data` so that the controller's workspace never aliases it.
#[derive(Clone)]
pub struct Simulator<'m> {
    pub model: &'m Model,
    pub settings: SimSettings,
    pub state: State,
    data: Data,
    // RK4 stages (allocated once)
    kq: [DVector<f64>; 4],
    kv: [DVector<f64>; 4],
    q_tmp: DVector<f64>,
    v_tmp: DVector<f64>,
}

impl<'m> Simulator<'m> {
    pub fn new(
        model: &'m Model,
        settings: SimSettings,
        q0: DVector<f64>,
        qd0: DVector<f64>,
    ) -> Self {
        let n = model.nv;
        let z = || DVector::zeros(n);
        Self {
            model,
            settings,
            state: State {
                q: q0,
                qd: qd0,
                t: 0.0,
            },
            data: Data::new(model),
            kq: [z(), z(), z(), z()],
            kv: [z(), z(), z(), z()],
            q_tmp: z(),
            v_tmp: z(),
        }
    }

    /// Advance one control period with torque `tau` [N·m] held constant.
    pub fn step(&mut self, tau: &DVector<f64>) -> Result<(), NumericError> {
        self.step_with(tau, None)
    }

    /// [`Simulator::step`], the first RK4 stage solved with `known` when those terms are at the plant's state
    /// bit for bit (otherwise computed as in `step`): the same result, one CRBA, factor and RNEA fewer.
    pub fn step_with(
        &mut self,
        tau: &DVector<f64>,
        known: Option<StateTerms<'_>>,
    ) -> Result<(), NumericError> {
        if tau.iter().any(|x| !x.is_finite()) {
            return Err(NumericError::NonFinite {
                what: "commanded torque",
            });
        }
        let h = self.settings.control_dt / self.settings.substeps as f64;
        let mut known = known.filter(|k| {
            same_bits(k.q, self.state.q.as_slice()) && same_bits(k.qd, self.state.qd.as_slice())
        });
        for _ in 0..self.settings.substeps {
            self.rk4(h, tau, known.take())?;
        }
        self.state.t += self.settings.control_dt;
        Ok(())
    }

    /// One RK4 step of length h; `start` holds the terms at the current state (see [`StateTerms`]).
    fn rk4(
        &mut self,
        h: f64,
        tau: &DVector<f64>,
        start: Option<StateTerms<'_>>,
    ) -> Result<(), NumericError> {
        let s = &mut self.state;
        let offsets = [0.0, 0.5 * h, 0.5 * h, h];
        for k in 0..4 {
            self.q_tmp.copy_from(&s.q);
            self.v_tmp.copy_from(&s.qd);
            if k > 0 {
                self.q_tmp.axpy(offsets[k], &self.kq[k - 1], 1.0);
                self.v_tmp.axpy(offsets[k], &self.kv[k - 1], 1.0);
            }
            let ddq = match (k, start) {
                (0, Some(known)) => {
                    forward_dynamics_with(&mut self.data, known.mass_factor, known.nle, tau)?
                }
                _ => forward_dynamics(self.model, &mut self.data, &self.q_tmp, &self.v_tmp, tau)?,
            };
            self.kv[k].copy_from(ddq);
            self.kq[k].copy_from(&self.v_tmp);
        }
        for k in 0..4 {
            let w = h / 6.0 * if k == 1 || k == 2 { 2.0 } else { 1.0 };
            s.q.axpy(w, &self.kq[k], 1.0);
            s.qd.axpy(w, &self.kv[k], 1.0);
        }
        if s.q.iter().chain(s.qd.iter()).any(|x| !x.is_finite()) {
            return Err(NumericError::NonFinite {
                what: "simulated state",
            });
        }
        Ok(())
    }
}
