//! The step NLP of SPEC §3 (seed 001 eq. 11) in variables `x = (q, u/u₀)`
//! with `u = 1/t²`: along the rest-to-rest cubic every torque is
//! `τ_j = a_j(q)·u + g_j(q)`, linear in `u`. Equalities: the tracked point
//! on the target. Inequalities, in four blocks whose row ranges are fixed
//! at construction: condition 2 on each significant point; the torque rows
//! in the NLP; the clearance rows in the NLP; a velocity row per joint with
//! a finite velocity limit (the cubic's peak velocity is `1.5·|Δq|/t`, so
//! `1 − 2.25·Δq²·u/v² ≥ 0` in closed form; none on the PUMA, whose NLP is
//! unchanged). Torque derivatives are exact
//! (tangent RNEA), clearance gradients are `−nᵀJ_p·h(s)` at the witness.

use super::outcome::StepConstraint;
use super::rows::{for_each_clearance_row, ClearanceRow, TorqueRow};
use super::start::U_BOUNDS;
use super::StepContext;
use crate::algorithm::{
    forward_kinematics, point_jacobian, point_position, rnea, Data, RneaTangent,
};
use crate::collision::{pair_gradient_entry, PairStarts};
use crate::error::Result;
use crate::optim::{ConstraintRef, Problem};
use crate::trajectory::blend;
use nalgebra::{DMatrix, Matrix3xX, Vector3};
use std::cell::RefCell;
use std::ops::Range;

/// Values and derivatives at the last evaluated point.
pub(super) struct Evaluation {
    data: Data,
    /// The robot at each torque sample of the NLP (by position in
    /// `torque_sample_set`), as the values' inverse dynamics left it: the
    /// derivatives at the same point take their tangents from these
    /// instead of running the same inverse dynamics again (the same bits).
    sample_data: Vec<Data>,
    tangent: RneaTangent,
    x_values: Vec<f64>,
    x_derivatives: Vec<f64>,
    tracked: Vector3<f64>,
    significant: Vec<Vector3<f64>>,
    /// τ at each sample, `N_s × n`.
    tau: Vec<f64>,
    clearance: Vec<f64>,
    tracked_jacobian: Matrix3xX<f64>,
    significant_jacobians: Vec<Matrix3xX<f64>>,
    /// `∂τ_jk/∂q_l` at `[(j·n + k)·n + l]`, and `∂τ_jk/∂u` at `[j·n + k]`.
    dtau_dq: Vec<f64>,
    dtau_du: Vec<f64>,
    clearance_gradient: DMatrix<f64>,
    /// Each clearance row's GJK start (its last simplex).
    starts: PairStarts,
    q_s: Vec<f64>,
    qd_s: Vec<f64>,
    qdd_s: Vec<f64>,
    dq: Vec<f64>,
    dqd: Vec<f64>,
    dqdd: Vec<f64>,
}

/// One round's NLP: the step from `q_from` towards `target` with the rows
/// of [`super::rows::ActiveRows`] at that round.
pub(super) struct AdjacentProblem<'c, 'a> {
    ctx: &'c StepContext<'a>,
    q_from: &'c [f64],
    q_goal: &'c [f64],
    target: Vector3<f64>,
    significant_from: Vec<Vector3<f64>>,
    torque_rows: Vec<TorqueRow>,
    /// The samples that some torque row refers to, ascending.
    torque_sample_set: Vec<usize>,
    /// Every clearance row in the NLP.
    clearance_rows: Vec<ClearanceRow>,
    /// Runs of clearance rows at one pose (`s`, rows). A run at the pose of
    /// a torque sample is evaluated where that sample's inverse dynamics
    /// has just placed the robot (`sample_runs`, by position in
    /// `torque_sample_set`); the others (`free_runs`) place it themselves.
    row_runs: Vec<(f64, Range<usize>)>,
    sample_runs: Vec<Option<usize>>,
    free_runs: Vec<usize>,
    /// Row ranges of the three inequality blocks.
    condition2_block: Range<usize>,
    torque_block: Range<usize>,
    clearance_block: Range<usize>,
    /// Joints with a finite velocity limit `v`, with `2.25 / v²`.
    velocity_rows: Vec<(usize, f64)>,
    velocity_block: Range<usize>,
    /// The last variable is `u / u_scale` (≈ 1), so that the QPs see
    /// all variables at one scale.
    u_scale: f64,
    eval: RefCell<Evaluation>,
}

