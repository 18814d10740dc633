//! The dense clearance check of a step or a connection (SPEC §3), with the
//! same answer as [`crate::collision::dense_clearance`] to the bit, for less
//! work.
//!
//! That policy runs the conservative advancement and then evaluates every
//! pair at [`DENSE_POSES`] evenly spaced poses, keeping a pose's minimum
//! when it is strictly below the smallest clearance found so far. Once the
//! advancement has run, that smallest clearance `m` is known before any of
//! those poses; a pose can only change the answer where some pair comes
//! below `m`. Along the cubic `q(h) = q0 + (q1 − q0)·h` a part `i` moves by
//! at most `V_i·|h − h'|` between two poses (`V_i = Σ_j R_ij·|Δq_j|`, the
//! lever bounds of the advancement), and its clearance to any obstacle is
//! 1-Lipschitz in that motion (a self pair's in the sum of its two parts'
//! motions). So from the last pose where part `i`'s clearances were
//! evaluated (or bounded below), `d_i − V_i·|h − h_i|` bounds them at pose
//! `h`; a part whose bound is above the running minimum (plus
//! [`SKIP_SLACK`] for rounding) is not evaluated there, and a pose where no
//! part needs evaluating is skipped with its forward kinematics. Every
//! skipped pair is proven above the running minimum, so it could not have
//! been strictly below it: the minimum, its pose and its pair are those of
//! the policy (checked to the bit by the tests below).

use crate::algorithm::{forward_kinematics, Data};
use crate::collision::{
    dense_advancement_with_envelope, envelope_row, pair_clearance, pair_distance_at,
    MotionClearance, Scene, ADVANCEMENT_TOLERANCE, CLEARANCE_TOLERANCE, DENSE_POSES,
};
use crate::error::Result;
use crate::model::{JointKind, Model};
use crate::trajectory::blend;

/// A part or self pair is skipped only when its bound exceeds the running
/// minimum by this (m): far more than the rounding of a distance kernel, so
/// a skipped pair's computed clearance could not have come out below it.
pub const SKIP_SLACK: f64 = 1e-6;

