//! The motion-check policy: how densely a planned motion is checked for
//! collision before it counts (SPEC §3 "checked densely (at least 101
//! poses, or conservative advancement)"), and the tolerance it is judged by.
//! The step verification, the connections and the smoothed spline all use
//! these, so an edge, a connection and a spline are judged by one rule.

use super::clearance::{pair_clearance, part_clearance, PairStarts};
use super::kernel::{segment_point_distance, segment_segment_distance};
use super::motion::{cubic_clearance_with_envelope, LineMotion};
use super::scene::PartShape;
use super::shape::{ObstacleCore, RobotCore};
use super::{
    min_clearance, motion_clearance, MotionClearance, MotionOptions, MotionProfile, Obstacle, Scene,
};
use crate::algorithm::{
    forward_kinematics_kept_trig, forward_kinematics_kept_trig_unturned, last_joint_turns_in_place,
    Data, KeptTrig,
};
use crate::error::Result;
use crate::model::Model;
use crate::trajectory::blend;
use nalgebra::Vector3;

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
    let options = MotionOptions {
        tolerance: ADVANCEMENT_TOLERANCE,
        relative_tolerance: ADVANCEMENT_RELATIVE,
        level: margin,
        ..MotionOptions::default()
    };
    if closed_form_scene(scene) {
        return closed_form_advancement(model, data, scene, q0, q1, &options);
    }
    motion_clearance(model, data, scene, q0, q1, MotionProfile::Cubic, &options)
}

/// [`dense_advancement`] that, on a scene with hull, box or self pairs,
/// also records the advancement's lower bounds at each of its poses into
/// `envelope` (see `collision/motion.rs`, `cubic_clearance_with_envelope`);
/// `envelope` is left empty on a closed-form scene.
pub(crate) fn dense_advancement_with_envelope(
    model: &Model,
    data: &mut Data,
    scene: &Scene,
    q0: &[f64],
    q1: &[f64],
    margin: f64,
    envelope: &mut Vec<f64>,
) -> Result<MotionClearance> {
    envelope.clear();
    if closed_form_scene(scene) {
        return dense_advancement(model, data, scene, q0, q1, margin);
    }
    let options = MotionOptions {
        tolerance: ADVANCEMENT_TOLERANCE,
        relative_tolerance: ADVANCEMENT_RELATIVE,
        level: margin,
        ..MotionOptions::default()
    };
    cubic_clearance_with_envelope(model, data, scene, (q0, q1), &options, envelope)
}

/// A pair whose carried lower bound exceeds the running minimum by this
/// (m) is not evaluated: far more than a closed-form kernel's rounding, so
/// its computed clearance could not have come out at or below that minimum.
const CARRIED_SLACK: f64 = 1e-6;

/// Whether every pair of `scene` has a closed-form kernel without state:
/// link capsules only and no self pair (not [`Scene::has_costly_pairs`]),
/// and no polygon (whose prism goes through a warm-started GJK, so
/// skipping it at a pose would change its next start).
fn closed_form_scene(scene: &Scene) -> bool {
    !scene.has_costly_pairs()
        && !scene
            .obstacles()
            .iter()
            .any(|o| matches!(o, Obstacle::Polygon(_)))
}

/// [`motion_clearance`] of the rest-to-rest cubic with `options`, on a
/// [`closed_form_scene`], to the bit (the same poses, minimum, pose and
/// pair, pose count), evaluating only the pairs that can matter.
///
/// The advancement's poses follow from each part's smallest clearance
/// `d_i` at the pose: the next step is `min_i (d_i − floor)/V_i`, `floor`
/// the running minimum less its tolerance, `V_i` the part's lever speed
/// (`collision/motion.rs`). A pair's clearance is 1-Lipschitz in its
/// part's motion, at most `V_i·(h − h_k)` since the pose `h_k` where it was
/// last evaluated, so `b_k = d_k − V_i·(h − h_k)` bounds it below. A pair
/// with `b_k − CARRIED_SLACK` above the running minimum cannot be strictly
/// below it, so it leaves the minimum, its pose and its pair alone. Its
/// part's step computed from the bound is no longer than the exact one
/// (the step is monotone in `d_i`), so while the shortest step belongs to
/// a part whose pairs were all evaluated it is the exact step; when it
/// belongs to a part with a bounded pair, that part is evaluated and the
/// step taken again. (On the PUMA's cylinder scene about one pair of five
/// is evaluated at a pose: the steps' dense checks were nearly a third of
/// the plan.)
fn closed_form_advancement(
    model: &Model,
    data: &mut Data,
    scene: &Scene,
    q0: &[f64],
    q1: &[f64],
    options: &MotionOptions,
) -> Result<MotionClearance> {
    closed_form_counted(model, data, scene, q0, q1, options).map(|(along, _)| along)
}

