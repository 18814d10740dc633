//! # adjconf
//!
//! Fast, collision-free, dynamically feasible motions for robot manipulators,
//! built on two research results:
//!
//! 1. **Adjacent configurations with minimum time** (Valero, Abu-Dakka): a
//!    discrete configuration space grown over a workspace grid, each step an
//!    optimisation over joints and time under Newton–Euler torque limits and
//!    collision constraints ([`planning`]).
//! 2. **Centre-of-mass-space planning through singularities** (Doggett et
//!    al.): bang-bang minimax paths of a planar 2R robot that may change elbow
//!    parity on a singular boundary ([`cmspace`]).
//!
//! The layers, bottom up: [`model`] (the robot as constants), [`algorithm`]
//! (kinematics and dynamics over `(&Model, &mut Data)`), [`collision`]
//! (signed clearance: closed-form kernels, parry for the rest), [`optim`]
//! (SQP with Clarabel QPs), [`trajectory`], [`planning`], [`cmspace`] and
//! [`scenario`] (TOML files).
//!

pub mod algorithm;
pub mod cancel;
pub mod cmspace;

/// The README's Rust example, compiled and run as a doctest so that it
/// cannot drift from the API.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
struct ReadmeExample;

pub mod collision;
pub mod error;
pub mod model;
pub mod optim;
pub mod planning;
pub mod scenario;
#[cfg(test)]
mod test_support;
pub mod trajectory;

pub use error::{Error, Result};
