//! Inverse dynamics by the recursive Newton–Euler algorithm (Luh–Walker–Paul),
//! `τ = M(q) q̈ + C(q, q̇) q̇ + g(q)`.

use super::kinematics::{check_state, forward_kinematics_unchecked, forward_kinematics_with_trig};
use super::lanes::{m2, m2_splat, mtvmul, mvmul, v2, v2_splat, vadd, vcross, vdot, vscale, F2, V2};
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

/// [`rnea_split`] of two states at once: forward kinematics of each, then
/// both through the passes in lanes ([`passes_x2`]); each state's `a` and
/// `g` have the bits two calls of [`rnea_split`] give them. `data` is left
/// with the second state's forward kinematics, as after those two calls
/// (and on bad input nothing is written).
#[allow(clippy::too_many_arguments)]
pub(crate) fn rnea_split_x2(
    model: &Model,
    data: &mut Data,
    q: [&[f64]; 2],
    qd: [&[f64]; 2],
    qdd: [&[f64]; 2],
    inertial: [&mut [f64]; 2],
    gravity: [&mut [f64]; 2],
) -> Result<()> {
    for lane in 0..2 {
        check_len("gravity", model.dof(), gravity[lane].len())?;
    }
    two_states::<true>(
        model,
        data,
        [q, qd, qdd],
        &Vector3::zeros(),
        inertial,
        gravity,
    )
}

/// [`rnea_torques`] of two states at once (forward kinematics of each,
/// then both through the passes in lanes, [`passes_x2`]): each state's `τ`
/// has the bits [`rnea_torques`] gives it. `data` is left with the second
/// state's forward kinematics; on bad input nothing is written.
pub(crate) fn rnea_torques_x2(
    model: &Model,
    data: &mut Data,
    q: [&[f64]; 2],
    qd: [&[f64]; 2],
    qdd: [&[f64]; 2],
    tau: [&mut [f64]; 2],
) -> Result<()> {
    two_states::<false>(
        model,
        data,
        [q, qd, qdd],
        &model.gravity,
        tau,
        [&mut [], &mut []],
    )
}

/// The two-state calls' common body: checks `q`, `qd`, `qdd` and `tau` of
/// both states, places the first state's bodies in `data.cubic`'s buffers
/// and the second's in `data`, and runs [`passes_x2`] with gravity `g`
/// (`SPLIT`: `tau` gets the inertial torques and `gravity` the gravity
/// torques, whose lengths the caller checked).
fn two_states<const SPLIT: bool>(
    model: &Model,
    data: &mut Data,
    [q, qd, qdd]: [[&[f64]; 2]; 3],
    g: &Vector3<f64>,
    tau: [&mut [f64]; 2],
    gravity: [&mut [f64]; 2],
) -> Result<()> {
    let n = model.dof();
    for lane in 0..2 {
        check_state(model, data, q[lane])?;
        check_vector("qd", n, qd[lane])?;
        check_vector("qdd", n, qdd[lane])?;
        check_len("tau", n, tau[lane].len())?;
    }
    let mut buffers = std::mem::take(&mut data.cubic);
    buffers.ready(n);
    forward_kinematics_unchecked(model, data, q[0]);
    std::mem::swap(&mut data.body_poses, &mut buffers.poses);
    std::mem::swap(&mut data.motion_subspaces, &mut buffers.axes);
    forward_kinematics_unchecked(model, data, q[1]);
    passes_x2::<SPLIT>(
        model,
        [
            (&buffers.poses, &buffers.axes),
            (&data.body_poses, &data.motion_subspaces),
        ],
        &mut buffers.pair,
        qd,
        qdd,
        g,
        tau,
        gravity,
    );
    data.cubic = buffers;
    Ok(())
}

