//! The fastest timing of a spline through given waypoints under the torque
//! limits (SPEC §4 b).
//!
//! The problem: choose the knot intervals `h` of the [`CubicSpline`]
//! through the waypoints to minimise `T = Σ h_i` subject to every joint
//! torque (RNEA) staying within its limits along the whole spline, and every
//! joint within its position limits (the spline may overshoot between
//! waypoints). The intervals change the spline's shape, not only its pace,
//! so the problem is not a time scaling of one path. The method:
//!
//! 1. **Uniform scaling is closed-form.** Scaling every interval by `c`
//!    scales the matrix of the C² system by `c` and leaves its right side,
//!    so the knot velocities scale by `1/c`: the spline with intervals
//!    `c·h` is the spline with `h` run `c` times slower, the same
//!    poses at the same normalised times, `q̇/c`, `q̈/c²`. Its torques are
//!    `a/c² + g` at every sample, exactly (`scaling.rs`; gravity does not
//!    scale, which is why this is affine in `u = 1/c²` and not a power law).
//!    So for any shape the fastest feasible scale on the samples is exact,
//!    with no bisection.
//! 2. **The shape: equalisation, then a compass search.** Start from the
//!    given intervals (the rest-to-rest edge times) scaled to feasibility;
//!    each round, every piece `i` whose own samples leave slack (its own
//!    `u_i` above the binding `u*`) is shortened by `(u*/u_i)^{β/2}`
//!    (β = [`DAMPING`], at most by half), then the whole spline is scaled
//!    back to feasibility. Shortening a piece raises the accelerations of
//!    its neighbours too (the pieces are coupled through the knot
//!    velocities), hence the damping. The equalisation stops where every
//!    piece saturates some torque, which is not quite the optimum (on the
//!    PUMA benchmarks 0–2 % slower than a random local search finds), so a
//!    compass search follows: lengthen or shorten one interval by a relative
//!    step, rescale, keep the move if it gains, halve the step when no
//!    interval gains (10 % down to 0.2 %). Every shape tried is scaled to
//!    feasibility by step 1 and only gains are kept, so the result is never
//!    slower than the scaled starting spline, whatever the heuristics do.
//!    A compass move only needs a yes/no (is its time below the best one?),
//!    so its shape is evaluated sample by sample and dropped at the first
//!    sample whose bound already makes it no faster, starting at the row
//!    that decided the same move's last failure; only a move that gains is
//!    evaluated on every sample, for its exact scale. This decides exactly
//!    as evaluating every sample (`Timer::gain` says why) and costs
//!    a few samples instead of the whole grid for most moves;
//!    [`time_spline_every_sample`] keeps the exhaustive search as the
//!    reference the tests compare with.
//! 3. **A denser final check.** The kept spline is rescaled once more so that
//!    the torque limits hold exactly on a grid [`SplineTiming::check_samples`]
//!    per piece, `check_samples / samples` times denser than the grid it was
//!    shaped on (a multiple, so the check grid contains the shaping grid and
//!    the rescaling can only lengthen the spline).
//!
//! Why not the SQP of `optim` over the intervals: its constraints would be
//! one torque row per sample and joint (about a thousand), each depending
//! on every interval through the C² solve, for a gain the compass search
//! leaves small (a random local search from its result finds nothing
//! faster on the benchmarks); and a failed SQP solve would still need this
//! feasible fallback.

use super::scaling::{
    largest_u, ratio_of, split_torque_row, split_torque_rows_x2, GravityOverload,
};
use super::spline::{CubicSpline, SplinePiece};
use crate::algorithm::{rnea_torques, rnea_torques_x2, Data};
use crate::error::{check_len, Error, Result};
use crate::model::{Joint, Model};

/// The exponent β of the equalisation step: 1 would shorten each slack piece
/// as if it were alone; half of that converges without oscillating on the
/// PUMA benchmarks.
pub const DAMPING: f64 = 0.25;

/// Rounds without a gain of at least [`GAIN`] (relative) before the
/// equalisation stops.
const PATIENCE: usize = 10;
/// The smallest relative gain in time that counts as progress.
const GAIN: f64 = 1e-6;
/// The compass search's first and last relative step of one interval.
const COMPASS_STEP: f64 = 0.1;
const COMPASS_MIN_STEP: f64 = 2e-3;

