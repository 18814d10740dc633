//! A verified guess of the QP's active set, tried before Clarabel.
//!
//! Near a solution the active set of consecutive SQP subproblems rarely
//! changes. Given the working set `W` of the last QP (its equality rows and
//! the inequality rows that were active), the QP
//!
//! ```text
//! minimise ½ dᵀPd + qᵀd   subject to   A_E d = b_E,   A_I d ≤ b_I
//! ```
//!
//! (Clarabel's form, `P` positive semidefinite) is solved with the rows of
//! `W` as equalities, by one dense KKT system
//!
//! ```text
//! [ P    A_Wᵀ ] [ d   ]   [ −q  ]
//! [ A_W  0    ] [ y_W ] = [ b_W ]
//! ```
//!
//! and the answer is **checked**: every inequality outside `W` must hold and
//! every multiplier of an inequality in `W` must be nonnegative. Those are
//! the KKT conditions of the convex QP, which are sufficient for its global
//! optimum, so a checked answer *is* the QP's solution — nothing is
//! approximated. When the check fails, a few one-row changes of `W` are
//! tried (add the most violated row, else drop the most negative
//! multiplier); when they fail too, or the KKT matrix is singular (more
//! active rows than variables, dependent rows), the caller solves the QP
//! with Clarabel and records its active set for next time.
//!
//! Why: an interior-point QP costs ~10 iterations whatever the starting
//! point (Clarabel has no warm start), which dominated small SQP solves;
//! the checked guess costs one factorisation of a matrix of size at most
//! `2n`. Measured in BENCHMARKS.md (SQP section).

use nalgebra::DMatrix;

/// Largest number of variables for which the guess is tried: beyond it the
/// dense factorisation is no longer cheaper than Clarabel's sparse one.
const MAX_VARIABLES: usize = 200;

/// Working-set changes tried after the first guess fails its check.
const MAX_CHANGES: usize = 4;

/// Relative tolerance of the primal and dual checks. Clarabel itself is
/// asked for 1e-10 (see `qp.rs`); the direct solve is exact to round-off.
const TOLERANCE: f64 = 1e-9;

/// The dense copy of one QP, the working set and the KKT workspace.
pub(crate) struct WorkingSet {
    n: usize,
    m_eq: usize,
    /// `P`, full (both triangles).
    p: DMatrix<f64>,
    /// `A`, one row per constraint.
    a: DMatrix<f64>,
    q: Vec<f64>,
    b: Vec<f64>,
    /// Per inequality row (`0..rows − m_eq`): in the working set.
    active: Vec<bool>,
    /// `false` until a first active set has been recorded.
    known: bool,
    /// Rows of the current KKT system, equality rows first.
    list: Vec<usize>,
    /// KKT matrix, row-major, `(n + |W|)²` used of `(2n)²`.
    kkt: Vec<f64>,
    rhs: Vec<f64>,
    /// The solution in Clarabel's convention: step `x` and duals `z` per row.
    pub x: Vec<f64>,
    pub z: Vec<f64>,
}

impl WorkingSet {
    /// Workspace for `n` variables, `m_eq` equality rows and `rows` rows in all.
    pub fn new(n: usize, m_eq: usize, rows: usize) -> Self {
        let dim = 2 * n;
        WorkingSet {
            n,
            m_eq,
            p: DMatrix::zeros(n, n),
            a: DMatrix::zeros(rows, n),
            q: vec![0.0; n],
            b: vec![0.0; rows],
            active: vec![false; rows - m_eq],
            known: false,
            list: Vec::with_capacity(dim),
            kkt: vec![0.0; dim * dim],
            rhs: vec![0.0; dim],
            x: vec![0.0; n],
            z: vec![0.0; rows],
        }
    }

    /// Whether the problem is small enough for the guess to pay.
    pub fn applicable(&self) -> bool {
        self.n <= MAX_VARIABLES
    }

    /// Mutable access to the dense data, to be filled before [`Self::solve`]:
    /// `P` (full), `q`, `A` and `b`.
    pub fn data_mut(&mut self) -> (&mut DMatrix<f64>, &mut [f64], &mut DMatrix<f64>, &mut [f64]) {
        (&mut self.p, &mut self.q, &mut self.a, &mut self.b)
    }

