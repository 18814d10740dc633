//! Inverse dynamics by the recursive Newton–Euler algorithm (Luh–Walker–Paul),
//! `τ = M(q) q̈ + C(q, q̇) q̇ + g(q)`.

use super::kinematics::{check_state, forward_kinematics_unchecked};
use super::spatial::{Force, Motion, SpatialInertia};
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
        let pose = &data.body_poses[i];
        let s_qd = s.scaled(qd[i - 1]);
        let v = data.velocities[i - 1].add(&s_qd);
        let a = data.accelerations[i - 1]
            .add(&s.scaled(qdd[i - 1]))
            .add(&v.cross_motion(&s_qd));
        let inertia =
            SpatialInertia::of_body(&model.bodies[i].inertia, &pose.rotation, &pose.translation);
        let momentum = inertia.apply(&v);
        let mut f = inertia.apply(&a);
        f.add_assign(&v.cross_force(&momentum));
        data.velocities[i] = v;
        data.accelerations[i] = a;
        data.forces[i] = f;
    }

    // ── Backward pass: accumulate forces towards the base, project on joints ──
    let mut carried = Force::ZERO;
    for i in (1..=n).rev() {
        carried.add_assign(&data.forces[i]);
        tau[i - 1] = data.motion_subspaces[i - 1].dot(&carried);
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
