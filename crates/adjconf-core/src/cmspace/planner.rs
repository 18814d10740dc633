//! The minimax planner: strategies, their free variables, the dense
//! collision re-check on the robot and the sampled results.

use super::maps::{boundary_clearance, CmMaps};
use super::minimax::{self, MinimaxProblem};
use super::path::{CmPath, CmSegment, PathSample, Switch, ViaPoint};
use super::space::{Boundary, CmSpace, GoalParity, Parity};
use crate::algorithm::{rnea, Data};
use crate::collision::Polygon;
use crate::error::{check_finite, Error, Result};
use crate::model::{Model, Planar2rParams};
use rayon::prelude::*;
use std::f64::consts::PI;
use std::ops::ControlFlow;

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

/// Options of [`plan`].
#[derive(Debug, Clone, PartialEq)]
pub struct CmOptions {
    /// Grid nodes per axis of the CM maps.
    pub grid: usize,
    /// Output samples over the motion (the junctions are added).
    pub samples: usize,
    /// Samples of the dense collision re-check on the robot.
    pub check_samples: usize,
    /// Path samples per sub-path inside the optimisation.
    pub opt_samples: usize,
    /// Starting points per boundary strategy (multi-start).
    pub starts: usize,
    /// Evaluation budget per start of the optimiser.
    pub budget: usize,
    /// Keep a single CM map: the planner never changes parity, so only the
    /// strategy that stays in the start's parity is tried and a goal of the
    /// other parity is reported infeasible (the planner the seed warns of).
    pub single_map: bool,
    /// Clearance accepted as contact (m): the goal may touch an obstacle.
    pub contact_tolerance: f64,
    /// Smallest radial CM acceleration `|r̈|` (m/s²) away from the boundary
    /// at the crossing point `C`. The path must curve away from the
    /// boundary; at `r̈ = 0` the joint accelerations would be unbounded.
    pub crossing_radial_acceleration: f64,
    /// Make the joint velocities continuous through the boundary point `C`:
    /// the radial CM acceleration must be continuous there (and not switch
    /// next to it), since the joint velocities at `C` follow from it. The
    /// bang-bang paths of the seed leave it free, so by default `q̇` jumps
    /// by a finite amount at `C`; asking for continuity costs peak force
    /// (docs/cmspace.md).
    pub continuous_crossing: bool,
}

impl Default for CmOptions {
    fn default() -> Self {
        CmOptions {
            grid: 121,
            samples: 401,
            check_samples: 4001,
            opt_samples: 24,
            starts: 8,
            budget: 1000,
            single_map: false,
            contact_tolerance: 1e-9,
            crossing_radial_acceleration: 0.5,
            continuous_crossing: false,
        }
    }
}

impl CmOptions {
    /// Checks the options; errors name the field.
    pub fn validate(&self) -> Result<()> {
        for (what, v, min) in [
            ("options.grid", self.grid, 8),
            ("options.samples", self.samples, 2),
            ("options.check_samples", self.check_samples, 2),
            ("options.opt_samples", self.opt_samples, 4),
            ("options.starts", self.starts, 1),
            ("options.budget", self.budget, 10),
        ] {
            if v < min {
                return Err(Error::invalid(what, format!("must be >= {min}, got {v}")));
            }
        }
        if !(self.crossing_radial_acceleration.is_finite()
            && self.crossing_radial_acceleration >= 0.0)
        {
            return Err(Error::invalid(
                "options.crossing_radial_acceleration",
                format!(
                    "must be finite and >= 0, got {}",
                    self.crossing_radial_acceleration
                ),
            ));
        }
        if !(self.contact_tolerance.is_finite() && self.contact_tolerance >= 0.0) {
            return Err(Error::invalid(
                "options.contact_tolerance",
                format!("must be finite and >= 0, got {}", self.contact_tolerance),
            ));
        }
        Ok(())
    }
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
    /// `elbow-up`, `elbow-down`, `inner`, `outer`.
    pub name: &'static str,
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
    /// Path samples per sub-path of the final optimisation (for
    /// [`strategy_merit`]).
    pub optimisation_samples: usize,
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
        self.strategies.iter().find(|s| s.name == name)
    }
}

/// What the strategies share.
struct Context<'a> {
    space: &'a CmSpace,
    obstacles: &'a [Polygon],
    options: &'a CmOptions,
    duration: f64,
    a: [f64; 2],
    single_map: bool,
}

