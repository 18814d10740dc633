//! One step of the planner: the adjacent-configuration problem of SPEC §3
//! (seed 001 eq. 11), solved by SQP and verified before it counts.
//!
//! [`solve_adjacent`] reads as the stages, one file each:
//! `start.rs` (where the SQP starts) → [`certificate`] (is the attempt
//! provably hopeless?) → `rows.rs` (which inequality rows the NLP holds) →
//! `problem.rs` (the NLP itself) → rounds (re-solve while rows come back or
//! a dip is found) → [`verify`] (SPEC §3's checks, shared with the
//! connections). [`outcome`] holds the typed result.

mod bounds;
pub mod certificate;
mod dense;
pub mod outcome;
mod problem;
mod rows;
mod start;
pub mod verify;

pub use certificate::NodeCertificate;
pub use outcome::{Rejection, StepConstraint, StepResult, StepStatus, Violation};
pub use verify::{verify_connection, verify_motion, LeverScratch, Verdict, Verified};

use crate::algorithm::{forward_kinematics, point_position, Data};
use crate::collision::Scene;
use crate::error::{check_finite, check_positive, Error, Result};
use crate::model::{Model, NamedPoint};
use crate::optim::{Sqp, SqpResult, SqpSettings, SqpStatus, StallStop};
use crate::trajectory::{torque_ratio, TorqueSamples};
use certificate::PositionChain;
use nalgebra::Vector3;
use problem::AdjacentProblem;
use rows::{nearby_pairs, ActiveRows};
use std::time::Instant;

/// Settings of one adjacent-configuration solve.
#[derive(Debug, Clone, PartialEq)]
pub struct AdjacentSettings {
    /// Weights `A, B, C ≥ 0` of the objective `A·t² + B‖q_f − q‖² + C Σ‖Δp_i‖²`.
    pub weights: [f64; 3],
    /// Torque samples `N_s ≥ 2` along the cubic.
    pub torque_samples: usize,
    /// Clearance margin `δ ≥ 0` (m).
    pub margin: f64,
    /// The obstacles' smallest characteristic dimension `r_min` (m).
    pub r_min: f64,
    /// Part–obstacle pairs whose clearance at the start of the step exceeds
    /// this (m) are left out of the NLP; the dense check still covers them.
    pub activation_distance: f64,
    /// Extra solves allowed when the dense check finds a dip between samples.
    pub extra_rounds: usize,
    /// Settings of the SQP solver. Without a `stall_stop` of its own, an
    /// arm that has obstacles but no certificates gets
    /// [`UNCERTIFIED_STALL_STOP`] (see [`StepContext::new`]).
    pub sqp: SqpSettings,
    /// Prove hopeless attempts infeasible before solving them
    /// ([`certificate`]; default on). Off, every attempt is solved: the
    /// converged set, the nodes and the path are the same either way.
    pub shortcuts: bool,
}

impl Default for AdjacentSettings {
    fn default() -> Self {
        AdjacentSettings {
            weights: [1.0, 1.0, 1.0],
            torque_samples: 21,
            margin: 0.0,
            r_min: 0.16,
            activation_distance: 0.25,
            extra_rounds: 3,
            sqp: SqpSettings {
                max_iterations: 100,
                tol_stationarity: 1e-6,
                tol_feasibility: 1e-8,
                tol_complementarity: 1e-6,
                // The step QPs (7 variables, tens of rows), plain and
                // elastic, are answered exactly by the dual active-set
                // method at a fraction of an interior-point solve
                // (BENCHMARKS.md, "Planning speed").
                dual_active_set_qp: true,
                dual_active_set_elastic_qp: true,
                ..SqpSettings::default()
            },
            shortcuts: true,
        }
    }
}

