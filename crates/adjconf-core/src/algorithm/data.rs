//! Per-call buffers of the algorithms.

use super::spatial::{Force, Motion};
use crate::model::{Model, Pose};

/// Work space for the algorithms of one [`Model`]: built once, reused for
/// every call, so the hot functions allocate nothing. One `Data` per thread.
#[derive(Debug, Clone)]
pub struct Data {
    /// World pose of each body frame (`n + 1`; entry 0 is the base), after
    /// [`super::forward_kinematics`].
    pub body_poses: Vec<Pose>,
    /// Motion subspace of each joint in world coordinates (`n`), after
    /// [`super::forward_kinematics`].
    pub motion_subspaces: Vec<Motion>,
    pub(crate) velocities: Vec<Motion>,
    pub(crate) accelerations: Vec<Motion>,
    pub(crate) forces: Vec<Force>,
}

impl Data {
    /// Buffers sized for `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        Data {
            body_poses: vec![Pose::IDENTITY; n + 1],
            motion_subspaces: vec![Motion::ZERO; n],
            velocities: vec![Motion::ZERO; n + 1],
            accelerations: vec![Motion::ZERO; n + 1],
            forces: vec![Force::ZERO; n + 1],
        }
    }

    /// Number of joints these buffers were sized for.
    pub fn dof(&self) -> usize {
        self.motion_subspaces.len()
    }
}