/// [`closed_form_advancement`] and the number of pair evaluations it made.
fn closed_form_counted(
    model: &Model,
    data: &mut Data,
    scene: &Scene,
    q0: &[f64],
    q1: &[f64],
    options: &MotionOptions,
) -> Result<(MotionClearance, usize)> {
    let LineMotion { dq, speed, .. } = LineMotion::new(model, data, scene, q0, q1, options)?;
    let profile = MotionProfile::Cubic;
    let n = model.dof();
    let parts = scene.parts().len();
    let m = scene.obstacles().len();
    let mut result = MotionClearance::nothing_yet();
    if scene.pair_count() == 0 {
        return Ok((result, 0));
    }
    let mut pairs = PairBounds {
        // Stateless kernels: the starts are never read.
        starts: PairStarts::new(scene.pair_count()),
        anchor: vec![(f64::NEG_INFINITY, 0.0); parts * m],
        known: vec![false; parts * m],
        exact: vec![0.0; parts * m],
        m,
        evaluated: 0,
    };
    let mut q = vec![0.0; n];
    // A joint that does not move keeps its angle's bits at every pose.
    let mut trig = KeptTrig::new(model);
    let bodies = part_bodies(scene);
    let last_ends = last_body_axis_ends(model, data, scene);
    let mut h = 0.0;
    let outcome = loop {
        let s = profile.inverse(h);
        let hs = profile.shape(s);
        for j in 0..n {
            q[j] = q0[j] + dq[j] * hs;
        }
        // The last joint left unturned where the capsule ends on its axis
        // come out with the full pass's bits (`unturned_ends_exact`), and
        // the full pass wherever the poses are to be checked.
        let unturned = match &last_ends {
            Some(ends) => {
                forward_kinematics_kept_trig_unturned(model, data, &q, &mut trig)?;
                unturned_ends_exact(&data.body_poses[n], ends)
                    && poses_plainly_supported(data, &bodies)
            }
            None => false,
        };
        if !unturned {
            forward_kinematics_kept_trig(model, data, &q, &mut trig)?;
            if !poses_plainly_supported(data, &bodies) {
                scene.check_poses(data)?;
            }
        }
        result.poses += 1;
        // A part is evaluated unless every pair of it is bounded above the
        // minimum so far (which only falls during the pose), in the
        // policy's order.
        for part in 0..parts {
            let mut needed = false;
            for obstacle in 0..m {
                let k = part * m + obstacle;
                pairs.known[k] = false;
                let bound = pairs.bound(k, speed[part], h);
                needed |= !(bound.is_finite() && bound > result.distance);
            }
            if needed {
                pairs.evaluate(scene, data, part, h, s, &mut result);
            }
        }
        if result.distance < options.stop_below {
            result.complete = h >= 1.0;
            break (result, pairs.evaluated);
        }
        if h >= 1.0 {
            break (result, pairs.evaluated);
        }
        if result.poses >= options.max_poses {
            result.complete = false;
            break (result, pairs.evaluated);
        }
        let step = loop {
            // The largest step that keeps every part above m − ε(m).
            let slack = options
                .tolerance
                .max(options.relative_tolerance * (result.distance - options.level));
            let floor = result.distance - slack;
            if !floor.is_finite() {
                // No finite clearance yet: every pair exact, the policy's
                // rule on its own values.
                for part in 0..parts {
                    pairs.evaluate(scene, data, part, h, s, &mut result);
                }
            }
            // The policy's step from each part's smallest clearance (a
            // bounded pair's bound standing in for its value: never NaN
            // with a finite floor), and the first part it is set by.
            let mut step = f64::INFINITY;
            let mut owner = None;
            for (part, &v) in speed.iter().enumerate() {
                let mut low = f64::INFINITY;
                let mut bounded = false;
                for obstacle in 0..m {
                    let k = part * m + obstacle;
                    low = low.min(if pairs.known[k] {
                        pairs.exact[k]
                    } else {
                        bounded = true;
                        pairs.bound(k, v, h)
                    });
                }
                if v <= 0.0 {
                    continue;
                }
                let chain = (low - floor) / v;
                if chain >= step {
                    continue;
                }
                step = chain;
                owner = Some((part, bounded));
            }
            match owner {
                Some((part, true)) => pairs.evaluate(scene, data, part, h, s, &mut result),
                _ => break step,
            }
        };
        h = if step.is_finite() {
            (h + step).min(1.0)
        } else {
            1.0
        };
    };
    if last_ends.is_some() {
        // `data` left as the full pass at the last pose, as callers expect.
        forward_kinematics_kept_trig(model, data, &q, &mut trig)?;
    }
    Ok(outcome)
}

