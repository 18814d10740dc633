//! The motion-check policy: how densely a planned motion is checked for
//! collision before it counts (SPEC §3 "checked densely (at least 101
//! poses, or conservative advancement)"), and the tolerance it is judged by.
//! The step verification, the connections and the smoothed spline all use
//! these, so an edge, a connection and a spline are judged by one rule.

use super::{
    min_clearance, motion_clearance, MotionClearance, MotionOptions, MotionProfile, Scene,
};
use crate::algorithm::Data;
use crate::error::Result;
use crate::model::Model;
use crate::trajectory::blend;

/// SPEC §3: a motion's clearance must be at least `margin − CLEARANCE_TOLERANCE` (m).
pub const CLEARANCE_TOLERANCE: f64 = 1e-6;

/// Tolerance of the conservative advancement behind [`dense_clearance`]:
/// the true minimum along the motion is at least the reported one `m` minus
/// `max(ADVANCEMENT_TOLERANCE, ADVANCEMENT_RELATIVE·(m − margin))`.
pub const ADVANCEMENT_TOLERANCE: f64 = 1e-4;
/// Relative part of that tolerance, above the margin: a clearance 35 mm above
/// it is certified to 1.75 mm, one at the margin to 0.1 mm. It cut the poses
/// of a motion whose clearance falls steadily from 5000 to a few dozen.
pub const ADVANCEMENT_RELATIVE: f64 = 0.05;

/// Evenly spaced poses [`dense_clearance`] checks besides the advancement.
pub const DENSE_POSES: usize = 101;

/// The conservative advancement of [`dense_clearance`] alone, along the
/// rest-to-rest cubic `q0 → q1` with the policy's tolerances and `margin`
/// as its level: the first half of the dense check, shared with the step
/// verification's pose-skipping version of it.
pub(crate) fn dense_advancement(
    model: &Model,
    data: &mut Data,
    scene: &Scene,
    q0: &[f64],
    q1: &[f64],
    margin: f64,
) -> Result<MotionClearance> {
    motion_clearance(
        model,
        data,
        scene,
        q0,
        q1,
        MotionProfile::Cubic,
        &MotionOptions {
            tolerance: ADVANCEMENT_TOLERANCE,
            relative_tolerance: ADVANCEMENT_RELATIVE,
            level: margin,
            ..MotionOptions::default()
        },
    )
}

/// The smallest clearance along the rest-to-rest cubic `q0 → q1`, checked
/// densely as SPEC §3 asks: at [`DENSE_POSES`] evenly spaced poses, and
/// between them by conservative advancement (which cannot step over a thin
/// obstacle), so the true minimum is at most [`ADVANCEMENT_TOLERANCE`] below
/// the reported one near the `margin` (and a few per cent of the distance to
/// it further away). (A micrometre advancement tolerance would need
/// thousands of poses next to a binding contact.) The reported value is a
/// true clearance at pose `s`.
pub fn dense_clearance(
    model: &Model,
    data: &mut Data,
    scene: &Scene,
    q0: &[f64],
    q1: &[f64],
    margin: f64,
) -> Result<MotionClearance> {
    let mut along = dense_advancement(model, data, scene, q0, q1, margin)?;
    let n = model.dof();
    let mut q = vec![0.0; n];
    // Cold GJK starts at each pose (no kept starts): the step
    // verification's pose-skipping version of this check is compared with
    // it bit for bit, and computes its pairs from cold starts.
    for j in 0..DENSE_POSES {
        let s = j as f64 / (DENSE_POSES - 1) as f64;
        let h = blend(s).0;
        for k in 0..n {
            q[k] = q0[k] + (q1[k] - q0[k]) * h;
        }
        if let Some(c) = min_clearance(model, data, scene, &q, f64::NEG_INFINITY)? {
            if c.distance < along.distance {
                along.distance = c.distance;
                along.s = s;
                along.pair = Some(c);
            }
        }
    }
    Ok(along)
}
