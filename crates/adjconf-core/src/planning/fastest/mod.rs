//! The fastest trajectory of a plan (SPEC §4 c): the configuration space
//! says which way round the obstacles to go, local optimisation makes the
//! motion as fast as the torque, speed and joint limits and the clearance
//! allow.
//!
//! Stages, each in its own file:
//!
//! 1. `shortcut.rs`: the graph's path, shortcut by straight
//!    joint-space segments that keep the margin (the best polyline through
//!    the path's configurations, each segment timed rest to rest).
//! 2. The polyline as a clamped cubic B-spline that follows it exactly
//!    (each corner a triple control point, where the curve stops), timed
//!    by the time-optimal parameterisation: the first candidate, feasible
//!    by construction.
//! 3. `problem.rs`: the minimum-time trajectory optimisation of
//!    that B-spline (free control points and duration; torques, joint
//!    speeds and clearance at samples, joint limits through the control
//!    points), solved by the project's SQP from the first candidate, with
//!    clearance rows added where the dense check finds a dip (as the step
//!    problem does).
//! 4. The optimised curve, retimed by the time-optimal parameterisation:
//!    the second candidate.
//! 5. `verify.rs`: every candidate is re-checked densely (joint
//!    limits exactly, clearance by conservative advancement along the whole
//!    curve, torques and speeds on a grid 20× finer than the time law's);
//!    the fastest that passes is kept, and it is used only when it beats
//!    the smoothed trajectory, so the plan's fastest time is never above
//!    the smoothed one (nor, therefore, the chain's).
//!
//! The time-optimal time law has a piecewise-constant path acceleration, so
//! the torques may switch abruptly (as any time-optimal motion's do); the
//! smoothed spline stays the choice with continuous torques.

mod problem;
mod shortcut;
mod verify;

use self::problem::{timed_basis, ClearancePose, MinimumTimeProblem};
use self::shortcut::shortcut;
use self::verify::{path_clearance, verify, MotionCheck, Verified, CHECK_PER_INTERVAL};
use crate::algorithm::Data;
use crate::collision::{clearance, Clearances, Scene};
use crate::error::{check_nonnegative, Error, Result};
use crate::model::Model;
use crate::optim::{Sqp, SqpSettings};
use crate::trajectory::scaling::{largest_u, split_torque};
use crate::trajectory::{time_optimal, BSplinePath, JointPath, PathTiming, ToppSettings};
use std::time::Instant;

/// Settings of the fastest trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct FastestSettings {
    /// Compute it at all (`false`: the plan's fastest trajectory is the
    /// smoothed one, and the report says so).
    pub enabled: bool,
    /// Control points of the B-spline on a single straight segment, ≥ 5;
    /// each corner of the shortcut polyline adds three.
    pub control_points: usize,
    /// Torque and speed samples of the optimisation per B-spline span, ≥ 2.
    pub samples_per_span: usize,
    /// Grid points of the time-optimal parameterisation, ≥ 10.
    pub grid_points: usize,
    /// Part–obstacle pairs farther than this (m) at a sample of the
    /// starting curve get no clearance row there; the dense check still
    /// covers them and adds rows where needed.
    pub activation_distance: f64,
    /// Weight `ε ≥ 0` of the smoothness term of the objective (see
    /// `problem.rs`): second differences of the control points.
    pub smoothness: f64,
    /// Clearance demanded above the margin at the optimisation's samples
    /// (m), so that the curve between samples keeps the margin itself.
    pub clearance_buffer: f64,
    /// Re-solves allowed when the dense check finds a clearance dip.
    pub extra_rounds: usize,
    /// The SQP's settings.
    pub sqp: SqpSettings,
}

impl Default for FastestSettings {
    fn default() -> Self {
        FastestSettings {
            enabled: true,
            control_points: 12,
            samples_per_span: 3,
            grid_points: 1000,
            activation_distance: 0.15,
            clearance_buffer: 0.002,
            smoothness: 1e-2,
            extra_rounds: 3,
            sqp: SqpSettings {
                max_iterations: 20,
                tol_stationarity: 1e-6,
                tol_feasibility: 1e-7,
                tol_complementarity: 1e-6,
                time_limit: 10.0,
                screen_qp_rows: true,
                ..SqpSettings::default()
            },
        }
    }
}

