//! Certificates that an attempt cannot succeed, proved before the SQP runs.
//!
//! On a robot whose tracked point is fixed by its first joints (the PUMA's
//! wrist centre by joints 1–3: joint 4 turns about an axis through it), the
//! step's end pose has those joints on one of a few inverse-kinematics
//! branches, and condition 2 on the points they carry (the elbow) keeps
//! only the branches near the source. When the parts those joints carry
//! (column, upper arm, forearm) collide on every such branch, no wrist
//! orientation helps: the attempt fails whatever the solver does.
//!
//! The proof is a branch and bound over the box of those joints' limits.
//! For a box with centre `c` and half-widths `w`, a point of the chain moves
//! by at most `Σ_j w_j·R_j` between `c` and any `q` of the box, `R_j` the
//! chain-length bound of its distance from joint `j`'s axis (the bound the
//! conservative advancement uses, [`crate::collision::Scene`]; the tighter
//! bounds on the tracked and significant points, one of them exact in the
//! first joint and one solving the linearisation for the box, are in
//! `bounds.rs`), and a signed clearance changes by at most the largest
//! motion of its part. A
//! box is discarded when, for every `q` in it, the tracked point misses the
//! target by more than 1e-6 m, or a point moves more than `r_min/2 + 1e-6`
//! m from where it was at the source, or some part's clearance is below
//! `margin − 1e-6` m at the end pose (or below that minus the advancement
//! tolerance at a pose on the way, where the dense check may overstate the
//! minimum by that much): each is a check the verification of SPEC §3
//! makes, so no result there would count. A start guess that no check
//! excludes shows at once that no proof exists (the feasible steps' case). When every box is discarded within a budget
//! the attempt is certified; otherwise nothing is claimed and the SQP runs.

use super::bounds::{self, FirstAxis, SLACK as CERTIFICATE_SLACK};
use super::verify::POINT_TOLERANCE;
use super::StepContext;
use crate::algorithm::{
    forward_kinematics_resumed_with_trig, joint_origins_at_zero, point_jacobian, point_position,
    Data,
};
use crate::collision::{pair_distance_at, ADVANCEMENT_TOLERANCE, CLEARANCE_TOLERANCE};
use crate::error::Result;
use crate::model::{JointKind, Model};
use crate::trajectory::blend;
use nalgebra::{Matrix3xX, Vector3};
use std::fmt;

/// Boxes a certificate may evaluate before it gives up (each costs one to
/// four forward kinematics and the arm's pair clearances, ~1 µs on the
/// PUMA; the benchmarks' proofs take 0.4–0.5 thousand at the median).
const CERTIFICATE_BOXES: usize = 20_000;
/// Largest motion bound (m) of a part over a box at which its clearances
/// are evaluated: on the benchmarks no box whose parts may move farther was
/// ever discarded by a collision (the obstacles are not that deep), and
/// those evaluations were most of a certificate's time. Only the effort
/// depends on it: a box is discarded only by a proof.
const PART_MOTION_CHECKED: f64 = 0.25;
/// The first joint's weight in the choice of the joint to split, relative
/// to its lever: the bound about its axis (`bounds.rs`) is exact in it, so
/// it needs splitting less than its lever says. On the seven benchmarks
/// 0.25 needs the fewest boxes (70.8 thousand in all with 1, 55.8 with 0.5,
/// 48.7 with 0.25 and 0.15, 49.6 with 0.1, 57.2 with 0.02).
const FIRST_JOINT_SPLIT: f64 = 0.25;
/// The most position joints a certificate is tried for. The boxes a proof
/// needs grow geometrically with their number: the PUMA's three take 1–2
/// thousand, while on the UR5 (five: its wrist is not spherical) and the
/// Panda (six) no proof of their benchmarks finished within
/// [`CERTIFICATE_BOXES`], so each attempt paid the whole budget (about half
/// the planning time among obstacles) for nothing.
const MAX_POSITION_JOINTS: usize = 3;
/// The poses `s` of the cubic at which the parts are checked, the end pose
/// first: the position joints' motion is fixed by their end values, so a
/// collision on the way dooms the step too.
const MOTION_POSES: [f64; 4] = [1.0, 0.5, 0.25, 0.75];