/// The capsule ends (in its frame) of the parts on the last body, when
/// the last joint turns them about its own axis ([`last_joint_turns_in_place`])
/// and every part there is a capsule; `None` otherwise (or no part there).
fn last_body_axis_ends(model: &Model, data: &Data, scene: &Scene) -> Option<Vec<Vector3<f64>>> {
    let last = model.dof();
    let mut ends = Vec::new();
    for part in scene.parts().iter().filter(|p| p.body == last) {
        match &part.shape {
            PartShape::Capsule { from, to } => ends.extend([*from, *to]),
            _ => return None,
        }
    }
    (last > 0 && !ends.is_empty() && last_joint_turns_in_place(model, data, &ends)).then_some(ends)
}

/// Whether the capsule ends `ends` (on the body's z axis: `x = y = 0`)
/// placed by `pose`, which is the full pass's but for a turn about that
/// axis (columns 0 and 1 of its rotation), come out of
/// [`crate::model::Pose::transform_point`] with the full pass's bits.
/// Coordinate `i` of `R·p + t` is `R_i0·0 + R_i1·0 + R_i2·z + t_i` in some
/// order: the first two terms are signed zeros whatever the turn, the
/// third and `t_i` the same in both passes, and adding a zero to a nonzero
/// number leaves it exact; only where `R_i2·z` and `t_i` are both zero
/// could the sign of a zero differ, and there the caller takes the full
/// pass.
#[inline]
fn unturned_ends_exact(pose: &crate::model::Pose, ends: &[Vector3<f64>]) -> bool {
    ends.iter()
        .all(|p| (0..3).all(|i| pose.rotation[(i, 2)] * p.z != 0.0 || pose.translation[i] != 0.0))
}

/// The bodies that carry the scene's parts, each once.
pub(super) fn part_bodies(scene: &Scene) -> Vec<usize> {
    let mut bodies: Vec<usize> = scene.parts().iter().map(|p| p.body).collect();
    bodies.sort_unstable();
    bodies.dedup();
    bodies
}

/// A world coordinate this far from the origin (m) is well inside the
/// scene's supported workspace (±1e9 m, [`Scene::check_poses`]).
const PLAINLY_SUPPORTED: f64 = 1e6;

/// Whether every pose of `bodies` in `data` is finite and within
/// [`PLAINLY_SUPPORTED`] of the origin: then [`Scene::check_poses`], which
/// asks for finite poses within its larger bound, passes; otherwise the
/// caller asks it (for its answer and its error). One sum per body instead
/// of a test per entry: a sum of finite entries that is not finite only
/// sends the pose to the exact check.
#[inline]
pub(super) fn poses_plainly_supported(data: &Data, bodies: &[usize]) -> bool {
    bodies.iter().all(|&b| {
        let pose = &data.body_poses[b];
        let t = &pose.translation;
        let sum: f64 = pose.rotation.iter().sum::<f64>() + t.x + t.y + t.z;
        sum.is_finite()
            && t.x.abs() <= PLAINLY_SUPPORTED
            && t.y.abs() <= PLAINLY_SUPPORTED
            && t.z.abs() <= PLAINLY_SUPPORTED
    })
}