    /// Records the active set of a solution found elsewhere (Clarabel's
    /// `x`, `z`): an inequality is active when its dual exceeds its slack,
    /// the interior-point method's own complementarity split.
    pub fn record(&mut self, x: &[f64], z: &[f64]) {
        for (k, active) in self.active.iter_mut().enumerate() {
            let i = self.m_eq + k;
            let slack = self.b[i] - row_dot(&self.a, i, x);
            *active = z[i] > slack;
        }
        self.known = true;
    }

    /// Tries the recorded working set (or, before any record, the rows
    /// active or violated at `d = 0`) and its few one-row changes. `true`
    /// when a checked solution is in [`Self::x`] / [`Self::z`].
    pub fn solve(&mut self) -> bool {
        if !self.applicable() {
            return false;
        }
        if !self.known {
            for (k, active) in self.active.iter_mut().enumerate() {
                *active = self.b[self.m_eq + k] <= 0.0;
            }
        }
        let scale_q = 1.0 + self.q.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for _ in 0..=MAX_CHANGES {
            if !self.solve_kkt() {
                return false;
            }
            // The most violated row outside W, and the most negative
            // multiplier inside.
            let mut worst_primal: Option<(usize, f64)> = None;
            let mut worst_dual: Option<(usize, f64)> = None;
            for k in 0..self.active.len() {
                let i = self.m_eq + k;
                if self.active[k] {
                    let y = self.z[i];
                    if y < -TOLERANCE * scale_q && worst_dual.is_none_or(|(_, w)| y < w) {
                        worst_dual = Some((k, y));
                    }
                } else {
                    let excess = row_dot(&self.a, i, &self.x) - self.b[i];
                    if excess > TOLERANCE * (1.0 + self.b[i].abs())
                        && worst_primal.is_none_or(|(_, w)| excess > w)
                    {
                        worst_primal = Some((k, excess));
                    }
                }
            }
            match (worst_primal, worst_dual) {
                (None, None) => {
                    for k in 0..self.active.len() {
                        let i = self.m_eq + k;
                        self.z[i] = if self.active[k] {
                            self.z[i].max(0.0)
                        } else {
                            0.0
                        };
                    }
                    self.known = true;
                    return true;
                }
                (Some((k, _)), _) => self.active[k] = true,
                (None, Some((k, _))) => self.active[k] = false,
            }
        }
        false
    }

    /// Solves the KKT system of the working set by Gaussian elimination with
    /// partial pivoting; `false` if it has more rows than variables or is
    /// numerically singular.
    fn solve_kkt(&mut self) -> bool {
        let n = self.n;
        self.list.clear();
        self.list.extend(0..self.m_eq);
        for (k, &active) in self.active.iter().enumerate() {
            if active {
                self.list.push(self.m_eq + k);
            }
        }
        if self.list.len() > n {
            return false;
        }
        let dim = n + self.list.len();
        let kkt = &mut self.kkt[..dim * dim];
        kkt.fill(0.0);
        let mut scale = 0.0f64;
        for r in 0..n {
            for c in 0..n {
                kkt[r * dim + c] = self.p[(r, c)];
                scale = scale.max(self.p[(r, c)].abs());
            }
        }
        for (w, &i) in self.list.iter().enumerate() {
            for c in 0..n {
                let v = self.a[(i, c)];
                kkt[(n + w) * dim + c] = v;
                kkt[c * dim + n + w] = v;
                scale = scale.max(v.abs());
            }
        }
        let rhs = &mut self.rhs[..dim];
        for r in 0..n {
            rhs[r] = -self.q[r];
        }
        for (w, &i) in self.list.iter().enumerate() {
            rhs[n + w] = self.b[i];
        }
        if !gauss_solve(kkt, rhs, dim, 1e-13 * scale.max(f64::MIN_POSITIVE)) {
            return false;
        }
        if rhs.iter().any(|v| !v.is_finite()) {
            return false;
        }
        self.x.copy_from_slice(&rhs[..n]);
        self.z.fill(0.0);
        for (w, &i) in self.list.iter().enumerate() {
            self.z[i] = rhs[n + w];
        }
        true
    }
}

