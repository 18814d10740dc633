//! The model Hessian `B ≈ ∇²ₓₓL` of the QP: damped BFGS, or the user's
//! Hessian made positive definite.

use nalgebra::{DMatrix, DVector, SymmetricEigen};

/// Damped BFGS (Powell 1978) on the Hessian of the Lagrangian, with its
/// buffers so that an update allocates nothing.
pub(crate) struct DampedBfgs {
    bs: DVector<f64>,
    r: DVector<f64>,
    scaled: bool,
}

impl DampedBfgs {
    pub fn new(n: usize) -> Self {
        DampedBfgs {
            bs: DVector::zeros(n),
            r: DVector::zeros(n),
            scaled: false,
        }
    }

    /// Updates `b` with the step `s = x_{k+1} − x_k` and
    /// `y = ∇L(x_{k+1}, λ_{k+1}) − ∇L(x_k, λ_{k+1})`; returns whether it did.
    ///
    /// The Lagrangian's curvature along `s` may be negative, which plain BFGS
    /// cannot represent; Powell's damping replaces `y` by
    /// `r = θ y + (1 − θ) B s` with `θ` chosen so that `sᵀr ≥ 0.2 sᵀBs`,
    /// which keeps `B` positive definite.
    pub fn update(&mut self, b: &mut DMatrix<f64>, s: &DVector<f64>, y: &DVector<f64>) -> bool {
        let s_norm = s.amax();
        if s_norm <= 1e-14 || !s_norm.is_finite() {
            return false;
        }
        let sy = s.dot(y);
        if !self.scaled {
            // Shanno–Phua: size B₀ = (yᵀy / sᵀy) I to the curvature seen on the
            // first step, before the first update.
            self.scaled = true;
            let yy = y.dot(y);
            if sy > 1e-12 * yy.sqrt() * s.norm() && yy > 0.0 {
                b.fill_with_identity();
                *b *= yy / sy;
            }
        }
        b.mul_to(s, &mut self.bs);
        let sbs = s.dot(&self.bs);
        if sbs <= 1e-300 || !sbs.is_finite() {
            return false;
        }
        let theta = if sy >= 0.2 * sbs {
            1.0
        } else {
            0.8 * sbs / (sbs - sy)
        };
        self.r.copy_from(y);
        self.r *= theta;
        self.r.axpy(1.0 - theta, &self.bs, 1.0);
        let sr = s.dot(&self.r);
        if sr <= 1e-300 || !sr.is_finite() {
            return false;
        }
        b.ger(-1.0 / sbs, &self.bs, &self.bs, 1.0);
        b.ger(1.0 / sr, &self.r, &self.r, 1.0);
        // keep B exactly symmetric against round-off
        let n = b.nrows();
        for i in 0..n {
            for j in (i + 1)..n {
                let m = 0.5 * (b[(i, j)] + b[(j, i)]);
                b[(i, j)] = m;
                b[(j, i)] = m;
            }
        }
        true
    }
}

/// Makes a user Hessian usable as the QP's `P`: symmetrises it and, when its
/// smallest eigenvalue is below `δ = 1e-8 · max(1, ‖H‖)`, shifts the whole
/// spectrum up to `δ` (Clarabel needs a convex QP; an indefinite exact
/// Hessian away from the solution would make it non-convex). A positive
/// semidefinite Hessian with a well-separated smallest eigenvalue is left
/// untouched, so a QP given its exact `P` stays that QP.
pub(crate) fn convexify(h: &mut DMatrix<f64>) {
    let n = h.nrows();
    for i in 0..n {
        for j in (i + 1)..n {
            let m = 0.5 * (h[(i, j)] + h[(j, i)]);
            h[(i, j)] = m;
            h[(j, i)] = m;
        }
    }
    if n == 0 {
        return;
    }
    let scale = h.amax().max(1.0);
    let min_eig = SymmetricEigen::new(h.clone()).eigenvalues.min();
    let delta = 1e-8 * scale;
    if min_eig < delta {
        for i in 0..n {
            h[(i, i)] += delta - min_eig;
        }
    }
}

