//! Plain-data settings of the [`Sqp`](super::Sqp) solver.

use crate::cancel::Cancel;
use crate::error::{Error, Result};

/// What the solver does with a user Hessian that is not positive definite
/// (Clarabel needs a convex QP).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HessianCorrection {
    /// Shift the whole spectrum up to `1e-8 · max(1, ‖H‖)`. Cheap, and exact
    /// for the positive semidefinite Gauss–Newton Hessians of the planners,
    /// but an exact indefinite Hessian becomes nearly singular along its
    /// negative directions and the steps there are far too long.
    UniformShift,
    /// Keep the Hessian where the constraints make it irrelevant: add
    /// `σ Aᵀ A` over the equalities and the nearly active inequalities and
    /// bounds (which changes no step that satisfies their linearisation)
    /// for growing `σ`, until the matrix is positive definite — i.e. when the
    /// reduced Hessian is. Only if no `σ` works are the negative eigenvalues
    /// reflected (`|λ|`, floored at `1e-8 · max(1, ‖H‖)`), the modified
    /// Newton step of Nocedal & Wright §3.4.
    InertiaCorrecting,
}

/// A stop for solves that stall while infeasible
/// ([`SqpSettings::stall_stop`]): the solve ends as
/// [`SqpStatus::StalledInfeasibility`](super::SqpStatus::StalledInfeasibility)
/// when the ℓ1 constraint violation is above `above` and has not fallen by
/// the share `decrease` over the last `iterations` iterations — the
/// elastic-mode give-up of SNOPT or a filter method's failed restoration,
/// without the proof of [`SqpStatus::LocallyInfeasible`](super::SqpStatus::LocallyInfeasible).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StallStop {
    /// Iterations over which the violation must fall (at least 1).
    pub iterations: usize,
    /// Share in `(0, 1)` by which it must fall over them.
    pub decrease: f64,
    /// ℓ1 violation (finite, > 0) at or below which the solve never stalls.
    pub above: f64,
}