impl Evaluation {
    /// Buffers for a step of `model` with `ns` torque samples (`used` of
    /// them with torque rows), `m` significant points and `rows` clearance
    /// rows.
    fn new(model: &crate::model::Model, ns: usize, used: usize, m: usize, rows: usize) -> Self {
        let n = model.dof();
        let data = Data::new(model);
        Evaluation {
            sample_data: vec![data.clone(); used],
            data,
            tangent: RneaTangent::new(model),
            x_values: vec![f64::NAN; n + 1],
            x_derivatives: vec![f64::NAN; n + 1],
            tracked: Vector3::zeros(),
            significant: vec![Vector3::zeros(); m],
            tau: vec![0.0; ns * n],
            clearance: vec![0.0; rows],
            tracked_jacobian: Matrix3xX::zeros(n),
            significant_jacobians: vec![Matrix3xX::zeros(n); m],
            dtau_dq: vec![0.0; ns * n * n],
            dtau_du: vec![0.0; ns * n],
            clearance_gradient: DMatrix::zeros(rows, n),
            starts: PairStarts::new(rows),
            q_s: vec![0.0; n],
            qd_s: vec![0.0; n],
            qdd_s: vec![0.0; n],
            dq: vec![0.0; n],
            dqd: vec![0.0; n],
            dqdd: vec![0.0; n],
        }
    }
}

/// A run of clearance rows at one pose: `(s, rows)`.
type PoseRun = (f64, Range<usize>);

/// The clearance rows' runs at one pose, split where the pose
/// changes as `for_each_clearance_row` does; for each torque sample (by
/// position in `torque_sample_set`) the run at its pose, if any; and the
/// runs at no torque sample's pose.
fn pose_runs(
    clearance_rows: &[ClearanceRow],
    torque_sample_set: &[usize],
    ns: usize,
) -> (Vec<PoseRun>, Vec<Option<usize>>, Vec<usize>) {
    let mut row_runs: Vec<PoseRun> = Vec::new();
    for (r, row) in clearance_rows.iter().enumerate() {
        match row_runs.last_mut() {
            Some((s, run)) if *s == row.s => run.end = r + 1,
            _ => row_runs.push((row.s, r..r + 1)),
        }
    }
    let mut claimed = vec![false; row_runs.len()];
    let sample_runs: Vec<Option<usize>> = torque_sample_set
        .iter()
        .map(|&j| {
            let s = j as f64 / (ns - 1) as f64;
            let run = (0..row_runs.len()).find(|&k| !claimed[k] && row_runs[k].0 == s);
            if let Some(k) = run {
                claimed[k] = true;
            }
            run
        })
        .collect();
    let free_runs = (0..row_runs.len()).filter(|&k| !claimed[k]).collect();
    (row_runs, sample_runs, free_runs)
}

