//! The whole planner: validate the task, grow the configuration space, find
//! the minimum-time path and its three trajectories: the chain of
//! rest-to-rest cubics, the smoothed spline and the fastest (SPEC §3–4).

use super::fastest::{fastest, Fastest, FastestSettings};
use super::graph::{expand_until, ConfigurationSpace, StepResult};
use super::grid::{Grid, Neighbourhood};
use super::report::PlanReport;
use super::smooth::{smooth, Smoothing};
use super::step::{
    solve_adjacent, verify_connection, AdjacentSettings, LeverScratch, StepContext, StepStatus,
};
use crate::algorithm::{gravity_torque, rnea, Data};
use crate::cancel::Cancel;
use crate::collision::{in_collision, Scene};
use crate::error::{check_count, check_positive, Error, Result};
use crate::model::Model;
use crate::trajectory::{RestToRestCubic, TorqueSamples};
use std::time::Instant;

/// An adjacent-configuration planning task (a scenario's `[task]`).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanTask {
    /// Start configuration.
    pub start: Vec<f64>,
    /// Goal configuration.
    pub goal: Vec<f64>,
    /// Cells `N_x, N_y, N_z` of the prism.
    pub cells: [usize; 3],
    /// 6- or 26-neighbourhood.
    pub neighbourhood: Neighbourhood,
    /// The step problem's settings (weights, samples, margin, r_min, SQP).
    pub step: AdjacentSettings,
    /// Worker threads (0 = all cores). The plan does not depend on it.
    pub threads: usize,
    /// Settings of the fastest trajectory (SPEC §4 c).
    pub fastest: FastestSettings,
    /// Wall-time limit of the graph (s, `> 0`; ∞ = none): at the limit the
    /// plan ends with the nodes, edges and path found so far and its report
    /// says [`PlanReport::time_limit_reached`].
    pub time_limit: f64,
}

/// Most lattice nodes `(N_x+1)(N_y+1)(N_z+1)` of a plan: each node may
/// cost an optimisation of about a millisecond and holds a configuration,
/// so a larger lattice would run for hours and hold gigabytes.
pub const MAX_PLAN_NODES: usize = 1_000_000;

/// Most worker threads of a plan: more threads than cores is no faster,
/// and each one reserves its own stack.
pub const MAX_THREADS: usize = 1024;

/// Checks that `cells` gives at most [`MAX_PLAN_NODES`] lattice nodes
/// (without overflowing on the way), naming `task.cells`.
pub fn check_cells(cells: &[usize; 3]) -> Result<()> {
    let nodes = cells
        .iter()
        .try_fold(1usize, |acc, &c| {
            c.checked_add(1).and_then(|m| acc.checked_mul(m))
        })
        .filter(|&n| n <= MAX_PLAN_NODES);
    match nodes {
        Some(_) => Ok(()),
        None => Err(Error::invalid(
            "task.cells",
            format!(
                "{cells:?} gives more than {MAX_PLAN_NODES} lattice nodes (N_x+1)(N_y+1)(N_z+1); \
                 each node may be an optimisation and holds a configuration: use fewer cells"
            ),
        )),
    }
}

impl PlanTask {
    /// Checks the sizes (lattice nodes, threads, torque samples) and the
    /// step settings before anything is allocated from them; errors name
    /// the field and the limit.
    pub fn validate(&self) -> Result<()> {
        check_cells(&self.cells)?;
        check_count(
            "solver.threads",
            self.threads,
            0,
            MAX_THREADS,
            "more threads than cores is no faster and each reserves a stack; 0 = all cores",
        )?;
        self.step.validate()
    }
}

/// A planning run's result.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The expanded configuration space.
    pub space: ConfigurationSpace,
    /// The minimum-time path (node numbers), if the goal was reached.
    pub path: Option<Vec<usize>>,
    /// The time of each edge of the path (s).
    pub path_edge_times: Vec<f64>,
    /// The smoothed trajectory (SPEC §4 b) and whether it is used.
    pub smoothing: Smoothing,
    /// The fastest trajectory (SPEC §4 c) and whether it is used.
    pub fastest: Fastest,
    /// The seed's Table 2 and more.
    pub report: PlanReport,
}

