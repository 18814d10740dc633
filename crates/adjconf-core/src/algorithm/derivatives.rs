//! Exact derivatives of inverse dynamics by forward-mode (tangent) RNEA.
//!
//! In world coordinates a change `δq` moves body `i` by the spatial
//! displacement `w_i = Σ_{j<i} S_j δq_j`; every spatial quantity fixed to a
//! body then changes by a cross product with `w`: `δS = w ×ₘ S` for the
//! joint axes, `δI·x = w ×_f (I x) − I (w ×ₘ x)` for the inertias. Pushing
//! these through the two passes of RNEA gives the directional derivative
//! `δτ` exactly, at the cost of about two RNEAs per direction.

use super::spatial::{Force, Motion, SpatialInertia};
use super::Data;
use crate::error::{check_len, check_vector, Error, Result};
use crate::model::Model;
use nalgebra::{DMatrix, Vector3};

/// The primal state of one RNEA kept for tangent passes.
#[derive(Debug, Clone)]
pub struct RneaTangent {
    inertias: Vec<SpatialInertia>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    momenta: Vec<Force>,
    /// `I_i·a_i` of each body at the primal (the same in every direction).
    accel_momenta: Vec<Force>,
    carried: Vec<Force>,
    ds: Vec<Motion>,
    dv: Vec<Motion>,
    da: Vec<Motion>,
    df: Vec<Force>,
    unit: Vec<f64>,
    zero: Vec<f64>,
    column: Vec<f64>,
}

