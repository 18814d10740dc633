//! Nonlinear programming by SQP with Clarabel QP subproblems (SPEC §3).
//!
//! ```text
//! minimise f(x)  subject to  c_E(x) = 0,  c_I(x) ≥ 0,  lo ≤ x ≤ hi
//! ```
//!
//! Implement [`Problem`] for the NLP, build an [`Sqp`] from
//! [`SqpSettings`] and call [`Sqp::solve`]; the [`SqpResult`] carries the
//! point, the multipliers and an [`SqpStatus`]. The module knows nothing
//! about robots; `docs/optim.md` explains the algorithm's choices.
//!
//! ```
//! use adjconf::optim::{Problem, Sqp, SqpSettings};
//! use nalgebra::DMatrix;
//!
//! /// minimise x² + y² subject to x + y = 1
//! struct Circle;
//! impl Problem for Circle {
//!     fn num_variables(&self) -> usize { 2 }
//!     fn num_equalities(&self) -> usize { 1 }
//!     fn objective(&self, x: &[f64]) -> adjconf::Result<f64> { Ok(x[0] * x[0] + x[1] * x[1]) }
//!     fn gradient(&self, x: &[f64], g: &mut [f64]) -> adjconf::Result<()> {
//!         g[0] = 2.0 * x[0];
//!         g[1] = 2.0 * x[1];
//!         Ok(())
//!     }
//!     fn equalities(&self, x: &[f64], c: &mut [f64]) -> adjconf::Result<()> {
//!         c[0] = x[0] + x[1] - 1.0;
//!         Ok(())
//!     }
//!     fn equality_jacobian(&self, _x: &[f64], j: &mut DMatrix<f64>) -> adjconf::Result<()> {
//!         j[(0, 0)] = 1.0;
//!         j[(0, 1)] = 1.0;
//!         Ok(())
//!     }
//! }
//!
//! let result = Sqp::new(SqpSettings::default())?.solve(&Circle, &[3.0, -1.0])?;
//! assert!(result.status.is_converged());
//! assert!((result.x[0] - 0.5).abs() < 1e-7 && (result.objective - 0.5).abs() < 1e-7);
//! # Ok::<(), adjconf::Error>(())
//! ```

mod dual_active_set;
mod elastic_dual;
mod hessian;
mod kkt;
mod problem;
mod qp;
mod result;
mod settings;
mod sqp;
mod working_set;

pub use problem::Problem;
#[cfg(test)]
pub(crate) use qp::recording;
pub use result::{
    ConstraintRef, EvaluationCounts, IterationRecord, Multipliers, SqpResult, SqpStatus,
};
pub use settings::{HessianCorrection, SqpSettings, StallStop};
pub use sqp::Sqp;
