//! URDF import: `urdf-rs` parses, this module converts by hand.
//!
//! A chain is taken from a base link to a tip link. Fixed joints merge their
//! child link into the current body; links that hang off the chain (grippers)
//! are merged as fixed bodies, their joints locked at 0 or at the values the
//! caller gives. Every link on or off the chain keeps a named [`Frame`].
//! `<collision>` cylinders, capsules and spheres become [`LinkCapsule`]s,
//! boxes [`LinkBox`]es and meshes [`LinkMesh`]es (convex hulls) or, on
//! request, bounding capsules. Nothing is dropped silently: a collision
//! element that cannot be loaded is an error naming the link, the file and
//! the reason, or (with `ignore_missing_meshes`) a warning in
//! [`Model::warnings`].
//!
//! Off the chain, moving joints (and planar, floating, spherical ones) are
//! locked; a `<mimic>` joint off the chain is locked at
//! `multiplier · value + offset` of the joint it follows; on the chain a
//! mimic joint is an error. Tree walks are iterative, so a deep tree
//! cannot overflow the stack.

use super::mesh::{self, LinkMesh, MeshCollision, MeshFiles};
use super::{
    Body, Frame, Inertia, Joint, JointKind, LinkBox, LinkCapsule, Model, Pose, SelfCollision,
};
use crate::error::{Error, Result};
use nalgebra::{Matrix3, Vector3};
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

/// Options of the URDF import.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfOptions {
    /// The base link (default: the URDF's root link).
    pub base: Option<String>,
    /// The tip link (default: the end of the longest chain of moving joints
    /// from the base, when it is unique up to links fixed to one body).
    pub tip: Option<String>,
    /// Values at which joints off the chain are locked (default 0).
    pub locked: HashMap<String, f64>,
    /// Folders in which `package://NAME/...` mesh paths are looked up as
    /// `DIR/NAME/...`, in order (default: the URDF file's folder and every
    /// folder above it).
    pub package_dirs: Vec<PathBuf>,
    /// Folder against which relative mesh paths resolve (set from the file
    /// by [`Model::from_urdf_file`]; `None`: the current directory).
    pub urdf_dir: Option<PathBuf>,
    /// Collision meshes as convex hulls (default) or bounding capsules.
    pub collision: MeshCollision,
    /// A collision element that cannot be loaded becomes a warning
    /// ([`Model::warnings`]) instead of an error.
    pub ignore_missing_meshes: bool,
    /// Self-collision between the robot's parts (default on); adjacent
    /// bodies are never checked against each other.
    pub self_collision: bool,
    /// SRDF text whose `<disable_collisions>` pairs are not checked.
    pub srdf: Option<String>,
}

impl Default for UrdfOptions {
    fn default() -> Self {
        UrdfOptions {
            base: None,
            tip: None,
            locked: HashMap::new(),
            package_dirs: Vec::new(),
            urdf_dir: None,
            collision: MeshCollision::Hulls,
            ignore_missing_meshes: false,
            self_collision: true,
            srdf: None,
        }
    }
}

impl Model {
    /// Reads a URDF file and builds the chain described by `options`;
    /// relative mesh paths resolve against the file's folder.
    pub fn from_urdf_file(path: &Path, options: &UrdfOptions) -> Result<Model> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::Parse {
            what: path.display().to_string(),
            reason: e.to_string(),
        })?;
        let mut options = options.clone();
        if options.urdf_dir.is_none() {
            options.urdf_dir = path.parent().map(Path::to_path_buf);
        }
        Self::from_urdf_text(&text, &options, MeshFiles::Disk).map_err(|e| match e {
            Error::Parse { what, reason } if what == "urdf" => Error::Parse {
                what: path.display().to_string(),
                reason,
            },
            other => other,
        })
    }

    /// Parses URDF text and builds the chain described by `options`.
    pub fn from_urdf_str(text: &str, options: &UrdfOptions) -> Result<Model> {
        Self::from_urdf_text(text, options, MeshFiles::Disk)
    }

    pub(crate) fn from_urdf_text(
        text: &str,
        options: &UrdfOptions,
        files: MeshFiles,
    ) -> Result<Model> {
        let checked = check_xml(text)?;
        let robot = urdf_rs::read_from_string(&checked.text).map_err(|e| Error::Parse {
            what: "urdf".into(),
            reason: e.to_string(),
        })?;
        let tree = UrdfTree::new(&robot)?;
        if let Some(j) = checked.joints_without_limit.first() {
            return Err(model_error(format!(
                "joint '{j}': a revolute or prismatic joint needs a <limit> element (lower, upper, effort, velocity)"
            )));
        }
        tree.build(options, files)
    }

    /// Converts a parsed URDF into a model. (`urdf-rs` cannot tell a
    /// missing `<limit>` from a zero one; [`Model::from_urdf_str`] can.)
    pub fn from_urdf(robot: &urdf_rs::Robot, options: &UrdfOptions) -> Result<Model> {
        UrdfTree::new(robot)?.build(options, MeshFiles::Disk)
    }
}