impl AdjacentSettings {
    /// Checks every field, naming the bad one.
    pub fn validate(&self) -> Result<()> {
        check_finite("weights", &self.weights)?;
        if self.weights.iter().any(|w| *w < 0.0) {
            return Err(Error::invalid("weights", "must be >= 0"));
        }
        crate::error::check_count(
            "torque_samples",
            self.torque_samples,
            2,
            crate::trajectory::MAX_TORQUE_SAMPLES,
            "each sample is an inverse-dynamics evaluation in every iteration of every step",
        )?;
        if !(self.margin.is_finite() && self.margin >= 0.0) {
            return Err(Error::invalid(
                "margin",
                format!("must be finite and >= 0, got {}", self.margin),
            ));
        }
        check_positive("r_min", self.r_min)?;
        if self.activation_distance.is_nan() || self.activation_distance < 0.0 {
            return Err(Error::invalid("activation_distance", "must be >= 0"));
        }
        self.sqp.validate()
    }
}

/// The stall stop of the step solves of an arm without certificates
/// ([`StepContext::new`]): the ℓ1 violation above 1e-4 and not 10 % lower
/// than 10 iterations before.
pub const UNCERTIFIED_STALL_STOP: StallStop = StallStop {
    iterations: 10,
    decrease: 0.1,
    above: 1e-4,
};

/// What one step needs that does not change from step to step: the robot,
/// the obstacles, the tracked and significant points.
#[derive(Debug, Clone)]
pub struct StepContext<'a> {
    /// The robot.
    pub model: &'a Model,
    /// The obstacles (`None` for a free workspace).
    pub scene: Option<&'a Scene>,
    /// The tracked point: body and position in the body frame.
    pub tracked: (usize, Vector3<f64>),
    /// The significant points of condition 2, with their names.
    pub significant: Vec<NamedPoint>,
    /// Settings.
    pub settings: AdjacentSettings,
    /// The joints that place the tracked point, for certificates (`None`
    /// when none apply).
    pub(crate) chain: Option<PositionChain>,
}

impl<'a> StepContext<'a> {
    /// The context for `model`'s tracked and significant points.
    pub fn new(
        model: &'a Model,
        scene: Option<&'a Scene>,
        settings: AdjacentSettings,
    ) -> Result<Self> {
        settings.validate()?;
        let tracked_name = model
            .tracked_point
            .as_deref()
            .ok_or_else(|| Error::invalid("robot.tracked", "the robot names no tracked point"))?;
        let tracked = model.point(tracked_name)?;
        let significant = model
            .significant_points
            .iter()
            .map(|name| model.point(name).cloned())
            .collect::<Result<Vec<_>>>()?;
        if let Some(scene) = scene {
            if scene.dof() != model.dof() {
                return Err(Error::invalid("scene", "was built for another robot"));
            }
        }
        let mut ctx = StepContext {
            model,
            scene,
            tracked: (tracked.body, tracked.at),
            significant,
            settings,
            chain: None,
        };
        ctx.chain = PositionChain::new(&ctx)?;
        // Among obstacles, an arm without certificates (its tracked point
        // placed by more than three joints: the UR5, the Panda) pays every
        // hopeless attempt in full, 37–64 SQP iterations of elastic QPs;
        // its solves give up once the violation stalls instead.
        if ctx.scene.is_some() && ctx.chain.is_none() && ctx.settings.sqp.stall_stop.is_none() {
            ctx.settings.sqp.stall_stop = Some(UNCERTIFIED_STALL_STOP);
        }
        Ok(ctx)
    }

    /// The significant points' positions at `q`.
    pub fn significant_positions(&self, data: &mut Data, q: &[f64]) -> Result<Vec<Vector3<f64>>> {
        forward_kinematics(self.model, data, q)?;
        Ok(self
            .significant
            .iter()
            .map(|p| point_position(data, p.body, &p.at))
            .collect())
    }

    /// The tracked point's position at `q`.
    pub fn tracked_position(&self, data: &mut Data, q: &[f64]) -> Result<Vector3<f64>> {
        forward_kinematics(self.model, data, q)?;
        Ok(point_position(data, self.tracked.0, &self.tracked.1))
    }
}

