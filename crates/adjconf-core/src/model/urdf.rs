//! URDF import: `urdf-rs` parses, this module converts by hand.
//!
//! A chain is taken from a base link to a tip link. Fixed joints merge their
//! child link into the current body; links that hang off the chain (grippers)
//! are merged as fixed bodies, their joints locked at 0 or at the values the
//! caller gives. Every link on or off the chain keeps a named [`Frame`].
//! `<collision>` cylinders, capsules and spheres become [`LinkCapsule`]s and
//! boxes become [`LinkBox`]es on their bodies; meshes are skipped.

use super::{Body, Frame, Inertia, Joint, JointKind, LinkBox, LinkCapsule, Model, Pose};
use crate::error::{Error, Result};
use nalgebra::{Matrix3, Vector3};
use std::collections::{HashMap, HashSet};

/// Options of the URDF import.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct UrdfOptions {
    /// The base link (default: the URDF's root link).
    pub base: Option<String>,
    /// The tip link (default: the end of the longest chain of moving joints
    /// from the base, when it is unique).
    pub tip: Option<String>,
    /// Values at which joints off the chain are locked (default 0).
    pub locked: HashMap<String, f64>,
}

impl Model {
    /// Reads a URDF file and builds the chain described by `options`.
    pub fn from_urdf_file(path: &std::path::Path, options: &UrdfOptions) -> Result<Model> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::Parse {
            what: path.display().to_string(),
            reason: e.to_string(),
        })?;
        Self::from_urdf_str(&text, options)
    }

    /// Parses URDF text and builds the chain described by `options`.
    pub fn from_urdf_str(text: &str, options: &UrdfOptions) -> Result<Model> {
        let robot = urdf_rs::read_from_string(text).map_err(|e| Error::Parse {
            what: "urdf".into(),
            reason: e.to_string(),
        })?;
        Self::from_urdf(&robot, options)
    }

    /// Converts a parsed URDF into a model.
    pub fn from_urdf(robot: &urdf_rs::Robot, options: &UrdfOptions) -> Result<Model> {
        UrdfTree::new(robot)?.build(options)
    }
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
}

fn pose_of(p: &urdf_rs::Pose) -> Pose {
    Pose::from_xyz_rpy(p.xyz.0, p.rpy.0)
}