/// [`crate::collision::dense_clearance`] of the rest-to-rest cubic
/// `q0 → q1`: the same advancement and the same [`DENSE_POSES`] poses,
/// skipping the parts (and poses) proven not to come below the running
/// minimum. Allocates its per-call bounds (a few numbers per part).
pub fn dense_clearance_skipping(
    model: &Model,
    data: &mut Data,
    scene: &Scene,
    q0: &[f64],
    q1: &[f64],
    margin: f64,
) -> Result<MotionClearance> {
    let mut envelope = Vec::new();
    let mut along =
        dense_advancement_with_envelope(model, data, scene, q0, q1, margin, &mut envelope)?;
    if scene.pair_count() == 0 {
        return Ok(along);
    }
    let width = envelope_row(scene);
    // The envelope's row at or before the pose (rows ascend in h).
    let mut row = 0;
    let n = model.dof();
    let m = scene.obstacles().len();
    let parts = scene.parts().len();
    let (speed, self_speed) = motion_speeds(model, scene, q0, q1);
    // (h, d): at pose h every clearance of the part (self pair) was ≥ d.
    let mut part_anchor = vec![(0.0, f64::NEG_INFINITY); parts];
    let mut self_anchor = vec![(0.0, f64::NEG_INFINITY); scene.self_pairs().len()];
    let mut q = vec![0.0; n];
    let mut part_needed = vec![false; parts];
    let mut self_needed = vec![false; self_anchor.len()];
    for j in 0..DENSE_POSES {
        let s = j as f64 / (DENSE_POSES - 1) as f64;
        let h = blend(s).0;
        let ceiling = along.distance + SKIP_SLACK;
        let mut parts_any = mark_needed(&mut part_needed, &part_anchor, &speed, h, ceiling);
        let mut self_any = mark_needed(&mut self_needed, &self_anchor, &self_speed, h, ceiling);
        if (parts_any || self_any) && !envelope.is_empty() {
            // The advancement's bounds at its poses next to h, carried to
            // h by the same lever bounds, may prove more.
            while (row + 1) * width < envelope.len() && envelope[(row + 1) * width] <= h {
                row += 1;
            }
            let before = &envelope[row * width..(row + 1) * width];
            let after = envelope.get((row + 1) * width..(row + 2) * width);
            let proven = |i: usize, v: f64| {
                let mut bound = before[1 + i] - v * (h - before[0]).abs();
                if let Some(after) = after {
                    bound = bound.max(after[1 + i] - v * (after[0] - h).abs());
                }
                bound > ceiling
            };
            parts_any = false;
            for (i, needed) in part_needed.iter_mut().enumerate() {
                *needed = *needed && !proven(i, speed[i]);
                parts_any |= *needed;
            }
            self_any = false;
            for (k, needed) in self_needed.iter_mut().enumerate() {
                *needed = *needed && !proven(parts + k, self_speed[k]);
                self_any |= *needed;
            }
        }
        if !(parts_any || self_any) {
            continue;
        }
        for k in 0..n {
            q[k] = q0[k] + (q1[k] - q0[k]) * h;
        }
        forward_kinematics(model, data, &q)?;
        scene.check_poses(data)?;
        // Pairs in the policy's order; a strictly smaller clearance wins,
        // as the policy keeps the first minimum of the first pose.
        let mut consider = |part: usize, obstacle: usize, slot: &mut f64| {
            if scene.pair_has_polytope(part, obstacle) {
                let lower = scene.pair_lower_bound(data, part, obstacle);
                if lower > along.distance + SKIP_SLACK {
                    *slot = slot.min(lower);
                    return;
                }
            }
            let d = pair_distance_at(scene, data, part, obstacle);
            *slot = slot.min(d);
            if d < along.distance {
                // The witnesses only for a new minimum (the same distance).
                let c = pair_clearance(scene, data, part, obstacle);
                along.distance = c.distance;
                along.s = s;
                along.pair = Some(c);
            }
        };
        for part in 0..parts {
            if !part_needed[part] {
                continue;
            }
            let mut low = f64::INFINITY;
            for obstacle in 0..m {
                consider(part, obstacle, &mut low);
            }
            part_anchor[part] = (h, low);
        }
        for (k, &(part, _)) in scene.self_pairs().iter().enumerate() {
            if !self_needed[k] {
                continue;
            }
            let mut low = f64::INFINITY;
            consider(part, m + k, &mut low);
            self_anchor[k] = (h, low);
        }
    }
    Ok(along)
}

/// Poses [`lever_verdict`] evaluates at most before it gives up (the ends,
/// then midpoints of the intervals it has not yet proven, lowest bound
/// first).
pub const PROOF_POSES: usize = 17;

/// [`lever_verdict`] proves the clearances at least this much (m) above
/// the level, and a collision this much below the policy's limit, far more
/// than a distance kernel's rounding.
pub const PROOF_SLACK: f64 = 1e-5;

/// What [`lever_verdict`] could decide about a motion's clearance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LeverVerdict {
    /// Every clearance along the motion is at least `level + PROOF_SLACK`:
    /// the motion-check policy cannot reject it.
    Clear,
    /// A pose of the motion (at `h` of the blend `q0 + (q1 − q0)·h`) where
    /// pair (`part`, `obstacle`) is so close (`distance`, exact) that the
    /// policy must reject the motion.
    Collides {
        /// The pose's blend value `h ∈ [0, 1]`.
        h: f64,
        /// The pair's exact clearance there (m).
        distance: f64,
        /// The robot part.
        part: usize,
        /// The obstacle (`≥ M`: a self pair, as in [`Scene::pair`]).
        obstacle: usize,
    },
    /// Neither was shown within [`PROOF_POSES`] poses: the policy decides.
    Unknown,
}

