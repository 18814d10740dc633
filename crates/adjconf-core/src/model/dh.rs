//! Denavit–Hartenberg tables, standard and modified (SPEC §1).

use super::{Body, Frame, Inertia, Joint, JointKind, Model, Pose};
use crate::error::{check_finite, Result};
use nalgebra::Vector3;

/// Which DH convention a table uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DhConvention {
    /// `T_{i-1,i} = Rz(θ_i + offset_i)·Tz(d_i)·Tx(a_i)·Rx(α_i)` (Corke's toolbox).
    Standard,
    /// `T_{i-1,i} = Rx(α_{i-1})·Tx(a_{i-1})·Rz(θ_i + offset_i)·Tz(d_i)` (Craig).
    Modified,
}

/// One row of a DH table: the geometry, limits and inertia of one link.
///
/// For a revolute joint the joint variable is θ (`θ = q + offset`, `theta`
/// is ignored); for a prismatic joint it is d (`d = d + q + offset`, θ =
/// `theta`).
#[derive(Debug, Clone, PartialEq)]
pub struct DhRow {
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Link length `a` (m).
    pub a: f64,
    /// Link twist `α` (rad).
    pub alpha: f64,
    /// Link offset `d` (m).
    pub d: f64,
    /// Fixed joint angle θ of a prismatic joint (rad).
    pub theta: f64,
    /// Offset added to the joint variable.
    pub offset: f64,
    /// Joint limits `[lower, upper]`.
    pub limits: [f64; 2],
    /// Link inertia in DH frame `{i}`.
    pub inertia: Inertia,
    /// Torque limits `[τ_lo, τ_hi]`.
    pub torque_limits: [f64; 2],
}

impl Default for DhRow {
    fn default() -> Self {
        DhRow {
            kind: JointKind::Revolute,
            a: 0.0,
            alpha: 0.0,
            d: 0.0,
            theta: 0.0,
            offset: 0.0,
            limits: [f64::NEG_INFINITY, f64::INFINITY],
            inertia: Inertia::ZERO,
            torque_limits: [f64::NEG_INFINITY, f64::INFINITY],
        }
    }
}

impl Model {
    /// Builds a model from a DH table. Body `i` is DH frame `{i}`; the frames
    /// are named `frame0` … `frame{n}` and the bodies `base`, `link1` … .
    pub fn from_dh(name: &str, convention: DhConvention, rows: &[DhRow]) -> Result<Model> {
        let mut joints = Vec::with_capacity(rows.len());
        let mut bodies = vec![Body {
            name: "base".into(),
            inertia: Inertia::ZERO,
        }];
        let mut frames = vec![Frame {
            name: "frame0".into(),
            body: 0,
            placement: Pose::IDENTITY,
        }];
        for (i, row) in rows.iter().enumerate() {
            let what = format!("dh row {i}");
            check_finite(&what, &[row.a, row.alpha, row.d, row.theta, row.offset])?;
            let tz = |d: f64| Pose::translation(0.0, 0.0, d);
            let tx = |a: f64| Pose::translation(a, 0.0, 0.0);
            let (before, after) = match (convention, row.kind) {
                (DhConvention::Standard, JointKind::Revolute) => (
                    Pose::rot_z(row.offset),
                    tz(row.d)
                        .compose(&tx(row.a))
                        .compose(&Pose::rot_x(row.alpha)),
                ),
                (DhConvention::Standard, JointKind::Prismatic) => (
                    Pose::rot_z(row.theta).compose(&tz(row.d + row.offset)),
                    tx(row.a).compose(&Pose::rot_x(row.alpha)),
                ),
                (DhConvention::Modified, JointKind::Revolute) => (
                    Pose::rot_x(row.alpha)
                        .compose(&tx(row.a))
                        .compose(&Pose::rot_z(row.offset)),
                    tz(row.d),
                ),
                (DhConvention::Modified, JointKind::Prismatic) => (
                    Pose::rot_x(row.alpha)
                        .compose(&tx(row.a))
                        .compose(&Pose::rot_z(row.theta))
                        .compose(&tz(row.d + row.offset)),
                    Pose::IDENTITY,
                ),
            };
            joints.push(Joint {
                name: format!("joint{}", i + 1),
                kind: row.kind,
                before,
                axis: Vector3::z(),
                after,
                limits: row.limits,
                velocity_limit: f64::INFINITY,
                torque_limits: row.torque_limits,
            });
            bodies.push(Body {
                name: format!("link{}", i + 1),
                inertia: row.inertia,
            });
            frames.push(Frame {
                name: format!("frame{}", i + 1),
                body: i + 1,
                placement: Pose::IDENTITY,
            });
        }
        let model = Model {
            name: name.into(),
            joints,
            bodies,
            gravity: Vector3::new(0.0, 0.0, -9.81),
            frames,
            points: Vec::new(),
            capsules: Vec::new(),
            boxes: Vec::new(),
            meshes: Vec::new(),
            self_collision: None,
            warnings: Vec::new(),
            tracked_point: None,
            significant_points: Vec::new(),
        };
        model.validate()?;
        Ok(model)
    }
}
