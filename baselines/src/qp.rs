//! Clarabel plumbing shared by every QP baseline.
//!
//! Problem form (Clarabel's):  minimise ½ xᵀ P x + qᵀ x  subject to  A x + s = b,  s ∈ K,
//! with K a product of zero cones (equalities, `A x = b`) and non-negative cones (`A x ≤ b`), in row order.
//!
//! A [`ReusableQp`] keeps one Clarabel solver for a fixed sparsity pattern: the first solve builds it, later
//! solves overwrite P, q, A, b with `update_*` (presolve and zero dropping are off so that the pattern stays
//! fixed; Clarabel has no warm start, each solve starts from its own initial point). Dense matrices go in;
//! entries outside the declared pattern must be zero, which is checked.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::DMatrix;

/// Block of constraint rows with one cone type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConeBlock {
    /// `rows` equality constraints
    Zero(usize),
    /// `rows` inequality constraints `a x ≤ b`
    Nonnegative(usize),
}

impl ConeBlock {
    pub fn rows(&self) -> usize {
        match *self {
            ConeBlock::Zero(r) | ConeBlock::Nonnegative(r) => r,
        }
    }
    fn to_clarabel(self) -> SupportedConeT<f64> {
        match self {
            ConeBlock::Zero(r) => SupportedConeT::ZeroConeT(r),
            ConeBlock::Nonnegative(r) => SupportedConeT::NonnegativeConeT(r),
        }
    }
}

/// Solver outcome. Every Clarabel status maps to one variant; a failed setup is a status too.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum QpStatus {
    Solved,
    AlmostSolved,
    PrimalInfeasible,
    DualInfeasible,
    AlmostPrimalInfeasible,
    AlmostDualInfeasible,
    MaxIterations,
    MaxTime,
    NumericalError,
    InsufficientProgress,
    CallbackTerminated,
    Unsolved,
    /// Clarabel rejected the problem data (dimension or settings error) or a non-finite input
    SetupFailed,
}

impl QpStatus {
    pub fn from_clarabel(s: SolverStatus) -> Self {
        match s {
            SolverStatus::Solved => QpStatus::Solved,
            SolverStatus::AlmostSolved => QpStatus::AlmostSolved,
            SolverStatus::PrimalInfeasible => QpStatus::PrimalInfeasible,
            SolverStatus::DualInfeasible => QpStatus::DualInfeasible,
            SolverStatus::AlmostPrimalInfeasible => QpStatus::AlmostPrimalInfeasible,
            SolverStatus::AlmostDualInfeasible => QpStatus::AlmostDualInfeasible,
            SolverStatus::MaxIterations => QpStatus::MaxIterations,
            SolverStatus::MaxTime => QpStatus::MaxTime,
            SolverStatus::NumericalError => QpStatus::NumericalError,
            SolverStatus::InsufficientProgress => QpStatus::InsufficientProgress,
            SolverStatus::CallbackTerminated => QpStatus::CallbackTerminated,
            SolverStatus::Unsolved => QpStatus::Unsolved,
        }
    }

    /// Only `Solved` counts as a solution; everything else goes through the shared fallback policy.
    pub fn is_solved(&self) -> bool {
        *self == QpStatus::Solved
    }

    pub fn as_str(&self) -> &'static str {
        match self {
            QpStatus::Solved => "solved",
            QpStatus::AlmostSolved => "almost_solved",
            QpStatus::PrimalInfeasible => "primal_infeasible",
            QpStatus::DualInfeasible => "dual_infeasible",
            QpStatus::AlmostPrimalInfeasible => "almost_primal_infeasible",
            QpStatus::AlmostDualInfeasible => "almost_dual_infeasible",
            QpStatus::MaxIterations => "max_iterations",
            QpStatus::MaxTime => "max_time",
            QpStatus::NumericalError => "numerical_error",
            QpStatus::InsufficientProgress => "insufficient_progress",
            QpStatus::CallbackTerminated => "callback_terminated",
            QpStatus::Unsolved => "unsolved",
            QpStatus::SetupFailed => "setup_failed",
        }
    }
}

/// Flat solver settings with documented defaults (a subset of Clarabel's, the ones a baseline may tune).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QpSettings {
    /// iteration limit (default 50: per-step QPs here are small and well scaled)
    pub max_iter: u32,
    /// absolute duality-gap tolerance (default 1e-8)
    pub tol_gap_abs: f64,
    /// relative duality-gap tolerance (default 1e-8)
    pub tol_gap_rel: f64,
    /// feasibility tolerance (default 1e-8)
    pub tol_feas: f64,
    /// sparse factorisation of the KKT system (default QDLDL: faster on these small QPs, see the README's
    /// performance table and `benches/step.rs`)
    pub kkt_solver: KktSolver,
}

