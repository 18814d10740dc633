//! How far a point carried by the position joints can be from where it is
//! at a joint box's centre: the bounds the certificates discard boxes with.
//!
//! The robot is placed at the box's centre `c` (half-widths `w`, all
//! revolute joints). Three bounds, the largest of which is used:
//!
//! - *chain* (zero order): a point moves at most `Σ_j w_j·R_j`, `R_j` the
//!   chain-length bound of its distance from joint `j`'s axis;
//! - *centred* (zero order): turning joints `k−1, …, 0` in turn, joint `j`
//!   turns the point about an axis at most `|J_j(c)|` away plus what the
//!   later joints moved it (a turn keeps the distance to its own axis), and
//!   a turn by at most `w` moves a point at distance `ρ` by at most the
//!   chord `2ρ·sin(w/2)`;
//! - *first order*: `p(c + δ) = p(c) + J(c)·δ + r`, with `|∂²p/∂q_i∂q_j| ≤
//!   2·R_max(i,j)` (two rotations of a point at most `R` from the later
//!   axis), so `|r| ≤ Σ_ij R_max(i,j)·w_i·w_j`, per world axis.
//!
//! And one that is exact in the first joint: its axis is fixed in the world,
//! so a point's height along it and its distance from it do not change when
//! it turns; only the later joints change them, by at most their centred
//! motion `m`. Turning about the first axis by at most `w_0` (plus the angle
//! `asin(m/ρ)` the later joints may add) sweeps an arc, and the distance to
//! a reference point `t` follows from
//! `|p − t|² = Δz² + (ρ − ρ_t)² + 2ρρ_t(1 − cos Δθ)`, each term bounded below
//! on its own. Far from the target this bound needs no split of the first
//! joint at all, which the three others need to half-widths of a few
//! hundredths of a radian.

use crate::algorithm::{point_jacobian, Data};
use crate::model::Model;
use nalgebra::{Matrix3, Matrix3xX, Vector3};

/// Extra room (m) on every bound, for the round-off of the kernels.
pub(super) const SLACK: f64 = 1e-6;

/// The first joint's axis in the world (it moves with no joint).
#[derive(Debug, Clone, Copy)]
pub(super) struct FirstAxis {
    /// Unit direction.
    pub(super) direction: Vector3<f64>,
    /// A point on it.
    pub(super) origin: Vector3<f64>,
}

impl FirstAxis {
    /// Height along the axis, distance from it, and the unit direction
    /// from the axis to `p` (zero on the axis).
    fn cylindrical(&self, p: &Vector3<f64>) -> (f64, f64, Vector3<f64>) {
        let d = p - self.origin;
        let z = self.direction.dot(&d);
        let radial = d - z * self.direction;
        let rho = radial.norm();
        let unit = if rho > 0.0 {
            radial / rho
        } else {
            Vector3::zeros()
        };
        (z, rho, unit)
    }

    /// A lower bound of `|p(q) − t|` over the box when the later joints
    /// move `p` by at most `inner` and the first joint turns by at most
    /// `w0` from the centre, where `p` is at the centre.
    pub(super) fn distance_below(
        &self,
        p: &Vector3<f64>,
        t: &Vector3<f64>,
        inner: f64,
        w0: f64,
    ) -> f64 {
        let (z, rho, dir) = self.cylindrical(p);
        let (zt, rho_t, dir_t) = self.cylindrical(t);
        let dz = ((z - zt).abs() - inner).max(0.0);
        // The angle from p to t about the axis, and what the box can turn.
        let angle = self
            .direction
            .dot(&dir.cross(&dir_t))
            .atan2(dir.dot(&dir_t))
            .abs();
        let spread = if inner < rho {
            w0 + (inner / rho).asin()
        } else {
            std::f64::consts::PI
        };
        let dtheta = (angle - spread).clamp(0.0, std::f64::consts::PI);
        let versine = 1.0 - dtheta.cos();
        // (ρ − ρ_t)² + 2ρρ_t(1 − cos Δθ) is convex in ρ: its least value on
        // [ρ − m, ρ + m] (ρ ≥ 0) is at ρ_t·cos Δθ, clamped.
        let lo = (rho - inner).max(0.0);
        let r = (rho_t * dtheta.cos()).clamp(lo, rho + inner);
        let radial = (r - rho_t).powi(2) + 2.0 * r * rho_t * versine;
        (dz * dz + radial.max(0.0)).sqrt() - SLACK
    }
}

