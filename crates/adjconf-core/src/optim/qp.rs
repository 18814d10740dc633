//! The QP subproblem of one SQP iteration, solved by Clarabel.
//!
//! This is the only file of adjconf that imports `clarabel`.
//!
//! Given the current point `x`, the model Hessian `B`, the gradient `g`,
//! constraint values and Jacobians, the **plain** QP is, over the step `d`,
//!
//! ```text
//! minimise    gᵀd + ½ dᵀBd
//! subject to  c_E + J_E d = 0,   c_I + J_I d ≥ 0,   lo − x ≤ d ≤ hi − x
//! ```
//!
//! and the **elastic** QP adds ℓ1 slacks `v, w ∈ ℝ^{m_E}`, `t ∈ ℝ^{m_I}` with
//! penalty `ρ`:
//!
//! ```text
//! minimise    gᵀd + ½ dᵀBd + ρ (Σ v + Σ w + Σ t)
//! subject to  c_E + J_E d = v − w,      v, w ≥ 0
//!             c_I + J_I d + t ≥ 0,      t ≥ 0
//!             lo − x ≤ d ≤ hi − x       (finite bounds only)
//! ```
//!
//! which is always feasible (the bounds contain `d = 0` because iterates stay
//! inside them). In Clarabel's form `min ½ zᵀPz + qᵀz, Az + s = b, s ∈ K` the
//! equality rows go to a zero cone and everything else to one nonnegative
//! cone. The sparsity pattern is fixed for a whole SQP solve: the `d`
//! columns of `A` and the upper triangle of `P` are stored densely, explicit
//! zeros included, so new values can be written without changing the pattern.
//!
//! **Solver reuse.** With `presolve_enable = false` (presolve could remove
//! rows and forbids updates) and `input_sparse_dropzeros = false` (the
//! default, needed so that a zero entry can later become nonzero), one
//! `DefaultSolver` is built on the first QP and later QPs only call
//! `update_P/q/A/b`, which skip allocation and the symbolic factorisation of
//! the KKT matrix. The updates re-apply the equilibration computed for the
//! first QP rather than recomputing it. Measured with `benches/sqp.rs`
//! (release build, CPU time per solve on a shared 2-core machine, see
//! BENCHMARKS.md): HS071 185 µs with reuse vs 220 µs rebuilding every QP;
//! the 7-variable/59-constraint problem 4.05 ms vs 4.10 ms (within the noise:
//! its QPs are dominated by the factorisations, not the setup). Same iterates
//! either way. Reuse is the default (`SqpSettings::reuse_qp_solver`) because
//! it never lost beyond the noise and wins on small QPs. Should an update be
//! refused or a reused solve fail, the QP is rebuilt from scratch once
//! before a failure is reported.
//!
//! **The dual active-set method** (`SqpSettings::dual_active_set_qp`, plain
//! QP): before Clarabel, `optim::dual_active_set` may answer the QP
//! exactly at a fraction of the cost when few of many rows bind; Clarabel
//! solves it whenever that method gives no answer. With
//! `SqpSettings::dual_active_set_elastic_qp` the elastic and feasibility
//! QPs are tried the same way, as plain QPs over the step once each
//! softened row's side is fixed (`optim::elastic_dual`).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::DMatrix;

use super::dual_active_set::{DualActiveSet, DualFailure};
use super::elastic_dual::{ElasticDual, ElasticRows};
use super::result::EvaluationCounts;
use super::working_set::WorkingSet;

/// What is tried on a QP before a whole Clarabel solve, in this order
/// (each answer is the QP's exact solution, or the next is tried).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct QpMethods {
    /// The checked active-set guess (`optim::working_set`; plain QP only).
    pub working_set_guess: bool,
    /// The dual active-set method (`optim::dual_active_set`; on the
    /// elastic QP through `optim::elastic_dual`).
    pub dual_active_set: bool,
    /// Take the dual method's proof of infeasibility (a violated row whose
    /// normal lies in the span of the active ones, with no multiplier
    /// bounding the dual step: the dual is unbounded) as the plain QP's
    /// answer, instead of asking Clarabel for its own certificate.
    pub trust_dual_infeasibility: bool,
    /// Start the dual method on each plain QP from the last one's active
    /// rows (`DualActiveSet::set_warm_start`).
    pub dual_warm_start: bool,
}

/// Why a QP solve failed.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum QpError {
    /// Clarabel certified the (plain) QP's constraints infeasible.
    Infeasible,
    /// Anything else, with Clarabel's status as text.
    Failed(String),
}

impl QpError {
    /// Clarabel's status as text.
    pub fn into_status(self) -> String {
        match self {
            QpError::Infeasible => "PrimalInfeasible".into(),
            QpError::Failed(s) => s,
        }
    }
}

/// The elastic QP with its fixed pattern, its data, and its last solution.
pub(crate) struct ElasticQp {
    n: usize,
    m_e: usize,
    m_i: usize,
    /// With elastic slacks (always feasible) or without (the plain QP).
    elastic: bool,
    /// Variables with a finite lower / upper bound, in row order.
    lower: Vec<usize>,
    upper: Vec<usize>,
    p: CscMatrix<f64>,
    q: Vec<f64>,
    a: CscMatrix<f64>,
    /// Per step column, the stacked Jacobian rows stored in `a` (see
    /// `Problem::jacobian_sparsity`), in order.
    pattern: Vec<Vec<usize>>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
    solver: Option<DefaultSolver<f64>>,
    reuse: bool,
    /// The checked active-set guess tried before Clarabel (plain QP only;
    /// see `optim::working_set`).
    guess: Option<WorkingSet>,
    /// The dual active-set method, when enabled (plain QP).
    dual: Option<Box<DualActiveSet>>,
    /// See [`QpMethods::trust_dual_infeasibility`].
    trust_dual_infeasibility: bool,
    /// The dual active-set method on the elastic QP's sides, when enabled.
    elastic_dual: Option<Box<ElasticDual>>,
    /// The step `d` of the last solve.
    pub d: Vec<f64>,
    /// `λ_E` of the last solve (Problem sign convention).
    pub lambda_eq: Vec<f64>,
    /// `λ_I ≥ 0` of the last solve.
    pub lambda_ineq: Vec<f64>,
    /// Bound multipliers `μ` of the last solve (lower minus upper).
    pub mu_bounds: Vec<f64>,
}