/// Solves one adjacent-configuration attempt from `q_from` towards the
/// workspace point `target` (SPEC §3): start, certificate, rows, rounds of
/// SQP, verification. A converged NLP is solved again while left-out rows
/// come back (`ActiveRows::readmit` in `rows.rs`) or the dense check finds a dip
/// between the samples (at most `extra_rounds` extra rounds in all).
pub fn solve_adjacent(
    ctx: &StepContext<'_>,
    q_from: &[f64],
    target: &Vector3<f64>,
    q_goal: &[f64],
) -> Result<StepResult> {
    let started = Instant::now();
    let model = ctx.model;
    let n = model.dof();
    check_attempt(model, q_from, q_goal, target)?;
    let settings = &ctx.settings;
    let mut data = Data::new(model);
    let mut samples = TorqueSamples::new(settings.torque_samples, n)?;
    let finish = |mut r: StepResult| {
        r.seconds = started.elapsed().as_secs_f64();
        Ok(r)
    };

    // ── Start ──
    let significant_from = ctx.significant_positions(&mut data, q_from)?;
    let pairs = nearby_pairs(ctx, &data);
    let q0 = start::damped_least_squares_start(ctx, &mut data, q_from, target)?;

    // ── Certificate: is the attempt hopeless whatever the solver does? ──
    if let Some(c) = certificate(ctx, &mut data, q_from, &significant_from, target, &q0)? {
        return finish(StepResult::unsolved(q_from, StepStatus::Certified(c), 0.0));
    }
    let u0 = start::closed_form_u(model, &mut data, &mut samples, q_from, &q0)?;
    let mut rows = ActiveRows::new(ctx, &mut data, &samples, q_from, &q0, u0, pairs)?;
    let sqp = Sqp::new(settings.sqp.clone())?;
    let mut x: Vec<f64> = q0.iter().copied().chain([1.0]).collect();
    let mut iterations = 0;

    loop {
        // ── Solve this round's NLP ──
        let problem = AdjacentProblem::new(
            ctx,
            q_from,
            q_goal,
            *target,
            significant_from.clone(),
            rows.torque().to_vec(),
            rows.clearance(),
            u0,
        );
        let first_round = rows.extra_rounds() == 0;
        let result = solve_round(&sqp, &problem, &x, q_from, first_round, &mut iterations)?;
        x.clone_from(&result.x);
        let q = &x[..n];
        let mut outcome = StepResult::converged_to(q, result.objective, iterations);
        if !result.status.is_converged() {
            outcome.status = sqp_failure(&problem, result.status);
            return finish(outcome);
        }

        // ── Rows that come back ──
        let u = x[n] * problem.u_scale();
        if rows
            .readmit(ctx, &mut data, &mut samples, q_from, q, u)?
            .is_some()
        {
            continue;
        }

        // ── Verification (SPEC §3) ──
        // The row check above left the torques of q_from → q in `samples`.
        let verdict = verify::verify_with_samples(
            ctx,
            &mut data,
            &mut samples,
            q_from,
            &significant_from,
            q,
            Some(target),
            true,
        )?;
        if let Some(outcome) = judge(ctx, &mut data, &mut rows, q_from, verdict, u, outcome)? {
            return finish(outcome);
        }
    }
}

/// The configurations and the target of an attempt, checked.
fn check_attempt(
    model: &Model,
    q_from: &[f64],
    q_goal: &[f64],
    target: &Vector3<f64>,
) -> Result<()> {
    model.check_configuration("q_from", q_from)?;
    model.check_configuration("q_goal", q_goal)?;
    check_finite("target", target.as_slice())
}

/// The proof that the attempt is hopeless, when the shortcuts are on, a
/// chain applies and the proof succeeds (`q0` is the step's start guess,
/// the witness that may show at once that none exists).
fn certificate(
    ctx: &StepContext<'_>,
    data: &mut Data,
    q_from: &[f64],
    significant_from: &[Vector3<f64>],
    target: &Vector3<f64>,
    q0: &[f64],
) -> Result<Option<NodeCertificate>> {
    match (&ctx.chain, ctx.settings.shortcuts) {
        (Some(chain), true) => chain.certify(ctx, data, q_from, significant_from, target, q0),
        _ => Ok(None),
    }
}

