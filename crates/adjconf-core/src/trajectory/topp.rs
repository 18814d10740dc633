//! Time-optimal parameterisation of a given joint-space path under torque
//! limits (TOPP), by reachability analysis on a grid (the TOPP-RA method).
//!
//! Along a path `q(s)`, `s ∈ [0, S]`, with `ṡ² = x` and `s̈ = u`, inverse
//! dynamics is affine in `(u, x)`:
//!
//! ```text
//! τ(s) = a(s)·u + b(s)·x + g(s),   a = M q',   b = M q'' + C(q, q') q',
//! ```
//!
//! (`a = RNEA(q, 0, q') − g`, `b = RNEA(q, q', q'') − g`: three RNEAs per
//! grid point). On the grid `s_0 < … < s_N`, with `u` constant on each
//! interval, `x_{i+1} = x_i + 2 Δ_i u_i`, and the torque limits are imposed
//! at every grid point on `(u_i, x_i)` (collocation). A backward pass
//! computes each grid point's *controllable* interval `K_i` of `x` (those
//! from which the rest-to-rest end `x_N = 0` can still be reached); a
//! forward pass from `x_0 = 0` then takes the largest `u_i` that keeps
//! `x_{i+1}` in `K_{i+1}`. Each pass solves, per grid point, a linear
//! programme in the two variables `(u, x)`; here it is solved exactly by
//! eliminating `u` (Fourier–Motzkin over the constraint pairs), which needs
//! no LP solver and no tolerance. The result is the optimum of the
//! discretised problem; refining the grid approaches the continuous optimum
//! (tests compare both with published reference values).
//!
//! Between grid points the torques of the constant-`u` profile are not
//! constrained and can exceed the limits slightly (by ~1 % on 100 points);
//! [`time_optimal`] therefore re-samples the torques densely and, when a
//! limit is exceeded, tightens the limits by the excess and solves again.

use super::scaling::ratio_of;
use crate::algorithm::{rnea, rnea_split, rnea_with_gravity, Data};
use crate::cancel::Cancel;
use crate::error::{check_count, check_positive, Error, Result};
use crate::model::Model;
use nalgebra::Vector3;

/// A differentiable joint-space path `q(s)` for `s ∈ [0, length]`.
pub trait JointPath {
    /// Number of joints.
    fn dof(&self) -> usize;
    /// The parameter range is `[0, length]`.
    fn length(&self) -> f64;
    /// Writes `q(s)`, `q'(s)` and `q''(s)`.
    fn evaluate(&self, s: f64, q: &mut [f64], dq: &mut [f64], ddq: &mut [f64]);
}

/// The straight joint-space segment `q(s) = q₀ + s (q₁ − q₀)`, `s ∈ [0, 1]`.
#[derive(Debug, Clone, PartialEq)]
pub struct StraightPath {
    q0: Vec<f64>,
    q1: Vec<f64>,
}

impl StraightPath {
    /// The segment from `q0` to `q1` (checked against `model`).
    pub fn new(model: &Model, q0: &[f64], q1: &[f64]) -> Result<Self> {
        model.check_configuration("q_start", q0)?;
        model.check_configuration("q_end", q1)?;
        Ok(StraightPath {
            q0: q0.to_vec(),
            q1: q1.to_vec(),
        })
    }
}

impl JointPath for StraightPath {
    fn dof(&self) -> usize {
        self.q0.len()
    }
    fn length(&self) -> f64 {
        1.0
    }
    fn evaluate(&self, s: f64, q: &mut [f64], dq: &mut [f64], ddq: &mut [f64]) {
        for k in 0..self.q0.len() {
            let d = self.q1[k] - self.q0[k];
            q[k] = self.q0[k] + s * d;
            dq[k] = d;
            ddq[k] = 0.0;
        }
    }
}

/// Where the torque limits are imposed on the grid (toppra's two schemes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Discretisation {
    /// At each grid point `i` on `(u_i, x_i)` only: the torque just before
    /// grid point `i + 1`, where the path acceleration is still `u_i`, is not
    /// constrained (it can exceed the limits by a first-order amount when
    /// `u` switches there).
    Collocation,
    /// Also at `(u_i, x_{i+1})` with the dynamics of grid point `i + 1`, so
    /// both sides of every grid point hold the limits: the state at the end
    /// of interval `i` is `x_i + 2Δ_i u_i`, still linear in `(u_i, x_i)`.
    Interpolation,
}