/// Row offsets of the blocks of `A`.
struct Rows {
    ineq: usize,
    v: usize,
    w: usize,
    t: usize,
    lower: usize,
    upper: usize,
    total: usize,
}

impl ElasticQp {
    /// Builds the pattern for `n` variables, `m_e` equalities, `m_i`
    /// inequalities, the Jacobians' structural nonzeros (`None`: dense;
    /// see `Problem::jacobian_sparsity`, checked by the caller) and the
    /// finite entries of `lo` / `hi`.
    pub fn new(
        n: usize,
        m_e: usize,
        m_i: usize,
        sparsity: Option<&[Vec<usize>]>,
        lo: &[f64],
        hi: &[f64],
        elastic: bool,
        reuse: bool,
        methods: QpMethods,
    ) -> Self {
        let pattern: Vec<Vec<usize>> = match sparsity {
            Some(columns) => columns.to_vec(),
            None => vec![(0..m_e + m_i).collect(); n],
        };
        let lower: Vec<usize> = (0..n).filter(|&j| lo[j].is_finite()).collect();
        let upper: Vec<usize> = (0..n).filter(|&j| hi[j].is_finite()).collect();
        let nvar = if elastic { n + 2 * m_e + m_i } else { n };

        // P: dense upper triangle of the d-block, nothing for the slacks.
        let mut colptr = Vec::with_capacity(nvar + 1);
        let mut rowval = Vec::new();
        colptr.push(0);
        for j in 0..nvar {
            if j < n {
                rowval.extend(0..=j);
            }
            colptr.push(rowval.len());
        }
        let nnz = rowval.len();
        let p = CscMatrix::new(nvar, nvar, colptr, rowval, vec![0.0; nnz]);

        let mut qp = ElasticQp {
            n,
            m_e,
            m_i,
            elastic,
            lower,
            upper,
            p,
            q: vec![0.0; nvar],
            a: CscMatrix::zeros((0, 0)),
            pattern,
            b: Vec::new(),
            cones: Vec::new(),
            solver: None,
            reuse,
            guess: None,
            dual: None,
            trust_dual_infeasibility: methods.trust_dual_infeasibility,
            elastic_dual: None,
            d: vec![0.0; n],
            lambda_eq: vec![0.0; m_e],
            lambda_ineq: vec![0.0; m_i],
            mu_bounds: vec![0.0; n],
        };
        let rows = qp.rows();
        qp.a = qp.constraint_pattern(&rows);
        qp.b = vec![0.0; rows.total];
        qp.cones = Vec::new();
        if m_e > 0 {
            qp.cones.push(SupportedConeT::ZeroConeT(m_e));
        }
        if rows.total > m_e {
            qp.cones
                .push(SupportedConeT::NonnegativeConeT(rows.total - m_e));
        }
        if methods.working_set_guess && !elastic {
            let guess = WorkingSet::new(n, m_e, rows.total);
            if guess.applicable() {
                qp.guess = Some(guess);
            }
        }
        if methods.dual_active_set && !elastic {
            let mut dual = Box::new(DualActiveSet::new(n, rows.total));
            dual.set_warm_start(methods.dual_warm_start);
            qp.dual = Some(dual);
        }
        if methods.dual_active_set && elastic {
            let layout = qp.elastic_rows();
            qp.elastic_dual = Some(Box::new(ElasticDual::new(n, &qp.a, &layout)));
        }
        qp
    }

    /// The row layout, as `optim::elastic_dual` reads it.
    fn elastic_rows(&self) -> ElasticRows {
        let rows = self.rows();
        ElasticRows {
            m_e: self.m_e,
            m_i: self.m_i,
            v: rows.v,
            w: rows.w,
            t: rows.t,
            lower: rows.lower,
            total: rows.total,
        }
    }

    /// `A`'s pattern, column by column: the step columns' Jacobian entries
    /// (values set per iteration) and bound rows, then the slack columns.
    fn constraint_pattern(&self, rows: &Rows) -> CscMatrix<f64> {
        let nvar = self.q.len();
        let mut colptr = Vec::with_capacity(nvar + 1);
        let mut rowval = Vec::new();
        let mut nzval = Vec::new();
        colptr.push(0);
        for j in 0..self.n {
            for &r in &self.pattern[j] {
                rowval.push(r);
                nzval.push(0.0);
            }
            if let Some(k) = self.lower.iter().position(|&l| l == j) {
                rowval.push(rows.lower + k);
                nzval.push(-1.0);
            }
            if let Some(k) = self.upper.iter().position(|&u| u == j) {
                rowval.push(rows.upper + k);
                nzval.push(1.0);
            }
            colptr.push(rowval.len());
        }
        let slacks = if self.elastic {
            (self.m_e, self.m_i)
        } else {
            (0, 0)
        };
        for i in 0..slacks.0 {
            // v_i: c_E + J_E d − v + w = 0 and −v ≤ 0
            rowval.extend([i, rows.v + i]);
            nzval.extend([-1.0, -1.0]);
            colptr.push(rowval.len());
        }
        for i in 0..slacks.0 {
            rowval.extend([i, rows.w + i]);
            nzval.extend([1.0, -1.0]);
            colptr.push(rowval.len());
        }
        for i in 0..slacks.1 {
            // t_i: −J_I d − t ≤ c_I and −t ≤ 0
            rowval.extend([rows.ineq + i, rows.t + i]);
            nzval.extend([-1.0, -1.0]);
            colptr.push(rowval.len());
        }
        CscMatrix::new(rows.total, nvar, colptr, rowval, nzval)
    }

    fn rows(&self) -> Rows {
        let (se, si) = if self.elastic {
            (self.m_e, self.m_i)
        } else {
            (0, 0)
        };
        let ineq = self.m_e;
        let v = ineq + self.m_i;
        let w = v + se;
        let t = w + se;
        let lower = t + si;
        let upper = lower + self.lower.len();
        let total = upper + self.upper.len();
        Rows {
            ineq,
            v,
            w,
            t,
            lower,
            upper,
            total,
        }
    }

