//! The SQP loop: QP subproblems (plain, or elastic ℓ1 when the
//! linearisation is infeasible), an ℓ1 merit line search with a second-order
//! correction, damped BFGS, and a scaled KKT test.
//!
//! One iteration, at `x_k` with multipliers `λ_k` (`lambda`), model Hessian
//! `B_k`, elastic penalty `ρ` (`rho`) and merit weights `ν` (`nu`):
//!
//! 1. **check KKT** at `(x_k, λ_k)`; stop when converged or at a limit;
//! 2. **build QP**: `min ∇fᵀd + ½ dᵀB d` s.t. `c_E + J_E d = 0`,
//!    `c_I + J_I d ≥ 0`, `lo ≤ x + d ≤ hi` (see [`qp`](super::qp));
//! 3. **solve QP** → step `d`, multipliers `λ_QP`. If Clarabel finds the
//!    plain QP infeasible, the **elastic** QP (ℓ1 slacks with penalty `ρ`)
//!    is solved instead; when its step leaves the linearisation violated, a
//!    feasibility QP (cost only on the slacks) measures the best linearised
//!    violation `h_∞`. If the constraints are violated and `h(x) − h_∞` is
//!    negligible at two consecutive iterates, the ℓ1 violation is
//!    stationary: **locally infeasible**.
//!    Otherwise `ρ` is raised (×10, up to `rho_max`) until the step achieves
//!    a tenth of the possible reduction `h(x) − h_∞` (the steering rule of
//!    Byrd, Lopez-Calva and Nocedal);
//! 4. **line search** on `φ(x) = f(x) + Σ ν_i |c_i(x)|⁻` with Powell's
//!    weights `ν_i = max(|λ_i|, (ν_i + |λ_i|)/2)` and the Armijo condition
//!    `φ(x + αd) ≤ φ(x) + η α Δ` (`alpha`), `Δ` the model's directional
//!    derivative. If the full step is rejected, one second-order correction
//!    re-solves the QP with `c(x + d) − J d` in place of `c` and tries
//!    `x + d_soc` (against the Maratos effect);
//! 5. **update Hessian**: damped BFGS with
//!    `y = ∇L(x_{k+1}, λ_{k+1}) − ∇L(x_k, λ_{k+1})` (restarted from a
//!    scaled identity after repeated short steps), or the user's Hessian.
//!
//! With a user Hessian and [`SqpSettings::escape_saddles`], a point that
//! passes the KKT test is first checked for second-order stationarity
//! (see [`escape_saddle`]); a saddle is left along a direction of negative
//! curvature instead of being returned as a solution.

use std::cell::RefCell;
use std::time::Instant;

use nalgebra::{DMatrix, DVector};

use super::hessian::{convexify, correct_inertia, negative_curvature, ActiveRows, DampedBfgs};
use super::kkt::{self, KktResiduals};
use super::problem::Problem;
use super::qp::{ElasticQp, QpMethods};
use super::result::{EvaluationCounts, IterationRecord, Multipliers, SqpResult, SqpStatus};
use super::settings::{HessianCorrection, SqpSettings};
use crate::error::{check_len, Error, Result};

/// The SQP solver: settings only, so one `Sqp` can solve many problems (and
/// be shared across threads).
#[derive(Debug, Clone)]
pub struct Sqp {
    settings: SqpSettings,
}

/// Function values at one point (the derivatives live in [`Derivatives`]).
struct Point {
    x: Vec<f64>,
    f: f64,
    c_eq: Vec<f64>,
    c_ineq: Vec<f64>,
}

impl Point {
    fn new(n: usize, m_e: usize, m_i: usize) -> Self {
        Point {
            x: vec![0.0; n],
            f: 0.0,
            c_eq: vec![0.0; m_e],
            c_ineq: vec![0.0; m_i],
        }
    }

    /// The ten worst violated constraints here (of the rows and the bounds
    /// `lo ≤ x ≤ hi`), for a status that reports infeasibility.
    fn worst_violations(
        &self,
        lo: &[f64],
        hi: &[f64],
        tol: f64,
    ) -> Vec<(super::ConstraintRef, f64)> {
        kkt::worst_violations(&self.c_eq, &self.c_ineq, &self.x, lo, hi, tol, 10)
    }
}

/// First derivatives at the current point.
struct Derivatives {
    grad: Vec<f64>,
    jac_eq: DMatrix<f64>,
    jac_ineq: DMatrix<f64>,
}

/// Names the first non-finite entry of `values` as `problem.<what>[i]`.
fn first_non_finite(what: &str, values: &[f64]) -> Option<Error> {
    first_non_finite_index(values).map(|i| Error::NonFinite {
        what: format!("problem.{what}[{i}]"),
        value: values[i],
    })
}