/// Settings of [`time_optimal`].
#[derive(Debug, Clone, PartialEq)]
pub struct ToppSettings {
    /// Grid points `N + 1 ≥ 2`, evenly spaced in `s`.
    pub grid_points: usize,
    /// Where the limits are imposed (default: on both sides of every grid
    /// point).
    pub discretisation: Discretisation,
    /// Torque samples per grid interval of the dense re-check (0: none, the
    /// plain discretised optimum as TOPP-RA returns it).
    pub check_per_interval: usize,
    /// Re-solves with tightened limits allowed when the dense check finds
    /// a torque above its limit.
    pub max_tightenings: usize,
}

impl Default for ToppSettings {
    fn default() -> Self {
        ToppSettings {
            grid_points: 100,
            discretisation: Discretisation::Interpolation,
            check_per_interval: 10,
            max_tightenings: 5,
        }
    }
}

/// The time-optimal timing of a path: the path velocity at each grid point
/// and the constant path acceleration on each interval.
#[derive(Debug, Clone, PartialEq)]
pub struct PathTiming {
    /// Grid points `s_i`.
    pub s: Vec<f64>,
    /// `ṡ(s_i)`.
    pub sd: Vec<f64>,
    /// `s̈` on `[s_i, s_{i+1}]` (`N` values).
    pub sdd: Vec<f64>,
    /// Time at each grid point; the last is the duration.
    pub t: Vec<f64>,
    /// The largest `|τ_j| / τ_max,j` found by the dense re-check (NaN when
    /// it was switched off).
    pub torque_ratio: f64,
    /// Factor (≤ 1) the limits were tightened by to pass the re-check.
    pub limit_scale: f64,
}

impl PathTiming {
    /// Total duration (s).
    pub fn duration(&self) -> f64 {
        *self.t.last().unwrap_or(&0.0)
    }

    /// Path parameter, velocity and acceleration `(s, ṡ, s̈)` at time `t`
    /// (clamped to `[0, duration]`).
    pub fn at(&self, t: f64) -> (f64, f64, f64) {
        let t = t.clamp(0.0, self.duration());
        // The interval holding t (the last one for t = duration).
        let i = match self.t.partition_point(|&ti| ti <= t) {
            0 => 0,
            k => (k - 1).min(self.sdd.len().saturating_sub(1)),
        };
        if self.sdd.is_empty() {
            return (self.s[0], 0.0, 0.0);
        }
        let tau = t - self.t[i];
        let u = self.sdd[i];
        let s = (self.s[i] + self.sd[i] * tau + 0.5 * u * tau * tau).min(self.s[i + 1]);
        (s, (self.sd[i] + u * tau).max(0.0), u)
    }

    /// Joint position, velocity and acceleration at time `t` along `path`.
    pub fn state(
        &self,
        path: &dyn JointPath,
        t: f64,
        q: &mut [f64],
        qd: &mut [f64],
        qdd: &mut [f64],
    ) {
        let (s, sd, sdd) = self.at(t);
        path.evaluate(s, q, qd, qdd);
        for k in 0..q.len() {
            let (dq, ddq) = (qd[k], qdd[k]);
            qd[k] = dq * sd;
            qdd[k] = ddq * sd * sd + dq * sdd;
        }
    }
}

/// `τ = a u + b x + g` at one grid point.
struct Dynamics {
    a: Vec<f64>,
    b: Vec<f64>,
    g: Vec<f64>,
    /// The path tangent `q'(s)`: velocity limits bound `x = ṡ²`.
    dq: Vec<f64>,
}

/// One constraint `α u + β x ≤ γ` of a grid point's LP.
#[derive(Clone, Copy)]
struct Row {
    alpha: f64,
    beta: f64,
    gamma: f64,
}

/// Largest `x = ṡ²` considered: bounds the LPs of path points where no
/// torque depends on the path speed (a path standing still).
const X_MAX: f64 = 1e12;

/// Time-optimal rest-to-rest timing of `path` for `model`'s torque limits.
/// Errors name the first grid point where no admissible speed exists (a
/// torque limit below the static gravity torque, for instance).
pub fn time_optimal(
    model: &Model,
    data: &mut Data,
    path: &dyn JointPath,
    settings: &ToppSettings,
) -> Result<PathTiming> {
    time_optimal_cancellable(model, data, path, settings, &Cancel::new())
}

/// Most grid points of [`time_optimal`]: each holds its path dynamics and
/// an LP row set, and a finer grid changes the time by far less than its
/// discretisation error long before this.
pub const MAX_TOPP_GRID_POINTS: usize = 100_000;