/// What the XML pass finds before `urdf-rs` parses: the text with the
/// `<texture>` elements removed (visual only, and an empty one does not
/// parse) and the moving joints that have no `<limit>`.
struct CheckedXml {
    text: String,
    joints_without_limit: Vec<String>,
}

/// Parses the XML once for what `urdf-rs` cannot report well: malformed
/// or truncated XML (with its position), an empty `<robot>`, and limits.
fn check_xml(text: &str) -> Result<CheckedXml> {
    let doc = roxmltree::Document::parse(text).map_err(|e| Error::Parse {
        what: "urdf".into(),
        reason: match e {
            roxmltree::Error::UnclosedRootNode => {
                let line = text.lines().count().max(1);
                let column = text.lines().last().map_or(0, |l| l.chars().count()) + 1;
                format!(
                    "invalid XML: the text ends (line {line}, column {column}) before the root element is closed: the file is truncated"
                )
            }
            other => format!("invalid XML: {other}"),
        },
    })?;
    let root = doc.root_element();
    if root.tag_name().name() != "robot" {
        return Err(Error::Parse {
            what: "urdf".into(),
            reason: format!(
                "the root element is <{}>, a URDF needs <robot>",
                root.tag_name().name()
            ),
        });
    }
    if !root.children().any(|c| c.has_tag_name("link")) {
        return Err(model_error(format!(
            "the URDF robot '{}' has no <link>",
            root.attribute("name").unwrap_or("")
        )));
    }
    let mut joints_without_limit = Vec::new();
    for j in root.children().filter(|c| c.has_tag_name("joint")) {
        let kind = j.attribute("type").unwrap_or("");
        if matches!(kind, "revolute" | "prismatic")
            && !j.children().any(|c| c.has_tag_name("limit"))
        {
            joints_without_limit.push(j.attribute("name").unwrap_or("").to_string());
        }
    }
    let mut cut: Vec<std::ops::Range<usize>> = doc
        .descendants()
        .filter(|n| n.has_tag_name("texture"))
        .map(|n| n.range())
        .collect();
    cut.sort_by_key(|r| r.start);
    let mut out = String::with_capacity(text.len());
    let mut at = 0;
    for r in cut {
        if r.start >= at {
            out.push_str(&text[at..r.start]);
            at = r.end;
        }
    }
    out.push_str(&text[at..]);
    Ok(CheckedXml {
        text: out,
        joints_without_limit,
    })
}

fn model_error(reason: impl Into<String>) -> Error {
    Error::Model {
        reason: reason.into(),
    }
}

struct UrdfTree<'a> {
    robot: &'a urdf_rs::Robot,
    links: HashMap<&'a str, &'a urdf_rs::Link>,
    /// The joint whose child is the link.
    parent_joint: HashMap<&'a str, &'a urdf_rs::Joint>,
    /// The joints whose parent is the link, in file order.
    child_joints: HashMap<&'a str, Vec<&'a urdf_rs::Joint>>,
    joints: HashMap<&'a str, &'a urdf_rs::Joint>,
}

fn pose_of(p: &urdf_rs::Pose) -> Pose {
    Pose::from_xyz_rpy(p.xyz.0, p.rpy.0)
}

/// Whether the joint has one degree of freedom (revolute, continuous,
/// prismatic): those count for the depth of a tip and can be locked at a
/// value.
fn is_moving(j: &urdf_rs::Joint) -> bool {
    use urdf_rs::JointType::*;
    matches!(j.joint_type, Revolute | Continuous | Prismatic)
}