/// Settings of [`time_spline`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SplineTiming {
    /// Evenly spaced torque samples per piece the shape is chosen on (≥ 2).
    pub samples: usize,
    /// Samples per piece of the final check (a multiple of `samples`).
    pub check_samples: usize,
    /// Upper bound on the shapes evaluated, equalisation and polish
    /// together (≥ 1).
    pub max_evaluations: usize,
}

impl Default for SplineTiming {
    fn default() -> Self {
        SplineTiming {
            samples: 16,
            check_samples: 256,
            max_evaluations: 1000,
        }
    }
}

impl SplineTiming {
    /// Checks every field, naming the bad one.
    pub fn validate(&self) -> Result<()> {
        if self.samples < 2 {
            return Err(Error::invalid(
                "samples",
                format!("must be >= 2, got {}", self.samples),
            ));
        }
        if self.check_samples < self.samples || self.check_samples % self.samples != 0 {
            return Err(Error::invalid(
                "check_samples",
                format!(
                    "must be a multiple of samples ({}), got {}",
                    self.samples, self.check_samples
                ),
            ));
        }
        if self.max_evaluations == 0 {
            return Err(Error::invalid("max_evaluations", "must be >= 1"));
        }
        Ok(())
    }
}

/// The result of [`time_spline`].
#[derive(Debug, Clone, PartialEq)]
pub struct TimedSpline {
    /// The spline, with its final intervals.
    pub spline: CubicSpline,
    /// Its duration (s).
    pub time: f64,
    /// The largest torque ratio on the check grid, recomputed by RNEA (1 up
    /// to round-off: some torque saturates there).
    pub torque_ratio: f64,
    /// Shapes evaluated.
    pub evaluations: usize,
    /// Where the binding torque is: time (s) and joint index.
    pub binding: Option<(f64, usize)>,
}

/// The torque split `τ = a·u + g` on a grid of `per_piece` samples per
/// piece (`s = k / per_piece`, and the spline's end), with buffers for reuse.
struct TorqueGrid {
    per_piece: usize,
    dof: usize,
    inertial: Vec<f64>,
    gravity: Vec<f64>,
    /// `u_i` of each piece, over its samples and both of its ends (torque
    /// and velocity limits).
    piece_u: Vec<f64>,
    /// `|q̇|` at every sample at unit scale, row-major.
    speed: Vec<f64>,
    /// Per piece and joint, `|q̇|` where `q̈` changes sign inside the piece
    /// (the peak of the quadratic `q̇`, which the samples may straddle;
    /// 0 when `q̈` keeps its sign): velocity limits hold between samples.
    peak_speed: Vec<f64>,
    qdd_start: Vec<f64>,
    qdd_end: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    /// The state of a second row, filled in pairs with the first.
    q2: Vec<f64>,
    qd2: Vec<f64>,
    qdd2: Vec<f64>,
}

impl TorqueGrid {
    fn new(pieces: usize, per_piece: usize, dof: usize) -> Self {
        let rows = pieces * per_piece + 1;
        TorqueGrid {
            per_piece,
            dof,
            inertial: vec![0.0; rows * dof],
            gravity: vec![0.0; rows * dof],
            piece_u: vec![0.0; pieces],
            speed: vec![0.0; rows * dof],
            peak_speed: vec![0.0; pieces * dof],
            qdd_start: vec![0.0; dof],
            qdd_end: vec![0.0; dof],
            q: vec![0.0; dof],
            qd: vec![0.0; dof],
            qdd: vec![0.0; dof],
            q2: vec![0.0; dof],
            qd2: vec![0.0; dof],
            qdd2: vec![0.0; dof],
        }
    }

    fn rows(&self) -> usize {
        self.inertial.len() / self.dof
    }

    /// Piece and normalised time of sample `row`.
    fn at(&self, row: usize) -> (usize, f64) {
        let piece = (row / self.per_piece).min(self.piece_u.len() - 1);
        (
            piece,
            (row - piece * self.per_piece) as f64 / self.per_piece as f64,
        )
    }

