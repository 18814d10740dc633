//! The discrete configuration space and its minimum-time path (SPEC §3–4).

pub mod adjacent;
pub mod graph;
pub mod grid;

pub use adjacent::{solve_adjacent, AdjacentSettings, StepContext};
pub use graph::{expand, AttemptRecord, ConfigurationSpace, Edge, EdgeKind, StepResult};
pub use grid::{Grid, Neighbourhood};
