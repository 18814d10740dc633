//! The minimum-time trajectory optimisation of the fastest trajectory: a
//! clamped cubic B-spline in joint space run at a uniform speed, its free
//! control points and its duration the variables.
//!
//! The trajectory is `q(t) = c(σ(t/T))` with `c` the B-spline of
//! [`BSplinePath`] (its first and last control points fixed at the start
//! and the goal) and `σ` the blend of [`blend_law`], which starts and
//! ends at rest, so the motion does whatever the curve's end tangents are.
//! With `u = 1/T²` and `ċ = c'σ'`, `c̈ = c''σ'² + c'σ''` (derivatives of
//! the unit-time motion), `q̇ = ċ·√u` and `q̈ = c̈·u`, and the NLP over
//! `x = (P_1 … P_{K−2}, w)`, `u = u₀·w`, is
//!
//! ```text
//! minimise    T/T₀ + ε Σ_i ‖P_{i+1} − 2P_i + P_{i−1}‖² = 1/√w + ε·R(P)
//! subject to  τ_lo ≤ RNEA(c, ċ√u, c̈ u) ≤ τ_hi      at every sample τ_j = j/(N − 1)
//!             u·ċ_k² ≤ q̇_max,k²                    joints with a speed limit
//!             d(part, obstacle, c) ≥ δ             clearance rows
//!             q_lo ≤ P_i ≤ q_hi                    (convex hull: the whole curve)
//! ```
//!
//! Every derivative is exact: `∂τ/∂P` from the tangent RNEA (`∂τ/∂q`,
//! `∂τ/∂q̇`) and the mass matrix (`∂τ/∂q̈`) through the time-law-weighted
//! basis, `∂τ/∂u = ∂τ/∂q̇·ċ/(2√u) + M c̈`, and the clearance gradient
//! `n·J_p` through the weight of each control point. Rows are scaled to be
//! of order one (torques by their limit, speeds by theirs).
//!
//! The small smoothness term `ε·R` (default `ε = 1e-2`) gives the joints
//! whose torques barely matter (the wrist) a reason to stay still instead
//! of drifting along directions the time does not see: on the free scene
//! without it the wrist's peak speed was 54.7 rad/s, with it 5.0 rad/s, for
//! 0.1 % more time (0.2094 → 0.2096 s).
//!
//! Why the blend rather than a uniform speed with doubled end control
//! points: the curve's own end tangents then stay nonzero, so the
//! time-optimal parameterisation that retimes the optimised curve sees no
//! point where the path stands still (where its speed would be
//! unconstrained and its torques unbounded between grid points).

use super::trajectory::blend_law;
use crate::algorithm::{forward_kinematics, mass_matrix, rnea, rnea_partials, Data, RneaTangent};
use crate::collision::{pair_gradient_entry, PairStarts, Scene};
use crate::error::Result;
use crate::model::Model;
use crate::optim::Problem;
use crate::trajectory::{BSplinePath, Basis};
use nalgebra::DMatrix;
use std::cell::RefCell;

/// Bounds of the scaled speed variable `w = u/u₀`.
const W_BOUNDS: [f64; 2] = [1e-3, 1e3];

/// One torque or speed limit side: `(joint, +1 upper / −1 lower, scale)`.
#[derive(Debug, Clone, Copy)]
struct LimitRow {
    joint: usize,
    upper: bool,
    limit: f64,
    scale: f64,
}

/// A pose of the curve at which clearance rows are imposed.
#[derive(Debug, Clone)]
pub(crate) struct ClearancePose {
    /// The basis at the pose's curve parameter (only its positions are
    /// used).
    pub basis: Basis,
    /// The scene pairs constrained there.
    pub pairs: Vec<usize>,
}

/// Per-evaluation buffers.
struct Scratch {
    path: BSplinePath,
    data: Data,
    tangent: RneaTangent,
    dtau_dq: DMatrix<f64>,
    dtau_dqd: DMatrix<f64>,
    mass: DMatrix<f64>,
    /// Per clearance row, where its pair's GJK starts: the simplex of the
    /// row's last evaluation (the solver's iterates come at nearby poses).
    starts: PairStarts,
    /// One clearance row's gradient `∂d/∂q`.
    row_gradient: Vec<f64>,
    q: Vec<f64>,
    c1: Vec<f64>,
    c2: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    tau: Vec<f64>,
}

/// The NLP of the module docs.
pub(crate) struct MinimumTimeProblem<'a> {
    model: &'a Model,
    scene: Option<&'a Scene>,
    margin: f64,
    /// `u₀`: `u = u₀·w`.
    u_scale: f64,
    /// `ε` of the smoothness term.
    smoothness: f64,
    /// Control points `1 … K − 2` are variables.
    control_points: usize,
    torque_samples: Vec<Basis>,
    torque_rows: Vec<LimitRow>,
    speed_rows: Vec<LimitRow>,
    clearance_poses: Vec<ClearancePose>,
    scratch: RefCell<Scratch>,
    /// The values written alongside a Jacobian (which the solver asks for
    /// on its own).
    values: RefCell<Vec<f64>>,
}

