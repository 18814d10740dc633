//! Forward kinematics: every body's world pose and every joint's world axis.

use super::spatial::Motion;
use super::Data;
use crate::error::{check_len, Result};
use crate::model::{JointKind, Model, Pose};
use nalgebra::Vector3;

/// Checks that `data` was built for `model` and `q` is a finite n-vector.
pub(crate) fn check_state(model: &Model, data: &Data, q: &[f64]) -> Result<()> {
    check_len("data (built for another model)", model.dof(), data.dof())?;
    model.check_configuration("q", q)
}

/// Computes the world pose of every body (`data.body_poses`) and the
/// world motion subspace of every joint (`data.motion_subspaces`) at `q`.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) -> Result<()> {
    check_state(model, data, q)?;
    forward_kinematics_unchecked(model, data, q);
    Ok(())
}

/// Runs [`forward_kinematics`] at `q = 0` into `data` and returns the world
/// origin of each joint's frame before its motion (a point on its axis):
/// the reference the lever-arm bounds of the collision scene and of the
/// step certificates are measured from.
pub(crate) fn joint_origins_at_zero(model: &Model, data: &mut Data) -> Result<Vec<Vector3<f64>>> {
    let n = model.dof();
    forward_kinematics(model, data, &vec![0.0; n])?;
    Ok((0..n)
        .map(|k| {
            data.body_poses[k]
                .compose(&model.joints[k].before)
                .translation
        })
        .collect())
}

/// [`forward_kinematics`] of the first `joints` joints only: the poses of
/// bodies `0..=joints` and the subspaces of joints `0..joints` (the same
/// values as the full pass; the later entries of `data` are left as they
/// were), for callers that look only at the start of the chain; with the
/// revolute joints' `(sin q_i, cos q_i)` given in `trig` (entry `i` for
/// `i < joints`; prismatic joints' entries unused), which must hold
/// `q_i.sin_cos()`: for callers that keep them from an earlier call at the
/// same angle.
#[cfg(test)]
pub(crate) fn forward_kinematics_through_with_trig(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    joints: usize,
    trig: &[(f64, f64)],
) -> Result<()> {
    forward_kinematics_resumed_with_trig(model, data, q, 0, joints, trig)
}

/// Each revolute joint's `(sin q_i, cos q_i)` kept with the angle it was
/// computed for, for callers that run forward kinematics at many poses
/// where some joints keep their angle (a joint that does not move along a
/// motion): an angle whose bits repeat keeps its sine and cosine, which are
/// then those `sin_cos` gives for it, so the poses are the same to the bit.
#[derive(Debug, Clone)]
pub(crate) struct KeptTrig {
    /// The angle each entry of `trig` is for (NaN, whose bits no finite
    /// angle has: none yet).
    angles: Vec<f64>,
    trig: Vec<(f64, f64)>,
}

impl KeptTrig {
    /// Nothing kept yet, for `model`'s joints.
    pub(crate) fn new(model: &Model) -> Self {
        KeptTrig {
            angles: vec![f64::NAN; model.dof()],
            trig: vec![(0.0, 1.0); model.dof()],
        }
    }

    /// `q_i.sin_cos()` of `model`'s revolute joints at `q` (prismatic
    /// joints' entries are not read by forward kinematics).
    #[inline]
    fn at(&mut self, model: &Model, q: &[f64]) -> &[(f64, f64)] {
        for ((angle, trig), (&q, joint)) in self
            .angles
            .iter_mut()
            .zip(&mut self.trig)
            .zip(q.iter().zip(&model.joints))
        {
            if angle.to_bits() != q.to_bits() && joint.kind == JointKind::Revolute {
                *angle = q;
                *trig = q.sin_cos();
            }
        }
        &self.trig
    }
}

/// [`forward_kinematics`] with the joints' sines and cosines kept in
/// `kept` from call to call (the same poses and subspaces to the bit).
pub(crate) fn forward_kinematics_kept_trig(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    kept: &mut KeptTrig,
) -> Result<()> {
    check_state(model, data, q)?;
    check_len("kept sines and cosines", model.dof(), kept.angles.len())?;
    let trig = kept.at(model, q);
    forward_kinematics_first(model, data, q, model.dof(), |i, _| trig[i]);
    Ok(())
}

/// [`forward_kinematics_kept_trig`] with the last joint left unturned
/// (`q_{n−1}` read as 0): every pose and subspace but the last body's
/// rotation has the full pass's bits, and that rotation differs from the
/// full pass's by a turn about its own z axis (the joint's axis) only when
/// the last joint is revolute and its placement after the motion is the
/// identity, so a point on that axis (`x = y = 0` in the body's frame)
/// lands where the full pass puts it (see `collision/motion_check.rs` for
/// the bits). Its sine and cosine are not computed.
pub(crate) fn forward_kinematics_kept_trig_unturned(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    kept: &mut KeptTrig,
) -> Result<()> {
    check_state(model, data, q)?;
    check_len("kept sines and cosines", model.dof(), kept.angles.len())?;
    let n = model.dof();
    if n == 0 {
        return Ok(());
    }
    let trig = kept.at(model, &q[..n - 1]);
    forward_kinematics_first(model, data, q, n, |i, _| {
        if i + 1 == n {
            (0.0, 1.0)
        } else {
            trig[i]
        }
    });
    Ok(())
}