/// [`part_clearance`]'s distance alone, to the bit, for a link capsule and
/// a sphere or a capsule (cylinder) obstacle on a moving body: the kernels
/// without the witnesses and the normal. `None` for the other pairs.
#[inline]
fn pair_distance(scene: &Scene, robot: &RobotCore, part: usize, obstacle: usize) -> Option<f64> {
    let RobotCore::Segment(segment) = robot else {
        return None;
    };
    if scene.fixed_clearance(part, obstacle).is_some() {
        return None;
    }
    let (core, r_obstacle) = scene.core(obstacle);
    let dist = match core {
        ObstacleCore::Point(p) => segment_point_distance(&segment.a, &segment.b, p),
        ObstacleCore::Segment(o) => segment_segment_distance(&segment.a, &segment.b, &o.a, &o.b),
        _ => return None,
    };
    Some(dist - scene.parts()[part].radius - r_obstacle)
}

/// `pair_clearance(scene, data, part, obstacle).distance` to the bit (after
/// forward kinematics into `data`), by the distance-only kernels where the
/// pair has one: for callers that read a pair's distance and not its
/// witnesses.
#[inline]
pub(crate) fn pair_distance_at(scene: &Scene, data: &Data, part: usize, obstacle: usize) -> f64 {
    // A link capsule against an obstacle (the polytope parts' robot cores
    // are not built twice).
    if obstacle < scene.obstacles().len() && !scene.pair_has_polytope(part, obstacle) {
        let robot = scene.robot_core(data, part);
        if let Some(d) = pair_distance(scene, &robot, part, obstacle) {
            return d;
        }
    }
    pair_clearance(scene, data, part, obstacle).distance
}

/// The pairs' state in [`closed_form_advancement`], parts × obstacles.
struct PairBounds {
    starts: PairStarts,
    /// Each pair's last exact clearance and the `h` it was computed at
    /// (`−∞`: none yet).
    anchor: Vec<(f64, f64)>,
    /// Whether the pair was evaluated at this pose, and its value there.
    known: Vec<bool>,
    exact: Vec<f64>,
    /// Obstacles.
    m: usize,
    /// Pairs evaluated (for the tests).
    evaluated: usize,
}

impl PairBounds {
    /// The lower bound of pair `k`'s clearance at `h` carried from its
    /// anchor by its part's speed `v`, less [`CARRIED_SLACK`].
    #[inline]
    fn bound(&self, k: usize, v: f64, h: f64) -> f64 {
        let (d, at) = self.anchor[k];
        d - v * (h - at) - CARRIED_SLACK
    }

