//! The centre-of-mass space of the planar 2R robot: the map `c(q)`, its two
//! inverses (one per elbow parity), the annulus and its singular boundaries.

use crate::collision::Polygon;
use crate::error::{check_finite, Error, Result};
use crate::model::Planar2rParams;
use nalgebra::Vector2;
use std::f64::consts::PI;

/// Elbow parity of a planar 2R configuration (SPEC §5, the seed's
/// definition): elbow-up when the elbow lies left of the vector from the
/// base joint towards the end point, seen from +z. Since
/// `(end × elbow)·z = −l1·l2·sin θ2`, elbow-up ⟺ `sin θ2 < 0`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Parity {
    /// `θ2 ∈ (−π, 0)`.
    ElbowUp,
    /// `θ2 ∈ (0, π)`.
    ElbowDown,
}

impl Parity {
    /// The other parity.
    pub fn other(self) -> Parity {
        match self {
            Parity::ElbowUp => Parity::ElbowDown,
            Parity::ElbowDown => Parity::ElbowUp,
        }
    }

    /// `"elbow-up"` or `"elbow-down"`.
    pub fn name(self) -> &'static str {
        match self {
            Parity::ElbowUp => "elbow-up",
            Parity::ElbowDown => "elbow-down",
        }
    }

    /// The sign of `sin θ2` for this parity (−1 elbow-up, +1 elbow-down).
    pub fn sign(self) -> f64 {
        match self {
            Parity::ElbowUp => -1.0,
            Parity::ElbowDown => 1.0,
        }
    }

    /// Both parities, elbow-up first.
    pub const BOTH: [Parity; 2] = [Parity::ElbowUp, Parity::ElbowDown];

    /// Index into per-parity arrays (elbow-up 0, elbow-down 1).
    pub fn index(self) -> usize {
        match self {
            Parity::ElbowUp => 0,
            Parity::ElbowDown => 1,
        }
    }
}

/// The parity the goal configuration must have.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GoalParity {
    /// Only the elbow-up configuration of the goal point.
    ElbowUp,
    /// Only the elbow-down configuration of the goal point.
    ElbowDown,
    /// Either.
    Any,
}

impl GoalParity {
    /// Whether `parity` is accepted at the goal.
    pub fn allows(self, parity: Parity) -> bool {
        match self {
            GoalParity::Any => true,
            GoalParity::ElbowUp => parity == Parity::ElbowUp,
            GoalParity::ElbowDown => parity == Parity::ElbowDown,
        }
    }

    /// `"elbow-up"`, `"elbow-down"` or `"any"`.
    pub fn name(self) -> &'static str {
        match self {
            GoalParity::ElbowUp => "elbow-up",
            GoalParity::ElbowDown => "elbow-down",
            GoalParity::Any => "any",
        }
    }

    /// Parses `"elbow-up"`, `"elbow-down"` or `"any"` (also with `_`).
    pub fn from_name(what: &str, name: &str) -> Result<GoalParity> {
        match name.to_ascii_lowercase().replace('_', "-").as_str() {
            "elbow-up" | "up" => Ok(GoalParity::ElbowUp),
            "elbow-down" | "down" => Ok(GoalParity::ElbowDown),
            "any" => Ok(GoalParity::Any),
            _ => Err(Error::UnknownName {
                what: what.into(),
                name: name.into(),
                hint: "; expected elbow-up, elbow-down or any".into(),
            }),
        }
    }
}

/// A singular boundary of the CM annulus.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Boundary {
    /// `‖c‖ = |L1 − L2|`, the arm folded (`θ2 = π`).
    Inner,
    /// `‖c‖ = L1 + L2`, the arm stretched (`θ2 = 0`).
    Outer,
}

impl Boundary {
    /// `"inner"` or `"outer"`.
    pub fn name(self) -> &'static str {
        match self {
            Boundary::Inner => "inner",
            Boundary::Outer => "outer",
        }
    }
}

/// The planar 2R robot seen through its centre of mass.
#[derive(Debug, Clone, PartialEq)]
pub struct CmSpace {
    /// The robot's parameters.
    pub params: Planar2rParams,
    /// `L1 = (m1·lc1 + m2·l1)/M` (m).
    pub l1: f64,
    /// `L2 = m2·lc2/M` (m).
    pub l2: f64,
    /// `M = m1 + m2` (kg).
    pub total_mass: f64,
}

/// How much a polygon's distance lower bound must exceed the clearance
/// found so far before the exact distance is skipped (m): far above the
/// round-off of either distance, far below any geometric resolution.
const LOWER_BOUND_MARGIN: f64 = 1e-9;