/// The index of the first non-finite value. The values are checked by
/// blocks without an early exit inside a block, which the compiler turns
/// into vector compares: the fastest stage's Jacobians have about 10⁵
/// entries, checked at every SQP iteration.
fn first_non_finite_index(values: &[f64]) -> Option<usize> {
    const BLOCK: usize = 8;
    let mut blocks = values.chunks_exact(BLOCK);
    for (k, block) in blocks.by_ref().enumerate() {
        if !block.iter().fold(true, |finite, v| finite & v.is_finite()) {
            return block
                .iter()
                .position(|v| !v.is_finite())
                .map(|i| k * BLOCK + i);
        }
    }
    let rest = blocks.remainder();
    let start = values.len() - rest.len();
    rest.iter().position(|v| !v.is_finite()).map(|i| start + i)
}

/// Evaluates `f`, `c_E`, `c_I` at `pt.x`. `Ok(Some(err))` reports a
/// non-finite value (the caller decides whether that is fatal), `Err` an
/// error raised by the problem itself.
fn evaluate_values<P: Problem + ?Sized>(
    problem: &P,
    pt: &mut Point,
    counts: &mut EvaluationCounts,
) -> Result<Option<Error>> {
    counts.objective += 1;
    pt.f = problem.objective(&pt.x)?;
    if !pt.f.is_finite() {
        return Ok(Some(Error::NonFinite {
            what: "problem.objective".into(),
            value: pt.f,
        }));
    }
    counts.constraints += 1;
    problem.equalities(&pt.x, &mut pt.c_eq)?;
    problem.inequalities(&pt.x, &mut pt.c_ineq)?;
    Ok(first_non_finite("equalities", &pt.c_eq)
        .or_else(|| first_non_finite("inequalities", &pt.c_ineq)))
}

/// Evaluates `∇f`, `J_E`, `J_I` at `x`; a non-finite entry is an error.
fn evaluate_derivatives<P: Problem + ?Sized>(
    problem: &P,
    x: &[f64],
    der: &mut Derivatives,
    counts: &mut EvaluationCounts,
) -> Result<()> {
    counts.gradient += 1;
    problem.gradient(x, &mut der.grad)?;
    if let Some(e) = first_non_finite("gradient", &der.grad) {
        return Err(e);
    }
    counts.jacobian += 1;
    problem.equality_jacobian(x, &mut der.jac_eq)?;
    problem.inequality_jacobian(x, &mut der.jac_ineq)?;
    for (what, jac) in [
        ("equality_jacobian", &der.jac_eq),
        ("inequality_jacobian", &der.jac_ineq),
    ] {
        if let Some(k) = first_non_finite_index(jac.as_slice()) {
            let (i, j) = (k % jac.nrows(), k / jac.nrows());
            return Err(Error::NonFinite {
                what: format!("problem.{what}[({i}, {j})]"),
                value: jac[(i, j)],
            });
        }
    }
    Ok(())
}

impl Sqp {
    /// A solver with these settings; [`Error::InvalidValue`] names a bad field.
    pub fn new(settings: SqpSettings) -> Result<Self> {
        settings.validate()?;
        Ok(Sqp { settings })
    }

    /// The settings in use.
    pub fn settings(&self) -> &SqpSettings {
        &self.settings
    }