    /// Evaluates the pairs of `part` not yet known at this pose (at `h`,
    /// reported as `s`), in the policy's order, keeping a strictly smaller
    /// clearance in `result` as the policy does.
    fn evaluate(
        &mut self,
        scene: &Scene,
        data: &Data,
        part: usize,
        h: f64,
        s: f64,
        result: &mut MotionClearance,
    ) {
        let robot = scene.robot_core(data, part);
        for obstacle in 0..self.m {
            let k = part * self.m + obstacle;
            if self.known[k] {
                continue;
            }
            let distance = pair_distance(scene, &robot, part, obstacle).unwrap_or_else(|| {
                part_clearance(scene, &robot, part, obstacle, self.starts.warm(k)).distance
            });
            self.known[k] = true;
            self.evaluated += 1;
            self.exact[k] = distance;
            self.anchor[k] = (distance, h);
            if distance < result.distance {
                // The pair's witnesses and normal only where it is the
                // minimum so far.
                let c = part_clearance(scene, &robot, part, obstacle, self.starts.warm(k));
                result.distance = c.distance;
                result.s = s;
                result.pair = Some(c);
            }
        }
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithm::forward_kinematics;
    use crate::model::Model;
    use crate::scenario::{builtin, Scenario};
    use crate::test_support::{random_configuration, random_motion};

    /// `poses_plainly_supported` never passes a pose `check_poses` rejects:
    /// random configurations of every builtin scene with one part's body
    /// moved far off, to NaN or to infinity, and the advancement asks
    /// `check_poses` itself whenever the quick test fails.
    #[test]
    fn the_quick_pose_test_passes_only_what_check_poses_passes() {
        let mut uniform = crate::test_support::uniform(0x9e37_79b9_7f4a_7c15);
        let (mut passed, mut failed) = (0, 0);
        for (name, text) in builtin() {
            let scenario = Scenario::from_toml_str(text, None).unwrap();
            let scene = scenario.scene().unwrap();
            let model = &scenario.model;
            let bodies = part_bodies(&scene);
            let mut data = Data::new(model);
            for trial in 0..40 {
                let q = random_configuration(model, &mut uniform);
                forward_kinematics(model, &mut data, &q).unwrap();
                if trial > 0 && !bodies.is_empty() {
                    let body = bodies[trial % bodies.len()];
                    let bad = [2e6, -5e8, 2e9, f64::NAN, f64::INFINITY, 1e300][trial % 6];
                    let pose = &mut data.body_poses[body];
                    if trial % 2 == 0 {
                        pose.translation[trial % 3] = bad;
                    } else {
                        pose.rotation[(trial % 3, 1)] = bad;
                    }
                }
                let quick = poses_plainly_supported(&data, &bodies);
                let exact = scene.check_poses(&data).is_ok();
                assert!(!quick || exact, "{name}, trial {trial}");
                passed += usize::from(quick);
                failed += usize::from(!exact);
            }
        }
        assert!(
            passed > 0 && failed > 0,
            "{passed} passed, {failed} rejected"
        );
    }

    /// `pair_distance_at` is `pair_clearance`'s distance to the bit for
    /// every pair (capsules, boxes, hulls, self pairs) of every builtin
    /// scene at random configurations.
    #[test]
    fn pair_distance_at_is_the_pair_clearances_distance() {
        let mut uniform = crate::test_support::uniform(0x3c6e_f372_fe94_f82b);
        let mut fast = 0;
        for (name, text) in builtin() {
            let scenario = Scenario::from_toml_str(text, None).unwrap();
            let scene = scenario.scene().unwrap();
            let model = &scenario.model;
            let mut data = Data::new(model);
            for _ in 0..30 {
                let q = random_configuration(model, &mut uniform);
                forward_kinematics(model, &mut data, &q).unwrap();
                let m = scene.obstacles().len();
                for part in 0..scene.parts().len() {
                    for obstacle in 0..m {
                        let want = pair_clearance(&scene, &data, part, obstacle).distance;
                        let got = pair_distance_at(&scene, &data, part, obstacle);
                        assert_eq!(want.to_bits(), got.to_bits(), "{name}");
                        let robot = scene.robot_core(&data, part);
                        fast +=
                            usize::from(pair_distance(&scene, &robot, part, obstacle).is_some());
                    }
                }
                for (k, &(part, _)) in scene.self_pairs().iter().enumerate() {
                    let want = pair_clearance(&scene, &data, part, m + k).distance;
                    let got = pair_distance_at(&scene, &data, part, m + k);
                    assert_eq!(want.to_bits(), got.to_bits(), "{name}");
                }
            }
        }
        assert!(fast > 1000, "{fast}");
    }

    /// The carried bounds change nothing: on random motions of every
    /// builtin scene whose pairs are all closed-form (the PUMA's), short
    /// and long, through the obstacles or clear of them, at two margins and
    /// with a pose budget that runs out, the advancement's answer (distance,
    /// pose, pair with its witnesses, pose count, completeness) is
    /// `motion_clearance`'s to the bit; and it skips most pair evaluations.
    #[test]
    fn carried_bounds_give_the_advancements_answer_to_the_bit() {
        let mut uniform = crate::test_support::uniform(0x6a09_e667_f3bc_c908);
        let (mut checked, mut scenes, mut unturned) = (0, 0, 0);
        let (mut evaluated, mut all) = (0, 0);
        for (name, text) in builtin() {
            let scenario = Scenario::from_toml_str(text, None).unwrap();
            let scene = scenario.scene().unwrap();
            if scenario.obstacles.is_empty() || !closed_form_scene(&scene) {
                continue;
            }
            scenes += 1;
            let model = &scenario.model;
            let mut data = Data::new(model);
            // The PUMA's tool capsule lies on its last joint's axis: the
            // advancement leaves that joint unturned (compared below with
            // the policy's full passes).
            unturned += usize::from(last_body_axis_ends(model, &data, &scene).is_some());
            for trial in 0..40 {
                let reach = [0.05, 0.3, 1.5][trial % 3];
                let (q0, q1) = random_motion(model, &mut uniform, reach);
                for (margin, max_poses) in [(0.0, 100_000), (0.05, 100_000), (0.0, 7)] {
                    let options = MotionOptions {
                        tolerance: ADVANCEMENT_TOLERANCE,
                        relative_tolerance: ADVANCEMENT_RELATIVE,
                        level: margin,
                        max_poses,
                        ..MotionOptions::default()
                    };
                    let want = motion_clearance(
                        model,
                        &mut data,
                        &scene,
                        &q0,
                        &q1,
                        MotionProfile::Cubic,
                        &options,
                    )
                    .unwrap();
                    let (got, count) =
                        closed_form_counted(model, &mut data, &scene, &q0, &q1, &options).unwrap();
                    // Debug prints every number to its last bit.
                    assert_eq!(format!("{want:?}"), format!("{got:?}"), "{name}");
                    evaluated += count;
                    all += got.poses * scene.pair_count();
                    checked += 1;
                }
            }
        }
        assert!(scenes >= 6 && checked >= 700, "{scenes} {checked}");
        assert!(
            unturned >= 6,
            "{unturned} scenes with the last joint unturned"
        );
        assert!(2 * evaluated < all, "{evaluated} of {all} pair evaluations");
    }

    /// Where `unturned_ends_exact` holds, the tool capsule's ends placed by
    /// the unturned pass have the full pass's bits (random PUMA
    /// configurations, some with the wrist joints at ±0); where a
    /// coordinate of `R_i2·z` and `t_i` are both zero it does not hold.
    #[test]
    fn unturned_ends_are_where_the_full_pass_puts_them() {
        let model = Model::puma560();
        let scenario = Scenario::from_toml_str(
            builtin()
                .iter()
                .find(|(name, _)| *name == "puma560_cylinder")
                .unwrap()
                .1,
            None,
        )
        .unwrap();
        let scene = scenario.scene().unwrap();
        let (mut full, mut unturned) = (Data::new(&model), Data::new(&model));
        let ends = last_body_axis_ends(&model, &full, &scene).expect("the tool is on the axis");
        let mut kept = KeptTrig::new(&model);
        let mut draw = crate::test_support::uniform(31);
        let mut exact = 0;
        for trial in 0..3000 {
            let mut q = random_configuration(&model, &mut draw);
            if trial % 5 == 0 {
                q[3] = 0.0;
                q[4] = if trial % 2 == 0 { 0.0 } else { -0.0 };
            }
            forward_kinematics(&model, &mut full, &q).unwrap();
            forward_kinematics_kept_trig_unturned(&model, &mut unturned, &q, &mut kept).unwrap();
            let (a, b) = (&unturned.body_poses[6], &full.body_poses[6]);
            if unturned_ends_exact(a, &ends) {
                exact += 1;
                for p in &ends {
                    let (x, y) = (a.transform_point(p), b.transform_point(p));
                    for i in 0..3 {
                        assert_eq!(x[i].to_bits(), y[i].to_bits(), "{q:?}");
                    }
                }
            }
        }
        assert!(exact > 2900, "{exact}");
        let mut pose = crate::model::Pose::IDENTITY;
        pose.rotation[(0, 2)] = 0.0;
        pose.translation.x = -0.0;
        assert!(!unturned_ends_exact(&pose, &ends));
        pose.translation.x = 0.3;
        pose.rotation[(1, 2)] = 0.0;
        pose.rotation[(2, 2)] = 1.0;
        pose.translation.y = 0.2;
        pose.translation.z = 0.1;
        assert!(unturned_ends_exact(&pose, &ends));
    }
}