/// The kind of a joint on the chain (`None` for a fixed joint); planar,
/// floating and spherical joints cannot be part of a serial chain of
/// one-degree-of-freedom joints.
fn chain_kind(j: &urdf_rs::Joint) -> Result<Option<JointKind>> {
    use urdf_rs::JointType::*;
    match j.joint_type {
        Revolute | Continuous => Ok(Some(JointKind::Revolute)),
        Prismatic => Ok(Some(JointKind::Prismatic)),
        Fixed => Ok(None),
        Floating | Planar | Spherical => Err(model_error(format!(
            "joint '{}': type {:?} is not supported on the chain (revolute, continuous, prismatic and fixed are; off the chain it is locked)",
            j.name, j.joint_type
        ))),
    }
}

fn unit_axis(j: &urdf_rs::Joint) -> Result<Vector3<f64>> {
    let a = Vector3::from(j.axis.xyz.0);
    let n = a.norm();
    if !n.is_finite() || n < 1e-12 {
        return Err(Error::invalid(
            format!("joint '{}'.axis", j.name),
            format!("must be a non-zero finite vector, got {:?}", j.axis.xyz.0),
        ));
    }
    Ok(a / n)
}

/// The motion of a joint at value `q`, as a pose in its joint frame.
fn motion(kind: JointKind, axis: &Vector3<f64>, q: f64) -> Pose {
    match kind {
        JointKind::Revolute => Pose::rotation_about(axis, q),
        JointKind::Prismatic => Pose {
            rotation: Matrix3::identity(),
            translation: axis * q,
        },
    }
}

fn joint_kind(j: &urdf_rs::Joint) -> JointKind {
    match j.joint_type {
        urdf_rs::JointType::Prismatic => JointKind::Prismatic,
        _ => JointKind::Revolute,
    }
}

fn link_inertia(link: &urdf_rs::Link) -> Inertia {
    let i = &link.inertial.inertia;
    let rotational = Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    );
    let origin = pose_of(&link.inertial.origin);
    Inertia {
        mass: link.inertial.mass.value,
        com: Vector3::zeros(),
        rotational,
    }
    .transformed(&origin.rotation, &origin.translation)
}

/// The URDF's position limits of a one-degree-of-freedom joint.
fn position_limits(j: &urdf_rs::Joint) -> [f64; 2] {
    match j.joint_type {
        urdf_rs::JointType::Continuous => [f64::NEG_INFINITY, f64::INFINITY],
        _ => [j.limit.lower, j.limit.upper],
    }
}

impl<'a> UrdfTree<'a> {
    fn new(robot: &'a urdf_rs::Robot) -> Result<Self> {
        if robot.links.is_empty() {
            return Err(model_error(format!(
                "the URDF robot '{}' has no <link>",
                robot.name
            )));
        }
        let mut links = HashMap::new();
        for l in &robot.links {
            if links.insert(l.name.as_str(), l).is_some() {
                return Err(model_error(format!("link '{}' is defined twice", l.name)));
            }
        }
        let mut parent_joint = HashMap::new();
        let mut joints = HashMap::new();
        let mut child_joints: HashMap<&str, Vec<&urdf_rs::Joint>> = HashMap::new();
        for j in &robot.joints {
            if joints.insert(j.name.as_str(), j).is_some() {
                return Err(model_error(format!("joint '{}' is defined twice", j.name)));
            }
            for l in [&j.parent.link, &j.child.link] {
                if !links.contains_key(l.as_str()) {
                    return Err(model_error(format!(
                        "joint '{}' refers to link '{}', which is not defined",
                        j.name, l
                    )));
                }
            }
            if parent_joint.insert(j.child.link.as_str(), j).is_some() {
                return Err(model_error(format!(
                    "link '{}' is the child of two joints",
                    j.child.link
                )));
            }
            child_joints
                .entry(j.parent.link.as_str())
                .or_default()
                .push(j);
        }
        Ok(UrdfTree {
            robot,
            links,
            parent_joint,
            child_joints,
            joints,
        })
    }

    fn children(&self, link: &str) -> &[&'a urdf_rs::Joint] {
        self.child_joints
            .get(link)
            .map(Vec::as_slice)
            .unwrap_or(&[])
    }

