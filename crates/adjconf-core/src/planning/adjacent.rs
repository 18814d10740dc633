//! The adjacent-configuration problem of SPEC §3 (seed 001 eq. 11) as a
//! nonlinear program, its SQP solve from a damped-least-squares start, and
//! the verification every result passes before it counts.
//!
//! Variables `x = (q, u)` with `u = 1/t²`: along the rest-to-rest cubic
//! every torque is `τ_j = a_j(q)·u + g_j(q)`, linear in `u`. Constraints:
//! the tracked point on the target (3 equalities); condition 2 on each
//! significant point; the torque limits at the `N_s` samples; the clearance
//! of every nearby part–obstacle pair at the sample poses `s_j > 0` (plus the
//! poses added where the dense check found a dip). Torque derivatives are
//! exact (tangent RNEA), clearance gradients are `−nᵀJ_p` at the witness.

use super::graph::StepResult;
use crate::algorithm::{
    forward_kinematics, point_jacobian, point_position, rnea, Data, RneaTangent,
};
use crate::collision::{
    motion_clearance, pair_clearance, pair_gradient_entry, MotionOptions, MotionProfile,
    PairClearance, Scene,
};
use crate::error::{check_finite, Error, Result};
use crate::model::Model;
use crate::optim::{ConstraintRef, Problem, Sqp, SqpSettings, SqpStatus};
use crate::trajectory::{blend, minimum_time, torque_ratio, TorqueSamples};
use nalgebra::{DMatrix, Matrix3, Matrix3xX, Vector3};
use std::cell::RefCell;
use std::time::Instant;

/// Tolerances of SPEC §3's verification.
const POINT_TOLERANCE: f64 = 1e-6;
pub(crate) const CLEARANCE_TOLERANCE: f64 = 1e-6;
const TORQUE_RELATIVE_TOLERANCE: f64 = 1e-9;
/// Bounds on `u = 1/t²`: motions between 1 ms and 100 s.
const U_BOUNDS: [f64; 2] = [1e-4, 1e6];

/// Tolerance of the conservative advancement behind [`dense_clearance`]:
/// the true minimum along the motion is at least the reported one `m` minus
/// `max(ADVANCEMENT_TOLERANCE, ADVANCEMENT_RELATIVE·(m − margin))`.
pub(crate) const ADVANCEMENT_TOLERANCE: f64 = 1e-4;
/// Relative part of that tolerance, above the margin: a clearance 35 mm above
/// it is certified to 1.75 mm, one at the margin to 0.1 mm. It cut the poses
/// of a motion whose clearance falls steadily from 5000 to a few dozen.
pub(crate) const ADVANCEMENT_RELATIVE: f64 = 0.05;

/// Evenly spaced poses [`dense_clearance`] checks besides the advancement.
const DENSE_POSES: usize = 101;

/// The smallest clearance along the rest-to-rest cubic `q0 → q1`, checked
/// densely as SPEC §3 asks: at 101 evenly spaced poses, and between them by
/// conservative advancement (which cannot step over a thin obstacle), so the
/// true minimum is at most [`ADVANCEMENT_TOLERANCE`] below the reported one
/// near the `margin` (and a few per cent of the distance to it further away).
/// (A micrometre advancement tolerance would need thousands of poses next to
/// a binding contact.) The reported value is a true clearance at pose `s`.
pub(crate) fn dense_clearance(
    model: &Model,
    data: &mut Data,
    scene: &Scene,
    q0: &[f64],
    q1: &[f64],
    margin: f64,
) -> Result<crate::collision::MotionClearance> {
    let mut along = motion_clearance(
        model,
        data,
        scene,
        q0,
        q1,
        MotionProfile::Cubic,
        &MotionOptions {
            tolerance: ADVANCEMENT_TOLERANCE,
            relative_tolerance: ADVANCEMENT_RELATIVE,
            level: margin,
            ..MotionOptions::default()
        },
    )?;
    let n = model.dof();
    let mut q = vec![0.0; n];
    for j in 0..DENSE_POSES {
        let s = j as f64 / (DENSE_POSES - 1) as f64;
        let h = blend(s).0;
        for k in 0..n {
            q[k] = q0[k] + (q1[k] - q0[k]) * h;
        }
        if let Some(c) = crate::collision::min_clearance(model, data, scene, &q, f64::NEG_INFINITY)?
        {
            if c.distance < along.distance {
                along.distance = c.distance;
                along.s = s;
                along.pair = Some(c);
            }
        }
    }
    Ok(along)
}

