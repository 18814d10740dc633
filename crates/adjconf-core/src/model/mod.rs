//! The robot as constants: joints, bodies, inertias, limits, named frames,
//! named points and collision capsules.
//!
//! A [`Model`] is a serial chain of `n` joints (revolute or prismatic) on a
//! fixed base. Body `0` is the base; body `i` (1 ≤ i ≤ n) is carried by joint
//! `i - 1` (joints are numbered from 0 in code, so `q[i - 1]` moves body `i`).
//! For a DH table, body `i` is DH frame `{i}`; for a URDF, body `i` is the
//! child link of the `i`-th moving joint of the chain, with every link fixed
//! to it merged in.
//!
//! Each joint's motion is `before · M(q) · after`: a fixed placement in the
//! parent body, the motion `M` (a rotation about, or a translation along, a
//! unit axis of the joint frame), then a fixed placement of the body frame.
//! Both DH conventions and URDF joints are instances of this form.
//!
//! The model is immutable once built and shared across threads; every
//! per-call buffer lives in [`crate::algorithm::Data`].

mod dh;
mod inertia;
mod mesh;
pub(crate) mod pose;
mod presets;
mod srdf;
mod urdf;

pub use dh::{DhConvention, DhRow};
pub use inertia::Inertia;
pub(crate) use mesh::bounding_capsule;
pub use mesh::{LinkMesh, MeshCollision};
pub use pose::Pose;
pub use presets::{Planar2rParams, PANDA_SRDF, PANDA_URDF, PUMA560_TAU_MAX, UR5_SRDF, UR5_URDF};
pub use urdf::UrdfOptions;

use crate::error::{check_finite, Error, Result};
use nalgebra::Vector3;

/// The kind of a joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the joint axis (URDF `revolute` and `continuous`).
    Revolute,
    /// Translation along the joint axis.
    Prismatic,
}

/// One joint of the chain and the limits of its actuator.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Name (URDF joint name, or `joint1`, `joint2`, … for DH tables).
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Placement of the joint frame in the parent body frame, before the motion.
    pub before: Pose,
    /// Unit axis of the motion, in the joint frame.
    pub axis: Vector3<f64>,
    /// Placement of the body frame in the moved joint frame.
    pub after: Pose,
    /// Position limits `[lower, upper]` (rad or m; ±∞ for a continuous joint).
    pub limits: [f64; 2],
    /// Velocity limit (rad/s or m/s; ∞ when unknown).
    pub velocity_limit: f64,
    /// Torque (force) limits `[τ_lo, τ_hi]` (N·m or N; ±∞ when unknown).
    pub torque_limits: [f64; 2],
}

/// A rigid body of the chain: its name and inertia in its own frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Name (URDF link name, `base` / `link1` … for DH tables).
    pub name: String,
    /// Mass, centre of mass and rotational inertia, in the body frame.
    pub inertia: Inertia,
}

/// A named frame fixed to a body (every URDF link has one).
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Name, e.g. a URDF link name.
    pub name: String,
    /// The body it is fixed to.
    pub body: usize,
    /// Its placement in the body frame.
    pub placement: Pose,
}

/// A named point fixed to a body (the tracked and significant points).
#[derive(Debug, Clone, PartialEq)]
pub struct NamedPoint {
    /// Name, e.g. `"wrist"`.
    pub name: String,
    /// The body it is fixed to.
    pub body: usize,
    /// Its position in the body frame.
    pub at: Vector3<f64>,
}

/// A collision capsule ("cylisphere": a segment with a radius) fixed to a body.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkCapsule {
    /// Name, for reports (e.g. `"forearm"`).
    pub name: String,
    /// The body it is fixed to.
    pub body: usize,
    /// First end point of the segment, in the body frame.
    pub from: Vector3<f64>,
    /// Second end point of the segment, in the body frame.
    pub to: Vector3<f64>,
    /// Radius (m), > 0.
    pub radius: f64,
}

/// A collision box fixed to a body (from URDF `<collision><box>`).
#[derive(Debug, Clone, PartialEq)]
pub struct LinkBox {
    /// Name, for reports.
    pub name: String,
    /// The body it is fixed to.
    pub body: usize,
    /// Placement of the box centre and axes in the body frame.
    pub placement: Pose,
    /// Half-extents along the box axes (m), each > 0.
    pub half_extents: Vector3<f64>,
}

/// Self-collision between the robot's own parts: every pair of parts on
/// bodies that are neither the same nor adjacent in the chain, minus the
/// link pairs disabled (by an SRDF).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SelfCollision {
    /// Link-name pairs never checked against each other (order irrelevant).
    pub disabled: Vec<(String, String)>,
}

impl SelfCollision {
    /// Whether the pair of links `a`, `b` is disabled.
    pub fn is_disabled(&self, a: &str, b: &str) -> bool {
        self.disabled
            .iter()
            .any(|(x, y)| (x == a && y == b) || (x == b && y == a))
    }
}