/// Clarabel's direct solver for the KKT system.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum KktSolver {
    /// QDLDL (Clarabel's default)
    #[default]
    Qdldl,
    /// faer's sparse LDLᵀ (Clarabel feature `faer-sparse`)
    Faer,
}

impl KktSolver {
    /// Clarabel's name of the method (`direct_solve_method`).
    pub fn clarabel_name(self) -> &'static str {
        match self {
            KktSolver::Qdldl => "qdldl",
            KktSolver::Faer => "faer",
        }
    }
}

impl Default for QpSettings {
    fn default() -> Self {
        Self {
            max_iter: 50,
            tol_gap_abs: 1e-8,
            tol_gap_rel: 1e-8,
            tol_feas: 1e-8,
            kkt_solver: KktSolver::default(),
        }
    }
}

impl QpSettings {
    pub fn validate(&self) -> Result<(), String> {
        if self.max_iter == 0 {
            return Err("max_iter must be ≥ 1".into());
        }
        for (k, v) in [
            ("tol_gap_abs", self.tol_gap_abs),
            ("tol_gap_rel", self.tol_gap_rel),
            ("tol_feas", self.tol_feas),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{k} = {v} must be a finite number > 0"));
            }
        }
        Ok(())
    }

    /// Clarabel settings: quiet, no presolve, structural zeros kept (both required by `update_*`).
    pub fn to_clarabel(&self) -> DefaultSettings<f64> {
        DefaultSettings {
            verbose: false,
            presolve_enable: false,
            input_sparse_dropzeros: false,
            max_iter: self.max_iter,
            tol_gap_abs: self.tol_gap_abs,
            tol_gap_rel: self.tol_gap_rel,
            tol_feas: self.tol_feas,
            direct_solve_method: self.kkt_solver.clarabel_name().to_string(),
            ..DefaultSettings::default()
        }
    }
}

/// A CSC matrix with a fixed sparsity pattern, filled from dense matrices.
#[derive(Clone, Debug)]
pub struct CscBuilder {
    csc: CscMatrix<f64>,
    /// (row, col) of each stored entry, in CSC order
    entries: Vec<(usize, usize)>,
}

impl CscBuilder {
    /// Pattern = the entries where `mask(r, c)` is true (kept even when their value is zero).
    /// With `upper_triangular`, only r ≤ c is stored (Clarabel's P).
    pub fn from_mask(
        rows: usize,
        cols: usize,
        upper_triangular: bool,
        mask: impl Fn(usize, usize) -> bool,
    ) -> Self {
        let mut colptr = Vec::with_capacity(cols + 1);
        let mut rowval = Vec::new();
        let mut entries = Vec::new();
        colptr.push(0);
        for c in 0..cols {
            for r in 0..rows {
                if (!upper_triangular || r <= c) && mask(r, c) {
                    rowval.push(r);
                    entries.push((r, c));
                }
            }
            colptr.push(rowval.len());
        }
        let nnz = rowval.len();
        Self {
            csc: CscMatrix::new(rows, cols, colptr, rowval, vec![0.0; nnz]),
            entries,
        }
    }

    /// Dense pattern (every entry, or the upper triangle).
    pub fn dense(rows: usize, cols: usize, upper_triangular: bool) -> Self {
        Self::from_mask(rows, cols, upper_triangular, |_, _| true)
    }

    /// Copy values from `dense`. Fails with the first (row, col) outside the pattern holding a non-zero value
    /// (for an upper-triangular pattern the lower triangle is ignored).
    pub fn fill(&mut self, dense: &DMatrix<f64>) -> Result<(), (usize, usize)> {
        assert_eq!(
            dense.shape(),
            (self.csc.m, self.csc.n),
            "dense matrix shape does not match the pattern"
        );
        for (k, &(r, c)) in self.entries.iter().enumerate() {
            self.csc.nzval[k] = dense[(r, c)];
        }
        let upper = self.entries.iter().all(|&(r, c)| r <= c);
        let stored = self.entries.len();
        if stored < self.csc.m * self.csc.n {
            // check the complement only when the pattern is not dense
            let mut k = 0;
            for c in 0..self.csc.n {
                for r in 0..self.csc.m {
                    if k < stored && self.entries[k] == (r, c) {
                        k += 1;
                    } else if !(upper && r > c) && dense[(r, c)] != 0.0 {
                        return Err((r, c));
                    }
                }
            }
        }
        Ok(())
    }