/// How far joints `from..k` (half-widths `w`, scaled by `h`) can move a
/// point whose Jacobian at the centre is `jac`: the centred bound, turning
/// the joints `k−1, …, from` in turn.
pub(super) fn turned(jac: &Matrix3xX<f64>, w: &[f64], h: f64, from: usize) -> f64 {
    let mut moved = SLACK;
    for j in (from..w.len()).rev() {
        let turn = (h * w[j]).min(std::f64::consts::PI);
        moved += 2.0 * (0.5 * turn).sin() * (jac.column(j).norm() + moved);
    }
    moved
}

/// Whether `|p(q) − p0| > eps` for every `q` of the box, for the point `p`
/// (world, at the centre) of `body`, with lever bounds `reach` per joint:
/// one of the distance bounds, or the linearised test ([`linear_exclusion`]).
#[allow(clippy::too_many_arguments)]
pub(super) fn farther_than(
    model: &Model,
    data: &Data,
    first: &FirstAxis,
    body: usize,
    p: &Vector3<f64>,
    p0: &Vector3<f64>,
    reach: &[f64],
    w: &[f64],
    jac: &mut Matrix3xX<f64>,
    eps: f64,
) -> bool {
    let k = w.len();
    let d = p - p0;
    let chain = d.norm() - reach.iter().zip(w).map(|(r, w)| r * w).sum::<f64>() - SLACK;
    if chain > eps {
        return true;
    }
    if point_jacobian(model, data, body, p, jac).is_err() {
        return false;
    }
    if d.norm() - turned(jac, w, 1.0, 0) > eps
        || first.distance_below(p, p0, turned(jac, w, 1.0, 1), w[0]) > eps
    {
        return true;
    }
    let mut remainder = SLACK;
    for i in 0..k {
        for j in 0..k {
            remainder += reach[i.max(j)] * w[i] * w[j];
        }
    }
    let per_axis = (0..3).any(|axis| {
        let spread: f64 = (0..k).map(|j| jac[(axis, j)].abs() * w[j]).sum();
        d[axis].abs() - spread - remainder > eps
    });
    per_axis || linear_exclusion(jac, &d, w, body.min(k), eps + remainder)
}

