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
//! **Row screening** (`SqpSettings::screen_qp_rows`, plain QP only). On a
//! minimum-time problem most inequality rows are far from their bound (a
//! torque row's other side, the wrist's torques): of the fastest
//! trajectory's 518 rows a QP has 20–90 near their bound. Clarabel is
//! given only the rows whose value `c_i` is below [`REACH`] times their
//! change under the last step (`|J_i d_prev|`, a guess of what the next
//! step can reach) and those active in the last solution; every left-out
//! row the answer violates (with those the step took more than [`NEAR`]
//! of the way) is added and the smaller QP solved again. The answer
//! returned satisfies every row, and a relaxation's optimum that is
//! feasible for the whole convex QP is the whole QP's optimum, so the
//! guess only decides the cost, never the result. An infeasible relaxation
//! proves the whole QP infeasible. The first QP of a solve, with no last
//! step, gets every row.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::DMatrix;

use super::dual_active_set::DualActiveSet;
use super::result::EvaluationCounts;
use super::working_set::WorkingSet;

/// What is tried on a plain QP before a whole Clarabel solve, in this
/// order (each answer is the QP's exact solution, or the next is tried).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct PlainQpMethods {
    /// The checked active-set guess (`optim::working_set`).
    pub working_set_guess: bool,
    /// The dual active-set method (`optim::dual_active_set`).
    pub dual_active_set: bool,
    /// Row screening of the Clarabel solve (module docs).
    pub screen_rows: bool,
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
    /// The dual active-set method, when enabled (plain QP only).
    dual: Option<Box<DualActiveSet>>,
    /// Row screening, when enabled (plain QP only; see the module docs).
    screen: Option<Box<Screen>>,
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
        methods: PlainQpMethods,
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
            screen: (methods.screen_rows && !elastic && m_i > 0)
                .then(|| Box::new(Screen::new(m_i))),
            d: vec![0.0; n],
            lambda_eq: vec![0.0; m_e],
            lambda_ineq: vec![0.0; m_i],
            mu_bounds: vec![0.0; n],
        };
        let rows = qp.rows();

        // A, column by column; values of the d-columns are set per iteration.
        let mut colptr = Vec::with_capacity(nvar + 1);
        let mut rowval = Vec::new();
        let mut nzval = Vec::new();
        colptr.push(0);
        for j in 0..n {
            for &r in &qp.pattern[j] {
                rowval.push(r);
                nzval.push(0.0);
            }
            if let Some(k) = qp.lower.iter().position(|&l| l == j) {
                rowval.push(rows.lower + k);
                nzval.push(-1.0);
            }
            if let Some(k) = qp.upper.iter().position(|&u| u == j) {
                rowval.push(rows.upper + k);
                nzval.push(1.0);
            }
            colptr.push(rowval.len());
        }
        let slacks = if elastic { (m_e, m_i) } else { (0, 0) };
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
        qp.a = CscMatrix::new(rows.total, nvar, colptr, rowval, nzval);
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
            qp.dual = Some(Box::new(DualActiveSet::new(n, rows.total)));
        }
        qp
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
        for j in 0..self.n {
            let start = self.a.colptr[j];
            for (k, &r) in self.pattern[j].iter().enumerate() {
                self.a.nzval[start + k] = if r < self.m_e {
                    jac_eq[(r, j)]
                } else {
                    -jac_ineq[(r - self.m_e, j)]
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
            let solved = dual
                .solve(&self.p, &self.q, &self.a, &self.b, self.m_e)
                .is_ok();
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
        counts.qp_solves += 1;
        if self.screen.is_some() {
            self.solve_screened()
        } else {
            self.solve_with_clarabel()
        }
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
        a.fill(0.0);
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

/// A row is handed to Clarabel when its value is below this multiple of
/// its change under the last step, `|J_i d_prev|`: steps change length and
/// direction from one iteration to the next, and on the fastest
/// trajectory's problem 2 took 32 solves for 15 QPs, 4 took 27 and 8 took
/// 24, still with a tenth of the rows.
const REACH: f64 = 8.0;

/// Left-out rows that a step takes further than this fraction of the way
/// to their bound join the violated ones in the next solve: they are
/// likely to bind once those are in.
const NEAR: f64 = 0.5;

/// Screened solves before the whole QP is handed to Clarabel instead.
const MAX_SCREENED_SOLVES: usize = 6;

/// The state of row screening between the QPs of one SQP solve.
struct Screen {
    /// Inequality rows of `qp`, ascending.
    rows: Vec<usize>,
    /// Per inequality row: to be given to Clarabel in the next solve.
    wanted: Vec<bool>,
    /// Per inequality row: active in the last solution.
    active: Vec<bool>,
    /// Whether a solution has been remembered (before the first, every row
    /// is reachable).
    started: bool,
    /// Per inequality row: `|J_i d|` of the last solution, its change
    /// under the last step.
    reach: Vec<f64>,
    /// The QP over `rows` (plain, no guess), rebuilt when they change.
    qp: Option<Box<ElasticQp>>,
    /// Per inequality row: `J_i d` or `c_i + J_i d` (workspace).
    products: Vec<f64>,
    /// Duals of the whole QP in Clarabel's convention (workspace).
    z: Vec<f64>,
}

impl Screen {
    fn new(m_i: usize) -> Self {
        Screen {
            rows: Vec::new(),
            wanted: vec![false; m_i],
            active: vec![false; m_i],
            started: false,
            reach: vec![0.0; m_i],
            qp: None,
            products: vec![0.0; m_i],
            z: Vec::new(),
        }
    }
}

impl ElasticQp {
    /// Calls `visit(i, value, column)` with every stored Jacobian entry of
    /// inequality row `i`.
    fn for_each_inequality_entry(&self, mut visit: impl FnMut(usize, f64, usize)) {
        for j in 0..self.n {
            let start = self.a.colptr[j];
            for (k, &r) in self.pattern[j].iter().enumerate() {
                if r >= self.m_e {
                    visit(r - self.m_e, self.a.nzval[start + k], j);
                }
            }
        }
    }

    /// The plain QP solved over its reachable rows (module docs).
    fn solve_screened(&mut self) -> Result<(), QpError> {
        let Some(mut screen) = self.screen.take() else {
            return self.solve_with_clarabel();
        };
        let outcome = self.screened_rounds(&mut screen);
        let outcome = match outcome {
            Some(outcome) => outcome,
            None => self.solve_with_clarabel(),
        };
        if outcome.is_ok() {
            self.remember(&mut screen);
        }
        self.screen = Some(screen);
        outcome
    }

    /// The screened solves; `None` when the whole QP must be solved instead
    /// (the first QP, every row wanted, a failed smaller solve, too many
    /// rounds).
    fn screened_rounds(&mut self, screen: &mut Screen) -> Option<Result<(), QpError>> {
        if !screen.started {
            return None;
        }
        let ineq = self.rows().ineq;
        let c = &self.b[ineq..ineq + self.m_i];
        for i in 0..self.m_i {
            screen.wanted[i] = screen.active[i] || c[i] <= REACH * screen.reach[i];
        }
        for _ in 0..MAX_SCREENED_SOLVES {
            if screen.wanted.iter().all(|&w| w) {
                return None;
            }
            let rows = screen
                .wanted
                .iter()
                .enumerate()
                .filter_map(|(i, &w)| w.then_some(i));
            if screen.qp.is_none() || !screen.rows.iter().copied().eq(rows.clone()) {
                screen.rows.clear();
                screen.rows.extend(rows);
                screen.qp = Some(Box::new(self.sub_qp(&screen.rows)));
            }
            let sub = screen.qp.as_mut()?;
            self.load_sub(sub, &screen.rows, &screen.wanted);
            match sub.solve_with_clarabel() {
                Ok(()) => {}
                // A relaxation without a feasible point proves the QP has none.
                Err(QpError::Infeasible) => return Some(Err(QpError::Infeasible)),
                Err(QpError::Failed(_)) => return None,
            }
            // c_i + J_i d of every row; only the left-out ones are read.
            let mut slack = std::mem::take(&mut screen.products);
            slack.copy_from_slice(c);
            let d = &sub.d;
            self.for_each_inequality_entry(|i, v, j| slack[i] -= v * d[j]);
            let violated = |i: usize| slack[i] < -1e-9 * c[i].abs().max(1.0);
            let any_violated = (0..self.m_i).any(|i| !screen.wanted[i] && violated(i));
            if !any_violated {
                screen.products = slack;
                self.adopt(screen);
                return Some(Ok(()));
            }
            for i in 0..self.m_i {
                screen.wanted[i] |= violated(i) || slack[i] < NEAR * c[i];
            }
            screen.products = slack;
        }
        None
    }

    /// A plain QP with this one's variables, bounds and equalities and the
    /// inequality rows `rows` only.
    fn sub_qp(&self, rows: &[usize]) -> ElasticQp {
        let mut position = vec![usize::MAX; self.m_i];
        for (k, &i) in rows.iter().enumerate() {
            position[i] = k;
        }
        let pattern: Vec<Vec<usize>> = self
            .pattern
            .iter()
            .map(|column| {
                column
                    .iter()
                    .filter_map(|&r| {
                        if r < self.m_e {
                            Some(r)
                        } else {
                            let k = position[r - self.m_e];
                            (k != usize::MAX).then_some(self.m_e + k)
                        }
                    })
                    .collect()
            })
            .collect();
        // Only which bounds are finite matters to the pattern.
        let mut lo = vec![f64::NEG_INFINITY; self.n];
        let mut hi = vec![f64::INFINITY; self.n];
        for &j in &self.lower {
            lo[j] = 0.0;
        }
        for &j in &self.upper {
            hi[j] = 0.0;
        }
        ElasticQp::new(
            self.n,
            self.m_e,
            rows.len(),
            Some(&pattern),
            &lo,
            &hi,
            false,
            self.reuse,
            PlainQpMethods::default(),
        )
    }

    /// Copies `P`, `q`, the kept rows of `A` and `b` into `sub` (built by
    /// [`Self::sub_qp`] for `rows`, the rows marked in `included`).
    fn load_sub(&self, sub: &mut ElasticQp, rows: &[usize], included: &[bool]) {
        sub.p.nzval.copy_from_slice(&self.p.nzval);
        sub.q.copy_from_slice(&self.q[..self.n]);
        for j in 0..self.n {
            let (from, mut to) = (self.a.colptr[j], sub.a.colptr[j]);
            for (k, &r) in self.pattern[j].iter().enumerate() {
                if r < self.m_e || included[r - self.m_e] {
                    sub.a.nzval[to] = self.a.nzval[from + k];
                    to += 1;
                }
            }
        }
        let (whole, part) = (self.rows(), sub.rows());
        sub.b[..self.m_e].copy_from_slice(&self.b[..self.m_e]);
        for (k, &i) in rows.iter().enumerate() {
            sub.b[part.ineq + k] = self.b[whole.ineq + i];
        }
        sub.b[part.lower..].copy_from_slice(&self.b[whole.lower..]);
    }

    /// Takes the screened QP's solution as this QP's (left-out rows have
    /// zero multipliers) and tells the active-set guess.
    fn adopt(&mut self, screen: &mut Screen) {
        let Some(sub) = screen.qp.as_ref() else {
            return;
        };
        let Some(solver) = sub.solver.as_ref() else {
            return;
        };
        let (whole, part) = (self.rows(), sub.rows());
        let zs = &solver.solution.z;
        screen.z.clear();
        screen.z.resize(whole.total, 0.0);
        screen.z[..self.m_e].copy_from_slice(&zs[..self.m_e]);
        for (k, &i) in screen.rows.iter().enumerate() {
            screen.z[whole.ineq + i] = zs[part.ineq + k];
        }
        screen.z[whole.lower..].copy_from_slice(&zs[part.lower..]);
        let x = solver.solution.x.clone();
        self.store(&x, &screen.z);
        if let Some(guess) = self.guess.as_mut() {
            guess.record(&x, &screen.z);
        }
    }

    /// Records the step length and the active rows of the last solution.
    fn remember(&self, screen: &mut Screen) {
        let rows = self.rows();
        screen.started = true;
        screen.products.fill(0.0);
        let mut products = std::mem::take(&mut screen.products);
        self.for_each_inequality_entry(|i, v, j| products[i] -= v * self.d[j]);
        for i in 0..self.m_i {
            let slack = self.b[rows.ineq + i] + products[i];
            // Interior-point duals of inactive rows are tiny but positive:
            // the slack says what is active.
            screen.active[i] = slack <= 1e-7 * self.b[rows.ineq + i].abs().max(1.0);
            screen.reach[i] = products[i].abs();
        }
        screen.products = products;
    }
}

#[cfg(test)]
mod tests_support {
    use super::*;

    /// A deterministic pseudo-random stream in [-1, 1).
    pub fn stream(seed: u64) -> impl FnMut() -> f64 {
        let mut state = seed;
        move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    /// `min ½dᵀBd + gᵀd` (B positive definite, not diagonal) subject to
    /// `m_e` random equalities, `c_i + J_i d ≥ 0` (most rows far from
    /// binding) and `−1 ≤ d ≤ 1`, loaded into `qp`.
    pub fn load_random(qp: &mut ElasticQp, n: usize, m_e: usize, m: usize, seed: u64) {
        let mut r = stream(seed);
        let g: Vec<f64> = (0..n).map(|_| 3.0 * r()).collect();
        let f = DMatrix::from_fn(n, n, |_, _| 0.3 * r());
        let hess = DMatrix::identity(n, n) + &f * f.transpose();
        let jac_eq = DMatrix::from_fn(m_e, n, |_, _| r());
        let c_eq: Vec<f64> = (0..m_e).map(|_| 0.1 * r()).collect();
        let jac = DMatrix::from_fn(m, n, |_, _| r());
        let c: Vec<f64> = (0..m).map(|_| 0.05 + 1.5 * (r() + 1.0)).collect();
        qp.set_hessian(&hess);
        qp.set_cost(&g, 0.0);
        qp.set_jacobians(&jac_eq, &jac);
        qp.set_rhs(&c_eq, &c, &vec![0.0; n], &vec![-1.0; n], &vec![1.0; n]);
    }
}

#[cfg(test)]
mod tests {
    use super::tests_support::stream;
    use super::*;

    /// `min ½‖d‖² + gᵀd` subject to `c_i + J_i d ≥ 0` (most rows far from
    /// binding), `−1 ≤ d ≤ 1`, loaded into `qp`.
    fn load(qp: &mut ElasticQp, n: usize, m: usize, seed: u64) {
        let mut r = stream(seed);
        let g: Vec<f64> = (0..n).map(|_| 2.0 * r()).collect();
        let jac = DMatrix::from_fn(m, n, |_, _| r());
        let c: Vec<f64> = (0..m).map(|_| 0.05 + 1.5 * (r() + 1.0)).collect();
        qp.set_hessian(&DMatrix::identity(n, n));
        qp.set_cost(&g, 0.0);
        qp.set_jacobians(&DMatrix::zeros(0, n), &jac);
        qp.set_rhs(&[], &c, &vec![0.0; n], &vec![-1.0; n], &vec![1.0; n]);
    }

    #[test]
    fn screened_rows_give_the_whole_qps_solution() {
        let (n, m) = (8, 300);
        let new = |screen| {
            let (lo, hi) = (vec![-1.0; n], vec![1.0; n]);
            let methods = PlainQpMethods {
                screen_rows: screen,
                ..Default::default()
            };
            ElasticQp::new(n, 0, m, None, &lo, &hi, false, true, methods)
        };
        let (mut whole, mut screened) = (new(false), new(true));
        let mut counts = EvaluationCounts::default();
        let mut active_rows = 0;
        // The first QP has no last step (every row goes in); the later ones
        // are screened against it.
        for seed in 1..=6 {
            load(&mut whole, n, m, seed);
            load(&mut screened, n, m, seed);
            whole.solve(&mut counts).unwrap();
            screened.solve(&mut counts).unwrap();
            for j in 0..n {
                assert!((whole.d[j] - screened.d[j]).abs() < 1e-7, "seed {seed}");
                assert!((whole.mu_bounds[j] - screened.mu_bounds[j]).abs() < 1e-6);
            }
            for i in 0..m {
                assert!((whole.lambda_ineq[i] - screened.lambda_ineq[i]).abs() < 1e-6);
            }
            active_rows += whole.lambda_ineq.iter().filter(|&&l| l > 1e-6).count();
        }
        // The problem is not trivial: rows do bind.
        assert!(active_rows > 0);
        let screen = screened.screen.as_ref().unwrap();
        assert!(screen.started && !screen.rows.is_empty() && screen.rows.len() < m);
    }

    #[test]
    fn an_infeasible_relaxation_is_reported_as_an_infeasible_qp() {
        let n = 2;
        let (lo, hi) = (vec![-1.0; n], vec![1.0; n]);
        let methods = PlainQpMethods {
            screen_rows: true,
            ..Default::default()
        };
        let mut qp = ElasticQp::new(n, 0, 2, None, &lo, &hi, false, true, methods);
        let mut counts = EvaluationCounts::default();
        // First QP: d₀ ≥ −0.5 and d₀ ≤ 0.5 (fine).
        let jac = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, -1.0, 0.0]);
        qp.set_hessian(&DMatrix::identity(n, n));
        qp.set_cost(&[1.0, 0.0], 0.0);
        qp.set_jacobians(&DMatrix::zeros(0, n), &jac);
        qp.set_rhs(&[], &[0.5, 0.5], &[0.0; 2], &lo, &hi);
        qp.solve(&mut counts).unwrap();
        // Second: d₀ ≥ 2 and d₀ ≤ 0.5, with d₀ ≤ 1 a bound: no step at all.
        qp.set_rhs(&[], &[-2.0, 0.5], &[0.0; 2], &lo, &hi);
        assert_eq!(qp.solve(&mut counts), Err(QpError::Infeasible));
    }
}

#[cfg(test)]
mod dual_active_set_tests {
    use super::tests_support::load_random;
    use super::*;

    fn with(methods: PlainQpMethods, n: usize, m_e: usize, m: usize) -> ElasticQp {
        let (lo, hi) = (vec![-1.0; n], vec![1.0; n]);
        ElasticQp::new(n, m_e, m, None, &lo, &hi, false, true, methods)
    }

    /// The dual active-set answer equals Clarabel's on random strictly
    /// convex QPs with equalities, many rows (some binding) and bounds.
    #[test]
    fn dual_active_set_gives_clarabels_solution() {
        let dual = PlainQpMethods {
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
                let mut reference = with(PlainQpMethods::default(), n, m_e, m);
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
            let dual = PlainQpMethods { dual_active_set: true, ..Default::default() };
            let mut counts = EvaluationCounts::default();
            let mut reference = with(PlainQpMethods::default(), n, m_e, m);
            let mut fast = with(dual, n, m_e, m);
            load_random(&mut reference, n, m_e, m, seed);
            load_random(&mut fast, n, m_e, m, seed);
            let expected = reference.solve(&mut counts);
            let before = counts.qp_dual_active_set;
            let got = fast.solve(&mut counts);
            if counts.qp_dual_active_set > before {
                proptest::prop_assert!(expected.is_ok(), "dual answered where Clarabel found {expected:?}");
                for j in 0..n {
                    proptest::prop_assert!((reference.d[j] - fast.d[j]).abs() < 1e-6);
                }
                for i in 0..m {
                    proptest::prop_assert!((reference.lambda_ineq[i] - fast.lambda_ineq[i]).abs() < 1e-5);
                }
            } else {
                proptest::prop_assert_eq!(got, expected);
            }
        }
    }

    /// An infeasible plain QP gets no answer from the dual method, and
    /// Clarabel, taking over, certifies it.
    #[test]
    fn an_infeasible_qp_falls_back_to_clarabels_certificate() {
        let n = 2;
        let mut qp = with(
            PlainQpMethods {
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
}
