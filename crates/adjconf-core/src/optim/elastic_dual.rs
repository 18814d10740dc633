//! The elastic ℓ1 QP solved exactly by the dual active-set method.
//!
//! The elastic QP of [`qp`](super::qp), over the step `d` and the slacks,
//! is the same as the piecewise-quadratic problem over `d` alone
//!
//! ```text
//! minimise  ½ dᵀGd + gᵀd + ρ Σ_E |s_r(d)| + ρ Σ_I max(0, −s_r(d))
//! subject to the bound rows  s_r(d) ≥ 0,       s_r(d) = b_r − A_r d,
//! ```
//!
//! (Clarabel's layout: `s_r = −c_E − J_E d` on the equality rows,
//! `c_I + J_I d` on the inequality rows). Its slacks have no curvature,
//! so the dual method (which needs `G` positive definite) cannot take the
//! elastic QP as it is. But once it is known on which **side** of zero
//! each softened row ends, the problem is a plain strictly convex QP in
//! the `n` step variables (7 in a planner step): a row on its satisfied side keeps
//! `s_r ≥ 0` as a constraint; a row on its violated side contributes the
//! linear term of its penalty, `ρ·(∓A_rᵀ)`, to the cost and the constraint
//! `s_r ≤ 0`. Every softened row gets a side (an equality too: `s_r ≥ 0`
//! with the penalty `−ρ s_r`, or `s_r ≤ 0` with `+ρ s_r`), so the dual
//! method sees inequalities only.
//!
//! With `μ_r ≥ 0` that QP's multiplier of row `r`, the elastic QP's
//! multiplier (Clarabel's `z_r`) is `μ_r` (inequality, satisfied side),
//! `ρ − μ_r` (inequality, violated side), `−ρ + μ_r` / `ρ − μ_r`
//! (equality, `s ≥ 0` / `s ≤ 0` side). The elastic QP's KKT conditions are
//! then exactly: the side QP's KKT conditions, and `μ_r ≤ ρ` on every
//! inequality, `μ_r ≤ 2ρ` on every equality (the slack multipliers
//! `ρ ∓ z_r` are nonnegative). A convex QP's KKT point is its optimum, so
//! an answer that passes is the elastic QP's solution — nothing is
//! approximated beyond the dual method's own rounding.
//!
//! The sides start where the rows are at `d = 0` (satisfied rows on the
//! satisfied side): `d = 0` is feasible for that side QP, since the bound
//! rows hold at every iterate. A row whose multiplier exceeds its cap
//! changes side (it is active, `s_r = 0`, so the current step stays
//! feasible) and the side QP is solved again; after `MAX_SIDE_CHANGES`
//! changes, or when the dual method gives no answer, the caller solves
//! the elastic QP with Clarabel.

use clarabel::algebra::CscMatrix;

use super::dual_active_set::DualActiveSet;

/// Side changes tried before the elastic QP is left to Clarabel.
const MAX_SIDE_CHANGES: usize = 20;

/// Relative slack of the multiplier caps `ρ` and `2ρ` (the dual method's
/// multipliers are exact to rounding of `ρ`-sized numbers).
const CAP_TOLERANCE: f64 = 1e-9;

/// Where the rows of the elastic layout are (see `qp.rs`).
pub(crate) struct ElasticRows {
    /// Equality rows `0..m_e`, inequality rows `m_e..m_e + m_i`.
    pub m_e: usize,
    /// Inequality rows.
    pub m_i: usize,
    /// First slack row of the equalities' `v`, `w`, and of the
    /// inequalities' `t`.
    pub v: usize,
    /// See [`Self::v`].
    pub w: usize,
    /// See [`Self::v`].
    pub t: usize,
    /// First bound row (the lower-bound rows, then the upper-bound rows,
    /// to the end).
    pub lower: usize,
    /// All rows of the elastic layout.
    pub total: usize,
}

/// The side QP's data and workspace, sized once for one elastic QP.
pub(crate) struct ElasticDual {
    n: usize,
    /// Softened rows (`m_e + m_i`), then the bound rows: the side QP's rows.
    soft: usize,
    m_e: usize,
    dual: DualActiveSet,
    /// The side QP's rows (CSC over the `n` step columns), and for each
    /// entry the index of its value in the elastic `A`.
    a: CscMatrix<f64>,
    source: Vec<usize>,
    /// The right-hand side as given, and signed by the sides.
    b: Vec<f64>,
    signed_b: Vec<f64>,
    q: Vec<f64>,
    /// Per softened row: `+1` on the satisfied side `s ≥ 0`, `−1` on the
    /// other.
    side: Vec<f64>,
    /// The step and the elastic QP's multipliers per elastic row
    /// (Clarabel's convention), after a successful [`Self::solve`].
    pub x: Vec<f64>,
    /// See [`Self::x`].
    pub z: Vec<f64>,
}

