//! Joint-space trajectories: rest-to-rest cubics and their minimum time
//! under torque limits (SPEC §3), and the bang-bang profiles of the
//! centre-of-mass planner (SPEC §5).

pub mod bang_bang;
pub mod cubic;
mod scaling;

pub use cubic::{blend, minimum_time, torque_ratio, MinimumTime, RestToRestCubic, TorqueSamples};
