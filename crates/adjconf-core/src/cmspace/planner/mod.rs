//! The minimax planner: the public problem, options and results, and
//! [`plan`], which runs every strategy through its stages:
//!
//! 1. `search`: an exhaustive scan of the plain profile family (no
//!    obstacle-peak split) on a grid of the boundary strategy's free
//!    variables, in order of increasing peak force, then the project's SQP
//!    on the epigraph from the best distinct grid points, first on the
//!    plain variables, then with the obstacle-peak variables;
//! 2. `strategy`: the minimax problem those stages solve (the path of a
//!    point, its phase peaks and constraint rows);
//! 3. `check`: the dense re-check on the robot and the sampled result
//!    (`options`: the options and their checks).

mod check;
mod explore;
mod options;
mod rows;
mod scan;
mod search;
mod strategy;

pub use check::SearchReport;
pub use options::CmOptions;
pub use rows::{CONTINUITY_TOLERANCE, CONTINUITY_WINDOW};

use super::maps::CmMaps;
use super::minimax;
use super::path::{CmPath, Switch, ViaPoint};
use super::space::{Boundary, CmSpace, GoalParity, Parity};
use crate::cancel::Cancel;
use crate::collision::Polygon;
use crate::error::{check_finite, check_positive, Error, Result};
use crate::model::{Model, Planar2rParams};
use rayon::prelude::*;
use strategy::StrategyProblem;

/// Shortest motion the planner accepts (s).
pub const MIN_DURATION: f64 = 1e-6;

/// A CM-space task: move the planar 2R robot from a configuration to a
/// configuration whose end point is `goal_point`, in `duration` seconds,
/// at rest at both ends.
#[derive(Debug, Clone, PartialEq)]
pub struct CmProblem {
    /// The robot.
    pub params: Planar2rParams,
    /// Convex polygons of the scene.
    pub obstacles: Vec<Polygon>,
    /// Start joint angles `(θ1, θ2)` (rad); must not be singular.
    pub start: [f64; 2],
    /// The end point to reach (m).
    pub goal_point: [f64; 2],
    /// Which configurations of the goal point are accepted.
    pub goal_parity: GoalParity,
    /// Duration of the motion (s).
    pub duration: f64,
}

/// Which way a strategy goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StrategyKind {
    /// Stay in one parity (one sub-path `A → E`).
    Stay(Parity),
    /// Change parity on a boundary (`A → C → E`).
    Switch(Boundary),
}

impl StrategyKind {
    /// `elbow-up`, `elbow-down`, `inner` or `outer`.
    pub fn name(self) -> &'static str {
        match self {
            StrategyKind::Stay(p) => p.name(),
            StrategyKind::Switch(b) => b.name(),
        }
    }

    /// The four strategies in report order.
    pub const ALL: [StrategyKind; 4] = [
        StrategyKind::Stay(Parity::ElbowUp),
        StrategyKind::Stay(Parity::ElbowDown),
        StrategyKind::Switch(Boundary::Inner),
        StrategyKind::Switch(Boundary::Outer),
    ];
}

/// Sampled trajectory of a strategy (`N` samples).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CmSamples {
    /// Time (s).
    pub t: Vec<f64>,
    /// CM position (m).
    pub cm: Vec<[f64; 2]>,
    /// CM velocity (m/s).
    pub cm_velocity: Vec<[f64; 2]>,
    /// CM acceleration (m/s²).
    pub cm_acceleration: Vec<[f64; 2]>,
    /// Joint angles (rad, continuous).
    pub q: Vec<[f64; 2]>,
    /// Joint velocities (rad/s).
    pub qd: Vec<[f64; 2]>,
    /// Joint accelerations (rad/s²).
    pub qdd: Vec<[f64; 2]>,
    /// Joint torques by inverse dynamics (N·m).
    pub tau: Vec<[f64; 2]>,
    /// The map of each sample.
    pub parity: Vec<Parity>,
    /// Arm clearance of each sample (m).
    pub clearance: Vec<f64>,
}