/// Settings of one adjacent-configuration solve.
#[derive(Debug, Clone, PartialEq)]
pub struct AdjacentSettings {
    /// Weights `A, B, C ≥ 0` of the objective `A·t² + B‖q_f − q‖² + C Σ‖Δp_i‖²`.
    pub weights: [f64; 3],
    /// Torque samples `N_s ≥ 2` along the cubic.
    pub torque_samples: usize,
    /// Clearance margin `δ ≥ 0` (m).
    pub margin: f64,
    /// The obstacles' smallest characteristic dimension `r_min` (m).
    pub r_min: f64,
    /// Part–obstacle pairs whose clearance at the start of the step exceeds
    /// this (m) are left out of the NLP; the dense check still covers them.
    pub activation_distance: f64,
    /// Extra solves allowed when the dense check finds a dip between samples.
    pub extra_rounds: usize,
    /// Settings of the SQP solver.
    pub sqp: SqpSettings,
}

impl Default for AdjacentSettings {
    fn default() -> Self {
        AdjacentSettings {
            weights: [1.0, 1.0, 1.0],
            torque_samples: 21,
            margin: 0.0,
            r_min: 0.16,
            activation_distance: 0.25,
            extra_rounds: 3,
            sqp: SqpSettings {
                max_iterations: 100,
                tol_stationarity: 1e-6,
                tol_feasibility: 1e-8,
                tol_complementarity: 1e-6,
                ..SqpSettings::default()
            },
        }
    }
}

impl AdjacentSettings {
    /// Checks every field, naming the bad one.
    pub fn validate(&self) -> Result<()> {
        check_finite("weights", &self.weights)?;
        if self.weights.iter().any(|w| *w < 0.0) {
            return Err(Error::invalid("weights", "must be >= 0"));
        }
        if self.torque_samples < 2 {
            return Err(Error::invalid(
                "torque_samples",
                format!("must be >= 2, got {}", self.torque_samples),
            ));
        }
        if !(self.margin.is_finite() && self.margin >= 0.0) {
            return Err(Error::invalid(
                "margin",
                format!("must be finite and >= 0, got {}", self.margin),
            ));
        }
        if !(self.r_min.is_finite() && self.r_min > 0.0) {
            return Err(Error::invalid(
                "r_min",
                format!("must be finite and > 0, got {}", self.r_min),
            ));
        }
        if self.activation_distance.is_nan() || self.activation_distance < 0.0 {
            return Err(Error::invalid("activation_distance", "must be >= 0"));
        }
        self.sqp.validate()
    }
}

/// What one step needs that does not change from step to step: the robot,
/// the obstacles, the tracked and significant points.
#[derive(Debug, Clone)]
pub struct StepContext<'a> {
    /// The robot.
    pub model: &'a Model,
    /// The obstacles (`None` for a free workspace).
    pub scene: Option<&'a Scene>,
    /// The tracked point: body and position in the body frame.
    pub tracked: (usize, Vector3<f64>),
    /// The significant points of condition 2, with their names.
    pub significant: Vec<(String, usize, Vector3<f64>)>,
    /// Settings.
    pub settings: AdjacentSettings,
}

impl<'a> StepContext<'a> {
    /// The context for `model`'s tracked and significant points.
    pub fn new(
        model: &'a Model,
        scene: Option<&'a Scene>,
        settings: AdjacentSettings,
    ) -> Result<Self> {
        settings.validate()?;
        let tracked_name = model
            .tracked_point
            .as_deref()
            .ok_or_else(|| Error::invalid("robot.tracked", "the robot names no tracked point"))?;
        let tracked = model.point(tracked_name)?;
        let significant = model
            .significant_points
            .iter()
            .map(|name| model.point(name).map(|p| (name.clone(), p.body, p.at)))
            .collect::<Result<Vec<_>>>()?;
        if let Some(scene) = scene {
            if scene.dof() != model.dof() {
                return Err(Error::invalid("scene", "was built for another robot"));
            }
        }
        Ok(StepContext {
            model,
            scene,
            tracked: (tracked.body, tracked.at),
            significant,
            settings,
        })
    }

    /// The tracked point's position at `q`.
    pub fn tracked_position(&self, data: &mut Data, q: &[f64]) -> Result<Vector3<f64>> {
        forward_kinematics(self.model, data, q)?;
        Ok(point_position(data, self.tracked.0, &self.tracked.1))
    }
}