impl FastestSettings {
    /// Checks every field, naming the first bad one as `fastest.<field>`.
    pub fn validate(&self) -> Result<()> {
        // The upper bounds refuse sizes that would only exhaust memory or time.
        let within = |what: &str, v: usize, min: usize, max: usize| {
            if (min..=max).contains(&v) {
                Ok(())
            } else {
                Err(Error::invalid(
                    format!("fastest.{what}"),
                    format!("must be in [{min}, {max}], got {v}"),
                ))
            }
        };
        within("control_points", self.control_points, 5, 200)?;
        within("samples_per_span", self.samples_per_span, 2, 100)?;
        within("grid_points", self.grid_points, 10, 100_000)?;
        check_nonnegative("fastest.smoothness", self.smoothness)?;
        check_nonnegative("fastest.clearance_buffer", self.clearance_buffer)?;
        check_nonnegative("fastest.activation_distance", self.activation_distance)?;
        self.sqp.validate()
    }
}

/// The time law `σ(τ) = 3τ² − 2τ³` of the optimisation, on the unit time
/// `τ = t/T`, with its first two derivatives: at rest at both ends, with
/// the largest acceleration there.
pub(crate) fn blend_law(tau: f64) -> (f64, f64, f64) {
    let tau = tau.clamp(0.0, 1.0);
    (
        tau * tau * (3.0 - 2.0 * tau),
        6.0 * tau * (1.0 - tau),
        6.0 - 12.0 * tau,
    )
}

/// The unit times `τ ∈ [0, 1]` of a dense check of the blend law along a
/// curve of `spans` spans: `count + 1` even steps, and the times at which
/// the curve passes its knots. Between knots the torque is smooth, so a
/// grid of even steps misses its maximum by second-order terms only; at a
/// knot the curve's third derivative jumps and the torque can have a
/// corner, which a grid must hit exactly.
fn blend_times(spans: usize, count: usize) -> Vec<f64> {
    let mut times: Vec<f64> = (0..=count).map(|k| k as f64 / count as f64).collect();
    // σ(τ) = s has the closed-form root τ = ½ − sin(asin(1 − 2s)/3).
    times.extend((1..spans).map(|i| {
        let s = i as f64 / spans as f64;
        0.5 - ((1.0 - 2.0 * s).asin() / 3.0).sin()
    }));
    times.sort_by(f64::total_cmp);
    times
}

/// How a fastest trajectory runs along its curve.
#[derive(Debug, Clone, PartialEq)]
pub enum FastestTiming {
    /// The optimisation's own time law: `s = σ(t/T)` (continuous torques).
    Blend {
        /// `T` (s).
        duration: f64,
    },
    /// The time-optimal parameterisation of the curve (piecewise-constant
    /// path acceleration: the torques may switch abruptly).
    TimeOptimal(PathTiming),
}

/// A fastest trajectory: a B-spline curve and its time law.
#[derive(Debug, Clone, PartialEq)]
pub struct FastestTrajectory {
    /// The geometric path `q(s)`, `s ∈ [0, 1]`.
    pub path: BSplinePath,
    /// Its time law `s(t)`.
    pub timing: FastestTiming,
}

/// Evenly spaced times of the dense check of a [`FastestTiming::Blend`]
/// trajectory.
const BLEND_CHECK_TIMES: usize = 4000;

impl FastestTrajectory {
    /// Duration (s).
    pub fn duration(&self) -> f64 {
        match &self.timing {
            FastestTiming::Blend { duration } => *duration,
            FastestTiming::TimeOptimal(timing) => timing.duration(),
        }
    }

    /// Position, velocity and acceleration at time `t` (clamped to the
    /// duration).
    pub fn state(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        match &self.timing {
            FastestTiming::Blend { duration } => {
                let (sigma, d1, d2) = blend_law(t / duration);
                self.path.evaluate(sigma, q, qd, qdd);
                let (i1, i2) = (1.0 / duration, 1.0 / (duration * duration));
                for k in 0..q.len() {
                    let (c1, c2) = (qd[k], qdd[k]);
                    qd[k] = c1 * d1 * i1;
                    qdd[k] = (c2 * d1 * d1 + c1 * d2) * i2;
                }
            }
            FastestTiming::TimeOptimal(timing) => timing.state(&self.path, t, q, qd, qdd),
        }
    }