/// The sines and cosines of the joints a certificate's forward kinematics
/// looks at, kept per motion pose at the last angle each joint had there:
/// the depth-first boxes mostly differ from the box before in one joint's
/// centre, and the joint after the chain keeps its source angle, so most
/// angles repeat and their `sin_cos` is not computed again (the same bits:
/// an angle is reused only when its bits are equal). Each motion pose has
/// its own `Data` too (the caller's for the end pose), so the pass there
/// starts at the first joint whose angle changed: the bodies before it are
/// those of the same angles' pass.
struct PoseTrig {
    joints: usize,
    /// The angle each entry of `trig` is for (NaN: none yet), pose-major.
    angles: Vec<f64>,
    trig: Vec<(f64, f64)>,
    /// The robot at motion poses `1..` (made when first needed).
    placed: Vec<Option<Data>>,
}

impl PoseTrig {
    fn new(joints: usize) -> Self {
        let entries = MOTION_POSES.len() * joints;
        PoseTrig {
            joints,
            angles: vec![f64::NAN; entries],
            trig: vec![(0.0, 1.0); entries],
            placed: vec![None; MOTION_POSES.len() - 1],
        }
    }

    /// `q_j.sin_cos()` of the revolute joints among `q` (the first
    /// `joints`) at motion pose `pose`, kept as the angles they are for;
    /// prismatic joints' entries are not read by forward kinematics. Also
    /// the first joint whose angle changed there (`joints` if none did).
    fn at(&mut self, model: &Model, pose: usize, q: &[f64]) -> (&[(f64, f64)], usize) {
        let entries = pose * self.joints..(pose + 1) * self.joints;
        let angles = &mut self.angles[entries.clone()];
        let trig = &mut self.trig[entries];
        let mut changed = self.joints;
        for (j, (&q, joint)) in q.iter().zip(&model.joints).enumerate() {
            if angles[j].to_bits() != q.to_bits() {
                changed = changed.min(j);
                angles[j] = q;
                if joint.kind == JointKind::Revolute {
                    trig[j] = q.sin_cos();
                }
            }
        }
        (trig, changed)
    }

    /// The robot's first `joints` joints placed at `q` (all `dof` entries;
    /// the later ones are not read) as motion pose `pose`: in `data` for
    /// pose 0, which only this may place between calls, in a `Data` of its
    /// own otherwise; the bits of a pass from scratch through `joints`
    /// (bodies `0..=joints`, subspaces `0..joints`).
    fn place<'a>(
        &'a mut self,
        model: &Model,
        data: &'a mut Data,
        pose: usize,
        q: &[f64],
    ) -> Result<&'a Data> {
        let joints = self.joints;
        let (_, from) = self.at(model, pose, &q[..joints.min(q.len())]);
        let trig = &self.trig[pose * joints..(pose + 1) * joints];
        let placed = match pose {
            0 => data,
            _ => self.placed[pose - 1].get_or_insert_with(|| data.clone()),
        };
        forward_kinematics_resumed_with_trig(model, placed, q, from, joints, trig)?;
        Ok(placed)
    }
}

/// Why no attempt from this source reaches this target.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NodeCertificate {
    /// Some part carried by the position joints collides wherever those
    /// joints put the tracked point on the target within condition 2
    /// (`false`: the target cannot be reached within condition 2 at all).
    pub collides: bool,
    /// Boxes the proof evaluated.
    pub boxes: usize,
}

impl NodeCertificate {
    /// The kind of certificate, without numbers.
    pub fn kind(&self) -> &'static str {
        if self.collides {
            "the arm collides at the target"
        } else {
            "the target is out of reach within condition 2"
        }
    }
}

impl fmt::Display for NodeCertificate {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} (proved over {} joint boxes)",
            self.kind(),
            self.boxes
        )
    }
}