    /// The time of sample `row` on `spline`.
    fn time(&self, spline: &CubicSpline, row: usize) -> f64 {
        let (piece, s) = self.at(row);
        spline.knots()[piece] + s * spline.intervals()[piece]
    }

    /// Samples `spline` at sample `row` (its state left in `q`, `qd`,
    /// `qdd`) and writes `a` and `g` there.
    fn fill_row(
        &mut self,
        model: &Model,
        data: &mut Data,
        spline: &CubicSpline,
        row: usize,
    ) -> Result<()> {
        let (i, s) = self.at(row);
        if let Some(piece) = spline.piece(i) {
            piece.sample(s, &mut self.q, &mut self.qd, &mut self.qdd)?;
        }
        let state = [&self.q[..], &self.qd, &self.qdd];
        split_torque_row(
            model,
            data,
            state,
            &mut self.inertial,
            &mut self.gravity,
            row,
        )
    }

    /// Samples `spline` at rows `row` and `row + 1` (their states left in
    /// `q`, `qd`, `qdd` and `q2`, `qd2`, `qdd2`) and writes `a` and `g` at
    /// both, by the batch RNEA of two states (the same bits as
    /// [`TorqueGrid::fill_row`] on each).
    fn fill_rows_x2(
        &mut self,
        model: &Model,
        data: &mut Data,
        spline: &CubicSpline,
        row: usize,
    ) -> Result<()> {
        let ((i, s), (i2, s2)) = (self.at(row), self.at(row + 1));
        if let Some(piece) = spline.piece(i) {
            piece.sample(s, &mut self.q, &mut self.qd, &mut self.qdd)?;
        }
        if let Some(piece) = spline.piece(i2) {
            piece.sample(s2, &mut self.q2, &mut self.qd2, &mut self.qdd2)?;
        }
        let states = [
            [&self.q[..], &self.qd, &self.qdd],
            [&self.q2[..], &self.qd2, &self.qdd2],
        ];
        split_torque_rows_x2(
            model,
            data,
            states,
            &mut self.inertial,
            &mut self.gravity,
            row,
        )
    }

    /// Fills `a` and `g` at every sample of `spline` (two rows at a time,
    /// an odd last one alone).
    fn fill(&mut self, model: &Model, data: &mut Data, spline: &CubicSpline) -> Result<()> {
        let n = self.dof;
        let rows = self.rows();
        let mut row = 0;
        while row + 1 < rows {
            self.fill_rows_x2(model, data, spline, row)?;
            for k in 0..n {
                self.speed[row * n + k] = self.qd[k].abs();
                self.speed[(row + 1) * n + k] = self.qd2[k].abs();
            }
            row += 2;
        }
        if row < rows {
            self.fill_row(model, data, spline, row)?;
            for k in 0..n {
                self.speed[row * n + k] = self.qd[k].abs();
            }
        }
        for (i, piece) in spline.pieces().enumerate() {
            self.sample_ends(&piece)?;
            for k in 0..n {
                self.peak_speed[i * n + k] = self.inner_peak_speed(&piece, k)?;
            }
        }
        Ok(())
    }

    /// `q̈` at both ends of `piece` into `qdd_start` and `qdd_end`, for
    /// [`TorqueGrid::inner_peak_speed`].
    fn sample_ends(&mut self, piece: &SplinePiece<'_>) -> Result<()> {
        piece.sample(0.0, &mut self.q, &mut self.qd, &mut self.qdd_start)?;
        piece.sample(1.0, &mut self.q, &mut self.qd, &mut self.qdd_end)
    }

    /// `|q̇_k|` where it peaks inside `piece` (after
    /// [`TorqueGrid::sample_ends`]), 0 when it peaks at an end: on a cubic
    /// piece q̈ is linear in s, so q̇ peaks inside where q̈ changes sign.
    fn inner_peak_speed(&mut self, piece: &SplinePiece<'_>, k: usize) -> Result<f64> {
        let (a, b) = (self.qdd_start[k], self.qdd_end[k]);
        if a * b < 0.0 {
            piece.sample(a / (a - b), &mut self.q, &mut self.qd, &mut self.qdd)?;
            Ok(self.qd[k].abs())
        } else {
            Ok(0.0)
        }
    }