    /// Writes the upper triangle of the (symmetric) model Hessian `B`.
    pub fn set_hessian(&mut self, hess: &DMatrix<f64>) {
        let mut k = 0;
        for j in 0..self.n {
            for i in 0..=j {
                self.p.nzval[k] = 0.5 * (hess[(i, j)] + hess[(j, i)]);
                k += 1;
            }
        }
    }

    /// Writes the linear cost: `g` on the step, `ρ` on every elastic slack
    /// (`rho` is ignored by the plain QP).
    pub fn set_cost(&mut self, grad: &[f64], rho: f64) {
        self.q[..self.n].copy_from_slice(grad);
        self.q[self.n..].fill(rho);
    }

    /// Writes the constraint Jacobians into the step columns of `A` (the
    /// entries of the pattern).
    pub fn set_jacobians(&mut self, jac_eq: &DMatrix<f64>, jac_ineq: &DMatrix<f64>) {
        // Column slices of the column-major Jacobians (no per-entry index
        // checks through nalgebra).
        let (eq_rows, ineq_rows) = (jac_eq.nrows(), jac_ineq.nrows());
        for j in 0..self.n {
            let start = self.a.colptr[j];
            let eq = &jac_eq.as_slice()[j * eq_rows..(j + 1) * eq_rows];
            let ineq = &jac_ineq.as_slice()[j * ineq_rows..(j + 1) * ineq_rows];
            let rows = &self.pattern[j];
            let values = &mut self.a.nzval[start..start + rows.len()];
            for (value, &r) in values.iter_mut().zip(rows) {
                *value = if r < self.m_e {
                    eq[r]
                } else {
                    -ineq[r - self.m_e]
                };
            }
        }
    }

    /// Writes the right-hand side from the constraint values `c_E`, `c_I`
    /// (or their corrected values for a second-order correction) and the
    /// distance of `x` to its bounds.
    pub fn set_rhs(&mut self, c_eq: &[f64], c_ineq: &[f64], x: &[f64], lo: &[f64], hi: &[f64]) {
        let rows = self.rows();
        for i in 0..self.m_e {
            self.b[i] = -c_eq[i];
        }
        for i in 0..self.m_i {
            self.b[rows.ineq + i] = c_ineq[i];
        }
        // slack rows stay 0
        for (k, &j) in self.lower.iter().enumerate() {
            self.b[rows.lower + k] = (x[j] - lo[j]).max(0.0);
        }
        for (k, &j) in self.upper.iter().enumerate() {
            self.b[rows.upper + k] = (hi[j] - x[j]).max(0.0);
        }
    }

    fn clarabel_settings() -> DefaultSettings<f64> {
        DefaultSettings {
            verbose: false,
            presolve_enable: false,
            input_sparse_dropzeros: false,
            // Tighter than Clarabel's 1e-8 defaults: with those, HS071 took
            // 10 SQP iterations instead of 7 (less accurate multipliers) and
            // 60 % more CPU time.
            tol_gap_abs: 1e-10,
            tol_gap_rel: 1e-10,
            tol_feas: 1e-10,
            max_iter: 100,
            // Our QPs are tiny and well regularised; refinement cost ~20 % of
            // the CPU time (HS071 250 → 202 µs, arm7x59 6.2 → 4.0 ms) and
            // changed no iterate.
            iterative_refinement_enable: false,
            ..DefaultSettings::default()
        }
    }

    fn build(&mut self) -> Result<(), String> {
        let solver = DefaultSolver::new(
            &self.p,
            &self.q,
            &self.a,
            &self.b,
            &self.cones,
            Self::clarabel_settings(),
        )
        .map_err(|e| format!("setup failed: {e}"))?;
        self.solver = Some(solver);
        Ok(())
    }

    /// Pushes the current data into the kept solver; `false` if refused.
    fn update(&mut self) -> bool {
        let Some(solver) = self.solver.as_mut() else {
            return false;
        };
        solver.update_P(&self.p.nzval).is_ok()
            && solver.update_q(&self.q).is_ok()
            && solver.update_A(&self.a.nzval).is_ok()
            && solver.update_b(&self.b).is_ok()
    }

    fn run(&mut self) -> SolverStatus {
        match self.solver.as_mut() {
            Some(solver) => {
                solver.solve();
                solver.solution.status
            }
            None => SolverStatus::Unsolved,
        }
    }

    /// Solves the QP with the data set so far, counting it in `counts`. On
    /// success the step and the multipliers are in `d`, `lambda_eq`,
    /// `lambda_ineq`, `mu_bounds`; on failure the error is Clarabel's status
    /// as text. The checked active-set guess, when enabled, is tried first.
    pub fn solve(&mut self, counts: &mut EvaluationCounts) -> Result<(), QpError> {
        if let Some(mut guess) = self.guess.take() {
            self.load_dense(&mut guess);
            let solved = guess.solve();
            if solved {
                self.store(&guess.x, &guess.z);
                counts.qp_working_set += 1;
            }
            self.guess = Some(guess);
            if solved {
                return Ok(());
            }
        }
        if let Some(mut dual) = self.dual.take() {
            #[cfg(test)]
            recording::record(self);
            let answer = dual.solve(&self.p, &self.q, &self.a, &self.b, self.m_e);
            if answer == Err(DualFailure::Infeasible) && self.trust_dual_infeasibility {
                self.dual = Some(dual);
                counts.qp_dual_active_set += 1;
                return Err(QpError::Infeasible);
            }
            let solved = answer.is_ok();
            if solved {
                self.store(&dual.x, &dual.y);
                if let Some(guess) = self.guess.as_mut() {
                    guess.record(&dual.x, &dual.y);
                }
                counts.qp_dual_active_set += 1;
            }
            self.dual = Some(dual);
            if solved {
                return Ok(());
            }
        }
        if let Some(mut dual) = self.elastic_dual.take() {
            let layout = self.elastic_rows();
            let solved = dual.solve(&self.p, &self.q, &self.a, &self.b, &layout);
            if solved {
                self.store(&dual.x, &dual.z);
                counts.qp_dual_active_set += 1;
            }
            self.elastic_dual = Some(dual);
            if solved {
                return Ok(());
            }
        }
        counts.qp_solves += 1;
        self.solve_with_clarabel()
    }

