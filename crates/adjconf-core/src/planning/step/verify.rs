//! SPEC §3's verification of a motion, one function for the steps and the
//! connections: the tracked point on its target (steps only), condition 2,
//! the joint limits, the closed-form minimum time and the torques at its
//! samples, and the clearance along the whole motion by the motion-check
//! policy of [`crate::collision::dense_clearance`] (computed as
//! `dense.rs` does: the same answer to the bit, skipping the poses and
//! parts proven not to lower it). Before this function
//! existed the connections used other tolerances (condition 2 at
//! `r_min/2 + 1e-9`); now both use the SPEC's.

pub use super::dense::LeverScratch;
use super::dense::{dense_clearance_skipping, lever_verdict, LeverVerdict, PROOF_SLACK};
use super::outcome::Rejection;
use super::StepContext;
use crate::algorithm::{forward_kinematics, point_position, Data};
use crate::collision::CLEARANCE_TOLERANCE;
use crate::error::Result;
use crate::trajectory::{minimum_time, MinimumTime, TorqueSamples};
use nalgebra::Vector3;

/// SPEC §3: the tracked point within this of its target, and condition 2
/// within `r_min/2 +` this (m).
pub const POINT_TOLERANCE: f64 = 1e-6;
/// SPEC §3: torques within their limits to this share of the limit.
pub const TORQUE_RELATIVE_TOLERANCE: f64 = 1e-9;
/// Joint limits hold to this (rad or m).
pub const JOINT_LIMIT_TOLERANCE: f64 = 1e-9;

/// A motion that passed: its closed-form minimum time and its smallest
/// clearance (∞ without obstacles).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Verified {
    /// The minimum time of the cubic (SPEC §3).
    pub timing: MinimumTime,
    /// The smallest clearance along it (m).
    pub clearance: f64,
}

/// The verdict on one motion.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// Every check holds.
    Verified(Verified),
    /// The first check that failed.
    Rejected(Rejection),
}

/// Verifies the rest-to-rest cubic `q_from → q` (SPEC §3): `from_points`
/// are the significant points at `q_from`; `target`, when given, is where
/// the tracked point must be at `q`. `samples` receives the torques of the
/// motion. The checks run cheapest first; the first failure is returned.
pub fn verify_motion(
    ctx: &StepContext<'_>,
    data: &mut Data,
    samples: &mut TorqueSamples,
    q_from: &[f64],
    from_points: &[Vector3<f64>],
    q: &[f64],
    target: Option<&Vector3<f64>>,
) -> Result<Verdict> {
    verify_with_samples(ctx, data, samples, q_from, from_points, q, target, false)
}

/// [`verify_motion`] for a caller that needs the verdict and the time
/// alone, not the clearance's value (a connection): the same verdict, but
/// where lever bounds decide the clearance's verdict (`lever_verdict` in `dense.rs`)
/// the motion-check policy does not run; the verified time comes back,
/// `None` where the motion is rejected. `scratch` holds the lever
/// verdict's buffers (the caller's, reused from connection to connection).
#[allow(clippy::too_many_arguments)]
pub fn verify_connection(
    ctx: &StepContext<'_>,
    data: &mut Data,
    samples: &mut TorqueSamples,
    scratch: &mut LeverScratch,
    q_from: &[f64],
    from_points: &[Vector3<f64>],
    q: &[f64],
) -> Result<Option<MinimumTime>> {
    let checks = Checks {
        samples_current: false,
        clearance_value: false,
    };
    Ok(
        match verify_checked(
            ctx,
            data,
            samples,
            scratch,
            q_from,
            from_points,
            q,
            None,
            checks,
        )? {
            Verdict::Verified(v) => Some(v.timing),
            Verdict::Rejected(_) => None,
        },
    )
}

/// [`verify_motion`]; with `samples_current`, `samples` already hold the
/// torques of `q_from → q` (a step's last row check computed them) and
/// are not computed again.
#[allow(clippy::too_many_arguments)]
pub(super) fn verify_with_samples(
    ctx: &StepContext<'_>,
    data: &mut Data,
    samples: &mut TorqueSamples,
    q_from: &[f64],
    from_points: &[Vector3<f64>],
    q: &[f64],
    target: Option<&Vector3<f64>>,
    samples_current: bool,
) -> Result<Verdict> {
    let checks = Checks {
        samples_current,
        clearance_value: true,
    };
    // A step reads the clearance's value: no lever verdict, whose buffers
    // stay empty (nothing allocated).
    let mut scratch = LeverScratch::default();
    verify_checked(
        ctx,
        data,
        samples,
        &mut scratch,
        q_from,
        from_points,
        q,
        target,
        checks,
    )
}