/// Most dense torque checks per round of [`time_optimal`]
/// (`(grid_points − 1)·check_per_interval`): each is an inverse-dynamics
/// evaluation, and a round must stay well under a second.
pub const MAX_TOPP_DENSE_CHECKS: usize = 200_000;

/// Grid points between two polls of the cancellation flag (milliseconds).
const CANCEL_POLL_POINTS: usize = 1024;

/// [`time_optimal`] that stops with [`Error::Cancelled`] once `cancel` is
/// set: polled every 1024 grid points of the path dynamics and of each
/// reachability pass, and before each dense re-check (at most
/// [`MAX_TOPP_DENSE_CHECKS`] evaluations).
pub fn time_optimal_cancellable(
    model: &Model,
    data: &mut Data,
    path: &dyn JointPath,
    settings: &ToppSettings,
    cancel: &Cancel,
) -> Result<PathTiming> {
    check_count(
        "grid_points",
        settings.grid_points,
        2,
        MAX_TOPP_GRID_POINTS,
        "a finer grid holds more memory and time than it can improve the timing",
    )?;
    let checks = (settings.grid_points - 1).saturating_mul(settings.check_per_interval);
    if checks > MAX_TOPP_DENSE_CHECKS {
        return Err(Error::invalid(
            "check_per_interval",
            format!(
                "{} per interval over {} intervals is {checks} torque checks, more than {MAX_TOPP_DENSE_CHECKS} (each is an inverse-dynamics evaluation): use fewer",
                settings.check_per_interval,
                settings.grid_points - 1
            ),
        ));
    }
    let n = model.dof();
    if path.dof() != n {
        return Err(Error::invalid(
            "path",
            format!("has {} joints, the robot {n}", path.dof()),
        ));
    }
    let length = path.length();
    check_positive("path.length", length)?;
    for (k, j) in model.joints.iter().enumerate() {
        let [lo, hi] = j.torque_limits;
        if !(lo < 0.0 && hi > 0.0) {
            return Err(Error::invalid(
                format!("torque limits of joint {k}"),
                format!("must contain 0, got [{lo}, {hi}]"),
            ));
        }
    }
    let grid: Vec<f64> = (0..settings.grid_points)
        .map(|i| length * i as f64 / (settings.grid_points - 1) as f64)
        .collect();
    let mut dynamics = Vec::with_capacity(grid.len());
    for (i, &s) in grid.iter().enumerate() {
        if i % CANCEL_POLL_POINTS == 0 {
            cancel.check("time_optimal")?;
        }
        dynamics.push(path_dynamics(model, data, path, s)?);
    }

    if dynamics
        .iter()
        .all(|d| d.a.iter().chain(&d.b).all(|v| *v == 0.0))
    {
        // A path that does not move takes no time (and has no speed to choose).
        return Ok(PathTiming {
            sd: vec![0.0; grid.len()],
            sdd: vec![0.0; grid.len() - 1],
            t: vec![0.0; grid.len()],
            s: grid,
            torque_ratio: f64::NAN,
            limit_scale: 1.0,
        });
    }
    let mut scale = 1.0;
    let interpolate = settings.discretisation == Discretisation::Interpolation;
    let mut timing = reachability(model, &grid, &dynamics, scale, interpolate, cancel)?;
    if settings.check_per_interval == 0 {
        return Ok(timing);
    }
    for round in 0..=settings.max_tightenings {
        cancel.check("time_optimal")?;
        let ratio = dense_torque_ratio(model, data, path, &timing, settings.check_per_interval)?;
        timing.torque_ratio = ratio;
        timing.limit_scale = scale;
        if ratio <= 1.0 || round == settings.max_tightenings {
            break;
        }
        // Tighten by the excess (a little more, so that the next round
        // usually passes), then solve again.
        scale *= (1.0 / ratio) * (1.0 - 1e-4);
        timing = reachability(model, &grid, &dynamics, scale, interpolate, cancel)?;
    }
    Ok(timing)
}

