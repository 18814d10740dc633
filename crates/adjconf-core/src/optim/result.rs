//! What a solve returns: the point, its multipliers, a status a caller can
//! act on, and counters.

use std::time::Duration;

/// A constraint of a [`Problem`](super::Problem), by kind and index.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConstraintRef {
    /// Equality `c_E,i(x) = 0`.
    Equality(usize),
    /// Inequality `c_I,i(x) ≥ 0`.
    Inequality(usize),
    /// Lower bound `x_i ≥ lo_i`.
    LowerBound(usize),
    /// Upper bound `x_i ≤ hi_i`.
    UpperBound(usize),
}

/// How a solve ended.
#[derive(Debug, Clone, PartialEq)]
pub enum SqpStatus {
    /// The scaled KKT residuals (stationarity, feasibility, complementarity)
    /// met their tolerances.
    Converged,
    /// The constraints are violated at a point where the ℓ1 violation cannot
    /// be reduced to first order; `worst` lists the violated constraints,
    /// largest violation first (at most 10).
    LocallyInfeasible {
        /// Violated constraints and their violations (positive numbers).
        worst: Vec<(ConstraintRef, f64)>,
    },
    /// The constraint violation stalled above a threshold
    /// ([`SqpSettings::stall_stop`](super::SqpSettings::stall_stop), off by
    /// default): no proof of infeasibility, a give-up; `worst` lists the
    /// violated constraints as for `LocallyInfeasible`.
    StalledInfeasibility {
        /// Violated constraints and their violations (positive numbers).
        worst: Vec<(ConstraintRef, f64)>,
    },
    /// `max_iterations` was reached.
    IterationLimit,
    /// `time_limit` was reached.
    TimeLimit,
    /// The line search could not decrease the merit function: the point is
    /// stationary for it to the accuracy of the QP solutions but does not
    /// meet the KKT tolerances.
    LineSearchFailure,
    /// Clarabel could not solve a QP subproblem.
    QpFailure {
        /// Clarabel's status, as text.
        status: String,
    },
}

impl SqpStatus {
    /// `true` for [`SqpStatus::Converged`].
    pub fn is_converged(&self) -> bool {
        matches!(self, SqpStatus::Converged)
    }
}

/// Lagrange multipliers, with the signs of [`Problem`](super::Problem):
/// `∇f − J_Eᵀ λ_E − J_Iᵀ λ_I − μ = 0` at a KKT point.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Multipliers {
    /// `λ_E`, one per equality (any sign).
    pub equalities: Vec<f64>,
    /// `λ_I ≥ 0`, one per inequality.
    pub inequalities: Vec<f64>,
    /// `μ`, one per variable: `≥ 0` at a lower bound, `≤ 0` at an upper bound.
    pub bounds: Vec<f64>,
}

/// How many times each user function and the QP solver were called.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EvaluationCounts {
    /// Objective evaluations.
    pub objective: usize,
    /// Gradient evaluations.
    pub gradient: usize,
    /// Constraint evaluations (equalities and inequalities together).
    pub constraints: usize,
    /// Jacobian evaluations (both Jacobians together).
    pub jacobian: usize,
    /// Hessian-of-the-Lagrangian evaluations.
    pub hessian: usize,
    /// QP subproblems solved by Clarabel.
    pub qp_solves: usize,
    /// QP subproblems answered by the checked active-set guess instead
    /// (see [`SqpSettings::working_set_guess`](super::SqpSettings::working_set_guess)).
    pub qp_working_set: usize,
    /// QP subproblems answered by the dual active-set method (see
    /// [`SqpSettings::dual_active_set_qp`](super::SqpSettings::dual_active_set_qp)).
    pub qp_dual_active_set: usize,
}

/// One row of the optional iteration history.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IterationRecord {
    /// Iteration number (0 is the starting point).
    pub iteration: usize,
    /// `f(x_k)`.
    pub objective: f64,
    /// ℓ1 constraint violation `h(x_k)`.
    pub infeasibility: f64,
    /// Scaled stationarity residual `‖∇L‖∞ / s_d`.
    pub stationarity: f64,
    /// Step length `α` accepted to reach this point (0 at the start).
    pub alpha: f64,
    /// Penalty `ρ` in use.
    pub rho: f64,
    /// `‖x_k − x_{k−1}‖∞`.
    pub step_norm: f64,
    /// Whether the step used the second-order correction.
    pub second_order_correction: bool,
}

/// The outcome of [`Sqp::solve`](super::Sqp::solve).
#[derive(Debug, Clone, PartialEq)]
pub struct SqpResult {
    /// The last iterate (the solution when converged).
    pub x: Vec<f64>,
    /// `f(x)`.
    pub objective: f64,
    /// Multipliers at `x` (from the last QP subproblem).
    pub multipliers: Multipliers,
    /// How the solve ended.
    pub status: SqpStatus,
    /// Number of SQP iterations taken.
    pub iterations: usize,
    /// Evaluation counters.
    pub evaluations: EvaluationCounts,
    /// Wall-clock time of the solve.
    pub solve_time: Duration,
    /// Largest constraint or bound violation at `x` (absolute).
    pub max_violation: f64,
    /// Per-iteration history, when `record_history` was set (else empty).
    pub history: Vec<IterationRecord>,
}
