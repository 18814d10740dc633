//! A dense dual active-set solver for strictly convex QPs: the method of
//! Goldfarb and Idnani ("A numerically stable dual method for solving
//! strictly convex quadratic programs", Math. Programming 27, 1983), in the
//! factorised form of Powell's implementation and of QuadProg++.
//!
//! In the layout of [`ElasticQp`](super::qp) (Clarabel's), over `d ∈ ℝⁿ`,
//!
//! ```text
//! minimise    ½ dᵀGd + qᵀd
//! subject to  b_r − A_r d = 0   (r < m_E),      b_r − A_r d ≥ 0   (r ≥ m_E)
//! ```
//!
//! with `G` positive definite. The method starts at the unconstrained
//! minimiser `−G⁻¹q`, which is dual feasible, and adds the most violated
//! row at a time, dropping rows whose multiplier would turn negative, so
//! every iterate is the optimum of the rows active so far: the first iterate
//! that violates no row is the QP's optimum, exact up to rounding, with its
//! multipliers. Each change of the active set costs `O(n²)` (Givens
//! rotations of `J = L⁻ᵀQ` and of the triangle `R` of `L⁻¹N = Q[R; 0]`, `N`
//! the active normals), after one Cholesky factorisation `G = LLᵀ` per QP.
//!
//! Why here: the minimum-time trajectory's QPs have ~80 variables, a dense
//! BFGS block and ~700 rows of which 20–90 bind. An interior-point method
//! factorises the whole KKT system at each of its ~19 iterations; this
//! method touches only the rows it adds, and a row far from its bound is
//! never read beyond its value.

use clarabel::algebra::CscMatrix;

/// Why the method gave no answer (the caller then solves the QP otherwise).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum DualFailure {
    /// `G` is not numerically positive definite.
    NotConvex,
    /// A violated row cannot be added: no primal step and no row to drop
    /// (the QP is infeasible, or nearly so).
    Infeasible,
    /// A row to add depends linearly on the active ones, or the iteration
    /// cap was reached (degeneracy).
    Degenerate,
}

/// Workspace and last solution of the method, sized once for `n`
/// variables and `rows` rows.
pub(crate) struct DualActiveSet {
    n: usize,
    rows: usize,
    /// Equality rows of the QP being solved.
    m_e: usize,
    /// `A` by rows (CSR), copied from the caller's CSC for each QP.
    row_start: Vec<usize>,
    col: Vec<usize>,
    val: Vec<f64>,
    /// The CSC pattern (`colptr`, `rowval`) the rows were last loaded
    /// from, and where each of its entries went in `col`/`val`: the SQP's
    /// QPs keep one pattern, so a QP whose pattern matches only copies
    /// its values into place.
    pattern_colptr: Vec<usize>,
    pattern_rowval: Vec<usize>,
    csr_position: Vec<usize>,
    /// `A` column-major and dense (`rows × n`, row `r` of column `j` at
    /// `j·rows + r`), kept when most of its entries are nonzero (the
    /// QPs of a planner step, 7 columns): the reference values are then
    /// whole-column updates without indices (see [`Self::set_reference`]).
    dense: Vec<f64>,
    dense_rows: bool,
    /// The rows the violation search must evaluate (see
    /// [`Self::most_violated`]).
    uncertain: Vec<usize>,
    /// Per row, `‖A_r‖₁`, and its value `b_r − A_r x` at `reference`: a
    /// row's value at `x` is at least `value − ‖A_r‖₁·‖x − reference‖∞`,
    /// so the search for a violated row reads only the rows near binding.
    row_l1: Vec<f64>,
    reference_value: Vec<f64>,
    reference: Vec<f64>,
    /// The Cholesky factor `L` (row-major, lower triangle).
    chol: Vec<f64>,
    /// `J` (column-major, `J(k, j)` at `j·n + k`).
    j: Vec<f64>,
    /// `R` (column-major, upper triangle of the first `active.len()`
    /// columns).
    r: Vec<f64>,
    r_norm: f64,
    /// Active rows, equalities first, and their multipliers.
    active: Vec<usize>,
    u: Vec<f64>,
    is_active: Vec<bool>,
    /// For the row being added, with normal `−A_pᵀ`: `Jᵀ·normal`, the
    /// primal step direction `z` and the dual one `R⁻¹·(Jᵀ·normal)₁`.
    dn: Vec<f64>,
    z: Vec<f64>,
    dual_step: Vec<f64>,
    /// The solution: the step and one multiplier per row (Clarabel's
    /// convention: `Gd + q + Aᵀy = 0`, `y ≥ 0` on inequality rows).
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// Start each QP from the last solved one's active inequality rows
    /// (see [`Self::set_warm_start`]).
    warm_start: bool,
    /// The active inequality rows of the last solved QP, in the order they
    /// were added (only kept with a warm start).
    last_active: Vec<usize>,
    /// The working-set start's `R⁻ᵀβ` (then `R⁻¹(R⁻ᵀβ + J₁ᵀq)`, its
    /// multipliers).
    warm_values: Vec<f64>,
    /// The last solve's active-set changes in the dual iteration (each
    /// partial or full step: a drop or an addition; a warm start's rows
    /// are not counted).
    pub changes: usize,
    /// Whether the last solve started warm and was answered from there.
    pub started_warm: bool,
}

