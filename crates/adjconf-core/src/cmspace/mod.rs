//! Centre-of-mass-space planning of the planar 2R robot (SPEC §5; Doggett,
//! Messner, Juang 1998).
//!
//! The robot's CM `c(q) = L1·u(θ1) + L2·u(θ1 + θ2)` moves in an annulus whose
//! points each have two configurations (elbow-up, elbow-down). A Cartesian
//! obstacle has one CM image per parity ([`maps`]); a path may change map
//! only on the annulus' inner or outer boundary, tangent to it. Each sub-path
//! is a bang-bang profile per CM axis ([`path`],
//! [`crate::trajectory::bang_bang`]); the planner ([`planner`]) picks the free
//! variables of each strategy to minimise the peak CM acceleration, i.e. the
//! peak base reaction force `M·‖c̈‖`, and re-checks the result densely on the
//! robot.
//!
//! ```
//! use adjconf::cmspace::{plan, CmOptions, CmProblem, GoalParity};
//! use adjconf::model::Planar2rParams;
//! let problem = CmProblem {
//!     params: Planar2rParams::default(),
//!     obstacles: vec![],
//!     start: [-1.04, 1.43],
//!     goal_point: [6.0, 0.6],
//!     goal_parity: GoalParity::Any,
//!     duration: 1.0,
//! };
//! let options = CmOptions { budget: 300, starts: 2, ..CmOptions::default() };
//! let result = plan(&problem, &options).unwrap();
//! assert!(result.best_strategy().is_some());
//! ```

pub mod maps;
pub mod minimax;
pub mod motion;
pub mod path;
pub mod planner;
pub mod space;

pub use maps::CmMaps;
pub use path::{CmPath, CmSegment, Switch, ViaPoint};
pub use planner::{
    plan, plan_cancellable, CmOptions, CmPlan, CmProblem, CmSamples, CmStrategy, GoalConfig,
    Sampling, SearchReport, StrategyKind, MIN_DURATION,
};
pub use space::{Boundary, CmSpace, GoalParity, Parity};