    /// Solves `problem` from `x0` (projected onto the bounds first).
    ///
    /// Returns `Err` for bad input — `x0` of the wrong length or not finite,
    /// bounds with `lo > hi` or NaN, a non-finite value from a user function
    /// at an accepted point (the error names the function), or an error
    /// raised by the problem. Every outcome of the iteration itself,
    /// including failure to converge, is an `Ok` with its [`SqpStatus`].
    pub fn solve<P: Problem + ?Sized>(&self, problem: &P, x0: &[f64]) -> Result<SqpResult> {
        let start = Instant::now();
        let st = &self.settings;
        let n = problem.num_variables();
        let m_e = problem.num_equalities();
        let m_i = problem.num_inequalities();
        if n == 0 {
            return Err(Error::invalid(
                "problem.num_variables",
                "must be at least 1",
            ));
        }
        check_len("x0", n, x0.len())?;
        crate::error::check_finite("x0", x0)?;

        // ── bounds ─────────────────────────────────────────────────────────
        let mut lo = vec![f64::NEG_INFINITY; n];
        let mut hi = vec![f64::INFINITY; n];
        problem.bounds(&mut lo, &mut hi);
        for j in 0..n {
            if lo[j].is_nan()
                || hi[j].is_nan()
                || lo[j] == f64::INFINITY
                || hi[j] == f64::NEG_INFINITY
            {
                return Err(Error::invalid(
                    format!("problem.bounds[{j}]"),
                    format!(
                        "bounds must be numbers with lo < +inf and hi > -inf, got [{}, {}]",
                        lo[j], hi[j]
                    ),
                ));
            }
            if lo[j] > hi[j] {
                return Err(Error::invalid(
                    format!("problem.bounds[{j}]"),
                    format!("lower bound {} exceeds upper bound {}", lo[j], hi[j]),
                ));
            }
        }

        // ── workspace, allocated once ──────────────────────────────────────
        let mut counts = EvaluationCounts::default();
        let mut cur = Point::new(n, m_e, m_i);
        let mut trial = Point::new(n, m_e, m_i);
        let mut der = Derivatives {
            grad: vec![0.0; n],
            jac_eq: DMatrix::zeros(m_e, n),
            jac_ineq: DMatrix::zeros(m_i, n),
        };
        let mut lambda_eq = vec![0.0; m_e];
        let mut lambda_ineq = vec![0.0; m_i];
        let mut mu = vec![0.0; n];
        let mut lambda_eq_qp = vec![0.0; m_e];
        let mut lambda_ineq_qp = vec![0.0; m_i];
        let mut mu_qp = vec![0.0; n];
        let mut d = vec![0.0; n];
        let mut c_eq_soc = vec![0.0; m_e];
        let mut c_ineq_soc = vec![0.0; m_i];
        let mut grad_lagrangian = vec![0.0; n];
        let zeros = vec![0.0; n];
        let mut s = DVector::zeros(n);
        let mut y = DVector::zeros(n);
        let mut b_model = DMatrix::identity(n, n);
        let mut bfgs = DampedBfgs::new(n);
        let sparsity = problem.jacobian_sparsity();
        check_sparsity(sparsity.as_deref(), n, m_e + m_i)?;
        // With a stated structure the products with the Jacobians read only
        // its entries (the same sums, without the structural zeros).
        let pattern = sparsity
            .as_deref()
            .map(|columns| kkt::Pattern::new(columns, m_e, m_i));
        let pattern = pattern.as_ref();
        let (eq_rows, ineq_rows) = (
            pattern.map(|p| p.by_row(true)),
            pattern.map(|p| p.by_row(false)),
        );
        // Scratch for the linearised violations' row products (one
        // allocation per solve; the closures below share it).
        let products = RefCell::new(Vec::with_capacity(m_e.max(m_i)));
        let mut plain = ElasticQp::new(
            n,
            m_e,
            m_i,
            sparsity.as_deref(),
            &lo,
            &hi,
            false,
            st.reuse_qp_solver,
            QpMethods {
                working_set_guess: st.working_set_guess,
                dual_active_set: st.dual_active_set_qp,
                trust_dual_infeasibility: st.dual_active_set_elastic_qp,
                dual_warm_start: st.dual_active_set_warm_start,
            },
        );
        let mut elastic: Option<ElasticQp> = None;
        let mut short_steps = 0usize;
        let mut infeasible_streak = 0usize;
        let mut history = Vec::new();
        let mut rho = st.rho_initial;
        // Merit weights nu, one per constraint (Powell's rule, as in SLSQP).
        let mut nu_eq = vec![0.0; m_e];
        let mut nu_ineq = vec![0.0; m_i];
        let mut first_weights = true;
        let mut user_hessian = true;

        // ── evaluate at x₀ ─────────────────────────────────────────────────
        for j in 0..n {
            cur.x[j] = x0[j].clamp(lo[j], hi[j]);
        }
        if let Some(e) = evaluate_values(problem, &mut cur, &mut counts)? {
            return Err(e);
        }
        evaluate_derivatives(problem, &cur.x, &mut der, &mut counts)?;

        let mut iteration = 0usize;
        let mut alpha = 0.0;
        let mut step_norm = 0.0;
        let mut used_soc = false;
        let mut tiny_steps = 0usize;

        let finish = |status: SqpStatus,
                      cur: &Point,
                      iteration: usize,
                      lambda_eq: &[f64],
                      lambda_ineq: &[f64],
                      mu: &[f64],
                      counts: EvaluationCounts,
                      history: Vec<IterationRecord>| SqpResult {
            x: cur.x.clone(),
            objective: cur.f,
            multipliers: Multipliers {
                equalities: lambda_eq.to_vec(),
                inequalities: lambda_ineq.to_vec(),
                bounds: mu.to_vec(),
            },
            status,
            iterations: iteration,
            evaluations: counts,
            solve_time: start.elapsed(),
            max_violation: kkt::max_violation(&cur.c_eq, &cur.c_ineq, &cur.x, &lo, &hi),
            history,
        };
        // Every exit returns the current point with the same bookkeeping.
        macro_rules! stop_with {
            ($status:expr) => {
                Ok(finish(
                    $status,
                    &cur,
                    iteration,
                    &lambda_eq,
                    &lambda_ineq,
                    &mu,
                    counts,
                    history,
                ))
            };
        }

        let mut saddle_escapes = 0usize;
        // ℓ1 violation at each iteration, for the stall stop only.
        let mut violations = Vec::with_capacity(if st.stall_stop.is_some() {
            st.max_iterations + 1
        } else {
            0
        });
        loop {
            if let Some(cancel) = &st.cancel {
                cancel.check("sqp")?;
            }
            // ── check KKT ──────────────────────────────────────────────────
            let h = kkt::l1_violation(&cur.c_eq, &cur.c_ineq);
            let res: KktResiduals = kkt::residuals(
                &der.grad,
                &der.jac_eq,
                &der.jac_ineq,
                &cur.c_eq,
                &cur.c_ineq,
                &cur.x,
                &lo,
                &hi,
                &lambda_eq,
                &lambda_ineq,
                &mu,
                &mut grad_lagrangian,
                pattern,
            );
            if st.record_history {
                history.push(IterationRecord {
                    iteration,
                    objective: cur.f,
                    infeasibility: h,
                    stationarity: res.stationarity,
                    alpha,
                    rho,
                    step_norm,
                    second_order_correction: used_soc,
                });
            }
            let stationarity = if st.relative_termination {
                kkt::relative_stationarity(&grad_lagrangian, &mu, &cur.x, cur.f, res.dual_scaling)
            } else {
                res.stationarity
            };
            let kkt_met = iteration >= st.min_iterations
                && stationarity <= st.tol_stationarity
                && res.primal <= st.tol_feasibility
                && res.complementarity <= st.tol_complementarity;
            // The relative test also asks the next QP step to be short (below).
            let converged = kkt_met && !st.relative_termination;
            // A candidate solution that is a saddle: step off it and go on.
            macro_rules! leave_saddle {
                () => {
                    if st.escape_saddles && user_hessian && saddle_escapes < MAX_SADDLE_ESCAPES {
                        let moved = escape_saddle(
                            problem,
                            &Candidate {
                                point: &cur,
                                der: &der,
                                lambda_eq: &lambda_eq,
                                lambda_ineq: &lambda_ineq,
                                mu: &mu,
                                nu_eq: &nu_eq,
                                nu_ineq: &nu_ineq,
                                lo: &lo,
                                hi: &hi,
                            },
                            &mut trial,
                            &mut counts,
                        )?;
                        if moved {
                            saddle_escapes += 1;
                            std::mem::swap(&mut cur, &mut trial);
                            evaluate_derivatives(problem, &cur.x, &mut der, &mut counts)?;
                            alpha = 1.0;
                            used_soc = false;
                            step_norm = cur
                                .x
                                .iter()
                                .zip(&trial.x)
                                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                            iteration += 1;
                            problem.iteration_done(iteration, &cur.x, cur.f)?;
                            continue;
                        }
                    }
                };
            }
            if converged {
                leave_saddle!();
            }
            let stop = if converged {
                Some(SqpStatus::Converged)
            } else if iteration >= st.max_iterations {
                Some(SqpStatus::IterationLimit)
            } else if start.elapsed().as_secs_f64() >= st.time_limit {
                Some(SqpStatus::TimeLimit)
            } else if tiny_steps >= 3 {
                Some(SqpStatus::LineSearchFailure)
            } else if stalled(st, &mut violations, h) {
                let worst = cur.worst_violations(&lo, &hi, st.tol_feasibility);
                Some(SqpStatus::StalledInfeasibility { worst })
            } else {
                None
            };
            if let Some(status) = stop {
                return stop_with!(status);
            }

            // ── model Hessian B ≈ ∇²L(x_k, λ_k) ────────────────────────────
            if user_hessian {
                match problem.lagrangian_hessian(&cur.x, &lambda_eq, &lambda_ineq, &mut b_model) {
                    Some(r) => {
                        counts.hessian += 1;
                        r?;
                        if let Some(k) = b_model.iter().position(|v| !v.is_finite()) {
                            return Err(Error::NonFinite {
                                what: format!("problem.lagrangian_hessian[({}, {})]", k % n, k / n),
                                value: b_model[(k % n, k / n)],
                            });
                        }
                        match st.hessian_correction {
                            HessianCorrection::UniformShift => convexify(&mut b_model),
                            HessianCorrection::InertiaCorrecting => correct_inertia(
                                &mut b_model,
                                &ActiveRows {
                                    jac_eq: &der.jac_eq,
                                    jac_ineq: &der.jac_ineq,
                                    c_ineq: &cur.c_ineq,
                                    lambda_ineq: &lambda_ineq,
                                    x: &cur.x,
                                    lo: &lo,
                                    hi: &hi,
                                },
                            ),
                        }
                    }
                    None => user_hessian = false,
                }
            }

            // ── build QP ───────────────────────────────────────────────────
            // The plain QP first (smaller, and its multipliers are exact);
            // the elastic QP only when Clarabel finds the plain one infeasible.
            let load = |qp: &mut ElasticQp, rho: f64| {
                qp.set_hessian(&b_model);
                qp.set_cost(&der.grad, rho);
                qp.set_jacobians(&der.jac_eq, &der.jac_ineq);
                qp.set_rhs(&cur.c_eq, &cur.c_ineq, &cur.x, &lo, &hi);
            };

            // ── solve QP ───────────────────────────────────────────────────
            load(&mut plain, rho);
            // Infeasible, or a numerical failure (a nearly inconsistent
            // linearisation gives huge, badly scaled steps): go elastic.
            let use_elastic = plain.solve(&mut counts).is_err();
            let qp: &mut ElasticQp = if use_elastic {
                let qp = elastic.get_or_insert_with(|| {
                    ElasticQp::new(
                        n,
                        m_e,
                        m_i,
                        sparsity.as_deref(),
                        &lo,
                        &hi,
                        true,
                        st.reuse_qp_solver,
                        QpMethods {
                            dual_active_set: st.dual_active_set_elastic_qp,
                            ..QpMethods::default()
                        },
                    )
                });
                // rho is not raised to the plain QP's multipliers: near an
                // inconsistent linearisation those are huge and meaningless;
                // the steering rule below raises rho when the step needs it.
                load(qp, rho);
                if qp.solve(&mut counts).is_err() {
                    // A badly conditioned model Hessian is the usual cause:
                    // retry once from the identity before giving up.
                    b_model.fill_with_identity();
                    bfgs = DampedBfgs::new(n);
                    qp.set_hessian(&b_model);
                    if let Err(e) = qp.solve(&mut counts) {
                        return stop_with!(SqpStatus::QpFailure {
                            status: e.into_status(),
                        });
                    }
                }
                qp
            } else {
                &mut plain
            };
            let lin = |d: &[f64]| {
                kkt::linearised_violation(
                    &cur.c_eq,
                    &der.jac_eq,
                    &cur.c_ineq,
                    &der.jac_ineq,
                    d,
                    pattern,
                    &mut products.borrow_mut(),
                )
            };
            let mut h_lin = lin(&qp.d);
            let mut stationary_violation = false;
            // Slack of "linearisation satisfied" for the interior-point QP.
            let lin_tol = 0.1 * st.tol_feasibility;
            if use_elastic && h_lin > lin_tol && h - h_lin < 0.1 * h {
                // Feasibility QP: how far can the linearised violation go?
                qp.set_cost(&zeros, st.rho_max);
                let h_inf = match qp.solve(&mut counts) {
                    Ok(()) => lin(&qp.d),
                    Err(e) => {
                        let status = e.into_status();
                        return stop_with!(SqpStatus::QpFailure { status });
                    }
                };
                // Stationary ℓ1 violation at two consecutive iterates: one
                // alone may be a critical point the objective moves us off
                // (x² ≥ 1 linearised at x = 0).
                stationary_violation =
                    h > st.tol_feasibility && h - h_inf <= st.tol_infeasibility * h.max(1.0);
                if stationary_violation && infeasible_streak >= 1 {
                    let worst = cur.worst_violations(&lo, &hi, st.tol_feasibility);
                    return stop_with!(SqpStatus::LocallyInfeasible { worst });
                }
                // Raise rho until the step achieves a tenth of the possible reduction.
                let mut resolved = false;
                while rho < st.rho_max && h - h_lin < 0.1 * (h - h_inf) {
                    rho = (rho * 10.0).min(st.rho_max);
                    qp.set_cost(&der.grad, rho);
                    if let Err(e) = qp.solve(&mut counts) {
                        return stop_with!(SqpStatus::QpFailure {
                            status: e.into_status(),
                        });
                    }
                    resolved = true;
                    h_lin = lin(&qp.d);
                }
                if !resolved {
                    // the feasibility QP overwrote the step: re-solve with the real cost
                    qp.set_cost(&der.grad, rho);
                    if let Err(e) = qp.solve(&mut counts) {
                        return stop_with!(SqpStatus::QpFailure {
                            status: e.into_status(),
                        });
                    }
                    h_lin = lin(&qp.d);
                }
            }
            infeasible_streak = if stationary_violation {
                infeasible_streak + 1
            } else {
                0
            };
            d.copy_from_slice(&qp.d);
            if kkt_met && st.relative_termination {
                let longest = d
                    .iter()
                    .zip(&cur.x)
                    .fold(0.0f64, |m, (d, x)| m.max(d.abs() / x.abs().max(1.0)));
                if longest <= st.tol_stationarity.sqrt() {
                    leave_saddle!();
                    return stop_with!(SqpStatus::Converged);
                }
            }
            lambda_eq_qp.copy_from_slice(&qp.lambda_eq);
            lambda_ineq_qp.copy_from_slice(&qp.lambda_ineq);
            mu_qp.copy_from_slice(&qp.mu_bounds);

            // ── line search on the l1 merit phi = f + Σ nu_i |c_i| ─────────
            // Powell's weights: nu_i = max(|lambda_i|, (nu_i + |lambda_i|) / 2).
            // They never fall below the multipliers (so d is a descent
            // direction) but may decrease towards them: a fixed large
            // penalty lets constraint curvature swamp the objective's
            // decrease on degenerate problems and stalls the line search.
            for (nu, l) in nu_eq
                .iter_mut()
                .zip(&lambda_eq_qp)
                .chain(nu_ineq.iter_mut().zip(&lambda_ineq_qp))
            {
                *nu = if first_weights {
                    l.abs()
                } else {
                    l.abs().max(0.5 * (*nu + l.abs()))
                };
            }
            first_weights = false;
            let merit =
                |p: &Point| p.f + kkt::weighted_violation(&p.c_eq, &p.c_ineq, &nu_eq, &nu_ineq);
            let phi = merit(&cur);
            let g_d: f64 = der.grad.iter().zip(&d).map(|(g, d)| g * d).sum();
            let w_lin = kkt::weighted_linearised_violation(
                &cur.c_eq,
                &der.jac_eq,
                &cur.c_ineq,
                &der.jac_ineq,
                &nu_eq,
                &nu_ineq,
                &d,
                pattern,
                &mut products.borrow_mut(),
            );
            let w_now = kkt::weighted_violation(&cur.c_eq, &cur.c_ineq, &nu_eq, &nu_ineq);
            let delta = (g_d + w_lin - w_now).min(0.0);
            // Merit differences below round-off of phi cannot be resolved.
            let noise = 10.0 * f64::EPSILON * phi.abs().max(1.0);
            alpha = 1.0;
            used_soc = false;
            let mut last_nan: Option<Error> = None;
            let accepted = loop {
                for j in 0..n {
                    trial.x[j] = (cur.x[j] + alpha * d[j]).clamp(lo[j], hi[j]);
                }
                let bad = evaluate_values(problem, &mut trial, &mut counts)?;
                let phi_trial = if bad.is_some() {
                    f64::INFINITY
                } else {
                    merit(&trial)
                };
                if bad.is_some() {
                    last_nan = bad;
                }
                if phi_trial <= phi + st.armijo * alpha * delta + noise {
                    break true;
                }
                if alpha == 1.0 && st.second_order_correction && m_e + m_i > 0 && last_nan.is_none()
                {
                    // Second-order correction: keep the linearisation's
                    // Jacobian but use the constraint values at x + d.
                    for i in 0..m_e {
                        let jd = kkt::row_times(&der.jac_eq, eq_rows, i, &d);
                        c_eq_soc[i] = trial.c_eq[i] - jd;
                    }
                    for i in 0..m_i {
                        let jd = kkt::row_times(&der.jac_ineq, ineq_rows, i, &d);
                        c_ineq_soc[i] = trial.c_ineq[i] - jd;
                    }
                    qp.set_rhs(&c_eq_soc, &c_ineq_soc, &cur.x, &lo, &hi);
                    if qp.solve(&mut counts).is_ok() {
                        for j in 0..n {
                            trial.x[j] = (cur.x[j] + qp.d[j]).clamp(lo[j], hi[j]);
                        }
                        if evaluate_values(problem, &mut trial, &mut counts)?.is_none() {
                            let phi_soc = merit(&trial);
                            if phi_soc <= phi + st.armijo * delta + noise {
                                used_soc = true;
                                lambda_eq_qp.copy_from_slice(&qp.lambda_eq);
                                lambda_ineq_qp.copy_from_slice(&qp.lambda_ineq);
                                mu_qp.copy_from_slice(&qp.mu_bounds);
                                break true;
                            }
                        }
                    }
                }
                alpha *= st.backtrack;
                if alpha < st.alpha_min {
                    break false;
                }
            };
            if !accepted {
                if let Some(e) = last_nan {
                    return Err(e);
                }
                return stop_with!(SqpStatus::LineSearchFailure);
            }
            lambda_eq.copy_from_slice(&lambda_eq_qp);
            lambda_ineq.copy_from_slice(&lambda_ineq_qp);
            mu.copy_from_slice(&mu_qp);

            // ── evaluate derivatives at x_{k+1} ────────────────────────────
            // ∇L(x_k, λ_{k+1}) first, while the old derivatives are still here.
            kkt::lagrangian_gradient(
                &der.grad,
                &der.jac_eq,
                &der.jac_ineq,
                &lambda_eq,
                &lambda_ineq,
                &mut grad_lagrangian,
                pattern,
            );
            for j in 0..n {
                s[j] = trial.x[j] - cur.x[j];
                y[j] = -grad_lagrangian[j];
            }
            std::mem::swap(&mut cur, &mut trial);
            evaluate_derivatives(problem, &cur.x, &mut der, &mut counts)?;
            step_norm = s.amax();
            let x_scale = cur.x.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            if step_norm <= 1e-15 * x_scale {
                tiny_steps += 1;
            } else {
                tiny_steps = 0;
            }

            // ── update Hessian ─────────────────────────────────────────────
            // Repeated short steps mean the model no longer fits: restart
            // BFGS from a scaled identity rather than crawl.
            short_steps = if alpha < 1e-2 { short_steps + 1 } else { 0 };
            if !user_hessian && short_steps >= 2 {
                b_model.fill_with_identity();
                bfgs = DampedBfgs::new(n);
                short_steps = 0;
            }
            if !user_hessian {
                kkt::lagrangian_gradient(
                    &der.grad,
                    &der.jac_eq,
                    &der.jac_ineq,
                    &lambda_eq,
                    &lambda_ineq,
                    &mut grad_lagrangian,
                    pattern,
                );
                for j in 0..n {
                    y[j] += grad_lagrangian[j];
                }
                bfgs.update(&mut b_model, &s, &y);
            }
            iteration += 1;
            problem.iteration_done(iteration, &cur.x, cur.f)?;
        }
    }
}

