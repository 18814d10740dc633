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
//! A self-collision pair's distance does not change when both its parts
//! move rigidly together, so it is bounded by its own mover: the deeper
//! part's motion relative to the other part's body, which only the joints
//! between the two bodies make (`Σ_{a≤j<b} |Δq_j| R_j`, `a` the other
//! part's body), and it takes the whole of the pair's room.
//! Only the pairs that can set the minimum or the step are evaluated at a
//! pose: the others carry a lower bound from their last evaluation (see
//! `advance`), and the answer is the one evaluating every pair would give.
//! [`piece_clearance`] does the same along a cubic spline piece, whose
//! joints need not move monotonically, with a bound on their excursions
//! instead.

use super::clearance::{PairClearance, PairStarts};
use super::motion_check::{part_bodies, poses_plainly_supported};
use super::Scene;
use crate::algorithm::{forward_kinematics_kept_trig, Data, KeptTrig};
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
    pub(super) fn inverse(self, h: f64) -> f64 {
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

impl MotionClearance {
    /// Before the first pose: no clearance found (`+∞`), nothing covered
    /// yet but nothing stopped either.
    pub(super) fn nothing_yet() -> MotionClearance {
        MotionClearance {
            distance: f64::INFINITY,
            s: 0.0,
            pair: None,
            poses: 0,
            complete: true,
        }
    }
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
    line_advancement(model, data, scene, (q0, q1), profile, options, false, None)
}

/// [`motion_clearance`] of the rest-to-rest cubic that also records, at
/// every pose it evaluates, lower bounds of the clearances there into
/// `envelope` (cleared first): one row per pose, `x` (the shape value `h`)
/// then each part's least obstacle-pair bound, then each self pair's.
/// Every number is an exact clearance or a proven lower
/// bound at that pose, so a caller that checks more poses of the motion
/// can skip the parts these bounds prove far (`planning/step/dense.rs`).
/// The row's width is [`envelope_row`].
pub(crate) fn cubic_clearance_with_envelope(
    model: &Model,
    data: &mut Data,
    scene: &Scene,
    (q0, q1): (&[f64], &[f64]),
    options: &MotionOptions,
    envelope: &mut Vec<f64>,
) -> Result<MotionClearance> {
    envelope.clear();
    line_advancement(
        model,
        data,
        scene,
        (q0, q1),
        MotionProfile::Cubic,
        options,
        false,
        Some(envelope),
    )
}

/// The width of one row of [`cubic_clearance_with_envelope`]'s envelope:
/// `x`, the parts' bounds, the self pairs' bounds.
pub(crate) fn envelope_row(scene: &Scene) -> usize {
    1 + scene.parts().len() + scene.self_pairs().len()
}

/// [`motion_clearance`]; with `every_pair`, every pair is evaluated at
/// every pose (the reference its skipping is tested against); with an
/// `envelope`, the pose's bounds are recorded there.
#[allow(clippy::too_many_arguments)]
fn line_advancement(
    model: &Model,
    data: &mut Data,
    scene: &Scene,
    (q0, q1): (&[f64], &[f64]),
    profile: MotionProfile,
    options: &MotionOptions,
    every_pair: bool,
    envelope: Option<&mut Vec<f64>>,
) -> Result<MotionClearance> {
    let LineMotion {
        dq,
        levers,
        speed,
        movers,
    } = LineMotion::new(model, data, scene, q0, q1, options)?;
    let n = model.dof();
    let local = scene
        .has_costly_pairs()
        .then(|| LocalSpeed::new(model, &movers, &levers, &dq));
    // The advancement runs on the shape value h, the pose is at s(h).
    advance(
        model,
        data,
        scene,
        (options, every_pair, envelope),
        |h, q| {
            let s = profile.inverse(h);
            let hs = profile.shape(s);
            for j in 0..n {
                q[j] = q0[j] + dq[j] * hs;
            }
            s
        },
        |i, h0, h1| speed[i] * (h1 - h0),
        &|h, allowance, data, order| {
            let (step, owner) = line_step(scene, data, &speed, local.as_ref(), allowance, order);
            let next = if step.is_finite() {
                (h + step).min(1.0)
            } else {
                1.0
            };
            (next, owner)
        },
    )
}

/// The step of a line advancement at the pose in `data` (per unit of the
/// shape value) and the part that sets it: the least over the moving parts
/// of each part's longest step that keeps it within its `allowance` (its
/// chain bound `allowance/V_i`, or its bound at the pose when that allows
/// more, `local`). The parts are visited by ascending chain step (ties by
/// index), `order` the caller's buffer: a part's step is at least its
/// chain step, so once a chain step reaches the shortest step so far no
/// later part can shorten it, and their bounds at the pose are not needed.
///
/// The visit is [`line_step_by_selection`]'s, without picking the parts
/// one by one: the first part (the least chain step) sets a step, and
/// only the parts whose chain steps lie below it can be visited after it
/// (a chain step at or above it ends the visit, and, without NaN, every
/// chain step after it in the order is at or above it too); those few are
/// sorted. With a NaN chain step (which `>=` never ends the visit at) the
/// selection itself is run.
fn line_step(
    scene: &Scene,
    data: &Data,
    speed: &[f64],
    local: Option<&LocalSpeed>,
    allowance: &[f64],
    order: &mut Vec<(f64, usize)>,
) -> (f64, Option<usize>) {
    let chains = || {
        speed
            .iter()
            .zip(allowance)
            .enumerate()
            .filter(|(_, (&v, _))| v > 0.0)
            .map(|(i, (&v, &room))| (room / v, i))
    };
    let mut nan = false;
    // The least chain step (the first part on a tie: the parts come in
    // ascending index). Without NaN, `total_cmp` orders as `<` but for
    // −0 before +0.
    let mut least: Option<(f64, usize)> = None;
    for (chain, i) in chains() {
        nan |= chain.is_nan();
        let below =
            |c: f64| chain < c || (chain == c && chain.is_sign_negative() && c.is_sign_positive());
        if least.is_none_or(|(c, _)| below(c)) {
            least = Some((chain, i));
        }
    }
    if nan {
        order.clear();
        order.extend(chains());
        return line_step_by_selection(scene, data, speed, local, allowance, order);
    }
    let Some(first) = least else {
        return (f64::INFINITY, None);
    };
    let mut step = f64::INFINITY;
    let mut owner = None;
    let mut visit = |(chain, i): (f64, usize), step: &mut f64| -> bool {
        if chain >= *step {
            return false;
        }
        let part = part_step(scene, data, local, allowance, chain, i);
        if part < *step {
            *step = part;
            owner = Some(i);
        }
        true
    };
    if visit(first, &mut step) {
        // The parts that may still be visited (not the first part, which
        // is not below its own step), in the visit's order.
        order.clear();
        order.extend(chains().filter(|&(chain, i)| chain < step && i != first.1));
        order.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for &next in order.iter() {
            if !visit(next, &mut step) {
                break;
            }
        }
    }
    (step, owner)
}

/// [`line_step`] by picking the parts one by one in ascending order of
/// their chain steps from `order` (each `(allowance/V_i, i)`, consumed).
fn line_step_by_selection(
    scene: &Scene,
    data: &Data,
    speed: &[f64],
    local: Option<&LocalSpeed>,
    allowance: &[f64],
    order: &mut Vec<(f64, usize)>,
) -> (f64, Option<usize>) {
    debug_assert_eq!(order.len(), speed.iter().filter(|&&v| v > 0.0).count());
    let mut step = f64::INFINITY;
    let mut owner = None;
    // The shortest chain step left (the first part on a tie).
    let shortest = |order: &[(f64, usize)]| {
        (0..order.len()).min_by(|&a, &b| {
            let (a, b) = (order[a], order[b]);
            a.0.total_cmp(&b.0).then(a.1.cmp(&b.1))
        })
    };
    while let Some(at) = shortest(order) {
        let (chain, i) = order.swap_remove(at);
        if chain >= step {
            break;
        }
        let part = part_step(scene, data, local, allowance, chain, i);
        if part < step {
            step = part;
            owner = Some(i);
        }
    }
    (step, owner)
}

/// Part `i`'s longest step within its allowance: its chain step `chain`,
/// or its bound at the pose (`local`) when that allows more.
#[inline]
fn part_step(
    scene: &Scene,
    data: &Data,
    local: Option<&LocalSpeed>,
    allowance: &[f64],
    chain: f64,
    i: usize,
) -> f64 {
    match local {
        Some(local) => chain.max(local.step(scene, data, i, allowance[i])),
        None => chain,
    }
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
    piece_advancement(model, data, scene, piece, options, false)
}

/// [`piece_clearance`]; with `every_pair`, every pair is evaluated at
/// every pose (the reference its skipping is tested against).
fn piece_advancement(
    model: &Model,
    data: &mut Data,
    scene: &Scene,
    piece: &SplinePiece<'_>,
    options: &MotionOptions,
    every_pair: bool,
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
    let movers = Movers::new(scene);
    let levers = levers(model, scene, &movers, &q_abs_max);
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
    let local = n <= MAX_LOCAL_JOINTS && scene.has_costly_pairs();
    advance(
        model,
        data,
        scene,
        (options, every_pair, None),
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
        &|s, allowance, data, _| {
            let mut step = f64::INFINITY;
            let mut owner = None;
            // |q_j'(s)|, once for every mover's chain bound (the same
            // numbers each mover's sum would form) and the bounds at the pose.
            let mut speeds = [0.0; MAX_LOCAL_JOINTS];
            let kept = n <= MAX_LOCAL_JOINTS;
            if kept {
                for (v, [_, c1, c2, c3]) in speeds.iter_mut().zip(&coefficients) {
                    *v = (c1 + s * (2.0 * c2 + 3.0 * s * c3)).abs();
                }
            }
            for (i, ((d, lever), a)) in allowance
                .iter()
                .zip(levers.chunks(n.max(1)))
                .zip(&quadratic)
                .enumerate()
            {
                let b = if kept {
                    chain_rate_from_speeds(lever, &speeds)
                } else {
                    chain_rate(lever, &coefficients, s)
                };
                let root = positive_root(*a, b, *d);
                // As for the line: a part whose chain step is not shorter
                // than the shortest so far needs no bound at the pose.
                if !(root.is_finite() && root < step) {
                    continue;
                }
                let part = if local {
                    let (b, a) =
                        piece_bound_at(model, scene, data, &movers, i, lever, &speeds, &curvature);
                    root.max(positive_root(a, b, *d))
                } else {
                    root
                };
                // The shortest step over the parts (a part whose bound at
                // the pose allows more than the shortest so far must not
                // lengthen it).
                if part < step {
                    step = part;
                    owner = Some(i);
                }
            }
            ((s + step).min(1.0), owner)
        },
    )
}

/// `b = Σ_j R_ij·|q_j'(s)|`: how fast a mover with levers `lever` may move
/// at `s` along a spline piece with `coefficients` (per unit of `s`).
#[inline]
fn chain_rate(lever: &[f64], coefficients: &[[f64; 4]], s: f64) -> f64 {
    lever
        .iter()
        .zip(coefficients)
        .map(|(r, [_, c1, c2, c3])| r * (c1 + s * (2.0 * c2 + 3.0 * s * c3)).abs())
        .sum()
}

/// [`chain_rate`] from the joints' speeds `|q_j'(s)|` formed once for all
/// movers (each the number `chain_rate` forms, so the same sum to the bit).
#[inline]
fn chain_rate_from_speeds(lever: &[f64], speeds: &[f64]) -> f64 {
    lever.iter().zip(speeds).map(|(r, v)| r * v).sum()
}

/// Joints up to which [`piece_clearance`] bounds a part's motion at the
/// pose (a longer chain keeps the chain lengths alone).
const MAX_LOCAL_JOINTS: usize = 16;

/// The positive root of `a·Δ² + b·Δ = d` in cancellation-free form (∞ or
/// NaN when `a = b = 0`: the part does not move).
#[inline]
fn positive_root(a: f64, b: f64, d: f64) -> f64 {
    2.0 * d / (b + (b * b + 4.0 * a * d).sqrt())
}

/// The bound at the pose of part `i`'s motion along a spline piece, as the
/// line's ([`LocalSpeed`]) with joint speeds that change: over
/// `[s, s + Δ]`, `|q_j'| ≤ v_j + A_j·t` (`v_j = |q_j'(s)|`, `A_j` the
/// largest `|q_j''|`), and the part's distance from joint `j`'s axis grows
/// from `r_ij` by at most `Σ_{k>j} R_ik·(v_k·t + ½A_k·t²) = W_j·t + U_j·t²`.
/// The part moves by at most `∫₀^Δ Σ_j (v_j + A_j t)(r_ij + W_j t + U_j t²) dt`,
/// which for `Δ ≤ 1` (the piece's whole normalised time) is at most
/// `b·Δ + a·Δ²` with `b = Σ_j v_j r_ij` and
/// `a = Σ_j [½(v_j W_j + A_j r_ij) + ⅓(v_j U_j + A_j W_j) + ¼ A_j U_j]`
/// (the cubic and quartic terms folded into the square). Returns `(b, a)`.
/// For a self pair's mover `i` the sums run over the joints between its
/// two bodies only (its deeper part's motion relative to the other's body,
/// see [`Movers`]).
#[allow(clippy::too_many_arguments)]
fn piece_bound_at(
    model: &Model,
    scene: &Scene,
    data: &Data,
    movers: &Movers,
    i: usize,
    lever: &[f64],
    speeds: &[f64],
    curvature: &[f64],
) -> (f64, f64) {
    let (part, from) = (movers.part[i], movers.from[i]);
    let body = scene.parts()[part].body.min(lever.len());
    let placed = scene.placed_bound(data, part);
    let (mut b, mut a) = (0.0, 0.0);
    // W_j and U_j accumulated from the last joint of the chain down.
    let (mut w, mut u) = (0.0, 0.0);
    for j in (from.min(body)..body).rev() {
        let (v, big_a) = (speeds[j], curvature[j]);
        if v > 0.0 || big_a > 0.0 {
            let r = placed.axis_distance(data, j);
            let (wj, uj) = if model.joints[j].kind == JointKind::Revolute {
                (w, u)
            } else {
                (0.0, 0.0)
            };
            b += v * r;
            a += 0.5 * (v * wj + big_a * r) + (v * uj + big_a * wj) / 3.0 + 0.25 * big_a * uj;
        }
        w += lever[j] * v;
        u += 0.5 * lever[j] * big_a;
    }
    (b, a)
}

/// The motion bound of each part at the current pose along a straight
/// joint-space line `q(h) = q0 + Δq·h` (the cubic's shape), tighter than the
/// chain lengths `V_i` far from the base: the speed of part `i`'s points per
/// unit of `h` is at most `Σ_j |Δq_j|·r_ij` with `r_ij` the part's distance
/// from joint `j`'s axis *at this pose*
/// ([`super::scene::PlacedBound::axis_distance`]). That
/// distance changes only as the joints after `j` move the part relative to
/// joint `j`'s axis (the joints before it move both rigidly, `j` itself
/// turns the part about it), by at most `Σ_{k>j} R_ik·|Δq_k|` per unit of
/// `h` (`R_ik` the chain lengths); so over `[h, h + Δ]` the part moves by at
/// most `b_i·Δ + ½·g_i·Δ²` with `b_i = Σ_j |Δq_j|·r_ij(h)` and
/// `g_i = Σ_{j revolute} |Δq_j|·Σ_{k>j} R_ik·|Δq_k|` (a prismatic joint's
/// speed does not grow). A self pair's mover (see [`Movers`]) takes the
/// same sums over the joints between its two bodies only.
struct LocalSpeed<'a> {
    /// `|Δq_j|`.
    travel: Vec<f64>,
    /// `½·g_i` per mover.
    growth: Vec<f64>,
    /// Each mover's part and first joint.
    movers: &'a Movers,
}

