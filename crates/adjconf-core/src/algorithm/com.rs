//! The whole-robot centre of mass and its Jacobian (seed 000).
//!
//! Only the moving bodies (1 … n) count, as in Pinocchio: what is fixed to
//! the base never moves and exerts no reaction that planning can change.

use super::kinematics::{check_state, forward_kinematics_unchecked};
use super::Data;
use crate::error::{Error, Result};
use crate::model::Model;
use nalgebra::{Matrix3xX, Vector3};

fn moving_mass(model: &Model) -> Result<f64> {
    let m = model.moving_mass();
    if m > 0.0 {
        Ok(m)
    } else {
        Err(Error::invalid(
            "model",
            "the moving links have no mass: no centre of mass",
        ))
    }
}

/// Centre of mass of the moving bodies at `q`, world coordinates.
pub fn center_of_mass(model: &Model, data: &mut Data, q: &[f64]) -> Result<Vector3<f64>> {
    check_state(model, data, q)?;
    let total = moving_mass(model)?;
    forward_kinematics_unchecked(model, data, q);
    let mut first_moment = Vector3::zeros();
    for (body, pose) in model.bodies.iter().zip(&data.body_poses).skip(1) {
        first_moment += (pose.rotation * body.inertia.com + pose.translation) * body.inertia.mass;
    }
    Ok(first_moment / total)
}

/// The 3×n Jacobian of [`center_of_mass`]: column `j` is
/// `(M_j / M)·(z_j × (c_j − o_j))` for a revolute joint (`c_j`, `M_j` the
/// centre of mass and mass of the bodies it moves) and `(M_j / M)·z_j` for a
/// prismatic one.
pub fn com_jacobian(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    jacobian: &mut Matrix3xX<f64>,
) -> Result<()> {
    check_state(model, data, q)?;
    let n = model.dof();
    if jacobian.ncols() != n {
        return Err(Error::invalid(
            "jacobian",
            format!("must be 3×{n}, got 3×{}", jacobian.ncols()),
        ));
    }
    let total = moving_mass(model)?;
    forward_kinematics_unchecked(model, data, q);
    // Subtree first moments, accumulated from the tip.
    let mut subtree_mass = 0.0;
    let mut subtree_moment = Vector3::zeros();
    for j in (0..n).rev() {
        let body = &model.bodies[j + 1].inertia;
        let pose = &data.body_poses[j + 1];
        subtree_mass += body.mass;
        subtree_moment += (pose.rotation * body.com + pose.translation) * body.mass;
        // S = [z; o × z] acting on the subtree: v = (S_lin·M_j + z × h_j) / M.
        let s = &data.motion_subspaces[j];
        let column = (s.linear * subtree_mass + s.angular.cross(&subtree_moment)) / total;
        jacobian.set_column(j, &column);
    }
    Ok(())
}