/// Whether `data`'s last joint turns only about an axis through `points`
/// of the last body (given in its frame): the joint is revolute, its
/// placement after the motion the identity, every point on the axis.
pub(crate) fn last_joint_turns_in_place(
    model: &Model,
    data: &Data,
    points: &[Vector3<f64>],
) -> bool {
    let n = model.dof();
    n > 0
        && model.joints[n - 1].kind == JointKind::Revolute
        && data.joints[n - 1].post_is_identity
        && points.iter().all(|p| p.x == 0.0 && p.y == 0.0)
}

/// Forward kinematics through `joints` joints from joint `from` on: the
/// poses of bodies `0..=from` and the subspaces of joints `0..from` are
/// those already in `data`, which must come from a pass at angles with the
/// bits of `q[..from]` (then every pose and subspace is the full pass's to
/// the bit); for callers that place the chain at many configurations that
/// share their first angles.
pub(crate) fn forward_kinematics_resumed_with_trig(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    from: usize,
    joints: usize,
    trig: &[(f64, f64)],
) -> Result<()> {
    check_state(model, data, q)?;
    let joints = joints.min(model.dof());
    if trig.len() < joints {
        return Err(crate::error::Error::invalid(
            "trig",
            format!("needs {joints} entries, got {}", trig.len()),
        ));
    }
    forward_kinematics_between(model, data, q, from, joints, |i, _| trig[i]);
    Ok(())
}

/// [`forward_kinematics`] without the input checks (for callers that checked).
#[inline]
pub(crate) fn forward_kinematics_unchecked(model: &Model, data: &mut Data, q: &[f64]) {
    forward_kinematics_first(model, data, q, model.dof(), |_, q| q.sin_cos());
}

/// [`forward_kinematics_unchecked`] with the revolute joints' `(sin q_i,
/// cos q_i)` given in `trig` (entry `i`; prismatic joints' entries unused),
/// for callers that have them more cheaply than the library functions.
#[inline]
pub(crate) fn forward_kinematics_with_trig(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    trig: &[(f64, f64)],
) {
    forward_kinematics_first(model, data, q, model.dof(), |i, _| trig[i]);
}

/// The first `count` joints' pass of [`forward_kinematics`], unchecked;
/// `sin_cos(i, q_i)` gives each revolute joint's sine and cosine.
#[inline]
fn forward_kinematics_first(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    count: usize,
    sin_cos: impl Fn(usize, f64) -> (f64, f64),
) {
    forward_kinematics_between(model, data, q, 0, count, sin_cos);
}

/// Joints `from..count` of [`forward_kinematics`]'s pass, unchecked, from
/// the pose of body `from` already in `data` (the identity for `from = 0`):
/// body `i + 1` depends on body `i` and `q_i` alone, so when `data` holds
/// a pass at angles with the bits of `q[..from]`, the result is the full
/// pass's to the bit; `sin_cos(i, q_i)` gives each revolute joint's sine
/// and cosine.
#[inline]
fn forward_kinematics_between(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    from: usize,
    count: usize,
    sin_cos: impl Fn(usize, f64) -> (f64, f64),
) {
    let Data {
        body_poses,
        motion_subspaces,
        joints: placements,
        ..
    } = data;
    let from = from.min(count);
    let mut parent = if from == 0 {
        Pose::IDENTITY
    } else {
        body_poses[from]
    };
    // (Iterators over joints `from..count`, so that no index is checked;
    // the same operations in the same order as indexing would do.)
    let joints = model.joints[from..count]
        .iter()
        .zip(&placements[from..count])
        .zip(&q[from..count]);
    let out = motion_subspaces[from..count]
        .iter_mut()
        .zip(&mut body_poses[from + 1..=count]);
    for (i, (((joint, placement), &q_i), (subspace, body_pose))) in (from..).zip(joints.zip(out)) {
        // Joint frame before the motion, its z axis the joint axis.
        let mut moved = if placement.pre_is_identity {
            parent
        } else {
            parent.compose(&placement.pre)
        };
        let z = moved.rotation.column(2).into_owned();
        match joint.kind {
            JointKind::Revolute => {
                // R · Rz(q): rotate the first two columns.
                let (s, c) = sin_cos(i, q_i);
                let x = moved.rotation.column(0).into_owned();
                let y = moved.rotation.column(1).into_owned();
                moved.rotation.set_column(0, &(x * c + y * s));
                moved.rotation.set_column(1, &(y * c - x * s));
                *subspace = Motion {
                    angular: z,
                    linear: moved.translation.cross(&z),
                };
            }
            JointKind::Prismatic => {
                moved.translation += z * q_i;
                *subspace = Motion {
                    angular: Vector3::zeros(),
                    linear: z,
                };
            }
        }
        let pose = if placement.post_is_identity {
            moved
        } else {
            moved.compose(&placement.post)
        };
        *body_pose = pose;
        parent = pose;
    }
}