/// Relative slack when a CM point lies just outside the annulus through
/// round-off (a path tangent to a boundary touches it exactly).
const ANNULUS_SLACK: f64 = 1e-9;

fn rot(v: f64) -> Vector2<f64> {
    Vector2::new(v.cos(), v.sin())
}

impl CmSpace {
    /// The CM space of the robot `params`. Errors name the field when a value
    /// is not finite, a length or mass is not positive, an inertia is
    /// negative, or the CM arms
    /// `L1`, `L2` vanish (the CM would not move with a joint).
    pub fn new(params: &Planar2rParams) -> Result<CmSpace> {
        params.validate("params.")?;
        let [m1, m2] = params.masses;
        let total_mass = m1 + m2;
        let l1 = (m1 * params.com[0] + m2 * params.lengths[0]) / total_mass;
        let l2 = m2 * params.com[1] / total_mass;
        if l1 <= 0.0 || l2 <= 0.0 {
            return Err(Error::invalid(
                "params",
                format!(
                    "the CM arms L1 = (m1·lc1 + m2·l1)/M = {l1} and L2 = m2·lc2/M = {l2} must be > 0"
                ),
            ));
        }
        if (l1 - l2).abs() <= 1e-9 * (l1 + l2) {
            return Err(Error::invalid(
                "params",
                "L1 = L2: the inner boundary shrinks to the base point, where the CM map is not defined",
            ));
        }
        Ok(CmSpace {
            params: params.clone(),
            l1,
            l2,
            total_mass,
        })
    }

    /// Radius of the inner (`θ2 = π`) boundary, `|L1 − L2|`.
    pub fn inner_radius(&self) -> f64 {
        (self.l1 - self.l2).abs()
    }

    /// Radius of the outer (`θ2 = 0`) boundary, `L1 + L2`.
    pub fn outer_radius(&self) -> f64 {
        self.l1 + self.l2
    }

    /// Radius of a boundary.
    pub fn radius(&self, boundary: Boundary) -> f64 {
        match boundary {
            Boundary::Inner => self.inner_radius(),
            Boundary::Outer => self.outer_radius(),
        }
    }

    /// Whether `c` lies in the closed annulus.
    pub fn contains(&self, c: [f64; 2]) -> bool {
        let r = c[0].hypot(c[1]);
        let slack = ANNULUS_SLACK * self.outer_radius();
        r >= self.inner_radius() - slack && r <= self.outer_radius() + slack
    }

    /// The centre of mass `c(q) = L1·u(θ1) + L2·u(θ1 + θ2)`.
    pub fn cm(&self, q: [f64; 2]) -> [f64; 2] {
        let c = rot(q[0]) * self.l1 + rot(q[0] + q[1]) * self.l2;
        [c.x, c.y]
    }

    /// The parity of `q`, `None` on a singularity (`sin θ2 = 0`).
    pub fn parity(&self, q: [f64; 2]) -> Option<Parity> {
        let s = q[1].sin();
        if s.abs() <= 1e-12 {
            None
        } else if s < 0.0 {
            Some(Parity::ElbowUp)
        } else {
            Some(Parity::ElbowDown)
        }
    }

    /// The configuration of parity `parity` whose CM is `c`, angles in
    /// `(−π, π]`. Errors name `what` when `c` is not finite or outside the
    /// annulus.
    pub fn inverse(&self, what: &str, c: [f64; 2], parity: Parity) -> Result<[f64; 2]> {
        check_finite(what, &c)?;
        if !self.contains(c) {
            return Err(Error::invalid(
                what,
                format!(
                    "the CM point ({}, {}) lies outside the CM space {} <= |c| <= {} (|c| = {})",
                    c[0],
                    c[1],
                    self.inner_radius(),
                    self.outer_radius(),
                    c[0].hypot(c[1])
                ),
            ));
        }
        Ok(self.inverse_clamped(c, parity))
    }

    /// [`CmSpace::inverse`] for points known to be (nearly) in the annulus:
    /// the radius is clamped onto it, so a point on a boundary maps to the
    /// singular configuration.
    pub fn inverse_clamped(&self, c: [f64; 2], parity: Parity) -> [f64; 2] {
        two_link_inverse(self.l1, self.l2, c, parity)
    }

    /// The end point of the arm at `q`.
    pub fn end_point(&self, q: [f64; 2]) -> [f64; 2] {
        let [a, b] = self.params.lengths;
        let p = rot(q[0]) * a + rot(q[0] + q[1]) * b;
        [p.x, p.y]
    }

    /// The elbow (joint 2) at `q`.
    pub fn elbow(&self, q: [f64; 2]) -> [f64; 2] {
        let e = rot(q[0]) * self.params.lengths[0];
        [e.x, e.y]
    }