/// The result of one strategy.
#[derive(Debug, Clone, PartialEq)]
pub struct CmStrategy {
    /// Which strategy.
    pub kind: StrategyKind,
    /// Whether a collision-free path was found (dense re-check passed).
    pub feasible: bool,
    /// Why the strategy is infeasible, if it is.
    pub reason: Option<String>,
    /// Peak base reaction force `M·max‖c̈‖` (N).
    pub peak_force: f64,
    /// Peak CM acceleration `max‖c̈‖` (m/s²).
    pub peak_acceleration: f64,
    /// Durations of the sub-paths (s).
    pub segment_times: Vec<f64>,
    /// The boundary point `C`, its time and tangent speed.
    pub switch: Option<Switch>,
    /// The joint velocities just before and just after `C`
    /// ([`CmPath::crossing_joint_velocities`]): equal with
    /// [`CmOptions::continuous_crossing`], else they jump.
    pub crossing_joint_velocities: Option<[[f64; 2]; 2]>,
    /// Via points where the y-motion splits.
    pub via_points: Vec<ViaPoint>,
    /// Smallest arm clearance on the dense re-check (m).
    pub min_clearance: f64,
    /// The free variables found by the minimax.
    pub free_variables: Vec<f64>,
    /// The constraint sampling of the final optimisation (for
    /// [`strategy_merit`]).
    pub optimisation: Sampling,
    /// The resolution and outcome of the scan that started the search
    /// (`None` when the strategy does not apply).
    pub search: Option<SearchReport>,
    /// The CM path (profiles), when one was found.
    pub path: Option<CmPath>,
    /// The sampled trajectory (empty without a path).
    pub samples: CmSamples,
}

/// The goal point seen in one parity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoalConfig {
    /// Joint angles of that parity.
    pub q: [f64; 2],
    /// Its CM point.
    pub cm: [f64; 2],
    /// Its arm clearance (m; ≈ 0 when the end point touches an obstacle).
    pub clearance: f64,
}

/// Everything [`plan`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct CmPlan {
    /// The robot's CM space.
    pub space: CmSpace,
    /// The obstacles' CM images.
    pub maps: CmMaps,
    /// The start configuration.
    pub start: [f64; 2],
    /// The start CM point `A`.
    pub start_cm: [f64; 2],
    /// The start parity.
    pub start_parity: Parity,
    /// The goal per parity (`[elbow-up, elbow-down]`).
    pub goal: [GoalConfig; 2],
    /// The parities accepted at the goal.
    pub goal_parity: GoalParity,
    /// Whether a single map was used.
    pub single_map: bool,
    /// The motion's duration (s).
    pub duration: f64,
    /// One entry per [`StrategyKind::ALL`].
    pub strategies: Vec<CmStrategy>,
    /// Index of the feasible strategy with the smallest peak force.
    pub best: Option<usize>,
}

impl CmPlan {
    /// The best strategy, if any is feasible.
    pub fn best_strategy(&self) -> Option<&CmStrategy> {
        self.best.map(|i| &self.strategies[i])
    }

    /// The strategy named `name`.
    pub fn strategy(&self, name: &str) -> Option<&CmStrategy> {
        self.strategies.iter().find(|s| s.name() == name)
    }
}

/// Where the optimisation reads a path's constraints: `samples + 1`
/// equally spaced instants per sub-path, plus the instants (fractions of
/// each sub-path's duration) where a dense re-check found a violation.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Sampling {
    /// Intervals per sub-path.
    pub samples: usize,
    /// Extra instants per sub-path, as fractions of its duration.
    pub witnesses: Vec<Vec<f64>>,
}

impl StrategyKind {
    /// The parities of the sub-paths of this strategy from a start of
    /// parity `start`: one for a stay, the start's then the other for a
    /// boundary change.
    fn parities(self, start: Parity) -> Vec<Parity> {
        match self {
            StrategyKind::Stay(p) => vec![p],
            StrategyKind::Switch(_) => vec![start, start.other()],
        }
    }
}

/// What the strategies share: the robot, the scene, the options and the
/// task's ends, checked once.
pub(super) struct Context<'a> {
    pub(super) space: &'a CmSpace,
    pub(super) model: &'a Model,
    pub(super) obstacles: &'a [Polygon],
    pub(super) options: &'a CmOptions,
    pub(super) duration: f64,
    /// The start configuration and its CM point `A`.
    pub(super) start: [f64; 2],
    pub(super) a: [f64; 2],
    pub(super) start_parity: Parity,
    /// The goal per parity (`[elbow-up, elbow-down]`).
    pub(super) goal: [GoalConfig; 2],
    pub(super) goal_parity: GoalParity,
    /// Polled between units of the search: once set, the search stops.
    pub(super) cancel: &'a Cancel,
}