    pub fn matrix(&self) -> &CscMatrix<f64> {
        &self.csc
    }

    pub fn values(&self) -> &Vec<f64> {
        &self.csc.nzval
    }

    pub fn nnz(&self) -> usize {
        self.entries.len()
    }
}

/// Result of one solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QpOutcome {
    pub status: QpStatus,
    pub iterations: u32,
    /// primal objective ½xᵀPx + qᵀx (NaN unless solved)
    pub objective: f64,
}

/// A Clarabel solver reused across solves of problems with one sparsity pattern and cone structure.
pub struct ReusableQp {
    n: usize,
    m: usize,
    cones: Vec<SupportedConeT<f64>>,
    settings: DefaultSettings<f64>,
    p: CscBuilder,
    a: CscBuilder,
    solver: Option<DefaultSolver<f64>>,
    x: Vec<f64>,
    z: Vec<f64>,
    q_buf: Vec<f64>,
    b_buf: Vec<f64>,
}

impl ReusableQp {
    /// `p_pattern` (n×n, upper triangular) and `a_pattern` (m×n, m = Σ cone rows) fix the sparsity.
    pub fn new(
        p_pattern: CscBuilder,
        a_pattern: CscBuilder,
        cones: &[ConeBlock],
        settings: &QpSettings,
    ) -> Self {
        let n = p_pattern.matrix().n;
        let m = a_pattern.matrix().m;
        assert_eq!(a_pattern.matrix().n, n, "A must have n columns");
        assert_eq!(
            cones.iter().map(|c| c.rows()).sum::<usize>(),
            m,
            "cone rows must add up to the rows of A"
        );
        Self {
            n,
            m,
            cones: cones.iter().map(|c| c.to_clarabel()).collect(),
            settings: settings.to_clarabel(),
            p: p_pattern,
            a: a_pattern,
            solver: None,
            x: vec![f64::NAN; n],
            z: vec![f64::NAN; m],
            q_buf: vec![0.0; n],
            b_buf: vec![0.0; m],
        }
    }

    /// Number of variables and constraint rows.
    pub fn dims(&self) -> (usize, usize) {
        (self.n, self.m)
    }

    /// Solve with new data. `p` is read in its upper triangle. Non-finite data or data outside the
    /// pattern give `SetupFailed` (never a panic).
    pub fn solve(&mut self, p: &DMatrix<f64>, q: &[f64], a: &DMatrix<f64>, b: &[f64]) -> QpOutcome {
        let failed = QpOutcome {
            status: QpStatus::SetupFailed,
            iterations: 0,
            objective: f64::NAN,
        };
        assert_eq!(q.len(), self.n);
        assert_eq!(b.len(), self.m);
        if p.iter()
            .chain(q)
            .chain(a.iter())
            .chain(b)
            .any(|v| !v.is_finite())
        {
            self.x.fill(f64::NAN);
            return failed;
        }
        if self.p.fill(p).is_err() || self.a.fill(a).is_err() {
            self.x.fill(f64::NAN);
            return failed;
        }
        self.q_buf.copy_from_slice(q);
        self.b_buf.copy_from_slice(b);
        let solver = match self.solver.as_mut() {
            Some(s) => {
                let ok = s.update_P(self.p.values()).is_ok()
                    && s.update_A(self.a.values()).is_ok()
                    && s.update_q(&self.q_buf).is_ok()
                    && s.update_b(&self.b_buf).is_ok();
                if !ok {
                    self.solver = None;
                    return self.solve(p, q, a, b);
                }
                s
            }
            None => {
                match DefaultSolver::new(
                    self.p.matrix(),
                    q,
                    self.a.matrix(),
                    b,
                    &self.cones,
                    self.settings.clone(),
                ) {
                    Ok(s) => self.solver.insert(s),
                    Err(_) => {
                        self.x.fill(f64::NAN);
                        return failed;
                    }
                }
            }
        };
        solver.solve();
        let sol = &solver.solution;
        let status = QpStatus::from_clarabel(sol.status);
        self.x.copy_from_slice(&sol.x);
        self.z.copy_from_slice(&sol.z);
        QpOutcome {
            status,
            iterations: sol.iterations,
            objective: if status.is_solved() {
                sol.obj_val
            } else {
                f64::NAN
            },
        }
    }

    /// Primal solution of the last solve (NaN after a failed setup).
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// Dual solution (constraint multipliers, Clarabel's sign convention: z ∈ K*) of the last solve.
    pub fn z(&self) -> &[f64] {
        &self.z
    }
}
