//! The report of a planning run: the seed's Table 2 and what it lacked.

use super::fastest::Fastest;
use super::graph::{ConfigurationSpace, EdgeKind};
use super::smooth::Smoothing;
use serde::Serialize;

/// The seed's Table 2 for one scenario, plus nodes, connections, planning
/// time, solves per second and the path time (SPEC §4 "Counting").
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanReport {
    /// Adjacent-configuration solves.
    pub attempts: usize,
    /// Attempts that converged and passed verification.
    pub converged: usize,
    /// `100 · converged / attempts`.
    pub convergence_percent: f64,
    /// Mean motion time over converged attempts (s).
    pub mean_motion_time: f64,
    /// Mean wall time per solve (s).
    pub mean_solve_seconds: f64,
    /// Configured nodes, the start and the goal included.
    pub nodes_configured: usize,
    /// Lattice nodes.
    pub nodes: usize,
    /// A path from the start to the goal exists.
    pub goal_reached: bool,
    /// Connections kept (lattice edges between configured nodes other than
    /// the edges nodes were reached by).
    pub connections: usize,
    /// Connections tried.
    pub connections_tried: usize,
    /// Wall time of the whole planning run (s).
    pub planning_seconds: f64,
    /// The plan stopped at `time_limit`: the counts are those of the work
    /// done by then, and the path (if any) is the best among it.
    pub time_limit_reached: bool,
    /// Attempts per second of planning wall time.
    pub solves_per_second: f64,
    /// Time of the minimum-time path as its chain of rest-to-rest cubics
    /// (s; `null`/∞ when the goal is not reached).
    pub path_time: f64,
    /// Time of the smoothed trajectory (s): the spline's when it is used,
    /// else `path_time` (the smoothed trajectory is then the chain itself).
    pub smoothed_path_time: f64,
    /// Whether the smoothed trajectory is the spline.
    pub smoothing_used: bool,
    /// `"used"`, or why the spline is not used.
    pub smoothing_status: String,
    /// Wall time of the smoothing (s), not part of `planning_seconds`.
    pub smoothing_seconds: f64,
    /// Time of the fastest trajectory (s): its own when it is used, else
    /// `smoothed_path_time` (the fastest trajectory is then the smoothed
    /// one).
    pub fastest_time: f64,
    /// Whether the fastest trajectory is its own.
    pub fastest_used: bool,
    /// What the fastest stage did, or why the smoothed trajectory stands in.
    pub fastest_status: String,
    /// Wall time of the fastest stage (s), not part of `planning_seconds`.
    pub fastest_seconds: f64,
    /// Edges on the path.
    pub path_edges: usize,
    /// Expansion levels.
    pub levels: usize,
    /// Failed attempts grouped by the kind of their outcome
    /// ([`super::StepStatus::kind`]), most frequent first.
    pub failures: Vec<(String, usize)>,
    /// What the robot's import left out or repaired at the user's request
    /// ([`crate::model::Model::warnings`]: a mesh ignored under
    /// `ignore_missing_meshes`, an unused invalid inertia), so that every
    /// opt-out shows in the report; empty when nothing was.
    pub warnings: Vec<String>,
}

impl PlanReport {
    /// Counts the space, its path and the path's smoothing.
    pub fn new(
        space: &ConfigurationSpace,
        path_time: Option<f64>,
        path_edges: usize,
        planning_seconds: f64,
        smoothing: &Smoothing,
    ) -> Self {
        let goal_reached = path_time.is_some();
        let path_time = path_time.unwrap_or(f64::INFINITY);
        let attempts = space.attempts.len();
        let converged: Vec<_> = space
            .attempts
            .iter()
            .filter(|a| a.result.converged())
            .collect();
        PlanReport {
            attempts,
            converged: converged.len(),
            convergence_percent: ratio_or(100.0 * converged.len() as f64, attempts as f64, 0.0),
            mean_motion_time: ratio_or(
                converged.iter().map(|a| a.result.time).sum(),
                converged.len() as f64,
                f64::NAN,
            ),
            mean_solve_seconds: ratio_or(
                space.attempts.iter().map(|a| a.result.seconds).sum(),
                attempts as f64,
                f64::NAN,
            ),
            nodes_configured: space.nodes_configured(),
            nodes: space.configurations.len(),
            goal_reached,
            connections: space
                .edges
                .iter()
                .filter(|e| e.kind == EdgeKind::Connection)
                .count(),
            connections_tried: space.connections_tried,
            planning_seconds,
            time_limit_reached: space.time_limited,
            solves_per_second: ratio_or(attempts as f64, planning_seconds, 0.0),
            path_time,
            smoothed_path_time: smoothing.time(path_time),
            smoothing_used: smoothing.used(),
            smoothing_status: smoothing.status.clone(),
            smoothing_seconds: smoothing.seconds,
            fastest_time: smoothing.time(path_time),
            fastest_used: false,
            fastest_status: "not computed".into(),
            fastest_seconds: 0.0,
            path_edges,
            levels: space
                .attempts
                .iter()
                .map(|a| a.level + 1)
                .max()
                .unwrap_or(0),
            failures: failures_by_kind(space),
            warnings: Vec::new(),
        }
    }
}

/// `numerator / denominator`, or `otherwise` when nothing was counted
/// (a mean over no attempts is undefined: NaN; a rate over no time is 0).
fn ratio_or(numerator: f64, denominator: f64, otherwise: f64) -> f64 {
    if denominator > 0.0 {
        numerator / denominator
    } else {
        otherwise
    }
}

/// Failed attempts grouped by the kind of their outcome (never by the
/// wording of its message), most frequent first, ties by name.
fn failures_by_kind(space: &ConfigurationSpace) -> Vec<(String, usize)> {
    let mut failures: Vec<(String, usize)> = Vec::new();
    for a in space.attempts.iter().filter(|a| !a.result.converged()) {
        let kind = a.result.status.kind();
        match failures.iter_mut().find(|(k, _)| *k == kind) {
            Some((_, count)) => *count += 1,
            None => failures.push((kind, 1)),
        }
    }
    failures.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    failures
}

impl PlanReport {
    /// Records the fastest stage (computed after the report's other
    /// fields, from the smoothed time).
    pub fn record_fastest(&mut self, fastest: &Fastest) {
        self.fastest_time = fastest.time(self.smoothed_path_time);
        self.fastest_used = fastest.used();
        self.fastest_status = fastest.status.clone();
        self.fastest_seconds = fastest.seconds;
    }
}
