//! Where a step's SQP starts: the damped-least-squares move of the tracked
//! point onto the target, and the closed-form `u = 1/t²` of that move.

use super::StepContext;
use crate::algorithm::{point_jacobian, Data};
use crate::error::Result;
use crate::model::Model;
use crate::trajectory::{minimum_time, TorqueSamples};
use nalgebra::{Matrix3, Matrix3xX, Vector3};

/// Bounds on `u = 1/t²`: motions between 1 ms and 100 s.
pub(super) const U_BOUNDS: [f64; 2] = [1e-4, 1e6];
/// Newton steps of the damped-least-squares start.
const START_NEWTON_STEPS: usize = 20;
/// Its damping `λ²` (m²): keeps the step bounded near a singular Jacobian.
const START_DAMPING: f64 = 1e-4;
/// The start stops once the tracked point is this close to the target (m).
const START_TOLERANCE: f64 = 1e-12;
/// `u` of the start when the closed form has none (the start guess cannot
/// even hold its pose): a 0.1 s motion.
const FALLBACK_U: f64 = 100.0;

/// The damped-least-squares start: a few Newton steps of the tracked point
/// towards the target, inside the joint limits.
pub(super) fn damped_least_squares_start(
    ctx: &StepContext<'_>,
    data: &mut Data,
    q_from: &[f64],
    target: &Vector3<f64>,
) -> Result<Vec<f64>> {
    let model = ctx.model;
    let n = model.dof();
    let mut q = q_from.to_vec();
    let mut jac = Matrix3xX::zeros(n);
    for _ in 0..START_NEWTON_STEPS {
        let p = ctx.tracked_position(data, &q)?;
        let err = target - p;
        if err.norm() < START_TOLERANCE {
            break;
        }
        point_jacobian(model, data, ctx.tracked.0, &p, &mut jac)?;
        let jjt: Matrix3<f64> = &jac * jac.transpose() + Matrix3::identity() * START_DAMPING;
        let Some(inv) = jjt.try_inverse() else { break };
        let dq = jac.transpose() * (inv * err);
        for (k, joint) in model.joints.iter().enumerate() {
            q[k] = (q[k] + dq[k]).clamp(joint.limits[0], joint.limits[1]);
        }
    }
    Ok(q)
}

/// The closed-form `u*` of the cubic `q_from → q`, for the starting point
/// (and the scale of the NLP's last variable).
pub(super) fn closed_form_u(
    model: &Model,
    data: &mut Data,
    samples: &mut TorqueSamples,
    q_from: &[f64],
    q: &[f64],
) -> Result<f64> {
    samples.compute(model, data, q_from, q)?;
    Ok(match minimum_time(model, samples) {
        Ok(t) if t.u.is_finite() => t.u.clamp(U_BOUNDS[0], U_BOUNDS[1]),
        _ => FALLBACK_U,
    })
}
