//! The scenario file as plain data: exactly the keys of `SCENARIO.md`, every
//! table with `deny_unknown_fields` so a typo is an error that names the key.
//! Meaning, defaults that depend on other keys, and checks live in
//! `scenario::load`.
//!
//! Integers are read as `i64` and lists as `Vec` so that a negative count or
//! a wrong length gets a message naming the key instead of a type error.

use serde::Deserialize;

/// The whole file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Free text shown in reports.
    pub name: String,
    /// `[robot]`.
    pub robot: RobotSection,
    /// `[[obstacle]]` entries, in file order.
    #[serde(default, rename = "obstacle")]
    pub obstacles: Vec<ObstacleEntry>,
    /// `[task]`: adjacent-configuration planning.
    pub task: Option<TaskSection>,
    /// `[cm_task]`: centre-of-mass planning of a planar 2R robot.
    pub cm_task: Option<CmTaskSection>,
    /// `[solver]`.
    pub solver: Option<SolverSection>,
}

/// A link given by DH frame index or by name (URDF link name).
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum LinkRef {
    /// Body / DH frame index.
    Index(i64),
    /// Link or frame name.
    Name(String),
}

/// `[robot]`: exactly one of `preset`, `urdf`, `dh`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSection {
    /// `"puma560"` or `"planar2r"`.
    pub preset: Option<String>,
    /// URDF file, relative to the scenario file.
    pub urdf: Option<String>,
    /// URDF base link.
    pub base: Option<String>,
    /// URDF tip link.
    pub tip: Option<String>,
    /// URDF: folders in which `package://NAME/...` mesh paths are looked
    /// up (relative to the scenario file; default: the URDF's folder and
    /// those above it).
    pub package_dirs: Option<Vec<String>>,
    /// URDF: an SRDF file whose `<disable_collisions>` pairs are skipped.
    pub srdf: Option<String>,
    /// Self-collision between the robot's parts (default: on for a URDF,
    /// off for presets and DH tables).
    pub self_collision: Option<bool>,
    /// URDF: `"hulls"` (default) or `"capsules"` for collision meshes.
    pub collision: Option<String>,
    /// URDF: a mesh that cannot be loaded is a warning, not an error.
    pub ignore_missing_meshes: Option<bool>,
    /// `"standard"` or `"modified"`, with `[[robot.joint]]` rows.
    pub dh: Option<String>,
    /// planar2r: `l1, l2` (m).
    pub lengths: Option<Vec<f64>>,
    /// planar2r: `m1, m2` (kg).
    pub masses: Option<Vec<f64>>,
    /// planar2r: `lc1, lc2` (m).
    pub com: Option<Vec<f64>>,
    /// planar2r: link inertias about their centres of mass (kg·m²).
    pub inertias: Option<Vec<f64>>,
    /// planar2r: link radius (m), 0 = segments.
    pub link_radius: Option<f64>,
    /// Gravity in the base frame (m/s²).
    pub gravity: Option<Vec<f64>>,
    /// Upper torque limits (N·m), one per joint.
    pub tau_max: Option<Vec<f64>>,
    /// Lower torque limits (N·m), default `−tau_max`.
    pub tau_min: Option<Vec<f64>>,
    /// The tracked point's name.
    pub tracked: Option<String>,
    /// The significant points' names.
    pub significant: Option<Vec<String>>,
    /// Whether the preset's (or URDF's) capsules are kept (default true).
    pub preset_capsules: Option<bool>,
    /// `[[robot.point]]`.
    #[serde(default, rename = "point")]
    pub points: Vec<PointEntry>,
    /// `[[robot.capsule]]`.
    #[serde(default, rename = "capsule")]
    pub capsules: Vec<CapsuleEntry>,
    /// `[[robot.joint]]` (DH rows).
    #[serde(default, rename = "joint")]
    pub joints: Vec<JointEntry>,
}

/// `[[robot.point]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointEntry {
    /// Name (a preset point's name replaces it).
    pub name: String,
    /// The link it is fixed to.
    pub link: LinkRef,
    /// Position in that link's frame (m).
    pub at: Vec<f64>,
}

