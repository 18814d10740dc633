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
use crate::collision::{dense_advancement, pair_clearance, MotionClearance, Scene, DENSE_POSES};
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
    let mut along = dense_advancement(model, data, scene, q0, q1, margin)?;
    if scene.pair_count() == 0 {
        return Ok(along);
    }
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
        let parts_any = mark_needed(&mut part_needed, &part_anchor, &speed, h, ceiling);
        let self_any = mark_needed(&mut self_needed, &self_anchor, &self_speed, h, ceiling);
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
            let c = pair_clearance(scene, data, part, obstacle);
            *slot = slot.min(c.distance);
            if c.distance < along.distance {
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

/// Poses [`clear_by_lever_bounds`] evaluates at most before it gives up
/// (the ends, then midpoints of the intervals it cannot yet prove).
pub const PROOF_POSES: usize = 17;

/// [`clear_by_lever_bounds`] proves the clearances at least this much
/// (m) above the level, far more than a distance kernel's rounding, so
/// that the policy's computed clearances cannot come out below the level.
pub const PROOF_SLACK: f64 = 1e-5;

/// Whether lever bounds prove every clearance along the rest-to-rest cubic
/// `q0 → q1` at least `level + PROOF_SLACK`: then the motion-check policy
/// ([`crate::collision::dense_clearance`]) cannot report a clearance below
/// `level − CLEARANCE_TOLERANCE` (its values are computed clearances at
/// poses of this motion), so its verdict is known without running it.
/// `false` says only that no proof was found within [`PROOF_POSES`] poses
/// (or that some pose is closer than that): the caller runs the policy.
///
/// The proof: part `i` moves by at most `V_i·|h − h'|` between the poses
/// `h` and `h'` (the lever bounds of `dense.rs`), so on an interval
/// `[a, b]` whose ends have the clearances (or lower bounds) `d_a`, `d_b`
/// its clearances stay above `min(d_a, d_b, (d_a + d_b − V_i·(b − a))/2)`;
/// an interval not proven is halved. For the verdict alone (a connection's
/// time needs nothing else) this replaces the advancement's many poses by
/// a few.
pub fn clear_by_lever_bounds(
    model: &Model,
    data: &mut Data,
    scene: &Scene,
    q0: &[f64],
    q1: &[f64],
    level: f64,
) -> Result<bool> {
    if scene.pair_count() == 0 {
        return Ok(true);
    }
    let n = model.dof();
    let m = scene.obstacles().len();
    let parts = scene.parts().len();
    let (speed, self_speed) = motion_speeds(model, scene, q0, q1);
    let speeds: Vec<f64> = speed.iter().chain(&self_speed).copied().collect();
    let floor = level + PROOF_SLACK;
    let mut q = vec![0.0; n];
    // Each part's smallest clearance to the obstacles at pose h, then each
    // self pair's; `None` where one is below `floor` (no proof can follow).
    let mut lows_at = |h: f64| -> Result<Option<Vec<f64>>> {
        for k in 0..n {
            q[k] = q0[k] + (q1[k] - q0[k]) * h;
        }
        forward_kinematics(model, data, &q)?;
        scene.check_poses(data)?;
        let mut lows = Vec::with_capacity(speeds.len());
        let pair_low = |part: usize, obstacle: usize, speed: f64| -> f64 {
            // A polytope pair's closed-form bound, where it proves the part
            // clear over the whole motion; else its exact clearance.
            if scene.pair_has_polytope(part, obstacle) {
                let lower = scene.pair_lower_bound(data, part, obstacle);
                if lower >= floor + speed {
                    return lower;
                }
            }
            pair_clearance(scene, data, part, obstacle).distance
        };
        for (part, &v) in speed.iter().enumerate() {
            let low = (0..m).fold(f64::INFINITY, |low, o| low.min(pair_low(part, o, v)));
            lows.push(low);
        }
        for (k, (&(part, _), &v)) in scene.self_pairs().iter().zip(&self_speed).enumerate() {
            lows.push(pair_low(part, m + k, v));
        }
        // NaN is not at least the floor either.
        Ok(lows.iter().all(|d| *d >= floor).then_some(lows))
    };
    debug_assert_eq!(parts + scene.self_pairs().len(), speeds.len());
    let (Some(first), Some(last)) = (lows_at(0.0)?, lows_at(1.0)?) else {
        return Ok(false);
    };
    let mut poses = 2;
    let mut open = vec![(0.0, first, 1.0, last)];
    while let Some((a, low_a, b, low_b)) = open.pop() {
        let length = b - a;
        let proven = low_a.iter().zip(&low_b).zip(&speeds).all(|((da, db), v)| {
            let bound = da.min(*db).min(0.5 * (da + db - v * length));
            bound >= floor
        });
        if proven {
            continue;
        }
        if poses >= PROOF_POSES {
            return Ok(false);
        }
        let mid = 0.5 * (a + b);
        let Some(low_mid) = lows_at(mid)? else {
            return Ok(false);
        };
        poses += 1;
        open.push((mid, low_mid.clone(), b, low_b));
        open.push((a, low_a, mid, low_mid));
    }
    Ok(true)
}

/// `V_i` of every part (the bound of its motion per unit of `h` along
/// `q0 → q1`, as the advancement's lever bounds) and the sum of the two
/// parts' for every self pair.
fn motion_speeds(model: &Model, scene: &Scene, q0: &[f64], q1: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let n = model.dof();
    let q_abs_max: Vec<f64> = q0
        .iter()
        .zip(q1)
        .map(|(a, b)| a.abs().max(b.abs()))
        .collect();
    // V_i: bound of part i's motion per unit of h (as the advancement's).
    let speed: Vec<f64> = (0..scene.parts().len())
        .map(|i| {
            (0..scene.parts()[i].body.min(n))
                .map(|j| {
                    let lever = match model.joints[j].kind {
                        JointKind::Revolute => scene.reach_at(model, i, j, &q_abs_max),
                        JointKind::Prismatic => 1.0,
                    };
                    lever * (q1[j] - q0[j]).abs()
                })
                .sum()
        })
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
    use crate::collision::{dense_clearance, Obstacle, CLEARANCE_TOLERANCE};
    use crate::scenario::{builtin, Scenario};

    /// Where the lever bounds prove a motion clear of `level`, the policy's
    /// own answer (advancement and dense poses, computed independently) is
    /// at least `level + PROOF_SLACK` up to rounding, so its verdict is
    /// "clear": on random motions, short and long, of every builtin scene's
    /// robot (capsules, hulls, boxes, self pairs) at three levels. Both
    /// outcomes occur, and some clear motions are not proven (the proof
    /// gives up, the policy decides).
    #[test]
    fn a_lever_bound_proof_of_clearance_agrees_with_the_policy() {
        let mut state: u64 = 0x2545_f491_4f6c_dd1d;
        let mut uniform = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut proven, mut clear_unproven, mut colliding) = (0, 0, 0);
        for (name, text) in builtin() {
            let scenario = Scenario::from_toml_str(text, None).unwrap();
            if scenario.obstacles.is_empty() {
                continue;
            }
            let model = &scenario.model;
            let scene = scenario.scene().unwrap();
            let mut data = Data::new(model);
            let n = model.dof();
            for trial in 0..15 {
                let q0: Vec<f64> = model
                    .joints
                    .iter()
                    .map(|j| {
                        let [lo, hi] = j.limits;
                        let (lo, hi) = (lo.max(-3.0), hi.min(3.0));
                        lo + (hi - lo) * uniform()
                    })
                    .collect();
                let reach = [0.05, 0.3, 1.5][trial % 3];
                let q1: Vec<f64> = (0..n)
                    .map(|k| {
                        let [lo, hi] = model.joints[k].limits;
                        (q0[k] + reach * (2.0 * uniform() - 1.0)).clamp(lo, hi)
                    })
                    .collect();
                for level in [0.0, 0.02, 0.05] {
                    let policy = dense_clearance(model, &mut data, &scene, &q0, &q1, level)
                        .unwrap()
                        .distance;
                    if clear_by_lever_bounds(model, &mut data, &scene, &q0, &q1, level).unwrap() {
                        assert!(
                            policy >= level + PROOF_SLACK - 1e-9,
                            "{name}: proven clear of {level} but the policy finds {policy}"
                        );
                        proven += 1;
                    } else if policy >= level - CLEARANCE_TOLERANCE {
                        clear_unproven += 1;
                    } else {
                        colliding += 1;
                    }
                }
            }
        }
        assert!(proven > 30, "{proven}");
        assert!(
            clear_unproven > 0 && colliding > 0,
            "{clear_unproven} {colliding}"
        );
        // No pairs: nothing to prove.
        let model = Model::puma560();
        let scene = Scene::new(&model, &[] as &[Obstacle]).unwrap();
        let mut data = Data::new(&model);
        assert!(
            clear_by_lever_bounds(&model, &mut data, &scene, &[0.0; 6], &[0.3; 6], 0.0).unwrap()
        );
    }

    /// Bit for bit the policy's answer (distance, pose, pair) on random
    /// motions of every builtin scene's robot among its obstacles, near and
    /// far, colliding or not.
    #[test]
    fn skipping_poses_gives_the_policys_answer_to_the_bit() {
        let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut uniform = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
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
            let n = model.dof();
            for trial in 0..12 {
                let q0: Vec<f64> = model
                    .joints
                    .iter()
                    .map(|j| {
                        let [lo, hi] = j.limits;
                        let (lo, hi) = (lo.max(-3.0), hi.min(3.0));
                        lo + (hi - lo) * uniform()
                    })
                    .collect();
                // Steps of a planner's size and longer motions.
                let reach = if trial % 2 == 0 { 0.3 } else { 1.5 };
                let q1: Vec<f64> = (0..n)
                    .map(|k| {
                        let [lo, hi] = model.joints[k].limits;
                        (q0[k] + reach * (2.0 * uniform() - 1.0)).clamp(lo, hi)
                    })
                    .collect();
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
                let plain = dense_advancement(model, &mut data, &scene, &q0, &q1, 0.0).unwrap();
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
