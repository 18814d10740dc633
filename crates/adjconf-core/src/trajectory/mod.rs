//! Joint-space trajectories: rest-to-rest cubics and their minimum time.

pub mod bang_bang;