/// [`rnea`] for a caller that reads the torques alone (a torque ratio):
/// the same `τ` to the bit, without leaving the bodies' velocities and
/// accelerations in `data` for a tangent pass ([`torque_passes`]).
pub(crate) fn rnea_torques(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    tau: &mut [f64],
) -> Result<()> {
    check_state(model, data, q)?;
    let n = model.dof();
    check_vector("qd", n, qd)?;
    check_vector("qdd", n, qdd)?;
    check_len("tau", n, tau.len())?;
    forward_kinematics_unchecked(model, data, q);
    torque_passes(model, data, qd, qdd, &model.gravity, tau);
    Ok(())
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

/// The split `τ = a + g` of the state `(q, q̇, q̈)`: the gravity-free torque
/// `a` into `inertial` and the gravity torque `g` into `gravity`, the same
/// to the bit as [`rnea_with_gravity`] under a zero gravity vector followed
/// by [`gravity_torque`]'s pass at the same pose (which is how the time
/// scalings of `trajectory/` formed them), in one walk over the bodies.
pub(crate) fn rnea_split(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    inertial: &mut [f64],
    gravity: &mut [f64],
) -> Result<()> {
    check_state(model, data, q)?;
    let n = model.dof();
    check_vector("qd", n, qd)?;
    check_vector("qdd", n, qdd)?;
    check_len("tau", n, inertial.len())?;
    check_len("gravity", n, gravity.len())?;
    if data.gravity_forces.len() != n + 1 {
        data.gravity_forces = vec![Force::ZERO; n + 1]; // once per `Data`
    }
    forward_kinematics_unchecked(model, data, q);
    split_passes(model, data, qd, qdd, inertial, gravity);
    Ok(())
}

/// The two passes of RNEA, after forward kinematics; leaves each body's
/// velocity, acceleration and force in `data` (what the tangents of
/// `derivatives.rs` start from).
pub(crate) fn rnea_passes(
    model: &Model,
    data: &mut Data,
    qd: &[f64],
    qdd: &[f64],
    gravity: &Vector3<f64>,
    tau: &mut [f64],
) {
    passes::<true, false>(model, data, qd, qdd, gravity, tau, &mut []);
}

/// [`rnea_passes`] for a caller that reads the torques alone (a torque
/// ratio, a torque grid): the same operations on the same values, so the
/// same `τ` to the bit, without storing the bodies' velocities and
/// accelerations, which only a tangent pass would read.
pub(crate) fn torque_passes(
    model: &Model,
    data: &mut Data,
    qd: &[f64],
    qdd: &[f64],
    gravity: &Vector3<f64>,
    tau: &mut [f64],
) {
    passes::<false, false>(model, data, qd, qdd, gravity, tau, &mut []);
}

/// The split `τ = a + g` of one state in one pass, after forward
/// kinematics: `inertial` gets the gravity-free torque `a` (RNEA under zero
/// gravity) and `gravity` the gravity torque `g` of the pose, each the same
/// to the bit as [`rnea_passes`] under a zero gravity vector followed by
/// [`gravity_pass`]: the same operations on the same values in the same
/// order, with each body's centre of mass placed once for both (the two
/// computed it alike) and one walk over the bodies.
pub(crate) fn split_passes(
    model: &Model,
    data: &mut Data,
    qd: &[f64],
    qdd: &[f64],
    inertial: &mut [f64],
    gravity: &mut [f64],
) {
    passes::<false, true>(model, data, qd, qdd, &Vector3::zeros(), inertial, gravity);
}

/// The passes behind [`rnea_passes`], [`torque_passes`] and
/// [`split_passes`]: `KEEP_MOTION` stores the bodies' velocities and
/// accelerations in `data`; `SPLIT` also writes the gravity torque of the
/// pose into `gravity_tau` (and `gravity` is then zero).
#[inline(always)]
fn passes<const KEEP_MOTION: bool, const SPLIT: bool>(
    model: &Model,
    data: &mut Data,
    qd: &[f64],
    qdd: &[f64],
    gravity: &Vector3<f64>,
    tau: &mut [f64],
    gravity_tau: &mut [f64],
) {
    let n = model.dof();
    let Data {
        body_poses,
        motion_subspaces,
        velocities,
        accelerations,
        forces,
        gravity_forces,
        ..
    } = data;
    // The base accelerates upwards at −g: gravity acts on every body
    // without a separate term (Featherstone's trick).
    let mut v = Motion::ZERO;
    let mut a = Motion {
        angular: Vector3::zeros(),
        linear: -gravity,
    };
    if KEEP_MOTION {
        velocities[0] = v;
        accelerations[0] = a;
    }
    // Under the split, each body only feels −g of the model's gravity:
    // f = [c × m(−g); m(−g)] (as `gravity_pass` forms it).
    let minus_g = -model.gravity;

    // ── Forward pass: velocities, accelerations, body forces ──────────────
    // (Iterators over the bodies 1..=n, so that no index is checked; the
    // same operations in the same order as indexing would do.)
    let joints = motion_subspaces[..n].iter().zip(&qd[..n]).zip(&qdd[..n]);
    let bodies = model.bodies[1..=n].iter().zip(&body_poses[1..=n]);
    let state = forces[1..=n]
        .iter_mut()
        .zip(&mut velocities[1..=n])
        .zip(&mut accelerations[1..=n]);
    for (i, (((s, &qd), &qdd), ((body, pose), ((force, velocity), acceleration)))) in
        joints.zip(bodies.zip(state)).enumerate()
    {
        let s_qd = s.scaled(qd);
        v = v.add(&s_qd);
        a = a.add(&s.scaled(qdd)).add(&v.cross_motion(&s_qd));
        let (f, c) = body_force_and_com(&body.inertia, pose, &v, &a);
        *force = f;
        if SPLIT {
            // (Sized by `rnea_split`, the one caller of the split.)
            let f = minus_g * body.inertia.mass;
            gravity_forces[i + 1] = Force {
                moment: c.cross(&f),
                force: f,
            };
        }
        if KEEP_MOTION {
            *velocity = v;
            *acceleration = a;
        }
    }

    // ── Backward pass: accumulate forces towards the base, project on joints ──
    let mut carried = Force::ZERO;
    if SPLIT {
        let mut carried_gravity = Force::ZERO;
        for (((force, gravity_force), s), (tau, gravity_tau)) in forces[1..=n]
            .iter()
            .zip(&gravity_forces[1..=n])
            .zip(&motion_subspaces[..n])
            .zip(tau[..n].iter_mut().zip(&mut gravity_tau[..n]))
            .rev()
        {
            carried.add_assign(force);
            *tau = s.dot(&carried);
            carried_gravity.add_assign(gravity_force);
            *gravity_tau = s.dot(&carried_gravity);
        }
    } else {
        for ((force, s), tau) in forces[1..=n]
            .iter()
            .zip(&motion_subspaces[..n])
            .zip(&mut tau[..n])
            .rev()
        {
            carried.add_assign(force);
            *tau = s.dot(&carried);
        }
    }
}

/// One body's joint axis and forces of two poses side by side, between
/// the two passes of [`passes_x2`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct PairBody {
    s: [V2; 2],
    force: [V2; 2],
    gravity_force: [V2; 2],
}