/// Relative size below which the part of a new normal outside the span of
/// the active ones counts as zero (`‖(Jᵀn)₂‖² ≤ LINEAR_DEPENDENCE·‖Jᵀn‖²`).
const LINEAR_DEPENDENCE: f64 = 1e-20;

/// A row is violated when `b_r − A_r d < −VIOLATION·max(1, |b_r|)`: about
/// the accuracy the interior-point QPs are solved to.
const VIOLATION: f64 = 1e-10;

impl DualActiveSet {
    /// Workspace for QPs with `n` variables and `rows` rows.
    pub fn new(n: usize, rows: usize) -> Self {
        DualActiveSet {
            n,
            rows,
            m_e: 0,
            row_start: vec![0; rows + 1],
            col: Vec::new(),
            val: Vec::new(),
            pattern_colptr: Vec::new(),
            pattern_rowval: Vec::new(),
            csr_position: Vec::new(),
            dense: Vec::new(),
            dense_rows: false,
            uncertain: Vec::with_capacity(rows),
            row_l1: vec![0.0; rows],
            reference_value: vec![0.0; rows],
            reference: vec![0.0; n],
            chol: vec![0.0; n * n],
            j: vec![0.0; n * n],
            r: vec![0.0; n * n],
            r_norm: 1.0,
            active: Vec::with_capacity(n),
            u: Vec::with_capacity(n),
            is_active: vec![false; rows],
            dn: vec![0.0; n],
            z: vec![0.0; n],
            dual_step: vec![0.0; n],
            x: vec![0.0; n],
            y: vec![0.0; rows],
            warm_start: false,
            last_active: Vec::with_capacity(n),
            warm_values: vec![0.0; n],
            changes: 0,
            started_warm: false,
        }
    }

    /// With `on`, each QP starts from the active inequality rows of the
    /// last one this workspace solved (see [`Self::solve`]); the answer is
    /// the same optimum (the QP is strictly convex), reached through other
    /// active sets, so it agrees with the cold start's to rounding, not to
    /// the bit. Off by default.
    pub fn set_warm_start(&mut self, on: bool) {
        self.warm_start = on;
        self.last_active.clear();
    }

    /// Solves the QP with `G` given by the upper triangle `p` (CSC, `n × n`
    /// or wider: columns past `n` are ignored), linear cost `q`, rows `a`
    /// (CSC, `rows × n`), right-hand side `b`, the first `m_e` rows
    /// equalities. On success the answer is in `x` and `y`.
    ///
    /// With a warm start ([`Self::set_warm_start`]) and a last QP, the
    /// method starts from that QP's active inequality rows instead of
    /// the unconstrained minimum: they join the active set as equalities
    /// (those that depend linearly on the rows before them are left out),
    /// the minimum on them and its multipliers follow in closed form, and
    /// rows whose multiplier is negative are dropped, most negative first,
    /// until every multiplier is nonnegative. That pair (the minimum on an
    /// active set, its multipliers dual feasible) is a valid start of the
    /// dual method, which then adds the violated rows as from a cold start
    /// and ends at the QP's optimum. When consecutive QPs share most of
    /// their active set (the SQP's iterates), this replaces the hundreds of
    /// additions and drops of a cold start by one addition per row kept.
    /// Should the warm start give no answer, the QP is solved cold.
    pub fn solve(
        &mut self,
        p: &CscMatrix<f64>,
        q: &[f64],
        a: &CscMatrix<f64>,
        b: &[f64],
        m_e: usize,
    ) -> Result<(), DualFailure> {
        if !self.warm_start {
            return self.solve_from(p, q, a, b, m_e, false);
        }
        let warm = !self.last_active.is_empty();
        self.started_warm = warm;
        let answer = match self.solve_from(p, q, a, b, m_e, warm) {
            Err(_) if warm => {
                self.started_warm = false;
                self.solve_from(p, q, a, b, m_e, false)
            }
            answer => answer,
        };
        self.last_active.clear();
        if answer.is_ok() {
            let inequalities = self.active.iter().filter(|&&row| row >= m_e);
            self.last_active.extend(inequalities);
        }
        answer
    }