impl Context<'_> {
    /// Clearance of the CM point `c` in the map of `parity`.
    fn clearance(&self, c: [f64; 2], parity: Parity) -> f64 {
        self.space
            .clearance(self.obstacles, self.space.inverse_clamped(c, parity))
    }

    /// [`Context::clearance`] with the elbow and end point of the
    /// configuration checked.
    fn clearance_and_points(&self, c: [f64; 2], parity: Parity) -> (f64, [[f64; 2]; 2]) {
        let q = self.space.inverse_clamped(c, parity);
        let points = [self.space.elbow(q), self.space.end_point(q)];
        (
            self.space.clearance_of_links(self.obstacles, points),
            points,
        )
    }

    /// Signed distance of `c` into the annulus (negative outside).
    fn annulus_margin(&self, c: [f64; 2]) -> f64 {
        let r = c[0].hypot(c[1]);
        (r - self.space.inner_radius()).min(self.space.outer_radius() - r)
    }
}

/// The minimax problem of one strategy.
struct StrategyProblem<'a> {
    ctx: &'a Context<'a>,
    kind: StrategyKind,
    /// Parity of each sub-path.
    parities: Vec<Parity>,
    /// The goal CM point `E`.
    e: [f64; 2],
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// Samples per sub-path used in the optimisation.
    samples: usize,
    /// Whether the joint velocities must be continuous through `C`
    /// ([`crossing_continuity`]); set for the polish only (see the finals
    /// in `plan_strategy`).
    continuous_crossing: bool,
}

/// Free variables of a sub-path's split: x-fraction of `B` between the
/// ends, `y_B`, `v_yB`.
const SPLIT_VARS: usize = 3;

impl StrategyProblem<'_> {
    fn vmax(&self) -> f64 {
        4.0 * self.ctx.space.outer_radius() / self.ctx.duration
    }

    /// The path of the free variables `z`, `None` when they define none.
    fn path(&self, z: &[f64]) -> Option<CmPath> {
        let t = self.ctx.duration;
        let a = self.ctx.a;
        match self.kind {
            StrategyKind::Stay(p) => {
                let via = split(a, self.e, &z[0..SPLIT_VARS]);
                let seg = CmSegment::new((a, [0.0; 2]), (self.e, [0.0; 2]), 0.0, t, p, via)?;
                Some(CmPath {
                    segments: vec![seg],
                    switch: None,
                })
            }
            StrategyKind::Switch(b) => {
                let (tc, phi, v) = (z[0], z[1], z[2]);
                let r = self.ctx.space.radius(b);
                let c = [r * phi.cos(), r * phi.sin()];
                let vc = [-v * phi.sin(), v * phi.cos()];
                let s1 = CmSegment::new(
                    (a, [0.0; 2]),
                    (c, vc),
                    0.0,
                    tc,
                    self.parities[0],
                    split(a, c, &z[3..3 + SPLIT_VARS]),
                )?;
                let s2 = CmSegment::new(
                    (c, vc),
                    (self.e, [0.0; 2]),
                    tc,
                    t - tc,
                    self.parities[1],
                    split(c, self.e, &z[3 + SPLIT_VARS..3 + 2 * SPLIT_VARS]),
                )?;
                Some(CmPath {
                    segments: vec![s1, s2],
                    switch: Some(Switch {
                        boundary: b,
                        time: tc,
                        point: c,
                        tangent_speed: v,
                    }),
                })
            }
        }
    }
}

/// The via point of a split: `u = (λ, y_B, v_yB)`, `x_B` at the fraction
/// `λ` between the ends' abscissae; no split when the ends share their
/// abscissa (the x-motion could not set the time at `B`).
fn split(from: [f64; 2], to: [f64; 2], u: &[f64]) -> Option<(f64, f64, f64)> {
    if (to[0] - from[0]).abs() < 1e-6 {
        return None;
    }
    Some((from[0] + u[0] * (to[0] - from[0]), u[1], u[2]))
}