/// A trajectory sampled in time: `t` (N), and `q`, `qd`, `qdd`, `tau`
/// (row-major N × n).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SampledTrajectory {
    /// Sample times (s).
    pub t: Vec<f64>,
    /// Positions.
    pub q: Vec<f64>,
    /// Velocities.
    pub qd: Vec<f64>,
    /// Accelerations.
    pub qdd: Vec<f64>,
    /// Joint torques (inverse dynamics).
    pub tau: Vec<f64>,
}

/// Checks a start or goal configuration: limits, collisions, gravity torque.
fn check_endpoint(
    model: &Model,
    data: &mut Data,
    scene: Option<&Scene>,
    what: &str,
    q: &[f64],
) -> Result<()> {
    model.check_within_limits(what, q, 0.0)?;
    if let Some(scene) = scene {
        if in_collision(model, data, scene, q)? {
            return Err(Error::invalid(
                what,
                "the configuration collides with an obstacle",
            ));
        }
    }
    let mut g = vec![0.0; model.dof()];
    gravity_torque(model, data, q, &mut g)?;
    for (k, (gk, joint)) in g.iter().zip(&model.joints).enumerate() {
        let [lo, hi] = joint.torque_limits;
        if *gk > hi || *gk < lo {
            return Err(Error::Infeasible {
                what: format!("{what}[{k}]"),
                reason: format!(
                    "holding the pose takes {gk:.3} N·m at joint '{}', outside [{lo}, {hi}]",
                    joint.name
                ),
            });
        }
    }
    Ok(())
}

/// The time of a valid cubic between two stored configurations, or
/// `None`: the motion passes the same SPEC §3 verification as a step
/// ([`verify_motion`](super::step::verify_motion)) but for the target
/// (condition 2 on the significant points, the limits, the torques, the
/// clearance along the whole motion). Only the verdict and the time are
/// kept, so [`verify_connection`] may prove the clearance by lever bounds
/// instead of running the motion-check policy.
fn connection_time(ctx: &StepContext<'_>, a: &[f64], b: &[f64]) -> Result<Option<f64>> {
    let mut data = Data::new(ctx.model);
    let mut samples = TorqueSamples::new(ctx.settings.torque_samples, ctx.model.dof())?;
    let from = ctx.significant_positions(&mut data, a)?;
    // The lever verdict's buffers, one set per worker thread for all its
    // connections (they grow to a motion's size once).
    thread_local! {
        static SCRATCH: std::cell::RefCell<LeverScratch> = Default::default();
    }
    SCRATCH.with(|scratch| {
        let scratch = &mut scratch.borrow_mut();
        Ok(verify_connection(ctx, &mut data, &mut samples, scratch, a, &from, b)?.map(|t| t.time))
    })
}