    /// [`Self::solve`], from the last QP's active rows when `warm` (and
    /// there are any), from the unconstrained minimum otherwise.
    fn solve_from(
        &mut self,
        p: &CscMatrix<f64>,
        q: &[f64],
        a: &CscMatrix<f64>,
        b: &[f64],
        m_e: usize,
        warm: bool,
    ) -> Result<(), DualFailure> {
        let n = self.n;
        self.m_e = m_e;
        self.changes = 0;
        self.factorise(p)?;
        self.load_rows(a);
        self.unconstrained_minimum(q);
        self.set_reference(a, b);
        self.active.clear();
        self.u.clear();
        self.is_active.fill(false);
        self.r_norm = 1.0;
        for row in 0..m_e {
            self.add_equality(row, b)?;
        }
        if warm && !self.last_active.is_empty() {
            self.start_on_last_active(q, b);
            self.set_reference(a, b);
        }
        // Every addition or drop changes the active set; a cycle would
        // repeat sets, so a generous cap only stops degenerate loops.
        let mut changes_left = 10 * (n + self.rows) + 100;
        while let Some((row, mut value)) = self.most_violated(a, b, m_e) {
            let mut pending = 0.0;
            loop {
                if changes_left == 0 {
                    return Err(DualFailure::Degenerate);
                }
                changes_left -= 1;
                self.changes += 1;
                self.directions(row);
                let (partial, drop) = self.dual_step_limit();
                let curvature = self.outside_norm_squared();
                let full = if curvature > LINEAR_DEPENDENCE * dot(&self.dn, &self.dn) {
                    // Rounding may leave the row a hair feasible after
                    // partial steps: then it joins with a zero step.
                    (-value / curvature).max(0.0)
                } else {
                    f64::INFINITY
                };
                let t = full.min(partial);
                if !t.is_finite() {
                    return Err(DualFailure::Infeasible);
                }
                for k in 0..self.active.len() {
                    self.u[k] -= t * self.dual_step[k];
                }
                pending += t;
                if full.is_finite() {
                    for i in 0..n {
                        self.x[i] += t * self.z[i];
                    }
                }
                if full <= partial {
                    if !self.add(row, pending) {
                        return Err(DualFailure::Degenerate);
                    }
                    break;
                }
                self.drop(drop);
                value = self.row_value(row, b);
            }
        }
        self.y.fill(0.0);
        for (k, &row) in self.active.iter().enumerate() {
            self.y[row] = if row < m_e {
                self.u[k]
            } else {
                self.u[k].max(0.0)
            };
        }
        Ok(())
    }

    /// `G = LLᵀ` from the upper triangle `p`, then `J = L⁻ᵀ`.
    fn factorise(&mut self, p: &CscMatrix<f64>) -> Result<(), DualFailure> {
        let n = self.n;
        let l = &mut self.chol;
        l.fill(0.0);
        // Lower triangle of G, row-major: G(i, j) for i ≥ j is p's (j, i).
        for jc in 0..n {
            for k in p.colptr[jc]..p.colptr[jc + 1] {
                let i = p.rowval[k];
                if i <= jc {
                    l[jc * n + i] = p.nzval[k];
                }
            }
        }
        let mut largest = 0.0f64;
        for i in 0..n {
            largest = largest.max(l[i * n + i].abs());
        }
        if largest.is_nan() || largest == 0.0 {
            return Err(DualFailure::NotConvex);
        }
        for i in 0..n {
            for jc in 0..=i {
                let mut s = l[i * n + jc];
                for k in 0..jc {
                    s -= l[i * n + k] * l[jc * n + k];
                }
                if i == jc {
                    // NaN fails this test too.
                    if s.is_nan() || s <= 1e-14 * largest {
                        return Err(DualFailure::NotConvex);
                    }
                    l[i * n + i] = s.sqrt();
                } else {
                    l[i * n + jc] = s / l[jc * n + jc];
                }
            }
        }
        // M = L⁻¹ row-major is J = L⁻ᵀ column-major: J(k, j) = M(j, k).
        let m = &mut self.j;
        m.fill(0.0);
        for c in 0..n {
            m[c * n + c] = 1.0 / l[c * n + c];
            for i in c + 1..n {
                let mut s = 0.0;
                for k in c..i {
                    s -= l[i * n + k] * m[k * n + c];
                }
                m[i * n + c] = s / l[i * n + i];
            }
        }
        Ok(())
    }

    /// `A` by rows from its CSC. When `a` has the pattern of the last
    /// load, its values go straight to their recorded places (the same
    /// layout as a full load, so every later sum is the same to the bit).
    fn load_rows(&mut self, a: &CscMatrix<f64>) {
        let nnz = a.colptr[self.n];
        if self.pattern_colptr[..] == a.colptr[..=self.n]
            && self.pattern_rowval[..] == a.rowval[..nnz]
        {
            for (&at, &v) in self.csr_position.iter().zip(&a.nzval[..nnz]) {
                self.val[at] = v;
            }
            self.row_norms();
            // The same pattern: the structural zeros are in place already.
            self.scatter_dense(a);
            return;
        }
        self.row_start.fill(0);
        for k in 0..nnz {
            self.row_start[a.rowval[k] + 1] += 1;
        }
        for r in 0..self.rows {
            self.row_start[r + 1] += self.row_start[r];
        }
        self.col.resize(nnz, 0);
        self.val.resize(nnz, 0.0);
        self.csr_position.resize(nnz, 0);
        // Fill forwards, using `row_start[r]` as a cursor, then restore it.
        for jc in 0..self.n {
            for k in a.colptr[jc]..a.colptr[jc + 1] {
                let r = a.rowval[k];
                let at = self.row_start[r];
                self.col[at] = jc;
                self.val[at] = a.nzval[k];
                self.csr_position[k] = at;
                self.row_start[r] += 1;
            }
        }
        for r in (1..=self.rows).rev() {
            self.row_start[r] = self.row_start[r - 1];
        }
        self.row_start[0] = 0;
        self.pattern_colptr.clear();
        self.pattern_colptr.extend_from_slice(&a.colptr[..=self.n]);
        self.pattern_rowval.clear();
        self.pattern_rowval.extend_from_slice(&a.rowval[..nnz]);
        self.row_norms();
        // No rows (an unconstrained QP) keep no copy: `chunks_exact` takes no zero length.
        self.dense_rows = self.rows > 0 && 2 * nnz >= self.rows * self.n;
        if self.dense_rows {
            self.dense.clear();
            self.dense.resize(self.rows * self.n, 0.0);
            self.scatter_dense(a);
        }
    }