impl MinimaxProblem for StrategyProblem<'_> {
    type Candidate = CmPath;

    fn dim(&self) -> usize {
        self.lo.len()
    }

    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (self.lo.clone(), self.hi.clone())
    }

    fn candidate(&self, z: &[f64]) -> Option<CmPath> {
        self.path(z)
    }

    fn phases(&self, path: &CmPath, out: &mut Vec<f64>) {
        for seg in &path.segments {
            seg.phase_peaks_squared(out);
        }
    }

    fn constraints(
        &self,
        path: &CmPath,
        sink: &mut dyn FnMut(f64) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let last_segment = path.segments.len() - 1;
        for (k, seg) in path.segments.iter().enumerate() {
            let dt = seg.duration / self.samples as f64;
            let stray = seg.peak_acceleration() * dt * dt / 8.0;
            let mut prev: Option<OptSample> = None;
            for i in 0..=self.samples {
                let tl = seg.duration * i as f64 / self.samples as f64;
                let (c, _, _) = seg.state(tl);
                let radius = c[0].hypot(c[1]);
                let (clr, points) = self.ctx.clearance_and_points(c, seg.parity);
                if let Some(OptSample {
                    c: c0,
                    radius: radius0,
                    clearance: clr0,
                    points: points0,
                }) = prev
                {
                    // Between two samples a link point moves at most the
                    // largest displacement of the links' ends, so the
                    // clearance on the interval is at least the mean of the
                    // ends' minus half of it. The last interval ends in
                    // contact at the goal: ends only. (The goal's own
                    // clearance is fixed, ≈ 0 in contact, and not a
                    // constraint on the free variables.)
                    let moved = points
                        .iter()
                        .zip(&points0)
                        .map(|(p, p0)| (p[0] - p0[0]).hypot(p[1] - p0[1]))
                        .fold(0.0, f64::max);
                    let bound = if k == last_segment && i == self.samples {
                        clr0
                    } else {
                        0.5 * (clr0 + clr - moved)
                    };
                    // Touching an obstacle at the goal is allowed, no more.
                    sink(bound + self.ctx.options.contact_tolerance)?;
                    // Inside the annulus on the whole interval: the path
                    // strays from the chord between two samples by at most
                    // a·Δt²/8, and the chord's distances to the circles are
                    // exact. The intervals at the boundary point C are
                    // covered by the curvature constraints below.
                    let at_c = path.switch.is_some()
                        && ((k == 0 && i == self.samples) || (k == 1 && i == 1));
                    if !at_c {
                        let outer = self.ctx.space.outer_radius() - radius0.max(radius);
                        let inner = origin_segment_distance(c0, c) - self.ctx.space.inner_radius();
                        sink(outer.min(inner) - stray + 1e-9)?;
                    }
                }
                prev = Some(OptSample {
                    c,
                    radius,
                    clearance: clr,
                    points,
                });
            }
        }
        if let (Some(sw), Some(sides)) = (path.switch, path.crossing_states()) {
            // Tangent at C, the path must curve away from the boundary on both
            // sides: r̈ = (c·c̈ + v²)/r ≥ 0 on the inner circle, ≤ 0 on the outer.
            let sign = match sw.boundary {
                Boundary::Inner => 1.0,
                Boundary::Outer => -1.0,
            };
            let r = self.ctx.space.radius(sw.boundary);
            let rdd = sides.map(|(c, cd, cdd)| {
                (c[0] * cdd[0] + c[1] * cdd[1] + cd[0] * cd[0] + cd[1] * cd[1]) / r
            });
            for side in rdd {
                // Strictly away: with r̈ → 0 the crossing joint velocity
                // √(r·r̈/(L1·L2)) vanishes and q̈ grows like |t − t_C|^(−1/2).
                sink((sign * side - self.ctx.options.crossing_radial_acceleration) * 1e-2)?;
            }
            if self.continuous_crossing {
                crossing_continuity(path, sw, rdd, sink)?;
            }
        }
        ControlFlow::Continue(())
    }
}

/// One optimisation sample of a sub-path, kept for the interval to the next.
#[derive(Clone, Copy)]
struct OptSample {
    /// CM point.
    c: [f64; 2],
    /// Its distance from the base.
    radius: f64,
    /// Arm clearance there.
    clearance: f64,
    /// Elbow and end point.
    points: [[f64; 2]; 2],
}

