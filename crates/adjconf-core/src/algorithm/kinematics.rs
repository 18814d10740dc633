//! Forward kinematics: every body's world pose and every joint's world axis.

use super::spatial::Motion;
use super::Data;
use crate::error::{check_len, Result};
use crate::model::{pose::rotation_about_sc, JointKind, Model, Pose};
use nalgebra::Matrix3;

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

/// [`forward_kinematics`] without the input checks (for callers that checked).
pub(crate) fn forward_kinematics_unchecked(model: &Model, data: &mut Data, q: &[f64]) {
    let mut parent = Pose::IDENTITY;
    for (i, joint) in model.joints.iter().enumerate() {
        // Joint frame before the motion: parent · before.
        let pre = parent.compose(&joint.before);
        let z = pre.rotation * joint.axis;
        let moved = match joint.kind {
            JointKind::Revolute => {
                let (s, c) = q[i].sin_cos();
                let r: Matrix3<f64> = rotation_about_sc(&joint.axis, s, c);
                Pose {
                    rotation: pre.rotation * r,
                    translation: pre.translation,
                }
            }
            JointKind::Prismatic => Pose {
                rotation: pre.rotation,
                translation: pre.translation + z * q[i],
            },
        };
        data.motion_subspaces[i] = match joint.kind {
            JointKind::Revolute => Motion {
                angular: z,
                linear: moved.translation.cross(&z),
            },
            JointKind::Prismatic => Motion {
                angular: nalgebra::Vector3::zeros(),
                linear: z,
            },
        };
        let pose = moved.compose(&joint.after);
        data.body_poses[i + 1] = pose;
        parent = pose;
    }
}

/// World pose of the named-frame placement `placement` on `body`, after
/// [`forward_kinematics`].
pub fn frame_pose(data: &Data, body: usize, placement: &Pose) -> Pose {
    data.body_poses[body].compose(placement)
}
