//! The discrete configuration space and its minimum-time path (SPEC §3–4).

pub mod graph;
pub mod grid;

pub use graph::{expand, AttemptRecord, ConfigurationSpace, Edge, EdgeKind, StepResult};
pub use grid::{Grid, Neighbourhood};