/// The constraints of [`CmOptions::continuous_crossing`] on a path through
/// `C` with the one-sided radial accelerations `rdd = [r̈(C⁻), r̈(C⁺)]`.
///
/// At the singular point `θ̇2² = ‖c‖·r̈/(L1·L2)` (see
/// [`CmPath::crossing_joint_velocities`]), so the joint velocities are
/// continuous through `C` exactly when `r̈` is: `r̈(C⁻) = r̈(C⁺)` to a
/// relative [`CONTINUITY_TOLERANCE`]. The one-sided limits describe the
/// motion near `C` only if no bang-bang switch changes the radial part of the
/// CM acceleration right next to it (a switch 40 ns before `C`, which the
/// optimiser produces when a profile is nearly case 1, moves the velocity
/// jump there and squeezes it into a joint-acceleration spike), so the
/// radial acceleration must also stay within the tolerance over a window of
/// [`CONTINUITY_WINDOW`] of each sub-path on either side.
fn crossing_continuity(
    path: &CmPath,
    sw: Switch,
    rdd: [f64; 2],
    sink: &mut dyn FnMut(f64) -> ControlFlow<()>,
) -> ControlFlow<()> {
    let r = sw.point[0].hypot(sw.point[1]);
    let radial = |a: [f64; 2]| (sw.point[0] * a[0] + sw.point[1] * a[1]) / r;
    let [before, after] = [&path.segments[0], &path.segments[1]];
    let drift = |seg: &CmSegment, edge: f64, inside: f64| {
        radial(seg.state(inside).2) - radial(seg.state(edge).2)
    };
    let tol = CONTINUITY_TOLERANCE * rdd[0].abs().max(rdd[1].abs());
    for gap in [
        rdd[0] - rdd[1],
        drift(
            before,
            before.duration,
            (1.0 - CONTINUITY_WINDOW) * before.duration,
        ),
        drift(after, 0.0, CONTINUITY_WINDOW * after.duration),
    ] {
        // |gap| ≤ tol as two inequalities, scaled like the curvature rows.
        sink((tol - gap) * 1e-2)?;
        sink((tol + gap) * 1e-2)?;
    }
    ControlFlow::Continue(())
}

/// Relative tolerance on the radial acceleration's continuity at `C`: the
/// joint velocities there go as `√r̈`, so they then agree to half of it
/// (0.05 %).
pub const CONTINUITY_TOLERANCE: f64 = 1e-3;

/// The window on each side of `C`, as a fraction of the sub-path's
/// duration, over which the radial CM acceleration may not switch.
pub const CONTINUITY_WINDOW: f64 = 0.02;

