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
//! every part above `m − ε(m)`, `m` the smallest clearance seen so far;
//! so the reported minimum is a sampled, true clearance and the motion's
//! true minimum lies within `ε(m)` below it. With only an absolute
//! `tolerance`, `ε = tolerance`; a `relative_tolerance` widens it far from
//! a reference `level` (`ε = max(tolerance, relative_tolerance·(m − level))`).
//! Why the relative part: while the clearance falls steadily along a motion,
//! the running minimum falls with it and every step shrinks to `ε/V`; with
//! `ε = 0.1 mm` a motion ending 35 mm from an obstacle took 5000 poses,
//! with a 5 % relative tolerance above the margin it takes a few dozen, and
//! near the margin (where the answer matters) the absolute bound still holds.
//! A self-collision pair's distance is 1-Lipschitz in the sum of its two
//! parts' displacements, so each of its parts gets half of the pair's room.
//! A lower bound of a part's clearance serves as well as the clearance
//! itself: pairs with a mesh hull far from the pose's minimum take their
//! closed-form bound instead of GJK (see `SCREEN_DISTANCE`).
//! [`piece_clearance`] does the same along a cubic spline piece, whose
//! joints need not move monotonically, with a bound on their excursions
//! instead.

use super::clearance::{part_clearance, self_clearance, PairClearance, PairStarts};
use super::Scene;
use crate::algorithm::{forward_kinematics, Data};
use crate::error::{check_len, Error, Result};
use crate::model::{JointKind, Model};
use crate::trajectory::SplinePiece;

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
    /// one `m` minus `max(tolerance, relative_tolerance·(m − level))` (m);
    /// `tolerance > 0`.
    pub tolerance: f64,
    /// Relative part of the tolerance, `≥ 0` (0: absolute only).
    pub relative_tolerance: f64,
    /// Clearance the relative tolerance is measured from (m), usually the
    /// margin the caller will compare the result with.
    pub level: f64,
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
            relative_tolerance: 0.0,
            level: 0.0,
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
/// `profile`, by conservative advancement (see the module docs of `collision::motion`).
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
    check_inputs(model, data, scene, options)?;
    model.check_configuration("q0", q0)?;
    model.check_configuration("q1", q1)?;
    let n = model.dof();
    let dq: Vec<f64> = q0.iter().zip(q1).map(|(a, b)| b - a).collect();
    let q_abs_max: Vec<f64> = q0
        .iter()
        .zip(q1)
        .map(|(a, b)| a.abs().max(b.abs()))
        .collect();
    // V_i: bound of part i's displacement per unit of h.
    let speed: Vec<f64> = levers(model, scene, &q_abs_max)
        .chunks(n.max(1))
        .map(|lever| lever.iter().zip(&dq).map(|(r, d)| r * d.abs()).sum())
        .collect();
    // The advancement runs on the shape value h, the pose is at s(h).
    advance(
        model,
        data,
        scene,
        options,
        |h, q| {
            let s = profile.inverse(h);
            let hs = profile.shape(s);
            for j in 0..n {
                q[j] = q0[j] + dq[j] * hs;
            }
            s
        },
        |i, h0, h1| speed[i] * (h1 - h0),
        |h, allowance| {
            let step = allowance
                .iter()
                .zip(&speed)
                .filter(|(_, v)| **v > 0.0)
                .map(|(d, v)| d / v)
                .fold(f64::INFINITY, f64::min);
            if step.is_finite() {
                (h + step).min(1.0)
            } else {
                1.0
            }
        },
    )
}

