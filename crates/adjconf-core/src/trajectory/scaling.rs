//! Uniform time scaling of a fixed joint-space path under torque limits.
//!
//! Run a path `c` times slower and, at the same point of the path, `q̇`
//! scales by `1/c` and `q̈` by `1/c²`; the inertial and velocity terms of
//! the dynamics are linear in `q̈` and quadratic in `q̇`, so the torque is
//! `τ = a·u + g` with `u = 1/c²`, `a` the gravity-free torque of the
//! unscaled motion and `g` the gravity torque, which does not scale. Every
//! torque limit is linear in `u`, and the fastest feasible scaling is
//! closed-form. The rest-to-rest cubic (SPEC §3) and the smoothed spline
//! (SPEC §4 b) are both timed this way.

use crate::algorithm::{rnea_split, rnea_split_x2, Data};
use crate::error::Result;
use crate::model::Model;

/// The split `τ = a·u + g` of one state of the unscaled motion
/// ([`rnea_split`]: `a` the gravity-free torque, `g` the gravity torque)
/// into row `row` of row-major `rows × n`
/// buffers `inertial` and `gravity` (n = the state's length), as the cubic's
/// samples and the spline's timing both store them.
pub(crate) fn split_torque_row(
    model: &Model,
    data: &mut Data,
    [q, qd, qdd]: [&[f64]; 3],
    inertial: &mut [f64],
    gravity: &mut [f64],
    row: usize,
) -> Result<()> {
    let rows = row * q.len()..(row + 1) * q.len();
    rnea_split(
        model,
        data,
        q,
        qd,
        qdd,
        &mut inertial[rows.clone()],
        &mut gravity[rows],
    )
}

/// [`split_torque_row`] of two states into rows `row` and `row + 1`, at
/// once ([`crate::algorithm::rnea_split_x2`]: the same bits as two calls).
pub(crate) fn split_torque_rows_x2(
    model: &Model,
    data: &mut Data,
    [a, b]: [[&[f64]; 3]; 2],
    inertial: &mut [f64],
    gravity: &mut [f64],
    row: usize,
) -> Result<()> {
    let n = a[0].len();
    let rows = row * n..(row + 2) * n;
    let (inertial_a, inertial_b) = inertial[rows.clone()].split_at_mut(n);
    let (gravity_a, gravity_b) = gravity[rows].split_at_mut(n);
    rnea_split_x2(
        model,
        data,
        [a[0], b[0]],
        [a[1], b[1]],
        [a[2], b[2]],
        [inertial_a, inertial_b],
        [gravity_a, gravity_b],
    )
}

/// The largest `u = 1/c²` that keeps `a·u + g` within the torque limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ScaleBound {
    /// `u*` (∞ when nothing moves).
    pub u: f64,
    /// The binding (sample, joint), if any.
    pub binding: Option<(usize, usize)>,
}

/// Gravity alone exceeds a limit: the robot cannot hold that pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct GravityOverload {
    /// Sample index.
    pub sample: usize,
    /// Joint index.
    pub joint: usize,
    /// The gravity torque (N·m).
    pub gravity: f64,
}

/// `u* = min` over samples and joints of `(τ_hi − g)/a` for `a > 0` and
/// `(τ_lo − g)/a` for `a < 0`, for row-major `samples × n` arrays `a`
/// (`inertial`) and `g` (`gravity`) of equal length.
pub(crate) fn largest_u(
    model: &Model,
    inertial: &[f64],
    gravity: &[f64],
) -> std::result::Result<ScaleBound, GravityOverload> {
    let n = model.dof();
    let mut bound = ScaleBound {
        u: f64::INFINITY,
        binding: None,
    };
    if n == 0 {
        return Ok(bound); // a robot without joints has nothing to time
    }
    for (j, (a_row, g_row)) in inertial.chunks(n).zip(gravity.chunks(n)).enumerate() {
        for (k, ((&a, &g), joint)) in a_row.iter().zip(g_row).zip(&model.joints).enumerate() {
            let [lo, hi] = joint.torque_limits;
            if g > hi || g < lo {
                return Err(GravityOverload {
                    sample: j,
                    joint: k,
                    gravity: g,
                });
            }
            let u = if a > 0.0 {
                (hi - g) / a
            } else if a < 0.0 {
                (lo - g) / a
            } else {
                f64::INFINITY
            };
            if u < bound.u {
                bound = ScaleBound {
                    u,
                    binding: Some((j, k)),
                };
            }
        }
    }
    Ok(bound)
}

/// The largest torque ratio of `tau` (`τ/τ_hi` where `τ > 0`, `τ/τ_lo`
/// where `τ < 0`, 0 for no torque).
pub(crate) fn ratio_of(model: &Model, tau: &[f64]) -> f64 {
    tau.iter()
        .zip(&model.joints)
        .map(|(&t, joint)| {
            let [lo, hi] = joint.torque_limits;
            if t > 0.0 {
                t / hi
            } else if t < 0.0 {
                t / lo
            } else {
                0.0
            }
        })
        .fold(0.0, f64::max)
}