/// Plans every strategy of `problem` and picks the best.
///
/// Errors name the field for non-finite input, a duration that is not
/// positive, a start on a singular boundary or in collision, a goal point out
/// of reach (its CM outside the annulus) and bad options.
pub fn plan(problem: &CmProblem, options: &CmOptions) -> Result<CmPlan> {
    options.validate()?;
    let space = CmSpace::new(&problem.params)?;
    check_finite("start", &problem.start)?;
    check_finite("goal_point", &problem.goal_point)?;
    if !(problem.duration.is_finite() && problem.duration > 0.0) {
        return Err(Error::invalid(
            "duration",
            format!("must be finite and > 0, got {}", problem.duration),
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
    let maps = CmMaps::build(&space, &problem.obstacles, options.grid);
    let model = Model::planar2r(&problem.params)?;
    let ctx = Context {
        space: &space,
        obstacles: &problem.obstacles,
        options,
        duration: problem.duration,
        a: space.cm(problem.start),
        single_map: options.single_map,
    };
    // The strategies are independent: solved in parallel, kept in report
    // order, so the plan does not depend on the thread count.
    let strategies: Vec<CmStrategy> = StrategyKind::ALL
        .par_iter()
        .map(|&kind| {
            plan_strategy(
                &ctx,
                &model,
                kind,
                problem.start,
                start_parity,
                &goal,
                problem.goal_parity,
            )
        })
        .collect::<Result<_>>()?;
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
        start_parity,
        goal,
        goal_parity: problem.goal_parity,
        single_map: options.single_map,
        duration: problem.duration,
        strategies,
        best,
    })
}

fn infeasible(kind: StrategyKind, reason: String) -> CmStrategy {
    CmStrategy {
        kind,
        name: kind.name(),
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
        optimisation_samples: 0,
        path: None,
        samples: CmSamples::default(),
    }
}

fn plan_strategy(
    ctx: &Context<'_>,
    model: &Model,
    kind: StrategyKind,
    start: [f64; 2],
    start_parity: Parity,
    goal: &[GoalConfig; 2],
    goal_parity: GoalParity,
) -> Result<CmStrategy> {
    let (parities, end_parity) = match kind {
        StrategyKind::Stay(p) => {
            if p != start_parity {
                return Ok(infeasible(
                    kind,
                    format!("the start is {}", start_parity.name()),
                ));
            }
            (vec![p], p)
        }
        StrategyKind::Switch(_) => (
            vec![start_parity, start_parity.other()],
            start_parity.other(),
        ),
    };
    if !goal_parity.allows(end_parity) {
        return Ok(infeasible(
            kind,
            format!(
                "ends {} but the goal must be {}",
                end_parity.name(),
                match goal_parity {
                    GoalParity::ElbowUp => "elbow-up",
                    GoalParity::ElbowDown => "elbow-down",
                    GoalParity::Any => "any",
                }
            ),
        ));
    }
    let g = goal[end_parity.index()];
    let goal_clear = ctx.clearance(g.cm, end_parity);
    if goal_clear < -ctx.options.contact_tolerance {
        return Ok(infeasible(
            kind,
            format!(
                "the {} goal configuration collides (clearance {goal_clear:.3} m)",
                end_parity.name()
            ),
        ));
    }
    if ctx.single_map && matches!(kind, StrategyKind::Switch(_)) {
        return Ok(infeasible(
            kind,
            "a single CM map never changes parity".into(),
        ));
    }
    let e = g.cm;
    let rout = ctx.space.outer_radius();
    let t = ctx.duration;
    let mut sp = StrategyProblem {
        ctx,
        kind,
        parities,
        e,
        lo: Vec::new(),
        hi: Vec::new(),
        samples: ctx.options.opt_samples,
        continuous_crossing: false,
    };
    let vmax = sp.vmax();
    let split_lo = [0.02, -1.5 * rout, -vmax];
    let split_hi = [0.98, 1.5 * rout, vmax];
    let mut starts: Vec<Vec<f64>> = Vec::new();
    let mut windows: Vec<(Vec<f64>, Vec<f64>)> = Vec::new();
    match kind {
        StrategyKind::Stay(_) => {
            let lo = split_lo.to_vec();
            let hi = split_hi.to_vec();
            let z = no_split_guess(ctx.a, [0.0; 2], e, [0.0; 2], t);
            starts.push(z.to_vec());
            windows.push((lo, hi));
        }
        StrategyKind::Switch(b) => {
            let r = ctx.space.radius(b);
            let free: Vec<f64> = boundary_clearance(ctx.space, ctx.obstacles, b, 360)
                .into_iter()
                .filter(|(_, c)| *c > 0.0)
                .map(|(phi, _)| phi)
                .collect();
            if free.is_empty() {
                return Ok(infeasible(
                    kind,
                    format!("the whole {} boundary collides", b.name()),
                ));
            }
            for phi0 in boundary_starts(&free, ctx.a, e, ctx.options.starts) {
                let c = [r * phi0.cos(), r * phi0.sin()];
                let tangent = [-phi0.sin(), phi0.cos()];
                let d_ac = (c[0] - ctx.a[0]).hypot(c[1] - ctx.a[1]);
                let d_ce = (e[0] - c[0]).hypot(e[1] - c[1]);
                let tc = (t * d_ac / (d_ac + d_ce)).clamp(0.2 * t, 0.8 * t);
                // Tangent direction that heads from A towards E.
                let dir = tangent[0] * (e[0] - ctx.a[0]) + tangent[1] * (e[1] - ctx.a[1]);
                for (sign, tc, d1, d2) in [
                    (1.0, tc, 0.0, 0.0),
                    (-1.0, tc, 0.0, 0.0),
                    (1.0, 0.7 * t, 0.0, 0.0),
                    (1.0, 0.3 * t, 0.0, 0.0),
                    (1.0, tc, 1.0, 0.0),
                    (1.0, tc, -1.0, 0.0),
                    (1.0, tc, 0.0, 1.0),
                    (1.0, tc, 0.0, -1.0),
                ] {
                    let v = sign * dir.signum() * (d_ac + d_ce) / t;
                    let vc = [v * tangent[0], v * tangent[1]];
                    let mut z = vec![tc, phi0, v];
                    // Via points nudged up or down (by a quarter of the
                    // annulus' width) let some starts go around an image.
                    let nudge = 0.25 * (rout - ctx.space.inner_radius());
                    let mut s1 = no_split_guess(ctx.a, [0.0; 2], c, vc, tc);
                    s1[1] += d1 * nudge;
                    let mut s2 = no_split_guess(c, vc, e, [0.0; 2], t - tc);
                    s2[1] += d2 * nudge;
                    z.extend(s1);
                    z.extend(s2);
                    let mut lo = vec![0.05 * t, phi0 - PI / 2.0, -vmax];
                    let mut hi = vec![0.95 * t, phi0 + PI / 2.0, vmax];
                    for _ in 0..2 {
                        lo.extend(split_lo);
                        hi.extend(split_hi);
                    }
                    starts.push(z);
                    windows.push((lo, hi));
                }
            }
        }
    }
    // Multi-start: a short run from every start (each with its own bounds
    // window), then the full budget and the polish for the two best; the
    // best polished one wins. (The SQP of the polish decides the final
    // value, and the derivative-free ranking before it misjudged which of
    // the two it would finish lower in 2 of 17 perturbed doggett runs.)
    // In parallel; the result does not depend on the thread count: every
    // start is solved alone and the ranking is stable.
    let within = |i: usize| StrategyProblem {
        lo: windows[i].0.clone(),
        hi: windows[i].1.clone(),
        parities: sp.parities.clone(),
        ..sp
    };
    let mut scout: Vec<(minimax::MinimaxSolution, usize)> = starts
        .par_iter()
        .enumerate()
        .map(|(i, z0)| (minimax::solve(&within(i), z0, ctx.options.budget / 6), i))
        .collect();
    scout.sort_by(|a, b| rank(&a.0).total_cmp(&rank(&b.0)));
    scout.truncate(2);
    let continuous = ctx.options.continuous_crossing && matches!(kind, StrategyKind::Switch(_));
    let finals: Vec<(minimax::MinimaxSolution, usize)> = scout
        .into_par_iter()
        .map(|(s0, i)| {
            let mut local = within(i);
            let mut sol = minimax::solve(&local, &s0.z, ctx.options.budget);
            if continuous {
                // Continuity at C is one more equality. The multi-start
                // finds the basins of the problem without it and the SQP
                // meets it from there: imposed on the derivative-free
                // stages, which cannot follow so narrow a valley, it cost
                // far more peak force (docs/cmspace.md).
                local.continuous_crossing = true;
                sol = minimax::MinimaxSolution::at(&local, &sol.z);
            }
            polish(&local, &mut sol, ctx.options.budget);
            (sol, i)
        })
        .collect();
    let Some((mut sol, wi)) = finals
        .into_iter()
        .min_by(|a, b| rank(&a.0).total_cmp(&rank(&b.0)))
    else {
        return Ok(infeasible(kind, "no starting point".into()));
    };
    sp = StrategyProblem {
        continuous_crossing: continuous,
        ..within(wi)
    };
    // Dense re-check on the robot; when it fails, optimise again with a
    // four times denser path sampling once.
    let mut path = sp.path(&sol.z);
    let mut checked = path.as_ref().map(|p| dense_check(ctx, p));
    if sol.violation <= 0.0 && checked.as_ref().is_some_and(|(_, v)| v.is_err()) {
        sp.samples *= 4;
        sol = minimax::solve(&sp, &sol.z, ctx.options.budget);
        polish(&sp, &mut sol, ctx.options.budget);
        path = sp.path(&sol.z);
        checked = path.as_ref().map(|p| dense_check(ctx, p));
    }
    let (Some(path), Some((min_clearance, checked))) = (path, checked) else {
        return Ok(infeasible(kind, "the optimiser found no path".into()));
    };
    let mut out = sampled(ctx, model, kind, &path, start)?;
    out.free_variables = sol.z.clone();
    out.optimisation_samples = sp.samples;
    out.min_clearance = min_clearance;
    if sol.violation > 0.0 {
        out.reason = Some(format!(
            "no path found that meets every constraint: clearance, CM space{} \
             (total violation {:.3e})",
            match (kind, sp.continuous_crossing) {
                (StrategyKind::Stay(_), _) => "",
                (_, false) => ", curvature at C",
                (_, true) => ", curvature and continuity at C",
            },
            sol.violation
        ));
    } else if let Err(why) = checked {
        out.reason = Some(why);
    } else {
        out.feasible = true;
    }
    Ok(out)
}

/// The SQP on the epigraph NLP from the derivative-free optimum, then a
/// short derivative-free pass again (the SQP stops at KKT points of the
/// sampled constraints, the pass removes what the sampling's kinks leave),
/// repeated while the pass still finds more than [`POLISH_GAIN`]: when it
/// finds nothing, the next SQP would start where this one ended. From an
/// infeasible point (or one that misses only the continuity at `C`, see
/// [`CmOptions::continuous_crossing`]) the SQP is the attempt to restore
/// feasibility.
fn polish(sp: &StrategyProblem<'_>, sol: &mut minimax::MinimaxSolution, budget: usize) {
    for _ in 0..3 {
        let z = minimax::polish_with_sqp(sp, &sol.z).unwrap_or_else(|| sol.z.clone());
        let from = minimax::MinimaxSolution::at(sp, &z);
        let again = minimax::solve(sp, &z, budget / 2);
        if rank(&again) >= rank(sol) {
            break;
        }
        // (While the SQP's point is infeasible the pass works on that.)
        let gained = from.violation > 0.0 || from.value - again.value > POLISH_GAIN * from.value;
        *sol = again;
        if !gained {
            break;
        }
    }
    let last = minimax::refine(sp, &sol.z, budget);
    if rank(&last) < rank(sol) {
        *sol = last;
    }
}

/// Relative gain of a derivative-free pass after the SQP below which the
/// polish stops alternating: far below what the plan reports (0.01 N of
/// tens of newtons), and what a further SQP pass gained on the doggett
/// scene (about 1e-12) did not pay for its 50 iterations.
const POLISH_GAIN: f64 = 1e-6;

/// Orders solutions: feasible first, then by value (infeasible ones by
/// violation).
fn rank(s: &minimax::MinimaxSolution) -> Rank {
    Rank {
        infeasible: s.violation > 0.0,
        measure: if s.violation > 0.0 {
            s.violation
        } else {
            s.value
        },
    }
}

/// See [`rank`]; compared feasibility first, the measure with
/// `total_cmp` (so a NaN cannot stop a sort).
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd)]
struct Rank {
    infeasible: bool,
    measure: f64,
}