/// Plans `task` for `model` among the obstacles of `scene`; `progress` is
/// called after each expansion level with `(level, attempts so far)`.
pub fn plan(
    model: &Model,
    scene: Option<&Scene>,
    task: &PlanTask,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Plan> {
    plan_cancellable(model, scene, task, progress, &Cancel::new())
}

/// [`plan`] that stops with [`Error::Cancelled`] soon after `cancel` is
/// set: attempts and connections not yet started are skipped (each one
/// running finishes, a few milliseconds), and no later stage starts.
pub fn plan_cancellable(
    model: &Model,
    scene: Option<&Scene>,
    task: &PlanTask,
    progress: &(dyn Fn(usize, usize) + Sync),
    cancel: &Cancel,
) -> Result<Plan> {
    let started = Instant::now();
    let deadline = checked_deadline(task, started)?;
    let ctx = StepContext::new(model, scene, task.step.clone())?;
    let space = grow_space(&ctx, model, scene, task, progress, cancel, deadline)?;
    cancel.check("plan")?;
    let shortest = space.shortest_path();
    let (path, path_edge_times) = match shortest {
        Some((nodes, times)) => (Some(nodes), times),
        None => (None, Vec::new()),
    };
    let path_time = path.as_ref().map(|_| path_edge_times.iter().sum());
    // The graph's time ends here: smoothing is timed on its own.
    let planning_seconds = started.elapsed().as_secs_f64();
    let configs = configurations_along(&space, path.as_deref());
    let smoothing = smooth(&ctx, &configs, &path_edge_times);
    cancel.check("plan")?;
    let smoothed_time = smoothing.time(path_time.unwrap_or(f64::INFINITY));
    let fastest =
        fastest_on_the_plans_threads(model, scene, task, &configs, smoothed_time, cancel)?;
    let mut report = PlanReport::new(
        &space,
        path_time,
        path_edge_times.len(),
        planning_seconds,
        &smoothing,
    );
    cancel.check("plan")?;
    report.record_fastest(&fastest);
    report.warnings = model.warnings.clone();
    Ok(Plan {
        space,
        path,
        path_edge_times,
        smoothing,
        fastest,
        report,
    })
}

/// Checks the task (its sizes and time limit) before anything is
/// allocated from it; returns the graph's deadline, if any.
fn checked_deadline(task: &PlanTask, started: Instant) -> Result<Option<Instant>> {
    if task.time_limit.is_nan() || task.time_limit <= 0.0 {
        return Err(Error::invalid(
            "solver.time_limit",
            format!("must be > 0 seconds, got {}", task.time_limit),
        ));
    }
    task.validate()?;
    Ok(task
        .time_limit
        .is_finite()
        .then(|| started + std::time::Duration::from_secs_f64(task.time_limit.min(1e9))))
}

/// The configuration space of `task`: its endpoints checked, its grid
/// laid between their tracked points, grown by adjacent steps and
/// connections until the deadline or a cancellation.
fn grow_space(
    ctx: &StepContext<'_>,
    model: &Model,
    scene: Option<&Scene>,
    task: &PlanTask,
    progress: &(dyn Fn(usize, usize) + Sync),
    cancel: &Cancel,
    deadline: Option<Instant>,
) -> Result<ConfigurationSpace> {
    let mut data = Data::new(model);
    check_endpoint(model, &mut data, scene, "task.start", &task.start)?;
    check_endpoint(model, &mut data, scene, "task.goal", &task.goal)?;
    let start_point = ctx.tracked_position(&mut data, &task.start)?;
    let goal_point = ctx.tracked_position(&mut data, &task.goal)?;
    let grid = Grid::new(start_point, goal_point, task.cells, task.neighbourhood)?;
    grid.check_r_min(task.step.r_min)?;
    let step = |q_from: &[f64], _from: usize, to: usize| -> StepResult {
        if cancel.is_cancelled() {
            // Unsolved, so the expansion ends; the caller's check replaces the plan.
            return StepResult::unsolved(q_from, StepStatus::Error("cancelled".into()), 0.0);
        }
        let target = grid.point(to);
        solve_adjacent(ctx, q_from, &target, &task.goal)
            .unwrap_or_else(|e| StepResult::unsolved(q_from, StepStatus::Error(e.to_string()), 0.0))
    };
    let connect = |a: &[f64], b: &[f64]| {
        if cancel.is_cancelled() {
            return None;
        }
        connection_time(ctx, a, b).ok().flatten()
    };
    expand_until(
        &grid,
        &task.start,
        &task.goal,
        task.threads,
        step,
        connect,
        progress,
        deadline,
    )
}

/// The fastest stage on a pool of the plan's threads (as the graph was
/// grown), its SQP polling the plan's token each iteration.
fn fastest_on_the_plans_threads(
    model: &Model,
    scene: Option<&Scene>,
    task: &PlanTask,
    configs: &[Vec<f64>],
    smoothed_time: f64,
    cancel: &Cancel,
) -> Result<Fastest> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(task.threads)
        .build()
        .map_err(|e| Error::invalid("solver.threads", e.to_string()))?;
    let mut settings = task.fastest.clone();
    settings.sqp.cancel = Some(cancel.clone());
    Ok(pool.install(|| {
        fastest(
            model,
            scene,
            task.step.margin,
            configs,
            smoothed_time,
            &settings,
        )
    }))
}

/// The configurations stored at the nodes of `path`, in order.
fn configurations_along(space: &ConfigurationSpace, path: Option<&[usize]>) -> Vec<Vec<f64>> {
    path.into_iter()
        .flatten()
        .filter_map(|&node| space.configurations[node].clone())
        .collect()
}