/// The joints that place the tracked point, and the bounds of the proof:
/// built once per context.
#[derive(Debug, Clone)]
pub(crate) struct PositionChain {
    /// Joints `0..joints` place the tracked point; later ones do not move it.
    joints: usize,
    /// Lever bounds of the tracked point, per joint.
    tracked_reach: Vec<f64>,
    /// Significant points carried by those joints: index into
    /// `ctx.significant` and lever bounds.
    points: Vec<(usize, Vec<f64>)>,
    /// Parts carried by those joints: index and lever bounds.
    parts: Vec<(usize, Vec<f64>)>,
    /// The joints' ranges (limits, a turn for unlimited revolute joints).
    ranges: Vec<[f64; 2]>,
    /// The first joint's axis (fixed in the world).
    first_axis: FirstAxis,
}

impl PositionChain {
    /// The chain of `ctx`'s robot, or `None` when no certificate applies
    /// (a prismatic joint among the position joints, more than
    /// [`MAX_POSITION_JOINTS`] of them, no obstacle).
    pub(crate) fn new(ctx: &StepContext<'_>) -> Result<Option<Self>> {
        let model = ctx.model;
        let Some(scene) = ctx.scene else {
            return Ok(None);
        };
        let n = model.dof();
        let (tracked_body, at) = ctx.tracked;
        let Some(joints) = position_joints(ctx) else {
            return Ok(None);
        };
        let mut data = Data::new(model);
        let origins = joint_origins_at_zero(model, &mut data)?;
        // A revolute subspace is (a, o × a) for a unit axis a through o,
        // and a × (o × a) is o's part across the axis: a point on it.
        let first = &data.motion_subspaces[0];
        let first_axis = FirstAxis {
            direction: first.angular,
            origin: first.angular.cross(&first.linear),
        };
        // Lever bound of a point p (at q = 0) carried by joints 0..last+1.
        let levers = |p: Vector3<f64>, last: usize| -> Vec<f64> {
            let mut reach = vec![0.0; joints];
            let mut acc = (p - origins[last]).norm();
            for j in (0..=last).rev() {
                reach[j] = acc;
                if j > 0 {
                    acc += (origins[j] - origins[j - 1]).norm();
                }
            }
            reach
        };
        let tracked_reach = levers(
            data.body_poses[tracked_body].transform_point(&at),
            joints - 1,
        );
        let points = ctx
            .significant
            .iter()
            .enumerate()
            .filter(|(_, point)| point.body <= joints && point.body > 0)
            .map(|(i, point)| {
                let mut reach = levers(
                    data.body_poses[point.body].transform_point(&point.at),
                    point.body - 1,
                );
                reach.resize(joints, 0.0);
                (i, reach)
            })
            .collect();
        let zeros = vec![0.0; n];
        let parts = scene
            .parts()
            .iter()
            .enumerate()
            .filter(|(_, p)| p.body <= joints)
            .map(|(i, _)| {
                let reach = (0..joints)
                    .map(|j| scene.reach_at(model, i, j, &zeros))
                    .collect();
                (i, reach)
            })
            .collect::<Vec<_>>();
        if parts.is_empty() {
            return Ok(None);
        }
        Ok(Some(PositionChain {
            joints,
            tracked_reach,
            points,
            parts,
            ranges: joint_ranges(model, joints),
            first_axis,
        }))
    }