impl Rank {
    fn total_cmp(&self, other: &Rank) -> std::cmp::Ordering {
        self.infeasible
            .cmp(&other.infeasible)
            .then(self.measure.total_cmp(&other.measure))
    }
}

/// `(λ, y_B, v_yB)` reproducing the unsplit profile (the split at mid-x).
fn no_split_guess(a: [f64; 2], va: [f64; 2], c: [f64; 2], vc: [f64; 2], t: f64) -> [f64; 3] {
    let x = crate::trajectory::bang_bang::BangBang::new_unchecked(a[0], va[0], c[0], vc[0], t);
    let y = crate::trajectory::bang_bang::BangBang::new_unchecked(a[1], va[1], c[1], vc[1], t);
    let xb = 0.5 * (a[0] + c[0]);
    let tb = x.time_at_position(xb).unwrap_or(t / 2.0);
    [0.5, y.position(tb), y.velocity(tb)]
}

/// Starting angles on a boundary: the free angles nearest to `A`'s and
/// `E`'s polar angles and their bisector, then the free arcs' middles.
fn boundary_starts(free: &[f64], a: [f64; 2], e: [f64; 2], n: usize) -> Vec<f64> {
    let nearest = |phi: f64| {
        *free
            .iter()
            .min_by(|x, y| {
                super::space::wrap(**x - phi)
                    .abs()
                    .total_cmp(&super::space::wrap(**y - phi).abs())
            })
            .unwrap()
    };
    let pa = a[1].atan2(a[0]);
    let pe = e[1].atan2(e[0]);
    let mid = pa + super::space::wrap(pe - pa) / 2.0;
    let mut out: Vec<f64> = Vec::new();
    let push = |phi: f64, out: &mut Vec<f64>| {
        if out
            .iter()
            .all(|o: &f64| super::space::wrap(o - phi).abs() > 0.05)
        {
            out.push(phi);
        }
    };
    for phi in [mid, pa, pe] {
        push(nearest(phi), &mut out);
    }
    // Then free angles spread evenly around the circle.
    for i in 0..free.len() {
        let phi = free[(i * 7919) % free.len()];
        if out.len() >= n {
            break;
        }
        if out
            .iter()
            .all(|o: &f64| super::space::wrap(o - phi).abs() > PI / n as f64)
        {
            out.push(phi);
        }
    }
    out.truncate(n);
    out
}