/// `a`, `b`, `g` of `τ = a u + b x + g` at `s`.
fn path_dynamics(model: &Model, data: &mut Data, path: &dyn JointPath, s: f64) -> Result<Dynamics> {
    let n = model.dof();
    let (mut q, mut dq, mut ddq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    path.evaluate(s, &mut q, &mut dq, &mut ddq);
    let zero = vec![0.0; n];
    let (mut a, mut b, mut g) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    // a = M q' (the gravity-free torque of q̇ = 0, q̈ = q'); b and g are the
    // split of τ(q, q', q'') that the time scaling of the cubic uses.
    rnea_with_gravity(model, data, &q, &zero, &dq, &Vector3::zeros(), &mut a)?;
    rnea_split(model, data, &q, &dq, &ddq, &mut b, &mut g)?;
    Ok(Dynamics { a, b, g, dq })
}

/// Appends the torque rows of one grid point, limits scaled by `scale`, and
/// its velocity rows: `|q'_k(s)|·ṡ ≤ v_k` is `x ≤ (v_k / |q'_k(s)|)²` (not
/// scaled: the tightening rounds answer torque overshoots between points).
fn torque_rows(model: &Model, d: &Dynamics, scale: f64, rows: &mut Vec<Row>) {
    for (k, joint) in model.joints.iter().enumerate() {
        let (v, tangent) = (joint.velocity_limit, d.dq[k].abs());
        if v.is_finite() && tangent > 0.0 {
            rows.push(Row {
                alpha: 0.0,
                beta: 1.0,
                gamma: (v / tangent).powi(2),
            });
        }
    }
    for (k, joint) in model.joints.iter().enumerate() {
        let [lo, hi] = joint.torque_limits;
        // An infinite limit constrains nothing.
        if hi.is_finite() {
            rows.push(Row {
                alpha: d.a[k],
                beta: d.b[k],
                gamma: hi * scale - d.g[k],
            });
        }
        if lo.is_finite() {
            rows.push(Row {
                alpha: -d.a[k],
                beta: -d.b[k],
                gamma: -(lo * scale - d.g[k]),
            });
        }
    }
}

/// The rows of grid point `i`'s LP: its torque limits, with
/// `next_dynamics` (interpolation) those of grid point `i + 1` at the end
/// of the interval (`x + 2Δu`), and `x + 2Δu` inside the next point's
/// controllable interval `next`.
fn stage_rows(
    model: &Model,
    d: &Dynamics,
    next_dynamics: Option<&Dynamics>,
    scale: f64,
    delta: f64,
    next: (f64, f64),
    rows: &mut Vec<Row>,
) {
    rows.clear();
    torque_rows(model, d, scale, rows);
    if let Some(d1) = next_dynamics {
        // τ_{i+1}(u, x + 2Δu) = (a_{i+1} + 2Δ b_{i+1}) u + b_{i+1} x + g_{i+1}.
        let own = rows.len();
        torque_rows(model, d1, scale, rows);
        for row in &mut rows[own..] {
            row.alpha += 2.0 * delta * row.beta;
        }
    }
    rows.push(Row {
        alpha: 2.0 * delta,
        beta: 1.0,
        gamma: next.1,
    });
    rows.push(Row {
        alpha: -2.0 * delta,
        beta: -1.0,
        gamma: -next.0,
    });
}

/// The interval of `x` over `{(u, x): rows}`, by eliminating `u`; `None` if
/// empty. Rows with `α = 0` bound `x` directly; each pair of a row bounding
/// `u` from below and one bounding it from above bounds `x`.
fn x_interval(rows: &[Row]) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (0.0f64, X_MAX);
    let mut bound = |c: f64, r: f64| -> bool {
        // c·x ≥ r
        if c > 0.0 {
            lo = lo.max(r / c);
        } else if c < 0.0 {
            hi = hi.min(r / c);
        } else if r > 0.0 {
            return false;
        }
        true
    };
    for row in rows.iter().filter(|r| r.alpha == 0.0) {
        // β x ≤ γ  ⇔  (−β) x ≥ −γ
        if !bound(-row.beta, -row.gamma) {
            return None;
        }
    }
    for below in rows.iter().filter(|r| r.alpha < 0.0) {
        for above in rows.iter().filter(|r| r.alpha > 0.0) {
            // u ≥ (γ_k − β_k x)/α_k and u ≤ (γ_m − β_m x)/α_m are compatible
            // iff (β_m α_k − β_k α_m) x ≥ γ_m α_k − γ_k α_m.
            let c = above.beta * below.alpha - below.beta * above.alpha;
            let r = above.gamma * below.alpha - below.gamma * above.alpha;
            if !bound(c, r) {
                return None;
            }
        }
    }
    (lo <= hi).then_some((lo, hi))
}

/// The largest `u` with `rows` satisfied at the given `x` (`None` if none).
fn largest_u(rows: &[Row], x: f64) -> Option<f64> {
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for row in rows {
        let rhs = row.gamma - row.beta * x;
        if row.alpha > 0.0 {
            hi = hi.min(rhs / row.alpha);
        } else if row.alpha < 0.0 {
            lo = lo.max(rhs / row.alpha);
        } else if rhs < -1e-9 * (1.0 + row.gamma.abs()) {
            return None;
        }
    }
    // Round-off can leave a hair's breadth between lo and hi at an x on the
    // controllable set's edge: take the edge.
    if lo > hi + 1e-9 * (1.0 + hi.abs()) {
        return None;
    }
    Some(hi.max(lo))
}