    /// Writes `a`'s entries into [`Self::dense`] (when it is kept; the
    /// structural zeros stay as they are).
    fn scatter_dense(&mut self, a: &CscMatrix<f64>) {
        if !self.dense_rows {
            return;
        }
        let rows = self.rows;
        for jc in 0..self.n {
            let column = &mut self.dense[jc * rows..(jc + 1) * rows];
            for k in a.colptr[jc]..a.colptr[jc + 1] {
                column[a.rowval[k]] = a.nzval[k];
            }
        }
    }

    /// `row_l1` from the loaded rows.
    fn row_norms(&mut self) {
        for r in 0..self.rows {
            let entries = &self.val[self.row_start[r]..self.row_start[r + 1]];
            self.row_l1[r] = entries.iter().map(|v| v.abs()).sum();
        }
    }

    /// The warm start of [`Self::solve`]: the last QP's active inequality
    /// rows (after the equalities) as the active set, `x` the minimum on
    /// them and `u` its multipliers, rows of negative multiplier dropped.
    fn start_on_last_active(&mut self, q: &[f64], b: &[f64]) {
        let guess = std::mem::take(&mut self.last_active);
        for &row in &guess {
            if row < self.m_e || row >= self.rows || self.is_active[row] {
                continue;
            }
            if self.active.len() == self.n {
                break;
            }
            self.normal_in_j(row);
            // `add` rotates only the columns of J outside the active span
            // before it refuses a dependent row, so J stays valid.
            self.add(row, 0.0);
        }
        self.last_active = guess;
        loop {
            self.minimum_on_active(q, b);
            let mut worst: Option<(usize, f64)> = None;
            for (k, &row) in self.active.iter().enumerate() {
                if row >= self.m_e && self.u[k] < 0.0 && worst.is_none_or(|(_, w)| self.u[k] < w) {
                    worst = Some((k, self.u[k]));
                }
            }
            match worst {
                Some((k, _)) => self.drop(k),
                None => break,
            }
        }
    }

    /// `dn = Jᵀ·normal` for `row`, normal `−A_rowᵀ` (the first part of
    /// [`Self::directions`]).
    fn normal_in_j(&mut self, row: usize) {
        let n = self.n;
        let (start, end) = (self.row_start[row], self.row_start[row + 1]);
        for i in 0..n {
            let column = &self.j[i * n..(i + 1) * n];
            let mut s = 0.0;
            for k in start..end {
                s -= column[self.col[k]] * self.val[k];
            }
            self.dn[i] = s;
        }
    }

    /// The minimum of the QP with the active rows as equalities and its
    /// multipliers, from the factorisation: with `JᵀGJ = I` and
    /// `JᵀN = [R; 0]` (`N` the active normals `−A_rᵀ`, `β = −b` their
    /// right-hand sides), `x = J₁R⁻ᵀβ − J₂J₂ᵀq` and
    /// `u = R⁻¹(R⁻ᵀβ + J₁ᵀq)`.
    fn minimum_on_active(&mut self, q: &[f64], b: &[f64]) {
        let n = self.n;
        let iq = self.active.len();
        let w = &mut self.warm_values;
        // Rᵀw = β, forwards (R(k, i) at r[i·n + k]).
        for i in 0..iq {
            let mut s = -b[self.active[i]];
            for k in 0..i {
                s -= self.r[i * n + k] * w[k];
            }
            w[i] = s / self.r[i * n + i];
        }
        self.x.fill(0.0);
        for i in 0..n {
            let column = &self.j[i * n..(i + 1) * n];
            let t = if i < iq { w[i] } else { -dot(column, &q[..n]) };
            for k in 0..n {
                self.x[k] += t * column[k];
            }
        }
        // R u = w + J₁ᵀq, backwards.
        for i in 0..iq {
            w[i] += dot(&self.j[i * n..(i + 1) * n], &q[..n]);
        }
        for i in (0..iq).rev() {
            let mut s = w[i];
            for k in i + 1..iq {
                s -= self.r[k * n + i] * self.u[k];
            }
            self.u[i] = s / self.r[i * n + i];
        }
    }

    /// `x = −G⁻¹q = −J Jᵀ q`.
    fn unconstrained_minimum(&mut self, q: &[f64]) {
        let n = self.n;
        self.x.fill(0.0);
        for i in 0..n {
            let column = &self.j[i * n..(i + 1) * n];
            let t = dot(column, &q[..n]);
            for k in 0..n {
                self.x[k] -= t * column[k];
            }
        }
    }

