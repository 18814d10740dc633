//! Per-call buffers of the algorithms, and the joint placements they reuse.

use super::spatial::{Force, Motion};
use crate::model::{pose::rotation_about, Model, Pose};
use nalgebra::{Matrix3, Vector3};

/// A joint's fixed placements re-expressed so that its motion is about (or
/// along) the joint frame's z axis: `before · M(a, q) · after =
/// pre · M(z, q) · post` with `pre = before · C`, `post = Cᵀ · after` and `C`
/// a rotation taking z to the axis `a`. Forward kinematics then rotates two
/// columns instead of multiplying by a Rodrigues matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ZAxisJoint {
    pub pre: Pose,
    pub post: Pose,
    /// `pre` is the identity (standard DH without offset): skip the product.
    pub pre_is_identity: bool,
    /// `post` is the identity (URDF joints): skip the product.
    pub post_is_identity: bool,
}

/// A rotation taking the z axis to the unit vector `a`.
fn z_to(a: &Vector3<f64>) -> Matrix3<f64> {
    let z = Vector3::z();
    let cos = z.dot(a);
    let axis = z.cross(a);
    let sin = axis.norm();
    if sin < 1e-15 {
        if cos > 0.0 {
            Matrix3::identity()
        } else {
            rotation_about(&Vector3::x(), std::f64::consts::PI)
        }
    } else {
        rotation_about(&(axis / sin), sin.atan2(cos))
    }
}

fn is_identity(p: &Pose) -> bool {
    p.translation == Vector3::zeros() && p.rotation == Matrix3::identity()
}

impl ZAxisJoint {
    fn of(joint: &crate::model::Joint) -> Self {
        let c = z_to(&joint.axis);
        let pre = Pose {
            rotation: joint.before.rotation * c,
            translation: joint.before.translation,
        };
        let post = Pose {
            rotation: c.transpose() * joint.after.rotation,
            translation: c.transpose() * joint.after.translation,
        };
        ZAxisJoint {
            pre,
            post,
            pre_is_identity: is_identity(&pre),
            post_is_identity: is_identity(&post),
        }
    }
}

/// Work space for the algorithms of one [`Model`]: built once, reused for
/// every call, so the hot functions allocate nothing. One `Data` per thread,
/// used only with the model it was built from.
#[derive(Debug, Clone)]
pub struct Data {
    /// World pose of each body frame (`n + 1`; entry 0 is the base), after
    /// [`super::forward_kinematics`].
    pub body_poses: Vec<Pose>,
    /// Motion subspace of each joint in world coordinates (`n`), after
    /// [`super::forward_kinematics`].
    pub motion_subspaces: Vec<Motion>,
    pub(crate) joints: Vec<ZAxisJoint>,
    pub(crate) velocities: Vec<Motion>,
    pub(crate) accelerations: Vec<Motion>,
    pub(crate) forces: Vec<Force>,
    /// Each body's gravity force `[c × m(−g); m(−g)]` of the split passes
    /// (`rnea.rs`), entry 0 unused; sized by their first call (empty until
    /// then: the step NLP clones a `Data` per torque sample, most of which
    /// never run a split).
    pub(crate) gravity_forces: Vec<Force>,
    /// Buffers of [`super::rnea_along_cubic`] and of the two-state batches
    /// (taken out during a call), sized by their first call.
    pub(crate) cubic: CubicBuffers,
}

/// The per-pose state of [`super::rnea_along_cubic`], which runs two poses
/// at a time: `q`, `q̇`, `q̈`, `τ` and the joints' sines and cosines of each,
/// those at the start, the first pose's forward kinematics (body poses and
/// joint axes, while the second's are in `Data`) and the bodies' lanes
/// between the passes.
/// Empty until [`CubicBuffers::ready`].
#[derive(Debug, Clone, Default)]
pub(crate) struct CubicBuffers {
    pub q: [Vec<f64>; 2],
    pub qd: [Vec<f64>; 2],
    pub qdd: [Vec<f64>; 2],
    pub tau: [Vec<f64>; 2],
    pub start: Vec<(f64, f64)>,
    pub trig: [Vec<(f64, f64)>; 2],
    pub poses: Vec<Pose>,
    pub axes: Vec<Motion>,
    pub pair: Vec<super::rnea::PairBody>,
}

impl CubicBuffers {
    /// Sizes the buffers for `n` joints (once per `Data`: later calls find
    /// them sized and allocate nothing).
    pub(crate) fn ready(&mut self, n: usize) {
        if self.pair.len() == n + 1 {
            return;
        }
        for v in [&mut self.q, &mut self.qd, &mut self.qdd, &mut self.tau]
            .into_iter()
            .flatten()
        {
            *v = vec![0.0; n];
        }
        self.start = vec![(0.0, 1.0); n];
        self.trig = [vec![(0.0, 1.0); n], vec![(0.0, 1.0); n]];
        self.poses = vec![Pose::IDENTITY; n + 1];
        self.axes = vec![Motion::ZERO; n];
        self.pair = vec![super::rnea::PairBody::ZERO; n + 1];
    }
}

impl Data {
    /// Buffers sized for `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        Data {
            body_poses: vec![Pose::IDENTITY; n + 1],
            motion_subspaces: vec![Motion::ZERO; n],
            joints: model.joints.iter().map(ZAxisJoint::of).collect(),
            velocities: vec![Motion::ZERO; n + 1],
            accelerations: vec![Motion::ZERO; n + 1],
            forces: vec![Force::ZERO; n + 1],
            gravity_forces: Vec::new(),
            cubic: CubicBuffers::default(),
        }
    }

    /// Number of joints these buffers were sized for.
    pub fn dof(&self) -> usize {
        self.motion_subspaces.len()
    }
}
