//! Joint-space trajectories: rest-to-rest cubics and their minimum time
//! under torque limits (SPEC §3), the time-optimal parameterisation of a
//! given path under torque limits (TOPP), and the bang-bang profiles of the
//! centre-of-mass planner (SPEC §5).

pub mod bang_bang;
pub mod cubic;
pub mod topp;

pub use cubic::{blend, minimum_time, torque_ratio, MinimumTime, RestToRestCubic, TorqueSamples};
pub use topp::{time_optimal, JointPath, PathTiming, StraightPath, ToppSettings};