    /// `b_r − A_r x`.
    fn row_value(&self, row: usize, b: &[f64]) -> f64 {
        let mut v = b[row];
        for k in self.row_start[row]..self.row_start[row + 1] {
            v -= self.val[k] * self.x[self.col[k]];
        }
        v
    }

    /// Makes the current `x` the reference of the row bounds: every row's
    /// [`row_value`](Self::row_value), computed by columns of `a` (the CSC
    /// the rows were loaded from). Each row receives the same products in
    /// the same order (`load_rows` lays a row's entries out by ascending
    /// column), so the values are `row_value`'s to the bit, while the loop
    /// runs along whole columns instead of many short rows.
    ///
    /// With the dense copy of `A` ([`Self::dense`]) the columns are whole:
    /// a structural zero adds `0·x_j`, which leaves a value as it is (but
    /// for the sign of a zero value, which no comparison here tells
    /// apart) as long as `x_j` is finite, so the dense loop is used only
    /// then.
    fn set_reference(&mut self, a: &CscMatrix<f64>, b: &[f64]) {
        let values = &mut self.reference_value;
        values.copy_from_slice(&b[..self.rows]);
        if self.dense_rows && self.x.iter().all(|x| x.is_finite()) {
            let columns = self.dense.chunks_exact(self.rows);
            for (column, &xj) in columns.zip(&self.x) {
                for (value, &v) in values.iter_mut().zip(column) {
                    *value -= v * xj;
                }
            }
            self.reference.copy_from_slice(&self.x);
            return;
        }
        for (jc, &xj) in self.x.iter().enumerate() {
            let column = a.colptr[jc]..a.colptr[jc + 1];
            for (&row, &v) in a.rowval[column.clone()].iter().zip(&a.nzval[column]) {
                values[row] -= v * xj;
            }
        }
        self.reference.copy_from_slice(&self.x);
    }

    /// The inactive inequality row with the smallest value below the
    /// violation tolerance, with its value. Rows whose bound from the
    /// reference point proves them satisfied are not evaluated; when more
    /// than a quarter of them must be, or the rows are dense, the
    /// reference moves to `x`. Whichever rows are evaluated, each is
    /// evaluated exactly and in ascending order, and a row left out is
    /// satisfied: the answer is the same to the bit.
    fn most_violated(&mut self, a: &CscMatrix<f64>, b: &[f64], m_e: usize) -> Option<(usize, f64)> {
        let moved = self
            .x
            .iter()
            .zip(&self.reference)
            .fold(0.0f64, |m, (x, r)| m.max((x - r).abs()));
        // At the reference itself (the first search after a reset) the
        // reference values are the values. Otherwise one pass lists the
        // rows the bound leaves uncertain, and stops once they are too
        // many: then every row is evaluated afresh. With dense rows every
        // row is evaluated afresh at once: that costs little more than the
        // pass, and a planner step's QPs (whose unconstrained minimum
        // violates about a quarter of the rows) would stop the pass at
        // nearly every search anyway.
        let fresh = moved == 0.0;
        self.uncertain.clear();
        let mut reset = !fresh && self.dense_rows;
        if !fresh && !reset {
            let inequalities = self.rows - m_e;
            for r in m_e..self.rows {
                if !self.is_active[r] && self.reference_value[r] - self.row_l1[r] * moved < 0.0 {
                    self.uncertain.push(r);
                    if 4 * self.uncertain.len() > inequalities {
                        reset = true;
                        break;
                    }
                }
            }
        }
        let mut worst: Option<(usize, f64)> = None;
        let mut consider = |row: usize, v: f64| {
            if v < -VIOLATION * b[row].abs().max(1.0) && worst.is_none_or(|(_, w)| v < w) {
                worst = Some((row, v));
            }
        };
        if reset || fresh {
            if reset {
                self.set_reference(a, b);
            }
            // The reference is `x` now: the bound is the value itself.
            let moved = 0.0;
            for row in m_e..self.rows {
                if self.is_active[row]
                    || self.reference_value[row] - self.row_l1[row] * moved >= 0.0
                {
                    continue;
                }
                consider(row, self.reference_value[row]);
            }
        } else {
            for &row in &self.uncertain {
                consider(row, self.row_value(row, b));
            }
        }
        worst
    }

    /// For the row `row`, with normal `−A_rowᵀ`: `Jᵀ·normal`, the primal
    /// direction `z = J₂(Jᵀ·normal)₂` and the dual one `R⁻¹(Jᵀ·normal)₁`.
    fn directions(&mut self, row: usize) {
        let n = self.n;
        let iq = self.active.len();
        self.normal_in_j(row);
        self.z.fill(0.0);
        for i in iq..n {
            let column = &self.j[i * n..(i + 1) * n];
            let t = self.dn[i];
            for k in 0..n {
                self.z[k] += t * column[k];
            }
        }
        for i in (0..iq).rev() {
            let mut s = self.dn[i];
            for k in i + 1..iq {
                s -= self.r[k * n + i] * self.dual_step[k];
            }
            self.dual_step[i] = s / self.r[i * n + i];
        }
    }