    /// Each piece's `u_i` into `piece_u`; returns `u* = min u_i` and the
    /// binding (row, joint).
    fn bounds(
        &mut self,
        model: &Model,
    ) -> std::result::Result<(f64, Option<(usize, usize)>), GravityOverload> {
        let (n, m) = (self.dof, self.per_piece);
        let (mut u, mut binding) = (f64::INFINITY, None);
        for i in 0..self.piece_u.len() {
            let rows = i * m * n..(i * m + m + 1) * n;
            let b = largest_u(model, &self.inertial[rows.clone()], &self.gravity[rows]).map_err(
                |o| GravityOverload {
                    sample: o.sample + i * m,
                    ..o
                },
            )?;
            let mut piece_u = b.u;
            let mut piece_binding = b.binding.map(|(row, joint)| (row + i * m, joint));
            for row in i * m..=i * m + m + 1 {
                for (k, joint) in model.joints.iter().enumerate() {
                    // Row i·m + m + 1 stands for the piece's inner peak.
                    let w = if row <= i * m + m {
                        self.speed[row * n + k]
                    } else {
                        self.peak_speed[i * n + k]
                    };
                    let row = row.min(i * m + m);
                    if let Some(u_v) = velocity_u(joint, w) {
                        if u_v < piece_u {
                            (piece_u, piece_binding) = (u_v, Some((row, k)));
                        }
                    }
                }
            }
            self.piece_u[i] = piece_u;
            if piece_u < u {
                u = piece_u;
                binding = piece_binding;
            }
        }
        Ok((u, binding))
    }
}

/// Why a spline is not acceptable at any scale: a pose gravity alone
/// overloads (or saturates), a joint leaving its limits, or no motion at all.
fn shape_error(
    model: &Model,
    spline: &CubicSpline,
    grid: &TorqueGrid,
    bound: std::result::Result<f64, GravityOverload>,
) -> Option<Error> {
    let u = match bound {
        Ok(u) => u,
        Err(o) => {
            let joint = &model.joints[o.joint];
            let [lo, hi] = joint.torque_limits;
            return Some(Error::Infeasible {
                what: format!(
                    "smoothed spline at t = {:.4} s",
                    grid.time(spline, o.sample)
                ),
                reason: format!(
                    "holding the pose takes {:.3} N·m at joint '{}', outside [{lo}, {hi}]",
                    o.gravity, joint.name
                ),
            });
        }
    };
    if u.is_infinite() {
        return Some(Error::invalid(
            "points",
            "the waypoints coincide: the spline does not move",
        ));
    }
    if u.is_nan() || u <= 0.0 {
        return Some(Error::Infeasible {
            what: "smoothed spline".into(),
            reason: "gravity alone saturates a torque limit on it: no speed is feasible".into(),
        });
    }
    if let Some((j, joint, [lo, hi])) = outside_limits(model, spline) {
        let [min, max] = joint.limits;
        return Some(Error::Infeasible {
            what: format!("smoothed spline, joint {j} ('{}')", joint.name),
            reason: format!(
                "it spans [{lo:.4}, {hi:.4}] between the waypoints, outside the limits [{min}, {max}]"
            ),
        });
    }
    None
}

/// The largest `u = 1/c²` that keeps `joint`, moving at speed `w` at unit
/// scale, within its velocity limit `v`: scaling the intervals by `c`
/// divides the velocities by `c`, so `u ≤ (v / w)²`. `None` when the joint
/// has no limit or does not move.
fn velocity_u(joint: &Joint, w: f64) -> Option<f64> {
    (joint.velocity_limit.is_finite() && w > 0.0).then(|| (joint.velocity_limit / w).powi(2))
}

/// The first joint whose range over `spline` leaves its position limits,
/// with that range (as [`CubicSpline::ranges`] gives it, without
/// allocating).
fn outside_limits<'m>(
    model: &'m Model,
    spline: &CubicSpline,
) -> Option<(usize, &'m Joint, [f64; 2])> {
    model.joints.iter().enumerate().find_map(|(j, joint)| {
        let [lo, hi] = spline
            .pieces()
            .map(|p| p.range(j))
            .fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], [a, b]| {
                [lo.min(a), hi.max(b)]
            });
        let [min, max] = joint.limits;
        (lo < min || hi > max).then_some((j, joint, [lo, hi]))
    })
}