/// Settings of the SQP solver. Build with `SqpSettings { field: …,
/// ..Default::default() }`; [`SqpSettings::validate`] names the first bad
/// field.
#[derive(Debug, Clone, PartialEq)]
pub struct SqpSettings {
    /// Maximum number of SQP iterations (major iterations).
    pub max_iterations: usize,
    /// Wall-clock limit of one solve, seconds (`f64::INFINITY` for none).
    pub time_limit: f64,
    /// Stationarity tolerance: `‖∇L‖∞ ≤ tol_stationarity · s_d`, where `s_d ≥ 1`
    /// grows with the average multiplier size (the scaling of IPOPT).
    pub tol_stationarity: f64,
    /// Primal feasibility tolerance, absolute, on the largest violation of an
    /// equality, inequality or bound.
    pub tol_feasibility: f64,
    /// Complementarity tolerance on `max |λ_j c_j(x)|` (also scaled by `s_d`).
    pub tol_complementarity: f64,
    /// Initial ℓ1 penalty `ρ` of the elastic QP and of the merit function.
    pub rho_initial: f64,
    /// Largest penalty `ρ`; beyond it a linearisation that cannot be
    /// satisfied counts as evidence of local infeasibility.
    pub rho_max: f64,
    /// Armijo constant `η` of the backtracking line search on the merit function.
    pub armijo: f64,
    /// Backtracking factor in `(0, 1)`: `α ← backtrack · α`.
    pub backtrack: f64,
    /// Smallest step length `α` before the line search gives up.
    pub alpha_min: f64,
    /// Try a second-order correction when the full step is rejected (Maratos effect).
    pub second_order_correction: bool,
    /// Relative tolerance of the infeasibility test: the solve ends as
    /// locally infeasible when the constraints are violated and even the
    /// feasibility QP cannot reduce the ℓ1 violation `h` by more than
    /// `tol_infeasibility · max(1, h)`.
    pub tol_infeasibility: f64,
    /// Reuse one Clarabel solver across iterations through its data-update
    /// functions (see `optim::qp` for the measurement behind the default).
    pub reuse_qp_solver: bool,
    /// Before calling Clarabel, try the previous QP's active set: solve its
    /// KKT system directly and accept the answer only if it satisfies the
    /// KKT conditions of the whole QP (then it is the QP's exact solution).
    /// Near convergence this answers most QPs at the cost of one small
    /// factorisation; see `optim::working_set` and BENCHMARKS.md.
    pub working_set_guess: bool,
    /// Next (after the guess), solve the plain QP by the dense dual
    /// active-set method of Goldfarb and Idnani (`optim::dual_active_set`):
    /// exact, and much cheaper than an interior-point solve when few of
    /// many rows bind, for up to a few hundred variables; it needs a
    /// positive definite model Hessian (damped BFGS always is). Clarabel
    /// takes over whenever it gives no answer. Off by default, so that the
    /// planners' recorded iterates stay as they are; on for the fastest
    /// trajectory.
    pub dual_active_set_qp: bool,
    /// Solve the elastic and feasibility QPs by the dual method too:
    /// with each softened row's side (satisfied or violated) fixed, the
    /// elastic QP is a plain QP over the step, and a side whose multiplier
    /// exceeds its penalty bound is switched until the elastic QP's KKT
    /// conditions hold (`optim::elastic_dual`); Clarabel takes over when
    /// that gives no answer. With it, the dual method's proof that a plain
    /// QP is infeasible (an unbounded dual) sends the iteration to the
    /// elastic QP without a Clarabel certificate. Off by default (the
    /// fastest stage's recorded iterates); on for the planner's steps.
    pub dual_active_set_elastic_qp: bool,
    /// Start the dual method on each plain QP from the active rows of the
    /// last QP it solved in this SQP solve (`optim::dual_active_set`): the
    /// QP's same optimum, to rounding rather than to the bit, after far
    /// fewer changes of the active set when consecutive QPs share most of
    /// theirs. Off by default (the planner's steps keep their iterates to
    /// the bit); on for the fastest trajectory.
    pub dual_active_set_warm_start: bool,
    /// Record one [`IterationRecord`](super::IterationRecord) per iteration.
    pub record_history: bool,
    /// Fewest iterations before the solve may end as converged (`0`: an
    /// optimal `x0` is returned at once; scipy's SLSQP always takes one).
    pub min_iterations: usize,
    /// Scale-free termination: the stationarity residual is measured as
    /// Dennis and Schnabel's relative gradient
    /// `max_j |∇L_j| · max(1, |x_j|) / max(1, |f|)` (still divided by
    /// `s_d`), and convergence also needs the next QP step to be short,
    /// `max_j |d_j| / max(1, |x_j|) ≤ √tol_stationarity` — a flat start
    /// (tiny gradient, model wanting to move far) is then not a solution.
    /// Off: the absolute test of the planners.
    pub relative_termination: bool,
    /// Treatment of an indefinite user Hessian.
    pub hessian_correction: HessianCorrection,
    /// With a user Hessian, check the second-order condition before
    /// declaring convergence: when the Hessian reduced to the null space of
    /// the strongly active constraints has a negative eigenvalue, the point
    /// is a saddle (or a maximum) of the Lagrangian there, and the solver
    /// steps along that direction of negative curvature (feasible for the
    /// weakly active constraints, then pulled back onto the strongly active
    /// ones) and goes on iterating if the merit function decreases. Needs
    /// one eigen-decomposition of an `n × n` matrix per candidate solution,
    /// so it is meant for small problems; off by default.
    pub escape_saddles: bool,
    /// A cancellation token polled once per iteration: once it is
    /// cancelled, [`Sqp::solve`](super::Sqp::solve) returns
    /// [`Error::Cancelled`] naming `"sqp"`. A plan's Ctrl-C reaches the
    /// fastest stage's optimisation this way. `None`: never cancelled.
    pub cancel: Option<Cancel>,
    /// Stop a solve whose constraint violation stalls (see [`StallStop`]).
    /// `None` (the default): only the first-order infeasibility test ends an
    /// infeasible solve.
    pub stall_stop: Option<StallStop>,
}

