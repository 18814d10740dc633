//! Joint-space trajectories: rest-to-rest cubics and their minimum time
//! under torque limits (SPEC §3), and sampled trajectories for output.

pub mod cubic;

pub use cubic::{blend, minimum_time, torque_ratio, MinimumTime, RestToRestCubic, TorqueSamples};
