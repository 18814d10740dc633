//! What one attempt returns ([`StepResult`]) and why it failed, as types
//! ([`StepStatus`], [`Rejection`], [`StepConstraint`]): the report groups
//! failures by [`StepStatus::kind`], so rewording a message changes no count.

use super::certificate::NodeCertificate;
use crate::optim::SqpStatus;
use std::fmt;

/// A constraint of the step NLP, named for failure reports.
#[derive(Debug, Clone, PartialEq)]
pub enum StepConstraint {
    /// The tracked point on the target, along axis 0, 1, 2 (x, y, z).
    Target {
        /// Axis index.
        axis: usize,
    },
    /// Condition 2 at a significant point.
    Condition2 {
        /// The point's name.
        point: String,
    },
    /// A torque limit at a sample of the cubic.
    Torque {
        /// The joint's name.
        joint: String,
        /// Upper (true) or lower limit.
        upper: bool,
        /// The sample's `s`.
        s: f64,
    },
    /// A part's clearance to an obstacle at pose `s`.
    Clearance {
        /// The robot part's name.
        part: String,
        /// The obstacle's index.
        obstacle: usize,
        /// The pose's `s`.
        s: f64,
    },
    /// A joint's position limit.
    JointLimit {
        /// The joint's name.
        joint: String,
    },
    /// The bounds of `u = 1/t²` (motion times from 1 ms to 100 s).
    TimeBounds,
    /// A joint's velocity limit at the cubic's peak (`1.5·|Δq|/t`).
    Velocity {
        /// The joint's name.
        joint: String,
    },
}

impl StepConstraint {
    /// The kind of constraint, without its numbers or names.
    pub fn kind(&self) -> &'static str {
        match self {
            StepConstraint::Target { .. } => "tracked point on target",
            StepConstraint::Condition2 { .. } => "condition 2",
            StepConstraint::Torque { .. } => "torque limit",
            StepConstraint::Clearance { .. } => "clearance",
            StepConstraint::JointLimit { .. } => "joint limit",
            StepConstraint::TimeBounds => "motion time bounds",
            StepConstraint::Velocity { .. } => "velocity limit",
        }
    }
}

impl fmt::Display for StepConstraint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StepConstraint::Target { axis } => write!(
                f,
                "tracked point on target ({})",
                ["x", "y", "z"].get(*axis).unwrap_or(&"?")
            ),
            StepConstraint::Condition2 { point } => write!(f, "condition 2 at point '{point}'"),
            StepConstraint::Torque { joint, upper, s } => write!(
                f,
                "{} torque limit of joint '{joint}' at s = {s:.2}",
                if *upper { "upper" } else { "lower" }
            ),
            StepConstraint::Clearance { part, obstacle, s } => {
                write!(
                    f,
                    "clearance of '{part}' to obstacle {obstacle} at s = {s:.2}"
                )
            }
            StepConstraint::JointLimit { joint } => write!(f, "limit of joint '{joint}'"),
            StepConstraint::TimeBounds => write!(f, "motion time bounds"),
            StepConstraint::Velocity { joint } => {
                write!(f, "velocity limit of joint '{joint}' at the cubic's peak")
            }
        }
    }
}

/// Why a result the solver converged to did not pass SPEC §3's verification.
#[derive(Debug, Clone, PartialEq)]
pub enum Rejection {
    /// The tracked point is further than 1e-6 m from the target.
    TargetMiss {
        /// The distance (m).
        by: f64,
    },
    /// A significant point moved more than `r_min/2 + 1e-6` m.
    Condition2 {
        /// The point's name.
        point: String,
        /// How far it moved (m).
        moved: f64,
    },
    /// The configuration is outside the joint limits.
    JointLimits(String),
    /// No motion time exists (the robot cannot hold a pose of the motion).
    Timing(String),
    /// A torque exceeds its limit at a sample (beyond 1e-9 relative).
    Torque,
    /// The clearance dips below `margin − 1e-6` m along the motion.
    Clearance {
        /// The smallest clearance found (m).
        distance: f64,
        /// Where along the cubic.
        s: f64,
        /// The pair (part, obstacle) that dips, if known.
        pair: Option<(usize, usize)>,
    },
}

impl Rejection {
    /// The kind of rejection, without its numbers.
    pub fn kind(&self) -> &'static str {
        match self {
            Rejection::TargetMiss { .. } => "tracked point misses the target",
            Rejection::Condition2 { .. } => "condition 2",
            Rejection::JointLimits(_) => "joint limits",
            Rejection::Timing(_) => "no motion time",
            Rejection::Torque => "torque limits exceeded at a sample",
            Rejection::Clearance { .. } => "clearance below the margin",
        }
    }
}

impl fmt::Display for Rejection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Rejection::TargetMiss { by } => {
                write!(f, "tracked point misses the target by {by:.3e} m")
            }
            Rejection::Condition2 { point, moved } => {
                write!(f, "condition 2 at '{point}': moved {moved:.4} m > r_min/2")
            }
            Rejection::JointLimits(why) | Rejection::Timing(why) => write!(f, "{why}"),
            Rejection::Torque => write!(f, "torque limits exceeded at a sample"),
            Rejection::Clearance { distance, s, .. } => {
                write!(
                    f,
                    "clearance {distance:.4} m below the margin at s = {s:.3}"
                )
            }
        }
    }
}

