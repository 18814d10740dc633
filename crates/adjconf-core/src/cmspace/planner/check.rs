//! The dense re-check of a path on the robot and the sampled result.

use super::strategy::StrategyProblem;
use super::{CmSamples, CmStrategy, Context, Sampling, StrategyKind};
use crate::algorithm::{rnea, Data};
use crate::cmspace::motion::joint_rates;
use crate::cmspace::path::{CmPath, PathSample};
use crate::error::Result;
use std::fmt;

/// Distance (m) below the singular margin the dense re-check tolerates
/// (round-off of the radius, far below any geometric resolution).
const MARGIN_TOLERANCE: f64 = 1e-6;

/// Relative excess over a torque limit the re-checks tolerate.
const TORQUE_TOLERANCE: f64 = 1e-6;

/// The scan that started a strategy's search, and what it found.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchReport {
    /// The scanned variables: `t_C` (s), `C`'s polar angle (rad) and the
    /// signed tangent speed (m/s) for a boundary strategy; the via point's
    /// x-fraction, `y_B` (m) and `v_yB` (m/s) for a stay.
    pub variables: [&'static str; 3],
    /// Grid values per variable (angles: the collision-free ones).
    pub values: [usize; 3],
    /// Grid step per variable (the resolution of the scan).
    pub steps: [f64; 3],
    /// Grid points whose peak force was computed.
    pub candidates: usize,
    /// Grid points whose constraints were read, in order of increasing
    /// peak force: all below the best feasible one were infeasible.
    pub checked: usize,
    /// Peak force of the best feasible grid point (N; NaN when none is).
    pub grid_peak_force: f64,
    /// Distinct grid points the refinement started from.
    pub refined: usize,
}

/// Why a path fails the dense re-check.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Failure {
    /// The CM leaves the annulus.
    LeavesSpace { t: f64, by: f64 },
    /// The arm collides.
    Collision { t: f64, clearance: f64 },
    /// The path comes closer to a singular circle than the margin away
    /// from `C`.
    SingularMargin { t: f64, distance: f64, margin: f64 },
    /// A joint torque exceeds its limit.
    Torque {
        t: f64,
        joint: usize,
        tau: f64,
        limit: f64,
    },
}

impl Failure {
    /// The instant of the failure, as `(sub-path, fraction of its
    /// duration)`, where a constraint row would catch it.
    pub(super) fn witness(&self, path: &CmPath) -> Option<(usize, f64)> {
        let t = match *self {
            Failure::LeavesSpace { t, .. }
            | Failure::Collision { t, .. }
            | Failure::Torque { t, .. } => t,
            Failure::SingularMargin { .. } => return None,
        };
        let k = path.segment_at(t);
        let seg = &path.segments[k];
        Some((k, ((t - seg.start_time) / seg.duration).clamp(0.0, 1.0)))
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Failure::LeavesSpace { t, by } => {
                write!(
                    f,
                    "the path leaves the CM space by {by:.2e} m at t = {t:.4} s"
                )
            }
            Failure::Collision { clearance, .. } => write!(
                f,
                "the dense re-check on the robot fails (clearance {clearance:.4} m)"
            ),
            Failure::SingularMargin {
                t,
                distance,
                margin,
            } => write!(
                f,
                "the path passes {distance:.4} m from a singular circle at t = {t:.4} s, \
                 away from C (singular margin {margin} m)"
            ),
            Failure::Torque {
                t,
                joint,
                tau,
                limit,
            } => write!(
                f,
                "joint {joint} needs {tau:.3} N·m at t = {t:.4} s (limit {limit} N·m)"
            ),
        }
    }
}

/// The outcome of a dense re-check.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct DenseCheck {
    /// Smallest arm clearance over the check samples (m).
    pub(super) min_clearance: f64,
    /// The first reason the path fails, if it does.
    pub(super) failure: Option<Failure>,
}

/// `n` equally spaced instants over the path, with its junctions and via
/// times.
pub(super) fn check_times(path: &CmPath, n: usize) -> Vec<f64> {
    let t = path.duration();
    let mut times: Vec<f64> = (0..n).map(|i| t * i as f64 / (n - 1) as f64).collect();
    times.extend(path.segments.iter().skip(1).map(|s| s.start_time));
    times.extend(path.segments.iter().filter_map(|s| s.via.map(|v| v.time)));
    times.sort_by(f64::total_cmp);
    times.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    times
}

/// The dense re-check of a path on the robot at the check samples: the
/// annulus, the arm's clearance (contact allowed), the singular margin
/// away from `C` and the joint torques.
pub(super) fn dense_check(sp: &StrategyProblem<'_>, path: &CmPath) -> DenseCheck {
    let ctx = sp.ctx;
    let times = check_times(path, ctx.options.check_samples);
    let mut min = f64::INFINITY;
    let mut worst = 0.0;
    let mut outside = None;
    let mut torque = None;
    let mut distances = Vec::with_capacity(times.len());
    let mut data = Data::new(ctx.model);
    for &t in &times {
        let seg = &path.segments[path.segment_at(t)];
        let (c, cd, cdd) = seg.state(t - seg.start_time);
        let ring = ctx.annulus_margin(c);
        distances.push(ring);
        if outside.is_none() && ring < -1e-6 * ctx.space.outer_radius() {
            outside = Some(Failure::LeavesSpace { t, by: -ring });
        }
        let clearance = ctx.clearance(c, seg.parity);
        if clearance < min {
            (min, worst) = (clearance, t);
        }
        if let (None, Some(limits)) = (&torque, ctx.options.torque_limits) {
            let q = ctx.space.inverse_clamped(c, seg.parity);
            if let Some((qd, qdd)) = joint_rates(ctx.space, q, cd, cdd) {
                let mut tau = [0.0; 2];
                if rnea(ctx.model, &mut data, &q, &qd, &qdd, &mut tau).is_ok() {
                    torque = torque_failure(t, tau, limits);
                }
            }
        }
    }
    // The deepest collision is the most useful witness.
    let collision = (min < -ctx.options.contact_tolerance).then_some(Failure::Collision {
        t: worst,
        clearance: min,
    });
    let mut failure = outside.or(collision).or(torque);
    if failure.is_none() {
        failure = margin_failure(sp, path, &times, &distances);
    }
    DenseCheck {
        min_clearance: min,
        failure,
    }
}

