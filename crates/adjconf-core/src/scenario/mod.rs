//! Scenario files (TOML): a robot, its obstacles and one task
//! (`SCENARIO.md` of the project's shared documents describes the format).
//!
//! [`Scenario::from_toml_str`] and [`Scenario::from_path`] parse with serde
//! ([`schema`], unknown keys rejected), then convert and check by hand
//! (`load.rs`): every error names the dotted key (`obstacle[1].radius`,
//! `task.r_min`) or, for a syntax error, the line and column.
//!
//! ```
//! let (name, text) = adjconf::scenario::builtin()[0];
//! let scenario = adjconf::scenario::Scenario::from_toml_str(text, None).unwrap();
//! assert!(!scenario.name.is_empty(), "{name}");
//! ```

mod load;
pub mod schema;
pub mod values;

use crate::collision::{Obstacle, Scene};
use crate::error::{Error, Result};
use crate::model::{LinkCapsule, Model};
use std::path::Path;

/// A loaded, checked scenario: what the planners consume.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Free text from `name`.
    pub name: String,
    /// The robot, with the file's gravity, torque limits, points, capsules,
    /// tracked and significant points applied.
    pub model: Model,
    /// The obstacles, in file order (pair order of [`Scene`]).
    pub obstacles: Vec<Obstacle>,
    /// Bare (zero-radius) link segments that collision checks add after the
    /// model's capsules: the planar 2R links when no `link_radius` is given.
    pub link_segments: Vec<LinkCapsule>,
    /// `[task]`, if present.
    pub task: Option<TaskSpec>,
    /// `[cm_task]`, if present.
    pub cm_task: Option<CmTaskSpec>,
    /// `[solver]` with defaults filled in.
    pub solver: SolverSpec,
}

pub use crate::planning::Neighbourhood;

/// Weights of the adjacent-configuration cost `A·t² + B·‖q_f − q‖² +
/// C·Σ‖p_i(q) − p_i(q_k)‖²` (seed 001 eq. 11), each ≥ 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weights {
    /// `A`, on the squared motion time.
    pub a: f64,
    /// `B`, on the squared distance to the goal configuration.
    pub b: f64,
    /// `C`, on the significant points' squared displacements.
    pub c: f64,
}

/// `[task]`: adjacent-configuration planning over a workspace grid (SPEC §3–4).
#[derive(Debug, Clone, PartialEq)]
pub struct TaskSpec {
    /// Start configuration, within the joint limits, collision-free, its
    /// gravity torque within the torque limits.
    pub start: Vec<f64>,
    /// Goal configuration, checked as the start.
    pub goal: Vec<f64>,
    /// `N_x, N_y, N_z`: cells of the prism between the tracked point at the
    /// start and at the goal (0 exactly on an axis of zero extent).
    pub cells: [usize; 3],
    /// The tracked point at the start, `p_e(start)` (world frame, m).
    pub start_point: [f64; 3],
    /// The tracked point at the goal, `p_e(goal)`.
    pub goal_point: [f64; 3],
    /// Signed grid increments `(goal − start)/cells` per axis (0 where cells = 0).
    pub increments: [f64; 3],
    /// Grid neighbourhood.
    pub neighbourhood: Neighbourhood,
    /// Cost weights.
    pub weights: Weights,
    /// Number of torque samples `N_s ≥ 2` along each motion.
    pub torque_samples: usize,
    /// Clearance margin `δ ≥ 0` (m).
    pub margin: f64,
    /// `r_min` (m): condition 2 bounds each significant point's step by
    /// `r_min/2`, which exceeds the largest grid step (checked).
    pub r_min: f64,
}

/// Which elbow parity the goal of a centre-of-mass task must have: the
/// CM planner's own type, one parser and one name for TOML and Python.
pub use crate::cmspace::GoalParity;

/// `[cm_task]`: centre-of-mass-space planning of a planar 2R robot (SPEC §5).
#[derive(Debug, Clone, PartialEq)]
pub struct CmTaskSpec {
    /// `θ1, θ2` at the start (rad).
    pub start: [f64; 2],
    /// The end point's goal (m).
    pub goal_point: [f64; 2],
    /// The parity the goal configuration must have.
    pub goal_parity: GoalParity,
    /// Motion time (s), > 0.
    pub duration: f64,
}