/// A violated constraint of a locally infeasible step and by how much.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// The constraint.
    pub constraint: StepConstraint,
    /// Its violation (positive; metres, N·m scaled by the limit, or radians).
    pub by: f64,
}

/// How one attempt ended.
#[derive(Debug, Clone, PartialEq)]
pub enum StepStatus {
    /// The solver met its tolerances and the result passed verification.
    Converged,
    /// The SQP found the NLP locally infeasible; the most violated
    /// constraints, largest first (at most 3).
    Infeasible(Vec<Violation>),
    /// The SQP stopped without converging (iteration or time limit, line
    /// search or QP failure).
    Stopped(SqpStatus),
    /// The solver converged but the result failed SPEC §3's verification.
    Rejected(Rejection),
    /// The target node was proved unreachable for every attempt, whatever
    /// the source configuration (see [`NodeCertificate`]); not solved.
    Certified(NodeCertificate),
    /// The attempt could not be set up or evaluated (the error's text).
    Error(String),
}

impl StepStatus {
    /// `true` for [`StepStatus::Converged`].
    pub fn is_converged(&self) -> bool {
        matches!(self, StepStatus::Converged)
    }

    /// The kind of outcome the report groups failures by: the variant and
    /// the kind of its first constraint or rejection, never a number.
    pub fn kind(&self) -> String {
        match self {
            StepStatus::Converged => "converged".into(),
            StepStatus::Infeasible(worst) => match worst.first() {
                Some(v) => format!("locally infeasible: {}", v.constraint.kind()),
                None => "locally infeasible".into(),
            },
            StepStatus::Stopped(status) => format!("solver stopped: {}", stopped_kind(status)),
            StepStatus::Rejected(r) => format!("verification: {}", r.kind()),
            StepStatus::Certified(c) => format!("certified unreachable: {}", c.kind()),
            StepStatus::Error(_) => "error".into(),
        }
    }
}

fn stopped_kind(status: &SqpStatus) -> &'static str {
    match status {
        SqpStatus::Converged => "converged",
        SqpStatus::LocallyInfeasible { .. } => "locally infeasible",
        SqpStatus::StalledInfeasibility { .. } => "stalled infeasibility",
        SqpStatus::IterationLimit => "iteration limit",
        SqpStatus::TimeLimit => "time limit",
        SqpStatus::LineSearchFailure => "line search failure",
        SqpStatus::QpFailure { .. } => "QP failure",
    }
}

impl fmt::Display for StepStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StepStatus::Converged => write!(f, "converged"),
            StepStatus::Infeasible(worst) => {
                write!(f, "locally infeasible: ")?;
                for (i, v) in worst.iter().enumerate() {
                    let sep = if i == 0 { "" } else { "; " };
                    write!(f, "{sep}{} violated by {:.3e}", v.constraint, v.by)?;
                }
                Ok(())
            }
            StepStatus::Stopped(status) => write!(f, "solver stopped: {status:?}"),
            StepStatus::Rejected(r) => write!(f, "verification: {r}"),
            StepStatus::Certified(c) => write!(f, "certified unreachable: {c}"),
            StepStatus::Error(e) => write!(f, "{e}"),
        }
    }
}

/// The outcome of one adjacent-configuration attempt.
#[derive(Debug, Clone, PartialEq)]
pub struct StepResult {
    /// How it ended; [`StepStatus::Converged`] when it counts.
    pub status: StepStatus,
    /// The configuration found (the solver's last iterate when not converged).
    pub q: Vec<f64>,
    /// The closed-form minimum motion time for `q` (s).
    pub time: f64,
    /// The objective (seed eq. 11) at `q`.
    pub objective: f64,
    /// SQP iterations, over all verification rounds.
    pub iterations: usize,
    /// Wall time of the solve (s).
    pub seconds: f64,
    /// The largest torque ratio along the motion, densely sampled.
    pub torque_ratio: f64,
    /// The smallest clearance along the motion (m; ∞ without obstacles).
    pub clearance: f64,
}

impl StepResult {
    /// The solver met its tolerances and the result passed verification.
    pub fn converged(&self) -> bool {
        self.status.is_converged()
    }

    /// A converged NLP's step to `q` (time, torque ratio and wall time not
    /// yet known; clearance ∞ until verified).
    pub fn converged_to(q: &[f64], objective: f64, iterations: usize) -> StepResult {
        StepResult {
            status: StepStatus::Converged,
            q: q.to_vec(),
            time: f64::NAN,
            objective,
            iterations,
            seconds: 0.0,
            torque_ratio: f64::NAN,
            clearance: f64::INFINITY,
        }
    }

    /// A failed attempt that returned `q_from` unchanged (no solve, or an
    /// error), with `status`.
    pub fn unsolved(q_from: &[f64], status: StepStatus, seconds: f64) -> StepResult {
        StepResult {
            status,
            q: q_from.to_vec(),
            time: f64::NAN,
            objective: f64::NAN,
            iterations: 0,
            seconds,
            torque_ratio: f64::NAN,
            clearance: f64::NAN,
        }
    }
}