fn is_moving(j: &urdf_rs::Joint) -> Result<bool> {
    use urdf_rs::JointType::*;
    match j.joint_type {
        Revolute | Continuous | Prismatic => Ok(true),
        Fixed => Ok(false),
        Floating | Planar | Spherical => Err(model_error(format!(
            "joint '{}': type {:?} is not supported (revolute, continuous, prismatic and fixed are)",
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

impl<'a> UrdfTree<'a> {
    fn new(robot: &'a urdf_rs::Robot) -> Result<Self> {
        let mut links = HashMap::new();
        for l in &robot.links {
            if links.insert(l.name.as_str(), l).is_some() {
                return Err(model_error(format!("link '{}' is defined twice", l.name)));
            }
        }
        let mut parent_joint = HashMap::new();
        let mut child_joints: HashMap<&str, Vec<&urdf_rs::Joint>> = HashMap::new();
        for j in &robot.joints {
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
        })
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

    /// Number of moving joints on the path from `link` down to its deepest leaf,
    /// and that leaf; `None` for the leaf when two leaves tie.
    fn deepest(&self, link: &'a str) -> Result<(usize, Option<&'a str>)> {
        let children = self
            .child_joints
            .get(link)
            .map(Vec::as_slice)
            .unwrap_or(&[]);
        if children.is_empty() {
            return Ok((0, Some(link)));
        }
        let mut best: (usize, Option<&str>) = (0, None);
        let mut first = true;
        for j in children {
            let (d, leaf) = self.deepest(&j.child.link)?;
            let d = d + usize::from(is_moving(j)?);
            if first || d > best.0 {
                best = (d, leaf);
                first = false;
            } else if d == best.0 {
                best.1 = None;
            }
        }
        Ok(best)
    }

    fn build(&self, options: &UrdfOptions) -> Result<Model> {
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
            None => match self.deepest(base)? {
                (_, Some(leaf)) => leaf,
                (_, None) => {
                    return Err(model_error(format!(
                        "several tip links are equally deep below '{base}': name the tip"
                    )))
                }
            },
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
        for name in options.locked.keys() {
            if !self.robot.joints.iter().any(|j| &j.name == name) {
                return Err(Error::UnknownName {
                    what: "locked joint".into(),
                    name: name.clone(),
                    hint: String::new(),
                });
            }
            if on_chain.contains(name.as_str()) {
                return Err(Error::invalid(
                    format!("locked joint '{name}'"),
                    "is on the chain from base to tip; only joints off the chain can be locked",
                ));
            }
        }

        let mut builder = Builder {
            tree: self,
            options,
            joints: Vec::new(),
            bodies: vec![Body {
                name: base.into(),
                inertia: Inertia::ZERO,
            }],
            frames: Vec::new(),
            capsules: Vec::new(),
            boxes: Vec::new(),
        };
        // Attach the base link and everything off the chain hanging from it.
        let mut next_on_chain = chain.first().map(|j| j.name.as_str());
        builder.attach_link(base, 0, &Pose::IDENTITY, next_on_chain)?;
        let mut placement = Pose::IDENTITY; // of the current link in the current body
        for (k, j) in chain.iter().enumerate() {
            next_on_chain = chain.get(k + 1).map(|j| j.name.as_str());
            let origin = placement.compose(&pose_of(&j.origin));
            if is_moving(j)? {
                let limits = match j.joint_type {
                    urdf_rs::JointType::Continuous => [f64::NEG_INFINITY, f64::INFINITY],
                    _ => [j.limit.lower, j.limit.upper],
                };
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
                    kind: joint_kind(j),
                    before: origin,
                    axis: unit_axis(j)?,
                    after: Pose::IDENTITY,
                    limits,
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
        let model = Model {
            name: self.robot.name.clone(),
            joints: builder.joints,
            bodies: builder.bodies,
            gravity: Vector3::new(0.0, 0.0, -9.81),
            frames: builder.frames,
            points: Vec::new(),
            capsules: builder.capsules,
            boxes: builder.boxes,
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
    joints: Vec<Joint>,
    bodies: Vec<Body>,
    frames: Vec<Frame>,
    capsules: Vec<LinkCapsule>,
    boxes: Vec<LinkBox>,
}

impl Builder<'_, '_> {
    /// Merges link `name` (at `placement` in `body`) into that body: its
    /// inertia, frame and collision shapes, then recursively every subtree
    /// hanging from it except the chain joint `skip`.
    fn attach_link(
        &mut self,
        name: &str,
        body: usize,
        placement: &Pose,
        skip: Option<&str>,
    ) -> Result<()> {
        let link = self.tree.links[name];
        let inertia = link_inertia(link);
        inertia.check(&format!("link '{name}'"))?;
        let inertia = inertia.transformed(&placement.rotation, &placement.translation);
        self.bodies[body].inertia = self.bodies[body].inertia.combined(&inertia);
        self.frames.push(Frame {
            name: name.into(),
            body,
            placement: *placement,
        });
        self.add_collisions(link, body, placement)?;
        let children = self
            .tree
            .child_joints
            .get(name)
            .cloned()
            .unwrap_or_default();
        for j in children {
            if Some(j.name.as_str()) == skip {
                continue;
            }
            let value = self.options.locked.get(&j.name).copied().unwrap_or(0.0);
            let locked = if is_moving(j)? {
                motion(joint_kind(j), &unit_axis(j)?, value)
            } else {
                Pose::IDENTITY
            };
            let child = placement.compose(&pose_of(&j.origin)).compose(&locked);
            self.attach_link(&j.child.link, body, &child, None)?;
        }
        Ok(())
    }

    fn add_collisions(
        &mut self,
        link: &urdf_rs::Link,
        body: usize,
        placement: &Pose,
    ) -> Result<()> {
        for (k, c) in link.collision.iter().enumerate() {
            let name = c
                .name
                .clone()
                .unwrap_or_else(|| format!("{}#{k}", link.name));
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
            // Cylinders and capsules lie along their local z axis.
            let segment = |half: f64| {
                (
                    at.transform_point(&Vector3::new(0.0, 0.0, -half)),
                    at.transform_point(&Vector3::new(0.0, 0.0, half)),
                )
            };
            match &c.geometry {
                urdf_rs::Geometry::Cylinder { radius, length }
                | urdf_rs::Geometry::Capsule { radius, length } => {
                    let r = positive(*radius, "radius")?;
                    let (from, to) = segment(0.5 * length.max(0.0));
                    self.capsules.push(LinkCapsule {
                        name,
                        body,
                        from,
                        to,
                        radius: r,
                    });
                }
                urdf_rs::Geometry::Sphere { radius } => {
                    let r = positive(*radius, "radius")?;
                    let (from, to) = segment(0.0);
                    self.capsules.push(LinkCapsule {
                        name,
                        body,
                        from,
                        to,
                        radius: r,
                    });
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
                urdf_rs::Geometry::Mesh { .. } => {}
            }
        }
        Ok(())
    }
}