impl<'c, 'a> AdjacentProblem<'c, 'a> {
    pub fn new(
        ctx: &'c StepContext<'a>,
        q_from: &'c [f64],
        q_goal: &'c [f64],
        target: Vector3<f64>,
        significant_from: Vec<Vector3<f64>>,
        torque_rows: Vec<TorqueRow>,
        clearance_rows: Vec<ClearanceRow>,
        u_scale: f64,
    ) -> Self {
        let model = ctx.model;
        let ns = ctx.settings.torque_samples;
        let m = ctx.significant.len();
        let rows = clearance_rows.len();
        let mut torque_sample_set: Vec<usize> = torque_rows.iter().map(|r| r.sample).collect();
        torque_sample_set.sort_unstable();
        torque_sample_set.dedup();
        let eval = Evaluation::new(model, ns, torque_sample_set.len(), m, rows);
        let condition2_block = 0..m;
        let torque_block = m..m + torque_rows.len();
        let clearance_block = torque_block.end..torque_block.end + rows;
        let velocity_rows: Vec<(usize, f64)> = model
            .joints
            .iter()
            .enumerate()
            .filter(|(_, j)| j.velocity_limit.is_finite())
            .map(|(k, j)| (k, 2.25 / (j.velocity_limit * j.velocity_limit)))
            .collect();
        let velocity_block = clearance_block.end..clearance_block.end + velocity_rows.len();
        let (row_runs, sample_runs, free_runs) = pose_runs(&clearance_rows, &torque_sample_set, ns);
        AdjacentProblem {
            row_runs,
            sample_runs,
            free_runs,
            ctx,
            velocity_rows,
            velocity_block,
            condition2_block,
            torque_block,
            clearance_block,
            q_from,
            q_goal,
            target,
            significant_from,
            torque_rows,
            torque_sample_set,
            clearance_rows,
            u_scale,
            eval: RefCell::new(eval),
        }
    }

    fn n(&self) -> usize {
        self.ctx.model.dof()
    }

    fn half_r(&self) -> f64 {
        0.5 * self.ctx.settings.r_min
    }

    /// The cubic's sample pose and its unit-time-scaled rates at `s` for
    /// `u = 1/t²` into the evaluation buffers; returns `h(s)`.
    fn sample(&self, e: &mut Evaluation, q: &[f64], u: f64, s: f64) -> (f64, f64, f64) {
        let (h, h1, h2) = blend(s);
        let root_u = u.sqrt();
        for k in 0..self.n() {
            let d = q[k] - self.q_from[k];
            e.q_s[k] = self.q_from[k] + d * h;
            e.qd_s[k] = d * h1 * root_u;
            e.qdd_s[k] = d * h2 * u;
        }
        (h, h1, h2)
    }

    fn values(&self, x: &[f64]) -> Result<()> {
        let mut e = self.eval.borrow_mut();
        if e.x_values == x {
            return Ok(());
        }
        let model = self.ctx.model;
        let n = self.n();
        let (q, u) = (&x[..n], x[n] * self.u_scale);
        forward_kinematics(model, &mut e.data, q)?;
        e.tracked = point_position(&e.data, self.ctx.tracked.0, &self.ctx.tracked.1);
        for (i, point) in self.ctx.significant.iter().enumerate() {
            e.significant[i] = point_position(&e.data, point.body, &point.at);
        }
        let e = &mut *e;
        // Their Jacobians while the robot stands at q (a few columns, so
        // the derivatives need no second forward kinematics at q).
        self.point_jacobians(e)?;
        let ns = self.ctx.settings.torque_samples;
        // Only the samples some torque row looks at; the clearance rows at
        // a sample's pose while the robot stands there, with their
        // gradients (so the derivatives at this point need no second pass
        // over the poses: the same values as one would give).
        let scene = self.ctx.scene;
        for (t, &j) in self.torque_sample_set.iter().enumerate() {
            let (h, _, _) = self.sample(e, q, u, j as f64 / (ns - 1) as f64);
            let at_sample = &mut e.sample_data[t];
            rnea(
                model,
                at_sample,
                &e.q_s,
                &e.qd_s,
                &e.qdd_s,
                &mut e.tau[j * n..(j + 1) * n],
            )?;
            if let (Some(scene), Some(k)) = (scene, self.sample_runs[t]) {
                for r in self.row_runs[k].1.clone() {
                    let row = &self.clearance_rows[r];
                    let c = e
                        .starts
                        .pair_clearance(scene, at_sample, r, row.part, row.obstacle);
                    clearance_row(
                        scene,
                        at_sample,
                        (&mut e.clearance, &mut e.clearance_gradient),
                        r,
                        h,
                        &c,
                    );
                }
            }
        }
        if let Some(scene) = scene {
            for &k in &self.free_runs {
                let run = self.row_runs[k].1.clone();
                let start = run.start;
                let (clearance, gradient) = (&mut e.clearance, &mut e.clearance_gradient);
                for_each_clearance_row(
                    model,
                    scene,
                    &mut e.data,
                    &mut e.q_s,
                    self.q_from,
                    q,
                    &self.clearance_rows[run],
                    (&mut e.starts, start),
                    |r, h, data, c| {
                        clearance_row(scene, data, (clearance, gradient), start + r, h, &c);
                        Ok(())
                    },
                )?;
            }
        }
        e.x_values.copy_from_slice(x);
        // Kinematic buffers now hold sample poses: derivatives must recompute.
        e.x_derivatives.fill(f64::NAN);
        Ok(())
    }