fn check_times(path: &CmPath, n: usize) -> Vec<f64> {
    let t = path.duration();
    let mut times: Vec<f64> = (0..n).map(|i| t * i as f64 / (n - 1) as f64).collect();
    times.extend(path.segments.iter().skip(1).map(|s| s.start_time));
    times.extend(path.segments.iter().filter_map(|s| s.via.map(|v| v.time)));
    times.sort_by(f64::total_cmp);
    times.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    times
}

/// The dense re-check of a path on the robot: the smallest arm clearance
/// over the check samples (contact allowed), and `Err(why)` when the path
/// leaves the annulus or collides.
fn dense_check(ctx: &Context<'_>, path: &CmPath) -> (f64, std::result::Result<(), String>) {
    let mut min = f64::INFINITY;
    let mut outside: Option<(f64, f64)> = None;
    for t in check_times(path, ctx.options.check_samples) {
        let (c, _, _) = path.state(t);
        let ring = ctx.annulus_margin(c);
        if outside.is_none() && ring < -1e-6 * ctx.space.outer_radius() {
            outside = Some((t, -ring));
        }
        min = min.min(ctx.clearance(c, path.segments[path.segment_at(t)].parity));
    }
    let verdict = if let Some((t, by)) = outside {
        Err(format!(
            "the path leaves the CM space by {by:.2e} m at t = {t:.4} s"
        ))
    } else if min >= -ctx.options.contact_tolerance {
        Ok(())
    } else {
        Err(format!(
            "the dense re-check on the robot fails (clearance {min:.4} m)"
        ))
    };
    (min, verdict)
}