impl RneaTangent {
    /// Buffers for `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        RneaTangent {
            inertias: vec![SpatialInertia::ZERO; n + 1],
            qd: vec![0.0; n],
            qdd: vec![0.0; n],
            momenta: vec![Force::ZERO; n + 1],
            accel_momenta: vec![Force::ZERO; n + 1],
            carried: vec![Force::ZERO; n + 1],
            ds: vec![Motion::ZERO; n],
            dv: vec![Motion::ZERO; n + 1],
            da: vec![Motion::ZERO; n + 1],
            df: vec![Force::ZERO; n + 1],
            unit: vec![0.0; n],
            zero: vec![0.0; n],
            column: vec![0.0; n],
        }
    }

    /// Runs RNEA at `(q, q̇, q̈)` under `gravity`, writes `τ` and keeps what
    /// the tangent passes need.
    pub fn primal(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        gravity: &Vector3<f64>,
        tau: &mut [f64],
    ) -> Result<()> {
        check_len("tangent buffers (robot dof)", model.dof(), self.qd.len())?;
        super::rnea_with_gravity(model, data, q, qd, qdd, gravity, tau)?;
        self.keep_primal(model, data, qd, qdd);
        Ok(())
    }

    /// [`primal`](Self::primal) for a `data` in which [`rnea`](super::rnea)
    /// (or [`rnea_with_gravity`](super::rnea_with_gravity)) has just run at
    /// `(q, q̇, q̈)`: keeps the same state as `primal` would, without running
    /// the inverse dynamics again. For a caller that evaluated the torques
    /// at a pose first and wants the tangents there later (the step SQP's
    /// values, then its derivatives at the same point).
    pub(crate) fn primal_after_rnea(
        &mut self,
        model: &Model,
        data: &Data,
        qd: &[f64],
        qdd: &[f64],
    ) -> Result<()> {
        let n = model.dof();
        check_len("tangent buffers (robot dof)", n, self.qd.len())?;
        check_len("data (built for another model)", n, data.dof())?;
        check_vector("qd", n, qd)?;
        check_vector("qdd", n, qdd)?;
        self.keep_primal(model, data, qd, qdd);
        Ok(())
    }

    /// What the tangent passes need from the primal RNEA left in `data`.
    fn keep_primal(&mut self, model: &Model, data: &Data, qd: &[f64], qdd: &[f64]) {
        let n = model.dof();
        self.qd.copy_from_slice(qd);
        self.qdd.copy_from_slice(qdd);
        let mut carried = Force::ZERO;
        // (Iterators over the bodies n..=1, so that no index is checked; the
        // same operations in the same order as indexing would do.)
        let primal = model.bodies[1..=n]
            .iter()
            .zip(&data.body_poses[1..=n])
            .zip(
                data.velocities[1..=n]
                    .iter()
                    .zip(&data.accelerations[1..=n]),
            )
            .zip(&data.forces[1..=n]);
        let kept = self.inertias[1..=n]
            .iter_mut()
            .zip(&mut self.momenta[1..=n])
            .zip(
                self.accel_momenta[1..=n]
                    .iter_mut()
                    .zip(&mut self.carried[1..=n]),
            );
        for (
            (((body, pose), (v, a)), force),
            ((inertia, momentum), (accel_momentum, kept_carried)),
        ) in primal.zip(kept).rev()
        {
            *inertia = SpatialInertia::of_body(&body.inertia, &pose.rotation, &pose.translation);
            *momentum = inertia.apply(v);
            *accel_momentum = inertia.apply(a);
            carried.add_assign(force);
            *kept_carried = carried;
        }
    }

    /// The directional derivative `δτ` of the last [`primal`](Self::primal)
    /// along `(δq, δq̇, δq̈)`.
    pub fn directional(
        &mut self,
        data: &Data,
        dq: &[f64],
        dqd: &[f64],
        dqdd: &[f64],
        dtau: &mut [f64],
    ) -> Result<()> {
        let n = self.qd.len();
        check_vector("dq", n, dq)?;
        check_vector("dqd", n, dqd)?;
        check_vector("dqdd", n, dqdd)?;
        check_len("dtau", n, dtau.len())?;
        // ── Forward pass: displacements, velocity and acceleration tangents, force tangents ──
        let mut w = Motion::ZERO; // displacement of the parent body
        for i in 1..=n {
            let s = data.motion_subspaces[i - 1];
            let ds = w.cross_motion(&s);
            self.ds[i - 1] = ds;
            w = w.add(&s.scaled(dq[i - 1]));
            let (qd_i, qdd_i) = (self.qd[i - 1], self.qdd[i - 1]);
            let v = data.velocities[i];
            let s_qd = s.scaled(qd_i);
            let ds_qd = ds.scaled(qd_i).add(&s.scaled(dqd[i - 1]));
            let dv = self.dv[i - 1].add(&ds_qd);
            let da = self.da[i - 1]
                .add(&ds.scaled(qdd_i))
                .add(&s.scaled(dqdd[i - 1]))
                .add(&dv.cross_motion(&s_qd))
                .add(&v.cross_motion(&ds_qd));
            let df = force_tangent(
                &self.inertias[i],
                &data.velocities[i],
                &data.accelerations[i],
                (&self.momenta[i], &self.accel_momenta[i]),
                [&w, &dv, &da],
            );
            self.dv[i] = dv;
            self.da[i] = da;
            self.df[i] = df;
        }
        // ── Backward pass: δτ_i = δS_i·F_i + S_i·δF_i ──
        let mut d_carried = Force::ZERO;
        for i in (1..=n).rev() {
            d_carried.add_assign(&self.df[i]);
            dtau[i - 1] =
                self.ds[i - 1].dot(&self.carried[i]) + data.motion_subspaces[i - 1].dot(&d_carried);
        }
        Ok(())
    }
    /// [`directional`](Self::directional) along one joint `l` alone:
    /// `(δq, δq̇, δq̈) = e_l·(dq, dqd, dqdd)`. Bodies before joint `l` do
    /// not move, so their tangents vanish and the forward pass starts at
    /// `l`; every other term is the one `directional` adds, in the same
    /// order, so the result is the same to the bit (`directional` adds
    /// exact zeros where this skips a term).
    pub fn joint_direction(
        &mut self,
        data: &Data,
        l: usize,
        [dq, dqd, dqdd]: [f64; 3],
        dtau: &mut [f64],
    ) -> Result<()> {
        let n = self.qd.len();
        check_len("dtau", n, dtau.len())?;
        if l >= n {
            return Err(Error::invalid(
                "l",
                format!("must be a joint index below {n}, got {l}"),
            ));
        }
        if !(dq.is_finite() && dqd.is_finite() && dqdd.is_finite()) {
            return Err(Error::invalid("direction", "must be finite"));
        }
        let RneaTangent {
            inertias,
            qd,
            qdd,
            momenta,
            accel_momenta,
            carried,
            ds: ds_out,
            df: df_out,
            ..
        } = self;
        let (subspaces, velocities, accelerations) = (
            &data.motion_subspaces[..n],
            &data.velocities[..=n],
            &data.accelerations[..=n],
        );
        let s = subspaces[l];
        let w = s.scaled(dq);
        ds_out[l] = Motion::ZERO;
        let mut dv = s.scaled(dqd);
        let mut da = s
            .scaled(dqdd)
            .add(&dv.cross_motion(&s.scaled(qd[l])))
            .add(&velocities[l + 1].cross_motion(&dv));
        df_out[l + 1] = force_tangent(
            &inertias[l + 1],
            &velocities[l + 1],
            &accelerations[l + 1],
            (&momenta[l + 1], &accel_momenta[l + 1]),
            [&w, &dv, &da],
        );
        // Bodies l + 2..=n (joints l + 1..n), by iterators so that no index
        // is checked; the same operations in the same order as indexing.
        let joints = subspaces[l + 1..]
            .iter()
            .zip(qd[l + 1..n].iter().zip(&qdd[l + 1..n]));
        let bodies = velocities[l + 2..=n]
            .iter()
            .zip(&accelerations[l + 2..=n])
            .zip(inertias[l + 2..=n].iter().zip(&momenta[l + 2..=n]))
            .zip(&accel_momenta[l + 2..=n]);
        let out = ds_out[l + 1..n].iter_mut().zip(&mut df_out[l + 2..=n]);
        for (
            (s, (&qd_i, &qdd_i)),
            ((((v, a), (inertia, momentum)), accel_momentum), (ds_i, df_i)),
        ) in joints.zip(bodies.zip(out))
        {
            let ds = w.cross_motion(s);
            *ds_i = ds;
            let s_qd = s.scaled(qd_i);
            let ds_qd = ds.scaled(qd_i);
            dv = dv.add(&ds_qd);
            da = da
                .add(&ds.scaled(qdd_i))
                .add(&dv.cross_motion(&s_qd))
                .add(&v.cross_motion(&ds_qd));
            *df_i = force_tangent(inertia, v, a, (momentum, accel_momentum), [&w, &dv, &da]);
        }
        let mut d_carried = Force::ZERO;
        let outer = df_out[l + 2..=n]
            .iter()
            .zip(ds_out[l + 1..n].iter().zip(&carried[l + 2..=n]))
            .zip(subspaces[l + 1..].iter().zip(&mut dtau[l + 1..n]));
        for ((df, (ds, carried)), (s, dtau)) in outer.rev() {
            d_carried.add_assign(df);
            *dtau = ds.dot(carried) + s.dot(&d_carried);
        }
        d_carried.add_assign(&df_out[l + 1]);
        for (s, dtau) in subspaces[..=l].iter().zip(&mut dtau[..=l]).rev() {
            *dtau = s.dot(&d_carried);
        }
        Ok(())
    }

    /// [`directional`](Self::directional) with `δq = 0`: no body moves, so
    /// the inertias and axes keep their values and only the rates' terms
    /// remain (the same to the bit as `directional` with a zero `δq`).
    pub fn rate_direction(
        &mut self,
        data: &Data,
        dqd: &[f64],
        dqdd: &[f64],
        dtau: &mut [f64],
    ) -> Result<()> {
        let n = self.qd.len();
        check_vector("dqd", n, dqd)?;
        check_vector("dqdd", n, dqdd)?;
        check_len("dtau", n, dtau.len())?;
        let mut dv = Motion::ZERO;
        let mut da = Motion::ZERO;
        // (Iterators over the bodies 1..=n, so that no index is checked; the
        // same operations in the same order as indexing would do.)
        let subspaces = &data.motion_subspaces[..n];
        let joints = subspaces
            .iter()
            .zip(self.qd[..n].iter().zip(&dqd[..n]))
            .zip(&dqdd[..n]);
        let bodies = data.velocities[1..=n]
            .iter()
            .zip(self.inertias[1..=n].iter().zip(&self.momenta[1..=n]))
            .zip(&mut self.df[1..=n]);
        for (((s, (&qd_i, &dqd_i)), &dqdd_i), ((v, (inertia, momentum)), df_i)) in
            joints.zip(bodies)
        {
            let s_qd = s.scaled(qd_i);
            let ds_qd = s.scaled(dqd_i);
            dv = dv.add(&ds_qd);
            da = da
                .add(&s.scaled(dqdd_i))
                .add(&dv.cross_motion(&s_qd))
                .add(&v.cross_motion(&ds_qd));
            let mut df = inertia.apply(&da);
            df.add_assign(&dv.cross_force(momentum));
            df.add_assign(&v.cross_force(&inertia.apply(&dv)));
            *df_i = df;
        }
        let mut d_carried = Force::ZERO;
        for ((df, s), dtau) in self.df[1..=n]
            .iter()
            .zip(subspaces)
            .zip(&mut dtau[..n])
            .rev()
        {
            d_carried.add_assign(df);
            *dtau = s.dot(&d_carried);
        }
        Ok(())
    }
}