/// The motion-check policy's verdict ([`crate::collision::dense_clearance`]
/// against `level − CLEARANCE_TOLERANCE`) on the rest-to-rest cubic
/// `q0 → q1`, where a few poses and lever bounds decide it:
///
/// - [`LeverVerdict::Clear`]: part `i` moves by at most `V_i·|h − h'|`
///   between the poses `h` and `h'` (the lever bounds of this file), so on
///   an interval `[a, b]` whose ends have the clearances (or lower bounds)
///   `d_a`, `d_b` its clearances stay above
///   `min(d_a, d_b, (d_a + d_b − V_i·(b − a))/2)`. Once every interval is
///   proven above `level + PROOF_SLACK`, the policy, whose values are
///   clearances computed at poses of this motion, cannot come below
///   `level − CLEARANCE_TOLERANCE`.
/// - [`LeverVerdict::Collides`]: a pose with an exact clearance below
///   `level − CLEARANCE_TOLERANCE − ADVANCEMENT_TOLERANCE − PROOF_SLACK`.
///   The policy's advancement guarantees the true minimum at least
///   `m − max(ADVANCEMENT_TOLERANCE, ADVANCEMENT_RELATIVE·(m − level))`
///   below its reported `m` (`collision/motion.rs`, the advancement run to
///   its end), and that floor grows with `m`: had it reported
///   `m ≥ level − CLEARANCE_TOLERANCE`, the true minimum would be at least
///   `level − CLEARANCE_TOLERANCE − ADVANCEMENT_TOLERANCE`, above this
///   pose. Its dense poses only lower `m`. So it rejects.
/// - [`LeverVerdict::Unknown`] otherwise (a pose near the level, a long
///   motion): the caller runs the policy.
///
/// For a caller that needs the verdict alone (a connection's time needs
/// nothing else): a clear motion far from the obstacles is proven in a few
/// poses, and a colliding one stopped at its first pose found inside,
/// where the advancement takes hundreds to thousands of poses to find the
/// minimum (it slows down as it closes on a contact). Its buffers are the
/// caller's `scratch` (reused across calls, nothing allocated once grown).
pub fn lever_verdict(
    model: &Model,
    data: &mut Data,
    scene: &Scene,
    q0: &[f64],
    q1: &[f64],
    level: f64,
    scratch: &mut LeverScratch,
) -> Result<LeverVerdict> {
    if scene.pair_count() == 0 {
        return Ok(LeverVerdict::Clear);
    }
    let n = model.dof();
    let m = scene.obstacles().len();
    let parts = scene.parts().len();
    let LeverScratch {
        q,
        q_abs_max,
        speeds,
        lows,
        open,
    } = scratch;
    motion_speeds_into(model, scene, q0, q1, q_abs_max, speeds);
    // One row of `lows` per evaluated pose: each part's smallest clearance
    // to the obstacles, then each self pair's.
    let width = speeds.len();
    lows.clear();
    open.clear();
    q.clear();
    q.resize(n, 0.0);
    let floor = level + PROOF_SLACK;
    let inside = level - CLEARANCE_TOLERANCE - ADVANCEMENT_TOLERANCE - PROOF_SLACK;
    // Appends the row of pose h to `lows` (its index is returned), or
    // `Some(collides)` when some pair is inside. Every value below `floor`
    // is an exact clearance, never a bound.
    let mut lows_at = |h: f64,
                       lows: &mut Vec<f64>|
     -> Result<std::result::Result<usize, LeverVerdict>> {
        for k in 0..n {
            q[k] = q0[k] + (q1[k] - q0[k]) * h;
        }
        forward_kinematics(model, data, q)?;
        scene.check_poses(data)?;
        let row = lows.len() / width.max(1);
        let mut closest = (f64::INFINITY, 0, 0);
        let mut pair_low = |part: usize, obstacle: usize, speed: f64| -> f64 {
            // A polytope pair's closed-form bound, where it proves the part
            // clear over the whole motion; else its exact clearance.
            if scene.pair_has_polytope(part, obstacle) {
                let lower = scene.pair_lower_bound(data, part, obstacle);
                if lower >= floor + speed {
                    return lower;
                }
            }
            let d = pair_distance_at(scene, data, part, obstacle);
            if d < closest.0 {
                closest = (d, part, obstacle);
            }
            d
        };
        for (part, &v) in speeds[..parts].iter().enumerate() {
            let low = (0..m).fold(f64::INFINITY, |low, o| low.min(pair_low(part, o, v)));
            lows.push(low);
        }
        for (k, (&(part, _), &v)) in scene.self_pairs().iter().zip(&speeds[parts..]).enumerate() {
            lows.push(pair_low(part, m + k, v));
        }
        let (distance, part, obstacle) = closest;
        Ok(if distance < inside {
            Err(LeverVerdict::Collides {
                h,
                distance,
                part,
                obstacle,
            })
        } else {
            Ok(row)
        })
    };
    // The bound an interval proves (the smallest over the parts; NaN where
    // a value is NaN, which proves nothing).
    let bound = |lows: &[f64], a: usize, b: usize, length: f64| -> f64 {
        let (low_a, low_b) = (
            &lows[a * width..(a + 1) * width],
            &lows[b * width..(b + 1) * width],
        );
        low_a
            .iter()
            .zip(low_b)
            .zip(speeds.iter())
            .map(|((da, db), v)| da.min(*db).min(0.5 * (da + db - v * length)))
            .fold(f64::INFINITY, |m, b| {
                if b.is_nan() || m.is_nan() {
                    f64::NAN
                } else {
                    m.min(b)
                }
            })
    };
    let first = match lows_at(0.0, lows)? {
        Ok(row) => row,
        Err(collides) => return Ok(collides),
    };
    let last = match lows_at(1.0, lows)? {
        Ok(row) => row,
        Err(collides) => return Ok(collides),
    };
    let mut poses = 2;
    // Intervals not yet proven, with their bounds and their ends' rows;
    // the lowest is split first (where a collision, if any, is likeliest).
    open.push((bound(lows, first, last, 1.0), 0.0, first, 1.0, last));
    loop {
        open.retain(|(b, ..)| b.is_nan() || *b < floor);
        let Some(k) = (0..open.len()).min_by(|&i, &j| {
            let key = |b: f64| if b.is_nan() { f64::NEG_INFINITY } else { b };
            key(open[i].0).total_cmp(&key(open[j].0))
        }) else {
            return Ok(LeverVerdict::Clear);
        };
        if poses >= PROOF_POSES {
            return Ok(LeverVerdict::Unknown);
        }
        let (_, a, row_a, b, row_b) = open.swap_remove(k);
        let mid = 0.5 * (a + b);
        let row_mid = match lows_at(mid, lows)? {
            Ok(row) => row,
            Err(collides) => return Ok(collides),
        };
        poses += 1;
        let half = 0.5 * (b - a);
        open.push((bound(lows, row_a, row_mid, half), a, row_a, mid, row_mid));
        open.push((bound(lows, row_mid, row_b, half), mid, row_mid, b, row_b));
    }
}