impl ElasticDual {
    /// Workspace for the elastic QP whose constraint matrix is `a` (its
    /// first `n` columns are the step's), with the rows laid out as `rows`.
    pub fn new(n: usize, a: &CscMatrix<f64>, rows: &ElasticRows) -> Self {
        let soft = rows.m_e + rows.m_i;
        let plain_row = |r: usize| {
            if r < soft {
                r
            } else {
                // lower- and upper-bound rows are contiguous after the slacks
                soft + (r - rows.lower)
            }
        };
        let side_rows = soft + (rows.total - rows.lower);
        let mut colptr = Vec::with_capacity(n + 1);
        let mut rowval = Vec::new();
        let mut source = Vec::new();
        colptr.push(0);
        for j in 0..n {
            for k in a.colptr[j]..a.colptr[j + 1] {
                rowval.push(plain_row(a.rowval[k]));
                source.push(k);
            }
            colptr.push(rowval.len());
        }
        let nnz = rowval.len();
        ElasticDual {
            n,
            soft,
            m_e: rows.m_e,
            dual: DualActiveSet::new(n, side_rows),
            a: CscMatrix::new(side_rows, n, colptr, rowval, vec![0.0; nnz]),
            source,
            b: vec![0.0; side_rows],
            signed_b: vec![0.0; side_rows],
            q: vec![0.0; n],
            side: vec![1.0; soft],
            x: vec![0.0; n],
            z: vec![0.0; rows.total],
        }
    }

    /// Solves the elastic QP with Hessian `p` (upper triangle, step block),
    /// cost `q` (the step's gradient, then `ρ` on every slack), matrix `a`
    /// and right-hand side `b` in the elastic layout `rows`. `true` when
    /// the exact solution is in [`Self::x`] / [`Self::z`].
    pub fn solve(
        &mut self,
        p: &CscMatrix<f64>,
        q: &[f64],
        a: &CscMatrix<f64>,
        b: &[f64],
        rows: &ElasticRows,
    ) -> bool {
        let n = self.n;
        if self.soft == 0 {
            return false;
        }
        let rho = q[n];
        for r in 0..self.soft {
            self.side[r] = if b[r] >= 0.0 { 1.0 } else { -1.0 };
            self.b[r] = b[r];
        }
        for (k, value) in b[rows.lower..].iter().enumerate() {
            self.b[self.soft + k] = *value;
        }
        for _ in 0..=MAX_SIDE_CHANGES {
            self.load_sides(q, a, rho);
            if self
                .dual
                .solve(p, &self.q, &self.a, &self.signed_b, 0)
                .is_err()
            {
                return false;
            }
            match self.worst_over_cap(rho) {
                Some(r) => self.side[r] = -self.side[r],
                None => {
                    self.store(rho, rows);
                    return true;
                }
            }
        }
        false
    }

    /// Writes the side QP's rows and right-hand side (signed by the
    /// sides) and its cost.
    fn load_sides(&mut self, q: &[f64], a: &CscMatrix<f64>, rho: f64) {
        let n = self.n;
        self.q.copy_from_slice(&q[..n]);
        for j in 0..n {
            for k in self.a.colptr[j]..self.a.colptr[j + 1] {
                let r = self.a.rowval[k];
                let value = a.nzval[self.source[k]];
                if r < self.soft {
                    let side = self.side[r];
                    self.a.nzval[k] = side * value;
                    // The penalty's linear term on the violated side of an
                    // inequality (+ρ·A_r) and on either side of an equality
                    // (−ρ·A_r for s ≥ 0, +ρ·A_r for s ≤ 0).
                    if side < 0.0 {
                        self.q[j] += rho * value;
                    } else if r < self.m_e {
                        self.q[j] -= rho * value;
                    }
                } else {
                    self.a.nzval[k] = value;
                }
            }
        }
        for r in 0..self.soft {
            self.signed_b[r] = self.side[r] * self.b[r];
        }
        self.signed_b[self.soft..].copy_from_slice(&self.b[self.soft..]);
    }

    /// The softened row whose multiplier exceeds its cap the most
    /// (relative to the cap), if any.
    fn worst_over_cap(&self, rho: f64) -> Option<usize> {
        let mut worst: Option<(usize, f64)> = None;
        for r in 0..self.soft {
            let cap = if r < self.m_e { 2.0 * rho } else { rho };
            let excess = self.dual.y[r] / cap - 1.0;
            if excess > CAP_TOLERANCE && worst.is_none_or(|(_, w)| excess > w) {
                worst = Some((r, excess));
            }
        }
        worst.map(|(r, _)| r)
    }

    /// The step and the elastic QP's multipliers, slack rows included.
    fn store(&mut self, rho: f64, rows: &ElasticRows) {
        self.x.copy_from_slice(&self.dual.x);
        self.z.fill(0.0);
        for r in 0..self.soft {
            let mu = self.dual.y[r];
            let z = match (r < self.m_e, self.side[r] > 0.0) {
                (false, true) => mu,
                (false, false) => rho - mu,
                (true, true) => mu - rho,
                (true, false) => rho - mu,
            };
            self.z[r] = z;
            if r < self.m_e {
                self.z[rows.v + r] = rho - z;
                self.z[rows.w + r] = rho + z;
            } else {
                self.z[rows.t + r - self.m_e] = rho - z;
            }
        }
        for k in 0..rows.total - rows.lower {
            self.z[rows.lower + k] = self.dual.y[self.soft + k];
        }
    }
}