impl PairBody {
    pub(crate) const ZERO: PairBody = PairBody {
        s: [[F2_ZERO; 3]; 2],
        force: [[F2_ZERO; 3]; 2],
        gravity_force: [[F2_ZERO; 3]; 2],
    };
}

const F2_ZERO: F2 = F2::ZERO;

/// One pose's forward kinematics for [`passes_x2`]: body poses (entry 0
/// the base) and joint axes, as [`Data`] holds them.
pub(crate) type Placed<'a> = (&'a [crate::model::Pose], &'a [Motion]);

/// [`torque_passes`] (or, with `SPLIT`, [`split_passes`]) of two poses at
/// once, each in one lane of [`F2`]: every operation is the scalar pass's
/// operation on that lane's values in the same order (`lanes.rs` forms
/// nalgebra's products as nalgebra does), so each pose gets the bits the
/// scalar pass gives it. `pair` holds the bodies' lanes between the passes
/// (n + 1 entries).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn passes_x2<const SPLIT: bool>(
    model: &Model,
    placed: [Placed<'_>; 2],
    pair: &mut [PairBody],
    qd: [&[f64]; 2],
    qdd: [&[f64]; 2],
    gravity: &Vector3<f64>,
    [tau_a, tau_b]: [&mut [f64]; 2],
    [gravity_a, gravity_b]: [&mut [f64]; 2],
) {
    let n = model.dof();
    let [(poses_a, axes_a), (poses_b, axes_b)] = placed;
    let mut v = [[F2_ZERO; 3]; 2];
    let mut a = [[F2_ZERO; 3], v2_splat(&-gravity)];
    let minus_g = -model.gravity;
    for i in 1..=n {
        let (sa, sb) = (&axes_a[i - 1], &axes_b[i - 1]);
        let s = [v2(&sa.angular, &sb.angular), v2(&sa.linear, &sb.linear)];
        let qd_i = F2::new(qd[0][i - 1], qd[1][i - 1]);
        let qdd_i = F2::new(qdd[0][i - 1], qdd[1][i - 1]);
        // v += S q̇; a += S q̈ + v ×ₘ S q̇ (Motion::add, scaled, cross_motion).
        let s_qd = [vscale(&s[0], qd_i), vscale(&s[1], qd_i)];
        v = [vadd(&v[0], &s_qd[0]), vadd(&v[1], &s_qd[1])];
        let with_qdd = [
            vadd(&a[0], &vscale(&s[0], qdd_i)),
            vadd(&a[1], &vscale(&s[1], qdd_i)),
        ];
        let cross = [
            vcross(&v[0], &s_qd[0]),
            vadd(&vcross(&v[0], &s_qd[1]), &vcross(&v[1], &s_qd[0])),
        ];
        a = [vadd(&with_qdd[0], &cross[0]), vadd(&with_qdd[1], &cross[1])];
        // body_force_and_com, lane by lane.
        let inertia = &model.bodies[i].inertia;
        let (pa, pb) = (&poses_a[i], &poses_b[i]);
        let r = m2(&pa.rotation, &pb.rotation);
        let c = vadd(
            &mvmul(&r, &v2_splat(&inertia.com)),
            &v2(&pa.translation, &pb.translation),
        );
        let v_c = vadd(&v[1], &vcross(&v[0], &c));
        let a_c = vadd(&vadd(&a[1], &vcross(&a[0], &c)), &vcross(&v[0], &v_c));
        let mass = F2::splat(inertia.mass);
        let force = vscale(&a_c, mass);
        let omega = mtvmul(&r, &v[0]);
        let alpha = mtvmul(&r, &a[0]);
        let rotational = m2_splat(&inertia.rotational);
        let i_omega = mvmul(&rotational, &omega);
        let moment_com = mvmul(
            &r,
            &vadd(&mvmul(&rotational, &alpha), &vcross(&omega, &i_omega)),
        );
        let body = &mut pair[i];
        body.s = s;
        body.force = [vadd(&moment_com, &vcross(&c, &force)), force];
        if SPLIT {
            let f = vscale(&v2_splat(&minus_g), mass);
            body.gravity_force = [vcross(&c, &f), f];
        }
    }
    let mut carried = [[F2_ZERO; 3]; 2];
    let mut carried_gravity = [[F2_ZERO; 3]; 2];
    for i in (1..=n).rev() {
        let body = &pair[i];
        carried = [
            vadd(&carried[0], &body.force[0]),
            vadd(&carried[1], &body.force[1]),
        ];
        let tau = vdot(&body.s[0], &carried[0]) + vdot(&body.s[1], &carried[1]);
        (tau_a[i - 1], tau_b[i - 1]) = tau.lanes();
        if SPLIT {
            carried_gravity = [
                vadd(&carried_gravity[0], &body.gravity_force[0]),
                vadd(&carried_gravity[1], &body.gravity_force[1]),
            ];
            let g = vdot(&body.s[0], &carried_gravity[0]) + vdot(&body.s[1], &carried_gravity[1]);
            (gravity_a[i - 1], gravity_b[i - 1]) = g.lanes();
        }
    }
}