    fn root(&self) -> Result<&'a str> {
        let roots: Vec<&str> = self
            .robot
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|l| !self.parent_joint.contains_key(l))
            .collect();
        match roots.as_slice() {
            [r] => Ok(r),
            [] => Err(model_error(
                "the URDF has no root link (its joints form a cycle)",
            )),
            _ => Err(model_error(format!(
                "the URDF has several root links: {}",
                roots.join(", ")
            ))),
        }
    }

    fn check_link(&self, what: &str, name: &str) -> Result<()> {
        if self.links.contains_key(name) {
            Ok(())
        } else {
            let mut names: Vec<&str> = self.links.keys().copied().collect();
            names.sort();
            Err(Error::UnknownName {
                what: what.into(),
                name: name.into(),
                hint: format!("; the URDF's links are: {}", names.join(", ")),
            })
        }
    }

    /// The default tip below `base`: the leaf with the most moving joints
    /// above it. Leaves that tie but hang from the same last moving joint
    /// (`ee_link` and `tool0` on a UR) give the same chain: the first in
    /// file order is taken. A real tie is an error listing the candidates.
    /// Iterative (a deep tree must not overflow the stack).
    fn default_tip(&self, base: &'a str) -> Result<&'a str> {
        // (link, moving joints above it, the last moving joint above it)
        let mut stack: Vec<(&'a str, usize, Option<&'a str>)> = vec![(base, 0, None)];
        let mut leaves: Vec<(&'a str, usize, Option<&'a str>)> = Vec::new();
        while let Some((link, depth, last)) = stack.pop() {
            let children = self.children(link);
            if children.is_empty() {
                leaves.push((link, depth, last));
            }
            for j in children.iter().rev() {
                let (d, l) = if is_moving(j) {
                    (depth + 1, Some(j.name.as_str()))
                } else {
                    (depth, last)
                };
                stack.push((j.child.link.as_str(), d, l));
            }
        }
        let deepest = leaves.iter().map(|l| l.1).max().unwrap_or(0);
        let tied: Vec<&(&str, usize, Option<&str>)> =
            leaves.iter().filter(|l| l.1 == deepest).collect();
        if tied.iter().all(|l| l.2 == tied[0].2) {
            return Ok(tied[0].0);
        }
        let names: Vec<&str> = tied.iter().map(|l| l.0).collect();
        Err(model_error(format!(
            "several tip links are equally deep below '{base}' ({deepest} moving joints): {}; name the tip",
            names.join(", ")
        )))
    }

    /// The moving joints off the chain, for messages.
    fn lockable_names(&self, on_chain: &HashSet<&str>) -> String {
        let mut names: Vec<&str> = self
            .robot
            .joints
            .iter()
            .filter(|j| is_moving(j) && !on_chain.contains(j.name.as_str()))
            .map(|j| j.name.as_str())
            .collect();
        names.sort();
        if names.is_empty() {
            "; no joint is off the chain".into()
        } else {
            format!("; the joints off the chain are: {}", names.join(", "))
        }
    }

    /// Checks the `locked` values: each names a one-degree-of-freedom joint
    /// off the chain that no `<mimic>` drives, within its limits.
    fn check_locked(&self, options: &UrdfOptions, on_chain: &HashSet<&str>) -> Result<()> {
        let mut names: Vec<&String> = options.locked.keys().collect();
        names.sort();
        for name in names {
            let value = options.locked[name];
            let what = format!("locked joint '{name}'");
            let Some(j) = self.joints.get(name.as_str()) else {
                return Err(Error::UnknownName {
                    what: "locked joint".into(),
                    name: name.clone(),
                    hint: self.lockable_names(on_chain),
                });
            };
            if on_chain.contains(name.as_str()) {
                return Err(Error::invalid(
                    what,
                    "is on the chain from base to tip; only joints off the chain can be locked",
                ));
            }
            if !is_moving(j) {
                return Err(Error::invalid(
                    what,
                    format!(
                        "is a {:?} joint; only revolute, continuous and prismatic joints take a value",
                        j.joint_type
                    ),
                ));
            }
            if let Some(m) = &j.mimic {
                return Err(Error::invalid(
                    what,
                    format!("mimics joint '{}'; lock that joint instead", m.joint),
                ));
            }
            let [lo, hi] = position_limits(j);
            if !value.is_finite() || value < lo || value > hi {
                return Err(Error::invalid(
                    what,
                    format!("{value} is outside the joint's limits [{lo}, {hi}]"),
                ));
            }
        }
        Ok(())
    }

    /// The value at which an off-chain joint is locked: the caller's value
    /// (default 0), or for a `<mimic>` joint `multiplier · value + offset`
    /// of the joint it follows. A mimic of a joint the file does not define
    /// is ignored with a warning (the joint is then an ordinary one, as
    /// Pinocchio loads every mimic joint: example-robot-data's
    /// `alex_psyonic_hands.urdf` has such mimics).
    fn locked_value(
        &self,
        j: &urdf_rs::Joint,
        options: &UrdfOptions,
        on_chain: &HashSet<&str>,
        warnings: &mut Vec<String>,
    ) -> Result<f64> {
        let mut joint = j;
        let (mut scale, mut shift) = (1.0, 0.0);
        // A chain of mimics longer than the joint count is a cycle.
        for _ in 0..=self.robot.joints.len() {
            let ordinary =
                |joint: &urdf_rs::Joint| options.locked.get(&joint.name).copied().unwrap_or(0.0);
            let Some(m) = &joint.mimic else {
                return Ok(scale * ordinary(joint) + shift);
            };
            let Some(&followed) = self.joints.get(m.joint.as_str()) else {
                let value = scale * ordinary(joint) + shift;
                warnings.push(format!(
                    "joint '{}' mimics joint '{}', which is not defined: its <mimic> is ignored and joint '{}' locked at {value}",
                    joint.name, m.joint, j.name
                ));
                return Ok(value);
            };
            if on_chain.contains(followed.name.as_str()) {
                return Err(model_error(format!(
                    "joint '{}' (off the chain) mimics joint '{}' on the chain: a link that moves with the chain through a mimic is not supported; choose a tip that leaves both off the chain or remove the mimic",
                    j.name, followed.name
                )));
            }
            let (a, b) = (m.multiplier.unwrap_or(1.0), m.offset.unwrap_or(0.0));
            // value(joint) = a · value(followed) + b
            shift += scale * b;
            scale *= a;
            joint = followed;
        }
        Err(model_error(format!(
            "joint '{}': its <mimic> joints form a cycle",
            j.name
        )))
    }

    fn build(&self, options: &UrdfOptions, files: MeshFiles) -> Result<Model> {
        let base = match &options.base {
            Some(b) => {
                self.check_link("base link", b)?;
                b.as_str()
            }
            None => self.root()?,
        };
        let tip = match &options.tip {
            Some(t) => {
                self.check_link("tip link", t)?;
                t.as_str()
            }
            None => self.default_tip(base)?,
        };

        // The chain, from the tip up to the base.
        let mut chain: Vec<&urdf_rs::Joint> = Vec::new();
        let mut link = tip;
        while link != base {
            match self.parent_joint.get(link) {
                Some(j) => {
                    chain.push(j);
                    link = j.parent.link.as_str();
                }
                None => {
                    return Err(model_error(format!(
                        "no chain from base link '{base}' to tip link '{tip}'"
                    )))
                }
            }
        }
        chain.reverse();
        let on_chain: HashSet<&str> = chain.iter().map(|j| j.name.as_str()).collect();
        for j in &chain {
            chain_kind(j)?;
            if let Some(m) = &j.mimic {
                return Err(model_error(format!(
                    "joint '{}' on the chain mimics joint '{}': mimic joints on the chain are not supported (each chain joint is an independent coordinate)",
                    j.name, m.joint
                )));
            }
        }
        self.check_locked(options, &on_chain)?;

        let package_dirs = if options.package_dirs.is_empty() {
            mesh::default_package_dirs(options.urdf_dir.as_deref())
        } else {
            options.package_dirs.clone()
        };
        let mut builder = Builder {
            tree: self,
            options,
            on_chain: &on_chain,
            files,
            package_dirs,
            joints: Vec::new(),
            bodies: vec![Body {
                name: base.into(),
                inertia: Inertia::ZERO,
            }],
            frames: Vec::new(),
            capsules: Vec::new(),
            boxes: Vec::new(),
            meshes: Vec::new(),
            warnings: Vec::new(),
        };
        // Attach the base link and everything off the chain hanging from it.
        let mut next_on_chain = chain.first().map(|j| j.name.as_str());
        builder.attach_link(base, 0, &Pose::IDENTITY, next_on_chain)?;
        let mut placement = Pose::IDENTITY; // of the current link in the current body
        for (k, j) in chain.iter().enumerate() {
            next_on_chain = chain.get(k + 1).map(|j| j.name.as_str());
            let origin = placement.compose(&pose_of(&j.origin));
            if let Some(kind) = chain_kind(j)? {
                let effort = if j.limit.effort > 0.0 {
                    j.limit.effort
                } else {
                    f64::INFINITY
                };
                let velocity = if j.limit.velocity > 0.0 {
                    j.limit.velocity
                } else {
                    f64::INFINITY
                };
                builder.joints.push(Joint {
                    name: j.name.clone(),
                    kind,
                    before: origin,
                    axis: unit_axis(j)?,
                    after: Pose::IDENTITY,
                    limits: position_limits(j),
                    velocity_limit: velocity,
                    torque_limits: [-effort, effort],
                });
                builder.bodies.push(Body {
                    name: j.child.link.clone(),
                    inertia: Inertia::ZERO,
                });
                placement = Pose::IDENTITY;
            } else {
                placement = origin;
            }
            let body = builder.bodies.len() - 1;
            builder.attach_link(&j.child.link, body, &placement, next_on_chain)?;
        }
        let self_collision = if options.self_collision {
            let disabled = match &options.srdf {
                Some(text) => super::srdf::disabled_pairs(text)?,
                None => Vec::new(),
            };
            for (a, b) in &disabled {
                for l in [a, b] {
                    if !self.links.contains_key(l.as_str()) {
                        return Err(Error::UnknownName {
                            what: "srdf <disable_collisions> link".into(),
                            name: l.clone(),
                            hint: " (the URDF does not define it)".into(),
                        });
                    }
                }
            }
            Some(SelfCollision { disabled })
        } else {
            None
        };
        let model = Model {
            name: self.robot.name.clone(),
            joints: builder.joints,
            bodies: builder.bodies,
            gravity: Vector3::new(0.0, 0.0, -9.81),
            frames: builder.frames,
            points: Vec::new(),
            capsules: builder.capsules,
            boxes: builder.boxes,
            meshes: builder.meshes,
            self_collision,
            warnings: builder.warnings,
            tracked_point: None,
            significant_points: Vec::new(),
        };
        model.validate()?;
        Ok(model)
    }
}

