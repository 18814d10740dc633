//! Dense collision check of a joint-space motion by conservative advancement:
//! it cannot step over a thin obstacle.
//!
//! Along a motion whose joints move monotonically (the rest-to-rest cubic
//! and the straight segment both do), a core point `x` of a part on body `b`
//! moves between `s₁` and `s₂` by at most
//! `Σ_{j<b} |q_j(s₂) − q_j(s₁)| · R_j`, with `R_j` a bound of the distance of
//! `x` from joint `j`'s axis (revolute) or 1 (prismatic). The part's signed
//! distance to any obstacle is 1-Lipschitz in that displacement, so from
//! a pose where part `i` has clearance `d_i`, its clearance stays above
//! `d_i − V_i·Δh` over a step where the shape function advances by `Δh`
//! (`V_i = Σ_j |Δq_j| R_j`). Each step is the largest one whose bound keeps
//! every part above `m − tolerance`, `m` the smallest clearance seen so far;
//! so the reported minimum is a sampled, true clearance and the motion's
//! true minimum lies within `tolerance` below it.

use super::clearance::{part_clearance, PairClearance};
use super::Scene;
use crate::algorithm::{forward_kinematics, Data};
use crate::error::{check_len, Error, Result};
use crate::model::{JointKind, Model};

/// The time law of a joint-space motion from `q0` to `q1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MotionProfile {
    /// The rest-to-rest cubic `q(s) = q0 + (q1 − q0)(3s² − 2s³)` (seed 001
    /// eqs. 6–9).
    Cubic,
    /// The straight segment `q(s) = q0 + (q1 − q0)s`.
    Straight,
}

impl MotionProfile {
    /// The shape function `h(s)`, `q(s) = q0 + (q1 − q0)·h(s)`; increasing
    /// from `h(0) = 0` to `h(1) = 1`.
    pub fn shape(self, s: f64) -> f64 {
        match self {
            MotionProfile::Cubic => s * s * (3.0 - 2.0 * s),
            MotionProfile::Straight => s,
        }
    }

    /// The `s ∈ [0, 1]` with `h(s) = h` (clamped).
    fn inverse(self, h: f64) -> f64 {
        let h = h.clamp(0.0, 1.0);
        match self {
            MotionProfile::Straight => h,
            // 3s² − 2s³ = h has the closed-form root s = ½ − sin(asin(1 − 2h)/3).
            MotionProfile::Cubic => (0.5 - ((1.0 - 2.0 * h).asin() / 3.0).sin()).clamp(0.0, 1.0),
        }
    }
}

/// Settings of [`motion_clearance`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionOptions {
    /// The true minimum clearance along the motion is at least the reported
    /// one minus this (m), > 0.
    pub tolerance: f64,
    /// Stop as soon as a clearance below this is found (fast infeasibility);
    /// `−∞` to always find the minimum.
    pub stop_below: f64,
    /// Upper bound on the number of poses evaluated, ≥ 2; when reached the
    /// result is marked incomplete.
    pub max_poses: usize,
}

impl Default for MotionOptions {
    fn default() -> Self {
        MotionOptions {
            tolerance: 1e-4,
            stop_below: f64::NEG_INFINITY,
            max_poses: 100_000,
        }
    }
}

/// The result of [`motion_clearance`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionClearance {
    /// The smallest clearance found (a true clearance at pose `s`), `+∞`
    /// when the scene has no pairs.
    pub distance: f64,
    /// Where it occurs, `s ∈ [0, 1]`.
    pub s: f64,
    /// The pair it occurs at (`None` without pairs).
    pub pair: Option<PairClearance>,
    /// Number of poses evaluated.
    pub poses: usize,
    /// Whether the whole motion was covered (false when stopped by
    /// `stop_below` or `max_poses`).
    pub complete: bool,
}

/// The minimum clearance along the motion from `q0` to `q1` with time law
/// `profile`, by conservative advancement (see the [module docs](self)).
/// Allocates only its per-call bounds (one vector per part).
pub fn motion_clearance(
    model: &Model,
    data: &mut Data,
    scene: &Scene,
    q0: &[f64],
    q1: &[f64],
    profile: MotionProfile,
    options: &MotionOptions,
) -> Result<MotionClearance> {
    scene.check_model(model)?;
    check_len("data (built for another model)", model.dof(), data.dof())?;
    model.check_configuration("q0", q0)?;
    model.check_configuration("q1", q1)?;
    if !(options.tolerance.is_finite() && options.tolerance > 0.0) {
        return Err(Error::invalid(
            "options.tolerance",
            format!("must be a finite number > 0, got {}", options.tolerance),
        ));
    }
    if options.stop_below.is_nan() {
        return Err(Error::invalid("options.stop_below", "must not be NaN"));
    }
    if options.max_poses < 2 {
        return Err(Error::invalid(
            "options.max_poses",
            format!("must be >= 2, got {}", options.max_poses),
        ));
    }
    let n = model.dof();
    let dq: Vec<f64> = q0.iter().zip(q1).map(|(a, b)| b - a).collect();
    let q_abs_max: Vec<f64> = q0
        .iter()
        .zip(q1)
        .map(|(a, b)| a.abs().max(b.abs()))
        .collect();
    // V_i: bound of part i's displacement per unit of h.
    let speed: Vec<f64> = (0..scene.parts().len())
        .map(|i| {
            let body = scene.parts()[i].body;
            (0..body.min(n))
                .map(|j| {
                    let lever = match model.joints[j].kind {
                        JointKind::Revolute => scene.reach_at(model, i, j, &q_abs_max),
                        JointKind::Prismatic => 1.0,
                    };
                    dq[j].abs() * lever
                })
                .sum()
        })
        .collect();
    let mut part_min = vec![f64::INFINITY; scene.parts().len()];
    let mut q = vec![0.0; n];
    let mut result = MotionClearance {
        distance: f64::INFINITY,
        s: 0.0,
        pair: None,
        poses: 0,
        complete: true,
    };
    if scene.pair_count() == 0 {
        return Ok(result);
    }
    let mut h = 0.0;
    loop {
        let s = profile.inverse(h);
        let hs = profile.shape(s);
        for j in 0..n {
            q[j] = q0[j] + dq[j] * hs;
        }
        forward_kinematics(model, data, &q)?;
        scene.check_poses(data)?;
        result.poses += 1;
        for (part, slot) in part_min.iter_mut().enumerate() {
            *slot = f64::INFINITY;
            let robot = scene.robot_core(data, part);
            for obstacle in 0..scene.obstacles().len() {
                let c = part_clearance(scene, &robot, part, obstacle);
                *slot = slot.min(c.distance);
                if c.distance < result.distance {
                    result.distance = c.distance;
                    result.s = s;
                    result.pair = Some(c);
                }
            }
        }
        if result.distance < options.stop_below {
            result.complete = h >= 1.0;
            return Ok(result);
        }
        if h >= 1.0 {
            return Ok(result);
        }
        if result.poses >= options.max_poses {
            result.complete = false;
            return Ok(result);
        }
        // The largest step that keeps every part above m − tolerance.
        let floor = result.distance - options.tolerance;
        let step = part_min
            .iter()
            .zip(&speed)
            .filter(|(_, v)| **v > 0.0)
            .map(|(d, v)| (d - floor) / v)
            .fold(f64::INFINITY, f64::min);
        h = if step.is_finite() {
            (h + step).min(1.0)
        } else {
            1.0
        };
    }
}
