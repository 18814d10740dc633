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
pub(crate) fn forward_kinematics_through_with_trig(
    model: &Model,
    data: &mut Data,
    q: &[f64],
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
    forward_kinematics_first(model, data, q, joints, |i, _| trig[i]);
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
    let Data {
        body_poses,
        motion_subspaces,
        joints: placements,
        ..
    } = data;
    // (Iterators over the first `count` joints, so that no index is
    // checked; the same operations in the same order as indexing would do.)
    let joints = model.joints[..count]
        .iter()
        .zip(&placements[..count])
        .zip(&q[..count]);
    let out = motion_subspaces[..count]
        .iter_mut()
        .zip(&mut body_poses[1..=count]);
    let mut parent = Pose::IDENTITY;
    for (i, (((joint, placement), &q_i), (subspace, body_pose))) in joints.zip(out).enumerate() {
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
    use crate::test_support::{random_configuration, uniform};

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
                let pose_bits = |p: &Pose| -> Vec<u64> {
                    p.rotation
                        .iter()
                        .chain(p.translation.iter())
                        .map(|x| x.to_bits())
                        .collect()
                };
                for b in 0..=joints {
                    assert_eq!(
                        pose_bits(&first.body_poses[b]),
                        pose_bits(&full.body_poses[b]),
                        "body {b}"
                    );
                }
                for j in 0..joints {
                    let (a, b) = (&first.motion_subspaces[j], &full.motion_subspaces[j]);
                    for (x, y) in a
                        .angular
                        .iter()
                        .chain(&a.linear)
                        .zip(b.angular.iter().chain(&b.linear))
                    {
                        assert_eq!(x.to_bits(), y.to_bits());
                    }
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
}