/// The two passes of TOPP-RA on the grid with the limits scaled by `scale`
/// (`interpolate`: the limits also at the end of each interval).
fn reachability(
    model: &Model,
    grid: &[f64],
    dynamics: &[Dynamics],
    scale: f64,
    interpolate: bool,
    cancel: &Cancel,
) -> Result<PathTiming> {
    let last = grid.len() - 1;
    let mut controllable = vec![(0.0, 0.0); grid.len()];
    let mut rows = Vec::with_capacity(4 * model.dof() + 2);
    // Backward: K_N = {0}; K_i = {x : ∃u, torques ok, x + 2Δu ∈ K_{i+1}}.
    for i in (0..last).rev() {
        if i % CANCEL_POLL_POINTS == 0 {
            cancel.check("time_optimal")?;
        }
        let delta = grid[i + 1] - grid[i];
        stage_rows(
            model,
            &dynamics[i],
            interpolate.then(|| &dynamics[i + 1]),
            scale,
            delta,
            controllable[i + 1],
            &mut rows,
        );
        controllable[i] = x_interval(&rows).ok_or_else(|| {
            Error::invalid(
                "path",
                format!(
                    "cannot be followed within the torque limits at s = {:.4} (no admissible path speed)",
                    grid[i]
                ),
            )
        })?;
    }
    if controllable[0].0 > 0.0 {
        return Err(Error::invalid(
            "path",
            "cannot start from rest within the torque limits",
        ));
    }
    // Forward: from rest, the largest acceleration that stays controllable.
    let mut sd = vec![0.0; grid.len()];
    let mut sdd = vec![0.0; last];
    let mut t = vec![0.0; grid.len()];
    let mut x = 0.0;
    for i in 0..last {
        if i % CANCEL_POLL_POINTS == 0 {
            cancel.check("time_optimal")?;
        }
        let delta = grid[i + 1] - grid[i];
        let (next_lo, next_hi) = controllable[i + 1];
        stage_rows(
            model,
            &dynamics[i],
            interpolate.then(|| &dynamics[i + 1]),
            scale,
            delta,
            controllable[i + 1],
            &mut rows,
        );
        let u = largest_u(&rows, x).ok_or_else(|| {
            Error::invalid(
                "path",
                format!("forward pass lost controllability at s = {:.4}", grid[i]),
            )
        })?;
        let x_next = (x + 2.0 * delta * u).clamp(next_lo, next_hi).max(0.0);
        // The constant acceleration that joins the two speeds exactly.
        sdd[i] = (x_next - x) / (2.0 * delta);
        let speed_sum = x.sqrt() + x_next.sqrt();
        if speed_sum <= 0.0 {
            return Err(Error::invalid(
                "path",
                format!("path speed stays zero at s = {:.4}", grid[i]),
            ));
        }
        t[i + 1] = t[i] + 2.0 * delta / speed_sum;
        sd[i + 1] = x_next.sqrt();
        x = x_next;
    }
    Ok(PathTiming {
        s: grid.to_vec(),
        sd,
        sdd,
        t,
        torque_ratio: f64::NAN,
        limit_scale: scale,
    })
}

/// The largest `|τ_j| / τ_max,j` over `per_interval` evenly spaced times per
/// grid interval of `timing`, both ends of every interval included (each
/// grid point from both sides).
pub fn dense_torque_ratio(
    model: &Model,
    data: &mut Data,
    path: &dyn JointPath,
    timing: &PathTiming,
    per_interval: usize,
) -> Result<f64> {
    let n = model.dof();
    let (mut q, mut qd, mut qdd, mut tau) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut worst = 0.0f64;
    let per = per_interval.max(1);
    for i in 0..timing.sdd.len() {
        for k in 0..=per {
            let h = timing.t[i + 1] - timing.t[i];
            // The far end is taken just inside interval i: the path
            // acceleration jumps at a grid point, and the collocation
            // constraints hold only its right-hand value there.
            let t = (timing.t[i] + h * k as f64 / per as f64).min(timing.t[i + 1] - 1e-9 * h);
            timing.state(path, t, &mut q, &mut qd, &mut qdd);
            rnea(model, data, &q, &qd, &qdd, &mut tau)?;
            worst = worst.max(ratio_of(model, &tau));
        }
    }
    Ok(worst)
}