    /// Copies `P` (both triangles), `q`, `A` and `b` into the guess's dense
    /// workspace (the plain QP has only step columns).
    fn load_dense(&self, guess: &mut WorkingSet) {
        let (p, q, a, b) = guess.data_mut();
        for j in 0..self.n {
            for k in self.p.colptr[j]..self.p.colptr[j + 1] {
                let i = self.p.rowval[k];
                p[(i, j)] = self.p.nzval[k];
                p[(j, i)] = self.p.nzval[k];
            }
        }
        q.copy_from_slice(&self.q[..self.n]);
        // As one contiguous slice (a plain memset; nalgebra's `fill` walks
        // the elements one by one).
        a.as_mut_slice().fill(0.0);
        for j in 0..self.n {
            for k in self.a.colptr[j]..self.a.colptr[j + 1] {
                a[(self.a.rowval[k], j)] = self.a.nzval[k];
            }
        }
        b.copy_from_slice(&self.b);
    }

    fn solve_with_clarabel(&mut self) -> Result<(), QpError> {
        let ok = |s: SolverStatus| matches!(s, SolverStatus::Solved | SolverStatus::AlmostSolved);
        let infeasible = |s: SolverStatus| {
            matches!(
                s,
                SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible
            )
        };
        let reused = self.reuse && self.update();
        if !reused {
            self.build().map_err(QpError::Failed)?;
        }
        let mut status = self.run();
        // A certified-infeasible plain QP is an answer, not a failure.
        let certified = infeasible(status) && !self.elastic;
        if reused && !ok(status) && !certified {
            // The equilibration of the first QP may be poor for this one:
            // rebuild from scratch once before reporting a failure.
            self.build().map_err(QpError::Failed)?;
            status = self.run();
        }
        if infeasible(status) && !self.elastic {
            return Err(QpError::Infeasible);
        }
        if !ok(status) {
            return Err(QpError::Failed(format!("{status:?}")));
        }
        let Some(solver) = self.solver.take() else {
            return Err(QpError::Failed("no solver".into()));
        };
        self.store(&solver.solution.x, &solver.solution.z);
        if let Some(guess) = self.guess.as_mut() {
            guess.record(&solver.solution.x, &solver.solution.z);
        }
        self.solver = Some(solver);
        Ok(())
    }

    /// Maps a solution in Clarabel's convention (primal `x`, dual `z` per
    /// row of `A`) to the step and the multipliers.
    fn store(&mut self, x: &[f64], z: &[f64]) {
        let rows = self.rows();
        self.d.copy_from_slice(&x[..self.n]);
        for i in 0..self.m_e {
            self.lambda_eq[i] = -z[i];
        }
        for i in 0..self.m_i {
            self.lambda_ineq[i] = z[rows.ineq + i].max(0.0);
        }
        self.mu_bounds.fill(0.0);
        for (k, &j) in self.lower.iter().enumerate() {
            self.mu_bounds[j] += z[rows.lower + k];
        }
        for (k, &j) in self.upper.iter().enumerate() {
            self.mu_bounds[j] -= z[rows.upper + k];
        }
    }
}

/// Test support: the plain QPs given to the dual method on this thread,
/// recorded, and replayed with and without a warm start.
#[cfg(test)]
pub(crate) mod recording {
    use super::*;
    use std::cell::RefCell;

    /// One plain QP in the layout the dual method reads.
    pub(crate) struct RecordedQp {
        p: CscMatrix<f64>,
        q: Vec<f64>,
        a: CscMatrix<f64>,
        b: Vec<f64>,
        m_e: usize,
        n: usize,
    }

    thread_local! {
        static RECORDED: RefCell<Option<Vec<RecordedQp>>> = const { RefCell::new(None) };
    }

    /// Starts recording on this thread.
    pub(crate) fn start() {
        RECORDED.with(|r| *r.borrow_mut() = Some(Vec::new()));
    }

    /// Stops recording and returns what was recorded.
    pub(crate) fn take() -> Vec<RecordedQp> {
        RECORDED.with(|r| r.borrow_mut().take().unwrap_or_default())
    }

    pub(super) fn record(qp: &ElasticQp) {
        RECORDED.with(|r| {
            if let Some(list) = r.borrow_mut().as_mut() {
                list.push(RecordedQp {
                    p: qp.p.clone(),
                    q: qp.q.clone(),
                    a: qp.a.clone(),
                    b: qp.b.clone(),
                    m_e: qp.m_e,
                    n: qp.n,
                });
            }
        });
    }

    /// One QP solved cold and warm (from the previous QP's active set).
    #[derive(Debug)]
    pub(crate) struct Replay {
        /// Largest difference of the step and of the multipliers.
        pub step_difference: f64,
        pub multiplier_difference: f64,
        /// Largest step entry and multiplier, for scale.
        pub step_size: f64,
        pub multiplier_size: f64,
        /// Whether the warm start answered (no cold retry).
        pub started_warm: bool,
        /// The dual iteration's active-set changes, warm and cold.
        pub changes: (usize, usize),
    }