    /// The times of the dense check: for the time-optimal law,
    /// `per_interval` even steps in every interval of its grid, both ends
    /// included (the torque may jump at a grid point, so each side is
    /// sampled; the grid holds the curve's knots, see [`Retimer`]); for the
    /// blend, [`BLEND_CHECK_TIMES`] even steps and the knots
    /// ([`blend_times`]).
    fn check_times(&self, per_interval: usize) -> Vec<f64> {
        let FastestTiming::TimeOptimal(timing) = &self.timing else {
            let d = self.duration();
            return blend_times(self.path.spans(), BLEND_CHECK_TIMES)
                .into_iter()
                .map(|tau| d * tau)
                .collect();
        };
        let t = &timing.t;
        let mut times = Vec::with_capacity(t.len().saturating_sub(1) * (per_interval + 1));
        for w in t.windows(2) {
            for k in 0..=per_interval {
                let tk = w[0] + (w[1] - w[0]) * k as f64 / per_interval as f64;
                // The far end of an interval belongs to it, not the next one.
                times.push(tk.min(w[1] - (w[1] - w[0]) * 1e-9));
            }
        }
        times
    }
}

/// The fastest trajectory of a plan, or why the smoothed one stands in.
#[derive(Debug, Clone, PartialEq)]
pub struct Fastest {
    /// The trajectory when it is used (faster than the smoothed one);
    /// `None` when the plan's fastest trajectory is the smoothed one.
    pub trajectory: Option<FastestTrajectory>,
    /// The best verified candidate's time (s), NaN when there was none.
    pub candidate_time: f64,
    /// Indices of the path configurations the shortcut kept.
    pub shortcut: Vec<usize>,
    /// SQP iterations over all rounds.
    pub iterations: usize,
    /// The used trajectory's largest torque ratio on the check grid (NaN
    /// when not used).
    pub torque_ratio: f64,
    /// The used trajectory's smallest clearance (m; ∞ without obstacles,
    /// NaN when not used).
    pub clearance: f64,
    /// What was done, or why the smoothed trajectory stands in.
    pub status: String,
    /// Wall time of this stage (s).
    pub seconds: f64,
}

impl Fastest {
    /// Whether the fastest trajectory is its own (not the smoothed one).
    pub fn used(&self) -> bool {
        self.trajectory.is_some()
    }

    /// The plan's fastest time given its smoothed time.
    pub fn time(&self, smoothed_time: f64) -> f64 {
        self.trajectory
            .as_ref()
            .map_or(smoothed_time, FastestTrajectory::duration)
    }

    fn stand_in(status: String) -> Self {
        Fastest {
            trajectory: None,
            candidate_time: f64::NAN,
            shortcut: Vec::new(),
            iterations: 0,
            torque_ratio: f64::NAN,
            clearance: f64::NAN,
            status,
            seconds: 0.0,
        }
    }
}

/// The fastest trajectory through the path `configs` of `model` among
/// `scene`'s obstacles with clearance `margin`, used when faster than
/// `smoothed_time` (the plan's smoothed trajectory). Never fails: what
/// goes wrong is the status.
pub fn fastest(
    model: &Model,
    scene: Option<&Scene>,
    margin: f64,
    configs: &[Vec<f64>],
    smoothed_time: f64,
    settings: &FastestSettings,
) -> Fastest {
    let started = Instant::now();
    let mut result = if !settings.enabled {
        Fastest::stand_in("not computed (switched off): the smoothed trajectory stands in".into())
    } else if configs.len() < 2 {
        Fastest::stand_in("not computed: no path".into())
    } else {
        search(model, scene, margin, configs, smoothed_time, settings)
            .unwrap_or_else(|e| Fastest::stand_in(format!("not used: {e}")))
    };
    result.seconds = started.elapsed().as_secs_f64();
    result
}

