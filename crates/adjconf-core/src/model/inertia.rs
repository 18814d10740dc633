//! Rigid-body inertial parameters.

use crate::error::{check_finite, Error, Result};
use nalgebra::{Matrix3, SymmetricEigen, Vector3};

/// Negative inertia eigenvalues down to this (kg·m²) are rounding of zero.
const ROUNDING_INERTIA: f64 = 1e-15;

/// Mass, centre of mass and rotational inertia of a body, in its frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    /// Mass (kg), ≥ 0.
    pub mass: f64,
    /// Centre of mass in the body frame (m).
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass, body axes (kg·m²);
    /// symmetric positive semi-definite.
    pub rotational: Matrix3<f64>,
}

impl Default for Inertia {
    fn default() -> Self {
        Self::ZERO
    }
}

impl Inertia {
    /// No mass, no inertia.
    pub const ZERO: Inertia = Inertia {
        mass: 0.0,
        com: Vector3::new(0.0, 0.0, 0.0),
        rotational: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// A slender rod of `mass` and `length` lying along x, its centre of
    /// mass at `(com, 0, 0)` (the planar 2R links): `I = m·L²/12` about the
    /// two transverse axes, 0 about the rod.
    pub fn slender_rod_x(mass: f64, length: f64, com: f64) -> Self {
        let i = mass * length * length / 12.0;
        Inertia {
            mass,
            com: Vector3::new(com, 0.0, 0.0),
            rotational: Matrix3::from_diagonal(&Vector3::new(0.0, i, i)),
        }
    }

    /// This inertia seen in a parent frame where this frame has placement
    /// `(rotation, translation)`.
    pub fn transformed(&self, rotation: &Matrix3<f64>, translation: &Vector3<f64>) -> Inertia {
        Inertia {
            mass: self.mass,
            com: rotation * self.com + translation,
            rotational: rotation * self.rotational * rotation.transpose(),
        }
    }

    /// The inertia of the union of two bodies given in the same frame
    /// (parallel-axis theorem about the common centre of mass).
    pub fn combined(&self, other: &Inertia) -> Inertia {
        let mass = self.mass + other.mass;
        if mass <= 0.0 {
            return Inertia {
                mass: 0.0,
                com: Vector3::zeros(),
                rotational: self.rotational + other.rotational,
            };
        }
        let com = (self.com * self.mass + other.com * other.mass) / mass;
        let shift = |m: f64, d: Vector3<f64>| {
            (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * m
        };
        Inertia {
            mass,
            com,
            rotational: self.rotational
                + shift(self.mass, self.com - com)
                + other.rotational
                + shift(other.mass, other.com - com),
        }
    }

    /// Checks: finite, mass ≥ 0, inertia symmetric positive semi-definite.
    pub fn check(&self, what: &str) -> Result<()> {
        if !self.mass.is_finite() || self.mass < 0.0 {
            return Err(Error::invalid(
                format!("{what}.mass"),
                format!("must be finite and >= 0, got {}", self.mass),
            ));
        }
        check_finite(&format!("{what}.com"), self.com.as_slice())?;
        check_finite(&format!("{what}.inertia"), self.rotational.as_slice())?;
        let scale = self.rotational.abs().max().max(1e-12);
        let asym = (self.rotational - self.rotational.transpose()).abs().max();
        if asym > 1e-9 * scale {
            return Err(Error::invalid(
                format!("{what}.inertia"),
                format!("must be symmetric (asymmetry {asym:.3e})"),
            ));
        }
        let eig = SymmetricEigen::new(self.rotational).eigenvalues;
        let min = eig.min();
        // Files round zero inertias to values like 1e-20 kg·m²: negative
        // eigenvalues below 1e-15 kg·m² (far under any physical inertia)
        // are rounding, whatever the scale.
        if min < -(1e-9 * scale).max(ROUNDING_INERTIA) {
            return Err(Error::invalid(
                format!("{what}.inertia"),
                format!("must be positive semi-definite (smallest eigenvalue {min:.6e})"),
            ));
        }
        Ok(())
    }
}
