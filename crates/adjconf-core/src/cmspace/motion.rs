//! Joint velocities and accelerations from CM motion: `q̇ = J_c⁻¹ ċ`,
//! `q̈ = J_c⁻¹ (c̈ − J̇_c q̇)`, and their limits on a singular boundary.
//!
//! On a boundary `det J_c = L1·L2·sin θ2 = 0`, and `J_c⁻¹ ċ` is `0/0` when
//! the CM velocity is tangent there. Writing `k = cos θ2 =
//! (‖c‖² − L1² − L2²)/(2·L1·L2)`, `sin θ2 · θ̇2 = −k̇`; differentiating once
//! more at `sin θ2 = 0` gives the finite limit
//! `θ̇2² = −k·k̈`, `k̈ = (‖ċ‖² + c·c̈)/(L1·L2)`, and from `θ1 = φ − β(θ2)`
//! (`φ` the polar angle of `c`) `θ̇1 = φ̇ − L2·(L2 + L1·cos θ2)/‖c‖² · θ̇2`.
//! The sign of `θ̇2` is the caller's (it follows from the side the path comes
//! from); `−k·k̈ < 0` would mean the path leaves the annulus.

use super::space::CmSpace;

/// Below this `|sin θ2|` the Jacobian is treated as singular. Not smaller:
/// near the boundary `θ2 = acos k` with `1 ± k ≈ sin²θ2 / 2` known only to
/// round-off, so at `|sin θ2| = 1e-7` the angles, and `J⁻¹` with them, have
/// per-cent errors; at `1e-4` they are exact to ~1e-8 while the limit
/// formula is off by only `q̈·Δt` with `Δt ≈ 1e-4/θ̇2`.
pub const SINGULAR_SIN: f64 = 1e-4;

/// Joint velocity and acceleration of a regular configuration, `None` when
/// `|sin θ2| < SINGULAR_SIN`.
pub fn joint_rates(
    space: &CmSpace,
    q: [f64; 2],
    cd: [f64; 2],
    cdd: [f64; 2],
) -> Option<([f64; 2], [f64; 2])> {
    if q[1].sin().abs() < SINGULAR_SIN {
        return None;
    }
    let j = space.jacobian(q);
    let qd = solve2(&j, cd);
    // c̈ = J q̈ − L1·u(θ1)·θ̇1² − L2·u(θ1+θ2)·(θ̇1+θ̇2)².
    let (s1, c1) = q[0].sin_cos();
    let (s12, c12) = (q[0] + q[1]).sin_cos();
    let (w1, w12) = (qd[0], qd[0] + qd[1]);
    let rhs = [
        cdd[0] + space.l1 * c1 * w1 * w1 + space.l2 * c12 * w12 * w12,
        cdd[1] + space.l1 * s1 * w1 * w1 + space.l2 * s12 * w12 * w12,
    ];
    Some((qd, solve2(&j, rhs)))
}

/// The joint velocity on a singular boundary (`sin θ2 = 0`) for a CM
/// velocity tangent there: the limit of the module docs, `θ̇2` with the sign
/// `sign` (±1). `c`, `cd`, `cdd` are the CM position, velocity and
/// acceleration on the side the limit is taken from.
pub fn singular_joint_velocity(
    space: &CmSpace,
    theta2: f64,
    c: [f64; 2],
    cd: [f64; 2],
    cdd: [f64; 2],
    sign: f64,
) -> [f64; 2] {
    let k = theta2.cos();
    let kdd =
        (cd[0] * cd[0] + cd[1] * cd[1] + c[0] * cdd[0] + c[1] * cdd[1]) / (space.l1 * space.l2);
    let w2 = sign * (-k * kdd).max(0.0).sqrt();
    let r2 = c[0] * c[0] + c[1] * c[1];
    let phi_dot = (c[0] * cd[1] - c[1] * cd[0]) / r2;
    let w1 = phi_dot - space.l2 * (space.l2 + space.l1 * k) / r2 * w2;
    [w1, w2]
}

fn solve2(j: &[[f64; 2]; 2], b: [f64; 2]) -> [f64; 2] {
    let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    [
        (j[1][1] * b[0] - j[0][1] * b[1]) / det,
        (j[0][0] * b[1] - j[1][0] * b[0]) / det,
    ]
}