/// The spatial force a body needs for the spatial velocity `v` and
/// acceleration `a`, by the Newton–Euler equations at its centre of mass
/// (cheaper than forming the world-frame spatial inertia): the COM's
/// classical acceleration gives `F = m·a_c`, the body-frame Euler equation
/// gives the moment about the COM, and `c × F` moves it to the origin.
/// Also returns the COM `c` in the world (the gravity torque's lever).
#[inline(always)]
fn body_force_and_com(
    inertia: &crate::model::Inertia,
    pose: &crate::model::Pose,
    v: &Motion,
    a: &Motion,
) -> (Force, Vector3<f64>) {
    let r = &pose.rotation;
    let c = r * inertia.com + pose.translation;
    let v_c = v.linear + v.angular.cross(&c);
    let a_c = a.linear + a.angular.cross(&c) + v.angular.cross(&v_c);
    let force = a_c * inertia.mass;
    let omega = r.tr_mul(&v.angular);
    let alpha = r.tr_mul(&a.angular);
    let i_omega = inertia.rotational * omega;
    let moment_com = r * (inertia.rotational * alpha + omega.cross(&i_omega));
    (
        Force {
            moment: moment_com + c.cross(&force),
            force,
        },
        c,
    )
}

/// The gravity torque `g(q)`: what the joints apply to hold the arm still.
pub fn gravity_torque(model: &Model, data: &mut Data, q: &[f64], tau: &mut [f64]) -> Result<()> {
    check_state(model, data, q)?;
    check_len("tau", model.dof(), tau.len())?;
    forward_kinematics_unchecked(model, data, q);
    gravity_pass(model, data, tau);
    Ok(())
}

/// The gravity torque's one backward pass, after forward kinematics (the
/// body poses and motion subspaces in `data` are those of the state).
pub(crate) fn gravity_pass(model: &Model, data: &Data, tau: &mut [f64]) {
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
}

/// Largest joint travel (rad) of a cubic whose sines and cosines
/// [`rnea_along_cubic`] takes by angle addition: on `|φ| ≤ 1` the Taylor
/// polynomials below are exact to 1e-17; a joint travelling farther gets
/// the library's functions.
const SERIES_TRAVEL: f64 = 1.0;