/// What a verification may take as known or leave out.
#[derive(Debug, Clone, Copy)]
struct Checks {
    /// `samples` already hold the torques of the motion.
    samples_current: bool,
    /// The caller reads the clearance's value (a step reports it); without,
    /// a lever-bound verdict stands in for the policy where it decides:
    /// `Verified::clearance` is then only a lower bound (the proof's
    /// level), and a rejection names a pose inside, not the minimum.
    clearance_value: bool,
}

/// The checks of [`verify_with_samples`] and [`verify_connection`].
#[allow(clippy::too_many_arguments)]
fn verify_checked(
    ctx: &StepContext<'_>,
    data: &mut Data,
    samples: &mut TorqueSamples,
    scratch: &mut LeverScratch,
    q_from: &[f64],
    from_points: &[Vector3<f64>],
    q: &[f64],
    target: Option<&Vector3<f64>>,
    Checks {
        samples_current,
        clearance_value,
    }: Checks,
) -> Result<Verdict> {
    let model = ctx.model;
    let settings = &ctx.settings;
    forward_kinematics(model, data, q)?;
    if let Some(target) = target {
        let by = (point_position(data, ctx.tracked.0, &ctx.tracked.1) - target).norm();
        if by > POINT_TOLERANCE {
            return Ok(Verdict::Rejected(Rejection::TargetMiss { by }));
        }
    }
    for (point, p0) in ctx.significant.iter().zip(from_points) {
        let moved = (point_position(data, point.body, &point.at) - p0).norm();
        if moved > 0.5 * settings.r_min + POINT_TOLERANCE {
            return Ok(Verdict::Rejected(Rejection::Condition2 {
                point: point.name.clone(),
                moved,
            }));
        }
    }
    if let Err(e) = model.check_within_limits("q", q, JOINT_LIMIT_TOLERANCE) {
        return Ok(Verdict::Rejected(Rejection::JointLimits(e.to_string())));
    }
    if !samples_current {
        samples.compute(model, data, q_from, q)?;
    }
    let timing = match minimum_time(model, samples) {
        Ok(t) => t,
        Err(e) => return Ok(Verdict::Rejected(Rejection::Timing(e.to_string()))),
    };
    // The closed-form time saturates the binding torque exactly; check the rest.
    let n = model.dof();
    let within = (0..samples.samples).all(|j| {
        model.joints.iter().enumerate().all(|(k, joint)| {
            let tau = samples.inertial[j * n + k] * timing.u + samples.gravity[j * n + k];
            let [lo, hi] = joint.torque_limits;
            tau <= hi + TORQUE_RELATIVE_TOLERANCE * hi.abs()
                && tau >= lo - TORQUE_RELATIVE_TOLERANCE * lo.abs()
        })
    });
    if !within {
        return Ok(Verdict::Rejected(Rejection::Torque));
    }
    let mut clearance = f64::INFINITY;
    if let Some(scene) = ctx.scene {
        if !clearance_value {
            match lever_verdict(model, data, scene, q_from, q, settings.margin, scratch)? {
                LeverVerdict::Clear => {
                    let clearance = settings.margin + PROOF_SLACK;
                    return Ok(Verdict::Verified(Verified { timing, clearance }));
                }
                LeverVerdict::Collides {
                    h,
                    distance,
                    part,
                    obstacle,
                } => {
                    // The cubic's s at blend value h: 3s² − 2s³ = h.
                    let s = (0.5 - ((1.0 - 2.0 * h).asin() / 3.0).sin()).clamp(0.0, 1.0);
                    return Ok(Verdict::Rejected(Rejection::Clearance {
                        distance,
                        s,
                        pair: Some((part, obstacle)),
                    }));
                }
                LeverVerdict::Unknown => {}
            }
        }
        let along = dense_clearance_skipping(model, data, scene, q_from, q, settings.margin)?;
        clearance = along.distance;
        if along.distance < settings.margin - CLEARANCE_TOLERANCE {
            return Ok(Verdict::Rejected(Rejection::Clearance {
                distance: along.distance,
                s: along.s,
                pair: along.pair.map(|c| (c.part, c.obstacle)),
            }));
        }
    }
    Ok(Verdict::Verified(Verified { timing, clearance }))
}
