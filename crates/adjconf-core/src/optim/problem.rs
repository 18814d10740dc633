//! The nonlinear program an [`Sqp`](super::Sqp) solver sees.
//!
//! ```text
//! minimise    f(x)                 x ∈ ℝⁿ
//! subject to  c_E(x) = 0           (m_E equalities)
//!             c_I(x) ≥ 0           (m_I inequalities)
//!             lo ≤ x ≤ hi          (bounds, ±∞ allowed)
//! ```
//!
//! Every evaluation writes into a buffer owned by the solver, so the SQP loop
//! allocates nothing per iteration. Jacobians are written into dense `m × n`
//! [`DMatrix`]es, which is simplest for small problems. A problem whose
//! Jacobians are mostly zeros (a trajectory optimisation: each sample's rows
//! depend on a few variables) also states their structure with
//! [`Problem::jacobian_sparsity`]; the QP subproblems then carry only those
//! entries, so Clarabel's factorisations see the real sparsity.
//!
//! Evaluations return [`Result`] so that a caller whose functions can fail
//! (a Python callback raising an exception, a kinematic model rejecting a
//! pose) can stop the solve; the solver returns that error unchanged.

use nalgebra::DMatrix;

use crate::error::Result;

/// A smooth nonlinear program with dense derivatives.
///
/// Sign conventions shared with [`SqpResult`](super::SqpResult): the
/// Lagrangian is `L(x, λ) = f(x) − λ_Eᵀ c_E(x) − λ_Iᵀ c_I(x) − μᵀ x`, so
/// inequality multipliers are `≥ 0` and a bound multiplier is `≥ 0` at a lower
/// bound and `≤ 0` at an upper bound.
pub trait Problem {
    /// Number of variables `n`.
    fn num_variables(&self) -> usize;

    /// Number of equality constraints `m_E` (default 0).
    fn num_equalities(&self) -> usize {
        0
    }

    /// Number of inequality constraints `m_I` (default 0).
    fn num_inequalities(&self) -> usize {
        0
    }

    /// Writes the variable bounds; `lo` and `hi` have length `n` and arrive
    /// filled with `−∞` and `+∞`, so the default (no bounds) does nothing.
    fn bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
        let _ = (lo, hi);
    }

    /// The objective `f(x)`.
    fn objective(&self, x: &[f64]) -> Result<f64>;

    /// Writes `∇f(x)` into `grad` (length `n`).
    fn gradient(&self, x: &[f64], grad: &mut [f64]) -> Result<()>;

    /// Writes `c_E(x)` into `c` (length `m_E`).
    fn equalities(&self, x: &[f64], c: &mut [f64]) -> Result<()> {
        let _ = (x, c);
        Ok(())
    }

    /// Writes the `m_E × n` Jacobian of `c_E` into `jac`.
    fn equality_jacobian(&self, x: &[f64], jac: &mut DMatrix<f64>) -> Result<()> {
        let _ = (x, jac);
        Ok(())
    }

    /// Writes `c_I(x)` into `c` (length `m_I`); feasible means `c ≥ 0`.
    fn inequalities(&self, x: &[f64], c: &mut [f64]) -> Result<()> {
        let _ = (x, c);
        Ok(())
    }

    /// Writes the `m_I × n` Jacobian of `c_I` into `jac`.
    fn inequality_jacobian(&self, x: &[f64], jac: &mut DMatrix<f64>) -> Result<()> {
        let _ = (x, jac);
        Ok(())
    }

    /// Optionally, the structural nonzeros of the constraint Jacobians:
    /// entry `j` lists, in increasing order, the rows of the stacked
    /// Jacobian `[J_E; J_I]` (equalities `0 … m_E − 1`, then inequalities
    /// `m_E …`) where column `j` may be nonzero. Entries outside it must be
    /// zero in every evaluation. The default `None` means dense.
    fn jacobian_sparsity(&self) -> Option<Vec<Vec<usize>>> {
        None
    }

    /// Optionally writes the `n × n` Hessian of the Lagrangian
    /// `∇²f − Σ λ_E,i ∇²c_E,i − Σ λ_I,j ∇²c_I,j` (exact, or a Gauss–Newton
    /// approximation) into `hess` and returns `Some(Ok(()))`.
    ///
    /// The default returns `None`: the solver then builds a damped BFGS
    /// approximation. The matrix may be indefinite; the solver shifts its
    /// spectrum so that every QP stays convex.
    fn lagrangian_hessian(
        &self,
        x: &[f64],
        lambda_eq: &[f64],
        lambda_ineq: &[f64],
        hess: &mut DMatrix<f64>,
    ) -> Option<Result<()>> {
        let _ = (x, lambda_eq, lambda_ineq, hess);
        None
    }

    /// Called after every accepted iteration with its number (from 1), the
    /// new point and `f` there. An `Err` stops the solve and is returned
    /// unchanged (a Python `callback` raising `StopIteration` uses this).
    /// The default does nothing.
    fn iteration_done(&self, iteration: usize, x: &[f64], objective: f64) -> Result<()> {
        let _ = (iteration, x, objective);
        Ok(())
    }
}