/// `[solver]`, defaults filled in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverSpec {
    /// SQP iteration limit, ≥ 1 (default 100).
    pub max_iterations: usize,
    /// KKT tolerance, > 0 (default 1e-6).
    pub tolerance: f64,
    /// Worker threads, 0 = all cores (default 0).
    pub threads: usize,
    /// Wall-time limit of a plan (s, > 0; default ∞: none).
    pub time_limit: f64,
}

impl Default for SolverSpec {
    fn default() -> Self {
        SolverSpec {
            max_iterations: 100,
            tolerance: 1e-6,
            threads: 0,
            time_limit: f64::INFINITY,
        }
    }
}

impl TaskSpec {
    /// The planner's task: this `[task]` with the `[solver]` settings.
    pub fn plan_task(&self, solver: &SolverSpec) -> crate::planning::PlanTask {
        let mut step = crate::planning::AdjacentSettings {
            weights: [self.weights.a, self.weights.b, self.weights.c],
            torque_samples: self.torque_samples,
            margin: self.margin,
            r_min: self.r_min,
            ..Default::default()
        };
        step.sqp.max_iterations = solver.max_iterations;
        step.sqp.tol_stationarity = solver.tolerance;
        step.sqp.tol_complementarity = solver.tolerance;
        crate::planning::PlanTask {
            start: self.start.clone(),
            goal: self.goal.clone(),
            cells: self.cells,
            neighbourhood: self.neighbourhood,
            step,
            threads: solver.threads,
            fastest: crate::planning::FastestSettings::default(),
            time_limit: solver.time_limit,
        }
    }
}

impl Scenario {
    /// Plans this scenario's `[task]` (SPEC §3–4); `progress` is called
    /// after each expansion level with `(level, attempts so far)`.
    pub fn plan(&self, progress: &(dyn Fn(usize, usize) + Sync)) -> Result<crate::planning::Plan> {
        let task = self
            .task
            .as_ref()
            .ok_or_else(|| Error::invalid("task", "the scenario has no [task] section"))?;
        let scene = self.scene()?;
        // Self-collision pairs need the scene even without obstacles.
        let scene = (scene.pair_count() > 0).then_some(&scene);
        crate::planning::plan(&self.model, scene, &task.plan_task(&self.solver), progress)
    }

    /// Parses and checks a scenario. `base_dir` resolves relative paths
    /// (a URDF); `None` means the current directory.
    pub fn from_toml_str(text: &str, base_dir: Option<&Path>) -> Result<Scenario> {
        load::load(text, base_dir)
    }

    /// Reads a scenario file; paths inside it are relative to its folder.
    pub fn from_path(path: &Path) -> Result<Scenario> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::Parse {
            what: path.display().to_string(),
            reason: format!("cannot read the file: {e}"),
        })?;
        load::load(&text, path.parent()).map_err(|e| match e {
            Error::Parse { what, reason } if what == "scenario" => Error::Parse {
                what: path.display().to_string(),
                reason,
            },
            other => other,
        })
    }

    /// The collision scene of the robot (its capsules and boxes, then the
    /// [`Scenario::link_segments`]) against the obstacles.
    pub fn scene(&self) -> Result<Scene> {
        Scene::with_link_segments(&self.model, &self.link_segments, &self.obstacles)
    }
}

/// The benchmark scenarios shipped with the crate: `(file stem, text)`.
pub fn builtin() -> &'static [(&'static str, &'static str)] {
    macro_rules! files {
        ($($name:literal),* $(,)?) => {
            &[$(($name, include_str!(concat!("../../data/scenarios/", $name, ".toml")))),*]
        };
    }
    files!(
        "doggett_table",
        "panda_free",
        "panda_obstacles",
        "puma560_cylinder",
        "puma560_free",
        "puma560_plate",
        "puma560_sphere",
        "puma560_sphere_cylinder",
        "puma560_three_spheres",
        "puma560_two_spheres",
        "ur5_free",
        "ur5_obstacles",
    )
}