/// The buffers of the connections' lever verdict (`lever_verdict` in
/// `planning/step/dense.rs`), owned by its caller: reused from call to
/// call, they allocate only while they grow to a motion's size (at most
/// 17 rows of clearances, one per pose it evaluates).
#[derive(Debug, Clone, Default)]
pub struct LeverScratch {
    /// The pose.
    q: Vec<f64>,
    /// `max(|q0|, |q1|)` per joint, for the lever bounds.
    q_abs_max: Vec<f64>,
    /// `V_i` of each part, then of each self pair.
    speeds: Vec<f64>,
    /// One row per evaluated pose (its parts' then self pairs' lows).
    lows: Vec<f64>,
    /// Open intervals: (bound, a, row of a, b, row of b).
    open: Vec<(f64, f64, usize, f64, usize)>,
}

/// [`motion_speeds`] into `speeds` (the parts' `V_i`, then the self pairs'
/// sums), the same numbers, with `q_abs_max` as its buffer.
fn motion_speeds_into(
    model: &Model,
    scene: &Scene,
    q0: &[f64],
    q1: &[f64],
    q_abs_max: &mut Vec<f64>,
    speeds: &mut Vec<f64>,
) {
    let n = model.dof();
    q_abs_max.clear();
    q_abs_max.extend(q0.iter().zip(q1).map(|(a, b)| a.abs().max(b.abs())));
    speeds.clear();
    speeds.extend(
        (0..scene.parts().len()).map(|i| part_speed(model, scene, q0, q1, q_abs_max, i, n)),
    );
    let parts = scene.parts().len();
    for &(a, b) in scene.self_pairs() {
        let sum = speeds[a] + speeds[b];
        speeds.push(sum);
    }
    debug_assert_eq!(speeds.len(), parts + scene.self_pairs().len());
}