/// `δI·x = w ×_f (I x) − I (w ×ₘ x)`: how the world-frame inertia of a
/// body displaced by `w` changes its product with `x` (`ix = I x`).
#[inline(always)]
fn d_inertia(inertia: &SpatialInertia, w: &Motion, x: &Motion, ix: &Force) -> Force {
    let mut f = w.cross_force(ix);
    let back = inertia.apply(&w.cross_motion(x));
    f.moment -= back.moment;
    f.force -= back.force;
    f
}

/// The force tangent of a body (world inertia `inertia`, primal velocity
/// `v` and acceleration `a`, momenta `I·v` and `I·a`) for its displacement
/// `w` and its velocity and acceleration tangents `dv`, `da` (the forward
/// pass of [`RneaTangent::directional`] and of
/// [`RneaTangent::joint_direction`]).
#[inline(always)]
fn force_tangent(
    inertia: &SpatialInertia,
    v: &Motion,
    a: &Motion,
    (momentum, accel_momentum): (&Force, &Force),
    [w, dv, da]: [&Motion; 3],
) -> Force {
    let mut df = d_inertia(inertia, w, a, accel_momentum);
    df.add_assign(&inertia.apply(da));
    df.add_assign(&dv.cross_force(momentum));
    let mut d_momentum = d_inertia(inertia, w, v, momentum);
    d_momentum.add_assign(&inertia.apply(dv));
    df.add_assign(&v.cross_force(&d_momentum));
    df
}