    /// `‖(Jᵀ·normal)₂‖² = zᵀ·normal`, the curvature along the primal step.
    fn outside_norm_squared(&self) -> f64 {
        let iq = self.active.len();
        dot(&self.dn[iq..], &self.dn[iq..])
    }

    /// The longest dual step before an active inequality's multiplier
    /// reaches zero, and the position of that row in the active set.
    fn dual_step_limit(&self) -> (f64, usize) {
        let mut limit = (f64::INFINITY, usize::MAX);
        for (k, &row) in self.active.iter().enumerate() {
            // Equalities (the first `m_e` rows, active first) are never dropped.
            if row < self.m_e {
                continue;
            }
            if self.dual_step[k] > 0.0 {
                let t = self.u[k] / self.dual_step[k];
                if t < limit.0 {
                    limit = (t, k);
                }
            }
        }
        limit
    }

    /// Adds an equality row (always active), stepping onto it.
    fn add_equality(&mut self, row: usize, b: &[f64]) -> Result<(), DualFailure> {
        self.directions(row);
        let curvature = self.outside_norm_squared();
        if curvature.is_nan() || curvature <= LINEAR_DEPENDENCE * dot(&self.dn, &self.dn) {
            return Err(DualFailure::Degenerate);
        }
        let t = -self.row_value(row, b) / curvature;
        for i in 0..self.n {
            self.x[i] += t * self.z[i];
        }
        for k in 0..self.active.len() {
            self.u[k] -= t * self.dual_step[k];
        }
        if self.add(row, t) {
            Ok(())
        } else {
            Err(DualFailure::Degenerate)
        }
    }

    /// Appends `row` with multiplier `u` to the active set, rotating `J`
    /// so that its first columns stay matched to `R`; `false` when the row
    /// depends linearly on the active ones.
    fn add(&mut self, row: usize, u: f64) -> bool {
        let n = self.n;
        let iq = self.active.len();
        for jj in (iq + 1..n).rev() {
            let Some(rotation) = Givens::zeroing(self.dn[jj - 1], self.dn[jj]) else {
                continue;
            };
            self.dn[jj - 1] = rotation.length;
            self.dn[jj] = 0.0;
            rotation.rotate_columns(&mut self.j, n, jj - 1);
        }
        self.r[iq * n..iq * n + iq + 1].copy_from_slice(&self.dn[..=iq]);
        let diagonal = self.dn[iq].abs();
        if diagonal <= f64::EPSILON * self.r_norm {
            return false;
        }
        self.r_norm = self.r_norm.max(diagonal);
        self.active.push(row);
        self.u.push(u);
        self.is_active[row] = true;
        true
    }

    /// Removes the active row at position `k`, restoring `R`'s triangle
    /// by rotations that also turn `J`'s columns.
    fn drop(&mut self, k: usize) {
        let n = self.n;
        let row = self.active.remove(k);
        self.u.remove(k);
        self.is_active[row] = false;
        let iq = self.active.len();
        // Shift R's columns k+1.. left by one.
        for c in k..iq {
            let (left, right) = self.r.split_at_mut((c + 1) * n);
            left[c * n..c * n + c + 2].copy_from_slice(&right[..c + 2]);
        }
        for i in 0..n {
            self.r[iq * n + i] = 0.0;
        }
        for jj in k..iq {
            let Some(rotation) = Givens::zeroing(self.r[jj * n + jj], self.r[jj * n + jj + 1])
            else {
                continue;
            };
            self.r[jj * n + jj] = rotation.length;
            self.r[jj * n + jj + 1] = 0.0;
            for c in jj + 1..iq {
                let (upper, lower) = rotation.apply(self.r[c * n + jj], self.r[c * n + jj + 1]);
                self.r[c * n + jj] = upper;
                self.r[c * n + jj + 1] = lower;
            }
            rotation.rotate_columns(&mut self.j, n, jj);
        }
    }
}

/// The plane rotation (a reflection, as in QuadProg++) that maps `(c, s)`
/// to `(±length, 0)`, with `cos ≥ 0`.
struct Givens {
    cos: f64,
    sin: f64,
    /// `sin / (1 + cos)`: the second output from the first (one multiply
    /// fewer, and stable since `cos ≥ 0`).
    xny: f64,
    /// The first output, `±hypot(c, s)`.
    length: f64,
}

impl Givens {
    /// The rotation zeroing `s` against `c`; `None` when both are zero.
    fn zeroing(c: f64, s: f64) -> Option<Givens> {
        let h = c.hypot(s);
        if h == 0.0 {
            return None;
        }
        let (cos, sin, length) = if c < 0.0 {
            (-c / h, -s / h, -h)
        } else {
            (c / h, s / h, h)
        };
        Some(Givens {
            cos,
            sin,
            xny: sin / (1.0 + cos),
            length,
        })
    }

