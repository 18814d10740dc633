//! Spatial (6D) vectors in world coordinates, taken at the world origin.

use crate::model::Inertia;
use nalgebra::{Matrix3, Vector3};

/// A spatial motion vector `[ω; v]`: angular velocity and the velocity of the
/// body point at the world origin (or their time derivatives).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Motion {
    /// Angular part.
    pub angular: Vector3<f64>,
    /// Linear part (at the world origin).
    pub linear: Vector3<f64>,
}

/// A spatial force vector `[n; f]`: moment about the world origin and force.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Force {
    pub moment: Vector3<f64>,
    pub force: Vector3<f64>,
}

impl Motion {
    pub(crate) const ZERO: Motion = Motion {
        angular: Vector3::new(0.0, 0.0, 0.0),
        linear: Vector3::new(0.0, 0.0, 0.0),
    };

    #[inline]
    pub(crate) fn scaled(&self, s: f64) -> Motion {
        Motion {
            angular: self.angular * s,
            linear: self.linear * s,
        }
    }

    #[inline]
    pub(crate) fn add(&self, other: &Motion) -> Motion {
        Motion {
            angular: self.angular + other.angular,
            linear: self.linear + other.linear,
        }
    }

    /// Motion cross product `self ×ₘ m`.
    #[inline]
    pub(crate) fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            angular: self.angular.cross(&m.angular),
            linear: self.angular.cross(&m.linear) + self.linear.cross(&m.angular),
        }
    }

    /// Force cross product `self ×_f f`.
    #[inline]
    pub(crate) fn cross_force(&self, f: &Force) -> Force {
        Force {
            moment: self.angular.cross(&f.moment) + self.linear.cross(&f.force),
            force: self.angular.cross(&f.force),
        }
    }

    /// The power pairing `self · f`.
    #[inline]
    pub(crate) fn dot(&self, f: &Force) -> f64 {
        self.angular.dot(&f.moment) + self.linear.dot(&f.force)
    }
}

impl Force {
    pub(crate) const ZERO: Force = Force {
        moment: Vector3::new(0.0, 0.0, 0.0),
        force: Vector3::new(0.0, 0.0, 0.0),
    };

    #[inline]
    pub(crate) fn add_assign(&mut self, other: &Force) {
        self.moment += other.moment;
        self.force += other.force;
    }
}

/// A body's spatial inertia in world coordinates, stored as mass, first
/// moment `h = m·c` and rotational inertia about the world origin; this form
/// is linear, so composite inertias are plain sums.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct SpatialInertia {
    pub mass: f64,
    pub first_moment: Vector3<f64>,
    pub about_origin: Matrix3<f64>,
}

impl SpatialInertia {
    pub(crate) const ZERO: SpatialInertia = SpatialInertia {
        mass: 0.0,
        first_moment: Vector3::new(0.0, 0.0, 0.0),
        about_origin: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// The world-frame spatial inertia of a body at pose `(r, p)`.
    #[inline]
    pub(crate) fn of_body(inertia: &Inertia, r: &Matrix3<f64>, p: &Vector3<f64>) -> Self {
        let c = r * inertia.com + p;
        let i_com = r * inertia.rotational * r.transpose();
        let m = inertia.mass;
        // Parallel axis: I_O = I_c + m (|c|² E − c cᵀ).
        let shift = Matrix3::from_diagonal_element(c.norm_squared()) - c * c.transpose();
        SpatialInertia {
            mass: m,
            first_moment: c * m,
            about_origin: i_com + shift * m,
        }
    }

    /// `I · v`: the momentum of a body moving with `v`.
    #[inline]
    pub(crate) fn apply(&self, v: &Motion) -> Force {
        Force {
            moment: self.about_origin * v.angular + self.first_moment.cross(&v.linear),
            force: v.linear * self.mass - self.first_moment.cross(&v.angular),
        }
    }

    #[inline]
    pub(crate) fn add_assign(&mut self, other: &SpatialInertia) {
        self.mass += other.mass;
        self.first_moment += other.first_moment;
        self.about_origin += other.about_origin;
    }
}