/// The partial derivatives `∂τ/∂q` and `∂τ/∂q̇` of inverse dynamics at
/// `(q, q̇, q̈)` (n×n each; `∂τ/∂q̈` is the mass matrix), by `2n` tangent
/// passes. Also writes `τ`.
pub fn rnea_partials(
    model: &Model,
    data: &mut Data,
    tangent: &mut RneaTangent,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    tau: &mut [f64],
    dtau_dq: &mut DMatrix<f64>,
    dtau_dqd: &mut DMatrix<f64>,
) -> Result<()> {
    let n = model.dof();
    for (what, m) in [("dtau_dq", &*dtau_dq), ("dtau_dqd", &*dtau_dqd)] {
        if m.nrows() != n || m.ncols() != n {
            return Err(Error::invalid(
                what,
                format!("must be {n}×{n}, got {}×{}", m.nrows(), m.ncols()),
            ));
        }
    }
    tangent.primal(model, data, q, qd, qdd, &model.gravity, tau)?;
    let (mut unit, zero, mut column) = (
        std::mem::take(&mut tangent.unit),
        std::mem::take(&mut tangent.zero),
        std::mem::take(&mut tangent.column),
    );
    let mut result = Ok(());
    for k in 0..n {
        unit[k] = 1.0;
        result = result
            .and_then(|_| tangent.directional(data, &unit, &zero, &zero, &mut column))
            .map(|_| dtau_dq.column_mut(k).copy_from_slice(&column))
            .and_then(|_| tangent.directional(data, &zero, &unit, &zero, &mut column))
            .map(|_| dtau_dqd.column_mut(k).copy_from_slice(&column));
        unit[k] = 0.0;
    }
    // Hand the scratch buffers back so the next call allocates nothing.
    (tangent.unit, tangent.zero, tangent.column) = (unit, zero, column);
    result
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{random_configuration, uniform};

    /// The tangent passes as they were written with indices (before the
    /// iterator form): the reference the passes must equal bit for bit.
    impl RneaTangent {
        fn reference_keep_primal(&mut self, model: &Model, data: &Data, qd: &[f64], qdd: &[f64]) {
            let n = model.dof();
            self.qd.copy_from_slice(qd);
            self.qdd.copy_from_slice(qdd);
            let mut carried = Force::ZERO;
            for i in (1..=n).rev() {
                let pose = &data.body_poses[i];
                self.inertias[i] = SpatialInertia::of_body(
                    &model.bodies[i].inertia,
                    &pose.rotation,
                    &pose.translation,
                );
                self.momenta[i] = self.inertias[i].apply(&data.velocities[i]);
                self.accel_momenta[i] = self.inertias[i].apply(&data.accelerations[i]);
                carried.add_assign(&data.forces[i]);
                self.carried[i] = carried;
            }
        }

        fn reference_joint_direction(
            &mut self,
            data: &Data,
            l: usize,
            [dq, dqd, dqdd]: [f64; 3],
            dtau: &mut [f64],
        ) -> Result<()> {
            let n = self.qd.len();
            check_len("dtau", n, dtau.len())?;
            if l >= n {
                return Err(Error::invalid(
                    "l",
                    format!("must be a joint index below {n}, got {l}"),
                ));
            }
            if !(dq.is_finite() && dqd.is_finite() && dqdd.is_finite()) {
                return Err(Error::invalid("direction", "must be finite"));
            }
            let s = data.motion_subspaces[l];
            let w = s.scaled(dq);
            self.ds[l] = Motion::ZERO;
            let mut dv = s.scaled(dqd);
            let mut da = s
                .scaled(dqdd)
                .add(&dv.cross_motion(&s.scaled(self.qd[l])))
                .add(&data.velocities[l + 1].cross_motion(&dv));
            self.df[l + 1] = self.reference_force_tangent(data, l + 1, &w, &dv, &da);
            for i in l + 2..=n {
                let s = data.motion_subspaces[i - 1];
                let ds = w.cross_motion(&s);
                self.ds[i - 1] = ds;
                let (qd_i, qdd_i) = (self.qd[i - 1], self.qdd[i - 1]);
                let s_qd = s.scaled(qd_i);
                let ds_qd = ds.scaled(qd_i);
                dv = dv.add(&ds_qd);
                da = da
                    .add(&ds.scaled(qdd_i))
                    .add(&dv.cross_motion(&s_qd))
                    .add(&data.velocities[i].cross_motion(&ds_qd));
                self.df[i] = self.reference_force_tangent(data, i, &w, &dv, &da);
            }
            let mut d_carried = Force::ZERO;
            for i in (l + 2..=n).rev() {
                d_carried.add_assign(&self.df[i]);
                dtau[i - 1] = self.ds[i - 1].dot(&self.carried[i])
                    + data.motion_subspaces[i - 1].dot(&d_carried);
            }
            d_carried.add_assign(&self.df[l + 1]);
            for i in (1..=l + 1).rev() {
                dtau[i - 1] = data.motion_subspaces[i - 1].dot(&d_carried);
            }
            Ok(())
        }

        fn reference_rate_direction(
            &mut self,
            data: &Data,
            dqd: &[f64],
            dqdd: &[f64],
            dtau: &mut [f64],
        ) -> Result<()> {
            let n = self.qd.len();
            check_vector("dqd", n, dqd)?;
            check_vector("dqdd", n, dqdd)?;
            check_len("dtau", n, dtau.len())?;
            let mut dv = Motion::ZERO;
            let mut da = Motion::ZERO;
            for i in 1..=n {
                let s = data.motion_subspaces[i - 1];
                let s_qd = s.scaled(self.qd[i - 1]);
                let ds_qd = s.scaled(dqd[i - 1]);
                dv = dv.add(&ds_qd);
                da = da
                    .add(&s.scaled(dqdd[i - 1]))
                    .add(&dv.cross_motion(&s_qd))
                    .add(&data.velocities[i].cross_motion(&ds_qd));
                let inertia = &self.inertias[i];
                let mut df = inertia.apply(&da);
                df.add_assign(&dv.cross_force(&self.momenta[i]));
                df.add_assign(&data.velocities[i].cross_force(&inertia.apply(&dv)));
                self.df[i] = df;
            }
            let mut d_carried = Force::ZERO;
            for i in (1..=n).rev() {
                d_carried.add_assign(&self.df[i]);
                dtau[i - 1] = data.motion_subspaces[i - 1].dot(&d_carried);
            }
            Ok(())
        }

        #[inline]
        fn reference_force_tangent(
            &self,
            data: &Data,
            i: usize,
            w: &Motion,
            dv: &Motion,
            da: &Motion,
        ) -> Force {
            let inertia = &self.inertias[i];
            let v = &data.velocities[i];
            // δI·x = w ×_f (I x) − I (w ×ₘ x)
            let d_inertia = |x: &Motion, ix: &Force| -> Force {
                let mut f = w.cross_force(ix);
                let back = inertia.apply(&w.cross_motion(x));
                f.moment -= back.moment;
                f.force -= back.force;
                f
            };
            let mut df = d_inertia(&data.accelerations[i], &self.accel_momenta[i]);
            df.add_assign(&inertia.apply(da));
            df.add_assign(&dv.cross_force(&self.momenta[i]));
            let mut d_momentum = d_inertia(v, &self.momenta[i]);
            d_momentum.add_assign(&inertia.apply(dv));
            df.add_assign(&v.cross_force(&d_momentum));
            df
        }
    }

    /// `keep_primal`, `joint_direction` and `rate_direction` give the
    /// indexed reference's kept state and tangents to the bit, on the PUMA,
    /// the UR5 and the Panda at random states (some rates ±0), every joint,
    /// and directions with zero entries.
    #[test]
    fn tangent_passes_equal_the_indexed_reference_to_the_bit() {
        let mut draw = uniform(7);
        for model in [Model::puma560(), Model::ur5(), Model::panda()] {
            let n = model.dof();
            let mut data = Data::new(&model);
            let (mut ours, mut reference) = (RneaTangent::new(&model), RneaTangent::new(&model));
            let mut tau = vec![0.0; n];
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            for trial in 0..60 {
                let q = random_configuration(&model, &mut draw);
                let mut vector = |zeros: bool| {
                    (0..n)
                        .map(|_| match (6.0 * draw()) as usize {
                            0 if zeros => 0.0,
                            1 if zeros => -0.0,
                            _ => 4.0 * draw() - 2.0,
                        })
                        .collect::<Vec<f64>>()
                };
                let zeros = trial % 2 == 0;
                let (qd, qdd, dqd, dqdd) =
                    (vector(zeros), vector(zeros), vector(zeros), vector(zeros));
                crate::algorithm::rnea(&model, &mut data, &q, &qd, &qdd, &mut tau).unwrap();
                ours.primal_after_rnea(&model, &data, &qd, &qdd).unwrap();
                reference.reference_keep_primal(&model, &data, &qd, &qdd);
                for i in 1..=n {
                    assert_eq!(ours.inertias[i], reference.inertias[i]);
                    assert_eq!(ours.momenta[i], reference.momenta[i]);
                    assert_eq!(ours.accel_momenta[i], reference.accel_momenta[i]);
                    assert_eq!(ours.carried[i], reference.carried[i]);
                }
                let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
                ours.rate_direction(&data, &dqd, &dqdd, &mut a).unwrap();
                reference
                    .reference_rate_direction(&data, &dqd, &dqdd, &mut b)
                    .unwrap();
                assert_eq!(bits(&a), bits(&b));
                for l in 0..n {
                    let direction = match trial % 3 {
                        0 => [dqd[l], dqdd[l], qd[l]],
                        1 => [0.0, dqdd[l], -0.0],
                        _ => [draw(), 0.0, draw()],
                    };
                    ours.joint_direction(&data, l, direction, &mut a).unwrap();
                    reference
                        .reference_joint_direction(&data, l, direction, &mut b)
                        .unwrap();
                    assert_eq!(bits(&a), bits(&b), "joint {l}");
                }
            }
        }
    }

    /// `primal_after_rnea` on a `Data` that `rnea` just filled keeps what
    /// `primal` keeps: every tangent from it has the same bits, on the
    /// PUMA, the UR5 and the Panda at random states and directions.
    #[test]
    fn primal_after_rnea_gives_primals_tangents_to_the_bit() {
        let mut draw = uniform(5);
        for model in [Model::puma560(), Model::ur5(), Model::panda()] {
            let n = model.dof();
            for _ in 0..20 {
                let q = random_configuration(&model, &mut draw);
                let mut vector = || (0..n).map(|_| 4.0 * draw() - 2.0).collect::<Vec<f64>>();
                let (qd, qdd, dq, dqd, dqdd) = (vector(), vector(), vector(), vector(), vector());
                let (mut a, mut b) = (Data::new(&model), Data::new(&model));
                let (mut ta, mut tb) = (RneaTangent::new(&model), RneaTangent::new(&model));
                let (mut tau_a, mut tau_b) = (vec![0.0; n], vec![0.0; n]);
                ta.primal(&model, &mut a, &q, &qd, &qdd, &model.gravity, &mut tau_a)
                    .unwrap();
                crate::algorithm::rnea(&model, &mut b, &q, &qd, &qdd, &mut tau_b).unwrap();
                tb.primal_after_rnea(&model, &b, &qd, &qdd).unwrap();
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&tau_a), bits(&tau_b));
                let (mut da, mut db) = (vec![0.0; n], vec![0.0; n]);
                ta.directional(&a, &dq, &dqd, &dqdd, &mut da).unwrap();
                tb.directional(&b, &dq, &dqd, &dqdd, &mut db).unwrap();
                assert_eq!(bits(&da), bits(&db));
                ta.rate_direction(&a, &dqd, &dqdd, &mut da).unwrap();
                tb.rate_direction(&b, &dqd, &dqdd, &mut db).unwrap();
                assert_eq!(bits(&da), bits(&db));
                for l in 0..n {
                    let direction = [dq[l], dqd[l], dqdd[l]];
                    ta.joint_direction(&a, l, direction, &mut da).unwrap();
                    tb.joint_direction(&b, l, direction, &mut db).unwrap();
                    assert_eq!(bits(&da), bits(&db));
                }
            }
        }
        // Sizes are checked.
        let puma = Model::puma560();
        let mut tangent = RneaTangent::new(&puma);
        let data = Data::new(&puma);
        assert!(tangent
            .primal_after_rnea(&puma, &data, &[0.0; 5], &[0.0; 6])
            .is_err());
    }
}