    /// The rotated pair `(cos·a + sin·b, sin·a − cos·b)`.
    fn apply(&self, a: f64, b: f64) -> (f64, f64) {
        let first = a * self.cos + b * self.sin;
        (first, self.xny * (a + first) - b)
    }

    /// Rotates columns `c` and `c + 1` of the column-major `n × n` matrix `m`.
    fn rotate_columns(&self, m: &mut [f64], n: usize, c: usize) {
        let (left, right) = m.split_at_mut((c + 1) * n);
        let (first, second) = (&mut left[c * n..], &mut right[..n]);
        for (a, b) in first.iter_mut().zip(second.iter_mut()) {
            (*a, *b) = self.apply(*a, *b);
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Random sparse rows (`n` columns) as a CSC with entries of mixed
    /// magnitudes, the pattern fixed by `pattern_seed`, the values by
    /// `value_seed`.
    fn random_rows(n: usize, rows: usize, pattern_seed: u64, value_seed: u64) -> CscMatrix<f64> {
        random_rows_with(n, rows, 0.4, pattern_seed, value_seed)
    }

    /// [`random_rows`] with a given share of nonzero entries.
    fn random_rows_with(
        n: usize,
        rows: usize,
        density: f64,
        pattern_seed: u64,
        value_seed: u64,
    ) -> CscMatrix<f64> {
        let mut pattern = crate::test_support::uniform(pattern_seed);
        let mut values = crate::test_support::uniform(value_seed);
        let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
        for _ in 0..n {
            for r in 0..rows {
                if pattern() < density {
                    rowval.push(r);
                    nzval.push((values() - 0.5) * 10f64.powi((values() * 20.0) as i32 - 4));
                }
            }
            colptr.push(rowval.len());
        }
        CscMatrix::new(rows, n, colptr, rowval, nzval)
    }

    /// Rows reloaded by their recorded places (the same pattern, new
    /// values) equal a fresh workspace's full load entry for entry, and a
    /// new pattern is loaded in full.
    #[test]
    fn rows_reloaded_in_place_equal_a_full_load() {
        let (n, rows) = (9, 37);
        let mut reused = DualActiveSet::new(n, rows);
        for (pattern_seed, value_seed) in [(1, 2), (1, 3), (4, 5), (4, 6), (1, 7)] {
            let a = random_rows(n, rows, pattern_seed, value_seed);
            reused.load_rows(&a);
            let mut fresh = DualActiveSet::new(n, rows);
            fresh.load_rows(&a);
            assert_eq!(reused.row_start, fresh.row_start);
            assert_eq!(reused.col, fresh.col);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&reused.val), bits(&fresh.val));
            assert_eq!(bits(&reused.row_l1), bits(&fresh.row_l1));
            // Against the dense rows themselves.
            for jc in 0..n {
                for k in a.colptr[jc]..a.colptr[jc + 1] {
                    let r = a.rowval[k];
                    let at = (reused.row_start[r]..reused.row_start[r + 1])
                        .find(|&at| reused.col[at] == jc)
                        .expect("entry loaded");
                    assert_eq!(reused.val[at].to_bits(), a.nzval[k].to_bits());
                }
            }
        }
    }

    /// The reference values by columns are `row_value`'s to the bit, on
    /// random sparse rows with entries of mixed magnitudes.
    #[test]
    fn reference_by_columns_equals_row_values_to_the_bit() {
        let mut uniform = crate::test_support::uniform(0x9e37_79b9_7f4a_7c15);
        let (n, rows) = (13, 41);
        let mut dense = vec![vec![0.0; n]; rows];
        for row in dense.iter_mut() {
            for v in row.iter_mut() {
                let u = uniform();
                if u < 0.4 {
                    *v = (uniform() - 0.5) * 10f64.powi((u * 20.0) as i32 - 4);
                }
            }
        }
        let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
        for jc in 0..n {
            for (r, row) in dense.iter().enumerate() {
                if row[jc] != 0.0 {
                    rowval.push(r);
                    nzval.push(row[jc]);
                }
            }
            colptr.push(rowval.len());
        }
        let a = CscMatrix::new(rows, n, colptr, rowval, nzval);
        let b: Vec<f64> = (0..rows).map(|_| uniform() - 0.5).collect();
        let mut qp = DualActiveSet::new(n, rows);
        qp.load_rows(&a);
        for x in qp.x.iter_mut() {
            *x = (uniform() - 0.5) * 1e3;
        }
        qp.set_reference(&a, &b);
        for row in 0..rows {
            assert_eq!(
                qp.reference_value[row].to_bits(),
                qp.row_value(row, &b).to_bits(),
                "row {row}"
            );
        }
    }