    fn derivatives(&self, x: &[f64]) -> Result<()> {
        self.values(x)?;
        let mut e = self.eval.borrow_mut();
        if e.x_derivatives == x {
            return Ok(());
        }
        let n = self.n();
        let (q, u) = (&x[..n], x[n] * self.u_scale);
        let e = &mut *e;
        self.torque_derivatives(e, q, u)?;
        // The points' Jacobians and the clearance rows' gradients came
        // with their values at `x`.
        e.x_derivatives.copy_from_slice(x);
        Ok(())
    }

    /// The tracked and significant points' Jacobians, after forward
    /// kinematics at `q` and their positions.
    fn point_jacobians(&self, e: &mut Evaluation) -> Result<()> {
        let model = self.ctx.model;
        let tracked = e.tracked;
        point_jacobian(
            model,
            &e.data,
            self.ctx.tracked.0,
            &tracked,
            &mut e.tracked_jacobian,
        )?;
        for (i, point) in self.ctx.significant.iter().enumerate() {
            let p = e.significant[i];
            point_jacobian(
                model,
                &e.data,
                point.body,
                &p,
                &mut e.significant_jacobians[i],
            )?;
        }
        Ok(())
    }

    /// `∂τ/∂u` and `∂τ/∂q` at every torque sample of the NLP, by tangents
    /// of the inverse dynamics, after [`values`](Self::values) at the same
    /// point (its inverse dynamics at each sample are the primal).
    fn torque_derivatives(&self, e: &mut Evaluation, q: &[f64], u: f64) -> Result<()> {
        let model = self.ctx.model;
        let n = self.n();
        let ns = self.ctx.settings.torque_samples;
        let root_u = u.sqrt();
        for (t, &j) in self.torque_sample_set.iter().enumerate() {
            let (h, h1, h2) = self.sample(e, q, u, j as f64 / (ns - 1) as f64);
            let at_sample = &e.sample_data[t];
            e.tangent
                .primal_after_rnea(model, at_sample, &e.qd_s, &e.qdd_s)?;
            // ∂τ/∂u: τ = a·u + g with a the unit-time inertial torque: a = (τ − g)/u,
            // obtained exactly as the tangent along (δq̇, δq̈) = (q̇/(2u), q̈/u).
            for k in 0..n {
                e.dqd[k] = e.qd_s[k] / (2.0 * u);
                e.dqdd[k] = e.qdd_s[k] / u;
            }
            let mut du = std::mem::take(&mut e.dq);
            e.tangent
                .rate_direction(at_sample, &e.dqd, &e.dqdd, &mut du)?;
            for (d, v) in e.dtau_du[j * n..(j + 1) * n].iter_mut().zip(&du) {
                *d = v * self.u_scale;
            }
            e.dq = du;
            for l in 0..n {
                // The tangent along joint l alone: (δq, δq̇, δq̈) = e_l·(h, h'√u, h''u).
                e.tangent
                    .joint_direction(at_sample, l, [h, h1 * root_u, h2 * u], &mut e.dq)?;
                for k in 0..n {
                    e.dtau_dq[(j * n + k) * n + l] = e.dq[k];
                }
            }
        }
        Ok(())
    }

    /// The `u = 1/t²` scale of the last variable.
    pub fn u_scale(&self) -> f64 {
        self.u_scale
    }