struct Builder<'t, 'a> {
    tree: &'t UrdfTree<'a>,
    options: &'t UrdfOptions,
    on_chain: &'t HashSet<&'a str>,
    files: MeshFiles,
    package_dirs: Vec<PathBuf>,
    joints: Vec<Joint>,
    bodies: Vec<Body>,
    frames: Vec<Frame>,
    capsules: Vec<LinkCapsule>,
    boxes: Vec<LinkBox>,
    meshes: Vec<LinkMesh>,
    warnings: Vec<String>,
}

impl<'a> Builder<'_, 'a> {
    /// Merges link `name` (at `placement` in `body`) into that body: its
    /// inertia, frame and collision shapes, then every subtree hanging from
    /// it except through the chain joint `skip`, depth first in file order
    /// (with an explicit stack: a deep tree must not overflow the call
    /// stack).
    fn attach_link(
        &mut self,
        name: &'a str,
        body: usize,
        placement: &Pose,
        skip: Option<&str>,
    ) -> Result<()> {
        let tree = self.tree;
        let mut stack: Vec<(&'a str, Pose)> = vec![(name, *placement)];
        while let Some((name, placement)) = stack.pop() {
            let link = tree.links[name];
            self.merge_inertia(link, body, &placement)?;
            self.frames.push(Frame {
                name: name.into(),
                body,
                placement,
            });
            self.add_collisions(link, body, &placement)?;
            for j in tree.children(name).iter().rev() {
                if Some(j.name.as_str()) == skip {
                    continue;
                }
                let locked = if is_moving(j) {
                    let value =
                        tree.locked_value(j, self.options, self.on_chain, &mut self.warnings)?;
                    motion(joint_kind(j), &unit_axis(j)?, value)
                } else {
                    // Fixed joints, and planar / floating / spherical joints
                    // off the chain, which are locked at their zero pose.
                    Pose::IDENTITY
                };
                let child = placement.compose(&pose_of(&j.origin)).compose(&locked);
                stack.push((j.child.link.as_str(), child));
            }
        }
        Ok(())
    }

    /// Adds a link's inertia to its body. The fixed base's inertia is
    /// never used, so an invalid inertia of a link merged into it is a
    /// warning, not an error.
    fn merge_inertia(&mut self, link: &urdf_rs::Link, body: usize, placement: &Pose) -> Result<()> {
        let inertia = link_inertia(link);
        let what = format!("link '{}'", link.name);
        if let Err(e) = inertia.check(&what) {
            if body == 0 {
                self.warnings.push(format!(
                    "{e} (the link is fixed to the base; its inertia is ignored)"
                ));
                return Ok(());
            }
            return Err(e);
        }
        let inertia = inertia.transformed(&placement.rotation, &placement.translation);
        self.bodies[body].inertia = self.bodies[body].inertia.combined(&inertia);
        Ok(())
    }

    /// The vertices of mesh `filename`, scaled and placed in the body frame.
    fn mesh_vertices(
        &self,
        filename: &str,
        scale: &Vector3<f64>,
        at: &Pose,
    ) -> std::result::Result<(Vec<Vector3<f64>>, String), String> {
        let (raw, source) = match self.files {
            MeshFiles::Embedded(table) => {
                let bytes = table
                    .iter()
                    .find(|(uri, _)| *uri == filename)
                    .map(|(_, b)| *b)
                    .ok_or_else(|| "not among the meshes shipped with the crate".to_string())?;
                (mesh::read_vertices(bytes, filename)?, filename.to_string())
            }
            MeshFiles::Disk => {
                let path = mesh::resolve(
                    filename,
                    &self.package_dirs,
                    self.options.urdf_dir.as_deref(),
                )?;
                let bytes = std::fs::read(&path)
                    .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
                let name = path.display().to_string();
                (mesh::read_vertices(&bytes, &name)?, name)
            }
        };
        Ok((mesh::place_vertices(&raw, scale, at)?, source))
    }

    fn add_collisions(
        &mut self,
        link: &urdf_rs::Link,
        body: usize,
        placement: &Pose,
    ) -> Result<()> {
        for (k, c) in link.collision.iter().enumerate() {
            let name = format!("{}#{k}", link.name);
            let at = placement.compose(&pose_of(&c.origin));
            let what = format!("link '{}' collision {k}", link.name);
            let positive = |v: f64, field: &str| -> Result<f64> {
                if v.is_finite() && v > 0.0 {
                    Ok(v)
                } else {
                    Err(Error::invalid(
                        format!("{what}.{field}"),
                        format!("must be > 0, got {v}"),
                    ))
                }
            };
            // Cylinders and capsules lie along their local z axis; a sphere
            // is a capsule of length 0.
            let mut push_capsule = |radius: f64, half: f64| {
                self.capsules.push(LinkCapsule {
                    name: name.clone(),
                    body,
                    from: at.transform_point(&Vector3::new(0.0, 0.0, -half)),
                    to: at.transform_point(&Vector3::new(0.0, 0.0, half)),
                    radius,
                });
            };
            match &c.geometry {
                urdf_rs::Geometry::Cylinder { radius, length }
                | urdf_rs::Geometry::Capsule { radius, length } => {
                    push_capsule(positive(*radius, "radius")?, 0.5 * length.max(0.0));
                }
                urdf_rs::Geometry::Sphere { radius } => {
                    push_capsule(positive(*radius, "radius")?, 0.0);
                }
                urdf_rs::Geometry::Box { size } => {
                    let half = Vector3::new(
                        positive(size.0[0], "size")? * 0.5,
                        positive(size.0[1], "size")? * 0.5,
                        positive(size.0[2], "size")? * 0.5,
                    );
                    self.boxes.push(LinkBox {
                        name,
                        body,
                        placement: at,
                        half_extents: half,
                    });
                }
                urdf_rs::Geometry::Mesh { filename, scale } => {
                    let scale = scale
                        .as_ref()
                        .map_or(Vector3::repeat(1.0), |s| Vector3::from(s.0));
                    match self.mesh_vertices(filename, &scale, &at) {
                        Ok((vertices, source)) => match self.options.collision {
                            MeshCollision::Hulls => self.meshes.push(LinkMesh {
                                name,
                                body,
                                vertices,
                                source,
                            }),
                            MeshCollision::Capsules => self
                                .capsules
                                .push(mesh::bounding_capsule(&name, body, &vertices)),
                        },
                        Err(reason) if self.options.ignore_missing_meshes => {
                            self.warnings.push(format!(
                                "link '{}' collision {k}: mesh '{filename}' ignored: {reason}",
                                link.name
                            ));
                        }
                        Err(reason) => {
                            return Err(mesh::mesh_error(&link.name, k, filename, &reason))
                        }
                    }
                }
            }
        }
        Ok(())
    }
}