    /// With most entries nonzero the reference values come from the dense
    /// copy of the rows, and equal `row_value`'s: to the bit where nonzero,
    /// and as numbers where zero (a structural zero's `0·x_j` may turn a
    /// zero's sign); after reloads in place and with a new pattern too. A
    /// non-finite `x` takes the sparse loop, `row_value`'s to the bit.
    #[test]
    fn reference_from_dense_rows_equals_row_values() {
        let (n, rows) = (7, 53);
        let mut uniform = crate::test_support::uniform(0x2545_f491_4f6c_dd1d);
        let mut qp = DualActiveSet::new(n, rows);
        let bits = |v: f64| if v == 0.0 { 0 } else { v.to_bits() };
        for (density, pattern_seed, value_seed) in [
            (0.6, 11, 12),
            (0.6, 11, 13),
            (1.0, 14, 15),
            (0.85, 16, 17),
            (0.85, 16, 18),
        ] {
            let a = random_rows_with(n, rows, density, pattern_seed, value_seed);
            qp.load_rows(&a);
            assert!(qp.dense_rows, "density {density}");
            let b: Vec<f64> = (0..rows).map(|_| uniform() - 0.5).collect();
            for trial in 0..4 {
                for x in qp.x.iter_mut() {
                    // Some coordinates exactly zero, as at a bound.
                    *x = if uniform() < 0.2 {
                        0.0
                    } else {
                        (uniform() - 0.5) * 1e3
                    };
                }
                if trial == 3 {
                    qp.x[2] = f64::INFINITY;
                }
                qp.set_reference(&a, &b);
                for row in 0..rows {
                    let (by_columns, by_row) = (qp.reference_value[row], qp.row_value(row, &b));
                    if trial == 3 {
                        assert_eq!(by_columns.to_bits(), by_row.to_bits(), "row {row}");
                    } else {
                        assert_eq!(bits(by_columns), bits(by_row), "row {row}");
                        assert_eq!(by_columns, by_row, "row {row}");
                    }
                }
            }
        }
        // A sparse pattern afterwards leaves the dense copy unused.
        qp.load_rows(&random_rows_with(n, rows, 0.3, 19, 20));
        assert!(!qp.dense_rows);
    }

    /// The violation search (which rows it reads depends on its bounds,
    /// the dense copy and the reference point) gives what evaluating every
    /// inactive inequality row exactly gives, to the bit: the first row of
    /// the smallest value below the tolerance. Dense and sparse rows,
    /// searches right after a reset, after small and after large moves.
    #[test]
    fn violation_search_equals_evaluating_every_row() {
        let (n, rows, m_e) = (7, 61, 3);
        let mut uniform = crate::test_support::uniform(0x0bad_5eed_1234_5678);
        let mut found = 0;
        for (density, seed) in [(0.9, 21), (0.6, 22), (0.3, 23), (1.0, 24)] {
            let a = random_rows_with(n, rows, density, seed, seed + 100);
            let mut qp = DualActiveSet::new(n, rows);
            qp.load_rows(&a);
            assert_eq!(qp.dense_rows, density >= 0.5);
            for _ in 0..20 {
                let b: Vec<f64> = (0..rows).map(|_| (uniform() - 0.3) * 1e3).collect();
                for x in qp.x.iter_mut() {
                    *x = (uniform() - 0.5) * 1e-2;
                }
                qp.set_reference(&a, &b);
                for step in 0..12 {
                    for row in 0..rows {
                        qp.is_active[row] = uniform() < 0.2;
                    }
                    // No move (the reference itself), small and large moves.
                    let size = [0.0, 1e-9, 1e-5, 1e-2][step % 4];
                    for x in qp.x.iter_mut() {
                        *x += (uniform() - 0.5) * size;
                    }
                    let mut expected: Option<(usize, f64)> = None;
                    for row in m_e..rows {
                        let v = qp.row_value(row, &b);
                        if !qp.is_active[row]
                            && v < -VIOLATION * b[row].abs().max(1.0)
                            && expected.is_none_or(|(_, w)| v < w)
                        {
                            expected = Some((row, v));
                        }
                    }
                    let got = qp.most_violated(&a, &b, m_e);
                    assert_eq!(
                        got.map(|(row, v)| (row, v.to_bits())),
                        expected.map(|(row, v)| (row, v.to_bits())),
                        "density {density}, step {step}"
                    );
                    found += usize::from(got.is_some());
                }
            }
        }
        assert!(found > 100, "only {found} searches found a violated row");
    }

    /// A QP without rows (an unconstrained one) answers its unconstrained
    /// minimum `−P⁻¹q`, cold and warm, with no dense copy of its (empty)
    /// rows.
    #[test]
    fn a_qp_without_rows_answers_its_unconstrained_minimum() {
        let n = 3;
        let p = CscMatrix::new(n, n, vec![0, 1, 2, 3], vec![0, 1, 2], vec![2.0, 4.0, 1.0]);
        let a = CscMatrix::new(0, n, vec![0; n + 1], Vec::new(), Vec::new());
        let q = [1.0, -2.0, 0.5];
        for warm in [false, true] {
            let mut qp = DualActiveSet::new(n, 0);
            qp.set_warm_start(warm);
            for _ in 0..2 {
                qp.solve(&p, &q, &a, &[], 0).unwrap();
                assert!(!qp.dense_rows);
                for (x, want) in qp.x.iter().zip([-0.5, 0.5, -0.5]) {
                    assert!((x - want).abs() <= 1e-15, "{:?}", qp.x);
                }
            }
        }
    }
}