impl Plan {
    /// The path's configurations, in order.
    pub fn path_configurations(&self) -> Vec<Vec<f64>> {
        configurations_along(&self.space, self.path.as_deref())
    }

    /// The path as its chain of rest-to-rest cubics (SPEC §4 a), sampled
    /// at `t = 0, dt, 2·dt, …` and at its end, with inverse-dynamics
    /// torques.
    pub fn trajectory(&self, model: &Model, dt: f64) -> Result<SampledTrajectory> {
        self.chain_samples(model, dt, &Cancel::new())
    }

    fn chain_samples(&self, model: &Model, dt: f64, cancel: &Cancel) -> Result<SampledTrajectory> {
        let configs = self.path_configurations();
        let pieces = configs.len().saturating_sub(1);
        let durations = &self.path_edge_times[..pieces.min(self.path_edge_times.len())];
        sample_pieces(model, durations, dt, cancel, |k, s, q, qd, qdd| {
            let cubic = RestToRestCubic {
                from: &configs[k],
                to: &configs[k + 1],
            };
            cubic.sample(s, durations[k], q, qd, qdd);
            Ok(())
        })
    }

    /// The smoothed trajectory (SPEC §4 b), sampled like
    /// [`Plan::trajectory`]: the spline when [`Smoothing::used`], else the
    /// chain of rest-to-rest cubics itself (see [`Smoothing::status`] for
    /// why).
    pub fn smoothed_trajectory(&self, model: &Model, dt: f64) -> Result<SampledTrajectory> {
        self.smoothed_samples(model, dt, &Cancel::new())
    }

    fn smoothed_samples(
        &self,
        model: &Model,
        dt: f64,
        cancel: &Cancel,
    ) -> Result<SampledTrajectory> {
        match &self.smoothing.spline {
            Some(spline) => sample_pieces(
                model,
                spline.intervals(),
                dt,
                cancel,
                |k, s, q, qd, qdd| match spline.piece(k) {
                    Some(piece) => piece.sample(s, q, qd, qdd),
                    None => Ok(()),
                },
            ),
            None => self.chain_samples(model, dt, cancel),
        }
    }

    /// The fastest trajectory (SPEC §4 c), sampled like
    /// [`Plan::trajectory`]: its own when [`Fastest::used`], else the
    /// smoothed trajectory (see [`Fastest::status`] for why).
    pub fn fastest_trajectory(&self, model: &Model, dt: f64) -> Result<SampledTrajectory> {
        self.fastest_samples(model, dt, &Cancel::new())
    }

    fn fastest_samples(
        &self,
        model: &Model,
        dt: f64,
        cancel: &Cancel,
    ) -> Result<SampledTrajectory> {
        match &self.fastest.trajectory {
            Some(fast) => {
                sample_pieces(model, &[fast.duration()], dt, cancel, |_, s, q, qd, qdd| {
                    fast.state(s * fast.duration(), q, qd, qdd);
                    Ok(())
                })
            }
            None => self.smoothed_samples(model, dt, cancel),
        }
    }

    /// One of the three trajectories, sampled like [`Plan::trajectory`].
    pub fn sampled(
        &self,
        model: &Model,
        kind: TrajectoryKind,
        dt: f64,
    ) -> Result<SampledTrajectory> {
        self.sampled_cancellable(model, kind, dt, &Cancel::new())
    }

    /// [`Plan::sampled`] that stops with [`Error::Cancelled`] once
    /// `cancel` is set (polled every few thousand samples).
    pub fn sampled_cancellable(
        &self,
        model: &Model,
        kind: TrajectoryKind,
        dt: f64,
        cancel: &Cancel,
    ) -> Result<SampledTrajectory> {
        match kind {
            TrajectoryKind::Chain => self.chain_samples(model, dt, cancel),
            TrajectoryKind::Smoothed => self.smoothed_samples(model, dt, cancel),
            TrajectoryKind::Fastest => self.fastest_samples(model, dt, cancel),
        }
    }

