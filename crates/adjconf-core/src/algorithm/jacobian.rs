//! Positions and Jacobians of points and frames fixed on links (seed 001 eq. 14).

use super::Data;
use crate::error::{Error, Result};
use crate::model::Model;
use nalgebra::{Matrix3xX, Matrix6xX, Vector3};

/// World position of the point `at` (body coordinates) on `body`, after
/// [`super::forward_kinematics`].
#[inline]
pub fn point_position(data: &Data, body: usize, at: &Vector3<f64>) -> Vector3<f64> {
    data.body_poses[body].transform_point(at)
}

fn check_jacobian(
    model: &Model,
    body: usize,
    rows: usize,
    cols: usize,
    want_rows: usize,
) -> Result<()> {
    model.check_body("link", body)?;
    if rows != want_rows || cols != model.dof() {
        return Err(Error::invalid(
            "jacobian",
            format!("must be {want_rows}×{}, got {rows}×{cols}", model.dof()),
        ));
    }
    Ok(())
}

/// The 3×n Jacobian `∂p/∂q` of the world point `p` fixed on `body`:
/// column `j` is `z_j × (p − o_j)` for a revolute joint and `z_j` for a
/// prismatic one when joint `j` moves `body`, zero otherwise. After
/// [`super::forward_kinematics`].
pub fn point_jacobian(
    model: &Model,
    data: &Data,
    body: usize,
    p: &Vector3<f64>,
    jacobian: &mut Matrix3xX<f64>,
) -> Result<()> {
    check_jacobian(model, body, jacobian.nrows(), jacobian.ncols(), 3)?;
    for j in 0..model.dof() {
        let column = if j < body {
            point_jacobian_column(data, j, p)
        } else {
            Vector3::zeros()
        };
        jacobian.set_column(j, &column);
    }
    Ok(())
}

/// Column `j` of [`point_jacobian`] for a point `p` on a body that joint `j`
/// moves: the velocity of `p` under joint `j`'s world motion subspace,
/// `s_linear + s_angular × p` (for unchecked inner loops).
#[inline]
pub(crate) fn point_jacobian_column(data: &Data, j: usize, p: &Vector3<f64>) -> Vector3<f64> {
    let s = &data.motion_subspaces[j];
    s.linear + s.angular.cross(p)
}

/// The 6×n Jacobian of a frame whose origin is `p` on `body`: rows 0–2 the
/// linear velocity of `p`, rows 3–5 the angular velocity, world axes
/// (Pinocchio's `LOCAL_WORLD_ALIGNED`). After [`super::forward_kinematics`].
pub fn frame_jacobian(
    model: &Model,
    data: &Data,
    body: usize,
    p: &Vector3<f64>,
    jacobian: &mut Matrix6xX<f64>,
) -> Result<()> {
    check_jacobian(model, body, jacobian.nrows(), jacobian.ncols(), 6)?;
    for j in 0..model.dof() {
        let (v, w) = if j < body {
            let s = &data.motion_subspaces[j];
            (s.linear + s.angular.cross(p), s.angular)
        } else {
            (Vector3::zeros(), Vector3::zeros())
        };
        jacobian.fixed_view_mut::<3, 1>(0, j).copy_from(&v);
        jacobian.fixed_view_mut::<3, 1>(3, j).copy_from(&w);
    }
    Ok(())
}