/// `V_i` of part `i` along `q0 → q1` (see [`motion_speeds`]).
fn part_speed(
    model: &Model,
    scene: &Scene,
    q0: &[f64],
    q1: &[f64],
    q_abs_max: &[f64],
    i: usize,
    n: usize,
) -> f64 {
    (0..scene.parts()[i].body.min(n))
        .map(|j| {
            let lever = match model.joints[j].kind {
                JointKind::Revolute => scene.reach_at(model, i, j, q_abs_max),
                JointKind::Prismatic => 1.0,
            };
            lever * (q1[j] - q0[j]).abs()
        })
        .sum()
}

/// `V_i` of every part (the bound of its motion per unit of `h` along
/// `q0 → q1`, as the advancement's lever bounds) and the sum of the two
/// parts' for every self pair.
pub(super) fn motion_speeds(
    model: &Model,
    scene: &Scene,
    q0: &[f64],
    q1: &[f64],
) -> (Vec<f64>, Vec<f64>) {
    let n = model.dof();
    let q_abs_max: Vec<f64> = q0
        .iter()
        .zip(q1)
        .map(|(a, b)| a.abs().max(b.abs()))
        .collect();
    // V_i: bound of part i's motion per unit of h (as the advancement's).
    let speed: Vec<f64> = (0..scene.parts().len())
        .map(|i| part_speed(model, scene, q0, q1, &q_abs_max, i, n))
        .collect();
    let self_speed: Vec<f64> = scene
        .self_pairs()
        .iter()
        .map(|&(a, b)| speed[a] + speed[b])
        .collect();
    (speed, self_speed)
}