/// A torque row of the NLP: sample, joint, upper (true) or lower bound.
#[derive(Debug, Clone, Copy, PartialEq)]
struct TorqueRow {
    sample: usize,
    joint: usize,
    upper: bool,
    limit: f64,
    scale: f64,
}

impl TorqueRow {
    /// Every finite torque limit at every sample.
    fn all(model: &Model, samples: usize) -> Vec<TorqueRow> {
        let mut rows = Vec::new();
        for sample in 0..samples {
            for (joint, j) in model.joints.iter().enumerate() {
                let [lo, hi] = j.torque_limits;
                let scale = [lo.abs(), hi.abs()]
                    .into_iter()
                    .filter(|v| v.is_finite())
                    .fold(0.0, f64::max)
                    .max(1e-3);
                if hi.is_finite() {
                    rows.push(TorqueRow {
                        sample,
                        joint,
                        upper: true,
                        limit: hi,
                        scale,
                    });
                }
                if lo.is_finite() {
                    rows.push(TorqueRow {
                        sample,
                        joint,
                        upper: false,
                        limit: lo,
                        scale,
                    });
                }
            }
        }
        rows
    }

    /// How much of the limit the torques `a·u + g` use (1 = saturated).
    fn ratio(&self, samples: &TorqueSamples, u: f64) -> f64 {
        let i = self.sample * samples.dof + self.joint;
        let tau = samples.inertial[i] * u + samples.gravity[i];
        tau / self.limit
    }
}

/// Torque rows using at least this share of their limit at the start (or
/// violated at a result) enter the NLP; the others cannot bind nearby, and
/// the final check of every sample catches any that would. (0.3 before: the
/// PUMA's gravity-loaded shoulder then brought every sample into the NLP,
/// each costing n + 2 tangent RNEA passes per derivative; 0.6 gave the same
/// results on the benchmark steps in ~30 % less time.)
const TORQUE_ROW_ACTIVATION: f64 = 0.6;

/// Clearance rows (pose, pair) whose clearance at the start guess exceeds the
/// margin by more than this (m) are left out of the NLP: a step moves every
/// significant point by at most `r_min/2`, so such a row is far from binding.
const CLEARANCE_ROW_ACTIVATION: f64 = 0.1;
/// A left-out clearance row comes back (and the NLP is solved again from the
/// result) when its clearance at a result is within this of the margin, so
/// an accepted result satisfies every left-out row with room to spare: a KKT
/// point of the NLP with the rows is then a KKT point of the NLP without them.
const CLEARANCE_ROW_RECHECK: f64 = 0.02;
/// Times left-out clearance rows may be brought back before all come back.
const CLEARANCE_ROW_ROUNDS: usize = 2;

/// Walks the clearance rows `(s, part, obstacle)` along the cubic
/// `q_from → q`, placing the robot (into `data`, pose in `pose`) once per
/// run of rows at the same `s`, and hands each row's index, `h(s)`, the
/// placed robot and its pair clearance to `visit`.
fn for_each_clearance_row(
    model: &Model,
    scene: &Scene,
    data: &mut Data,
    pose: &mut [f64],
    q_from: &[f64],
    q: &[f64],
    rows: &[(f64, usize, usize)],
    mut visit: impl FnMut(usize, f64, &Data, PairClearance) -> Result<()>,
) -> Result<()> {
    let mut last_s = f64::NAN;
    let mut h = 0.0;
    for (r, &(s, part, obstacle)) in rows.iter().enumerate() {
        if s != last_s {
            h = blend(s).0;
            for k in 0..q.len() {
                pose[k] = q_from[k] + (q[k] - q_from[k]) * h;
            }
            forward_kinematics(model, data, pose)?;
            last_s = s;
        }
        visit(r, h, data, pair_clearance(scene, data, part, obstacle))?;
    }
    Ok(())
}

/// The clearance of each `(s, part, obstacle)` row along the cubic `q_from → q`.
fn row_clearances(
    model: &Model,
    scene: &Scene,
    data: &mut Data,
    q_from: &[f64],
    q: &[f64],
    rows: &[(f64, usize, usize)],
) -> Result<Vec<f64>> {
    let mut pose = vec![0.0; q.len()];
    let mut out = Vec::with_capacity(rows.len());
    for_each_clearance_row(
        model,
        scene,
        data,
        &mut pose,
        q_from,
        q,
        rows,
        |_, _, _, c| {
            out.push(c.distance);
            Ok(())
        },
    )?;
    Ok(out)
}