/// A torque over its limit at `t`, if any.
fn torque_failure(t: f64, tau: [f64; 2], limits: [f64; 2]) -> Option<Failure> {
    (0..2)
        .find(|&j| tau[j].abs() > limits[j] * (1.0 + TORQUE_TOLERANCE))
        .map(|joint| Failure::Torque {
            t,
            joint: joint + 1,
            tau: tau[joint],
            limit: limits[joint],
        })
}

/// The singular margin on the check samples: closer than the margin to a
/// singular circle only on the one run of samples around `C` (none for a
/// stay).
fn margin_failure(
    sp: &StrategyProblem<'_>,
    path: &CmPath,
    times: &[f64],
    distances: &[f64],
) -> Option<Failure> {
    let m = sp.margin;
    if m <= 0.0 {
        return None;
    }
    let near = |i: usize| distances[i] < m;
    let (mut from, mut to) = (times.len(), times.len());
    if let Some(sw) = path.switch {
        if let Some(ic) = times.iter().position(|&t| t >= sw.time) {
            from = ic;
            to = ic;
            while from > 0 && near(from - 1) {
                from -= 1;
            }
            while to + 1 < times.len() && near(to + 1) {
                to += 1;
            }
        }
    }
    (0..times.len())
        .filter(|i| !(from..=to).contains(i))
        .find(|&i| distances[i] < m - MARGIN_TOLERANCE)
        .map(|i| Failure::SingularMargin {
            t: times[i],
            distance: distances[i],
            margin: m,
        })
}

/// The first reported sample whose torque exceeds a limit, as a reason.
pub(super) fn torque_excess(ctx: &Context<'_>, samples: &CmSamples) -> Option<String> {
    let limits = ctx.options.torque_limits?;
    samples
        .t
        .iter()
        .zip(&samples.tau)
        .find_map(|(&t, &tau)| torque_failure(t, tau, limits))
        .map(|f| f.to_string())
}

impl CmStrategy {
    /// A strategy without a path, and why.
    pub(super) fn infeasible(kind: StrategyKind, reason: String) -> CmStrategy {
        CmStrategy {
            kind,
            feasible: false,
            reason: Some(reason),
            peak_force: f64::NAN,
            peak_acceleration: f64::NAN,
            segment_times: Vec::new(),
            switch: None,
            crossing_joint_velocities: None,
            via_points: Vec::new(),
            min_clearance: f64::NAN,
            free_variables: Vec::new(),
            optimisation: Sampling::default(),
            search: None,
            path: None,
            samples: CmSamples::default(),
        }
    }

    /// The strategy of `path`, sampled at the output instants with the
    /// torques of the robot's inverse dynamics; not yet judged feasible.
    pub(super) fn from_path(
        ctx: &Context<'_>,
        kind: StrategyKind,
        path: &CmPath,
    ) -> Result<CmStrategy> {
        let times = check_times(path, ctx.options.samples);
        let samples: Vec<PathSample> = path.sample(ctx.space, &times, ctx.start);
        let mut data = Data::new(ctx.model);
        let mut out = CmSamples::default();
        for s in &samples {
            let [q, qd, qdd] = s.joints;
            let mut tau = [0.0; 2];
            rnea(ctx.model, &mut data, &q, &qd, &qdd, &mut tau)?;
            out.t.push(s.t);
            out.cm.push(s.cm[0]);
            out.cm_velocity.push(s.cm[1]);
            out.cm_acceleration.push(s.cm[2]);
            out.q.push(q);
            out.qd.push(qd);
            out.qdd.push(qdd);
            out.tau.push(tau);
            out.parity.push(s.parity);
            out.clearance.push(ctx.clearance(s.cm[0], s.parity));
        }
        let peak = path.peak_acceleration();
        Ok(CmStrategy {
            peak_force: ctx.space.total_mass * peak,
            peak_acceleration: peak,
            segment_times: path.segments.iter().map(|s| s.duration).collect(),
            switch: path.switch,
            crossing_joint_velocities: path.crossing_joint_velocities(ctx.space),
            via_points: path.segments.iter().filter_map(|s| s.via).collect(),
            path: Some(path.clone()),
            samples: out,
            reason: None,
            ..CmStrategy::infeasible(kind, String::new())
        })
    }

    /// `elbow-up`, `elbow-down`, `inner` or `outer`.
    pub fn name(&self) -> &'static str {
        self.kind.name()
    }
}
