//! Measures of a point: ℓ1 constraint violation and the scaled KKT residuals.

use nalgebra::DMatrix;

use super::result::ConstraintRef;

/// The structural nonzeros of a problem's constraint Jacobians
/// ([`Problem::jacobian_sparsity`](super::Problem::jacobian_sparsity)),
/// by column and by row, so that the products with `J_E` and `J_I` read
/// only those entries. Each sum runs over the same entries in the same
/// order as the dense one, only without the structural zeros, whose
/// products `0·v` leave a sum's value unchanged: the results are the
/// dense ones (up to the sign of an exact zero).
pub(crate) struct Pattern {
    eq_by_column: Vec<Vec<usize>>,
    ineq_by_column: Vec<Vec<usize>>,
    eq_by_row: Vec<Vec<usize>>,
    ineq_by_row: Vec<Vec<usize>>,
}

impl Pattern {
    /// From the stacked rows of each column (`[J_E; J_I]`, increasing).
    pub fn new(columns: &[Vec<usize>], m_e: usize, m_i: usize) -> Self {
        let mut pattern = Pattern {
            eq_by_column: vec![Vec::new(); columns.len()],
            ineq_by_column: vec![Vec::new(); columns.len()],
            eq_by_row: vec![Vec::new(); m_e],
            ineq_by_row: vec![Vec::new(); m_i],
        };
        for (j, rows) in columns.iter().enumerate() {
            for &r in rows {
                if r < m_e {
                    pattern.eq_by_column[j].push(r);
                    pattern.eq_by_row[r].push(j);
                } else {
                    pattern.ineq_by_column[j].push(r - m_e);
                    pattern.ineq_by_row[r - m_e].push(j);
                }
            }
        }
        pattern
    }
}

/// `J_i·d` for row `i` of `jac` (`by_row`: the pattern's rows of that
/// Jacobian, or `None` for every column).
pub(crate) fn row_times(
    jac: &DMatrix<f64>,
    by_row: Option<&[Vec<usize>]>,
    i: usize,
    d: &[f64],
) -> f64 {
    match by_row {
        Some(rows) => rows[i].iter().map(|&j| jac[(i, j)] * d[j]).sum(),
        None => (0..d.len()).map(|j| jac[(i, j)] * d[j]).sum(),
    }
}

/// `J_i·d` for every row `i` of `jac` into `out` (resized to the rows):
/// [`row_times`] row by row with a pattern; without one, by columns. Each
/// row's sum then takes the same terms in the same order from the same
/// start (`Sum` for `f64` starts at −0), so it is `row_times`'s to the
/// bit, while the loop runs along whole columns instead of strided rows
/// (a planner step's Jacobians have a few columns and hundreds of rows).
pub(crate) fn row_products(
    jac: &DMatrix<f64>,
    by_row: Option<&[Vec<usize>]>,
    d: &[f64],
    out: &mut Vec<f64>,
) {
    let rows = jac.nrows();
    out.clear();
    if let Some(by_row) = by_row {
        out.extend((0..rows).map(|i| row_times(jac, Some(by_row), i, d)));
        return;
    }
    out.resize(rows, -0.0);
    if rows == 0 {
        return;
    }
    for (column, &dj) in jac.as_slice().chunks_exact(rows).zip(d) {
        for (sum, &v) in out.iter_mut().zip(column) {
            *sum += v * dj;
        }
    }
}

impl Pattern {
    /// The rows of `J_E` (`equalities`) or `J_I`.
    pub fn by_row(&self, equalities: bool) -> &[Vec<usize>] {
        if equalities {
            &self.eq_by_row
        } else {
            &self.ineq_by_row
        }
    }
}

/// `h(x) = Σ |c_E,i| + Σ max(0, −c_I,j)`: the ℓ1 violation the merit
/// function penalises (bounds are never violated: iterates stay inside them).
pub(crate) fn l1_violation(c_eq: &[f64], c_ineq: &[f64]) -> f64 {
    c_eq.iter().map(|c| c.abs()).sum::<f64>() + c_ineq.iter().map(|c| (-c).max(0.0)).sum::<f64>()
}