impl<'a> LocalSpeed<'a> {
    fn new(model: &Model, movers: &'a Movers, levers: &[f64], dq: &[f64]) -> Self {
        let n = model.dof();
        let travel: Vec<f64> = dq.iter().map(|d| d.abs()).collect();
        let growth = levers
            .chunks(n.max(1))
            .zip(&movers.from)
            .map(|(lever, &from)| {
                let mut g = 0.0;
                // Σ_{k>j} R_ik |Δq_k|, accumulated from the last joint down.
                let mut after = 0.0;
                for j in (from.min(n)..n).rev() {
                    if model.joints[j].kind == JointKind::Revolute {
                        g += travel[j] * after;
                    }
                    after += lever[j] * travel[j];
                }
                0.5 * g
            })
            .collect();
        LocalSpeed {
            travel,
            growth,
            movers,
        }
    }

    /// The largest `Δ` over which mover `i` moves by at most `allowance`
    /// from the pose in `data` (the positive root of `½g·Δ² + b·Δ = allowance`).
    fn step(&self, scene: &Scene, data: &Data, i: usize, allowance: f64) -> f64 {
        let (part, from) = (self.movers.part[i], self.movers.from[i]);
        let body = scene.parts()[part].body.min(self.travel.len());
        let placed = scene.placed_bound(data, part);
        let b: f64 = (from.min(body)..body)
            .filter(|&j| self.travel[j] > 0.0)
            .map(|j| self.travel[j] * placed.axis_distance(data, j))
            .sum();
        let a = self.growth[i];
        // Cancellation-free root; 0 when nothing is known (NaN guards).
        let root = 2.0 * allowance / (b + (b * b + 4.0 * a * allowance).sqrt());
        if root.is_finite() {
            root
        } else {
            0.0
        }
    }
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

/// A motion along the joint-space line from `q0` to `q1`, checked and
/// bounded for the advancement: `dq = q1 − q0`, each mover's [`levers`]
/// (row-major, one row of `dof` per mover: the parts, then the self pairs,
/// [`Movers`]) and its speed bound `V_i = Σ_j lever_ij·|dq_j|`, the
/// mover's displacement per unit of the shape value `h` (both
/// advancements along a line take these, so they step alike; the first
/// `P` are the parts').
pub(super) struct LineMotion {
    pub dq: Vec<f64>,
    pub levers: Vec<f64>,
    pub speed: Vec<f64>,
    pub movers: Movers,
}

impl LineMotion {
    /// Checks the inputs and the end configurations, then bounds the parts.
    pub(super) fn new(
        model: &Model,
        data: &Data,
        scene: &Scene,
        q0: &[f64],
        q1: &[f64],
        options: &MotionOptions,
    ) -> Result<LineMotion> {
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
        let movers = Movers::new(scene);
        let levers = levers(model, scene, &movers, &q_abs_max);
        let speed: Vec<f64> = levers
            .chunks(n.max(1))
            .map(|lever| lever.iter().zip(&dq).map(|(r, d)| r * d.abs()).sum())
            .collect();
        Ok(LineMotion {
            dq,
            levers,
            speed,
            movers,
        })
    }
}

/// What the advancement bounds the motion of, and allots room to: each
/// part `i < P` (its motion in the world, moved by joints `0 … body − 1`),
/// then each self pair `s` as mover `P + s`: the motion of its deeper
/// part relative to the other part's body, moved by the joints between
/// the two bodies only (the joints before them move both rigidly and
/// leave the pair's distance alone; `docs/collision.md`, "A self pair's
/// own motion bound").
pub(super) struct Movers {
    /// The part whose points move.
    pub part: Vec<usize>,
    /// The first joint that moves them (0 for a part, the other part's
    /// body for a self pair).
    pub from: Vec<usize>,
}

impl Movers {
    fn new(scene: &Scene) -> Movers {
        let parts = scene.parts();
        let count = parts.len() + scene.self_pairs().len();
        let (mut part, mut from) = (Vec::with_capacity(count), Vec::with_capacity(count));
        part.extend(0..parts.len());
        from.resize(parts.len(), 0);
        for &(deep, other) in scene.self_pairs() {
            part.push(deep);
            from.push(parts[other].body.min(parts[deep].body));
        }
        Movers { part, from }
    }
}

/// `R_ij`, row-major movers × n: a bound of the distance of mover `i`'s
/// part's core from joint `j`'s axis (revolute; 1 for prismatic), 0 for
/// the joints after the part's body and before the mover's first joint.
/// `q_abs_max` bounds `|q|` along the motion (the reach of prismatic joints
/// grows with it).
fn levers(model: &Model, scene: &Scene, movers: &Movers, q_abs_max: &[f64]) -> Vec<f64> {
    let n = model.dof();
    let mut levers = vec![0.0; movers.part.len() * n];
    for ((row, &i), &from) in levers
        .chunks_mut(n.max(1))
        .zip(&movers.part)
        .zip(&movers.from)
    {
        let body = scene.parts()[i].body;
        for j in from.min(n)..body.min(n) {
            row[j] = match model.joints[j].kind {
                JointKind::Revolute => scene.reach_at(model, i, j, q_abs_max),
                JointKind::Prismatic => 1.0,
            };
        }
    }
    levers
}

/// A pair whose carried lower bound exceeds the running minimum by this
/// (m) is not evaluated at the pose: far more than a kernel's rounding (or
/// GJK's tolerance), so its clearance could not have come out at or below
/// that minimum.
const CARRIED_SLACK: f64 = 1e-6;

/// The next pose of an advancement: `next(x, allowance, data, scratch)` is
/// `(x', owner)`, the largest `x' ∈ (x, 1]` over which no part `i` moves by
/// more than `allowance[i]`, and the part whose allowance set it (`None`
/// when none did: no part moves). `scratch` is the caller's buffer.
type Next<'n> = dyn Fn(f64, &[f64], &Data, &mut Vec<(f64, usize)>) -> (f64, Option<usize>) + 'n;

/// What [`advance`] is asked: the options, whether to evaluate every pair,
/// and where to record the envelope (if anywhere).
type Settings<'e> = (&'e MotionOptions, bool, Option<&'e mut Vec<f64>>);

/// Conservative advancement over a motion parameter `x ∈ [0, 1]`:
/// `pose(x, q)` writes the pose and returns the `s` to report for it;
/// `moved(i, x0, x1)` bounds part `i`'s displacement over `[x0, x1]`;
/// `next` gives the next pose (see [`Next`]); with `every_pair`, every
/// pair is evaluated at every pose (the reference of the tests).
///
/// It answers what evaluating every pair at every pose would answer (the
/// same poses, minimum, its pose and pair, pose count), evaluating only
/// the pairs that can matter. Every pair carries a lower bound from pose
/// to pose: its last exact clearance (or, before its first, its
/// closed-form bound, [`Scene::pair_lower_bound`]) less how far its parts
/// may have moved since (a signed distance is 1-Lipschitz in each solid's
/// motion) and [`CARRIED_SLACK`]. At a pose a pair is evaluated where its
/// bound does not stand above the running minimum (which only falls), so
/// the minimum, its pose and pair are exact (ties go to the pair first in
/// the scene's order, as a pass over every pair would keep). A part's
/// allowance is the least of its pairs' values less the floor, with
/// bounds standing in for the pairs not evaluated; a bound is no larger
/// than the value, and the step is monotone in the allowance, so a part's
/// step from bounds is no longer than its exact one. When the shortest
/// step belongs to a part whose allowance a bound sets, the pairs that may
/// set it are evaluated and the step taken again; so the step is the one
/// every pair's exact value gives. Far pairs then cost nothing at a pose,
/// and the near ones one warm-started GJK.
fn advance(
    model: &Model,
    data: &mut Data,
    scene: &Scene,
    (options, every_pair, mut envelope): Settings<'_>,
    pose: impl Fn(f64, &mut [f64]) -> f64,
    moved: impl Fn(usize, f64, f64) -> f64,
    next: &Next<'_>,
) -> Result<MotionClearance> {
    let mut result = MotionClearance::nothing_yet();
    if scene.pair_count() == 0 {
        return Ok(result);
    }
    let mut pairs = CarriedPairs::new(scene, every_pair);
    let mut allowance = vec![0.0; scene.parts().len() + scene.self_pairs().len()];
    let mut q = vec![0.0; model.dof()];
    let mut order = Vec::with_capacity(allowance.len());
    // A joint that does not move keeps its angle's bits, and so its sine
    // and cosine, at every pose.
    let mut trig = KeptTrig::new(model);
    let bodies = part_bodies(scene);
    let mut x = 0.0;
    loop {
        let s = pose(x, &mut q);
        forward_kinematics_kept_trig(model, data, &q, &mut trig)?;
        if !poses_plainly_supported(data, &bodies) {
            scene.check_poses(data)?;
        }
        result.poses += 1;
        // The pair with the least bound first (it is usually the pose's
        // minimum, which then screens the others), then every pair whose
        // bound does not stand above the running minimum.
        let first = pairs.carry(scene, data, &moved, x);
        if let Some(k) = first {
            pairs.evaluate(scene, data, k, x, s, &mut result);
        }
        for k in 0..pairs.value.len() {
            // (A NaN bound proves nothing: evaluated.)
            let stands = pairs.value[k] > result.distance;
            if !pairs.known[k] && !stands {
                pairs.evaluate(scene, data, k, x, s, &mut result);
            }
        }
        pairs.pose_best = None;
        if let Some(rows) = envelope.as_deref_mut() {
            pairs.record(scene, x, rows);
        }
        let done = if result.distance < options.stop_below {
            result.complete = x >= 1.0;
            true
        } else if result.poses >= options.max_poses && x < 1.0 {
            result.complete = false;
            true
        } else {
            x >= 1.0
        };
        if done {
            #[cfg(test)]
            EVALUATED.with(|e| e.set(e.get() + pairs.evaluated));
            return Ok(result);
        }
        // The floor the allowances were computed for (settling a part
        // refreshes the parts it touched).
        let mut computed_for = None;
        x = loop {
            // The largest step that keeps every part above m − ε(m).
            let slack = options
                .tolerance
                .max(options.relative_tolerance * (result.distance - options.level));
            let floor = result.distance - slack;
            if computed_for != Some(floor.to_bits()) {
                pairs.allowances(floor, &mut allowance);
                computed_for = Some(floor.to_bits());
            }
            let (to, owner) = next(x, &allowance, data, &mut order);
            match owner {
                Some(part) if pairs.exact[part] > allowance[part] => {
                    pairs.settle(
                        scene,
                        data,
                        part,
                        floor,
                        (x, s),
                        &mut result,
                        &mut allowance,
                    );
                }
                _ => break to,
            }
        };
    }
}

#[cfg(test)]
thread_local! {
    /// Pair evaluations of this thread's advancements (for the tests).
    static EVALUATED: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// The pairs' state in [`advance`], in the scene's pair order.
struct CarriedPairs {
    /// Each pair's last lower bound (exact clearance or closed-form bound)
    /// and the `x` it holds at; `−∞`: none yet.
    anchor: Vec<(f64, f64)>,
    /// At this pose: the pair's exact clearance (`known`) or its carried
    /// lower bound.
    value: Vec<f64>,
    known: Vec<bool>,
    /// The pairs' GJK starts (each from its simplex at its last pose).
    starts: PairStarts,
    /// Each pair's mover (see [`Movers`]): its part for an obstacle pair,
    /// `P + s` for self pair `s`.
    mover: Vec<usize>,
    /// The least exact contribution to each mover's allowance (per pose).
    exact: Vec<f64>,
    /// The pair that set `result` at this pose, for ties.
    pose_best: Option<usize>,
    /// Every pair evaluated at every pose (no bound carried).
    every: bool,
    /// Pair evaluations so far (for the tests).
    evaluated: usize,
    /// Obstacles (`M`).
    obstacles: usize,
    /// Parts (`P`).
    n_parts: usize,
}

impl CarriedPairs {
    fn new(scene: &Scene, every: bool) -> Self {
        let m = scene.obstacles().len();
        let count = scene.pair_count();
        let n_parts = scene.parts().len();
        let first = n_parts * m;
        let mover: Vec<usize> = (0..count)
            .map(|k| {
                if k < first {
                    k / m.max(1)
                } else {
                    n_parts + (k - first)
                }
            })
            .collect();
        CarriedPairs {
            anchor: vec![(f64::NEG_INFINITY, 0.0); count],
            value: vec![f64::NEG_INFINITY; count],
            known: vec![false; count],
            starts: PairStarts::new(count),
            mover,
            exact: vec![f64::INFINITY; n_parts + scene.self_pairs().len()],
            pose_best: None,
            every,
            evaluated: 0,
            obstacles: m,
            n_parts,
        }
    }

    /// Every pair's lower bound at the pose `x` (robot placed in `data`):
    /// its anchor carried by its parts' motion since; a pair without one
    /// takes its closed-form bound here (a hull or box pair; the others,
    /// whose kernels cost no more than a bound, stay at `−∞`). Returns the
    /// pair with the least bound (the first on a tie; the first pair when
    /// the first bound is NaN), `None` without pairs.
    fn carry(
        &mut self,
        scene: &Scene,
        data: &Data,
        moved: &impl Fn(usize, f64, f64) -> f64,
        x: f64,
    ) -> Option<usize> {
        let mut first: Option<(usize, f64)> = None;
        let every = self.every;
        for (k, ((value, known), (anchor, &mover))) in self
            .value
            .iter_mut()
            .zip(&mut self.known)
            .zip(self.anchor.iter_mut().zip(&self.mover))
            .enumerate()
        {
            *known = false;
            let (b, x0) = *anchor;
            *value = if every {
                f64::NEG_INFINITY
            } else if b == f64::NEG_INFINITY {
                let (part, obstacle) = scene.pair(k);
                if scene.pair_has_polytope(part, obstacle) {
                    let bound = scene.pair_lower_bound(data, part, obstacle);
                    *anchor = (bound, x);
                    bound - CARRIED_SLACK
                } else {
                    f64::NEG_INFINITY
                }
            } else {
                b - moved(mover, x0, x) - CARRIED_SLACK
            };
            if first.is_none_or(|(_, least)| *value < least) {
                first = Some((k, *value));
            }
        }
        first.map(|(k, _)| k)
    }

    /// Evaluates pair `k` exactly at the pose `x` (reported as `s`),
    /// keeping a smaller clearance in `result` (on a tie, the pair first
    /// in the scene's order at this pose).
    #[allow(clippy::too_many_arguments)]
    fn evaluate(
        &mut self,
        scene: &Scene,
        data: &Data,
        k: usize,
        x: f64,
        s: f64,
        result: &mut MotionClearance,
    ) {
        let (part, obstacle) = scene.pair(k);
        let c = self.starts.pair_clearance(scene, data, k, part, obstacle);
        self.evaluated += 1;
        self.known[k] = true;
        self.value[k] = c.distance;
        self.anchor[k] = (c.distance, x);
        let wins = c.distance < result.distance
            || (c.distance == result.distance && self.pose_best.is_some_and(|b| k < b));
        if wins {
            result.distance = c.distance;
            result.s = s;
            result.pair = Some(c);
            self.pose_best = Some(k);
        }
    }

    /// Each mover's allowance into `allowance`: a part's is its obstacle
    /// pairs' least value less `floor`, a self pair's its value less
    /// `floor` (its own motion bound, [`Movers`], takes the whole room);
    /// records, per mover, the least allowance its exact values alone give
    /// (an allowance set by a bound is below it).
    fn allowances(&mut self, floor: f64, allowance: &mut [f64]) {
        // Mover by mover as `refresh` takes them (the same minima in the
        // same order), the parts' pairs by chunks of `M`.
        let (m, parts) = (self.obstacles, self.n_parts);
        let (part_rooms, pair_rooms) = allowance.split_at_mut(parts);
        let (part_exact, pair_exact) = self.exact.split_at_mut(parts);
        if m == 0 {
            part_rooms.fill(f64::INFINITY);
            part_exact.fill(f64::INFINITY);
        } else {
            for ((room, exact), (values, known)) in part_rooms.iter_mut().zip(part_exact).zip(
                self.value[..parts * m]
                    .chunks_exact(m)
                    .zip(self.known[..parts * m].chunks_exact(m)),
            ) {
                let (mut low, mut low_exact) = (f64::INFINITY, f64::INFINITY);
                for (&value, &known) in values.iter().zip(known) {
                    let r = value - floor;
                    low = low.min(r);
                    if known {
                        low_exact = low_exact.min(r);
                    }
                }
                *room = low;
                *exact = low_exact;
            }
        }
        for ((room, exact), (&value, &known)) in pair_rooms
            .iter_mut()
            .zip(pair_exact)
            .zip(self.value[parts * m..].iter().zip(&self.known[parts * m..]))
        {
            let r = value - floor;
            *room = f64::INFINITY.min(r);
            *exact = if known {
                f64::INFINITY.min(r)
            } else {
                f64::INFINITY
            };
        }
    }

    /// [`CarriedPairs::allowances`] of mover `p` alone.
    fn refresh(&mut self, p: usize, floor: f64, allowance: &mut [f64]) {
        let (mut low, mut low_exact) = (f64::INFINITY, f64::INFINITY);
        for k in self.pairs_of(p) {
            let r = self.value[k] - floor;
            low = low.min(r);
            if self.known[k] {
                low_exact = low_exact.min(r);
            }
        }
        allowance[p] = low;
        self.exact[p] = low_exact;
    }

    /// The pairs whose room mover `p` is given: part `p`'s obstacle pairs
    /// (`p · M …`), or self pair `p − P` (pair `P · M + p − P`).
    fn pairs_of(&self, p: usize) -> std::ops::Range<usize> {
        let m = self.obstacles;
        if p < self.n_parts {
            p * m..(p + 1) * m
        } else {
            let k = self.n_parts * m + (p - self.n_parts);
            k..k + 1
        }
    }

    /// Appends the envelope row of the pose `x` (see
    /// [`cubic_clearance_with_envelope`]): each part's least obstacle-pair
    /// value, then each self pair's (exact or a carried bound).
    fn record(&self, scene: &Scene, x: f64, rows: &mut Vec<f64>) {
        let m = scene.obstacles().len();
        let parts = scene.parts().len();
        rows.reserve(1 + parts + self.value.len() - parts * m);
        rows.push(x);
        rows.extend((0..parts).map(|part| {
            self.value[part * m..(part + 1) * m]
                .iter()
                .fold(f64::INFINITY, |a, &b| a.min(b))
        }));
        rows.extend_from_slice(&self.value[parts * m..]);
    }

    /// Evaluates the pairs of mover `p` (a part's obstacle pairs, or a
    /// self pair) whose bound at this pose gives it less room than its
    /// exact values do, so that its allowance becomes exact.
    #[allow(clippy::too_many_arguments)]
    fn settle(
        &mut self,
        scene: &Scene,
        data: &Data,
        p: usize,
        floor: f64,
        (x, s): (f64, f64),
        result: &mut MotionClearance,
        allowance: &mut [f64],
    ) {
        let exact = self.exact[p];
        for k in self.pairs_of(p) {
            if !self.known[k] && self.value[k] - floor < exact {
                self.evaluate(scene, data, k, x, s, result);
            }
        }
        self.refresh(p, floor, allowance);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithm::forward_kinematics;
    use crate::collision::Obstacle;
    use crate::test_support::{random_motion, urdf_benchmark_scenes};
    use nalgebra::Vector3;

    /// The carried bounds change nothing but the work: on random motions
    /// of the UR5 and Panda benchmark scenes (hulls, finger boxes, self
    /// pairs), short and long, as lines (cubic and straight) and as spline
    /// pieces, at two margins and with a pose budget that runs out, the
    /// advancement gives what evaluating every pair at every pose gives:
    /// the same pose count, completeness and minimum pair, and the
    /// minimum's pose and distance to GJK's rounding (each pair's GJK starts from its own last
    /// simplex, which differs when poses were skipped); with far fewer pair
    /// evaluations. Motions whose minimum is an overlap are compared too:
    /// a hull–hull depth is the project's EPA's, certified to 1e-10 m
    /// whatever simplex it starts from (`docs/collision.md`).
    #[test]
    fn carried_bounds_give_every_pairs_answer() {
        let mut uniform = crate::test_support::uniform(0x510e_527f_ade6_82d1);
        let (mut checked, mut worst, mut overlapping) = (0, 0.0f64, 0);
        let (mut skipping, mut every) = (0, 0);
        for (scenario, scene) in urdf_benchmark_scenes() {
            let name = &scenario.name;
            let model = &scenario.model;
            let n = model.dof();
            let mut data = Data::new(model);
            for trial in 0..24 {
                let reach = [0.05, 0.3, 1.2][trial % 3];
                let (q0, q1) = random_motion(model, &mut uniform, reach);
                let v0: Vec<f64> = (0..n).map(|_| 0.8 * (2.0 * uniform() - 1.0)).collect();
                let v1: Vec<f64> = (0..n).map(|_| 0.8 * (2.0 * uniform() - 1.0)).collect();
                let piece = SplinePiece::new(&q0, &v0, &q1, &v1, 0.9).unwrap();
                for (margin, max_poses) in [(0.0, 100_000), (0.05, 100_000), (0.0, 9)] {
                    let options = MotionOptions {
                        tolerance: 1e-4,
                        relative_tolerance: 0.05,
                        level: margin,
                        max_poses,
                        ..MotionOptions::default()
                    };
                    for kind in 0..3 {
                        let mut run = |every_pair: bool| {
                            EVALUATED.with(|e| e.set(0));
                            let got = match kind {
                                0 | 1 => {
                                    let profile =
                                        [MotionProfile::Cubic, MotionProfile::Straight][kind];
                                    line_advancement(
                                        model,
                                        &mut data,
                                        &scene,
                                        (&q0, &q1),
                                        profile,
                                        &options,
                                        every_pair,
                                        None,
                                    )
                                }
                                _ => piece_advancement(
                                    model, &mut data, &scene, &piece, &options, every_pair,
                                ),
                            }
                            .unwrap();
                            (got, EVALUATED.with(|e| e.get()))
                        };
                        let (want, all) = run(true);
                        // An overlap's depth is EPA's, certified to its
                        // bracket (1e-10 m) whatever simplex it starts from.
                        let tolerance = if want.distance < 0.0 {
                            overlapping += 1;
                            1e-9
                        } else {
                            1e-12
                        };
                        let (got, some) = run(false);
                        let what = format!("{name} trial {trial} kind {kind} margin {margin}");
                        assert_eq!(want.poses, got.poses, "{what}");
                        assert_eq!(want.complete, got.complete, "{what}");
                        // A self pair (two hulls, a warm-started GJK) now
                        // sets steps on its own room, so its last-bit
                        // distances can move a pose by a rounding.
                        assert!((want.s - got.s).abs() <= 1e-12, "{what}");
                        let (a, b) = (want.pair.unwrap(), got.pair.unwrap());
                        assert_eq!((a.part, a.obstacle), (b.part, b.obstacle), "{what}");
                        let gap = (want.distance - got.distance).abs();
                        assert!(gap <= tolerance, "{what}: {want:?} {got:?}");
                        worst = worst.max(gap);
                        skipping += some;
                        every += all;
                        checked += 1;
                    }
                }
            }
        }
        assert!(checked >= 600, "{checked}");
        // Far pairs cost nothing at most poses.
        assert!(
            5 * skipping < every,
            "{skipping} of {every} pair evaluations"
        );
        eprintln!(
            "{checked} advancements ({overlapping} ending in an overlap), worst gap {worst:e}, \
             {skipping} of {every} evaluations"
        );
    }

    /// A self pair's own motion bound holds and is the tighter one: along
    /// random joint-space lines of the UR5 and Panda benchmark scenes, for
    /// every self pair, (a) no vertex of the deeper part moves relative to
    /// the other part's body by more than the pair's chain speed times the
    /// step, nor (b) by more than the allowance over the step its bound at
    /// the pose allows; (c) the pair's true distance (brute force over
    /// sampled poses, overlaps left out) never changes by more than either;
    /// and (d) the chain speed never exceeds the sum of the two parts'
    /// world speeds the advancement used before (mostly below it).
    #[test]
    fn self_pair_bound_holds_along_random_motions() {
        use crate::collision::motion_check::pair_distance_at;
        let mut uniform = crate::test_support::uniform(0x6a09_e667_f3bc_c908);
        let (mut checked, mut tighter, mut compared) = (0, 0, 0);
        for (scenario, scene) in urdf_benchmark_scenes() {
            let name = &scenario.name;
            if scene.self_pairs().is_empty() {
                continue;
            }
            let model = &scenario.model;
            let n = model.dof();
            let (p, m) = (scene.parts().len(), scene.obstacles().len());
            let mut data = Data::new(model);
            let mut probe = Data::new(model);
            for trial in 0..12 {
                let reach = [0.05, 0.3, 1.2][trial % 3];
                let (q0, q1) = random_motion(model, &mut uniform, reach);
                let line =
                    LineMotion::new(model, &data, &scene, &q0, &q1, &MotionOptions::default())
                        .unwrap();
                let local = LocalSpeed::new(model, &line.movers, &line.levers, &line.dq);
                let at = |h: f64| -> Vec<f64> { (0..n).map(|j| q0[j] + line.dq[j] * h).collect() };
                let h0 = 0.8 * uniform();
                forward_kinematics(model, &mut data, &at(h0)).unwrap();
                for (sp, &(deep, other)) in scene.self_pairs().iter().enumerate() {
                    let mover = p + sp;
                    let v = line.speed[mover];
                    compared += 1;
                    assert!(v <= line.speed[deep] + line.speed[other] + 1e-15);
                    tighter += usize::from(v < line.speed[deep] + line.speed[other]);
                    let allowance = 0.002 + 0.03 * uniform();
                    let step = local.step(&scene, &data, mover, allowance).min(1.0 - h0);
                    let (bd, bo) = (scene.parts()[deep].body, scene.parts()[other].body);
                    let relative = |d: &Data, x: &Vector3<f64>| -> Vector3<f64> {
                        let o = &d.body_poses[bo];
                        o.rotation.transpose()
                            * (d.body_poses[bd].transform_point(x) - o.translation)
                    };
                    let d0 = pair_distance_at(&scene, &data, deep, m + sp);
                    for k in 1..=40 {
                        // (a) and (c) over the rest of the line, (b) and (c)
                        // over the pose bound's step.
                        for (t, room) in [
                            (h0 + (1.0 - h0) * k as f64 / 40.0, None),
                            (h0 + step * k as f64 / 40.0, Some(allowance)),
                        ] {
                            forward_kinematics(model, &mut probe, &at(t)).unwrap();
                            let limit = room.unwrap_or(v * (t - h0)) + 1e-12;
                            for x in &scene.parts()[deep].vertices {
                                let moved = (relative(&probe, x) - relative(&data, x)).norm();
                                assert!(moved <= limit, "{name} pair {sp}: {moved} > {limit}");
                            }
                            let d = pair_distance_at(&scene, &probe, deep, m + sp);
                            if d >= 0.0 && d0 >= 0.0 {
                                assert!((d - d0).abs() <= limit + 1e-9, "{name} pair {sp}");
                                checked += 1;
                            }
                        }
                    }
                }
            }
        }
        assert!(checked > 10_000, "{checked}");
        // (Equal where no joint before the other body moves.)
        assert!(tighter * 3 >= compared * 2, "{tighter} of {compared}");
    }

    /// Every vertex of `part` stays within `allowance` of where it is in
    /// `start` (the pose at `from`) over `from … from + step` of the motion
    /// `at`, sampled at 50 poses.
    #[allow(clippy::too_many_arguments)]
    fn assert_vertices_stay_within(
        model: &Model,
        start: &Data,
        probe: &mut Data,
        part: &crate::collision::scene::RobotPart,
        at: &dyn Fn(f64) -> Vec<f64>,
        from: f64,
        step: f64,
        allowance: f64,
    ) {
        let pose0 = &start.body_poses[part.body];
        for k in 1..=50 {
            let t = from + step * k as f64 / 50.0;
            forward_kinematics(model, probe, &at(t)).unwrap();
            let pose = &probe.body_poses[part.body];
            for v in &part.vertices {
                let moved = (pose.transform_point(v) - pose0.transform_point(v)).norm();
                assert!(
                    moved <= allowance + 1e-12,
                    "part {} moved {moved} > {allowance} over {}",
                    part.name,
                    t - from
                );
            }
        }
    }

    /// A number of the kinds that decide orders and minima: a repeat of an
    /// earlier one (ties), a signed zero, an infinity, a NaN, or a plain
    /// value (`pool` the earlier ones).
    fn awkward(uniform: &mut impl FnMut() -> f64, pool: &mut Vec<f64>, nan: bool) -> f64 {
        let pick = uniform();
        let x = if pick < 0.15 && !pool.is_empty() {
            pool[(uniform() * pool.len() as f64) as usize % pool.len()]
        } else if pick < 0.2 {
            0.0
        } else if pick < 0.25 {
            -0.0
        } else if pick < 0.28 {
            f64::INFINITY
        } else if pick < 0.3 {
            f64::NEG_INFINITY
        } else if pick < 0.32 && nan {
            f64::NAN
        } else {
            0.02 * (2.0 * uniform() - 1.0) + 0.01
        };
        pool.push(x);
        x
    }

    /// The line's step without the one-by-one picking is the picking's
    /// (`line_step_by_selection`, the visit as it was): the same step to
    /// the bit and the same part, with and without the bounds at the pose,
    /// on allowances with ties, signed zeros, infinities and NaN, and
    /// parts that do not move.
    #[test]
    fn the_line_step_is_the_selections() {
        let mut uniform = crate::test_support::uniform(0x3c6e_f372_fe94_f82b);
        let obstacle = Obstacle::Sphere {
            center: Vector3::new(0.5, 0.0, 0.4),
            radius: 0.05,
        };
        let (mut compared, mut owned, mut with_nan) = (0, 0, 0);
        for model in [Model::ur5(), Model::panda()] {
            let scene = Scene::new(&model, std::slice::from_ref(&obstacle)).unwrap();
            let n = model.dof();
            let mut data = Data::new(&model);
            let (mut order, mut picked) = (Vec::new(), Vec::new());
            for trial in 0..400 {
                let q0: Vec<f64> = (0..n).map(|_| 3.0 * (2.0 * uniform() - 1.0)).collect();
                let dq: Vec<f64> = (0..n)
                    .map(|j| {
                        if uniform() < 0.2 && j > 0 {
                            0.0
                        } else {
                            0.6 * (2.0 * uniform() - 1.0)
                        }
                    })
                    .collect();
                let q1: Vec<f64> = q0.iter().zip(&dq).map(|(a, d)| a + d).collect();
                let line =
                    LineMotion::new(&model, &data, &scene, &q0, &q1, &MotionOptions::default())
                        .unwrap();
                let local = LocalSpeed::new(&model, &line.movers, &line.levers, &line.dq);
                forward_kinematics(&model, &mut data, &q0).unwrap();
                let mut pool = Vec::new();
                let nan = trial % 4 == 0;
                let allowance: Vec<f64> = (0..line.speed.len())
                    .map(|_| awkward(&mut uniform, &mut pool, nan))
                    .collect();
                with_nan += usize::from(allowance.iter().any(|a| a.is_nan()));
                for local in [Some(&local), None] {
                    let got = line_step(&scene, &data, &line.speed, local, &allowance, &mut order);
                    picked.clear();
                    picked.extend(
                        (0..line.speed.len())
                            .filter(|&i| line.speed[i] > 0.0)
                            .map(|i| (allowance[i] / line.speed[i], i)),
                    );
                    let want = line_step_by_selection(
                        &scene,
                        &data,
                        &line.speed,
                        local,
                        &allowance,
                        &mut picked,
                    );
                    assert_eq!(got.0.to_bits(), want.0.to_bits(), "{got:?} {want:?}");
                    assert_eq!(got.1, want.1);
                    compared += 1;
                    owned += usize::from(want.1.is_some());
                }
            }
        }
        assert!(compared >= 1600 && owned * 2 > compared && with_nan > 50);
    }

    /// A spline piece's chain rates from the joints' speeds formed once are
    /// those each mover's own sum forms, to the bit (joints at rest, signed
    /// zeros among the coefficients and levers).
    #[test]
    fn chain_rates_from_kept_speeds_are_the_movers_own() {
        let mut uniform = crate::test_support::uniform(0x9b05_688c_2b3e_6c1f);
        let mut checked = 0;
        for _ in 0..2000 {
            let n = 1 + (uniform() * 9.0) as usize;
            let entry = |uniform: &mut dyn FnMut() -> f64| {
                if uniform() < 0.2 {
                    [0.0, -0.0][(uniform() * 2.0) as usize % 2]
                } else {
                    4.0 * uniform() - 2.0
                }
            };
            let coefficients: Vec<[f64; 4]> = (0..n)
                .map(|_| {
                    [
                        entry(&mut uniform),
                        entry(&mut uniform),
                        entry(&mut uniform),
                        entry(&mut uniform),
                    ]
                })
                .collect();
            let lever: Vec<f64> = (0..n).map(|_| entry(&mut uniform).abs()).collect();
            let s = [0.0, 1.0, uniform()][(uniform() * 3.0) as usize % 3];
            let mut speeds = [0.0; MAX_LOCAL_JOINTS];
            for (v, [_, c1, c2, c3]) in speeds.iter_mut().zip(&coefficients) {
                *v = (c1 + s * (2.0 * c2 + 3.0 * s * c3)).abs();
            }
            assert_eq!(
                chain_rate_from_speeds(&lever, &speeds).to_bits(),
                chain_rate(&lever, &coefficients, s).to_bits()
            );
            checked += 1;
        }
        assert_eq!(checked, 2000);
    }

    /// The allowances of every mover at once, and the least carried bound
    /// of a pose, are those of the code they replaced: `refresh` mover by
    /// mover, and the first least value of a pass over the pairs (the
    /// first pair when its value is NaN), to the bit, on values with ties,
    /// signed zeros, infinities and NaN.
    #[test]
    fn allowances_and_the_least_bound_are_the_pairwise_ones() {
        let mut uniform = crate::test_support::uniform(0xa54f_f53a_5f1d_36f1);
        let mut checked = 0;
        for (scenario, scene) in urdf_benchmark_scenes() {
            let name = &scenario.name;
            let mut data = Data::new(&scenario.model);
            forward_kinematics(&scenario.model, &mut data, &vec![0.0; scenario.model.dof()])
                .unwrap();
            let movers = scene.parts().len() + scene.self_pairs().len();
            for _ in 0..200 {
                let mut pairs = CarriedPairs::new(&scene, false);
                let mut pool = Vec::new();
                // Carried bounds: every anchor set, moved by an awkward amount.
                for anchor in pairs.anchor.iter_mut() {
                    let b = awkward(&mut uniform, &mut pool, true);
                    *anchor = (if b == f64::NEG_INFINITY { 0.0 } else { b }, 0.0);
                }
                let moves: Vec<f64> = (0..movers)
                    .map(|_| awkward(&mut uniform, &mut pool, true).abs())
                    .collect();
                let first = pairs.carry(&scene, &data, &|i, _, _| moves[i], 0.5);
                let mut want = None;
                for k in 0..pairs.value.len() {
                    if want.is_none_or(|f: usize| pairs.value[k] < pairs.value[f]) {
                        want = Some(k);
                    }
                }
                assert_eq!(first, want);
                for known in pairs.known.iter_mut() {
                    *known = uniform() < 0.5;
                }
                let floor = awkward(&mut uniform, &mut pool, false);
                let mut got = vec![0.0; movers];
                pairs.allowances(floor, &mut got);
                let got_exact = pairs.exact.clone();
                let mut want = vec![0.0; movers];
                for p in 0..movers {
                    pairs.refresh(p, floor, &mut want);
                }
                for p in 0..movers {
                    assert_eq!(got[p].to_bits(), want[p].to_bits(), "{name} mover {p}");
                    assert_eq!(got_exact[p].to_bits(), pairs.exact[p].to_bits());
                }
                checked += 1;
            }
        }
        assert!(checked >= 400, "{checked}");
    }

    /// The line's step is the least over the parts of each part's own
    /// longest step (chain or pose bound): no part is allowed past its
    /// allowance. (The step routine used to keep a later part's longer
    /// pose bound as the step even when an earlier part allowed less.)
    #[test]
    fn the_line_step_keeps_every_part_within_its_allowance() {
        let mut uniform = crate::test_support::uniform(0x1f83_d9ab_fb41_bd6b);
        let obstacle = Obstacle::Sphere {
            center: Vector3::new(0.5, 0.0, 0.4),
            radius: 0.05,
        };
        let (mut checked, mut skipped) = (0, 0);
        for model in [Model::ur5(), Model::panda()] {
            let scene = Scene::new(&model, std::slice::from_ref(&obstacle)).unwrap();
            let n = model.dof();
            let mut data = Data::new(&model);
            let mut order = Vec::new();
            for _ in 0..200 {
                let q0: Vec<f64> = (0..n).map(|_| 3.0 * (2.0 * uniform() - 1.0)).collect();
                let dq: Vec<f64> = (0..n).map(|_| 0.6 * (2.0 * uniform() - 1.0)).collect();
                let q1: Vec<f64> = q0.iter().zip(&dq).map(|(a, d)| a + d).collect();
                let line =
                    LineMotion::new(&model, &data, &scene, &q0, &q1, &MotionOptions::default())
                        .unwrap();
                let local = LocalSpeed::new(&model, &line.movers, &line.levers, &line.dq);
                let h = 0.8 * uniform();
                let q: Vec<f64> = (0..n).map(|j| q0[j] + dq[j] * h).collect();
                forward_kinematics(&model, &mut data, &q).unwrap();
                // Allowances of very different sizes, so that long pose
                // bounds meet short chain steps.
                let allowance: Vec<f64> = (0..line.speed.len())
                    .map(|_| 1e-4 * 10f64.powf(3.0 * uniform()))
                    .collect();
                let (step, owner) = line_step(
                    &scene,
                    &data,
                    &line.speed,
                    Some(&local),
                    &allowance,
                    &mut order,
                );
                let owner = owner.unwrap();
                for (i, &v) in line.speed.iter().enumerate() {
                    if v <= 0.0 {
                        continue;
                    }
                    let own = (allowance[i] / v).max(local.step(&scene, &data, i, allowance[i]));
                    assert!(step <= own, "part {i}: step {step} > its own {own}");
                    skipped += usize::from(i != owner);
                    checked += 1;
                }
                let v = line.speed[owner];
                let own =
                    (allowance[owner] / v).max(local.step(&scene, &data, owner, allowance[owner]));
                assert_eq!(step, own);
            }
        }
        assert!(checked > 1000 && skipped > 0, "{checked} {skipped}");
    }

    /// The pose-local bound of a part's motion holds: over the step it
    /// allows, no vertex of any part moves by more than the allowance
    /// (sampled finely along random joint-space lines of the UR5 and the
    /// Panda), and it allows longer steps than the chain lengths.
    #[test]
    fn local_speed_bounds_every_vertex_motion_and_beats_the_chain_lengths() {
        let mut uniform = crate::test_support::uniform(0x2545_f491_4f6c_dd1d);
        let obstacle = Obstacle::Sphere {
            center: Vector3::new(0.5, 0.0, 0.4),
            radius: 0.05,
        };
        let (mut longer, mut compared) = (0, 0);
        for model in [Model::ur5(), Model::panda()] {
            let scene = Scene::new(&model, std::slice::from_ref(&obstacle)).unwrap();
            assert!(scene.has_costly_pairs());
            let n = model.dof();
            let mut data = Data::new(&model);
            let mut probe = Data::new(&model);
            for _ in 0..20 {
                let q0: Vec<f64> = (0..n).map(|_| 3.0 * (2.0 * uniform() - 1.0)).collect();
                let dq: Vec<f64> = (0..n).map(|_| 0.6 * (2.0 * uniform() - 1.0)).collect();
                let q1: Vec<f64> = q0.iter().zip(&dq).map(|(a, d)| a + d).collect();
                let q_abs_max: Vec<f64> = q0
                    .iter()
                    .zip(&q1)
                    .map(|(a, b)| a.abs().max(b.abs()))
                    .collect();
                let movers = Movers::new(&scene);
                let levers = levers(&model, &scene, &movers, &q_abs_max);
                let local = LocalSpeed::new(&model, &movers, &levers, &dq);
                let at = |h: f64| -> Vec<f64> { (0..n).map(|j| q0[j] + dq[j] * h).collect() };
                let h = 0.8 * uniform();
                forward_kinematics(&model, &mut data, &at(h)).unwrap();
                for (i, part) in scene.parts().iter().enumerate() {
                    let allowance = 0.002 + 0.03 * uniform();
                    let step = local.step(&scene, &data, i, allowance);
                    let chain: f64 = (0..n).map(|j| levers[i * n + j] * dq[j].abs()).sum();
                    if chain > 0.0 {
                        compared += 1;
                        longer += usize::from(step > allowance / chain);
                    }
                    let step = step.min(1.0 - h);
                    assert_vertices_stay_within(
                        &model, &data, &mut probe, part, &at, h, step, allowance,
                    );
                }
            }
        }
        // The bound at the pose is the tighter one nearly everywhere.
        assert!(longer * 10 >= compared * 8, "{longer} of {compared}");
    }

    /// The same for a spline piece with nonzero end velocities (joints
    /// that turn back inside the piece): no vertex moves by more than the
    /// allowance over the step the bound at the pose allows.
    #[test]
    fn piece_bound_at_the_pose_holds_every_vertex_motion() {
        let mut uniform = crate::test_support::uniform(0x9e37_79b9_7f4a_7c15);
        let obstacle = Obstacle::Sphere {
            center: Vector3::new(0.5, 0.0, 0.4),
            radius: 0.05,
        };
        let (mut longer, mut compared) = (0, 0);
        for model in [Model::ur5(), Model::panda()] {
            let scene = Scene::new(&model, std::slice::from_ref(&obstacle)).unwrap();
            let n = model.dof();
            let mut data = Data::new(&model);
            let mut probe = Data::new(&model);
            for _ in 0..20 {
                let mut random = |scale: f64| -> Vec<f64> {
                    (0..n).map(|_| scale * (2.0 * uniform() - 1.0)).collect()
                };
                let (q0, v0, dq, v1) = (random(2.5), random(1.5), random(0.5), random(1.5));
                let q1: Vec<f64> = q0.iter().zip(&dq).map(|(a, d)| a + d).collect();
                let piece = SplinePiece::new(&q0, &v0, &q1, &v1, 0.7).unwrap();
                let coefficients: Vec<[f64; 4]> = (0..n).map(|j| piece.coefficients(j)).collect();
                let q_abs_max: Vec<f64> = (0..n)
                    .map(|j| {
                        let [lo, hi] = piece.range(j);
                        lo.abs().max(hi.abs())
                    })
                    .collect();
                let movers = Movers::new(&scene);
                let levers = levers(&model, &scene, &movers, &q_abs_max);
                let curvature: Vec<f64> = coefficients
                    .iter()
                    .map(|[_, _, c2, c3]| (2.0 * c2).abs().max((2.0 * c2 + 6.0 * c3).abs()))
                    .collect();
                let at = |s: f64| -> Vec<f64> {
                    coefficients
                        .iter()
                        .map(|[c0, c1, c2, c3]| c0 + s * (c1 + s * (c2 + s * c3)))
                        .collect()
                };
                let s = 0.8 * uniform();
                let speeds: Vec<f64> = coefficients
                    .iter()
                    .map(|[_, c1, c2, c3]| (c1 + s * (2.0 * c2 + 3.0 * s * c3)).abs())
                    .collect();
                forward_kinematics(&model, &mut data, &at(s)).unwrap();
                for (i, part) in scene.parts().iter().enumerate() {
                    let lever = &levers[i * n..(i + 1) * n];
                    let allowance = 0.002 + 0.03 * uniform();
                    let (b, a) = piece_bound_at(
                        &model, &scene, &data, &movers, i, lever, &speeds, &curvature,
                    );
                    let step = positive_root(a, b, allowance);
                    if !step.is_finite() {
                        continue;
                    }
                    let b_chain: f64 = lever.iter().zip(&speeds).map(|(r, v)| r * v).sum();
                    let a_chain: f64 = 0.5
                        * lever
                            .iter()
                            .zip(&curvature)
                            .map(|(r, a)| r * a)
                            .sum::<f64>();
                    compared += 1;
                    longer += usize::from(step > positive_root(a_chain, b_chain, allowance));
                    let step = step.min(1.0 - s);
                    assert_vertices_stay_within(
                        &model, &data, &mut probe, part, &at, s, step, allowance,
                    );
                }
            }
        }
        assert!(longer * 10 >= compared * 7, "{longer} of {compared}");
    }
}