/// How the compass search decides whether a move gains.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Search {
    /// Stop evaluating a shape at the first sample that proves it slower
    /// than the threshold ([`Timer::gain`]).
    FirstViolation,
    /// Every sample of every shape, as [`Timer::scale`] does: the reference
    /// the first mode is tested against.
    EverySample,
}

/// One spline re-timed over and over on one torque grid.
struct Timer<'m> {
    model: &'m Model,
    spline: CubicSpline,
    grid: TorqueGrid,
    /// Shapes evaluated so far.
    evaluations: usize,
}

impl Timer<'_> {
    /// The spline with intervals `h`, scaled to be as fast as its torque
    /// limits allow on the grid: `Ok(Ok(c))` with the scale `c` (the time is
    /// `c·Σh`), `Ok(Err(why))` when no scale is feasible. Leaves each
    /// piece's `u_i` in the grid.
    fn scale(&mut self, data: &mut Data, h: &[f64]) -> Result<std::result::Result<f64, Error>> {
        self.evaluations += 1;
        self.spline.set_intervals(h)?;
        self.grid.fill(self.model, data, &self.spline)?;
        let bound = self.grid.bounds(self.model);
        if let Some(why) = shape_error(self.model, &self.spline, &self.grid, bound.map(|b| b.0)) {
            return Ok(Err(why));
        }
        Ok(Ok(bound.map_or(f64::NAN, |b| 1.0 / b.0.sqrt())))
    }

    /// The time of shape `h` at its fastest feasible scale (∞ when none),
    /// and `h` scaled to it.
    fn time(&mut self, data: &mut Data, h: &mut [f64]) -> Result<f64> {
        Ok(match self.scale(data, h)? {
            Ok(c) => {
                h.iter_mut().for_each(|hi| *hi *= c);
                h.iter().sum()
            }
            Err(_) => f64::INFINITY,
        })
    }
}

impl Timer<'_> {
    /// Whether shape `h` at its fastest feasible scale takes less than
    /// `threshold` seconds: `Some(time)` with `h` scaled to it, exactly as
    /// [`Timer::time`] would give them, `None` when it does not (or no
    /// scale is feasible). `hint` is a sample row to evaluate first; it is
    /// set to the row that decided a `None`.
    ///
    /// Why it can stop early and still decide as [`Timer::time`]: the
    /// shape's `u*` is the minimum of the per-sample bounds, so the running
    /// minimum `m` only falls as samples are added, the scale `c = 1/√m`
    /// only grows (rounded `√` and division are monotone), and so does the
    /// rounded sum `Σ c·h_i`. Once that sum is no longer below `threshold`,
    /// the exact time is not either. Every other rejection of
    /// [`shape_error`] (a joint outside its limits, gravity overloading a
    /// pose, `u* ≤ 0` or `∞`) is also "no gain" there. The samples are the
    /// same states as [`TorqueGrid::fill`]'s, so the bounds are the same
    /// numbers; only the order differs, which a minimum does not see.
    fn gain(
        &mut self,
        data: &mut Data,
        h: &mut [f64],
        threshold: f64,
        hint: &mut usize,
    ) -> Result<Option<f64>> {
        self.evaluations += 1;
        self.spline.set_intervals(h)?;
        if outside_limits(self.model, &self.spline).is_some() {
            return Ok(None);
        }
        let (model, grid, spline) = (self.model, &mut self.grid, &self.spline);
        let n = grid.dof;
        let time_at = |u: f64| {
            let c = 1.0 / u.sqrt();
            h.iter().map(|hi| hi * c).sum::<f64>()
        };
        // Not below the threshold (NaN included), or no scale at all.
        let no_faster = |u: f64| {
            u <= 0.0 || time_at(u).partial_cmp(&threshold) != Some(std::cmp::Ordering::Less)
        };
        // The velocity bound at each piece's inner peak of |q̇| (cheap: no
        // dynamics), as `fill` and `bounds` take it.
        let mut m = f64::INFINITY;
        if model.joints.iter().any(|j| j.velocity_limit.is_finite()) {
            for piece in spline.pieces() {
                grid.sample_ends(&piece)?;
                for (k, joint) in model.joints.iter().enumerate() {
                    if joint.velocity_limit.is_finite() {
                        let w = grid.inner_peak_speed(&piece, k)?;
                        if let Some(u_v) = velocity_u(joint, w) {
                            m = m.min(u_v);
                        }
                    }
                }
            }
            if no_faster(m) {
                return Ok(None);
            }
        }
        let rows = grid.rows();
        let first = (*hint < rows).then_some(*hint);
        for row in first
            .into_iter()
            .chain((0..rows).filter(|&r| Some(r) != first))
        {
            grid.fill_row(model, data, spline, row)?;
            let at = row * n..(row + 1) * n;
            let bound = match largest_u(model, &grid.inertial[at.clone()], &grid.gravity[at]) {
                Ok(b) => b.u,
                Err(_) => {
                    *hint = row;
                    return Ok(None);
                }
            };
            let mut u = bound;
            for (k, joint) in model.joints.iter().enumerate() {
                if let Some(u_v) = velocity_u(joint, grid.qd[k].abs()) {
                    u = u.min(u_v);
                }
            }
            if u < m {
                m = u;
                if no_faster(m) {
                    *hint = row;
                    return Ok(None);
                }
            }
        }
        if m.is_infinite() {
            return Ok(None);
        }
        // As `time`: the scale, the scaled intervals, their sum.
        let c = 1.0 / m.sqrt();
        h.iter_mut().for_each(|hi| *hi *= c);
        Ok(Some(h.iter().sum()))
    }
}