impl<'a> MinimumTimeProblem<'a> {
    /// The problem for `initial` (whose fixed end control points are
    /// kept), timed at `u_scale` when `w = 1`, with torque and speed rows
    /// at `samples` evenly spaced parameters and clearance rows at
    /// `clearance_poses`.
    pub fn new(
        model: &'a Model,
        scene: Option<&'a Scene>,
        margin: f64,
        initial: &BSplinePath,
        u_scale: f64,
        smoothness: f64,
        samples: usize,
        clearance_poses: Vec<ClearancePose>,
    ) -> Self {
        let n = model.dof();
        let torque_samples = (0..samples)
            .map(|j| timed_basis(initial, j as f64 / (samples - 1) as f64))
            .collect();
        let mut torque_rows = Vec::new();
        let mut speed_rows = Vec::new();
        for (k, joint) in model.joints.iter().enumerate() {
            let [lo, hi] = joint.torque_limits;
            let scale = hi.abs().max(lo.abs());
            for (upper, limit) in [(true, hi), (false, lo)] {
                if limit.is_finite() {
                    torque_rows.push(LimitRow {
                        joint: k,
                        upper,
                        limit,
                        scale,
                    });
                }
            }
            let v = joint.velocity_limit;
            if v.is_finite() {
                speed_rows.push(LimitRow {
                    joint: k,
                    upper: true,
                    limit: v,
                    scale: v * v,
                });
            }
        }
        let scratch = Scratch {
            path: initial.clone(),
            data: Data::new(model),
            tangent: RneaTangent::new(model),
            dtau_dq: DMatrix::zeros(n, n),
            dtau_dqd: DMatrix::zeros(n, n),
            mass: DMatrix::zeros(n, n),
            starts: PairStarts::new(clearance_poses.iter().map(|p| p.pairs.len()).sum()),
            row_gradient: vec![0.0; n],
            q: vec![0.0; n],
            c1: vec![0.0; n],
            c2: vec![0.0; n],
            qd: vec![0.0; n],
            qdd: vec![0.0; n],
            tau: vec![0.0; n],
        };
        MinimumTimeProblem {
            model,
            scene,
            margin,
            u_scale,
            smoothness,
            control_points: initial.control_point_count(),
            torque_samples,
            torque_rows,
            speed_rows,
            clearance_poses,
            scratch: RefCell::new(scratch),
            values: RefCell::new(Vec::new()),
        }
    }

    /// The starting point `x₀` for `path` (`w = 1`).
    pub fn start(&self, path: &BSplinePath) -> Vec<f64> {
        let n = self.model.dof();
        let mut x = path.control_points()[n..(self.control_points - 1) * n].to_vec();
        x.push(1.0);
        x
    }

    /// The B-spline of `x` (its timing is the retimings' business).
    pub fn path(&self, x: &[f64]) -> BSplinePath {
        let mut path = self.scratch.borrow().path.clone();
        self.write_path(x, &mut path);
        path
    }

    /// The clearance poses (the caller adds to them between rounds).
    pub fn into_clearance_poses(self) -> Vec<ClearancePose> {
        self.clearance_poses
    }

    fn write_path(&self, x: &[f64], path: &mut BSplinePath) {
        let n = self.model.dof();
        let free = (self.control_points - 2) * n;
        path.control_points_mut()[n..n + free].copy_from_slice(&x[..free]);
    }

    /// The variable column of control point `p`'s joint 0, if `p` is free.
    fn column(&self, p: usize) -> Option<usize> {
        (p >= 1 && p + 1 < self.control_points).then(|| (p - 1) * self.model.dof())
    }

    /// Calls `visit((i, k), d)` with every second difference
    /// `d = P_{i+1,k} − 2P_{i,k} + P_{i−1,k}` of the control points of `x`.
    fn for_each_second_difference(&self, x: &[f64], mut visit: impl FnMut((usize, usize), f64)) {
        let n = self.model.dof();
        let scratch = self.scratch.borrow();
        let fixed = scratch.path.control_points();
        let point = |p: usize, k: usize| match self.column(p) {
            Some(col) => x[col + k],
            None => fixed[p * n + k],
        };
        for i in 1..self.control_points - 1 {
            for k in 0..n {
                visit(
                    (i, k),
                    point(i + 1, k) - 2.0 * point(i, k) + point(i - 1, k),
                );
            }
        }
    }

    fn rows_per_sample(&self) -> usize {
        self.torque_rows.len() + self.speed_rows.len()
    }