/// Whether no `δ` of the box `|δ_j| ≤ w_j` has `|d + J·δ| ≤ e`, `J` the
/// first `m ≤ 3` columns of `jac` (the joints that move the point): the
/// set where it holds is the ellipsoid `(δ − δ*)ᵀ G (δ − δ*) ≤ e² − res²`
/// around the least-squares step `δ*` (`G = JᵀJ`, `res` its residual),
/// whose extent along joint `j` is `√((e² − res²)·(G⁻¹)_jj)`. With `e` the
/// tolerance plus the second-order remainder this is the first-order bound
/// solved for the box instead of per world axis: near a solution it discards
/// every box the solution is not in once the remainder is small.
fn linear_exclusion(jac: &Matrix3xX<f64>, d: &Vector3<f64>, w: &[f64], m: usize, e: f64) -> bool {
    if m == 0 || m > 3 {
        return false;
    }
    // G over the first m joints, the unused ones set to the identity.
    let mut g = Matrix3::identity();
    let mut b = Vector3::zeros();
    for i in 0..m {
        b[i] = -jac.column(i).dot(d);
        for j in 0..m {
            g[(i, j)] = jac.column(i).dot(&jac.column(j));
        }
    }
    let scale = g.diagonal().max();
    // A nearly singular G says nothing reliable: claim nothing.
    let Some(inverse) = (g.determinant().abs() > 1e-9 * scale.powi(3))
        .then(|| g.try_inverse())
        .flatten()
    else {
        return false;
    };
    let step = inverse * b;
    let mut residual = *d;
    for i in 0..m {
        residual += jac.column(i) * step[i];
    }
    let room = e * e - residual.norm_squared();
    if room < 0.0 {
        return true;
    }
    (0..m).any(|j| {
        step[j].abs() - (room * inverse[(j, j)].max(0.0)).sqrt() > w[j] * (1.0 + 1e-9) + 1e-12
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Unit};

    /// The bound about the first axis against a sampled minimum: rotations
    /// of `p` within `w0` after moves of at most `inner` in every direction.
    #[test]
    fn first_axis_bound_is_below_the_sampled_distance() {
        let axis = FirstAxis {
            direction: Vector3::new(0.3, -0.2, 1.0).normalize(),
            origin: Vector3::new(0.1, 0.2, -0.3),
        };
        let unit = Unit::new_normalize(axis.direction);
        // A small deterministic generator (no test may depend on luck).
        let mut seed = 12345u64;
        let mut next = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut tight = 0;
        for _ in 0..300 {
            let mut v = || Vector3::new(next() - 0.5, next() - 0.5, next() - 0.5);
            let p = v() * 2.0;
            let t = v() * 2.0;
            let inner = 0.2 * next();
            let w0 = 3.2 * next();
            let bound = axis.distance_below(&p, &t, inner, w0);
            let mut least = f64::INFINITY;
            for i in 0..=40 {
                let turn = Rotation3::from_axis_angle(&unit, w0 * (2.0 * i as f64 / 40.0 - 1.0));
                for j in 0..60 {
                    let dir = Vector3::new(next() - 0.5, next() - 0.5, next() - 0.5);
                    let moved = p + dir.normalize() * inner * (j as f64 / 59.0);
                    let turned = axis.origin + turn * (moved - axis.origin);
                    least = least.min((turned - t).norm());
                }
            }
            assert!(
                bound <= least + 1e-12,
                "bound {bound} above sampled {least}"
            );
            tight += usize::from(bound > 0.5 * least);
        }
        // It says something: most bounds are within half the sampled minimum.
        assert!(tight > 150, "only {tight} of 300 bounds useful");
    }

    /// The linearised test against a grid of the box: a box it discards
    /// has no `δ` with `|d + J·δ| ≤ e`.
    #[test]
    fn linear_exclusion_discards_only_boxes_without_a_solution() {
        let mut jac = Matrix3xX::zeros(4);
        let columns = [
            Vector3::new(0.5, 0.1, 0.0),
            Vector3::new(-0.1, 0.4, 0.2),
            Vector3::new(0.0, 0.3, -0.6),
        ];
        for (j, c) in columns.iter().enumerate() {
            jac.set_column(j, c);
        }
        let (mut discarded, mut kept) = (0, 0);
        for case in 0..200 {
            let f = case as f64;
            let d = Vector3::new((0.37 * f).sin(), (0.91 * f).cos(), (1.3 * f).sin()) * 0.12;
            let w = [0.05 + 0.3 * (0.5 + 0.5 * (0.7 * f).sin()); 3];
            let e = 0.01 + 0.05 * (0.5 + 0.5 * (1.7 * f).cos());
            let m = 2 + case % 2;
            let excluded = linear_exclusion(&jac, &d, &w, m, e);
            let steps = 24;
            let mut reachable = false;
            for a in 0..=steps {
                for b in 0..=steps {
                    for c in 0..=steps {
                        let mut delta = [a, b, c].map(|i| 2.0 * i as f64 / steps as f64 - 1.0);
                        if m == 2 {
                            delta[2] = 0.0;
                        }
                        let mut r = d;
                        for j in 0..m {
                            r += columns[j] * delta[j] * w[j];
                        }
                        reachable |= r.norm() <= e;
                    }
                }
            }
            assert!(
                !(excluded && reachable),
                "case {case}: a solution in a discarded box"
            );
            discarded += usize::from(excluded);
            kept += usize::from(!excluded);
        }
        assert!(
            discarded > 20 && kept > 20,
            "{discarded} discarded, {kept} kept"
        );
    }
}