    /// Which check of the verification fails for every end configuration
    /// within `w` (half-widths) of `centre` (the position joints; the others
    /// are those of `q`), if one does: the robot is placed in `data`, the
    /// poses of the cubic from `q_from` in `q`.
    fn excluded(
        &self,
        ctx: &StepContext<'_>,
        data: &mut Data,
        q: &mut [f64],
        q_from: &[f64],
        from_points: &[Vector3<f64>],
        target: &Vector3<f64>,
        centre: &[f64],
        w: &[f64],
        jac: &mut Matrix3xX<f64>,
        trig: &mut PoseTrig,
    ) -> Result<Option<Exclusion>> {
        let Some(scene) = ctx.scene else {
            return Ok(None);
        };
        let model = ctx.model;
        let k = self.joints;
        let motion = |reach: &[f64], h: f64| -> f64 {
            h * reach.iter().zip(w).map(|(r, w)| r * w).sum::<f64>() + CERTIFICATE_SLACK
        };
        for (p, &s) in MOTION_POSES.iter().enumerate() {
            let h = blend(s).0;
            // A part that may move farther than any obstacle is deep can
            // be discarded only in smaller boxes: skip its clearances here.
            let checked = |reach: &[f64]| motion(reach, h) <= PART_MOTION_CHECKED;
            if p > 0 && !self.parts.iter().any(|(_, reach)| checked(reach)) {
                continue;
            }
            for j in 0..k {
                q[j] = q_from[j] + (centre[j] - q_from[j]) * h;
            }
            // Only the chain's bodies and the one after it (the tracked
            // point's, when the last position joint's axis passes
            // through it) are looked at.
            let data = trig.place(model, data, p, q)?;
            if p == 0 {
                if let Some(exclusion) =
                    self.end_pose_excluded(ctx, data, from_points, target, w, jac)
                {
                    return Ok(Some(exclusion));
                }
            }
            // The end pose is one of the dense check's poses; elsewhere the
            // dense check may report up to the advancement tolerance above
            // the true minimum.
            let floor = ctx.settings.margin
                - CLEARANCE_TOLERANCE
                - if p == 0 { 0.0 } else { ADVANCEMENT_TOLERANCE };
            let colliding = self.parts.iter().any(|(part, reach)| {
                checked(reach) && part_collides(ctx, scene, data, *part, reach, w, h, floor, jac)
            });
            if colliding {
                return Ok(Some(Exclusion::Collision));
            }
        }
        Ok(None)
    }

    /// The end pose's tests for the box of half-widths `w` about the
    /// robot placed in `data`: the target and condition 2 (`bounds.rs`).
    fn end_pose_excluded(
        &self,
        ctx: &StepContext<'_>,
        data: &Data,
        from_points: &[Vector3<f64>],
        target: &Vector3<f64>,
        w: &[f64],
        jac: &mut Matrix3xX<f64>,
    ) -> Option<Exclusion> {
        let model = ctx.model;
        let mut farther =
            |body: usize, p: Vector3<f64>, p0: &Vector3<f64>, reach: &[f64], eps: f64| {
                bounds::farther_than(
                    model,
                    data,
                    &self.first_axis,
                    body,
                    &p,
                    p0,
                    reach,
                    w,
                    jac,
                    eps,
                )
            };
        let tracked = point_position(data, ctx.tracked.0, &ctx.tracked.1);
        if farther(
            ctx.tracked.0,
            tracked,
            target,
            &self.tracked_reach,
            POINT_TOLERANCE,
        ) {
            return Some(Exclusion::Target);
        }
        let half_r = 0.5 * ctx.settings.r_min;
        let moved_too_far = self.points.iter().any(|(i, reach)| {
            let point = &ctx.significant[*i];
            let p = point_position(data, point.body, &point.at);
            farther(
                point.body,
                p,
                &from_points[*i],
                reach,
                half_r + POINT_TOLERANCE,
            )
        });
        moved_too_far.then_some(Exclusion::Condition2)
    }