/// How many times one solve may step off a saddle (each escape strictly
/// decreases the merit function, so this only bounds the work).
const MAX_SADDLE_ESCAPES: usize = 20;

/// A point that passed the KKT test, with what [`escape_saddle`] needs.
/// Records this iteration's ℓ1 violation `h` and tells whether the solve
/// stalls ([`SqpSettings::stall_stop`]): `h` above the threshold and not
/// below `(1 − decrease)` times its value `iterations` iterations ago.
fn stalled(st: &SqpSettings, violations: &mut Vec<f64>, h: f64) -> bool {
    let Some(stall) = &st.stall_stop else {
        return false;
    };
    violations.push(h);
    let k = violations.len();
    h > stall.above
        && k > stall.iterations
        && h > (1.0 - stall.decrease) * violations[k - 1 - stall.iterations]
}

struct Candidate<'a> {
    point: &'a Point,
    der: &'a Derivatives,
    lambda_eq: &'a [f64],
    lambda_ineq: &'a [f64],
    mu: &'a [f64],
    nu_eq: &'a [f64],
    nu_ineq: &'a [f64],
    lo: &'a [f64],
    hi: &'a [f64],
}

/// The second-order check of [`SqpSettings::escape_saddles`] at a KKT
/// point; returns whether `trial` holds a better point to continue from.
///
/// The constraints that hold at the candidate are split by their
/// multipliers: *strong* (equalities, and active inequalities and bounds
/// with a multiplier above `1e-6 · max(1, ‖λ‖∞)`) must stay active,
/// *weak* (active with a zero multiplier) need only stay feasible. If the
/// Lagrangian's Hessian has negative curvature `κ` along a direction `d`
/// allowed by both ([`negative_curvature`]), the point is not a local
/// minimum, whatever the first-order test said (HS033's `(0, 0, 2)`: `x₂`
/// sits on its bound with a zero multiplier and `∇²L` is negative along
/// it). The step goes to `x + t d` and then back onto the strong
/// constraints by minimum-norm Gauss–Newton corrections with their
/// Jacobian at `x` (an arc `x + t d + O(t²)`, along which
/// `L` falls by `½ t² |κ|`); it is accepted when the ℓ1 merit
/// function (weights at least the multipliers) falls by a fraction of
/// that, halving `t` from `max(1, ‖x‖∞)` otherwise. No decrease for any
/// `t`: the point is returned as the solution.
fn escape_saddle<P: Problem + ?Sized>(
    problem: &P,
    at: &Candidate<'_>,
    trial: &mut Point,
    counts: &mut EvaluationCounts,
) -> Result<bool> {
    let cur = at.point;
    let n = cur.x.len();
    let mut hess = DMatrix::zeros(n, n);
    match problem.lagrangian_hessian(&cur.x, at.lambda_eq, at.lambda_ineq, &mut hess) {
        Some(r) => {
            counts.hessian += 1;
            r?;
        }
        None => return Ok(false),
    }
    if hess.iter().any(|v| !v.is_finite()) {
        return Ok(false);
    }
    hess = (&hess + hess.transpose()) * 0.5;
    let big = at
        .lambda_eq
        .iter()
        .chain(at.lambda_ineq)
        .chain(at.mu)
        .fold(1.0f64, |m, v| m.max(v.abs()));
    let strong_multiplier = 1e-6 * big;
    let row = |jac: &DMatrix<f64>, i: usize| DVector::from_iterator(n, jac.row(i).iter().copied());
    let unit = |j: usize, sign: f64| {
        let mut e = DVector::zeros(n);
        e[j] = sign;
        e
    };
    // Strong rows with the function whose value the correction drives to zero.
    enum Kept {
        Equality(usize),
        Inequality(usize),
        Bound,
    }
    let mut strong = Vec::new();
    let mut kept = Vec::new();
    let mut weak = Vec::new();
    for i in 0..cur.c_eq.len() {
        strong.push(row(&at.der.jac_eq, i));
        kept.push(Kept::Equality(i));
    }
    for i in 0..cur.c_ineq.len() {
        let c = cur.c_ineq[i];
        if c > 1e-6 * (1.0 + c.abs()) {
            continue;
        }
        if at.lambda_ineq[i] > strong_multiplier {
            strong.push(row(&at.der.jac_ineq, i));
            kept.push(Kept::Inequality(i));
        } else {
            weak.push(row(&at.der.jac_ineq, i));
        }
    }
    for j in 0..n {
        let tol = 1e-8 * (1.0 + cur.x[j].abs());
        for (on_bound, sign) in [
            (cur.x[j] - at.lo[j] <= tol, 1.0),
            (at.hi[j] - cur.x[j] <= tol, -1.0),
        ] {
            if !on_bound {
                continue;
            }
            if at.mu[j].abs() > strong_multiplier {
                strong.push(unit(j, sign));
                kept.push(Kept::Bound);
            } else {
                weak.push(unit(j, sign));
            }
        }
    }
    let tol = 1e-6 * hess.amax().max(1.0);
    let Some((d, kappa)) = negative_curvature(&hess, &strong, &weak, tol) else {
        return Ok(false);
    };
    // The strong rows' Jacobian, for the corrections back onto them.
    let mut a = DMatrix::zeros(strong.len(), n);
    for (i, r) in strong.iter().enumerate() {
        a.set_row(i, &r.transpose());
    }
    let a_pinv = if strong.is_empty() {
        DMatrix::zeros(n, 0)
    } else {
        match a.clone().pseudo_inverse(1e-12 * a.amax().max(1.0)) {
            Ok(p) => p,
            Err(_) => return Ok(false),
        }
    };
    let weight = |nu: &[f64], l: &[f64], i: usize| nu[i].max(l[i].abs());
    let merit = |p: &Point| {
        let mut phi = p.f;
        for i in 0..p.c_eq.len() {
            phi += weight(at.nu_eq, at.lambda_eq, i) * p.c_eq[i].abs();
        }
        for i in 0..p.c_ineq.len() {
            phi += weight(at.nu_ineq, at.lambda_ineq, i) * (-p.c_ineq[i]).max(0.0);
        }
        phi
    };
    let phi = merit(cur);
    let noise = 10.0 * f64::EPSILON * phi.abs().max(1.0);
    let mut t = cur.x.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    let mut residual = DVector::zeros(strong.len());
    for _ in 0..40 {
        for j in 0..n {
            trial.x[j] = (cur.x[j] + t * d[j]).clamp(at.lo[j], at.hi[j]);
        }
        let mut ok = evaluate_values(problem, trial, counts)?.is_none();
        // Back onto the strong constraints (bounds stay put: d keeps them).
        for _ in 0..3 {
            if !ok || strong.is_empty() {
                break;
            }
            for (r, k) in residual.iter_mut().zip(&kept) {
                *r = match *k {
                    Kept::Equality(i) => trial.c_eq[i],
                    Kept::Inequality(i) => trial.c_ineq[i],
                    Kept::Bound => 0.0,
                };
            }
            if residual.amax() <= 1e-14 {
                break;
            }
            let step = &a_pinv * &residual;
            for j in 0..n {
                trial.x[j] = (trial.x[j] - step[j]).clamp(at.lo[j], at.hi[j]);
            }
            ok = evaluate_values(problem, trial, counts)?.is_none();
        }
        if ok && merit(trial) < phi - 1e-4 * 0.5 * t * t * kappa.abs() - noise {
            return Ok(true);
        }
        t *= 0.5;
        if t < 1e-8 {
            break;
        }
    }
    Ok(false)
}

