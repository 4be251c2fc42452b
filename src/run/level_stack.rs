//! The hierarchy's per-step arithmetic (`LevelStack`): every auxiliary level's H_l, ∇H_l, H_{l,d} and law
//! inputs, the inter-level coupling J̄̇_l q̇ by central differences along the motion, and the torque of each
//! level through its null-space projector. The stack and its construction are in `super::stack`.

use super::stack::{LevelGains, LevelStack, SearchCounts};
use crate::control::criteria::Criterion;
use crate::control::hd_search::StartPoint;
use crate::control::impedance::{TaskReference, Wrench};
use crate::control::levels::MAX_LEVELS;
use crate::control::ImpedanceGains;
use crate::error::NumericError;
use crate::robot::model::Model;
use crate::scaling::laws::LawInputs;
use crate::scaling::sync_error;
use nalgebra::{DVector, Vector3};

/// Joint-space length of the central difference that gives J̄̇_l q̇ [rad].
const COUPLING_PROBE: f64 = 1e-6;

impl LevelStack {
    #[allow(clippy::too_many_arguments)]
    pub(super) fn evaluate(
        &mut self,
        model: &Model,
        crit: &dyn Criterion,
        q: &DVector<f64>,
        qd: &DVector<f64>,
        u: &Vector3<f64>,
        counts: &mut SearchCounts,
        inputs: &mut [LawInputs; MAX_LEVELS],
    ) -> Result<(), NumericError> {
        self.levels.evaluate(model, crit, q, Some(qd), u)?;
        let last = self.levels.criterion_level();
        for l in 0..=last {
            self.levels.hier.level_velocity(l, qd, &mut self.v[l]);
            if self.damp_task_velocity && l > 0 && l < last {
                self.levels.hier.jac[l].mul_to(qd, &mut self.damped[l]);
            } else {
                self.damped[l].copy_from(&self.v[l]);
            }
        }
        if self.compensate {
            self.coupling(model, q, qd)?;
        }
        let pose = self.levels.terms.pose;
        for l in 1..=last {
            let g = &self.levels.grads[l];
            self.levels.hier.minimal_gradient(l, g, &mut self.h_n[l]);
            // the level's search starts from this evaluation (the same arithmetic as its probe's at q)
            self.levels.hier.descent(l, &self.h_n[l], &mut self.descent);
            let start = StartPoint {
                h: self.levels.values[l],
                direction: &self.descent,
                stationarity: self.descent.norm(),
                slope: g.dot(&self.descent),
                task_values: &self.levels.x,
            };
            self.hd[l] = if self.hd_search {
                let r = self.searches[l - 1].find_from(model, crit, q, &pose, u, Some(start));
                counts.record(&r);
                r.value
            } else {
                f64::NAN
            };
            let hdot_1 = self.levels.hier.rate(0, g, &self.v[0]);
            let hdot_l = self.levels.hier.rate(l, g, &self.v[l]);
            inputs[l - 1] = LawInputs {
                h: self.levels.values[l],
                h_d: self.hd[l],
                minimal_gradient_norm: self.h_n[l].norm(),
                e_hdot: sync_error(hdot_1, hdot_l),
                curvature: 0.0,
                ..Default::default()
            };
        }
        Ok(())
    }

    /// −J̄̇_l q̇ of every task level l (1 ≤ l < criterion level), by a central difference of J̄_l along q̇.
    ///
    /// With τ = C q̇ + g + Σ J̄_iᵀ F_i and v = J̄ q̇, the level dynamics are Λ̄_l v̇_l = F_l + Λ̄_l J̄̇_l q̇ (J̄ M⁻¹ J̄ᵀ
    /// is block diagonal). q̇ carries the lower levels' velocities, so without the feed-forward −Λ̄_l J̄̇_l q̇ the
    /// criterion's self-motion disturbs level l; with it, v̇_l = Λ̄_l⁻¹ F_l, level l's own second-order dynamics.
    /// The primary task compensates its J̇q̇ in the impedance law. The criterion level (minimal coordinates, whose
    /// J̄_r depends on the choice of Z) is the lowest priority: its coupling disturbs nothing above it.
    pub(super) fn coupling(
        &mut self,
        model: &Model,
        q: &DVector<f64>,
        qd: &DVector<f64>,
    ) -> Result<(), NumericError> {
        let last = self.levels.criterion_level();
        let speed = qd.norm();
        if speed < 1e-12 {
            self.coupling.iter_mut().for_each(|c| c.fill(0.0));
            return Ok(());
        }
        let eps = COUPLING_PROBE / speed;
        self.probe_q.copy_from(q);
        self.probe_q.axpy(eps, qd, 1.0);
        self.ahead.evaluate_task_levels(model, &self.probe_q)?;
        self.probe_q.copy_from(q);
        self.probe_q.axpy(-eps, qd, 1.0);
        self.behind.evaluate_task_levels(model, &self.probe_q)?;
        for l in 1..last {
            let (a, b) = (&self.ahead.hier.jbar[l], &self.behind.hier.jbar[l]);
            for r in 0..self.coupling[l].len() {
                self.coupling[l][r] = -(0..qd.len())
                    .map(|k| (a[(r, k)] - b[(r, k)]) * qd[k])
                    .sum::<f64>()
                    / (2.0 * eps);
            }
        }
        Ok(())
    }

    pub(super) fn torque(
        &mut self,
        gains: &ImpedanceGains,
        reference: &TaskReference,
        blend: f64,
        qd: &DVector<f64>,
        criterion_on: bool,
        tau: &mut DVector<f64>,
    ) -> Wrench {
        let n = tau.len();
        let last = self.levels.criterion_level();
        self.tau_aux.fill(0.0);
        for l in 1..=last {
            let g = self.gains[l];
            let k = if criterion_on { g.k } else { 0.0 };
            let hier = &self.levels.hier;
            if l == last {
                self.tau_last.fill(0.0);
                hier.add_level_torque(
                    l,
                    k,
                    g.d,
                    &self.levels.grads[l],
                    &self.damped[l],
                    &mut self.scratch[l],
                    &mut self.tau_last,
                );
                self.tau_aux += &self.tau_last;
            } else {
                hier.add_level_torque(
                    l,
                    k,
                    g.d,
                    &self.levels.grads[l],
                    &self.damped[l],
                    &mut self.scratch[l],
                    &mut self.tau_aux,
                );
            }
        }
        if self.compensate {
            for l in 1..last {
                self.levels.hier.add_level_feedforward(
                    l,
                    &self.coupling[l],
                    &mut self.scratch[l],
                    &mut self.tau_aux,
                );
            }
        }
        if blend > 0.0 {
            // projector blend on the criterion level: (1 − S) J̄_rᵀF_r + S (−k ∇Hᵀ − d M q̇), the latter unprojected
            let LevelGains { k, d, .. } = self.gains[last];
            let mm = &self.levels.terms.data.mass_matrix;
            for j in 0..n {
                self.tau_free[j] = -k * self.levels.grads[last][j]
                    - d * (0..n).map(|c| mm[(j, c)] * qd[c]).sum::<f64>();
                self.tau_aux[j] -= blend * self.tau_last[j];
            }
        }
        // tau_aux lies in the range of the primary's Nᵀ already, so the projection inside is a no-op for it
        let w = gains.torque(&self.levels.terms, reference, &mut self.tau_aux, tau);
        if blend > 0.0 {
            tau.axpy(blend, &self.tau_free, 1.0);
        }
        w
    }
}
