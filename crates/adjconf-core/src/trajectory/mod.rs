//! Joint-space trajectories: rest-to-rest cubics and their minimum time
//! under torque limits (SPEC §3), the C² spline through a path's
//! configurations and its fastest timing (SPEC §4 b), the clamped cubic
//! B-spline path of the fastest trajectory (SPEC §4 c), the time-optimal
//! parameterisation of a given path under torque limits (TOPP), and the
//! bang-bang profiles of the centre-of-mass planner (SPEC §5).

pub mod bang_bang;
pub mod bspline;
pub mod cubic;
pub(crate) mod scaling;
pub mod spline;
pub mod spline_time;
pub mod topp;

pub use bspline::{BSplinePath, Basis};
pub use cubic::{
    blend, minimum_time, torque_ratio, MinimumTime, RestToRestCubic, TorqueSamples,
    MAX_TORQUE_SAMPLES,
};
pub use spline::{CubicSpline, SplinePiece};
pub use spline_time::{time_spline, SplineTiming, TimedSpline};
pub use topp::{
    time_optimal, time_optimal_cancellable, Discretisation, JointPath, PathTiming, StraightPath,
    ToppSettings, MAX_TOPP_DENSE_CHECKS, MAX_TOPP_GRID_POINTS,
};