/// The attempt's result after the verification's `verdict` on a
/// converged NLP (at `u = 1/T²`), or `None` when a dip between the sample
/// poses was found: that pose is constrained too (in `rows`) and the NLP
/// solved again.
fn judge(
    ctx: &StepContext<'_>,
    data: &mut Data,
    rows: &mut ActiveRows,
    q_from: &[f64],
    verdict: Verdict,
    u: f64,
    mut outcome: StepResult,
) -> Result<Option<StepResult>> {
    match verdict {
        Verdict::Verified(v) => verified(ctx, data, q_from, &v, u, outcome).map(Some),
        Verdict::Rejected(Rejection::Clearance { s, pair, .. }) if rows.add_dip(ctx, s, pair) => {
            Ok(None)
        }
        Verdict::Rejected(r) => {
            if let Rejection::Clearance { distance, .. } = r {
                outcome.clearance = distance;
            }
            outcome.status = StepStatus::Rejected(r);
            Ok(Some(outcome))
        }
    }
}

/// A converged step whose motion passed the SPEC §3 verification `v`, at
/// `u = 1/T²` of the NLP: its time and clearance are the verification's,
/// its torque ratio is measured on a grid 10× finer than the NLP's, and its
/// objective holds the verified time instead of the NLP's.
fn verified(
    ctx: &StepContext<'_>,
    data: &mut Data,
    q_from: &[f64],
    v: &Verified,
    u: f64,
    mut outcome: StepResult,
) -> Result<StepResult> {
    let settings = &ctx.settings;
    let time = v.timing.time;
    outcome.time = time;
    outcome.clearance = v.clearance;
    outcome.torque_ratio = torque_ratio(
        ctx.model,
        data,
        q_from,
        &outcome.q,
        time,
        10 * (settings.torque_samples - 1) + 1,
    )?;
    let w = settings.weights[0];
    // The same expression as the NLP's objective with T² for 1/u.
    outcome.objective = outcome.objective - w / u + w * time * time;
    Ok(outcome)
}

/// A first-round solve that stalled ([`UNCERTIFIED_STALL_STOP`]) with a
/// constraint still violated by more than this is not retried from the
/// step's start configuration: the retry solves the same NLP from farther
/// off the target, and on the UR5 and Panda benchmarks it never converged
/// after such a stall (21 of 21 retries failed, 13 SQP iterations each on
/// average, a third of those attempts' time; the one retry that converged
/// followed a stall 2.4e-4 from feasibility). Only arms without
/// certificates have the stall stop, so the PUMA's solves are unchanged.
pub const STALL_RETRY_VIOLATION: f64 = 1e-3;

/// One round's SQP solve from `x`; in the first round a failure is retried
/// from the configuration the step starts from (which satisfies every
/// constraint but the target), and the better of the two kept — unless the
/// solve stalled far from feasibility ([`STALL_RETRY_VIOLATION`]).
fn solve_round(
    sqp: &Sqp,
    problem: &AdjacentProblem<'_, '_>,
    x: &[f64],
    q_from: &[f64],
    first_round: bool,
    iterations: &mut usize,
) -> Result<SqpResult> {
    let mut result = sqp.solve(problem, x)?;
    *iterations += result.iterations;
    let hopeless_stall = matches!(result.status, SqpStatus::StalledInfeasibility { .. })
        && result.max_violation > STALL_RETRY_VIOLATION;
    if !result.status.is_converged() && first_round && !hopeless_stall {
        let from_start: Vec<f64> = q_from.iter().copied().chain([1.0]).collect();
        let retry = sqp.solve(problem, &from_start)?;
        *iterations += retry.iterations;
        if retry.status.is_converged() || retry.max_violation < result.max_violation {
            result = retry;
        }
    }
    Ok(result)
}

/// The step status of an SQP that did not converge.
fn sqp_failure(problem: &AdjacentProblem<'_, '_>, status: SqpStatus) -> StepStatus {
    match status {
        SqpStatus::LocallyInfeasible { worst } => StepStatus::Infeasible(
            worst
                .iter()
                .take(3)
                .map(|(c, by)| Violation {
                    constraint: problem.describe(c),
                    by: *by,
                })
                .collect(),
        ),
        other => StepStatus::Stopped(other),
    }
}