fn sampled(
    ctx: &Context<'_>,
    model: &Model,
    kind: StrategyKind,
    path: &CmPath,
    start: [f64; 2],
) -> Result<CmStrategy> {
    let times = check_times(path, ctx.options.samples);
    let samples: Vec<PathSample> = path.sample(ctx.space, &times, start);
    let mut data = Data::new(model);
    let mut out = CmSamples::default();
    for s in &samples {
        let [q, qd, qdd] = s.joints;
        let mut tau = [0.0; 2];
        rnea(model, &mut data, &q, &qd, &qdd, &mut tau)?;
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
        kind,
        name: kind.name(),
        feasible: false,
        reason: None,
        peak_force: ctx.space.total_mass * peak,
        peak_acceleration: peak,
        segment_times: path.segments.iter().map(|s| s.duration).collect(),
        switch: path.switch,
        crossing_joint_velocities: path.crossing_joint_velocities(ctx.space),
        via_points: path.segments.iter().filter_map(|s| s.via).collect(),
        min_clearance: f64::NAN,
        free_variables: Vec::new(),
        optimisation_samples: 0,
        path: Some(path.clone()),
        samples: out,
    })
}

/// The minimax merit `(√max_k f_k, Σ max(0, −g_j))` of the free variables
/// `z` of strategy `kind` with `samples` path samples per sub-path, as the
/// planner evaluates it; `Ok(None)` when `z` defines no path or the strategy
/// does not apply (start or goal parity). For checking optimality.
pub fn strategy_merit(
    problem: &CmProblem,
    options: &CmOptions,
    kind: StrategyKind,
    z: &[f64],
    samples: usize,
) -> Result<Option<(f64, f64)>> {
    let space = CmSpace::new(&problem.params)?;
    let start_parity = space
        .parity(problem.start)
        .ok_or_else(|| Error::invalid("start", "the start lies on a singular boundary"))?;
    let parities = match kind {
        StrategyKind::Stay(p) if p == start_parity => vec![p],
        StrategyKind::Stay(_) => return Ok(None),
        StrategyKind::Switch(_) => vec![start_parity, start_parity.other()],
    };
    let end = *parities.last().unwrap();
    let q = space.end_point_inverse("goal_point", problem.goal_point, end)?;
    let ctx = Context {
        space: &space,
        obstacles: &problem.obstacles,
        options,
        duration: problem.duration,
        a: space.cm(problem.start),
        single_map: options.single_map,
    };
    let n = z.len();
    let sp = StrategyProblem {
        ctx: &ctx,
        kind,
        parities,
        e: space.cm(q),
        lo: vec![f64::NEG_INFINITY; n],
        hi: vec![f64::INFINITY; n],
        samples,
        continuous_crossing: options.continuous_crossing,
    };
    Ok(minimax::merit(&sp, z))
}

/// Distance from the origin to the segment `[a, b]`.
fn origin_segment_distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let len2 = d[0] * d[0] + d[1] * d[1];
    let t = if len2 > 0.0 {
        (-(a[0] * d[0] + a[1] * d[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a[0] + t * d[0]).hypot(a[1] + t * d[1])
}