    /// The configuration of parity `parity` whose end point is `p`. Errors
    /// name `what` when `p` is not finite or out of reach.
    pub fn end_point_inverse(&self, what: &str, p: [f64; 2], parity: Parity) -> Result<[f64; 2]> {
        check_finite(what, &p)?;
        let [a, b] = self.params.lengths;
        let r = p[0].hypot(p[1]);
        let slack = ANNULUS_SLACK * (a + b);
        if r < (a - b).abs() - slack || r > a + b + slack {
            return Err(Error::invalid(
                what,
                format!(
                    "the point ({}, {}) is out of reach: {} <= |p| <= {} (|p| = {r}), so its CM lies outside the CM space",
                    p[0],
                    p[1],
                    (a - b).abs(),
                    a + b
                ),
            ));
        }
        Ok(two_link_inverse(a, b, p, parity))
    }

    /// The CM Jacobian `∂c/∂q` (row-major 2×2).
    pub fn jacobian(&self, q: [f64; 2]) -> [[f64; 2]; 2] {
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        [
            [-self.l1 * s1 - self.l2 * s12, -self.l2 * s12],
            [self.l1 * c1 + self.l2 * c12, self.l2 * c12],
        ]
    }

    /// Signed clearance of the arm at `q` to the obstacles: the smallest
    /// signed distance of a link (a segment, or a capsule of the params'
    /// link radius) to a polygon; negative = penetration depth; `+∞` without
    /// obstacles.
    pub fn clearance(&self, obstacles: &[Polygon], q: [f64; 2]) -> f64 {
        self.clearance_of_links(obstacles, [self.elbow(q), self.end_point(q)])
    }

    /// [`CmSpace::clearance`] of the arm whose elbow and end point are
    /// `[elbow, end]` (for callers that already have them).
    pub fn clearance_of_links(&self, obstacles: &[Polygon], [e, p]: [[f64; 2]; 2]) -> f64 {
        let (o, e, p) = (
            Vector2::zeros(),
            Vector2::new(e[0], e[1]),
            Vector2::new(p[0], p[1]),
        );
        // Pair `i`: obstacle `i / 2`, link `i % 2`. The exact distance of
        // the pair with the smallest lower bound first; a pair whose lower
        // bound then exceeds the smallest distance so far cannot lower it.
        // The margin covers the round-off of both computations, so the
        // minimum is the one over all pairs, bit for bit.
        let links = [(o, e), (e, p)];
        let pairs = 2 * obstacles.len();
        let mut on_stack = [0.0; 8];
        let mut on_heap = Vec::new();
        let bounds: &mut [f64] = if pairs <= on_stack.len() {
            &mut on_stack[..pairs]
        } else {
            on_heap.resize(pairs, 0.0);
            &mut on_heap
        };
        for (i, bound) in bounds.iter_mut().enumerate() {
            let (a, b) = &links[i % 2];
            *bound = obstacles[i / 2].distance_lower_bound(a, b);
        }
        let exact = |i: usize| {
            let (a, b) = &links[i % 2];
            obstacles[i / 2].signed_distance_to_segment(a, b)
        };
        let Some((first, _)) = bounds.iter().enumerate().min_by(|x, y| x.1.total_cmp(y.1)) else {
            return f64::INFINITY;
        };
        let mut d = exact(first);
        for (i, bound) in bounds.iter().enumerate() {
            if i != first && *bound <= d + LOWER_BOUND_MARGIN {
                d = d.min(exact(i));
            }
        }
        d - self.params.link_radius
    }
}

/// The two-link inverse of `a·u(θ1) + b·u(θ1 + θ2) = p` with
/// `sign(sin θ2)` set by the parity; the cosine is clamped so boundary
/// points give `θ2 = 0` or `π`.
fn two_link_inverse(a: f64, b: f64, p: [f64; 2], parity: Parity) -> [f64; 2] {
    let r2 = p[0] * p[0] + p[1] * p[1];
    let k = ((r2 - a * a - b * b) / (2.0 * a * b)).clamp(-1.0, 1.0);
    let mut t2 = parity.sign() * k.acos();
    // acos gives exactly π for k = −1; keep θ2 in (−π, π].
    if t2 <= -PI {
        t2 += 2.0 * PI;
    }
    let t1 = p[1].atan2(p[0]) - (b * t2.sin()).atan2(a + b * t2.cos());
    [wrap(t1), t2]
}

/// Wraps an angle into `(−π, π]`.
pub(crate) fn wrap(a: f64) -> f64 {
    let w = a.rem_euclid(2.0 * PI);
    if w > PI {
        w - 2.0 * PI
    } else {
        w
    }
}
