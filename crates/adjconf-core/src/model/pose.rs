//! Rigid transforms as a rotation matrix and a translation.
//!
//! Kinematics composes many transforms per call; a matrix rotation composes
//! with 27 multiplications and no normalisation, which is why this is not
//! nalgebra's quaternion-based `Isometry3` (conversions are provided).

use crate::error::{check_finite, Error, Result};
use nalgebra::{Isometry3, Matrix3, Matrix4, Rotation3, Translation3, UnitQuaternion, Vector3};

/// A rigid transform `x ↦ rotation · x + translation`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Rotation matrix (orthonormal, det +1).
    pub rotation: Matrix3<f64>,
    /// Translation.
    pub translation: Vector3<f64>,
}

impl Default for Pose {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Pose {
    /// The identity transform.
    pub const IDENTITY: Pose = Pose {
        rotation: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        translation: Vector3::new(0.0, 0.0, 0.0),
    };

    /// A pure translation.
    pub fn translation(x: f64, y: f64, z: f64) -> Self {
        Pose {
            rotation: Matrix3::identity(),
            translation: Vector3::new(x, y, z),
        }
    }

    /// A rotation by `angle` about the unit `axis`.
    pub fn rotation_about(axis: &Vector3<f64>, angle: f64) -> Self {
        Pose {
            rotation: rotation_about(axis, angle),
            translation: Vector3::zeros(),
        }
    }

    /// Rotation about x.
    pub fn rot_x(angle: f64) -> Self {
        Self::rotation_about(&Vector3::x(), angle)
    }

    /// Rotation about z.
    pub fn rot_z(angle: f64) -> Self {
        Self::rotation_about(&Vector3::z(), angle)
    }

    /// From URDF's `xyz` and `rpy`: `R = Rz(yaw)·Ry(pitch)·Rx(roll)`.
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        Pose {
            rotation: rpy_matrix(rpy),
            translation: Vector3::from(xyz),
        }
    }

    /// `self · other`.
    #[inline]
    pub fn compose(&self, other: &Pose) -> Pose {
        Pose {
            rotation: self.rotation * other.rotation,
            translation: self.translation + self.rotation * other.translation,
        }
    }

    /// The inverse transform.
    pub fn inverse(&self) -> Pose {
        let rt = self.rotation.transpose();
        Pose {
            rotation: rt,
            translation: -(rt * self.translation),
        }
    }

    /// Maps a point of this frame into the parent frame.
    #[inline]
    pub fn transform_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * p + self.translation
    }

    /// The homogeneous 4×4 matrix.
    pub fn to_matrix(&self) -> Matrix4<f64> {
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rotation);
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.translation);
        m
    }

    /// As nalgebra's `Isometry3` (for geometry libraries).
    pub fn to_isometry(&self) -> Isometry3<f64> {
        let rotation =
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(self.rotation));
        Isometry3::from_parts(Translation3::from(self.translation), rotation)
    }

    /// From nalgebra's `Isometry3`.
    pub fn from_isometry(iso: &Isometry3<f64>) -> Self {
        Pose {
            rotation: *iso.rotation.to_rotation_matrix().matrix(),
            translation: iso.translation.vector,
        }
    }

    /// Checks that the numbers are finite and the rotation orthonormal.
    pub fn check(&self, what: &str) -> Result<()> {
        check_finite(what, self.rotation.as_slice())?;
        check_finite(what, self.translation.as_slice())?;
        let err = (self.rotation.transpose() * self.rotation - Matrix3::identity())
            .abs()
            .max();
        if err > 1e-9 || self.rotation.determinant() < 0.0 {
            return Err(Error::invalid(
                what,
                "rotation is not orthonormal with det +1",
            ));
        }
        Ok(())
    }
}

/// Rotation matrix of `angle` about the unit `axis` (Rodrigues).
#[inline]
pub fn rotation_about(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    rotation_about_sc(axis, s, c)
}

/// Rodrigues' formula from a precomputed sine and cosine.
#[inline]
pub(crate) fn rotation_about_sc(a: &Vector3<f64>, s: f64, c: f64) -> Matrix3<f64> {
    let t = 1.0 - c;
    let (x, y, z) = (a.x, a.y, a.z);
    Matrix3::new(
        t * x * x + c,
        t * x * y - s * z,
        t * x * z + s * y,
        t * x * y + s * z,
        t * y * y + c,
        t * y * z - s * x,
        t * x * z - s * y,
        t * y * z + s * x,
        t * z * z + c,
    )
}

/// `Rz(yaw)·Ry(pitch)·Rx(roll)` (URDF's rpy, also the scenario box rotation).
pub fn rpy_matrix(rpy: [f64; 3]) -> Matrix3<f64> {
    let [r, p, y] = rpy;
    rotation_about(&Vector3::z(), y)
        * rotation_about(&Vector3::y(), p)
        * rotation_about(&Vector3::x(), r)
}