/// The link a collision part belongs to: the `<link>` of a `"<link>#<k>"`
/// part name, or the whole name for a part named otherwise.
pub fn part_link(name: &str) -> &str {
    name.rsplit_once('#').map_or(name, |(link, _)| link)
}

/// An immutable robot description. See the [module docs](self).
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// Robot name.
    pub name: String,
    /// The `n` joints, in chain order.
    pub joints: Vec<Joint>,
    /// The `n + 1` bodies; body 0 is the fixed base.
    pub bodies: Vec<Body>,
    /// Gravity in the base frame (m/s²).
    pub gravity: Vector3<f64>,
    /// Named frames (URDF links; DH frames `frame0` … `frame{n}`).
    pub frames: Vec<Frame>,
    /// Named points (PUMA preset: elbow, wrist, tool).
    pub points: Vec<NamedPoint>,
    /// Collision capsules on the links.
    pub capsules: Vec<LinkCapsule>,
    /// Collision boxes on the links.
    pub boxes: Vec<LinkBox>,
    /// Collision meshes on the links (each checked as its convex hull).
    pub meshes: Vec<LinkMesh>,
    /// Self-collision checking (`None`: off, as for the presets built from
    /// tables).
    pub self_collision: Option<SelfCollision>,
    /// What the import could not honour and the caller chose to skip (e.g.
    /// an unreadable mesh with `ignore_missing_meshes`), for reports.
    pub warnings: Vec<String>,
    /// The point that tracks the workspace grid, if the model names one.
    pub tracked_point: Option<String>,
    /// The significant points of condition 2 (seed 001 eq. 1).
    pub significant_points: Vec<String>,
}

impl Model {
    /// Number of joints (degrees of freedom), `n`.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Total mass of the moving bodies (1 … n), kg.
    pub fn moving_mass(&self) -> f64 {
        self.bodies[1..].iter().map(|b| b.inertia.mass).sum()
    }