impl<'a> Context<'a> {
    /// Checks the task and the options (errors name the field) and finds
    /// the start's parity and both goal configurations.
    pub(super) fn new(
        problem: &'a CmProblem,
        options: &'a CmOptions,
        space: &'a CmSpace,
        model: &'a Model,
        cancel: &'a Cancel,
    ) -> Result<Context<'a>> {
        options.validate()?;
        check_finite("start", &problem.start)?;
        check_finite("goal_point", &problem.goal_point)?;
        check_positive("duration", problem.duration)?;
        // Below it the search (its crossing time kept about 1e-7 s from
        // either end of the motion) would build sub-paths of negative
        // duration.
        if problem.duration < MIN_DURATION {
            return Err(Error::invalid(
                "duration",
                format!(
                    "must be >= {MIN_DURATION} s (the planner's time resolution), got {}",
                    problem.duration
                ),
            ));
        }
        let start_parity = space.parity(problem.start).ok_or_else(|| {
            Error::invalid(
                "start",
                "θ2 is 0 or π: the start lies on a singular boundary, its parity is undefined",
            )
        })?;
        let start_clearance = space.clearance(&problem.obstacles, problem.start);
        if start_clearance < -options.contact_tolerance {
            return Err(Error::invalid(
                "start",
                format!("the start configuration collides (clearance {start_clearance:.4} m)"),
            ));
        }
        let mut goal = [GoalConfig {
            q: [0.0; 2],
            cm: [0.0; 2],
            clearance: 0.0,
        }; 2];
        for p in Parity::BOTH {
            let q = space.end_point_inverse("goal_point", problem.goal_point, p)?;
            goal[p.index()] = GoalConfig {
                q,
                cm: space.cm(q),
                clearance: space.clearance(&problem.obstacles, q),
            };
        }
        Ok(Context {
            space,
            model,
            obstacles: &problem.obstacles,
            options,
            duration: problem.duration,
            start: problem.start,
            a: space.cm(problem.start),
            start_parity,
            goal,
            goal_parity: problem.goal_parity,
            cancel,
        })
    }

    /// Clearance of the CM point `c` in the map of `parity`.
    pub(super) fn clearance(&self, c: [f64; 2], parity: Parity) -> f64 {
        self.space
            .clearance(self.obstacles, self.space.inverse_clamped(c, parity))
    }

    /// Signed distance of `c` into the annulus (negative outside): its
    /// distance to the nearer singular circle.
    pub(super) fn annulus_margin(&self, c: [f64; 2]) -> f64 {
        let r = c[0].hypot(c[1]);
        (r - self.space.inner_radius()).min(self.space.outer_radius() - r)
    }

    /// Why strategy `kind` does not apply to this task, if it does not:
    /// the start's or the goal's parity, a colliding goal configuration,
    /// a single map.
    fn not_applicable(&self, kind: StrategyKind) -> Option<String> {
        let parities = kind.parities(self.start_parity);
        let end = *parities.last().expect("one parity at least");
        if let StrategyKind::Stay(p) = kind {
            if p != self.start_parity {
                return Some(format!("the start is {}", self.start_parity.name()));
            }
        }
        if !self.goal_parity.allows(end) {
            return Some(format!(
                "ends {} but the goal must be {}",
                end.name(),
                self.goal_parity.name()
            ));
        }
        let goal_clear = self.clearance(self.goal[end.index()].cm, end);
        if goal_clear < -self.options.contact_tolerance {
            return Some(format!(
                "the {} goal configuration collides (clearance {goal_clear:.3} m)",
                end.name()
            ));
        }
        if self.options.single_map && matches!(kind, StrategyKind::Switch(_)) {
            return Some("a single CM map never changes parity".into());
        }
        None
    }
}

/// Plans every strategy of `problem` and picks the best.
///
/// Errors name the field for non-finite input, a duration that is not
/// positive, a start on a singular boundary or in collision, a goal point out
/// of reach (its CM outside the annulus) and bad options.
pub fn plan(problem: &CmProblem, options: &CmOptions) -> Result<CmPlan> {
    plan_cancellable(problem, options, &Cancel::new())
}