/// The ℓ1 violation of the linearised constraints `c + J d`; `products`
/// is scratch for the rows' `J_i·d` ([`row_products`]).
pub(crate) fn linearised_violation(
    c_eq: &[f64],
    jac_eq: &DMatrix<f64>,
    c_ineq: &[f64],
    jac_ineq: &DMatrix<f64>,
    d: &[f64],
    pattern: Option<&Pattern>,
    products: &mut Vec<f64>,
) -> f64 {
    let (eq_rows, ineq_rows) = (
        pattern.map(|p| p.by_row(true)),
        pattern.map(|p| p.by_row(false)),
    );
    row_products(jac_eq, eq_rows, d, products);
    let eq: f64 = (0..c_eq.len()).map(|i| (c_eq[i] + products[i]).abs()).sum();
    row_products(jac_ineq, ineq_rows, d, products);
    let ineq: f64 = (0..c_ineq.len())
        .map(|i| (-(c_ineq[i] + products[i])).max(0.0))
        .sum();
    eq + ineq
}

/// Largest violation of an equality, inequality or bound (absolute).
pub(crate) fn max_violation(
    c_eq: &[f64],
    c_ineq: &[f64],
    x: &[f64],
    lo: &[f64],
    hi: &[f64],
) -> f64 {
    let mut v = 0.0f64;
    for c in c_eq {
        v = v.max(c.abs());
    }
    for c in c_ineq {
        v = v.max(-c);
    }
    for j in 0..x.len() {
        v = v.max(lo[j] - x[j]).max(x[j] - hi[j]);
    }
    v
}

/// Every violated constraint (violation above `tol`), largest first, at most `limit`.
pub(crate) fn worst_violations(
    c_eq: &[f64],
    c_ineq: &[f64],
    x: &[f64],
    lo: &[f64],
    hi: &[f64],
    tol: f64,
    limit: usize,
) -> Vec<(ConstraintRef, f64)> {
    let mut all: Vec<(ConstraintRef, f64)> = Vec::new();
    all.extend(
        c_eq.iter()
            .enumerate()
            .map(|(i, c)| (ConstraintRef::Equality(i), c.abs())),
    );
    all.extend(
        c_ineq
            .iter()
            .enumerate()
            .map(|(i, c)| (ConstraintRef::Inequality(i), -c)),
    );
    for j in 0..x.len() {
        all.push((ConstraintRef::LowerBound(j), lo[j] - x[j]));
        all.push((ConstraintRef::UpperBound(j), x[j] - hi[j]));
    }
    all.retain(|(_, v)| *v > tol);
    all.sort_by(|a, b| b.1.total_cmp(&a.1));
    all.truncate(limit);
    all
}

/// The scaled KKT residuals of a point and multiplier estimate.
#[derive(Debug, Clone, Copy)]
pub(crate) struct KktResiduals {
    /// `‖∇f − J_Eᵀλ_E − J_Iᵀλ_I − μ‖∞ / s_d`.
    pub stationarity: f64,
    /// Largest constraint violation.
    pub primal: f64,
    /// `max(|λ_I,j c_I,j|, |μ_j| · distance to its bound) / s_d`.
    pub complementarity: f64,
    /// The dual scaling `s_d ≥ 1` the residuals were divided by.
    pub dual_scaling: f64,
}

/// Dennis and Schnabel's relative gradient of the Lagrangian,
/// `max_j |∇L_j − μ_j| · max(1, |x_j|) / max(1, |f|) / s_d`: invariant to the
/// units of `f` and of each `x_j` far from zero. `grad_lagrangian` is the
/// `∇f − J_Eᵀλ_E − J_Iᵀλ_I` that [`residuals`] wrote.
pub(crate) fn relative_stationarity(
    grad_lagrangian: &[f64],
    mu: &[f64],
    x: &[f64],
    f: f64,
    dual_scaling: f64,
) -> f64 {
    let mut worst = 0.0f64;
    for j in 0..x.len() {
        worst = worst.max((grad_lagrangian[j] - mu[j]).abs() * x[j].abs().max(1.0));
    }
    worst / f.abs().max(1.0) / dual_scaling
}