/// `(sin φ, cos φ)` for `|φ| ≤ 1` by Taylor polynomials of degree 17 and
/// 18 (remainders below `1/19! ≈ 8e-18` and `1/20! ≈ 4e-19`).
#[inline]
fn small_sin_cos(phi: f64) -> (f64, f64) {
    let x2 = phi * phi;
    // Coefficients 1/k! with alternating signs, in Horner form.
    let sin = phi
        * (1.0
            + x2 * (-1.0 / 6.0
                + x2 * (1.0 / 120.0
                    + x2 * (-1.0 / 5040.0
                        + x2 * (1.0 / 362_880.0
                            + x2 * (-1.0 / 39_916_800.0
                                + x2 * (1.0 / 6_227_020_800.0
                                    + x2 * (-1.0 / 1_307_674_368_000.0
                                        + x2 * (1.0 / 355_687_428_096_000.0)))))))));
    let cos = 1.0
        + x2 * (-0.5
            + x2 * (1.0 / 24.0
                + x2 * (-1.0 / 720.0
                    + x2 * (1.0 / 40_320.0
                        + x2 * (-1.0 / 3_628_800.0
                            + x2 * (1.0 / 479_001_600.0
                                + x2 * (-1.0 / 87_178_291_200.0
                                    + x2 * (1.0 / 20_922_789_888_000.0
                                        + x2 * (-1.0 / 6_402_373_705_728_000.0)))))))));
    (sin, cos)
}

/// The torques of the rest-to-rest cubic `from → to` lasting `time` at
/// `poses` evenly spaced `s_j = j/(poses − 1)`, by RNEA (the same as
/// [`rnea`] at each sample to a few ulp of the joint angles' sines):
/// `visit(j, τ_j)` receives each. Cheaper than a loop of [`rnea`] for a
/// batch: the inputs are checked once, and each revolute joint's sine and
/// cosine at `q_k(s) = from_k + Δ_k·h(s)` come by angle addition from those
/// of `from_k` and a short polynomial in `Δ_k·h(s)` instead of two library
/// calls. Allocates nothing: its buffers live in `data`.
pub fn rnea_along_cubic(
    model: &Model,
    data: &mut Data,
    from: &[f64],
    to: &[f64],
    time: f64,
    poses: usize,
    mut visit: impl FnMut(usize, &[f64]),
) -> Result<()> {
    check_state(model, data, from)?;
    let n = model.dof();
    check_vector("to", n, to)?;
    crate::error::check_positive("time", time)?;
    if poses < 2 {
        return Err(crate::error::Error::invalid("poses", "must be >= 2"));
    }
    // The buffers leave `data` for the loop (forward kinematics and the
    // passes borrow it) and come back after.
    let mut buffers = std::mem::take(&mut data.cubic);
    buffers.ready(n);
    let super::data::CubicBuffers {
        q,
        qd,
        qdd,
        tau,
        start,
        trig,
        poses: first_poses,
        axes: first_axes,
        pair,
    } = &mut buffers;
    for (s, a) in start.iter_mut().zip(from) {
        *s = a.sin_cos();
    }
    let (i1, i2) = (1.0 / time, 1.0 / (time * time));
    // Pose j's state and trig into lane `lane`'s buffers.
    let state = |j: usize,
                 lane: usize,
                 q: &mut [Vec<f64>; 2],
                 qd: &mut [Vec<f64>; 2],
                 qdd: &mut [Vec<f64>; 2],
                 trig: &mut [Vec<(f64, f64)>; 2]| {
        let (h, h1, h2) = crate::trajectory::blend(j as f64 / (poses - 1) as f64);
        cubic_state(
            (from, to, &start[..n]),
            (h, h1, h2, i1, i2),
            (&mut q[lane], &mut qd[lane], &mut qdd[lane]),
            &mut trig[lane],
        );
    };
    // Two poses at a time: the first's forward kinematics moves out of
    // `data` (a swap of buffers) while the second's runs, then both go
    // through the passes in lanes; an odd last pose runs alone.
    let mut j = 0;
    while j + 1 < poses {
        state(j, 0, q, qd, qdd, trig);
        state(j + 1, 1, q, qd, qdd, trig);
        forward_kinematics_with_trig(model, data, &q[0], &trig[0]);
        std::mem::swap(&mut data.body_poses, first_poses);
        std::mem::swap(&mut data.motion_subspaces, first_axes);
        forward_kinematics_with_trig(model, data, &q[1], &trig[1]);
        let [tau_a, tau_b] = tau;
        passes_x2::<false>(
            model,
            [
                (first_poses, first_axes),
                (&data.body_poses, &data.motion_subspaces),
            ],
            pair,
            [&qd[0], &qd[1]],
            [&qdd[0], &qdd[1]],
            &model.gravity,
            [tau_a, tau_b],
            [&mut [], &mut []],
        );
        visit(j, tau_a);
        visit(j + 1, tau_b);
        j += 2;
    }
    if j < poses {
        state(j, 0, q, qd, qdd, trig);
        forward_kinematics_with_trig(model, data, &q[0], &trig[0]);
        torque_passes(model, data, &qd[0], &qdd[0], &model.gravity, &mut tau[0]);
        visit(j, &tau[0]);
    }
    data.cubic = buffers;
    Ok(())
}