    /// Which constraint of the step `c` is (for failure reports).
    pub fn describe(&self, c: &ConstraintRef) -> StepConstraint {
        let n = self.n();
        match *c {
            ConstraintRef::Equality(axis) => StepConstraint::Target { axis },
            ConstraintRef::LowerBound(i) | ConstraintRef::UpperBound(i) if i == n => {
                StepConstraint::TimeBounds
            }
            ConstraintRef::LowerBound(i) | ConstraintRef::UpperBound(i) => {
                StepConstraint::JointLimit {
                    joint: self.ctx.model.joints[i].name.clone(),
                }
            }
            ConstraintRef::Inequality(i) if self.condition2_block.contains(&i) => {
                StepConstraint::Condition2 {
                    point: self.ctx.significant[i].name.clone(),
                }
            }
            ConstraintRef::Inequality(i) if self.torque_block.contains(&i) => {
                let r = self.torque_rows[i - self.torque_block.start];
                StepConstraint::Torque {
                    joint: self.ctx.model.joints[r.joint].name.clone(),
                    upper: r.upper,
                    s: r.sample as f64 / (self.ctx.settings.torque_samples - 1) as f64,
                }
            }
            ConstraintRef::Inequality(i) if self.velocity_block.contains(&i) => {
                let (k, _) = self.velocity_rows[i - self.velocity_block.start];
                StepConstraint::Velocity {
                    joint: self.ctx.model.joints[k].name.clone(),
                }
            }
            ConstraintRef::Inequality(i) => {
                let row = self.clearance_rows[i - self.clearance_block.start];
                StepConstraint::Clearance {
                    part: self
                        .ctx
                        .scene
                        .map_or(String::new(), |sc| sc.parts()[row.part].name.clone()),
                    obstacle: row.obstacle,
                    s: row.s,
                }
            }
        }
    }
}

/// Row `r`'s clearance and its gradient `−nᵀJ_p·h(s)` from its pair
/// clearance `c`, the robot placed at the row's pose in `data`.
fn clearance_row(
    scene: &crate::collision::Scene,
    data: &Data,
    (clearance, gradient): (&mut Vec<f64>, &mut DMatrix<f64>),
    r: usize,
    h: f64,
    c: &crate::collision::PairClearance,
) {
    clearance[r] = c.distance;
    // Through the scene: a self-collision pair's distance does not change
    // with the joints before both parts.
    for l in 0..gradient.ncols() {
        gradient[(r, l)] = pair_gradient_entry(scene, data, c, l) * h;
    }
}

impl Problem for AdjacentProblem<'_, '_> {
    fn num_variables(&self) -> usize {
        self.n() + 1
    }

    fn num_equalities(&self) -> usize {
        3
    }

    fn num_inequalities(&self) -> usize {
        self.velocity_block.end
    }