/// The fastest spline through `points` (configurations of `model`) within
/// its torque and joint limits, starting from the knot intervals `initial`
/// (see the [module docs](self) for the method). An error when no scale of
/// the starting spline is feasible (a pose on it that gravity alone
/// overloads, a joint outside its limits) or the waypoints do not move.
pub fn time_spline<P: AsRef<[f64]>>(
    model: &Model,
    data: &mut Data,
    points: &[P],
    initial: &[f64],
    settings: &SplineTiming,
) -> Result<TimedSpline> {
    time_spline_with(
        model,
        data,
        points,
        initial,
        settings,
        Search::FirstViolation,
    )
}

/// [`time_spline`] evaluating every sample of every shape the compass
/// search tries, as it did before it stopped at the first sample that
/// decides: the same result, bit for bit, only slower. Kept as the
/// reference the equivalence test compares [`time_spline`] with.
#[doc(hidden)]
pub fn time_spline_every_sample<P: AsRef<[f64]>>(
    model: &Model,
    data: &mut Data,
    points: &[P],
    initial: &[f64],
    settings: &SplineTiming,
) -> Result<TimedSpline> {
    time_spline_with(model, data, points, initial, settings, Search::EverySample)
}

fn time_spline_with<P: AsRef<[f64]>>(
    model: &Model,
    data: &mut Data,
    points: &[P],
    initial: &[f64],
    settings: &SplineTiming,
    search: Search,
) -> Result<TimedSpline> {
    settings.validate()?;
    let n = model.dof();
    check_len("data (built for another model)", n, data.dof())?;
    let spline = CubicSpline::new(points, initial)?;
    check_len("points[0] (robot dof)", n, spline.dof())?;
    let pieces = spline.intervals().len();
    let mut timer = Timer {
        model,
        spline,
        grid: TorqueGrid::new(pieces, settings.samples, n),
        evaluations: 0,
    };

    // Equalisation: shorten the pieces with slack, rescale, keep the best.
    let mut h = initial.to_vec();
    let (mut best, mut best_time) = (h.clone(), f64::INFINITY);
    let mut stale = 0;
    while timer.evaluations < settings.max_evaluations && stale < PATIENCE {
        let c = match timer.scale(data, &h)? {
            Ok(c) => c,
            Err(why) if best_time.is_infinite() => return Err(why),
            // The equalisation walked into an infeasible shape: keep the best.
            Err(_) => break,
        };
        let time = c * h.iter().sum::<f64>();
        stale = if time < best_time * (1.0 - GAIN) {
            0
        } else {
            stale + 1
        };
        if time < best_time {
            best_time = time;
            best.iter_mut().zip(&h).for_each(|(b, hi)| *b = c * hi);
        }
        let u_star = 1.0 / (c * c);
        for (hi, ui) in h.iter_mut().zip(&timer.grid.piece_u) {
            *hi *= c * (u_star / ui).powf(0.5 * DAMPING).clamp(0.5, 1.0);
        }
    }

    // Polish: a compass search, one interval at a time, halving its step
    // when no move gains.
    // A move usually fails where it failed last time: each move (interval,
    // direction) starts at the sample row that decided its last failure.
    let mut step = COMPASS_STEP;
    let mut trial = best.clone();
    let mut hints = vec![usize::MAX; 2 * pieces];
    while step >= COMPASS_MIN_STEP && timer.evaluations < settings.max_evaluations {
        let mut gained = false;
        for i in 0..pieces {
            for (d, factor) in [1.0 - step, 1.0 + step].into_iter().enumerate() {
                trial.copy_from_slice(&best);
                trial[i] *= factor;
                let threshold = best_time * (1.0 - GAIN);
                let time = match search {
                    Search::FirstViolation => {
                        timer.gain(data, &mut trial, threshold, &mut hints[2 * i + d])?
                    }
                    Search::EverySample => {
                        Some(timer.time(data, &mut trial)?).filter(|&t| t < threshold)
                    }
                };
                if let Some(time) = time {
                    best_time = time;
                    best.copy_from_slice(&trial);
                    gained = true;
                    break;
                }
            }
        }
        if !gained {
            step *= 0.5;
        }
    }

    // The final check on the denser grid, rescaled to hold there exactly.
    let evaluations = timer.evaluations;
    timer.grid = TorqueGrid::new(pieces, settings.check_samples, n);
    let c = timer.scale(data, &best)??;
    best.iter_mut().for_each(|hi| *hi *= c);
    let mut spline = timer.spline;
    spline.set_intervals(&best)?;
    let mut check = timer.grid;
    let binding = check.bounds(model).ok().and_then(|b| b.1);
    let torque_ratio = check_ratio(model, data, &spline, &mut check)?;
    Ok(TimedSpline {
        time: spline.duration(),
        binding: binding.map(|(row, joint)| (check.time(&spline, row), joint)),
        spline,
        torque_ratio,
        evaluations,
    })
}