/// Rows `Aᵀ A` that [`correct_inertia`] may add: the constraints whose
/// linearisation the QP is expected to hold as equalities.
pub(crate) struct ActiveRows<'a> {
    /// Jacobian of the equalities (every row is used).
    pub jac_eq: &'a DMatrix<f64>,
    /// Jacobian of the inequalities.
    pub jac_ineq: &'a DMatrix<f64>,
    /// `c_I(x)`: an inequality counts when it is (nearly) active.
    pub c_ineq: &'a [f64],
    /// Its multipliers: a positive one also marks it active.
    pub lambda_ineq: &'a [f64],
    /// The point and its bounds (a bound counts when `x` is on it).
    pub x: &'a [f64],
    /// Lower bounds.
    pub lo: &'a [f64],
    /// Upper bounds.
    pub hi: &'a [f64],
}

/// Makes a user Hessian positive definite while changing it as little as
/// the constraints allow (see
/// [`HessianCorrection::InertiaCorrecting`](super::HessianCorrection)).
///
/// A step that satisfies the linearised active constraints `A d = −c` sees
/// `½ dᵀ(H + σAᵀA)d = ½ dᵀHd + const`, so adding `σAᵀA` leaves the QP's
/// answer unchanged whenever the active set is right, and by Debreu's lemma
/// it makes `H` positive definite for some `σ` exactly when `H` is positive
/// definite on the null space of `A` (the second-order condition). When no
/// `σ` up to `1e8 · ‖H‖` works the reduced Hessian is indefinite and the
/// negative eigenvalues are reflected instead.
pub(crate) fn correct_inertia(h: &mut DMatrix<f64>, rows: &ActiveRows) {
    let n = h.nrows();
    if n == 0 {
        return;
    }
    for i in 0..n {
        for j in (i + 1)..n {
            let m = 0.5 * (h[(i, j)] + h[(j, i)]);
            h[(i, j)] = m;
            h[(j, i)] = m;
        }
    }
    // Positive definite, however small its eigenvalues, is left alone: a
    // badly scaled problem (HS054: curvatures from 300 down to 3e-18) needs
    // its tiny ones; flooring them at 1e-8 would shorten those steps by
    // orders of magnitude.
    if h.clone().cholesky().is_some() {
        return;
    }
    let scale = h.amax().max(1.0);
    let eig = SymmetricEigen::new(h.clone());
    // M = Σ aaᵀ over the active rows, each row normalised to unit length so
    // that σ is in the units of H.
    let mut m = DMatrix::<f64>::zeros(n, n);
    let mut add_row = |a: &[f64]| {
        let norm = a.iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm > 0.0 && norm.is_finite() {
            for i in 0..n {
                for j in 0..n {
                    m[(i, j)] += a[i] * a[j] / (norm * norm);
                }
            }
        }
    };
    let mut row = vec![0.0; n];
    for i in 0..rows.jac_eq.nrows() {
        for (j, r) in row.iter_mut().enumerate() {
            *r = rows.jac_eq[(i, j)];
        }
        add_row(&row);
    }
    for i in 0..rows.jac_ineq.nrows() {
        let active =
            rows.c_ineq[i] <= 1e-6 * (1.0 + rows.c_ineq[i].abs()) || rows.lambda_ineq[i] > 0.0;
        if active {
            for (j, r) in row.iter_mut().enumerate() {
                *r = rows.jac_ineq[(i, j)];
            }
            add_row(&row);
        }
    }
    for j in 0..n {
        let tol = 1e-8 * (1.0 + rows.x[j].abs());
        if rows.x[j] - rows.lo[j] <= tol || rows.hi[j] - rows.x[j] <= tol {
            row.fill(0.0);
            row[j] = 1.0;
            add_row(&row);
        }
    }
    if m.amax() > 0.0 {
        let mut sigma = 1e-2 * scale;
        while sigma <= 1e8 * scale {
            let trial = &*h + &m * sigma;
            if trial.clone().cholesky().is_some() {
                *h = trial;
                return;
            }
            sigma *= 10.0;
        }
    }
    // Reflect: |λ| keeps the scale of each direction; only (near) zeros get
    // the floor.
    let mut values = eig.eigenvalues.clone();
    let floor = 1e-8 * values.amax().max(f64::MIN_POSITIVE);
    for v in values.iter_mut() {
        *v = v.abs().max(floor);
    }
    *h = &eig.eigenvectors * DMatrix::from_diagonal(&values) * eig.eigenvectors.transpose();
}