    fn bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
        let n = self.n();
        for (k, j) in self.ctx.model.joints.iter().enumerate() {
            lo[k] = j.limits[0];
            hi[k] = j.limits[1];
        }
        lo[n] = U_BOUNDS[0] / self.u_scale;
        hi[n] = U_BOUNDS[1] / self.u_scale;
    }

    fn objective(&self, x: &[f64]) -> Result<f64> {
        self.values(x)?;
        let e = self.eval.borrow();
        let n = self.n();
        let [a, b, c] = self.ctx.settings.weights;
        let goal: f64 = x[..n]
            .iter()
            .zip(self.q_goal)
            .map(|(q, g)| (g - q).powi(2))
            .sum();
        let moved: f64 = e
            .significant
            .iter()
            .zip(&self.significant_from)
            .map(|(p, p0)| (p - p0).norm_squared())
            .sum();
        Ok(a / (x[n] * self.u_scale) + b * goal + c * moved)
    }

    fn gradient(&self, x: &[f64], grad: &mut [f64]) -> Result<()> {
        self.derivatives(x)?;
        let e = self.eval.borrow();
        let n = self.n();
        let [a, b, c] = self.ctx.settings.weights;
        for k in 0..n {
            grad[k] = -2.0 * b * (self.q_goal[k] - x[k]);
        }
        for (i, (p, p0)) in e.significant.iter().zip(&self.significant_from).enumerate() {
            let d = (p - p0) * (2.0 * c);
            let jt = e.significant_jacobians[i].transpose() * d;
            for k in 0..n {
                grad[k] += jt[k];
            }
        }
        grad[n] = -a / (x[n] * x[n] * self.u_scale);
        Ok(())
    }

    fn equalities(&self, x: &[f64], c: &mut [f64]) -> Result<()> {
        self.values(x)?;
        let e = self.eval.borrow();
        c.copy_from_slice((e.tracked - self.target).as_slice());
        Ok(())
    }

    fn equality_jacobian(&self, x: &[f64], jac: &mut DMatrix<f64>) -> Result<()> {
        self.derivatives(x)?;
        let e = self.eval.borrow();
        let n = self.n();
        for r in 0..3 {
            for k in 0..n {
                jac[(r, k)] = e.tracked_jacobian[(r, k)];
            }
            jac[(r, n)] = 0.0;
        }
        Ok(())
    }

    fn inequalities(&self, x: &[f64], c: &mut [f64]) -> Result<()> {
        self.values(x)?;
        let e = self.eval.borrow();
        let n = self.n();
        let budget = self.half_r().powi(2);
        for i in self.condition2_block.clone() {
            c[i] = 1.0 - (e.significant[i] - self.significant_from[i]).norm_squared() / budget;
        }
        let torque = &mut c[self.torque_block.clone()];
        for (c, row) in torque.iter_mut().zip(&self.torque_rows) {
            let tau = e.tau[row.sample * n + row.joint];
            *c = if row.upper {
                row.limit - tau
            } else {
                tau - row.limit
            } / row.scale;
        }
        let margin = self.ctx.settings.margin;
        let clearance = &mut c[self.clearance_block.clone()];
        for (c, d) in clearance.iter_mut().zip(&e.clearance) {
            *c = d - margin;
        }
        let u = x[n] * self.u_scale;
        for (i, &(k, w)) in self.velocity_block.clone().zip(&self.velocity_rows) {
            let d = x[k] - self.q_from[k];
            c[i] = 1.0 - w * d * d * u;
        }
        Ok(())
    }

    fn inequality_jacobian(&self, x: &[f64], jac: &mut DMatrix<f64>) -> Result<()> {
        self.derivatives(x)?;
        let e = self.eval.borrow();
        let n = self.n();
        let budget = self.half_r().powi(2);
        for i in self.condition2_block.clone() {
            let d = (e.significant[i] - self.significant_from[i]) * (-2.0 / budget);
            let row = e.significant_jacobians[i].transpose() * d;
            for k in 0..n {
                jac[(i, k)] = row[k];
            }
            jac[(i, n)] = 0.0;
        }
        for (i, row) in self.torque_block.clone().zip(&self.torque_rows) {
            let sign = if row.upper { -1.0 } else { 1.0 } / row.scale;
            let base = (row.sample * n + row.joint) * n;
            for l in 0..n {
                jac[(i, l)] = sign * e.dtau_dq[base + l];
            }
            jac[(i, n)] = sign * e.dtau_du[row.sample * n + row.joint];
        }
        for (r, i) in self.clearance_block.clone().enumerate() {
            for l in 0..n {
                jac[(i, l)] = e.clearance_gradient[(r, l)];
            }
            jac[(i, n)] = 0.0;
        }
        let u = x[n] * self.u_scale;
        for (i, &(k, w)) in self.velocity_block.clone().zip(&self.velocity_rows) {
            let d = x[k] - self.q_from[k];
            for l in 0..=n {
                jac[(i, l)] = 0.0;
            }
            jac[(i, k)] = -2.0 * w * d * u;
            jac[(i, n)] = -w * d * d * self.u_scale;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::AdjacentSettings;
    use super::*;
    use crate::scenario::{builtin, Scenario};
    use crate::test_support::{random_motion, uniform};

    /// The derivatives take their tangents from the inverse dynamics the
    /// values ran at each torque sample instead of running it again: the
    /// same bits as tangents from a primal RNEA of their own at each sample
    /// (a fresh `Data` and `RneaTangent`), on random steps of the cylinder
    /// benchmark with torque rows at some samples and clearance rows at
    /// sample and other poses.
    #[test]
    fn torque_derivatives_equal_those_from_a_primal_of_their_own() {
        let (_, text) = builtin()
            .iter()
            .find(|(n, _)| *n == "puma560_cylinder")
            .expect("the cylinder benchmark");
        let scenario = Scenario::from_toml_str(text, None).unwrap();
        let scene = scenario.scene().unwrap();
        let model = &scenario.model;
        let ctx = StepContext::new(model, Some(&scene), AdjacentSettings::default()).unwrap();
        let (n, ns) = (model.dof(), ctx.settings.torque_samples);
        let parts = scene.parts().len();
        let mut draw = uniform(11);
        let mut data = Data::new(model);
        for trial in 0..6 {
            let (q_from, q) = random_motion(model, &mut draw, 0.6);
            let significant_from = ctx.significant_positions(&mut data, &q_from).unwrap();
            let target = ctx.tracked_position(&mut data, &q).unwrap();
            let torque_rows: Vec<TorqueRow> = TorqueRow::all(model, ns)
                .into_iter()
                .filter(|r| (r.sample + trial) % 3 == 0)
                .collect();
            let clearance_rows = vec![
                ClearanceRow {
                    s: (3 * (trial % 3)) as f64 / (ns - 1) as f64,
                    part: parts - 1,
                    obstacle: 0,
                },
                ClearanceRow {
                    s: 0.37,
                    part: trial % parts,
                    obstacle: 0,
                },
            ];
            let u_scale = 4.0;
            let problem = AdjacentProblem::new(
                &ctx,
                &q_from,
                &q,
                target,
                significant_from,
                torque_rows,
                clearance_rows,
                u_scale,
            );
            let x: Vec<f64> = q.iter().copied().chain([0.5 + draw()]).collect();
            let mut jac = DMatrix::zeros(problem.num_inequalities(), n + 1);
            problem.inequality_jacobian(&x, &mut jac).unwrap();
            let u = x[n] * u_scale;
            let e = problem.eval.borrow();
            let (mut own, mut tangent) = (Data::new(model), RneaTangent::new(model));
            let (mut qs, mut qds, mut qdds) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            let (mut tau, mut d) = (vec![0.0; n], vec![0.0; n]);
            assert!(!problem.torque_sample_set.is_empty());
            for &j in &problem.torque_sample_set {
                let (h, h1, h2) = blend(j as f64 / (ns - 1) as f64);
                for k in 0..n {
                    let dk = q[k] - q_from[k];
                    qs[k] = q_from[k] + dk * h;
                    qds[k] = dk * h1 * u.sqrt();
                    qdds[k] = dk * h2 * u;
                }
                tangent
                    .primal(model, &mut own, &qs, &qds, &qdds, &model.gravity, &mut tau)
                    .unwrap();
                let (dqd, dqdd): (Vec<f64>, Vec<f64>) =
                    (0..n).map(|k| (qds[k] / (2.0 * u), qdds[k] / u)).unzip();
                tangent.rate_direction(&own, &dqd, &dqdd, &mut d).unwrap();
                for k in 0..n {
                    assert_eq!(
                        (d[k] * u_scale).to_bits(),
                        e.dtau_du[j * n + k].to_bits(),
                        "∂τ/∂u, sample {j}, joint {k}"
                    );
                    assert_eq!(tau[k].to_bits(), e.tau[j * n + k].to_bits());
                }
                for l in 0..n {
                    tangent
                        .joint_direction(&own, l, [h, h1 * u.sqrt(), h2 * u], &mut d)
                        .unwrap();
                    for k in 0..n {
                        assert_eq!(
                            d[k].to_bits(),
                            e.dtau_dq[(j * n + k) * n + l].to_bits(),
                            "∂τ/∂q, sample {j}, joint {k}, direction {l}"
                        );
                    }
                }
            }
        }
    }
}