/// Values and derivatives at the last evaluated point.
struct Evaluation {
    data: Data,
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
    q_s: Vec<f64>,
    qd_s: Vec<f64>,
    qdd_s: Vec<f64>,
    zero: Vec<f64>,
    dq: Vec<f64>,
    dqd: Vec<f64>,
    dqdd: Vec<f64>,
    column: Vec<f64>,
}

struct AdjacentProblem<'c, 'a> {
    ctx: &'c StepContext<'a>,
    q_from: &'c [f64],
    q_goal: &'c [f64],
    target: Vector3<f64>,
    significant_from: Vec<Vector3<f64>>,
    torque_rows: Vec<TorqueRow>,
    /// The samples that some torque row refers to, ascending.
    torque_sample_set: Vec<usize>,
    /// (pose s, part, obstacle) of every clearance row.
    clearance_rows: Vec<(f64, usize, usize)>,
    /// The last variable is `u / u_scale` (≈ 1), so that the QPs see
    /// all variables at one scale.
    u_scale: f64,
    eval: RefCell<Evaluation>,
}

impl<'c, 'a> AdjacentProblem<'c, 'a> {
    fn new(
        ctx: &'c StepContext<'a>,
        q_from: &'c [f64],
        q_goal: &'c [f64],
        target: Vector3<f64>,
        significant_from: Vec<Vector3<f64>>,
        torque_rows: Vec<TorqueRow>,
        clearance_rows: Vec<(f64, usize, usize)>,
        u_scale: f64,
    ) -> Self {
        let model = ctx.model;
        let n = model.dof();
        let ns = ctx.settings.torque_samples;
        let m = ctx.significant.len();
        let rows = clearance_rows.len();
        let eval = Evaluation {
            data: Data::new(model),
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
            q_s: vec![0.0; n],
            qd_s: vec![0.0; n],
            qdd_s: vec![0.0; n],
            zero: vec![0.0; n],
            dq: vec![0.0; n],
            dqd: vec![0.0; n],
            dqdd: vec![0.0; n],
            column: vec![0.0; n],
        };
        let mut torque_sample_set: Vec<usize> = torque_rows.iter().map(|r| r.sample).collect();
        torque_sample_set.sort_unstable();
        torque_sample_set.dedup();
        AdjacentProblem {
            ctx,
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
        for (i, (_, body, at)) in self.ctx.significant.iter().enumerate() {
            e.significant[i] = point_position(&e.data, *body, at);
        }
        let ns = self.ctx.settings.torque_samples;
        let e = &mut *e;
        // Only the samples some torque row looks at.
        for &j in &self.torque_sample_set {
            self.sample(e, q, u, j as f64 / (ns - 1) as f64);
            rnea(
                model,
                &mut e.data,
                &e.q_s,
                &e.qd_s,
                &e.qdd_s,
                &mut e.tau[j * n..(j + 1) * n],
            )?;
        }
        if let Some(scene) = self.ctx.scene {
            let clearance = &mut e.clearance;
            for_each_clearance_row(
                model,
                scene,
                &mut e.data,
                &mut e.q_s,
                self.q_from,
                q,
                &self.clearance_rows,
                |r, _, _, c| {
                    clearance[r] = c.distance;
                    Ok(())
                },
            )?;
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
        let model = self.ctx.model;
        let n = self.n();
        let (q, u) = (&x[..n], x[n] * self.u_scale);
        let e = &mut *e;
        forward_kinematics(model, &mut e.data, q)?;
        let tracked = e.tracked;
        point_jacobian(
            model,
            &e.data,
            self.ctx.tracked.0,
            &tracked,
            &mut e.tracked_jacobian,
        )?;
        for (i, (_, body, _)) in self.ctx.significant.iter().enumerate() {
            let p = e.significant[i];
            point_jacobian(model, &e.data, *body, &p, &mut e.significant_jacobians[i])?;
        }
        let ns = self.ctx.settings.torque_samples;
        let root_u = u.sqrt();
        let mut tau = vec_scratch(&mut e.column);
        for &j in &self.torque_sample_set {
            let (h, h1, h2) = self.sample(e, q, u, j as f64 / (ns - 1) as f64);
            e.tangent.primal(
                model,
                &mut e.data,
                &e.q_s,
                &e.qd_s,
                &e.qdd_s,
                &model.gravity,
                &mut tau,
            )?;
            // ∂τ/∂u: τ = a·u + g with a the unit-time inertial torque: a = (τ − g)/u,
            // obtained exactly as the tangent along (δq̇, δq̈) = (q̇/(2u), q̈/u).
            for k in 0..n {
                e.dqd[k] = e.qd_s[k] / (2.0 * u);
                e.dqdd[k] = e.qdd_s[k] / u;
            }
            let mut du = std::mem::take(&mut e.dq);
            e.tangent
                .directional(&e.data, &e.zero, &e.dqd, &e.dqdd, &mut du)?;
            for (d, v) in e.dtau_du[j * n..(j + 1) * n].iter_mut().zip(&du) {
                *d = v * self.u_scale;
            }
            e.dq = du;
            for l in 0..n {
                e.dq.fill(0.0);
                e.dqd.fill(0.0);
                e.dqdd.fill(0.0);
                e.dq[l] = h;
                e.dqd[l] = h1 * root_u;
                e.dqdd[l] = h2 * u;
                let mut col = std::mem::take(&mut e.qd_s);
                // The primal's q̇ was copied into the tangent, so the buffer can be reused.
                e.tangent
                    .directional(&e.data, &e.dq, &e.dqd, &e.dqdd, &mut col)?;
                for k in 0..n {
                    e.dtau_dq[(j * n + k) * n + l] = col[k];
                }
                e.qd_s = col;
            }
        }
        e.column = tau;
        if let Some(scene) = self.ctx.scene {
            let gradient = &mut e.clearance_gradient;
            for_each_clearance_row(
                model,
                scene,
                &mut e.data,
                &mut e.q_s,
                self.q_from,
                q,
                &self.clearance_rows,
                |r, h, data, c| {
                    // Through the scene: a self-collision pair's distance
                    // does not change with the joints before both parts.
                    for l in 0..n {
                        gradient[(r, l)] = pair_gradient_entry(scene, data, &c, l) * h;
                    }
                    Ok(())
                },
            )?;
        }
        e.x_derivatives.copy_from_slice(x);
        Ok(())
    }

    /// A readable name of inequality `i` (for failure reports).
    fn describe_inequality(&self, i: usize) -> String {
        let m = self.ctx.significant.len();
        let ns = self.ctx.settings.torque_samples;
        if i < m {
            return format!("condition 2 at point '{}'", self.ctx.significant[i].0);
        }
        let i = i - m;
        if i < self.torque_rows.len() {
            let r = self.torque_rows[i];
            return format!(
                "{} torque limit of joint '{}' at s = {:.2}",
                if r.upper { "upper" } else { "lower" },
                self.ctx.model.joints[r.joint].name,
                r.sample as f64 / (ns - 1) as f64
            );
        }
        let (s, part, obstacle) = self.clearance_rows[i - self.torque_rows.len()];
        let name = self
            .ctx
            .scene
            .map_or(String::new(), |sc| sc.parts()[part].name.clone());
        format!("clearance of '{name}' to obstacle {obstacle} at s = {s:.2}")
    }
}

fn vec_scratch(buffer: &mut Vec<f64>) -> Vec<f64> {
    std::mem::take(buffer)
}

impl Problem for AdjacentProblem<'_, '_> {
    fn num_variables(&self) -> usize {
        self.n() + 1
    }

    fn num_equalities(&self) -> usize {
        3
    }

    fn num_inequalities(&self) -> usize {
        self.ctx.significant.len() + self.torque_rows.len() + self.clearance_rows.len()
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
        let m = self.ctx.significant.len();
        let budget = self.half_r().powi(2);
        for i in 0..m {
            c[i] = 1.0 - (e.significant[i] - self.significant_from[i]).norm_squared() / budget;
        }
        for (r, row) in self.torque_rows.iter().enumerate() {
            let tau = e.tau[row.sample * n + row.joint];
            c[m + r] = if row.upper {
                row.limit - tau
            } else {
                tau - row.limit
            } / row.scale;
        }
        let base = m + self.torque_rows.len();
        let margin = self.ctx.settings.margin;
        for (r, d) in e.clearance.iter().enumerate() {
            c[base + r] = d - margin;
        }
        Ok(())
    }

    fn inequality_jacobian(&self, x: &[f64], jac: &mut DMatrix<f64>) -> Result<()> {
        self.derivatives(x)?;
        let e = self.eval.borrow();
        let n = self.n();
        let m = self.ctx.significant.len();
        let budget = self.half_r().powi(2);
        for i in 0..m {
            let d = (e.significant[i] - self.significant_from[i]) * (-2.0 / budget);
            let row = e.significant_jacobians[i].transpose() * d;
            for k in 0..n {
                jac[(i, k)] = row[k];
            }
            jac[(i, n)] = 0.0;
        }
        for (r, row) in self.torque_rows.iter().enumerate() {
            let sign = if row.upper { -1.0 } else { 1.0 } / row.scale;
            let base = (row.sample * n + row.joint) * n;
            for l in 0..n {
                jac[(m + r, l)] = sign * e.dtau_dq[base + l];
            }
            jac[(m + r, n)] = sign * e.dtau_du[row.sample * n + row.joint];
        }
        let base = m + self.torque_rows.len();
        for r in 0..self.clearance_rows.len() {
            for l in 0..n {
                jac[(base + r, l)] = e.clearance_gradient[(r, l)];
            }
            jac[(base + r, n)] = 0.0;
        }
        Ok(())
    }
}

/// The damped-least-squares start: a few Newton steps of the tracked point
/// towards the target, inside the joint limits.
fn damped_least_squares_start(
    ctx: &StepContext<'_>,
    data: &mut Data,
    q_from: &[f64],
    target: &Vector3<f64>,
) -> Result<Vec<f64>> {
    let model = ctx.model;
    let n = model.dof();
    let mut q = q_from.to_vec();
    let mut jac = Matrix3xX::zeros(n);
    let lambda2 = 1e-4;
    for _ in 0..20 {
        let p = ctx.tracked_position(data, &q)?;
        let err = target - p;
        if err.norm() < 1e-12 {
            break;
        }
        point_jacobian(model, data, ctx.tracked.0, &p, &mut jac)?;
        let jjt: Matrix3<f64> = &jac * jac.transpose() + Matrix3::identity() * lambda2;
        let Some(inv) = jjt.try_inverse() else { break };
        let dq = jac.transpose() * (inv * err);
        for (k, joint) in model.joints.iter().enumerate() {
            q[k] = (q[k] + dq[k]).clamp(joint.limits[0], joint.limits[1]);
        }
    }
    Ok(q)
}

/// The closed-form `u*` of the cubic `q_from → q`, for the starting point.
fn closed_form_u(
    model: &Model,
    data: &mut Data,
    samples: &mut TorqueSamples,
    q_from: &[f64],
    q: &[f64],
) -> Result<f64> {
    samples.compute(model, data, q_from, q)?;
    Ok(match minimum_time(model, samples) {
        Ok(t) if t.u.is_finite() => t.u.clamp(U_BOUNDS[0], U_BOUNDS[1]),
        _ => 100.0,
    })
}

/// Solves one adjacent-configuration attempt from `q_from` towards the
/// workspace point `target`, verifies the result as SPEC §3 says, and
/// re-solves (at most `extra_rounds` times) with a clearance constraint
/// added where the dense check finds a dip between samples.
pub fn solve_adjacent(
    ctx: &StepContext<'_>,
    q_from: &[f64],
    target: &Vector3<f64>,
    q_goal: &[f64],
) -> Result<StepResult> {
    let started = Instant::now();
    let model = ctx.model;
    let n = model.dof();
    model.check_configuration("q_from", q_from)?;
    model.check_configuration("q_goal", q_goal)?;
    check_finite("target", target.as_slice())?;
    let settings = &ctx.settings;
    let mut data = Data::new(model);
    let mut samples = TorqueSamples::new(settings.torque_samples, n)?;

    forward_kinematics(model, &mut data, q_from)?;
    let significant_from: Vec<Vector3<f64>> = ctx
        .significant
        .iter()
        .map(|(_, body, at)| point_position(&data, *body, at))
        .collect();

    // Clearance rows: every nearby pair at every sample pose s_j > 0.
    let ns = settings.torque_samples;
    let mut pairs = Vec::new();
    if let Some(scene) = ctx.scene {
        // Every pair, obstacle and self-collision alike.
        for k in 0..scene.pair_count() {
            let (part, obstacle) = scene.pair(k);
            if pair_clearance(scene, &data, part, obstacle).distance < settings.activation_distance
            {
                pairs.push((part, obstacle));
            }
        }
    }
    let mut poses: Vec<f64> = (1..ns).map(|j| j as f64 / (ns - 1) as f64).collect();

    let q0 = damped_least_squares_start(ctx, &mut data, q_from, target)?;
    let u0 = closed_form_u(model, &mut data, &mut samples, q_from, &q0)?;
    let every_torque_row = TorqueRow::all(model, ns);
    let mut torque_rows: Vec<TorqueRow> = every_torque_row
        .iter()
        .copied()
        .filter(|r| r.ratio(&samples, u0) >= TORQUE_ROW_ACTIVATION)
        .collect();
    let mut x: Vec<f64> = q0.iter().copied().chain([1.0]).collect();
    let sqp = Sqp::new(settings.sqp.clone())?;
    let every_row = |poses: &[f64], pairs: &[(usize, usize)]| -> Vec<(f64, usize, usize)> {
        poses
            .iter()
            .flat_map(|&s| pairs.iter().map(move |&(p, o)| (s, p, o)))
            .collect()
    };
    // Clearance rows far above the margin along the start guess's motion.
    let mut left_out: Vec<(f64, usize, usize)> = Vec::new();
    if let Some(scene) = ctx.scene {
        let rows = every_row(&poses, &pairs);
        let d = row_clearances(model, scene, &mut data, q_from, &q0, &rows)?;
        left_out = rows
            .into_iter()
            .zip(d)
            .filter(|(_, d)| *d > settings.margin + CLEARANCE_ROW_ACTIVATION)
            .map(|(r, _)| r)
            .collect();
    }
    let mut row_rounds = 0;
    let mut iterations = 0;
    let mut rounds = 0;
    loop {
        let rows: Vec<(f64, usize, usize)> = every_row(&poses, &pairs)
            .into_iter()
            .filter(|r| !left_out.contains(r))
            .collect();
        let problem = AdjacentProblem::new(
            ctx,
            q_from,
            q_goal,
            *target,
            significant_from.clone(),
            torque_rows.clone(),
            rows,
            u0,
        );
        let mut result = sqp.solve(&problem, &x)?;
        iterations += result.iterations;
        if !result.status.is_converged() && rounds == 0 {
            // A second start before declaring the step infeasible: the
            // configuration the step starts from, which satisfies every
            // constraint but the target.
            let from_start: Vec<f64> = q_from.iter().copied().chain([1.0]).collect();
            let retry = sqp.solve(&problem, &from_start)?;
            iterations += retry.iterations;
            if retry.status.is_converged() || retry.max_violation < result.max_violation {
                result = retry;
            }
        }
        x = result.x.clone();
        let q = &x[..n];
        let mut outcome = StepResult {
            converged: false,
            q: q.to_vec(),
            time: f64::NAN,
            objective: result.objective,
            iterations,
            seconds: 0.0,
            status: String::new(),
            torque_ratio: f64::NAN,
            clearance: f64::INFINITY,
        };
        let finish = |mut o: StepResult, status: String| {
            o.status = status;
            o.seconds = started.elapsed().as_secs_f64();
            Ok(o)
        };
        if !result.status.is_converged() {
            let why = match &result.status {
                SqpStatus::LocallyInfeasible { worst } => {
                    let list: Vec<String> = worst
                        .iter()
                        .take(3)
                        .map(|(c, v)| {
                            let name = match c {
                                ConstraintRef::Equality(i) => {
                                    format!("tracked point on target ({})", ["x", "y", "z"][*i])
                                }
                                ConstraintRef::Inequality(i) => problem.describe_inequality(*i),
                                ConstraintRef::LowerBound(i) | ConstraintRef::UpperBound(i)
                                    if *i == n =>
                                {
                                    "motion time bounds".to_string()
                                }
                                ConstraintRef::LowerBound(i) | ConstraintRef::UpperBound(i) => {
                                    format!("limit of joint '{}'", model.joints[*i].name)
                                }
                            };
                            format!("{name} violated by {v:.3e}")
                        })
                        .collect();
                    format!("locally infeasible: {}", list.join("; "))
                }
                other => format!("solver stopped: {other:?}"),
            };
            return finish(outcome, why);
        }

        // Clearance rows left out that come near the margin at the result:
        // bring back those that are no longer far, solve again.
        if let (Some(scene), false) = (ctx.scene, left_out.is_empty()) {
            let d = row_clearances(model, scene, &mut data, q_from, q, &left_out)?;
            if d.iter()
                .any(|d| *d < settings.margin + CLEARANCE_ROW_RECHECK)
            {
                if row_rounds < CLEARANCE_ROW_ROUNDS {
                    left_out = left_out
                        .iter()
                        .zip(d)
                        .filter(|(_, d)| *d > settings.margin + CLEARANCE_ROW_ACTIVATION)
                        .map(|(r, _)| *r)
                        .collect();
                } else {
                    left_out.clear();
                }
                row_rounds += 1;
                continue;
            }
        }

        // Torque rows left out of the NLP that the result violates: add them, solve again.
        samples.compute(model, &mut data, q_from, q)?;
        let violated: Vec<TorqueRow> = every_torque_row
            .iter()
            .copied()
            .filter(|r| {
                !torque_rows.contains(r)
                    && r.ratio(&samples, x[n] * u0) > 1.0 + TORQUE_RELATIVE_TOLERANCE
            })
            .collect();
        if !violated.is_empty() && rounds < settings.extra_rounds {
            rounds += 1;
            let more: Vec<TorqueRow> = every_torque_row
                .iter()
                .copied()
                .filter(|r| {
                    !torque_rows.contains(r)
                        && r.ratio(&samples, x[n] * u0) >= TORQUE_ROW_ACTIVATION
                })
                .collect();
            torque_rows.extend(more);
            continue;
        }

        // ── Verification (SPEC §3) ──
        let p = ctx.tracked_position(&mut data, q)?;
        let miss = (p - target).norm();
        if miss > POINT_TOLERANCE {
            return finish(
                outcome,
                format!("verification: tracked point misses the target by {miss:.3e} m"),
            );
        }
        for ((name, body, at), p0) in ctx.significant.iter().zip(&significant_from) {
            let moved = (point_position(&data, *body, at) - p0).norm();
            if moved > 0.5 * settings.r_min + POINT_TOLERANCE {
                return finish(
                    outcome,
                    format!("verification: condition 2 at '{name}': moved {moved:.4} m > r_min/2"),
                );
            }
        }
        if let Err(e) = model.check_within_limits("q", q, 1e-9) {
            return finish(outcome, format!("verification: {e}"));
        }
        samples.compute(model, &mut data, q_from, q)?;
        let t = match minimum_time(model, &samples) {
            Ok(t) => t,
            Err(e) => return finish(outcome, format!("verification: {e}")),
        };
        outcome.time = t.time;
        // The closed-form time saturates the binding torque exactly; check the rest.
        let torque_ok = (0..ns).all(|j| {
            let u = t.u;
            model.joints.iter().enumerate().all(|(k, joint)| {
                let tau = samples.inertial[j * n + k] * u + samples.gravity[j * n + k];
                let [lo, hi] = joint.torque_limits;
                tau <= hi + TORQUE_RELATIVE_TOLERANCE * hi.abs()
                    && tau >= lo - TORQUE_RELATIVE_TOLERANCE * lo.abs()
            })
        });
        if !torque_ok {
            return finish(
                outcome,
                "verification: torque limits exceeded at a sample".into(),
            );
        }
        outcome.torque_ratio =
            torque_ratio(model, &mut data, q_from, q, t.time, 10 * (ns - 1) + 1)?;
        let objective = settings.weights[0] * t.time * t.time;
        outcome.objective = result.objective - settings.weights[0] / (x[n] * u0) + objective;
        if let Some(scene) = ctx.scene {
            let along = dense_clearance(model, &mut data, scene, q_from, q, settings.margin)?;
            outcome.clearance = along.distance;
            if along.distance < settings.margin - CLEARANCE_TOLERANCE {
                if rounds < settings.extra_rounds {
                    // A dip between the sample poses: constrain that pose too and solve again.
                    rounds += 1;
                    poses.push(along.s);
                    if let Some(pc) = along.pair {
                        if !pairs.contains(&(pc.part, pc.obstacle)) {
                            pairs.push((pc.part, pc.obstacle));
                        }
                    }
                    continue;
                }
                return finish(
                    outcome,
                    format!("verification: clearance {:.4} m below the margin at s = {:.3} after {rounds} extra rounds", along.distance, along.s),
                );
            }
        }
        outcome.converged = true;
        return finish(outcome, "converged".into());
    }
}