/// The minimum clearance along one cubic spline piece (nonzero end
/// velocities allowed), by conservative advancement in its normalised time
/// `s ∈ [0, 1]`; `s` of the result is that normalised time.
///
/// A spline piece's joints need not move monotonically, so the bound of
/// the module docs is taken over the joints' excursions instead: over
/// `[s, s + Δ]` joint `j` strays from `q_j(s)` by at most
/// `|q_j'(s)|·Δ + ½·A_j·Δ²`, with `A_j = max |q_j''|` over the piece (at an
/// end: `q''` is linear in `s`); so part `i` moves by at most
/// `b_i·Δ + a_i·Δ²` (`b_i = Σ_j R_ij |q_j'(s)|`, `a_i = ½ Σ_j R_ij A_j`),
/// and each step is the largest `Δ` that keeps this within the part's
/// allowance. Allocates only its per-call bounds.
pub fn piece_clearance(
    model: &Model,
    data: &mut Data,
    scene: &Scene,
    piece: &SplinePiece<'_>,
    options: &MotionOptions,
) -> Result<MotionClearance> {
    check_inputs(model, data, scene, options)?;
    check_len("piece (robot dof)", model.dof(), piece.dof())?;
    let n = model.dof();
    let coefficients: Vec<[f64; 4]> = (0..n).map(|j| piece.coefficients(j)).collect();
    let q_abs_max: Vec<f64> = (0..n)
        .map(|j| {
            let [lo, hi] = piece.range(j);
            lo.abs().max(hi.abs())
        })
        .collect();
    let levers = levers(model, scene, &q_abs_max);
    // A_j: q'' = 2c2 + 6c3·s is largest in size at an end.
    let curvature: Vec<f64> = coefficients
        .iter()
        .map(|[_, _, c2, c3]| (2.0 * c2).abs().max((2.0 * c2 + 6.0 * c3).abs()))
        .collect();
    let quadratic: Vec<f64> = levers
        .chunks(n.max(1))
        .map(|lever| {
            0.5 * lever
                .iter()
                .zip(&curvature)
                .map(|(r, a)| r * a)
                .sum::<f64>()
        })
        .collect();
    advance(
        model,
        data,
        scene,
        options,
        |s, q| {
            for (qj, [c0, c1, c2, c3]) in q.iter_mut().zip(&coefficients) {
                *qj = c0 + s * (c1 + s * (c2 + s * c3));
            }
            s
        },
        |i, s0, s1| {
            let d = s1 - s0;
            let b: f64 = levers[i * n..(i + 1) * n]
                .iter()
                .zip(&coefficients)
                .map(|(r, [_, c1, c2, c3])| r * (c1 + s0 * (2.0 * c2 + 3.0 * s0 * c3)).abs())
                .sum();
            b * d + quadratic[i] * d * d
        },
        |s, allowance| {
            let mut step = f64::INFINITY;
            for ((d, lever), a) in allowance
                .iter()
                .zip(levers.chunks(n.max(1)))
                .zip(&quadratic)
            {
                let b: f64 = lever
                    .iter()
                    .zip(&coefficients)
                    .map(|(r, [_, c1, c2, c3])| r * (c1 + s * (2.0 * c2 + 3.0 * s * c3)).abs())
                    .sum();
                // The positive root of a·Δ² + b·Δ = d, in cancellation-free form.
                let root = 2.0 * d / (b + (b * b + 4.0 * a * d).sqrt());
                if root.is_finite() {
                    step = step.min(root);
                }
            }
            (s + step).min(1.0)
        },
    )
}