    fn clearance_row_count(&self) -> usize {
        self.clearance_poses.iter().map(|p| p.pairs.len()).sum()
    }

    /// Writes the inequality values, and their Jacobian when `jac` is given.
    fn evaluate(&self, x: &[f64], c: &mut [f64], mut jac: Option<&mut DMatrix<f64>>) -> Result<()> {
        let u = self.u_scale * x[x.len() - 1];
        let mut guard = self.scratch.borrow_mut();
        let s = &mut *guard;
        self.write_path(x, &mut s.path);
        if let Some(jac) = jac.as_deref_mut() {
            jac.fill(0.0);
        }
        let per_sample = self.rows_per_sample();
        for (j, basis) in self.torque_samples.iter().enumerate() {
            self.sample_rows(s, basis, u, j * per_sample, c, jac.as_deref_mut())?;
        }
        self.clearance_rows(s, self.torque_samples.len() * per_sample, c, jac)
    }

    /// The torque and speed rows of one sample (`basis`), from row `base`,
    /// at `u = 1/T²`, with their Jacobian rows when `jac` is given.
    fn sample_rows(
        &self,
        s: &mut Scratch,
        basis: &Basis,
        u: f64,
        base: usize,
        c: &mut [f64],
        mut jac: Option<&mut DMatrix<f64>>,
    ) -> Result<()> {
        let model = self.model;
        let n = model.dof();
        let w_col = self.num_variables() - 1;
        let su = u.sqrt();
        s.path.evaluate_with(basis, &mut s.q, &mut s.c1, &mut s.c2);
        for k in 0..n {
            s.qd[k] = s.c1[k] * su;
            s.qdd[k] = s.c2[k] * u;
        }
        if jac.is_some() {
            rnea_partials(
                model,
                &mut s.data,
                &mut s.tangent,
                &s.q,
                &s.qd,
                &s.qdd,
                &mut s.tau,
                &mut s.dtau_dq,
                &mut s.dtau_dqd,
            )?;
            mass_matrix(model, &mut s.data, &s.q, &mut s.mass)?;
        } else {
            rnea(model, &mut s.data, &s.q, &s.qd, &s.qdd, &mut s.tau)?;
        }
        for (r, row) in self.torque_rows.iter().enumerate() {
            let k = row.joint;
            let sign = if row.upper { -1.0 } else { 1.0 };
            c[base + r] = sign * (s.tau[k] - row.limit) / row.scale;
            let Some(jac) = jac.as_deref_mut() else {
                continue;
            };
            let factor = sign / row.scale;
            for (i, p) in (basis.first..basis.first + 4).enumerate() {
                let Some(col) = self.column(p) else { continue };
                let [w0, w1, w2] = [
                    basis.weights[0][i],
                    basis.weights[1][i] * su,
                    basis.weights[2][i] * u,
                ];
                for m in 0..n {
                    jac[(base + r, col + m)] = factor
                        * (s.dtau_dq[(k, m)] * w0 + s.dtau_dqd[(k, m)] * w1 + s.mass[(k, m)] * w2);
                }
            }
            let mut dtau_du = 0.0;
            for m in 0..n {
                dtau_du += s.dtau_dqd[(k, m)] * s.c1[m] / (2.0 * su) + s.mass[(k, m)] * s.c2[m];
            }
            jac[(base + r, w_col)] = factor * dtau_du * self.u_scale;
        }
        let base = base + self.torque_rows.len();
        for (r, row) in self.speed_rows.iter().enumerate() {
            let k = row.joint;
            let d = s.c1[k];
            c[base + r] = (row.scale - u * d * d) / row.scale;
            let Some(jac) = jac.as_deref_mut() else {
                continue;
            };
            for (i, p) in (basis.first..basis.first + 4).enumerate() {
                if let Some(col) = self.column(p) {
                    jac[(base + r, col + k)] = -2.0 * u * d * basis.weights[1][i] / row.scale;
                }
            }
            jac[(base + r, w_col)] = -self.u_scale * d * d / row.scale;
        }
        Ok(())
    }