/// Computes the KKT residuals. `s_d = max(1, mean |multiplier| / 100)` (the
/// dual scaling of IPOPT) keeps large but legitimate multipliers from making
/// the tolerances unreachable. `grad_lagrangian` receives `∇_x L`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn residuals(
    grad: &[f64],
    jac_eq: &DMatrix<f64>,
    jac_ineq: &DMatrix<f64>,
    c_eq: &[f64],
    c_ineq: &[f64],
    x: &[f64],
    lo: &[f64],
    hi: &[f64],
    lambda_eq: &[f64],
    lambda_ineq: &[f64],
    mu: &[f64],
    grad_lagrangian: &mut [f64],
    pattern: Option<&Pattern>,
) -> KktResiduals {
    let n = x.len();
    lagrangian_gradient(
        grad,
        jac_eq,
        jac_ineq,
        lambda_eq,
        lambda_ineq,
        grad_lagrangian,
        pattern,
    );
    let mut stationarity = 0.0f64;
    for j in 0..n {
        stationarity = stationarity.max((grad_lagrangian[j] - mu[j]).abs());
    }
    let count = lambda_eq.len() + lambda_ineq.len() + n;
    let l1: f64 = lambda_eq
        .iter()
        .chain(lambda_ineq)
        .chain(mu)
        .map(|v| v.abs())
        .sum();
    let s_d = (l1 / count.max(1) as f64 / 100.0).max(1.0);
    let mut complementarity = 0.0f64;
    for (l, c) in lambda_ineq.iter().zip(c_ineq) {
        complementarity = complementarity.max((l * c).abs());
    }
    for j in 0..n {
        let gap = if mu[j] > 0.0 {
            x[j] - lo[j]
        } else {
            hi[j] - x[j]
        };
        if mu[j] != 0.0 {
            complementarity = complementarity.max(mu[j].abs() * gap.abs());
        }
    }
    KktResiduals {
        stationarity: stationarity / s_d,
        primal: max_violation(c_eq, c_ineq, x, lo, hi),
        complementarity: complementarity / s_d,
        dual_scaling: s_d,
    }
}

/// `∇_x L = ∇f − J_Eᵀλ_E − J_Iᵀλ_I` (bounds excluded: their term is
/// constant in `x`, so it cancels in BFGS differences).
pub(crate) fn lagrangian_gradient(
    grad: &[f64],
    jac_eq: &DMatrix<f64>,
    jac_ineq: &DMatrix<f64>,
    lambda_eq: &[f64],
    lambda_ineq: &[f64],
    out: &mut [f64],
    pattern: Option<&Pattern>,
) {
    for j in 0..grad.len() {
        let mut v = grad[j];
        match pattern {
            Some(p) => {
                for &i in &p.eq_by_column[j] {
                    v -= jac_eq[(i, j)] * lambda_eq[i];
                }
                for &i in &p.ineq_by_column[j] {
                    v -= jac_ineq[(i, j)] * lambda_ineq[i];
                }
            }
            None => {
                for (i, l) in lambda_eq.iter().enumerate() {
                    v -= jac_eq[(i, j)] * l;
                }
                for (i, l) in lambda_ineq.iter().enumerate() {
                    v -= jac_ineq[(i, j)] * l;
                }
            }
        }
        out[j] = v;
    }
}

/// The weighted ℓ1 violation `Σ ν_E,i |c_E,i| + Σ ν_I,j max(0, −c_I,j)` of
/// the merit function.
pub(crate) fn weighted_violation(
    c_eq: &[f64],
    c_ineq: &[f64],
    nu_eq: &[f64],
    nu_ineq: &[f64],
) -> f64 {
    c_eq.iter()
        .zip(nu_eq)
        .map(|(c, w)| w * c.abs())
        .sum::<f64>()
        + c_ineq
            .iter()
            .zip(nu_ineq)
            .map(|(c, w)| w * (-c).max(0.0))
            .sum::<f64>()
}

/// The weighted ℓ1 violation of the linearised constraints `c + J d`.
pub(crate) fn weighted_linearised_violation(
    c_eq: &[f64],
    jac_eq: &DMatrix<f64>,
    c_ineq: &[f64],
    jac_ineq: &DMatrix<f64>,
    nu_eq: &[f64],
    nu_ineq: &[f64],
    d: &[f64],
    pattern: Option<&Pattern>,
    products: &mut Vec<f64>,
) -> f64 {
    let (eq_rows, ineq_rows) = (
        pattern.map(|p| p.by_row(true)),
        pattern.map(|p| p.by_row(false)),
    );
    row_products(jac_eq, eq_rows, d, products);
    let eq: f64 = (0..c_eq.len())
        .map(|i| nu_eq[i] * (c_eq[i] + products[i]).abs())
        .sum();
    row_products(jac_ineq, ineq_rows, d, products);
    let ineq: f64 = (0..c_ineq.len())
        .map(|i| nu_ineq[i] * (-(c_ineq[i] + products[i])).max(0.0))
        .sum();
    eq + ineq
}