/// The checks shared by [`motion_clearance`] and [`piece_clearance`].
fn check_inputs(model: &Model, data: &Data, scene: &Scene, options: &MotionOptions) -> Result<()> {
    scene.check_model(model)?;
    check_len("data (built for another model)", model.dof(), data.dof())?;
    if !(options.tolerance.is_finite() && options.tolerance > 0.0) {
        return Err(Error::invalid(
            "options.tolerance",
            format!("must be a finite number > 0, got {}", options.tolerance),
        ));
    }
    if !(options.relative_tolerance.is_finite() && options.relative_tolerance >= 0.0) {
        return Err(Error::invalid(
            "options.relative_tolerance",
            format!(
                "must be a finite number >= 0, got {}",
                options.relative_tolerance
            ),
        ));
    }
    if !options.level.is_finite() {
        return Err(Error::invalid(
            "options.level",
            format!("must be finite, got {}", options.level),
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
    Ok(())
}

/// `R_ij`, row-major parts × n: a bound of the distance of part `i`'s core
/// from joint `j`'s axis (revolute; 1 for prismatic), 0 for the joints after
/// the part's body. `q_abs_max` bounds `|q|` along the motion (the reach of
/// prismatic joints grows with it).
fn levers(model: &Model, scene: &Scene, q_abs_max: &[f64]) -> Vec<f64> {
    let n = model.dof();
    let mut levers = vec![0.0; scene.parts().len() * n];
    for (i, row) in levers.chunks_mut(n.max(1)).enumerate() {
        let body = scene.parts()[i].body;
        for j in 0..body.min(n) {
            row[j] = match model.joints[j].kind {
                JointKind::Revolute => scene.reach_at(model, i, j, q_abs_max),
                JointKind::Prismatic => 1.0,
            };
        }
    }
    levers
}

/// A pair with a mesh hull or a box part whose closed-form lower bound
/// ([`Scene::pair_lower_bound`]) lies this far (m) above the smallest exact
/// distance at the pose is not evaluated exactly: it cannot be the minimum,
/// and its bound stands in for its distance in the step's allowance, which
/// stays at least this large for it (every skipped bound is at least the
/// pose's minimum plus this), so the step is still set by the near pairs.
/// Capsule pairs, whose exact kernels are as cheap as a bound, are always
/// exact. A polytope pair's bound (or exact distance) from an earlier pose,
/// less the largest displacement of its parts since, is a lower bound too:
/// while it stays this far above the minimum it stands, and the pair costs
/// nothing at the pose.
const SCREEN_DISTANCE: f64 = 0.05;

/// A carried bound stands only while it has lost at most this share of its
/// height above the pose's minimum (then it is computed afresh): a bound
/// worn down much further would shrink its parts' allowance, and so the
/// steps, more than its computation costs.
const CARRIED_LOSS: f64 = 0.25;

/// Conservative advancement over a motion parameter `x ∈ [0, 1]`:
/// `pose(x, q)` writes the pose and returns the `s` to report for it;
/// `next(x, allowance)` is the largest `x' ∈ (x, 1]` over which no part `i`
/// moves by more than `allowance[i]`.
fn advance(
    model: &Model,
    data: &mut Data,
    scene: &Scene,
    options: &MotionOptions,
    pose: impl Fn(f64, &mut [f64]) -> f64,
    moved: impl Fn(usize, f64, f64) -> f64,
    next: impl Fn(f64, &[f64]) -> f64,
) -> Result<MotionClearance> {
    let mut part_min = vec![f64::INFINITY; scene.parts().len()];
    let mut self_min = vec![f64::INFINITY; scene.self_pairs().len()];
    let mut allowance = vec![0.0; scene.parts().len()];
    let mut q = vec![0.0; model.dof()];
    // Consecutive poses are close: each pair's GJK starts from its simplex
    // at the previous pose.
    let mut starts = PairStarts::new(scene.pair_count());
    let first_self = scene.obstacle_pair_count();
    // Each polytope pair's last computed bound or distance and the `x` it
    // was computed at: lowered by how far its parts may have moved since,
    // it is still a lower bound, and stands while it is far enough.
    let mut carried = vec![(f64::NEG_INFINITY, 0.0); scene.pair_count()];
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
    let mut x = 0.0;
    loop {
        let s = pose(x, &mut q);
        forward_kinematics(model, data, &q)?;
        scene.check_poses(data)?;
        result.poses += 1;
        // The smallest exact distance at this pose so far: a hull pair whose
        // closed-form bound is SCREEN_DISTANCE above it keeps the bound.
        let mut best = f64::INFINITY;
        let m = scene.obstacles().len();
        for (part, slot) in part_min.iter_mut().enumerate() {
            *slot = f64::INFINITY;
            let robot = scene.robot_core(data, part);
            for obstacle in 0..m {
                let k = part * m + obstacle;
                let polytope = scene.pair_has_polytope(part, obstacle);
                if polytope {
                    let (b0, x0) = carried[k];
                    let lost = moved(part, x0, x);
                    let kept = b0 - lost;
                    if kept >= best + SCREEN_DISTANCE && lost <= CARRIED_LOSS * (b0 - best) {
                        *slot = slot.min(kept);
                        continue;
                    }
                    let bound = scene.pair_lower_bound(data, part, obstacle);
                    carried[k] = (bound, x);
                    if bound >= best + SCREEN_DISTANCE {
                        *slot = slot.min(bound);
                        continue;
                    }
                }
                let c = part_clearance(scene, &robot, part, obstacle, starts.warm(k));
                if polytope {
                    carried[k] = (c.distance, x);
                }
                *slot = slot.min(c.distance);
                best = best.min(c.distance);
                if c.distance < result.distance {
                    result.distance = c.distance;
                    result.s = s;
                    result.pair = Some(c);
                }
            }
        }
        for (pair, slot) in self_min.iter_mut().enumerate() {
            let part = scene.self_pairs()[pair].0;
            let other = scene.self_pairs()[pair].1;
            let k = first_self + pair;
            let polytope = scene.pair_has_polytope(part, m + pair);
            if polytope {
                let (b0, x0) = carried[k];
                let lost = moved(part, x0, x) + moved(other, x0, x);
                let kept = b0 - lost;
                if kept >= best + SCREEN_DISTANCE && lost <= CARRIED_LOSS * (b0 - best) {
                    *slot = kept;
                    continue;
                }
                let bound = scene.pair_lower_bound(data, part, m + pair);
                carried[k] = (bound, x);
                if bound >= best + SCREEN_DISTANCE {
                    *slot = bound;
                    continue;
                }
            }
            let c = self_clearance(scene, data, pair, starts.warm(k));
            if polytope {
                carried[k] = (c.distance, x);
            }
            *slot = c.distance;
            best = best.min(c.distance);
            if c.distance < result.distance {
                result.distance = c.distance;
                result.s = s;
                result.pair = Some(c);
            }
        }
        if result.distance < options.stop_below {
            result.complete = x >= 1.0;
            return Ok(result);
        }
        if x >= 1.0 {
            return Ok(result);
        }
        if result.poses >= options.max_poses {
            result.complete = false;
            return Ok(result);
        }
        // The largest step that keeps every part above m − ε(m).
        let slack = options
            .tolerance
            .max(options.relative_tolerance * (result.distance - options.level));
        let floor = result.distance - slack;
        for (a, d) in allowance.iter_mut().zip(&part_min) {
            *a = d - floor;
        }
        // A self-collision pair's distance changes by at most the sum of
        // both parts' displacements: each part gets half of its room.
        for (&(part, other), d) in scene.self_pairs().iter().zip(&self_min) {
            let half = 0.5 * (d - floor);
            allowance[part] = allowance[part].min(half);
            allowance[other] = allowance[other].min(half);
        }
        x = next(x, &allowance);
    }
}