/// [`plan`] that stops with [`Error::Cancelled`] soon after `cancel` is
/// set (the search polls it between grid points and between polishes).
pub fn plan_cancellable(
    problem: &CmProblem,
    options: &CmOptions,
    cancel: &Cancel,
) -> Result<CmPlan> {
    let space = CmSpace::new(&problem.params)?;
    let model = Model::planar2r(&problem.params)?;
    let ctx = Context::new(problem, options, &space, &model, cancel)?;
    let maps = CmMaps::build(&space, &problem.obstacles, options.grid);
    cancel.check("cmspace.plan")?;
    // The strategies are independent: solved in parallel, kept in report
    // order; each is deterministic on its own, so the plan does not depend
    // on the thread count.
    let strategies: Vec<CmStrategy> = StrategyKind::ALL
        .par_iter()
        .map(|&kind| plan_strategy(&ctx, kind))
        .collect::<Result<_>>()?;
    // A cancelled search ends its strategies early: none of them stands.
    cancel.check("cmspace.plan")?;
    let best = strategies
        .iter()
        .enumerate()
        .filter(|(_, s)| s.feasible)
        .min_by(|a, b| a.1.peak_force.total_cmp(&b.1.peak_force))
        .map(|(i, _)| i);
    Ok(CmPlan {
        start_cm: ctx.a,
        space: space.clone(),
        maps,
        start: problem.start,
        start_parity: ctx.start_parity,
        goal: ctx.goal,
        goal_parity: problem.goal_parity,
        single_map: options.single_map,
        duration: problem.duration,
        strategies,
        best,
    })
}

/// One strategy: applicability, the search, the dense re-check, the
/// sampled result.
fn plan_strategy(ctx: &Context<'_>, kind: StrategyKind) -> Result<CmStrategy> {
    if let Some(why) = ctx.not_applicable(kind) {
        return Ok(CmStrategy::infeasible(kind, why));
    }
    let found = match search::search(ctx, kind) {
        Ok(found) => found,
        Err(why) => return Ok(CmStrategy::infeasible(kind, why)),
    };
    let mut out = CmStrategy::from_path(ctx, kind, &found.path)?;
    out.free_variables = found.solution.z.clone();
    out.optimisation = found.sampling.clone();
    out.min_clearance = found.check.min_clearance;
    out.search = Some(found.report);
    let torque = check::torque_excess(ctx, &out.samples);
    if found.solution.violation > 0.0 {
        out.reason = Some(format!(
            "no path found that meets every constraint (total violation {:.3e})",
            found.solution.violation
        ));
    } else if let Some(why) = found.check.failure.as_ref() {
        out.reason = Some(why.to_string());
    } else if let Some(why) = torque {
        out.reason = Some(why);
    } else {
        out.feasible = true;
    }
    Ok(out)
}

/// The minimax merit `(√max_k f_k, Σ max(0, −g_j))` of the free variables
/// `z` of strategy `kind` with the constraint sampling `sampling`, as the
/// planner evaluates it (`z` of length 3 for a boundary strategy is the
/// plain family, 9 adds the obstacle-peak variables); `Ok(None)` when `z`
/// defines no path or the strategy does not apply (start or goal parity).
/// For checking optimality.
pub fn strategy_merit(
    problem: &CmProblem,
    options: &CmOptions,
    kind: StrategyKind,
    z: &[f64],
    sampling: &Sampling,
) -> Result<Option<(f64, f64)>> {
    let space = CmSpace::new(&problem.params)?;
    let model = Model::planar2r(&problem.params)?;
    let never = Cancel::new();
    let ctx = Context::new(problem, options, &space, &model, &never)?;
    if ctx.not_applicable(kind).is_some() {
        return Ok(None);
    }
    let splits = match kind {
        StrategyKind::Stay(_) => true,
        StrategyKind::Switch(_) => z.len() > strategy::PLAIN_SWITCH_VARS,
    };
    let mut sp = StrategyProblem::new(&ctx, kind, splits);
    sp.sampling = sampling.clone();
    sp.continuous_crossing = options.continuous_crossing;
    sp.lo = vec![f64::NEG_INFINITY; z.len()];
    sp.hi = vec![f64::INFINITY; z.len()];
    Ok(minimax::merit(&sp, z))
}