/// Checks a problem's Jacobian structure: one sorted list of distinct rows
/// below `rows` per variable.
fn check_sparsity(sparsity: Option<&[Vec<usize>]>, n: usize, rows: usize) -> Result<()> {
    let Some(columns) = sparsity else {
        return Ok(());
    };
    if columns.len() != n {
        return Err(Error::invalid(
            "problem.jacobian_sparsity",
            format!("must list {n} columns, got {}", columns.len()),
        ));
    }
    for (j, column) in columns.iter().enumerate() {
        let sorted = column.windows(2).all(|w| w[0] < w[1]);
        if !sorted || column.last().is_some_and(|&r| r >= rows) {
            return Err(Error::invalid(
                format!("problem.jacobian_sparsity[{j}]"),
                format!("must be increasing rows below {rows}"),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::first_non_finite_index;

    /// The blocked search finds the first non-finite value wherever it is
    /// (in a block, in the remainder, among several), as the plain search
    /// does, and none in finite values.
    #[test]
    fn blocked_search_finds_the_first_non_finite_value() {
        for len in 0..40 {
            let finite: Vec<f64> = (0..len).map(|i| i as f64 - 7.5).collect();
            assert_eq!(first_non_finite_index(&finite), None);
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                for first in 0..len {
                    for second in [None, Some(first + 1), Some(len - 1)] {
                        let mut values = finite.clone();
                        values[first] = bad;
                        if let Some(k) = second.filter(|&k| k < len) {
                            values[k] = f64::NAN;
                        }
                        let plain = values.iter().position(|v| !v.is_finite());
                        assert_eq!(first_non_finite_index(&values), plain, "len {len}");
                    }
                }
            }
        }
    }
}