    /// The clearance rows, from row `row` on, with their Jacobian rows
    /// when `jac` is given: at each pose only its constrained pairs are
    /// computed (forward kinematics once per pose), each from its row's
    /// last GJK simplex.
    fn clearance_rows(
        &self,
        s: &mut Scratch,
        mut row: usize,
        c: &mut [f64],
        mut jac: Option<&mut DMatrix<f64>>,
    ) -> Result<()> {
        let Some(scene) = self.scene else {
            return Ok(());
        };
        let n = self.model.dof();
        let first = row;
        for pose in &self.clearance_poses {
            s.path
                .evaluate_with(&pose.basis, &mut s.q, &mut s.c1, &mut s.c2);
            forward_kinematics(self.model, &mut s.data, &s.q)?;
            scene.check_poses(&s.data)?;
            for &pair in &pose.pairs {
                let (part, obstacle) = scene.pair(pair);
                let pc = s
                    .starts
                    .pair_clearance(scene, &s.data, row - first, part, obstacle);
                c[row] = pc.distance - self.margin;
                if let Some(jac) = jac.as_deref_mut() {
                    for (m, g) in s.row_gradient.iter_mut().enumerate() {
                        *g = pair_gradient_entry(scene, &s.data, &pc, m);
                    }
                    for (i, p) in (pose.basis.first..pose.basis.first + 4).enumerate() {
                        let Some(col) = self.column(p) else { continue };
                        let w0 = pose.basis.weights[0][i];
                        for m in 0..n {
                            jac[(row, col + m)] = s.row_gradient[m] * w0;
                        }
                    }
                }
                row += 1;
            }
        }
        Ok(())
    }
}

/// The basis of `path` at the unit time `tau`, its derivative weights
/// turned into those of the unit-time motion `c(σ(τ))`: `ċ = c'σ'`,
/// `c̈ = c''σ'² + c'σ''`.
pub(crate) fn timed_basis(path: &BSplinePath, tau: f64) -> Basis {
    let (sigma, d1, d2) = blend_law(tau);
    let mut basis = path.basis(sigma);
    for r in 0..4 {
        let (b1, b2) = (basis.weights[1][r], basis.weights[2][r]);
        basis.weights[1][r] = b1 * d1;
        basis.weights[2][r] = b2 * d1 * d1 + b1 * d2;
    }
    basis
}

impl Problem for MinimumTimeProblem<'_> {
    fn num_variables(&self) -> usize {
        (self.control_points - 2) * self.model.dof() + 1
    }

    fn num_inequalities(&self) -> usize {
        self.torque_samples.len() * self.rows_per_sample() + self.clearance_row_count()
    }

    fn jacobian_sparsity(&self) -> Option<Vec<Vec<usize>>> {
        let n = self.model.dof();
        let w_col = self.num_variables() - 1;
        let mut columns = vec![Vec::new(); self.num_variables()];
        let mut row = 0;
        let free_columns =
            |basis: &Basis| (basis.first..basis.first + 4).filter_map(|p| self.column(p));
        for basis in &self.torque_samples {
            for _ in &self.torque_rows {
                for col in free_columns(basis) {
                    for m in 0..n {
                        columns[col + m].push(row);
                    }
                }
                columns[w_col].push(row);
                row += 1;
            }
            for speed in &self.speed_rows {
                for col in free_columns(basis) {
                    columns[col + speed.joint].push(row);
                }
                columns[w_col].push(row);
                row += 1;
            }
        }
        for pose in &self.clearance_poses {
            for _ in &pose.pairs {
                for col in free_columns(&pose.basis) {
                    for m in 0..n {
                        columns[col + m].push(row);
                    }
                }
                row += 1;
            }
        }
        Some(columns)
    }

    fn bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
        let n = self.model.dof();
        let free = self.control_points - 2;
        for i in 0..free {
            for (k, joint) in self.model.joints.iter().enumerate() {
                lo[i * n + k] = joint.limits[0];
                hi[i * n + k] = joint.limits[1];
            }
        }
        lo[free * n] = W_BOUNDS[0];
        hi[free * n] = W_BOUNDS[1];
    }

    fn objective(&self, x: &[f64]) -> Result<f64> {
        let mut roughness = 0.0;
        self.for_each_second_difference(x, |_, d| roughness += d * d);
        Ok(1.0 / x[x.len() - 1].sqrt() + self.smoothness * roughness)
    }

    fn gradient(&self, x: &[f64], grad: &mut [f64]) -> Result<()> {
        grad.fill(0.0);
        let w = x[x.len() - 1];
        grad[x.len() - 1] = -0.5 / (w * w.sqrt());
        let eps = self.smoothness;
        self.for_each_second_difference(x, |(i, k), d| {
            // d = P_{i+1} − 2P_i + P_{i−1} (joint k); its square's gradient.
            for (p, weight) in [(i + 1, 1.0), (i, -2.0), (i - 1, 1.0)] {
                if let Some(col) = self.column(p) {
                    grad[col + k] += 2.0 * eps * weight * d;
                }
            }
        });
        Ok(())
    }

    fn inequalities(&self, x: &[f64], c: &mut [f64]) -> Result<()> {
        self.evaluate(x, c, None)
    }

    fn inequality_jacobian(&self, x: &[f64], jac: &mut DMatrix<f64>) -> Result<()> {
        let mut values = self.values.borrow_mut();
        values.resize(self.num_inequalities(), 0.0);
        self.evaluate(x, &mut values, Some(jac))
    }
}