#[cfg(test)]
mod tests {
    use super::*;

    /// With a stated structure the Jacobian products equal the dense ones
    /// to the bit (a single row's product up to the sign of an exact zero),
    /// on random sparse Jacobians with mixed-sign entries and empty rows.
    #[test]
    fn products_by_the_pattern_equal_the_dense_ones_to_the_bit() {
        let mut uniform = crate::test_support::uniform(0x5851_f42d_4c95_7f2d);
        let (n, m_e, m_i) = (11, 4, 37);
        let mut columns = vec![Vec::new(); n];
        let mut jac_eq = DMatrix::zeros(m_e, n);
        let mut jac_ineq = DMatrix::zeros(m_i, n);
        for (j, rows) in columns.iter_mut().enumerate() {
            for r in 0..m_e + m_i {
                if uniform() < 0.3 {
                    rows.push(r);
                    let v = (uniform() - 0.5) * 10f64.powi((uniform() * 6.0) as i32 - 3);
                    if r < m_e {
                        jac_eq[(r, j)] = v;
                    } else {
                        jac_ineq[(r - m_e, j)] = v;
                    }
                }
            }
        }
        let pattern = Pattern::new(&columns, m_e, m_i);
        let mut draw = |k: usize| -> Vec<f64> { (0..k).map(|_| uniform() - 0.5).collect() };
        let (grad, d, c_eq, c_ineq) = (draw(n), draw(n), draw(m_e), draw(m_i));
        let (lambda_eq, lambda_ineq) = (draw(m_e), draw(m_i));
        let (nu_eq, nu_ineq) = (draw(m_e), draw(m_i));
        let gradient = |p| {
            let mut out = vec![0.0; n];
            lagrangian_gradient(
                &grad,
                &jac_eq,
                &jac_ineq,
                &lambda_eq,
                &lambda_ineq,
                &mut out,
                p,
            );
            out
        };
        let p = Some(&pattern);
        let (dense, sparse) = (gradient(None), gradient(p));
        for j in 0..n {
            assert_eq!(dense[j].to_bits(), sparse[j].to_bits(), "column {j}");
        }
        let mut products = Vec::new();
        let mut lin =
            |p| linearised_violation(&c_eq, &jac_eq, &c_ineq, &jac_ineq, &d, p, &mut products);
        assert_eq!(lin(None).to_bits(), lin(p).to_bits());
        assert!(lin(None) > 0.0, "some linearised rows are violated");
        let mut products = Vec::new();
        let mut weighted = |p| {
            weighted_linearised_violation(
                &c_eq,
                &jac_eq,
                &c_ineq,
                &jac_ineq,
                &nu_eq,
                &nu_ineq,
                &d,
                p,
                &mut products,
            )
        };
        assert_eq!(weighted(None).to_bits(), weighted(p).to_bits());
        for i in 0..m_i {
            let (a, b) = (
                row_times(&jac_ineq, None, i, &d),
                row_times(&jac_ineq, Some(pattern.by_row(false)), i, &d),
            );
            // An empty row's sum may be −0 against the dense +0.
            assert!(
                a.to_bits() == b.to_bits() || (a == 0.0 && b == 0.0),
                "row {i}"
            );
        }
        // All rows at once equal `row_times` row by row, to the bit (the
        // dense products by columns, the structured ones by rows).
        let mut products = Vec::new();
        for by_row in [None, Some(pattern.by_row(false))] {
            row_products(&jac_ineq, by_row, &d, &mut products);
            assert_eq!(products.len(), m_i);
            for (i, product) in products.iter().enumerate() {
                let one = row_times(&jac_ineq, by_row, i, &d);
                assert_eq!(product.to_bits(), one.to_bits(), "row {i}");
            }
        }
        // An empty Jacobian has no rows.
        row_products(&DMatrix::zeros(0, n), None, &d, &mut products);
        assert!(products.is_empty());
    }
}