/// `[[robot.capsule]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CapsuleEntry {
    /// Name, for reports (default `capsule{i}`).
    pub name: Option<String>,
    /// The link it is fixed to.
    pub link: LinkRef,
    /// First end point, link frame (m).
    pub from: Vec<f64>,
    /// Second end point, link frame (m).
    pub to: Vec<f64>,
    /// Radius (m), > 0.
    pub radius: f64,
}

/// `[[robot.joint]]`: one DH row.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointEntry {
    /// `"revolute"` (default) or `"prismatic"`.
    pub kind: Option<String>,
    /// Link length (m).
    #[serde(default)]
    pub a: f64,
    /// Link twist (rad).
    #[serde(default)]
    pub alpha: f64,
    /// Link offset (m).
    #[serde(default)]
    pub d: f64,
    /// Fixed joint angle of a prismatic joint (rad).
    #[serde(default)]
    pub theta: f64,
    /// Offset added to the joint variable.
    #[serde(default)]
    pub offset: f64,
    /// Joint limits (default unlimited).
    pub limits: Option<Vec<f64>>,
    /// Link mass (kg).
    #[serde(default)]
    pub mass: f64,
    /// Centre of mass in the link frame (m).
    pub com: Option<Vec<f64>>,
    /// Inertia about the centre of mass, link axes (kg·m²).
    pub inertia: Option<Vec<Vec<f64>>>,
    /// Upper torque limit (default unlimited; `robot.tau_max` overrides).
    pub tau_max: Option<f64>,
    /// Lower torque limit (default `−tau_max`).
    pub tau_min: Option<f64>,
}

/// `[[obstacle]]`: the keys of every kind; `scenario::load` checks that each
/// kind gets exactly its own.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleEntry {
    /// `sphere`, `cylinder`, `capsule`, `plate`, `box`, `polygon`.
    pub kind: String,
    /// sphere, box: centre (m).
    pub center: Option<Vec<f64>>,
    /// sphere, cylinder, capsule: radius (m).
    pub radius: Option<f64>,
    /// cylinder, capsule: first end point (m).
    pub from: Option<Vec<f64>>,
    /// cylinder, capsule: second end point (m).
    pub to: Option<Vec<f64>>,
    /// plate: three 3D vertices; polygon: 2D vertices, counter-clockwise.
    pub vertices: Option<Vec<Vec<f64>>>,
    /// plate: half-thickness (m).
    pub half_thickness: Option<f64>,
    /// box: half-extents (m).
    pub half_extents: Option<Vec<f64>>,
    /// box: roll, pitch, yaw (rad).
    pub rotation: Option<Vec<f64>>,
}

/// `weights = { a, b, c }` of the cost `A·t² + B·‖q_f − q‖² + C·Σ‖Δp_i‖²`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeightsEntry {
    /// Weight of the squared time.
    pub a: Option<f64>,
    /// Weight of the distance to the goal configuration.
    pub b: Option<f64>,
    /// Weight of the significant points' displacement.
    pub c: Option<f64>,
}

/// `[task]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskSection {
    /// Start configuration (rad / m).
    pub start: Vec<f64>,
    /// Goal configuration.
    pub goal: Vec<f64>,
    /// `N_x, N_y, N_z`.
    pub cells: Vec<i64>,
    /// 6 (default) or 26.
    pub neighbourhood: Option<i64>,
    /// Cost weights (default all 1).
    pub weights: Option<WeightsEntry>,
    /// `N_s ≥ 2` (default 21).
    pub torque_samples: Option<i64>,
    /// Clearance margin δ ≥ 0 (m, default 0).
    pub margin: Option<f64>,
    /// The obstacles' smallest characteristic dimension (m).
    pub r_min: Option<f64>,
}

/// `[cm_task]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CmTaskSection {
    /// `θ1, θ2` (rad).
    pub start: Vec<f64>,
    /// The end point's goal (m).
    pub goal_point: Vec<f64>,
    /// `"elbow-up"`, `"elbow-down"` or `"any"`.
    pub goal_parity: String,
    /// Motion time (s), > 0.
    pub duration: f64,
}

/// `[solver]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSection {
    /// SQP iteration limit (default 100).
    pub max_iterations: Option<i64>,
    /// KKT tolerance (default 1e-6).
    pub tolerance: Option<f64>,
    /// Worker threads, 0 = all cores (default 0).
    pub threads: Option<i64>,
    /// Wall-time limit of a plan (s, > 0; default none).
    pub time_limit: Option<f64>,
}