/// One pose of [`rnea_along_cubic`]: `q = from + Δ·h`, `q̇ = Δ·h′/t`,
/// `q̈ = Δ·h″/t²` and each joint's sine and cosine (angle addition on the
/// start's for a travel within [`SERIES_TRAVEL`], the library's beyond).
#[inline(always)]
fn cubic_state(
    (from, to, start): (&[f64], &[f64], &[(f64, f64)]),
    (h, h1, h2, i1, i2): (f64, f64, f64, f64, f64),
    (q, qd, qdd): (&mut [f64], &mut [f64], &mut [f64]),
    trig: &mut [(f64, f64)],
) {
    for (((((&from, &to), &(s0, c0)), q), (qd, qdd)), trig) in from
        .iter()
        .zip(to)
        .zip(start)
        .zip(q.iter_mut())
        .zip(qd.iter_mut().zip(qdd.iter_mut()))
        .zip(trig.iter_mut())
    {
        let d = to - from;
        *q = from + d * h;
        *qd = d * h1 * i1;
        *qdd = d * h2 * i2;
        *trig = if d.abs() <= SERIES_TRAVEL {
            let (s, c) = small_sin_cos(d * h);
            (s0 * c + c0 * s, c0 * c - s0 * s)
        } else {
            q.sin_cos()
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The passes as they were written before the torque-only and split
    /// variants (forward pass storing every body's state, then the gravity
    /// torque's own pass): the reference the variants must equal bit for bit.
    fn reference_passes(
        model: &Model,
        data: &mut Data,
        qd: &[f64],
        qdd: &[f64],
        gravity: &Vector3<f64>,
        tau: &mut [f64],
    ) {
        let n = model.dof();
        let mut v = Motion::ZERO;
        let mut a = Motion {
            angular: Vector3::zeros(),
            linear: -gravity,
        };
        data.velocities[0] = v;
        data.accelerations[0] = a;
        for i in 1..=n {
            let s = data.motion_subspaces[i - 1];
            let s_qd = s.scaled(qd[i - 1]);
            v = v.add(&s_qd);
            a = a.add(&s.scaled(qdd[i - 1])).add(&v.cross_motion(&s_qd));
            let inertia = &model.bodies[i].inertia;
            let pose = &data.body_poses[i];
            let r = &pose.rotation;
            let c = r * inertia.com + pose.translation;
            let v_c = v.linear + v.angular.cross(&c);
            let a_c = a.linear + a.angular.cross(&c) + v.angular.cross(&v_c);
            let force = a_c * inertia.mass;
            let omega = r.tr_mul(&v.angular);
            let alpha = r.tr_mul(&a.angular);
            let i_omega = inertia.rotational * omega;
            let moment_com = r * (inertia.rotational * alpha + omega.cross(&i_omega));
            data.forces[i] = Force {
                moment: moment_com + c.cross(&force),
                force,
            };
            data.velocities[i] = v;
            data.accelerations[i] = a;
        }
        let mut carried = Force::ZERO;
        for i in (1..=n).rev() {
            carried.add_assign(&data.forces[i]);
            tau[i - 1] = data.motion_subspaces[i - 1].dot(&carried);
        }
    }

    /// Random states of the PUMA, the UR5 and the Panda, with some rates
    /// exactly +0, −0, tiny or huge (signed zeros must come out as before).
    fn states(model: &Model, draw: &mut impl FnMut() -> f64) -> [Vec<f64>; 3] {
        let n = model.dof();
        let q = crate::test_support::random_configuration(model, draw);
        let mut rate = |scale: f64| -> Vec<f64> {
            (0..n)
                .map(|_| match (8.0 * draw()) as usize {
                    0 => 0.0,
                    1 => -0.0,
                    2 => 1e-300 * (draw() - 0.5),
                    3 => 1e3 * (draw() - 0.5),
                    _ => scale * (2.0 * draw() - 1.0),
                })
                .collect()
        };
        let (qd, qdd) = (rate(3.0), rate(20.0));
        [q, qd, qdd]
    }

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    /// `rnea`, `rnea_torques` and the split `rnea_split` give the
    /// reference passes' torques to the bit (the split: the reference under
    /// a zero gravity vector, and `gravity_torque`), and `rnea` leaves the
    /// same velocities, accelerations and forces in `data`.
    #[test]
    fn torque_only_and_split_passes_equal_the_reference_to_the_bit() {
        let mut draw = crate::test_support::uniform(11);
        for model in [Model::puma560(), Model::ur5(), Model::panda()] {
            let n = model.dof();
            let (mut reference, mut data) = (Data::new(&model), Data::new(&model));
            let (mut want, mut got) = (vec![0.0; n], vec![0.0; n]);
            let (mut want_g, mut got_g) = (vec![0.0; n], vec![0.0; n]);
            for trial in 0..300 {
                let [q, mut qd, qdd] = states(&model, &mut draw);
                if trial % 50 == 0 {
                    qd.iter_mut().for_each(|x| *x = 0.0); // a pose at rest
                }
                forward_kinematics_unchecked(&model, &mut reference, &q);
                reference_passes(&model, &mut reference, &qd, &qdd, &model.gravity, &mut want);
                rnea(&model, &mut data, &q, &qd, &qdd, &mut got).unwrap();
                assert_eq!(bits(&want), bits(&got));
                for i in 0..=n {
                    assert_eq!(reference.velocities[i], data.velocities[i]);
                    assert_eq!(reference.accelerations[i], data.accelerations[i]);
                    assert_eq!(reference.forces[i], data.forces[i]);
                }
                rnea_torques(&model, &mut data, &q, &qd, &qdd, &mut got).unwrap();
                assert_eq!(bits(&want), bits(&got));
                let zero = Vector3::zeros();
                reference_passes(&model, &mut reference, &qd, &qdd, &zero, &mut want);
                gravity_torque(&model, &mut reference, &q, &mut want_g).unwrap();
                rnea_split(&model, &mut data, &q, &qd, &qdd, &mut got, &mut got_g).unwrap();
                assert_eq!(bits(&want), bits(&got));
                assert_eq!(bits(&want_g), bits(&got_g));
            }
            // Sizes and values are checked as `rnea` checks them.
            let bad = vec![f64::NAN; n];
            let zeros = vec![0.0; n];
            let mut short = vec![0.0; n - 1];
            assert!(
                rnea_split(&model, &mut data, &zeros, &bad, &zeros, &mut got, &mut got_g).is_err()
            );
            assert!(
                rnea_split(&model, &mut data, &zeros, &zeros, &zeros, &mut got, &mut short)
                    .is_err()
            );
            assert!(rnea_torques(&model, &mut data, &zeros, &zeros, &bad, &mut got).is_err());
            assert!(rnea_torques(&model, &mut data, &zeros, &zeros, &zeros, &mut short).is_err());
        }
    }

    /// Two states through `rnea_split_x2` (`rnea_torques_x2`) give what
    /// `rnea_split` (`rnea_torques`) gives each
    /// (and so the reference), to the bit; bad input in either state is an
    /// error.
    #[test]
    fn split_of_two_states_equals_two_splits_to_the_bit() {
        let mut draw = crate::test_support::uniform(13);
        for model in [Model::puma560(), Model::ur5(), Model::panda()] {
            let n = model.dof();
            let (mut one, mut two) = (Data::new(&model), Data::new(&model));
            let mut want = [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]];
            let mut got = [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]];
            for _ in 0..200 {
                let [qa, qda, qdda] = states(&model, &mut draw);
                let [qb, qdb, qddb] = states(&model, &mut draw);
                let [wa, wga, wb, wgb] = &mut want;
                rnea_split(&model, &mut one, &qa, &qda, &qdda, wa, wga).unwrap();
                rnea_split(&model, &mut one, &qb, &qdb, &qddb, wb, wgb).unwrap();
                let [ga, gga, gb, ggb] = &mut got;
                rnea_split_x2(
                    &model,
                    &mut two,
                    [&qa, &qb],
                    [&qda, &qdb],
                    [&qdda, &qddb],
                    [ga, gb],
                    [gga, ggb],
                )
                .unwrap();
                for (w, g) in want.iter().zip(&got) {
                    assert_eq!(bits(w), bits(g));
                }
                // The second state's poses stay in `data`, as after two calls.
                assert_eq!(one.body_poses, two.body_poses);
                assert_eq!(one.motion_subspaces, two.motion_subspaces);
                // The torques alone, likewise.
                let [wa, _, wb, _] = &mut want;
                rnea_torques(&model, &mut one, &qa, &qda, &qdda, wa).unwrap();
                rnea_torques(&model, &mut one, &qb, &qdb, &qddb, wb).unwrap();
                let [ga, _, gb, _] = &mut got;
                rnea_torques_x2(
                    &model,
                    &mut two,
                    [&qa, &qb],
                    [&qda, &qdb],
                    [&qdda, &qddb],
                    [ga, gb],
                )
                .unwrap();
                assert_eq!(bits(&want[0]), bits(&got[0]));
                assert_eq!(bits(&want[2]), bits(&got[2]));
                assert_eq!(one.body_poses, two.body_poses);
            }
            let zeros = vec![0.0; n];
            let bad = vec![f64::NAN; n];
            let [ga, gga, gb, ggb] = &mut got;
            assert!(rnea_split_x2(
                &model,
                &mut two,
                [&zeros, &zeros],
                [&zeros, &bad],
                [&zeros, &zeros],
                [ga, gb],
                [gga, ggb],
            )
            .is_err());
            let [ga, _, gb, _] = &mut got;
            assert!(rnea_torques_x2(
                &model,
                &mut two,
                [&bad, &zeros],
                [&zeros, &zeros],
                [&zeros, &zeros],
                [ga, gb],
            )
            .is_err());
        }
    }

    /// The batch along a cubic gives each pose's torques as the reference
    /// passes do after the same forward kinematics (its own trig), to the
    /// bit: poses in pairs through the lanes, and an odd last one alone.
    #[test]
    fn torques_along_a_cubic_equal_the_reference_passes_to_the_bit() {
        let mut draw = crate::test_support::uniform(12);
        for model in [Model::puma560(), Model::ur5(), Model::panda()] {
            let n = model.dof();
            let mut reference = Data::new(&model);
            let mut want = vec![0.0; n];
            for trial in 0..12 {
                let (from, to) = crate::test_support::random_motion(&model, &mut draw, 1.5);
                let poses = [41, 40, 2, 3][trial % 4];
                let last = (poses - 1) as f64;
                let mut batch = Data::new(&model);
                let mut trig = vec![(0.0, 1.0); n];
                let mut visited = Vec::new();
                rnea_along_cubic(&model, &mut batch, &from, &to, 0.7, poses, |j, got| {
                    // The pose's state and trig as the batch forms them.
                    let (h, h1, h2) = crate::trajectory::blend(j as f64 / last);
                    let (i1, i2) = (1.0 / 0.7, 1.0 / (0.7 * 0.7));
                    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
                    for k in 0..n {
                        let d = to[k] - from[k];
                        q[k] = from[k] + d * h;
                        qd[k] = d * h1 * i1;
                        qdd[k] = d * h2 * i2;
                        trig[k] = if d.abs() <= SERIES_TRAVEL {
                            let (s0, c0) = from[k].sin_cos();
                            let (s, c) = small_sin_cos(d * h);
                            (s0 * c + c0 * s, c0 * c - s0 * s)
                        } else {
                            q[k].sin_cos()
                        };
                    }
                    forward_kinematics_with_trig(&model, &mut reference, &q, &trig);
                    reference_passes(&model, &mut reference, &qd, &qdd, &model.gravity, &mut want);
                    assert_eq!(bits(&want), bits(got), "pose {j} of {poses}");
                    visited.push(j);
                })
                .unwrap();
                assert_eq!(visited, (0..poses).collect::<Vec<_>>());
            }
        }
    }

    /// The batch equals a loop of `rnea` to rounding, on the PUMA with
    /// short and long (library-trig) joint travels.
    #[test]
    fn torques_along_a_cubic_equal_rnea_at_each_sample() {
        let model = Model::puma560();
        let n = model.dof();
        let mut data = Data::new(&model);
        let mut tau = vec![0.0; n];
        for (from, to) in [
            (
                vec![0.1, -0.7, 0.4, 1.2, -0.5, 2.0],
                vec![0.3, -0.2, 0.1, 0.2, 0.4, 2.9],
            ),
            (
                vec![-2.5, 0.3, -1.0, -3.0, 1.0, 0.0],
                vec![-2.6, 2.1, 1.4, 3.0, 0.9, -0.8],
            ),
        ] {
            let cubic = crate::trajectory::RestToRestCubic {
                from: &from,
                to: &to,
            };
            let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            let mut visited = 0;
            let mut batch = Data::new(&model);
            rnea_along_cubic(&model, &mut batch, &from, &to, 0.8, 51, |j, got| {
                cubic.sample(j as f64 / 50.0, 0.8, &mut q, &mut qd, &mut qdd);
                rnea(&model, &mut data, &q, &qd, &qdd, &mut tau).unwrap();
                for (a, b) in got.iter().zip(&tau) {
                    assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "{a} vs {b}");
                }
                visited += 1;
            })
            .unwrap();
            assert_eq!(visited, 51);
        }
        assert!(
            rnea_along_cubic(&model, &mut data, &[0.0; 6], &[0.0; 6], 0.0, 5, |_, _| {}).is_err()
        );
        assert!(
            rnea_along_cubic(&model, &mut data, &[0.0; 6], &[0.0; 5], 1.0, 5, |_, _| {}).is_err()
        );
    }

    /// The series sine and cosine are within 2 ulp of the library's on |φ| ≤ 1.
    #[test]
    fn series_sine_and_cosine_match_the_library() {
        for i in 0..=20_000 {
            let phi = -1.0 + i as f64 / 10_000.0;
            let (s, c) = small_sin_cos(phi);
            let (s0, c0) = phi.sin_cos();
            assert!((s - s0).abs() <= 4.5e-16, "sin {phi}: {s} vs {s0}");
            assert!((c - c0).abs() <= 4.5e-16, "cos {phi}: {c} vs {c0}");
        }
    }
}