    /// Tries to prove that no step from `q_from` (significant points
    /// `from_points` there) ends with the tracked point on `target`;
    /// `witness` is a configuration that may show at once that no proof
    /// exists (the step's start guess); `data` is scratch.
    pub(crate) fn certify(
        &self,
        ctx: &StepContext<'_>,
        data: &mut Data,
        q_from: &[f64],
        from_points: &[Vector3<f64>],
        target: &Vector3<f64>,
        witness: &[f64],
    ) -> Result<Option<NodeCertificate>> {
        let k = self.joints;
        let mut q = q_from.to_vec();
        let zero = vec![0.0; k];
        let mut jac = Matrix3xX::zeros(ctx.model.dof());
        let mut trig = PoseTrig::new((k + 1).min(ctx.model.dof()));
        // A configuration no check excludes lies in a box no check can discard.
        if self
            .excluded(
                ctx,
                data,
                &mut q,
                q_from,
                from_points,
                target,
                &witness[..k],
                &zero,
                &mut jac,
                &mut trig,
            )?
            .is_none()
        {
            return Ok(None);
        }
        // Boxes as (lo, hi) pairs, flattened k values each.
        let mut stack: Vec<f64> = Vec::with_capacity(64 * k);
        stack.extend(self.ranges.iter().map(|r| r[0]));
        stack.extend(self.ranges.iter().map(|r| r[1]));
        let mut boxes = 0;
        let mut collides = false;
        let (mut lo, mut hi) = (vec![0.0; k], vec![0.0; k]);
        let (mut centre, mut w) = (vec![0.0; k], vec![0.0; k]);
        while stack.len() >= 2 * k {
            let base = stack.len() - 2 * k;
            lo.copy_from_slice(&stack[base..base + k]);
            hi.copy_from_slice(&stack[base + k..]);
            stack.truncate(base);
            boxes += 1;
            if boxes > CERTIFICATE_BOXES {
                return Ok(None);
            }
            for j in 0..k {
                centre[j] = 0.5 * (lo[j] + hi[j]);
                w[j] = 0.5 * (hi[j] - lo[j]);
            }
            match self.excluded(
                ctx,
                data,
                &mut q,
                q_from,
                from_points,
                target,
                &centre,
                &w,
                &mut jac,
                &mut trig,
            )? {
                Some(Exclusion::Collision) => {
                    collides = true;
                    continue;
                }
                Some(_) => continue,
                None => {}
            }
            self.split(&mut stack, &lo, &hi, &centre, &w);
        }
        Ok(Some(NodeCertificate { collides, boxes }))
    }

    /// Pushes the two halves of the box `lo..hi` (centre, half-widths `w`)
    /// onto `stack`, split across the joint that moves the tracked and
    /// significant points the most (the far field is discarded by their
    /// tests, so a joint that moves none of them is split last).
    fn split(&self, stack: &mut Vec<f64>, lo: &[f64], hi: &[f64], centre: &[f64], w: &[f64]) {
        let k = self.joints;
        let weight = |j: usize| {
            let lever = self.tracked_reach[j] + self.points.iter().map(|(_, r)| r[j]).sum::<f64>();
            w[j] * lever * if j == 0 { FIRST_JOINT_SPLIT } else { 1.0 }
        };
        let widest = (0..k)
            .max_by(|&a, &b| weight(a).total_cmp(&weight(b)))
            .unwrap_or(0);
        for half in 0..2 {
            let start = stack.len();
            stack.extend_from_slice(lo);
            stack.extend_from_slice(hi);
            if half == 0 {
                stack[start + k + widest] = centre[widest];
            } else {
                stack[start + widest] = centre[widest];
            }
        }
    }
}

/// How many of the first joints place `ctx`'s tracked point, when a
/// certificate applies to them (all revolute, at most
/// [`MAX_POSITION_JOINTS`]).
fn position_joints(ctx: &StepContext<'_>) -> Option<usize> {
    let model = ctx.model;
    let (tracked_body, at) = ctx.tracked;
    // Body b is moved by joints 0..b. The last of them does not move
    // the tracked point when its axis passes through it (the point lies
    // on the axis in the joint's own frame: joint = before·Rot(axis)·after).
    let mut joints = tracked_body.min(model.dof());
    if joints > 0 {
        let joint = &model.joints[joints - 1];
        let local = joint.after.transform_point(&at);
        if joint.kind == JointKind::Revolute
            && local.cross(&joint.axis).norm() <= 1e-12 * (1.0 + local.norm())
        {
            joints -= 1;
        }
    }
    let applies = joints > 0
        && joints <= MAX_POSITION_JOINTS
        && model.joints[..joints]
            .iter()
            .all(|j| j.kind == JointKind::Revolute);
    applies.then_some(joints)
}

/// The ranges of the first `joints` joints: their limits (widened by
/// rounding), a whole turn where they allow one or more.
fn joint_ranges(model: &crate::model::Model, joints: usize) -> Vec<[f64; 2]> {
    model.joints[..joints]
        .iter()
        .map(|j| {
            let [lo, hi] = j.limits;
            if hi - lo >= 2.0 * std::f64::consts::PI || !lo.is_finite() || !hi.is_finite() {
                [-std::f64::consts::PI, std::f64::consts::PI]
            } else {
                [lo - 1e-9, hi + 1e-9]
            }
        })
        .collect()
}