/// A direction `d` (unit length) along which the Hessian `h` of the
/// Lagrangian curves downwards, `dᵀ h d = κ < 0`, among the directions that
/// keep the `strong` rows' linearisation fixed (`a d = 0`: equalities and
/// active constraints with positive multipliers) and the `weak` rows'
/// satisfied (`w d ≥ 0`: active constraints whose multiplier is zero, each
/// row written so that `≥ 0` is feasible). `None` when the reduced Hessian
/// has no eigenvalue below `−tol` — the second-order necessary condition
/// holds — or when no such direction respects the weak rows.
///
/// The most negative eigenvector of `Zᵀ h Z` (`Z` an orthonormal basis of
/// the strong rows' null space) is taken with the sign the weak rows
/// allow; when its components disagree with them in both signs, the weak
/// rows it would violate are fixed as strong ones and the search repeats
/// on the smaller space.
pub(crate) fn negative_curvature(
    h: &DMatrix<f64>,
    strong: &[DVector<f64>],
    weak: &[DVector<f64>],
    tol: f64,
) -> Option<(DVector<f64>, f64)> {
    let n = h.nrows();
    let mut fixed: Vec<DVector<f64>> = strong
        .iter()
        .filter_map(|a| {
            let norm = a.norm();
            (norm > 0.0 && norm.is_finite()).then(|| a / norm)
        })
        .collect();
    let mut open: Vec<DVector<f64>> = weak.to_vec();
    loop {
        // Null space of the fixed rows: eigenvectors of Σ aaᵀ with eigenvalue ≈ 0.
        let mut m = DMatrix::<f64>::zeros(n, n);
        for a in &fixed {
            m.ger(1.0, a, a, 1.0);
        }
        let basis = SymmetricEigen::new(m);
        let null: Vec<usize> = (0..n)
            .filter(|&i| basis.eigenvalues[i] <= 1e-10 * (fixed.len() as f64).max(1.0))
            .collect();
        if null.is_empty() {
            return None;
        }
        let z = basis.eigenvectors.select_columns(&null);
        let reduced = z.transpose() * h * &z;
        let eig = SymmetricEigen::new(reduced);
        let (k, kappa) = eig
            .eigenvalues
            .iter()
            .copied()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(&b.1))?;
        if kappa >= -tol || !kappa.is_finite() {
            return None;
        }
        let mut d = &z * eig.eigenvectors.column(k);
        let slack = 1e-12;
        let fits = |d: &DVector<f64>| open.iter().all(|w| w.dot(d) >= -slack * w.norm());
        if fits(&d) {
            return Some((d, kappa));
        }
        d.neg_mut();
        if fits(&d) {
            return Some((d, kappa));
        }
        // Neither sign fits: take the sign that the most violated weak row
        // prefers and fix the rows that sign still violates.
        let worst = open
            .iter()
            .map(|w| w.dot(&d) / w.norm().max(f64::MIN_POSITIVE))
            .fold(0.0f64, |m, v| if v.abs() > m.abs() { v } else { m });
        if worst < 0.0 {
            d.neg_mut();
        }
        let (violated, kept): (Vec<_>, Vec<_>) = open
            .into_iter()
            .partition(|w| w.dot(&d) < -slack * w.norm());
        open = kept;
        fixed.extend(violated.into_iter().filter_map(|w| {
            let norm = w.norm();
            (norm > 0.0).then(|| w / norm)
        }));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows<'a>(
        jac_eq: &'a DMatrix<f64>,
        empty: &'a DMatrix<f64>,
        x: &'a [f64],
        lo: &'a [f64],
        hi: &'a [f64],
    ) -> ActiveRows<'a> {
        ActiveRows {
            jac_eq,
            jac_ineq: empty,
            c_ineq: &[],
            lambda_ineq: &[],
            x,
            lo,
            hi,
        }
    }

    #[test]
    fn negative_curvature_across_an_equality_is_removed_along_its_normal_only() {
        // H = diag(1, −1); the equality x₁ = const fixes the second direction,
        // so the reduced Hessian (1) is positive and H may only change along e₂.
        let mut h = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        let a = DMatrix::from_row_slice(1, 2, &[0.0, 3.0]);
        let empty = DMatrix::zeros(0, 2);
        let inf = [f64::NEG_INFINITY; 2];
        let sup = [f64::INFINITY; 2];
        correct_inertia(&mut h, &rows(&a, &empty, &[0.0, 0.0], &inf, &sup));
        assert_eq!(h[(0, 0)], 1.0);
        assert_eq!(h[(0, 1)], 0.0);
        assert!(h[(1, 1)] > 0.0);
    }

    #[test]
    fn an_indefinite_reduced_hessian_has_its_eigenvalues_reflected() {
        let mut h = DMatrix::from_row_slice(2, 2, &[-2.0, 0.0, 0.0, 1.0]);
        let a = DMatrix::from_row_slice(1, 2, &[0.0, 1.0]);
        let empty = DMatrix::zeros(0, 2);
        let inf = [f64::NEG_INFINITY; 2];
        let sup = [f64::INFINITY; 2];
        correct_inertia(&mut h, &rows(&a, &empty, &[0.0, 0.0], &inf, &sup));
        let expected = DMatrix::from_row_slice(2, 2, &[2.0, 0.0, 0.0, 1.0]);
        assert!((h - expected).amax() < 1e-12);
    }

    #[test]
    fn a_saddle_on_a_weakly_active_bound_is_found_in_the_feasible_sign() {
        // H = diag(1, −1, 2); the first variable is fixed by a strong row, the
        // second sits on a lower bound with zero multiplier (weak row e₂).
        let h = DMatrix::from_diagonal(&DVector::from_vec(vec![1.0, -1.0, 2.0]));
        let strong = [DVector::from_vec(vec![3.0, 0.0, 0.0])];
        let weak = [DVector::from_vec(vec![0.0, 1.0, 0.0])];
        let (d, kappa) = negative_curvature(&h, &strong, &weak, 1e-8).unwrap();
        assert!((kappa + 1.0).abs() < 1e-12);
        assert!((d[1] - 1.0).abs() < 1e-12 && d[0].abs() < 1e-12 && d[2].abs() < 1e-12);
        // The same bound as an upper one: the direction flips.
        let weak = [DVector::from_vec(vec![0.0, -1.0, 0.0])];
        let (d, _) = negative_curvature(&h, &strong, &weak, 1e-8).unwrap();
        assert!((d[1] + 1.0).abs() < 1e-12);
    }

    #[test]
    fn no_direction_when_the_reduced_hessian_is_positive_or_the_weak_rows_forbid_it() {
        // Negative curvature only across the strong row: none left.
        let h = DMatrix::from_diagonal(&DVector::from_vec(vec![-1.0, 1.0]));
        let strong = [DVector::from_vec(vec![1.0, 0.0])];
        assert!(negative_curvature(&h, &strong, &[], 1e-8).is_none());
        // A variable fixed between two weak rows (both bounds) cannot move.
        let h = DMatrix::from_diagonal(&DVector::from_vec(vec![-1.0, 1.0]));
        let weak = [
            DVector::from_vec(vec![1.0, 0.0]),
            DVector::from_vec(vec![-1.0, 0.0]),
        ];
        assert!(negative_curvature(&h, &[], &weak, 1e-8).is_none());
    }

    #[test]
    fn a_positive_definite_hessian_is_left_alone() {
        let mut h = DMatrix::from_row_slice(2, 2, &[2.0, 1.0, 1.0, 2.0]);
        let before = h.clone();
        let empty_eq = DMatrix::zeros(0, 2);
        let empty = DMatrix::zeros(0, 2);
        let inf = [f64::NEG_INFINITY; 2];
        let sup = [f64::INFINITY; 2];
        correct_inertia(&mut h, &rows(&empty_eq, &empty, &[0.0, 0.0], &inf, &sup));
        assert_eq!(h, before);
    }
}