/// The largest torque ratio on `grid`'s samples of `spline`, by plain RNEA
/// (its torques alone: [`rnea_torques`]).
fn check_ratio(
    model: &Model,
    data: &mut Data,
    spline: &CubicSpline,
    grid: &mut TorqueGrid,
) -> Result<f64> {
    let n = grid.dof;
    let mut tau = vec![0.0; 2 * n];
    let mut worst: f64 = 0.0;
    // Two rows at a time through the batch RNEA (the same torques as one
    // at a time), an odd last one alone; the ratios in row order.
    let rows = grid.rows();
    let mut row = 0;
    while row + 1 < rows {
        let (t_a, t_b) = (grid.time(spline, row), grid.time(spline, row + 1));
        let TorqueGrid {
            q,
            qd,
            qdd,
            q2,
            qd2,
            qdd2,
            ..
        } = grid;
        spline.evaluate(t_a, q, qd, qdd)?;
        spline.evaluate(t_b, q2, qd2, qdd2)?;
        let (tau_a, tau_b) = tau.split_at_mut(n);
        rnea_torques_x2(model, data, [q, q2], [qd, qd2], [qdd, qdd2], [tau_a, tau_b])?;
        worst = worst.max(ratio_of(model, tau_a));
        worst = worst.max(ratio_of(model, tau_b));
        row += 2;
    }
    if row < rows {
        spline.evaluate(
            grid.time(spline, row),
            &mut grid.q,
            &mut grid.qd,
            &mut grid.qdd,
        )?;
        rnea_torques(model, data, &grid.q, &grid.qd, &grid.qdd, &mut tau[..n])?;
        worst = worst.max(ratio_of(model, &tau[..n]));
    }
    Ok(worst)
}