impl Default for SqpSettings {
    fn default() -> Self {
        SqpSettings {
            max_iterations: 200,
            time_limit: f64::INFINITY,
            tol_stationarity: 1e-7,
            tol_feasibility: 1e-8,
            tol_complementarity: 1e-7,
            rho_initial: 10.0,
            rho_max: 1e8,
            armijo: 1e-4,
            backtrack: 0.5,
            alpha_min: 1e-10,
            second_order_correction: true,
            tol_infeasibility: 1e-8,
            reuse_qp_solver: true,
            working_set_guess: true,
            dual_active_set_qp: false,
            dual_active_set_elastic_qp: false,
            dual_active_set_warm_start: false,
            record_history: false,
            min_iterations: 0,
            relative_termination: false,
            hessian_correction: HessianCorrection::UniformShift,
            escape_saddles: false,
            cancel: None,
            stall_stop: None,
        }
    }
}

impl SqpSettings {
    /// Checks every field, returning [`Error::InvalidValue`] naming the first
    /// bad one as `settings.<field>`.
    pub fn validate(&self) -> Result<()> {
        fn positive(what: &str, v: f64) -> Result<()> {
            if v > 0.0 && !v.is_nan() {
                Ok(())
            } else {
                Err(Error::invalid(
                    format!("settings.{what}"),
                    format!("must be positive, got {v}"),
                ))
            }
        }
        fn finite_positive(what: &str, v: f64) -> Result<()> {
            positive(what, v)?;
            if v.is_finite() {
                Ok(())
            } else {
                Err(Error::invalid(
                    format!("settings.{what}"),
                    format!("must be finite, got {v}"),
                ))
            }
        }
        fn open_unit(what: &str, v: f64) -> Result<()> {
            if v > 0.0 && v < 1.0 {
                Ok(())
            } else {
                Err(Error::invalid(
                    format!("settings.{what}"),
                    format!("must lie in (0, 1), got {v}"),
                ))
            }
        }
        if self.min_iterations > self.max_iterations {
            return Err(Error::invalid(
                "settings.min_iterations",
                format!(
                    "must not exceed settings.max_iterations = {}, got {}",
                    self.max_iterations, self.min_iterations
                ),
            ));
        }
        if self.max_iterations == 0 {
            return Err(Error::invalid(
                "settings.max_iterations",
                "must be at least 1",
            ));
        }
        positive("time_limit", self.time_limit)?;
        finite_positive("tol_stationarity", self.tol_stationarity)?;
        finite_positive("tol_feasibility", self.tol_feasibility)?;
        finite_positive("tol_complementarity", self.tol_complementarity)?;
        finite_positive("tol_infeasibility", self.tol_infeasibility)?;
        finite_positive("rho_initial", self.rho_initial)?;
        finite_positive("rho_max", self.rho_max)?;
        if self.rho_max < self.rho_initial {
            return Err(Error::invalid(
                "settings.rho_max",
                format!(
                    "must be at least settings.rho_initial = {}, got {}",
                    self.rho_initial, self.rho_max
                ),
            ));
        }
        open_unit("armijo", self.armijo)?;
        open_unit("backtrack", self.backtrack)?;
        open_unit("alpha_min", self.alpha_min)?;
        if let Some(stall) = &self.stall_stop {
            if stall.iterations == 0 {
                return Err(Error::invalid(
                    "settings.stall_stop.iterations",
                    "must be at least 1",
                ));
            }
            open_unit("stall_stop.decrease", stall.decrease)?;
            finite_positive("stall_stop.above", stall.above)?;
        }
        Ok(())
    }
}