/// Marks in `needed` whom the bounds `d − V·|h − h_anchor|` from their
/// `anchors` do not prove above `ceiling` at pose `h` (a NaN bound proves
/// nothing); whether any is needed.
fn mark_needed(
    needed: &mut [bool],
    anchors: &[(f64, f64)],
    speeds: &[f64],
    h: f64,
    ceiling: f64,
) -> bool {
    let mut any = false;
    for ((needed, &(at, d)), v) in needed.iter_mut().zip(anchors).zip(speeds) {
        let bound = d - v * (h - at).abs();
        *needed = bound.partial_cmp(&ceiling) != Some(std::cmp::Ordering::Greater);
        any |= *needed;
    }
    any
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::{dense_clearance, Obstacle};
    use crate::scenario::{builtin, Scenario};
    use crate::test_support::random_motion;

    /// The lever verdict is the policy's wherever it decides: where it says
    /// clear, the policy's own answer (advancement and dense poses,
    /// computed independently) is at least `level + PROOF_SLACK` up to
    /// rounding; where it says a pose collides, the policy's answer is below
    /// `level − CLEARANCE_TOLERANCE` (it rejects) and that pose's exact
    /// clearance is what it says. On random motions, short and long, of
    /// every builtin scene's robot (capsules, hulls, boxes, self pairs) at
    /// three levels; all three outcomes occur.
    #[test]
    fn the_lever_verdict_is_the_policys_where_it_decides() {
        let mut uniform = crate::test_support::uniform(0x2545_f491_4f6c_dd1d);
        let (mut clear, mut collides, mut unknown) = (0, 0, 0);
        for (name, text) in builtin() {
            let scenario = Scenario::from_toml_str(text, None).unwrap();
            if scenario.obstacles.is_empty() {
                continue;
            }
            let model = &scenario.model;
            let scene = scenario.scene().unwrap();
            let mut data = Data::new(model);
            let n = model.dof();
            // One scratch for every call, as a caller keeps it.
            let mut scratch = LeverScratch::default();
            for trial in 0..15 {
                let reach = [0.05, 0.3, 1.5][trial % 3];
                let (q0, q1) = random_motion(model, &mut uniform, reach);
                for level in [0.0, 0.02, 0.05] {
                    let policy = dense_clearance(model, &mut data, &scene, &q0, &q1, level)
                        .unwrap()
                        .distance;
                    match lever_verdict(model, &mut data, &scene, &q0, &q1, level, &mut scratch)
                        .unwrap()
                    {
                        LeverVerdict::Clear => {
                            assert!(
                                policy >= level + PROOF_SLACK - 1e-9,
                                "{name}: proven clear of {level}, the policy finds {policy}"
                            );
                            clear += 1;
                        }
                        LeverVerdict::Collides {
                            h,
                            distance,
                            part,
                            obstacle,
                        } => {
                            assert!(
                                policy < level - CLEARANCE_TOLERANCE,
                                "{name}: a pose inside {level}, the policy finds {policy}"
                            );
                            let q: Vec<f64> = (0..n).map(|k| q0[k] + (q1[k] - q0[k]) * h).collect();
                            forward_kinematics(model, &mut data, &q).unwrap();
                            let at = pair_clearance(&scene, &data, part, obstacle).distance;
                            assert_eq!(at.to_bits(), distance.to_bits(), "{name}");
                            assert!(distance < level - ADVANCEMENT_TOLERANCE, "{name}");
                            collides += 1;
                        }
                        LeverVerdict::Unknown => unknown += 1,
                    }
                }
            }
        }
        assert!(
            clear > 30 && collides > 30 && unknown > 0,
            "{clear} {collides} {unknown}"
        );
        // No pairs: nothing to prove.
        let model = Model::puma560();
        let scene = Scene::new(&model, &[] as &[Obstacle]).unwrap();
        let mut data = Data::new(&model);
        let mut scratch = LeverScratch::default();
        let verdict = lever_verdict(
            &model,
            &mut data,
            &scene,
            &[0.0; 6],
            &[0.3; 6],
            0.0,
            &mut scratch,
        )
        .unwrap();
        assert_eq!(verdict, LeverVerdict::Clear);
    }

    /// Bit for bit the policy's answer (distance, pose, pair) on random
    /// motions of every builtin scene's robot among its obstacles, near and
    /// far, colliding or not.
    #[test]
    fn skipping_poses_gives_the_policys_answer_to_the_bit() {
        let mut uniform = crate::test_support::uniform(0x9e37_79b9_7f4a_7c15);
        let mut checked = 0;
        let mut differing_from_advancement = 0;
        for (name, text) in builtin() {
            let scenario = Scenario::from_toml_str(text, None).unwrap();
            if scenario.obstacles.is_empty() {
                continue;
            }
            let model = &scenario.model;
            let scene = scenario.scene().unwrap();
            let mut data = Data::new(model);
            for trial in 0..12 {
                // Steps of a planner's size and longer motions.
                let reach = if trial % 2 == 0 { 0.3 } else { 1.5 };
                let (q0, q1) = random_motion(model, &mut uniform, reach);
                for margin in [0.0, 0.05] {
                    let want = dense_clearance(model, &mut data, &scene, &q0, &q1, margin).unwrap();
                    let got = dense_clearance_skipping(model, &mut data, &scene, &q0, &q1, margin)
                        .unwrap();
                    assert_eq!(
                        want.distance.to_bits(),
                        got.distance.to_bits(),
                        "{name}: {want:?} vs {got:?}"
                    );
                    assert_eq!(want.s.to_bits(), got.s.to_bits(), "{name}");
                    assert_eq!(want.pair, got.pair, "{name}");
                    assert_eq!(want.poses, got.poses, "{name}");
                    checked += 1;
                }
                let plain = dense_advancement_with_envelope(
                    model,
                    &mut data,
                    &scene,
                    &q0,
                    &q1,
                    0.0,
                    &mut Vec::new(),
                )
                .unwrap();
                let dense = dense_clearance(model, &mut data, &scene, &q0, &q1, 0.0).unwrap();
                if dense.distance < plain.distance {
                    differing_from_advancement += 1;
                }
            }
        }
        assert!(checked > 150, "{checked}");
        // The dense poses do lower some minima, so the skipping is exercised
        // where it matters.
        assert!(differing_from_advancement > 0);
        // A scene without pairs answers as the policy does.
        let model = Model::puma560();
        let scene = Scene::new(&model, &[] as &[Obstacle]).unwrap();
        let mut data = Data::new(&model);
        let q0 = vec![0.0; 6];
        let q1 = vec![0.3; 6];
        let want = dense_clearance(&model, &mut data, &scene, &q0, &q1, 0.0).unwrap();
        let got = dense_clearance_skipping(&model, &mut data, &scene, &q0, &q1, 0.0).unwrap();
        assert_eq!(want, got);
    }
}
