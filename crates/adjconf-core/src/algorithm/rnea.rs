//! Inverse dynamics by the recursive Newton–Euler algorithm (Luh–Walker–Paul),
//! `τ = M(q) q̈ + C(q, q̇) q̇ + g(q)`.

use super::kinematics::{check_state, forward_kinematics_unchecked};
use super::spatial::{Force, Motion};
use super::Data;
use crate::error::{check_len, check_vector, Result};
use crate::model::Model;
use nalgebra::Vector3;

/// Joint torques `τ` for the motion `(q, q̇, q̈)` under the model's gravity.
pub fn rnea(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    tau: &mut [f64],
) -> Result<()> {
    rnea_with_gravity(model, data, q, qd, qdd, &model.gravity, tau)
}

/// [`rnea`] with an explicit gravity vector (zero gravity gives the purely
/// inertial torques that the planner scales by `1/t²`).
pub fn rnea_with_gravity(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    gravity: &Vector3<f64>,
    tau: &mut [f64],
) -> Result<()> {
    check_state(model, data, q)?;
    let n = model.dof();
    check_vector("qd", n, qd)?;
    check_vector("qdd", n, qdd)?;
    check_len("tau", n, tau.len())?;
    crate::error::check_finite("gravity", gravity.as_slice())?;
    forward_kinematics_unchecked(model, data, q);
    rnea_passes(model, data, qd, qdd, gravity, tau);
    Ok(())
}

/// The two passes of RNEA, after forward kinematics.
pub(crate) fn rnea_passes(
    model: &Model,
    data: &mut Data,
    qd: &[f64],
    qdd: &[f64],
    gravity: &Vector3<f64>,
    tau: &mut [f64],
) {
    let n = model.dof();
    // The base accelerates upwards at −g: gravity acts on every body
    // without a separate term (Featherstone's trick).
    data.velocities[0] = Motion::ZERO;
    data.accelerations[0] = Motion {
        angular: Vector3::zeros(),
        linear: -gravity,
    };

    // ── Forward pass: velocities, accelerations, body forces ──────────────
    for i in 1..=n {
        let s = data.motion_subspaces[i - 1];
        let s_qd = s.scaled(qd[i - 1]);
        let v = data.velocities[i - 1].add(&s_qd);
        let a = data.accelerations[i - 1]
            .add(&s.scaled(qdd[i - 1]))
            .add(&v.cross_motion(&s_qd));
        data.forces[i] = body_force(&model.bodies[i].inertia, &data.body_poses[i], &v, &a);
        data.velocities[i] = v;
        data.accelerations[i] = a;
    }

    // ── Backward pass: accumulate forces towards the base, project on joints ──
    let mut carried = Force::ZERO;
    for i in (1..=n).rev() {
        carried.add_assign(&data.forces[i]);
        tau[i - 1] = data.motion_subspaces[i - 1].dot(&carried);
    }
}

/// The spatial force a body needs for the spatial velocity `v` and
/// acceleration `a`, by the Newton–Euler equations at its centre of mass
/// (cheaper than forming the world-frame spatial inertia): the COM's
/// classical acceleration gives `F = m·a_c`, the body-frame Euler equation
/// gives the moment about the COM, and `c × F` moves it to the origin.
#[inline]
fn body_force(
    inertia: &crate::model::Inertia,
    pose: &crate::model::Pose,
    v: &Motion,
    a: &Motion,
) -> Force {
    let r = &pose.rotation;
    let c = r * inertia.com + pose.translation;
    let v_c = v.linear + v.angular.cross(&c);
    let a_c = a.linear + a.angular.cross(&c) + v.angular.cross(&v_c);
    let force = a_c * inertia.mass;
    let omega = r.tr_mul(&v.angular);
    let alpha = r.tr_mul(&a.angular);
    let i_omega = inertia.rotational * omega;
    let moment_com = r * (inertia.rotational * alpha + omega.cross(&i_omega));
    Force {
        moment: moment_com + c.cross(&force),
        force,
    }
}

/// The gravity torque `g(q)`: what the joints apply to hold the arm still.
pub fn gravity_torque(model: &Model, data: &mut Data, q: &[f64], tau: &mut [f64]) -> Result<()> {
    check_state(model, data, q)?;
    check_len("tau", model.dof(), tau.len())?;
    forward_kinematics_unchecked(model, data, q);
    // With q̇ = q̈ = 0 each body only feels −g: f = [c × m(−g); m(−g)].
    let minus_g = -model.gravity;
    let mut carried = Force::ZERO;
    for i in (1..=model.dof()).rev() {
        let pose = &data.body_poses[i];
        let inertia = &model.bodies[i].inertia;
        let c = pose.rotation * inertia.com + pose.translation;
        let f = minus_g * inertia.mass;
        carried.add_assign(&Force {
            moment: c.cross(&f),
            force: f,
        });
        tau[i - 1] = data.motion_subspaces[i - 1].dot(&carried);
    }
    Ok(())
}