/// Whether `part` (lever bounds `reach`) is below `floor` from some
/// obstacle for every configuration of the box (half-widths `w` scaled by
/// the pose's `h`), the robot placed at the box's centre in `data`.
#[allow(clippy::too_many_arguments)]
fn part_collides(
    ctx: &StepContext<'_>,
    scene: &crate::collision::Scene,
    data: &Data,
    part: usize,
    reach: &[f64],
    w: &[f64],
    h: f64,
    floor: f64,
    jac: &mut Matrix3xX<f64>,
) -> bool {
    let d = (0..scene.obstacles().len())
        .map(|o| pair_distance_at(scene, data, part, o))
        .fold(f64::INFINITY, f64::min);
    if d >= floor {
        return false;
    }
    let chain = h * reach.iter().zip(w).map(|(r, w)| r * w).sum::<f64>() + CERTIFICATE_SLACK;
    if d + chain < floor {
        return true;
    }
    // The centred bound of the part's vertices (as for the points; a core
    // point moves at most as far as the farthest vertex).
    let body = scene.parts()[part].body;
    let placed = &data.body_poses[body];
    let mut slack: f64 = 0.0;
    for v in &scene.parts()[part].vertices {
        let world = placed.transform_point(v);
        if point_jacobian(ctx.model, data, body, &world, jac).is_err() {
            return false;
        }
        slack = slack.max(bounds::turned(jac, w, h, 0));
    }
    d + slack < floor
}

/// The check that excludes a box.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Exclusion {
    /// The tracked point misses the target.
    Target,
    /// A point carried by the position joints breaks condition 2.
    Condition2,
    /// A part carried by them collides at some pose of the motion.
    Collision,
}

#[cfg(test)]
mod pose_trig_tests {
    use super::*;
    use crate::algorithm::forward_kinematics_through_with_trig;
    use crate::test_support::{motion_bits, pose_bits, uniform};

    /// The kept sines and cosines are `sin_cos` of the angle asked for, and
    /// the robot placed from the first changed joint on is the pass from
    /// scratch, to the bit, whatever the sequence of angles (repeats,
    /// signed zeros, another pose in between), on the PUMA's chain and the
    /// UR5's.
    #[test]
    fn kept_placements_are_those_of_the_angles_asked_for() {
        for model in [Model::puma560(), Model::ur5()] {
            let n = model.dof();
            let joints = 4;
            // `place` keeps angles and placements together; `at` alone
            // (checked on its own instance) keeps the angles only.
            let (mut trig, mut angles) = (PoseTrig::new(joints), PoseTrig::new(joints));
            let (mut data, mut fresh) = (Data::new(&model), Data::new(&model));
            let mut draw = uniform(23);
            let mut q = vec![0.0; n];
            for step in 0..3000 {
                let pose = step % MOTION_POSES.len();
                let j = (draw() * joints as f64) as usize;
                q[j] = match step % 9 {
                    0 => 0.0,
                    1 => -0.0,
                    2..=4 => q[j],
                    _ => 6.0 * draw() - 3.0,
                };
                let probe = (step / 2) % MOTION_POSES.len();
                if step % 2 == 0 {
                    let (got, _) = angles.at(&model, probe, &q[..joints]);
                    for (k, (s, c)) in got.iter().enumerate() {
                        let (s0, c0) = q[k].sin_cos();
                        assert_eq!((s.to_bits(), c.to_bits()), (s0.to_bits(), c0.to_bits()));
                    }
                    continue;
                }
                let placed = trig.place(&model, &mut data, pose, &q).unwrap();
                let sin_cos: Vec<(f64, f64)> = q.iter().map(|a| a.sin_cos()).collect();
                forward_kinematics_through_with_trig(&model, &mut fresh, &q, joints, &sin_cos)
                    .unwrap();
                for b in 0..=joints {
                    assert_eq!(
                        pose_bits(&placed.body_poses[b]),
                        pose_bits(&fresh.body_poses[b])
                    );
                }
                for i in 0..joints {
                    assert_eq!(
                        motion_bits(&placed.motion_subspaces[i]),
                        motion_bits(&fresh.motion_subspaces[i])
                    );
                }
            }
        }
    }
}