/// Stages 1–5 of the module docs.
fn search(
    model: &Model,
    scene: Option<&Scene>,
    margin: f64,
    configs: &[Vec<f64>],
    smoothed_time: f64,
    settings: &FastestSettings,
) -> Result<Fastest> {
    settings.validate()?;
    let mut data = Data::new(model);
    let check = MotionCheck { scene, margin };
    let Some((kept, _)) = shortcut(model, &mut data, &check, configs)? else {
        return Ok(Fastest::stand_in(
            "not used: consecutive path configurations are not joined by a collision-free straight segment"
                .into(),
        ));
    };
    let waypoints: Vec<&[f64]> = kept.iter().map(|&i| configs[i].as_slice()).collect();
    let initial = polyline_spline(model.dof(), &waypoints, settings.control_points)?;
    let timer = Retimer::new(model, settings.grid_points);

    // A curve that stops on the way (a polyline's corner: the curve's
    // tangent vanishes there) is not retimed time-optimally: at a grid point
    // where the path stands still its path acceleration is unconstrained,
    // and the discretised time law is no longer close to a feasible motion.
    // The polyline's candidates and the optimisation are independent: they
    // run side by side on the plan's threads.
    let (first, optimised) = rayon::join(
        || {
            timed_candidates(
                model,
                &check,
                &timer,
                &initial,
                "shortcut polyline",
                kept.len() == 2,
            )
        },
        || optimise(model, scene, margin, &initial, settings, &mut data, &check),
    );
    let mut candidates = first?;
    let mut notes = Vec::new();
    let optimised = optimised?;
    let iterations = optimised.as_ref().map_or(0, |o| o.1);
    match optimised {
        Some((path, _, sqp_status)) => {
            candidates.extend(timed_candidates(
                model,
                &check,
                &timer,
                &path,
                "optimised curve",
                true,
            )?);
            if !sqp_status.is_empty() {
                notes.push(sqp_status);
            }
        }
        None => notes.push("optimisation not started: the polyline cannot be timed".into()),
    }
    // The first of the fastest: candidates in a fixed order, whatever the
    // threads did.
    let mut best: Option<(FastestTrajectory, Verified)> = None;
    for candidate in candidates {
        match candidate {
            Ok((trajectory, verified)) => {
                if best
                    .as_ref()
                    .is_none_or(|(b, _)| trajectory.duration() < b.duration())
                {
                    best = Some((trajectory, verified));
                }
            }
            Err(note) => notes.push(note),
        }
    }
    let segments = kept.len() - 1;
    let summary = format!(
        "shortcut through {} of {} path configurations ({segments} straight segment{}), {iterations} SQP iterations",
        kept.len(),
        configs.len(),
        if segments == 1 { "" } else { "s" }
    );
    let notes = if notes.is_empty() {
        String::new()
    } else {
        format!("; {}", notes.join("; "))
    };
    let Some((trajectory, verified)) = best else {
        let mut out = Fastest::stand_in(format!(
            "not used: no candidate passed the dense check; {summary}{notes}"
        ));
        out.shortcut = kept;
        out.iterations = iterations;
        return Ok(out);
    };
    let time = trajectory.duration();
    let mut out = Fastest {
        trajectory: None,
        candidate_time: time,
        shortcut: kept,
        iterations,
        torque_ratio: f64::NAN,
        clearance: f64::NAN,
        status: String::new(),
        seconds: 0.0,
    };
    if time < smoothed_time {
        out.status = format!("used: {time:.4} s; {summary}{notes}");
        out.torque_ratio = verified.torque_ratio;
        out.clearance = verified.clearance;
        out.trajectory = Some(trajectory);
    } else {
        out.status = format!(
            "not used: the best candidate takes {time:.4} s, no faster than the smoothed {smoothed_time:.4} s; {summary}{notes}"
        );
    }
    Ok(out)
}

/// A candidate trajectory that passed the dense check, or the note that
/// says why it was not timed or was rejected.
type Candidate = std::result::Result<(FastestTrajectory, Verified), String>;