    /// The times at which the smoothed trajectory passes the path's
    /// configurations (its knots; the edge boundaries of (a) when the
    /// spline is not used). Empty without a path.
    pub fn smoothed_knot_times(&self) -> Vec<f64> {
        if let Some(spline) = &self.smoothing.spline {
            return spline.knots().to_vec();
        }
        if self.path.is_none() {
            return Vec::new();
        }
        std::iter::once(0.0)
            .chain(self.path_edge_times.iter().scan(0.0, |t, h| {
                *t += h;
                Some(*t)
            }))
            .collect()
    }
}

/// The three trajectories of a plan (SPEC §4 a–c).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrajectoryKind {
    /// The chain of rest-to-rest cubics along the path.
    Chain,
    /// The smoothed C² spline (or the chain when it is not used).
    Smoothed,
    /// The fastest trajectory (or the smoothed one when it is not used).
    Fastest,
}

impl std::str::FromStr for TrajectoryKind {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "chain" => Ok(TrajectoryKind::Chain),
            "smoothed" => Ok(TrajectoryKind::Smoothed),
            "fastest" => Ok(TrajectoryKind::Fastest),
            other => Err(Error::invalid(
                "kind",
                format!("must be \"chain\", \"smoothed\" or \"fastest\", got {other:?}"),
            )),
        }
    }
}

/// Most samples one call returns: beyond this, `dt` is too small for the
/// trajectory's duration (the arrays would take gigabytes).
pub const MAX_TRAJECTORY_SAMPLES: usize = 2_000_000;

/// Samples between two polls of the cancellation flag (a few milliseconds).
const CANCEL_POLL_SAMPLES: usize = 4096;

/// Samples consecutive pieces of durations `durations` at `t = 0, dt,
/// 2·dt, …` and at the end, with inverse-dynamics torques; `sample(k, s,
/// q, qd, qdd)` evaluates piece `k` at its normalised time `s`.
fn sample_pieces(
    model: &Model,
    durations: &[f64],
    dt: f64,
    cancel: &Cancel,
    sample: impl Fn(usize, f64, &mut [f64], &mut [f64], &mut [f64]) -> Result<()>,
) -> Result<SampledTrajectory> {
    check_positive("dt", dt)?;
    let total: f64 = durations.iter().sum();
    let steps = (total / dt).floor();
    if steps.is_nan() || steps >= MAX_TRAJECTORY_SAMPLES as f64 {
        return Err(Error::invalid(
            "dt",
            format!(
                "{dt} s over {total:.4} s would give more than {MAX_TRAJECTORY_SAMPLES} samples"
            ),
        ));
    }
    let n = model.dof();
    let mut times: Vec<f64> = (0..=steps as usize).map(|i| i as f64 * dt).collect();
    if durations.is_empty() {
        times.clear();
    } else if times
        .last()
        .is_some_and(|&t| total - t > 1e-12 * total.max(1.0))
    {
        times.push(total);
    }
    let mut out = SampledTrajectory {
        t: Vec::with_capacity(times.len()),
        q: Vec::with_capacity(times.len() * n),
        qd: Vec::with_capacity(times.len() * n),
        qdd: Vec::with_capacity(times.len() * n),
        tau: Vec::with_capacity(times.len() * n),
    };
    let mut data = Data::new(model);
    let (mut q, mut qd, mut qdd, mut tau) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut k, mut t0) = (0, 0.0);
    for (i, &t) in times.iter().enumerate() {
        if i % CANCEL_POLL_SAMPLES == 0 {
            cancel.check("trajectory")?;
        }
        // Advance to the piece holding t (the last one holds the end).
        while k + 1 < durations.len() && t >= t0 + durations[k] {
            t0 += durations[k];
            k += 1;
        }
        let s = if durations[k] > 0.0 {
            ((t - t0) / durations[k]).clamp(0.0, 1.0)
        } else {
            1.0
        };
        sample(k, s, &mut q, &mut qd, &mut qdd)?;
        rnea(model, &mut data, &q, &qd, &qdd, &mut tau)?;
        out.t.push(t);
        out.q.extend_from_slice(&q);
        out.qd.extend_from_slice(&qd);
        out.qdd.extend_from_slice(&qdd);
        out.tau.extend_from_slice(&tau);
    }
    Ok(out)
}