/// `A[i, :] · x`.
fn row_dot(a: &DMatrix<f64>, i: usize, x: &[f64]) -> f64 {
    x.iter().enumerate().map(|(j, v)| a[(i, j)] * v).sum()
}

/// Solves `M v = rhs` in place (`M` row-major `dim × dim`, overwritten);
/// `false` when a pivot falls below `tiny`.
fn gauss_solve(m: &mut [f64], rhs: &mut [f64], dim: usize, tiny: f64) -> bool {
    for col in 0..dim {
        let (pivot_row, pivot) =
            (col..dim)
                .map(|r| (r, m[r * dim + col].abs()))
                .fold(
                    (col, -1.0),
                    |best, cur| if cur.1 > best.1 { cur } else { best },
                );
        if pivot <= tiny {
            return false;
        }
        if pivot_row != col {
            for c in 0..dim {
                m.swap(col * dim + c, pivot_row * dim + c);
            }
            rhs.swap(col, pivot_row);
        }
        let inv = 1.0 / m[col * dim + col];
        for r in (col + 1)..dim {
            let factor = m[r * dim + col] * inv;
            if factor != 0.0 {
                for c in col..dim {
                    m[r * dim + c] -= factor * m[col * dim + c];
                }
                rhs[r] -= factor * rhs[col];
            }
        }
    }
    for col in (0..dim).rev() {
        let mut v = rhs[col];
        for c in (col + 1)..dim {
            v -= m[col * dim + c] * rhs[c];
        }
        rhs[col] = v / m[col * dim + col];
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    /// min ½‖d‖² − d₀ − d₁ s.t. d₀ + d₁ ≤ 1, d₀ ≤ 0.2: both rows are
    /// active at the solution (worked out by hand in the first test).
    fn toy() -> WorkingSet {
        let mut ws = WorkingSet::new(2, 0, 2);
        let (p, q, a, b) = ws.data_mut();
        p.fill_with_identity();
        q.copy_from_slice(&[-1.0, -1.0]);
        a.copy_from_slice(&[1.0, 1.0, 1.0, 0.0]); // column-major: rows (1,1), (1,0)
        b.copy_from_slice(&[1.0, 0.2]);
        ws
    }

    #[test]
    fn finds_and_checks_the_active_set() {
        let mut ws = toy();
        assert!(ws.solve());
        // KKT by hand: d = (0.2, 0.8); P d + q + Aᵀ y = 0 gives
        // y₁ = 1 − 0.8 = 0.2 (row 1), y₂ = 1 − 0.2 − y₁ = 0.6 (row 2).
        assert!((ws.x[0] - 0.2).abs() < 1e-14 && (ws.x[1] - 0.8).abs() < 1e-14);
        assert!((ws.z[0] - 0.2).abs() < 1e-14 && (ws.z[1] - 0.6).abs() < 1e-14);
    }

    #[test]
    fn a_wrong_record_is_repaired_or_refused_never_accepted() {
        let mut ws = toy();
        // Claim only row 2 active: the answer (0.2, 1) violates row 1, which
        // the check adds.
        ws.record(&[0.0, 0.0], &[0.0, 1.0]);
        ws.active = vec![false, true];
        assert!(ws.solve());
        assert!((ws.x[0] - 0.2).abs() < 1e-14 && (ws.x[1] - 0.8).abs() < 1e-14);
    }

    #[test]
    fn more_active_rows_than_variables_is_refused() {
        let mut ws = WorkingSet::new(1, 0, 2);
        let (p, q, a, b) = ws.data_mut();
        p[(0, 0)] = 1.0;
        q[0] = 0.0;
        a.copy_from_slice(&[1.0, -1.0]);
        b.copy_from_slice(&[0.0, 0.0]);
        ws.known = true;
        ws.active = vec![true, true];
        assert!(!ws.solve());
    }
}