/// `path` (called `what` in the notes) timed by its own blend law and,
/// when `retime`, time-optimally, each re-checked densely: the two timings
/// run side by side.
fn timed_candidates(
    model: &Model,
    check: &MotionCheck<'_>,
    timer: &Retimer,
    path: &BSplinePath,
    what: &str,
    retime: bool,
) -> Result<Vec<Candidate>> {
    let candidate = |optimal: bool| -> Result<Candidate> {
        let mut data = Data::new(model);
        let (law, timed) = if optimal {
            ("time-optimally", timer.time(&mut data, path))
        } else {
            ("its own time law", blend_timing(model, &mut data, path))
        };
        let trajectory = match timed {
            Ok(t) => t,
            Err(e) => return Ok(Err(format!("{what} timed {law}: not timed ({e})"))),
        };
        Ok(match verify(model, &mut data, check, &trajectory)? {
            Ok(verified) => Ok((trajectory, verified)),
            Err(why) => Err(format!("{what} timed {law}: rejected ({why})")),
        })
    };
    if !retime {
        return Ok(vec![candidate(false)?]);
    }
    let (blend, optimal) = rayon::join(|| candidate(false), || candidate(true));
    Ok(vec![blend?, optimal?])
}

/// The time-optimal parameterisation of a candidate curve, on a model
/// whose torque limits are tightened by [`TOPP_SAFETY`] so that the final
/// check passes on the true limits with room to spare. Its even grid holds
/// every knot of the curve (at least `grid_points` points, a whole number
/// per span), so the torque's corners at the knots fall on grid points,
/// where the dense check samples both sides.
struct Retimer {
    strict: Model,
    grid_points: usize,
}

/// Relative tightening of the torque limits for the time-optimal timing.
const TOPP_SAFETY: f64 = 1e-5;

impl Retimer {
    fn new(model: &Model, grid_points: usize) -> Self {
        let mut strict = model.clone();
        for joint in &mut strict.joints {
            joint.torque_limits = joint.torque_limits.map(|l| l * (1.0 - TOPP_SAFETY));
            joint.velocity_limit *= 1.0 - TOPP_SAFETY;
        }
        Retimer {
            strict,
            grid_points,
        }
    }

    fn time(&self, data: &mut Data, path: &BSplinePath) -> Result<FastestTrajectory> {
        let spans = path.spans();
        let per_span = (self.grid_points - 1).div_ceil(spans).max(1);
        let settings = ToppSettings {
            grid_points: spans * per_span + 1,
            check_per_interval: CHECK_PER_INTERVAL,
            max_tightenings: 5,
            ..ToppSettings::default()
        };
        let timing = time_optimal(&self.strict, data, path, &settings)?;
        Ok(FastestTrajectory {
            path: path.clone(),
            timing: FastestTiming::TimeOptimal(timing),
        })
    }
}

/// `path` run along the blend law as fast as the torque and speed limits
/// allow at the times of its dense check (the closed form of SPEC §3),
/// less [`TOPP_SAFETY`] so that the dense check passes between samples.
fn blend_timing(model: &Model, data: &mut Data, path: &BSplinePath) -> Result<FastestTrajectory> {
    let times = blend_times(path.spans(), BLEND_CHECK_TIMES);
    let u = largest_blend_u(model, data, path, &times)?.ok_or_else(|| Error::Infeasible {
        what: "fastest".into(),
        reason: "gravity alone exceeds a torque limit on the curve".into(),
    })?;
    Ok(FastestTrajectory {
        path: path.clone(),
        timing: FastestTiming::Blend {
            duration: 1.0 / (u * (1.0 - 2.0 * TOPP_SAFETY)).sqrt(),
        },
    })
}

