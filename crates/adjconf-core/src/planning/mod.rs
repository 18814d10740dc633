//! The discrete configuration space and its minimum-time path (SPEC §3–4).
//!
//! [`plan()`] is the whole planner; below it, [`step`] solves one step,
//! [`graph`] grows the space over the [`grid`] and searches it, [`smooth`](mod@smooth)
//! turns the path into one spline (SPEC §4 b), [`fastest`](mod@fastest) into
//! the minimum-time trajectory (SPEC §4 c), [`report`] counts the seed's
//! Table 2.

pub mod fastest;
pub mod graph;
pub mod grid;
pub mod plan;
pub mod report;
pub mod smooth;
pub mod step;

pub use fastest::{fastest, Fastest, FastestSettings, FastestTiming, FastestTrajectory};
pub use graph::{expand, expand_until, AttemptRecord, ConfigurationSpace, Edge, EdgeKind};
pub use grid::{Grid, Neighbourhood};
pub use plan::{
    check_cells, plan, plan_cancellable, Plan, PlanTask, SampledTrajectory, TrajectoryKind,
    MAX_PLAN_NODES, MAX_THREADS, MAX_TRAJECTORY_SAMPLES,
};
pub use report::PlanReport;
pub use smooth::{smooth, Smoothing};
pub use step::{
    solve_adjacent, AdjacentSettings, NodeCertificate, Rejection, StepConstraint, StepContext,
    StepResult, StepStatus, Violation,
};