    /// Index of the body named `name`, or of the body of the frame named
    /// `name`, or `name` parsed as a body index (`"0"` … `"n"`).
    pub fn body_index(&self, name: &str) -> Result<usize> {
        if let Some(i) = self.bodies.iter().position(|b| b.name == name) {
            return Ok(i);
        }
        if let Some(f) = self.frames.iter().find(|f| f.name == name) {
            return Ok(f.body);
        }
        match name.parse::<usize>() {
            Ok(i) if i < self.bodies.len() => Ok(i),
            _ => Err(Error::UnknownName {
                what: "link".into(),
                name: name.into(),
                hint: format!(
                    "; links are 0..={} or one of: {}",
                    self.dof(),
                    self.frames
                        .iter()
                        .map(|f| f.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            }),
        }
    }

    /// Where a point given in the frame of `link` (a body name, a frame
    /// name such as a URDF link merged into its parent body, or a body index)
    /// sits: its body and its position in that body's frame.
    pub fn locate(&self, link: &str, at: &Vector3<f64>) -> Result<(usize, Vector3<f64>)> {
        if let Some(f) = self.frames.iter().find(|f| f.name == link) {
            return Ok((f.body, f.placement.transform_point(at)));
        }
        Ok((self.body_index(link)?, *at))
    }

    /// Checks that `body` is a valid body index, naming `what` otherwise.
    pub fn check_body(&self, what: &str, body: usize) -> Result<()> {
        if body < self.bodies.len() {
            Ok(())
        } else {
            Err(Error::invalid(
                what,
                format!(
                    "link {body} does not exist (the model has links 0..={})",
                    self.dof()
                ),
            ))
        }
    }

    /// The named point `name`.
    pub fn point(&self, name: &str) -> Result<&NamedPoint> {
        self.points
            .iter()
            .find(|p| p.name == name)
            .ok_or_else(|| Error::UnknownName {
                what: "point".into(),
                name: name.into(),
                hint: format!(
                    "; the model's points are: {}",
                    self.points
                        .iter()
                        .map(|p| p.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            })
    }

    /// The frame named `name`.
    pub fn frame(&self, name: &str) -> Result<&Frame> {
        self.frames
            .iter()
            .find(|f| f.name == name)
            .ok_or_else(|| Error::UnknownName {
                what: "frame".into(),
                name: name.into(),
                hint: String::new(),
            })
    }

    /// Adds or replaces (by name) a named point, after checking it.
    pub fn set_point(&mut self, point: NamedPoint) -> Result<()> {
        self.check_body(&format!("point '{}'.link", point.name), point.body)?;
        check_finite(&format!("point '{}'.at", point.name), point.at.as_slice())?;
        match self.points.iter_mut().find(|p| p.name == point.name) {
            Some(p) => *p = point,
            None => self.points.push(point),
        }
        Ok(())
    }

    /// Adds a collision capsule, after checking it.
    pub fn add_capsule(&mut self, capsule: LinkCapsule) -> Result<()> {
        self.check_capsule(&capsule)?;
        self.capsules.push(capsule);
        Ok(())
    }

    fn check_capsule(&self, capsule: &LinkCapsule) -> Result<()> {
        let what = format!("capsule '{}'", capsule.name);
        self.check_body(&format!("{what}.link"), capsule.body)?;
        check_finite(&format!("{what}.from"), capsule.from.as_slice())?;
        check_finite(&format!("{what}.to"), capsule.to.as_slice())?;
        if !(capsule.radius.is_finite() && capsule.radius > 0.0) {
            return Err(Error::invalid(
                format!("{what}.radius"),
                format!("must be a finite number > 0, got {}", capsule.radius),
            ));
        }
        Ok(())
    }

    /// Checks a configuration: length `n`, finite values.
    pub fn check_configuration(&self, what: &str, q: &[f64]) -> Result<()> {
        crate::error::check_vector(what, self.dof(), q)
    }

    /// Checks that `q` lies within the joint limits (with tolerance `tol`),
    /// naming the first joint outside them.
    pub fn check_within_limits(&self, what: &str, q: &[f64], tol: f64) -> Result<()> {
        self.check_configuration(what, q)?;
        for (i, (j, &qi)) in self.joints.iter().zip(q).enumerate() {
            if qi < j.limits[0] - tol || qi > j.limits[1] + tol {
                return Err(Error::invalid(
                    format!("{what}[{i}]"),
                    format!(
                        "{qi} is outside the limits [{}, {}] of joint '{}'",
                        j.limits[0], j.limits[1], j.name
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Checks the whole model (used by every constructor): finite numbers,
    /// unit axes, valid limits and inertias, bodies referenced by frames,
    /// points and capsules exist.
    pub fn validate(&self) -> Result<()> {
        if self.bodies.len() != self.joints.len() + 1 {
            return Err(Error::Model {
                reason: format!(
                    "{} joints need {} bodies, got {}",
                    self.joints.len(),
                    self.joints.len() + 1,
                    self.bodies.len()
                ),
            });
        }
        check_finite("gravity", self.gravity.as_slice())?;
        for (i, j) in self.joints.iter().enumerate() {
            let what = format!("joint {i} ('{}')", j.name);
            j.before.check(&format!("{what}.before"))?;
            j.after.check(&format!("{what}.after"))?;
            check_finite(&format!("{what}.axis"), j.axis.as_slice())?;
            if (j.axis.norm() - 1.0).abs() > 1e-9 {
                return Err(Error::invalid(
                    format!("{what}.axis"),
                    format!("must be a unit vector, has norm {}", j.axis.norm()),
                ));
            }
            if j.limits[0].is_nan() || j.limits[1].is_nan() || j.limits[0] > j.limits[1] {
                return Err(Error::invalid(
                    format!("{what}.limits"),
                    format!("need lower <= upper, got {:?}", j.limits),
                ));
            }
            let [lo, hi] = j.torque_limits;
            if lo.is_nan() || hi.is_nan() || lo >= hi || lo > 0.0 || hi < 0.0 {
                return Err(Error::invalid(
                    format!("{what}.torque_limits"),
                    format!(
                        "need lower <= 0 <= upper and lower < upper, got {:?}",
                        j.torque_limits
                    ),
                ));
            }
            if j.velocity_limit.is_nan() || j.velocity_limit <= 0.0 {
                return Err(Error::invalid(
                    format!("{what}.velocity_limit"),
                    format!("must be > 0, got {}", j.velocity_limit),
                ));
            }
        }
        for (i, b) in self.bodies.iter().enumerate() {
            b.inertia.check(&format!("link {i} ('{}')", b.name))?;
        }
        for f in &self.frames {
            self.check_body(&format!("frame '{}'.link", f.name), f.body)?;
            f.placement.check(&format!("frame '{}'", f.name))?;
        }
        for p in &self.points {
            self.check_body(&format!("point '{}'.link", p.name), p.body)?;
            check_finite(&format!("point '{}'.at", p.name), p.at.as_slice())?;
        }
        for c in &self.capsules {
            self.check_capsule(c)?;
        }
        for b in &self.boxes {
            let what = format!("box '{}'", b.name);
            self.check_body(&format!("{what}.link"), b.body)?;
            b.placement.check(&what)?;
            if !b.half_extents.iter().all(|h| h.is_finite() && *h > 0.0) {
                return Err(Error::invalid(
                    format!("{what}.half_extents"),
                    format!(
                        "must be finite and > 0, got {:?}",
                        b.half_extents.as_slice()
                    ),
                ));
            }
        }
        for m in &self.meshes {
            let what = format!("mesh '{}'", m.name);
            self.check_body(&format!("{what}.link"), m.body)?;
            if m.vertices.len() < 4 {
                return Err(Error::invalid(
                    format!("{what}.vertices"),
                    format!(
                        "a solid needs at least 4 vertices, got {}",
                        m.vertices.len()
                    ),
                ));
            }
            for v in &m.vertices {
                check_finite(&format!("{what}.vertices"), v.as_slice())?;
            }
        }
        if let Some(t) = &self.tracked_point {
            self.point(t)?;
        }
        for s in &self.significant_points {
            self.point(s)?;
        }
        Ok(())
    }
}