/// World pose of the named-frame placement `placement` on `body`, after
/// [`forward_kinematics`].
pub fn frame_pose(data: &Data, body: usize, placement: &Pose) -> Pose {
    data.body_poses[body].compose(placement)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{motion_bits, pose_bits, random_configuration, uniform};

    /// Forward kinematics through the first joints with their sines and
    /// cosines given places those bodies and axes exactly as the full pass.
    #[test]
    fn the_first_joints_with_given_trig_equal_the_full_pass_to_the_bit() {
        let mut draw = uniform(3);
        for model in [Model::puma560(), Model::ur5(), Model::panda()] {
            let n = model.dof();
            let (mut full, mut first) = (Data::new(&model), Data::new(&model));
            for joints in 0..=n {
                let q = random_configuration(&model, &mut draw);
                let trig: Vec<(f64, f64)> = q.iter().map(|a| a.sin_cos()).collect();
                forward_kinematics(&model, &mut full, &q).unwrap();
                forward_kinematics_through_with_trig(&model, &mut first, &q, joints, &trig)
                    .unwrap();
                for b in 0..=joints {
                    assert_eq!(
                        pose_bits(&first.body_poses[b]),
                        pose_bits(&full.body_poses[b]),
                        "body {b}"
                    );
                }
                for j in 0..joints {
                    assert_eq!(
                        motion_bits(&first.motion_subspaces[j]),
                        motion_bits(&full.motion_subspaces[j]),
                        "joint {j}"
                    );
                }
                assert!(forward_kinematics_through_with_trig(
                    &model,
                    &mut first,
                    &q,
                    joints.max(1),
                    &trig[..joints.max(1) - 1]
                )
                .is_err());
            }
        }
    }

    /// The passes with kept sines and cosines place every body and axis
    /// as the full pass does, to the bit, whatever the sequence of angles
    /// (repeats, signed zeros, new angles); the unturned pass too, but for
    /// the last body's first two rotation columns where the last joint
    /// turns it in place (the PUMA's; where it does not, that body is not
    /// compared).
    #[test]
    fn kept_trig_passes_equal_the_full_pass_to_the_bit() {
        let mut draw = uniform(29);
        let bits = |p: &Pose, columns: usize| -> Vec<u64> {
            let mut v: Vec<u64> = p.translation.iter().map(|x| x.to_bits()).collect();
            for c in 3 - columns..3 {
                v.extend(p.rotation.column(c).iter().map(|x| x.to_bits()));
            }
            v
        };
        for model in [Model::puma560(), Model::ur5(), Model::panda()] {
            let n = model.dof();
            let (mut full, mut kept_data) = (Data::new(&model), Data::new(&model));
            let mut kept = KeptTrig::new(&model);
            let in_place = last_joint_turns_in_place(&model, &full, &[]);
            assert!(in_place || model.name != "puma560");
            let mut q = random_configuration(&model, &mut draw);
            for step in 0..600 {
                let j = step % n;
                q[j] = match step % 7 {
                    0 => 0.0,
                    1 => -0.0,
                    2 | 3 => q[j],
                    _ => 6.0 * draw() - 3.0,
                };
                forward_kinematics(&model, &mut full, &q).unwrap();
                for unturned in [false, true] {
                    if unturned {
                        forward_kinematics_kept_trig_unturned(
                            &model,
                            &mut kept_data,
                            &q,
                            &mut kept,
                        )
                        .unwrap();
                    } else {
                        forward_kinematics_kept_trig(&model, &mut kept_data, &q, &mut kept)
                            .unwrap();
                    }
                    for b in 0..=n {
                        // The last body's frame turns about its z axis only
                        // when nothing is placed after the joint's motion.
                        if unturned && b == n && !in_place {
                            continue;
                        }
                        let columns = if unturned && b == n { 1 } else { 3 };
                        assert_eq!(
                            bits(&kept_data.body_poses[b], columns),
                            bits(&full.body_poses[b], columns),
                            "{} body {b} unturned {unturned}",
                            model.name
                        );
                    }
                    for (a, b) in kept_data
                        .motion_subspaces
                        .iter()
                        .zip(&full.motion_subspaces)
                    {
                        assert_eq!(motion_bits(a), motion_bits(b));
                    }
                }
            }
            let mut other = KeptTrig::new(&Model::puma560());
            if n != 6 {
                assert!(forward_kinematics_kept_trig(&model, &mut full, &q, &mut other).is_err());
            }
        }
    }
}