/// The clamped cubic B-spline that runs exactly along the polyline
/// `waypoints`: one control point at each end, three at each corner (the
/// curve stops there), and `base - 2` more spread along the segments by
/// length, so every four consecutive control points lie on one segment.
fn polyline_spline(dof: usize, waypoints: &[&[f64]], base: usize) -> Result<BSplinePath> {
    let segments = waypoints.len() - 1;
    let lengths: Vec<f64> = waypoints
        .windows(2)
        .map(|w| {
            w[0].iter()
                .zip(w[1])
                .map(|(a, b)| (b - a).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    let total: f64 = lengths.iter().sum();
    let interior = base - 2;
    // Largest-remainder apportionment of the interior points by length.
    let mut counts: Vec<usize> = lengths
        .iter()
        .map(|l| {
            if total > 0.0 {
                (interior as f64 * l / total).floor() as usize
            } else {
                0
            }
        })
        .collect();
    let mut order: Vec<usize> = (0..segments).collect();
    order.sort_by(|&a, &b| {
        let frac = |i: usize| {
            if total > 0.0 {
                interior as f64 * lengths[i] / total - counts[i] as f64
            } else {
                0.0
            }
        };
        frac(b).total_cmp(&frac(a)).then(a.cmp(&b))
    });
    let assigned: usize = counts.iter().sum();
    for &i in order.iter().cycle().take(interior - assigned) {
        counts[i] += 1;
    }
    let mut points = Vec::with_capacity((base + 3 * segments) * dof);
    points.extend_from_slice(waypoints[0]);
    for (i, w) in waypoints.windows(2).enumerate() {
        let (a, b) = (w[0], w[1]);
        for k in 1..=counts[i] {
            let f = k as f64 / (counts[i] + 1) as f64;
            points.extend(a.iter().zip(b).map(|(x, y)| x + f * (y - x)));
        }
        let corners = if i + 1 < segments { 3 } else { 1 };
        for _ in 0..corners {
            points.extend_from_slice(b);
        }
    }
    BSplinePath::new(dof, points)
}

/// Stage 3: the minimum-time optimisation from `initial`. Returns the
/// optimised curve, the SQP iterations and a note on how the SQP ended
/// (empty when it converged), or `None` when the curve cannot be timed at
/// a uniform speed (gravity alone over a limit).
fn optimise(
    model: &Model,
    scene: Option<&Scene>,
    margin: f64,
    initial: &BSplinePath,
    settings: &FastestSettings,
    data: &mut Data,
    check: &MotionCheck<'_>,
) -> Result<Option<(BSplinePath, usize, String)>> {
    let samples = settings.samples_per_span * initial.spans() + 1;
    let sample_times: Vec<f64> = (0..samples)
        .map(|j| j as f64 / (samples - 1) as f64)
        .collect();
    let Some(u0) = largest_blend_u(model, data, initial, &sample_times)? else {
        return Ok(None);
    };
    let mut poses = initial_clearance_poses(model, data, scene, initial, samples, settings)?;
    let sqp = Sqp::new(settings.sqp.clone())?;
    let mut x: Option<Vec<f64>> = None;
    let mut iterations = 0;
    for round in 0..=settings.extra_rounds {
        let problem = MinimumTimeProblem::new(
            model,
            scene,
            margin + settings.clearance_buffer,
            initial,
            u0,
            settings.smoothness,
            samples,
            poses,
        );
        let x0 = x.take().unwrap_or_else(|| problem.start(initial));
        let result = sqp.solve(&problem, &x0)?;
        iterations += result.iterations;
        let path = problem.path(&result.x);
        let note = if result.status.is_converged() {
            String::new()
        } else {
            format!(
                "the SQP ended with {:?} after {} iterations",
                result.status, result.iterations
            )
        };
        let along = path_clearance(model, data, check, &path)?;
        match (along.dip, scene) {
            (Some((s, _)), Some(scene)) if round < settings.extra_rounds => {
                poses = problem.into_clearance_poses();
                poses.push(clearance_pose(model, data, scene, &path, s, settings)?);
                x = Some(result.x);
            }
            _ => return Ok(Some((path, iterations, note))),
        }
    }
    unreachable!("the last round returns")
}

/// The largest `u = 1/T²` of the blend law along `path` at the unit
/// `times` (the closed form of SPEC §3, and the speed
/// limits `u·ċ² ≤ q̇_max²`), or `None` when gravity alone exceeds a limit
/// or nothing moves.
fn largest_blend_u(
    model: &Model,
    data: &mut Data,
    path: &BSplinePath,
    times: &[f64],
) -> Result<Option<f64>> {
    let n = model.dof();
    let samples = times.len();
    let (mut q, mut c1, mut c2) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut a, mut g) = (vec![0.0; samples * n], vec![0.0; samples * n]);
    let mut u_speed = f64::INFINITY;
    for (j, &tau) in times.iter().enumerate() {
        let basis = timed_basis(path, tau);
        path.evaluate_with(&basis, &mut q, &mut c1, &mut c2);
        split_torque(
            model,
            data,
            &q,
            &c1,
            &c2,
            &mut a[j * n..(j + 1) * n],
            &mut g[j * n..(j + 1) * n],
        )?;
        for (k, joint) in model.joints.iter().enumerate() {
            if joint.velocity_limit.is_finite() && c1[k] != 0.0 {
                u_speed = u_speed.min((joint.velocity_limit / c1[k]).powi(2));
            }
        }
    }
    let Ok(bound) = largest_u(model, &a, &g) else {
        return Ok(None);
    };
    let u = bound.u.min(u_speed);
    Ok((u.is_finite() && u > 0.0).then_some(u))
}

/// Clearance rows at every sample of the starting curve for the pairs
/// closer than the activation distance there.
fn initial_clearance_poses(
    model: &Model,
    data: &mut Data,
    scene: Option<&Scene>,
    path: &BSplinePath,
    samples: usize,
    settings: &FastestSettings,
) -> Result<Vec<ClearancePose>> {
    let Some(scene) = scene else {
        return Ok(Vec::new());
    };
    let mut poses = Vec::new();
    for j in 0..samples {
        let pose = clearance_pose(
            model,
            data,
            scene,
            path,
            j as f64 / (samples - 1) as f64,
            settings,
        )?;
        if !pose.pairs.is_empty() {
            poses.push(pose);
        }
    }
    Ok(poses)
}

/// The clearance rows at `path(s)`: the pairs closer than the activation
/// distance there (at least the closest one).
fn clearance_pose(
    model: &Model,
    data: &mut Data,
    scene: &Scene,
    path: &BSplinePath,
    s: f64,
    settings: &FastestSettings,
) -> Result<ClearancePose> {
    let n = model.dof();
    let (mut q, mut c1, mut c2) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let basis = path.basis(s);
    path.evaluate_with(&basis, &mut q, &mut c1, &mut c2);
    let mut out = Clearances::new(scene);
    clearance(model, data, scene, &q, &mut out)?;
    let mut pairs: Vec<usize> = (0..out.pairs.len())
        .filter(|&k| out.pairs[k].distance < settings.activation_distance)
        .collect();
    if pairs.is_empty() {
        if let Some(k) = (0..out.pairs.len())
            .min_by(|&a, &b| out.pairs[a].distance.total_cmp(&out.pairs[b].distance))
        {
            pairs.push(k);
        }
    }
    Ok(ClearancePose { basis, pairs })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance of `p` from the segment `a → b`.
    fn segment_distance(p: &[f64], a: &[f64], b: &[f64]) -> f64 {
        let ab: Vec<f64> = a.iter().zip(b).map(|(x, y)| y - x).collect();
        let ap: Vec<f64> = a.iter().zip(p).map(|(x, y)| y - x).collect();
        let len2: f64 = ab.iter().map(|v| v * v).sum();
        let f = (ap.iter().zip(&ab).map(|(x, y)| x * y).sum::<f64>() / len2).clamp(0.0, 1.0);
        ap.iter()
            .zip(&ab)
            .map(|(x, y)| (x - f * y).powi(2))
            .sum::<f64>()
            .sqrt()
    }

    #[test]
    fn the_polyline_spline_runs_exactly_along_the_polyline_and_stops_at_its_corners() {
        let w: [&[f64]; 3] = [&[0.0, 0.0], &[1.0, 0.0], &[1.0, 2.0]];
        let path = polyline_spline(2, &w, 12).unwrap();
        assert_eq!(path.control_point_count(), 12 + 3);
        let (mut q, mut dq, mut ddq) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        let mut corner_distance = f64::INFINITY;
        for k in 0..=10_000 {
            path.evaluate(k as f64 / 10_000.0, &mut q, &mut dq, &mut ddq);
            let d = segment_distance(&q, w[0], w[1]).min(segment_distance(&q, w[1], w[2]));
            assert!(
                d < 1e-12,
                "off the polyline by {d} at s = {}",
                k as f64 / 1e4
            );
            corner_distance = corner_distance.min(((q[0] - 1.0).powi(2) + q[1].powi(2)).sqrt());
        }
        // The curve reaches the corner (its speed vanishes there, so the
        // samples bunch up around it).
        assert!(corner_distance < 1e-6, "{corner_distance}");
        path.evaluate(0.0, &mut q, &mut dq, &mut ddq);
        assert_eq!(q, [0.0, 0.0]);
        path.evaluate(1.0, &mut q, &mut dq, &mut ddq);
        assert!((q[0] - 1.0).abs() < 1e-12 && (q[1] - 2.0).abs() < 1e-12);
    }

    #[test]
    fn the_blend_law_starts_and_ends_at_rest() {
        assert_eq!(blend_law(0.0), (0.0, 0.0, 6.0));
        let (s, d1, d2) = blend_law(1.0);
        assert_eq!((s, d1, d2), (1.0, 0.0, -6.0));
        let h = 1e-6;
        for k in 1..10 {
            let t = k as f64 / 10.0;
            let (a, b) = (blend_law(t + h), blend_law(t - h));
            assert!(((a.0 - b.0) / (2.0 * h) - blend_law(t).1).abs() < 1e-8);
            assert!(((a.1 - b.1) / (2.0 * h) - blend_law(t).2).abs() < 1e-6);
        }
    }

    #[test]
    fn bad_settings_are_named_errors() {
        let bad = [
            FastestSettings {
                control_points: 4,
                ..Default::default()
            },
            FastestSettings {
                control_points: 10_000,
                ..Default::default()
            },
            FastestSettings {
                samples_per_span: 1,
                ..Default::default()
            },
            FastestSettings {
                grid_points: 3,
                ..Default::default()
            },
            FastestSettings {
                clearance_buffer: f64::NAN,
                ..Default::default()
            },
            FastestSettings {
                activation_distance: -1.0,
                ..Default::default()
            },
        ];
        for (settings, field) in bad.iter().zip([
            "fastest.control_points",
            "fastest.control_points",
            "fastest.samples_per_span",
            "fastest.grid_points",
            "fastest.clearance_buffer",
            "fastest.activation_distance",
        ]) {
            let e = settings.validate().unwrap_err().to_string();
            assert!(e.contains(field), "{e} does not name {field}");
        }
        assert!(FastestSettings::default().validate().is_ok());
    }

    #[test]
    fn polylines_are_timed_and_pass_the_dense_check() {
        let model = Model::puma560();
        let mut data = Data::new(&model);
        let a = [0.0, 0.7854, -3.1416, 0.0, 0.7854, 0.0];
        let b = [0.3, 0.6, -3.0, 0.0, 0.7, 0.0];
        let c = [0.6, 0.5, -2.9, 0.0, 0.6, 0.0];
        let check = MotionCheck {
            scene: None,
            margin: 0.0,
        };
        // With a corner: along the blend law (the curve stops at the corner).
        let corner = polyline_spline(6, &[&a, &b, &c], 12).unwrap();
        let timed = blend_timing(&model, &mut data, &corner).unwrap();
        let verified = verify(&model, &mut data, &check, &timed).unwrap();
        assert!(verified.is_ok(), "{verified:?}");
        // A straight segment, time-optimally: within 1 % of the straight
        // line's own time-optimal timing on a fine grid (the same curve,
        // parameterised unevenly, so the grid's discretisation differs).
        let line = polyline_spline(6, &[&a, &c], 12).unwrap();
        let timed = Retimer::new(&model, 1000).time(&mut data, &line).unwrap();
        let verified = verify(&model, &mut data, &check, &timed).unwrap();
        assert!(verified.is_ok(), "{verified:?}");
        let straight = crate::trajectory::StraightPath::new(&model, &a, &c).unwrap();
        let reference = time_optimal(
            &model,
            &mut data,
            &straight,
            &ToppSettings {
                grid_points: 1000,
                ..Default::default()
            },
        )
        .unwrap()
        .duration();
        assert!(
            timed.duration() <= 1.01 * reference,
            "{} vs {reference}",
            timed.duration()
        );
        assert!(
            timed.duration() >= 0.99 * reference,
            "{} vs {reference}",
            timed.duration()
        );
    }
}
