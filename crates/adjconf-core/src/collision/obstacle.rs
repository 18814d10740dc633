//! Obstacles as plain data (SPEC §2): what a scenario file describes, checked
//! once, before any shape is built.

use super::Polygon;
use crate::error::{check_finite, Error, Result};
use crate::model::pose::rpy_matrix;
use nalgebra::{Matrix3, Vector3};

/// A fixed obstacle, in the robot's base ("world") frame.
///
/// Every obstacle is a convex solid. The round ones are a core (a point, a
/// segment, a flat parallelogram) grown by a radius: that is how the seed
/// models them (its "cylispheres"), and it makes the signed distance to a link
/// capsule the signed distance between the two cores minus both radii.
#[derive(Debug, Clone, PartialEq)]
pub enum Obstacle {
    /// A ball.
    Sphere {
        /// Centre (m).
        center: Vector3<f64>,
        /// Radius (m), > 0.
        radius: f64,
    },
    /// A cylinder given by the centres of its end faces and its radius.
    ///
    /// Treated as the seed does (001 §3.3.2): as a capsule with the same end
    /// points and radius, i.e. with hemispherical end caps. The cap adds at
    /// most `radius` beyond each end point; scenario files keep the ends far
    /// from the robot when the difference matters.
    Cylinder {
        /// Centre of the first end face (m).
        from: Vector3<f64>,
        /// Centre of the second end face (m).
        to: Vector3<f64>,
        /// Radius (m), > 0.
        radius: f64,
    },
    /// A capsule ("cylisphere"): every point within `radius` of the segment.
    Capsule {
        /// First end point (m).
        from: Vector3<f64>,
        /// Second end point (m).
        to: Vector3<f64>,
        /// Radius (m), > 0.
        radius: f64,
    },
    /// A plate (seed 001 §3.3.3): every point within `half_thickness` of the
    /// flat parallelogram with vertices `P1, P2, P4 = P2 + P3 − P1, P3`.
    Plate {
        /// `P1, P2, P3`; `P1` is the corner between the edges `P1P2` and `P1P3`.
        vertices: [Vector3<f64>; 3],
        /// Half-thickness `e` (m), > 0.
        half_thickness: f64,
    },
    /// A rotated box.
    Box {
        /// Centre (m).
        center: Vector3<f64>,
        /// Half-extents along the box axes (m), each > 0.
        half_extents: Vector3<f64>,
        /// Roll, pitch, yaw (rad): `R = Rz(yaw)·Ry(pitch)·Rx(roll)`.
        rpy: [f64; 3],
    },
    /// A convex polygon of a planar scene, in the plane `z = 0`; it is
    /// modelled as a prism standing across that plane, so a planar robot's
    /// links see exactly the polygon.
    Polygon(Polygon),
}

/// Relative size below which three plate vertices count as collinear.
const COLLINEAR_TOLERANCE: f64 = 1e-9;

fn check_radius(what: &str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(
            what,
            format!("must be a finite number > 0, got {value}"),
        ))
    }
}

impl Obstacle {
    /// The kind as written in scenario files: `"sphere"`, `"cylinder"`,
    /// `"capsule"`, `"plate"`, `"box"`, `"polygon"`.
    pub fn kind(&self) -> &'static str {
        match self {
            Obstacle::Sphere { .. } => "sphere",
            Obstacle::Cylinder { .. } => "cylinder",
            Obstacle::Capsule { .. } => "capsule",
            Obstacle::Plate { .. } => "plate",
            Obstacle::Box { .. } => "box",
            Obstacle::Polygon(_) => "polygon",
        }
    }

    /// Checks the numbers, naming `what.field` (e.g. `obstacle[1].radius`):
    /// finite values, radius and half-thickness > 0, plate vertices not
    /// collinear, half-extents > 0. Polygons are checked when built.
    pub fn validate(&self, what: &str) -> Result<()> {
        match self {
            Obstacle::Sphere { center, radius } => {
                check_finite(&format!("{what}.center"), center.as_slice())?;
                check_radius(&format!("{what}.radius"), *radius)
            }
            Obstacle::Cylinder { from, to, radius } | Obstacle::Capsule { from, to, radius } => {
                check_finite(&format!("{what}.from"), from.as_slice())?;
                check_finite(&format!("{what}.to"), to.as_slice())?;
                check_radius(&format!("{what}.radius"), *radius)
            }
            Obstacle::Plate {
                vertices,
                half_thickness,
            } => {
                for (i, v) in vertices.iter().enumerate() {
                    check_finite(&format!("{what}.vertices[{i}]"), v.as_slice())?;
                }
                check_radius(&format!("{what}.half_thickness"), *half_thickness)?;
                let (u, v) = (vertices[1] - vertices[0], vertices[2] - vertices[0]);
                let scale = u.norm().max(v.norm());
                if scale == 0.0 || u.cross(&v).norm() <= COLLINEAR_TOLERANCE * scale * scale {
                    return Err(Error::invalid(
                        format!("{what}.vertices"),
                        "the three vertices are collinear (or coincide): they span no plate",
                    ));
                }
                Ok(())
            }
            Obstacle::Box {
                center,
                half_extents,
                rpy,
            } => {
                check_finite(&format!("{what}.center"), center.as_slice())?;
                check_finite(&format!("{what}.rotation"), rpy)?;
                check_finite(&format!("{what}.half_extents"), half_extents.as_slice())?;
                if let Some(i) = half_extents.iter().position(|h| *h <= 0.0) {
                    return Err(Error::invalid(
                        format!("{what}.half_extents[{i}]"),
                        format!("must be > 0, got {}", half_extents[i]),
                    ));
                }
                Ok(())
            }
            Obstacle::Polygon(_) => Ok(()),
        }
    }

    /// The smallest characteristic dimension (seed 001's `r_min` candidates):
    /// the radius of a sphere, cylinder or capsule, the half-thickness of a
    /// plate, the smallest half-extent of a box, half the smallest width of
    /// a polygon.
    pub fn min_dimension(&self) -> f64 {
        match self {
            Obstacle::Sphere { radius, .. }
            | Obstacle::Cylinder { radius, .. }
            | Obstacle::Capsule { radius, .. } => *radius,
            Obstacle::Plate { half_thickness, .. } => *half_thickness,
            Obstacle::Box { half_extents, .. } => half_extents.min(),
            Obstacle::Polygon(p) => 0.5 * p.min_width(),
        }
    }

    /// The fourth vertex `P2 + P3 − P1` of a plate.
    pub fn plate_fourth_vertex(vertices: &[Vector3<f64>; 3]) -> Vector3<f64> {
        vertices[1] + vertices[2] - vertices[0]
    }

    /// The rotation matrix of a box's roll-pitch-yaw.
    pub fn box_rotation(rpy: [f64; 3]) -> Matrix3<f64> {
        rpy_matrix(rpy)
    }
}
