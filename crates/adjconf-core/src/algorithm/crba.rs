//! The joint-space mass matrix by the composite-rigid-body algorithm.

use super::kinematics::{check_state, forward_kinematics_unchecked};
use super::spatial::SpatialInertia;
use super::Data;
use crate::error::{Error, Result};
use crate::model::Model;
use nalgebra::DMatrix;

/// Writes the symmetric positive-definite mass matrix `M(q)` into `m` (n×n).
///
/// In world coordinates the composite inertia of the subtree below joint `j`
/// is the plain sum of its bodies' inertias, and `M_ij = S_iᵀ I^c_j S_j` for
/// `i ≤ j`.
pub fn mass_matrix(model: &Model, data: &mut Data, q: &[f64], m: &mut DMatrix<f64>) -> Result<()> {
    check_state(model, data, q)?;
    let n = model.dof();
    if m.nrows() != n || m.ncols() != n {
        return Err(Error::invalid(
            "mass_matrix",
            format!("must be {n}×{n}, got {}×{}", m.nrows(), m.ncols()),
        ));
    }
    forward_kinematics_unchecked(model, data, q);
    let mut composite = SpatialInertia::ZERO;
    for j in (0..n).rev() {
        let pose = &data.body_poses[j + 1];
        composite.add_assign(&SpatialInertia::of_body(
            &model.bodies[j + 1].inertia,
            &pose.rotation,
            &pose.translation,
        ));
        let f = composite.apply(&data.motion_subspaces[j]);
        for i in 0..=j {
            let mij = data.motion_subspaces[i].dot(&f);
            m[(i, j)] = mij;
            m[(j, i)] = mij;
        }
    }
    Ok(())
}