    /// Solves every recorded QP cold, and in order with one warm-started
    /// workspace; `None` for a QP the cold method gives no answer.
    pub(crate) fn replay(qps: &[RecordedQp]) -> Vec<Option<Replay>> {
        let Some(first) = qps.first() else {
            return Vec::new();
        };
        let rows = first.b.len();
        let mut warm = DualActiveSet::new(first.n, rows);
        warm.set_warm_start(true);
        qps.iter()
            .map(|qp| {
                let mut cold = DualActiveSet::new(qp.n, rows);
                let cold_answer = cold.solve(&qp.p, &qp.q, &qp.a, &qp.b, qp.m_e);
                let warm_answer = warm.solve(&qp.p, &qp.q, &qp.a, &qp.b, qp.m_e);
                if cold_answer.is_err() {
                    return None;
                }
                assert_eq!(
                    warm_answer,
                    Ok(()),
                    "the warm start answers what the cold one does"
                );
                let largest = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                let difference = |u: &[f64], v: &[f64]| {
                    u.iter()
                        .zip(v)
                        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
                };
                Some(Replay {
                    step_difference: difference(&warm.x, &cold.x),
                    multiplier_difference: difference(&warm.y, &cold.y),
                    step_size: largest(&cold.x),
                    multiplier_size: largest(&cold.y),
                    started_warm: warm.started_warm,
                    changes: (warm.changes, cold.changes),
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests_support {
    use super::*;
    use nalgebra::DVector;

    /// A deterministic pseudo-random stream in [-1, 1).
    fn stream(seed: u64) -> impl FnMut() -> f64 {
        let mut state = seed;
        move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    /// The data of a random QP of [`load_random`], kept to check an answer
    /// against the QP itself.
    pub struct RandomQp {
        pub hess: DMatrix<f64>,
        pub g: Vec<f64>,
        pub jac_eq: DMatrix<f64>,
        pub c_eq: Vec<f64>,
        pub jac: DMatrix<f64>,
        pub c: Vec<f64>,
    }

    impl RandomQp {
        /// Loads this QP (bounds `−1 ≤ d ≤ 1`) into `qp`, and returns it.
        pub fn loaded_into(self, qp: &mut ElasticQp) -> Self {
            let n = self.g.len();
            qp.set_hessian(&self.hess);
            qp.set_cost(&self.g, 0.0);
            qp.set_jacobians(&self.jac_eq, &self.jac);
            qp.set_rhs(
                &self.c_eq,
                &self.c,
                &vec![0.0; n],
                &vec![-1.0; n],
                &vec![1.0; n],
            );
            self
        }

        /// `½dᵀBd + gᵀd`.
        pub fn objective(&self, d: &[f64]) -> f64 {
            let d = DVector::from_column_slice(d);
            0.5 * d.dot(&(&self.hess * &d)) + DVector::from_column_slice(&self.g).dot(&d)
        }

        /// The elastic objective `½dᵀBd + gᵀd + ρ(Σ|c_e + J_e d| + Σ max(0,
        /// −(c + J d)))`: what the elastic QP minimises over `d` alone.
        pub fn elastic_objective(&self, d: &[f64], rho: f64) -> f64 {
            let dv = DVector::from_column_slice(&d[..self.g.len()]);
            let eq: f64 = (0..self.c_eq.len())
                .map(|i| ((self.jac_eq.row(i) * &dv)[0] + self.c_eq[i]).abs())
                .sum();
            let ineq: f64 = (0..self.c.len())
                .map(|i| (-((self.jac.row(i) * &dv)[0] + self.c[i])).max(0.0))
                .sum();
            self.objective(&d[..self.g.len()]) + rho * (eq + ineq)
        }

        /// The largest violation of the KKT conditions of `qp`'s answer
        /// (stationarity `Bd + g − J_eᵀλ_e − Jᵀλ − μ = 0`, feasibility, the
        /// signs of the multipliers and complementarity, bounds ±1): near 0
        /// exactly when the answer is the QP's unique minimum (B ≻ 0).
        pub fn kkt_violation(&self, qp: &ElasticQp) -> f64 {
            let n = self.g.len();
            let d = DVector::from_column_slice(&qp.d[..n]);
            let mut stationarity = &self.hess * &d + DVector::from_column_slice(&self.g);
            stationarity -= self.jac_eq.transpose() * DVector::from_column_slice(&qp.lambda_eq);
            stationarity -= self.jac.transpose() * DVector::from_column_slice(&qp.lambda_ineq);
            stationarity -= DVector::from_column_slice(&qp.mu_bounds[..n]);
            let mut worst = stationarity.amax();
            for (i, c) in self.c_eq.iter().enumerate() {
                worst = worst.max(((self.jac_eq.row(i) * &d)[0] + c).abs());
            }
            for (i, c) in self.c.iter().enumerate() {
                let slack = (self.jac.row(i) * &d)[0] + c;
                let lambda = qp.lambda_ineq[i];
                worst = worst.max(-slack).max(-lambda).max((lambda * slack).abs());
            }
            for j in 0..n {
                let mu = qp.mu_bounds[j];
                let (below, above) = (d[j] + 1.0, 1.0 - d[j]);
                worst = worst.max(-below).max(-above);
                worst = worst
                    .max((mu.max(0.0) * below).abs())
                    .max((mu.min(0.0) * above).abs());
            }
            worst
        }
    }

    /// `min ½dᵀBd + gᵀd` (B positive definite, not diagonal) subject to
    /// `m_e` random equalities, `c_i + J_i d ≥ 0` (most rows far from
    /// binding) and `−1 ≤ d ≤ 1`, loaded into `qp`; returns the QP's data.
    pub fn load_random(qp: &mut ElasticQp, n: usize, m_e: usize, m: usize, seed: u64) -> RandomQp {
        let mut r = stream(seed);
        let g: Vec<f64> = (0..n).map(|_| 3.0 * r()).collect();
        let f = DMatrix::from_fn(n, n, |_, _| 0.3 * r());
        let hess = DMatrix::identity(n, n) + &f * f.transpose();
        let jac_eq = DMatrix::from_fn(m_e, n, |_, _| r());
        let c_eq: Vec<f64> = (0..m_e).map(|_| 0.1 * r()).collect();
        let jac = DMatrix::from_fn(m, n, |_, _| r());
        let c: Vec<f64> = (0..m).map(|_| 0.05 + 1.5 * (r() + 1.0)).collect();
        RandomQp {
            hess,
            g,
            jac_eq,
            c_eq,
            jac,
            c,
        }
        .loaded_into(qp)
    }
}

#[cfg(test)]
mod dual_active_set_tests {
    use super::tests_support::{load_random, RandomQp};
    use super::*;

    fn with(methods: QpMethods, n: usize, m_e: usize, m: usize) -> ElasticQp {
        let (lo, hi) = (vec![-1.0; n], vec![1.0; n]);
        ElasticQp::new(n, m_e, m, None, &lo, &hi, false, true, methods)
    }

    /// The dual active-set answer equals Clarabel's on random strictly
    /// convex QPs with equalities, many rows (some binding) and bounds.
    #[test]
    fn dual_active_set_gives_clarabels_solution() {
        let dual = QpMethods {
            dual_active_set: true,
            ..Default::default()
        };
        let mut counts = EvaluationCounts::default();
        let mut binding = 0;
        for (seed, (n, m_e, m)) in [(8, 0, 300), (12, 2, 60), (30, 3, 200), (5, 1, 40)]
            .into_iter()
            .enumerate()
        {
            for round in 0..4u64 {
                let seed = 10 * seed as u64 + round;
                let mut reference = with(QpMethods::default(), n, m_e, m);
                let mut fast = with(dual, n, m_e, m);
                load_random(&mut reference, n, m_e, m, seed);
                load_random(&mut fast, n, m_e, m, seed);
                reference.solve(&mut counts).unwrap();
                let before = counts.qp_dual_active_set;
                fast.solve(&mut counts).unwrap();
                assert_eq!(counts.qp_dual_active_set, before + 1, "seed {seed}");
                for j in 0..n {
                    assert!((reference.d[j] - fast.d[j]).abs() < 1e-7, "seed {seed}");
                    assert!((reference.mu_bounds[j] - fast.mu_bounds[j]).abs() < 1e-6);
                }
                for i in 0..m_e {
                    assert!((reference.lambda_eq[i] - fast.lambda_eq[i]).abs() < 1e-6);
                }
                for i in 0..m {
                    assert!(
                        (reference.lambda_ineq[i] - fast.lambda_ineq[i]).abs() < 1e-6,
                        "seed {seed} row {i}: {} vs {}",
                        reference.lambda_ineq[i],
                        fast.lambda_ineq[i]
                    );
                }
                binding += fast.lambda_ineq.iter().filter(|&&l| l > 1e-6).count();
                binding += fast.mu_bounds.iter().filter(|&&l| l.abs() > 1e-6).count();
            }
        }
        assert!(
            binding > 20,
            "the QPs are not trivial: {binding} binding rows"
        );
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
        /// Whatever the sizes: when the dual method answers, its answer is
        /// the interior-point solver's (the same step, the same
        /// multipliers); when it does not, Clarabel's answer stands.
        #[test]
        fn dual_active_set_answers_agree_with_clarabel(
            n in 1usize..16, m_e in 0usize..3, m in 0usize..50, seed in 0u64..1000
        ) {
            let m_e = m_e.min(n - 1);
            let dual = QpMethods { dual_active_set: true, ..Default::default() };
            let mut counts = EvaluationCounts::default();
            let mut reference = with(QpMethods::default(), n, m_e, m);
            let mut fast = with(dual, n, m_e, m);
            load_random(&mut reference, n, m_e, m, seed);
            let qp_data = load_random(&mut fast, n, m_e, m, seed);
            let expected = reference.solve(&mut counts);
            let before = counts.qp_dual_active_set;
            let got = fast.solve(&mut counts);
            if counts.qp_dual_active_set > before {
                proptest::prop_assert!(expected.is_ok(), "dual answered where Clarabel found {expected:?}");
                // The dual answer is checked against the QP itself (its KKT
                // conditions, sufficient for a convex QP), not against
                // Clarabel's d: on ill-conditioned draws Clarabel's interior
                // point stops up to ~1e-5 away in d (seed 1, n = 14: objective
                // 3e-9 above the dual method's, which is feasible to 1e-16).
                let violation = qp_data.kkt_violation(&fast);
                proptest::prop_assert!(violation < 1e-8, "KKT violation {violation:e}");
                let (ours, theirs) = (qp_data.objective(&fast.d), qp_data.objective(&reference.d));
                proptest::prop_assert!(ours <= theirs + 1e-9 * (1.0 + theirs.abs()), "{ours} > {theirs}");
            } else {
                proptest::prop_assert_eq!(got, expected);
            }
        }
    }

    /// Loads `data` with every entry moved by up to `size` (relative to
    /// one), the Hessian kept positive definite: the next SQP iterate's QP.
    fn load_perturbed(qp: &mut ElasticQp, data: &RandomQp, size: f64, seed: u64) -> RandomQp {
        let mut state = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
        let mut r = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            size * ((state >> 11) as f64 / (1u64 << 52) as f64 - 1.0)
        };
        let n = data.g.len();
        let f = DMatrix::from_fn(n, n, |_, _| r());
        let hess = &data.hess + &f * f.transpose();
        let g: Vec<f64> = data.g.iter().map(|v| v + r()).collect();
        let jac_eq = data.jac_eq.map(|v| v + r());
        let c_eq: Vec<f64> = data.c_eq.iter().map(|v| v + r()).collect();
        let jac = data.jac.map(|v| v + r());
        let c: Vec<f64> = data.c.iter().map(|v| v + r()).collect();
        RandomQp {
            hess,
            g,
            jac_eq,
            c_eq,
            jac,
            c,
        }
        .loaded_into(qp)
    }

    /// A warm-started dual method (from the previous QP's active rows)
    /// gives the cold method's step and multipliers to 1e-9 on sequences
    /// of random QPs that drift like an SQP's, with far fewer changes of
    /// the active set once the active sets settle.
    #[test]
    fn the_warm_started_dual_method_gives_the_cold_solution() {
        let cold_methods = QpMethods {
            dual_active_set: true,
            ..Default::default()
        };
        let warm_methods = QpMethods {
            dual_warm_start: true,
            ..cold_methods
        };
        let mut counts = EvaluationCounts::default();
        let (mut warm_changes, mut cold_changes, mut warm_answers) = (0, 0, 0);
        let mut binding = 0;
        for (case, (n, m_e, m)) in [(8, 0, 300), (12, 2, 60), (30, 3, 200), (40, 0, 400)]
            .into_iter()
            .enumerate()
        {
            let mut warm = with(warm_methods, n, m_e, m);
            // Tight rows (most bind at the unconstrained minimum) so that
            // the active sets are large and move from QP to QP.
            let mut data = load_random(&mut warm, n, m_e, m, 500 + case as u64);
            for c in data.c.iter_mut() {
                *c *= 0.3;
            }
            for step in 0..8u64 {
                let size = if step == 0 { 0.0 } else { 0.02 };
                let mut cold = with(cold_methods, n, m_e, m);
                let seed = 1000 * case as u64 + step;
                let qp_data = load_perturbed(&mut warm, &data, size, seed);
                load_perturbed(&mut cold, &data, size, seed);
                let before = counts.qp_dual_active_set;
                cold.solve(&mut counts).unwrap();
                warm.solve(&mut counts).unwrap();
                assert_eq!(
                    counts.qp_dual_active_set,
                    before + 2,
                    "case {case} step {step}"
                );
                let violation = qp_data.kkt_violation(&warm);
                assert!(
                    violation < 1e-9,
                    "case {case} step {step}: KKT {violation:e}"
                );
                for j in 0..n {
                    let (a, b) = (warm.d[j], cold.d[j]);
                    assert!(
                        (a - b).abs() < 1e-9,
                        "case {case} step {step} d[{j}]: {a} vs {b}"
                    );
                    let (a, b) = (warm.mu_bounds[j], cold.mu_bounds[j]);
                    assert!(
                        (a - b).abs() < 1e-9,
                        "case {case} step {step} mu[{j}]: {a} vs {b}"
                    );
                }
                for i in 0..m_e {
                    assert!((warm.lambda_eq[i] - cold.lambda_eq[i]).abs() < 1e-9);
                }
                for i in 0..m {
                    let (a, b) = (warm.lambda_ineq[i], cold.lambda_ineq[i]);
                    assert!(
                        (a - b).abs() < 1e-9,
                        "case {case} step {step} row {i}: {a} vs {b}"
                    );
                }
                binding += warm.lambda_ineq.iter().filter(|&&l| l > 1e-6).count();
                let (w, c) = (warm.dual.as_ref().unwrap(), cold.dual.as_ref().unwrap());
                assert!(!c.started_warm);
                if step > 0 {
                    warm_answers += usize::from(w.started_warm);
                    warm_changes += w.changes;
                    cold_changes += c.changes;
                }
                data = qp_data;
            }
        }
        assert!(
            binding > 200,
            "the QPs are not trivial: {binding} binding rows"
        );
        assert_eq!(
            warm_answers, 28,
            "every later QP is answered from its warm start"
        );
        assert!(
            2 * warm_changes < cold_changes,
            "warm {warm_changes} changes, cold {cold_changes}"
        );
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
        /// Whatever the sizes and however far the second QP is from the
        /// first: warm-started from the first's active rows, the dual
        /// method's answer to the second is a KKT point of it (so its
        /// unique minimum) with the cold start's objective value.
        #[test]
        fn warm_answers_agree_with_cold_ones(
            n in 1usize..16, m_e in 0usize..3, m in 0usize..60, seed in 0u64..1000,
            drift in 0usize..3
        ) {
            let m_e = m_e.min(n - 1);
            let cold_methods = QpMethods { dual_active_set: true, ..Default::default() };
            let warm_methods = QpMethods { dual_warm_start: true, ..cold_methods };
            let mut counts = EvaluationCounts::default();
            let mut warm = with(warm_methods, n, m_e, m);
            let mut cold = with(cold_methods, n, m_e, m);
            let data = load_random(&mut warm, n, m_e, m, seed);
            let _ = warm.solve(&mut counts);
            let size = [0.01, 0.1, 1.0][drift];
            let qp_data = load_perturbed(&mut warm, &data, size, seed + 7);
            load_perturbed(&mut cold, &data, size, seed + 7);
            let before = counts.qp_dual_active_set;
            let cold_answer = cold.solve(&mut counts);
            let cold_by_dual = counts.qp_dual_active_set > before;
            let before = counts.qp_dual_active_set;
            let warm_answer = warm.solve(&mut counts);
            let warm_by_dual = counts.qp_dual_active_set > before;
            if warm_by_dual {
                proptest::prop_assert!(warm_answer.is_ok());
                let violation = qp_data.kkt_violation(&warm);
                proptest::prop_assert!(violation < 1e-8, "KKT violation {violation:e}");
            }
            if warm_by_dual && cold_by_dual {
                proptest::prop_assert!(cold_answer.is_ok());
                let (ours, theirs) = (qp_data.objective(&warm.d), qp_data.objective(&cold.d));
                proptest::prop_assert!((ours - theirs).abs() <= 1e-9 * (1.0 + theirs.abs()), "{ours} vs {theirs}");
            }
        }
    }

    /// `m_e` equalities and `m` inequalities, most of them violated at
    /// `d = 0` and inconsistent with each other and the bounds `±0.3`, with
    /// penalty `rho` (a zero gradient and `rho = 1e8`: the feasibility QP).
    fn load_inconsistent(
        qp: &mut ElasticQp,
        n: usize,
        m_e: usize,
        m: usize,
        seed: u64,
        rho: f64,
    ) -> RandomQp {
        let mut data = load_random(qp, n, m_e, m, seed);
        let mut state = seed
            .wrapping_mul(2862933555777941757)
            .wrapping_add(3037000493);
        let mut r = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        };
        let c_eq: Vec<f64> = (0..m_e).map(|_| 2.0 * r()).collect();
        let c: Vec<f64> = (0..m).map(|_| 1.5 * r() - 0.5).collect();
        let (lo, hi) = (vec![-0.3; n], vec![0.3; n]);
        qp.set_rhs(&c_eq, &c, &vec![0.0; n], &lo, &hi);
        let g: Vec<f64> = if rho >= 1e8 {
            vec![0.0; n]
        } else {
            (0..n).map(|_| 3.0 * r()).collect()
        };
        qp.set_cost(&g, rho);
        data.c_eq = c_eq;
        data.c = c;
        data.g = g;
        data
    }

    fn elastic_with(dual: bool, n: usize, m_e: usize, m: usize) -> ElasticQp {
        let (lo, hi) = (vec![-0.3; n], vec![0.3; n]);
        let methods = QpMethods {
            dual_active_set: dual,
            ..Default::default()
        };
        ElasticQp::new(n, m_e, m, None, &lo, &hi, true, true, methods)
    }

    /// The elastic and feasibility QPs answered by the dual method on
    /// their sides have Clarabel's solution: the same step and the same
    /// multipliers (the optimum is unique: `B` is positive definite).
    #[test]
    fn elastic_qps_by_sides_give_clarabels_solution() {
        let mut counts = EvaluationCounts::default();
        let mut answered = 0;
        let mut capped = 0;
        for (case, (n, m_e, m)) in [(7, 3, 40), (7, 0, 60), (4, 1, 10), (7, 3, 120)]
            .into_iter()
            .enumerate()
        {
            for (round, rho) in [1.0, 10.0, 1e3, 1e8].into_iter().enumerate() {
                let seed = 100 * case as u64 + round as u64;
                let mut reference = elastic_with(false, n, m_e, m);
                let mut fast = elastic_with(true, n, m_e, m);
                load_inconsistent(&mut reference, n, m_e, m, seed, rho);
                load_inconsistent(&mut fast, n, m_e, m, seed, rho);
                reference.solve(&mut counts).unwrap();
                let before = counts.qp_dual_active_set;
                fast.solve(&mut counts).unwrap();
                if counts.qp_dual_active_set == before {
                    continue;
                }
                answered += 1;
                // Clarabel's tolerances are relative to the cost's size.
                let scale = rho.max(1.0);
                for j in 0..n {
                    assert!(
                        (reference.d[j] - fast.d[j]).abs() < 1e-6,
                        "case {case} rho {rho}: d[{j}] {} vs {}",
                        reference.d[j],
                        fast.d[j]
                    );
                    assert!((reference.mu_bounds[j] - fast.mu_bounds[j]).abs() < 1e-6 * scale);
                }
                for i in 0..m_e {
                    assert!((reference.lambda_eq[i] - fast.lambda_eq[i]).abs() < 1e-6 * scale);
                }
                for i in 0..m {
                    let (a, b) = (reference.lambda_ineq[i], fast.lambda_ineq[i]);
                    assert!(
                        (a - b).abs() < 1e-6 * scale,
                        "case {case} rho {rho} row {i}: {a} vs {b}"
                    );
                    capped += usize::from(b > (1.0 - 1e-9) * rho);
                }
            }
        }
        assert!(answered >= 12, "only {answered} of 16 answered");
        assert!(capped > 10, "no row is on its violated side: {capped}");
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
        /// Whatever the sizes and the penalty: when the sides give an
        /// answer, it is the interior-point solver's step and multipliers.
        #[test]
        fn elastic_answers_by_sides_agree_with_clarabel(
            n in 1usize..9, m_e in 0usize..3, m in 1usize..60, seed in 0u64..1000,
            rho_exponent in 0i32..4
        ) {
            let rho = 10f64.powi(rho_exponent);
            let mut counts = EvaluationCounts::default();
            let mut reference = elastic_with(false, n, m_e, m);
            let mut fast = elastic_with(true, n, m_e, m);
            load_inconsistent(&mut reference, n, m_e, m, seed, rho);
            let qp_data: RandomQp = load_inconsistent(&mut fast, n, m_e, m, seed, rho);
            let expected = reference.solve(&mut counts);
            let before = counts.qp_dual_active_set;
            let got = fast.solve(&mut counts);
            proptest::prop_assert!(expected.is_ok() && got.is_ok());
            if counts.qp_dual_active_set > before {
                // Judged by the elastic objective, not by Clarabel's d: the
                // objective is strongly convex in d (B ⪰ I), so matching the
                // interior point's value bounds the step's distance, while
                // Clarabel's own d can stop ~1e-5 away on ill-conditioned
                // draws (seed 462, n = 6, m = 55).
                proptest::prop_assert!(fast.d[..n].iter().all(|x| x.abs() <= 0.3 + 1e-12));
                let ours = qp_data.elastic_objective(&fast.d, rho);
                let theirs = qp_data.elastic_objective(&reference.d, rho);
                proptest::prop_assert!(ours <= theirs + 1e-9 * (1.0 + theirs.abs()), "{ours} > {theirs}");
            }
        }
    }

    /// An infeasible plain QP gets no answer from the dual method, and
    /// Clarabel, taking over, certifies it.
    #[test]
    fn an_infeasible_qp_falls_back_to_clarabels_certificate() {
        let n = 2;
        let mut qp = with(
            QpMethods {
                dual_active_set: true,
                ..Default::default()
            },
            n,
            0,
            2,
        );
        let (lo, hi) = (vec![-1.0; n], vec![1.0; n]);
        let mut counts = EvaluationCounts::default();
        // d₀ ≥ 2 and d₀ ≤ 0.5, with d₀ ≤ 1 a bound.
        let jac = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, -1.0, 0.0]);
        qp.set_hessian(&DMatrix::identity(n, n));
        qp.set_cost(&[1.0, 0.0], 0.0);
        qp.set_jacobians(&DMatrix::zeros(0, n), &jac);
        qp.set_rhs(&[], &[-2.0, 0.5], &[0.0; 2], &lo, &hi);
        assert_eq!(qp.solve(&mut counts), Err(QpError::Infeasible));
        assert_eq!(counts.qp_dual_active_set, 0);
        assert_eq!(counts.qp_solves, 1);
    }

    /// Trusted, the dual method's own proof answers the infeasible QP
    /// (no Clarabel solve); a feasible QP is still solved, and exactly.
    #[test]
    fn a_trusted_dual_proof_of_infeasibility_needs_no_clarabel_solve() {
        let n = 2;
        let methods = QpMethods {
            dual_active_set: true,
            trust_dual_infeasibility: true,
            ..Default::default()
        };
        let (lo, hi) = (vec![-1.0; n], vec![1.0; n]);
        let mut qp = ElasticQp::new(n, 0, 2, None, &lo, &hi, false, true, methods);
        let mut counts = EvaluationCounts::default();
        let jac = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, -1.0, 0.0]);
        qp.set_hessian(&DMatrix::identity(n, n));
        qp.set_cost(&[1.0, 0.0], 0.0);
        qp.set_jacobians(&DMatrix::zeros(0, n), &jac);
        // d₀ ≥ 2 and d₀ ≤ 0.5: infeasible.
        qp.set_rhs(&[], &[-2.0, 0.5], &[0.0; 2], &lo, &hi);
        assert_eq!(qp.solve(&mut counts), Err(QpError::Infeasible));
        assert_eq!((counts.qp_solves, counts.qp_dual_active_set), (0, 1));
        // d₀ ≥ 0.25 and d₀ ≤ 0.5, cost ½‖d‖² + d₀: d = (0.25, 0), the
        // first row's multiplier 1.25.
        qp.set_rhs(&[], &[-0.25, 0.5], &[0.0; 2], &lo, &hi);
        assert_eq!(qp.solve(&mut counts), Ok(()));
        assert!((qp.d[0] - 0.25).abs() < 1e-14 && qp.d[1].abs() < 1e-14);
        assert!((qp.lambda_ineq[0] - 1.25).abs() < 1e-12 && qp.lambda_ineq[1] == 0.0);
        assert_eq!(counts.qp_solves, 0);
    }
}
