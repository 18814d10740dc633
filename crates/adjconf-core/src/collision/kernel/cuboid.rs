//! A segment against an oriented box (the core of a box obstacle).

use super::CoreContact;
use nalgebra::{Matrix3, Point3, Vector3};

/// A box in world coordinates, with its rotation as a matrix (computed
/// once, so a query rotates by a matrix product instead of a quaternion).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct OrientedBox {
    center: Vector3<f64>,
    /// Columns: the box axes in world coordinates.
    rotation: Matrix3<f64>,
    half_extents: Vector3<f64>,
}

/// The parameter `t ∈ [0, 1]` of the point of the local segment `a + t·d`
/// closest to the box `|x_i| ≤ h_i`.
///
/// The squared distance `f(t) = Σ_i (|a_i + t·d_i| − h_i)₊²` is convex and
/// continuously differentiable in `t`, and one quadratic between consecutive
/// crossings of the planes `x_i = ±h_i` (at most six). If it does not
/// decrease at `t = 0`, 0 is the answer; otherwise walk right, piece by
/// piece, until a piece's own minimiser falls inside it (convexity: the
/// slope only grows). No sorting, and most pairs stop in the first piece.
fn closest_parameter(a: &Vector3<f64>, d: &Vector3<f64>, h: &Vector3<f64>) -> f64 {
    // The crossings inside (0, 1), unordered.
    let mut crossings = [0.0; 6];
    let mut n = 0;
    for i in 0..3 {
        if d[i] != 0.0 {
            let inv = 1.0 / d[i];
            for bound in [-h[i], h[i]] {
                let tb = (bound - a[i]) * inv;
                if tb > 0.0 && tb < 1.0 {
                    crossings[n] = tb;
                    n += 1;
                }
            }
        }
    }
    let mut t = 0.0;
    loop {
        // The next crossing after t (or the end of the segment).
        let next = crossings[..n]
            .iter()
            .filter(|&&tb| tb > t)
            .fold(1.0, |m: f64, &tb| m.min(tb));
        // The coordinates outside the box on [t, next], and on which side:
        // there f is Σ (a_i − bound_i + t·d_i)² over them, with its
        // minimum at −lin/quad.
        let mid = 0.5 * (t + next);
        let (mut quad, mut lin) = (0.0, 0.0);
        for i in 0..3 {
            let x = a[i] + mid * d[i];
            let bound = if x > h[i] {
                h[i]
            } else if x < -h[i] {
                -h[i]
            } else {
                continue;
            };
            quad += d[i] * d[i];
            lin += d[i] * (a[i] - bound);
        }
        if quad == 0.0 {
            return t; // inside the box over the piece: f = 0 already at t
        }
        let stationary = -lin / quad;
        if stationary < next || next >= 1.0 {
            return stationary.clamp(t, next);
        }
        t = next;
    }
}

impl OrientedBox {
    /// The box `center + rotation · [−h, h]`.
    pub(crate) fn new(
        center: Vector3<f64>,
        rotation: Matrix3<f64>,
        half_extents: Vector3<f64>,
    ) -> Self {
        OrientedBox {
            center,
            rotation,
            half_extents,
        }
    }

    #[inline]
    fn to_local(&self, p: &Point3<f64>) -> Vector3<f64> {
        self.rotation.tr_mul(&(p.coords - self.center))
    }

    #[inline]
    fn to_world(&self, x: &Vector3<f64>) -> Point3<f64> {
        Point3::from(self.center + self.rotation * x)
    }

    /// The point of the box closest to the local point `x`.
    #[inline]
    fn clamp(&self, x: &Vector3<f64>) -> Vector3<f64> {
        x.zip_map(&self.half_extents, |xi, hi| xi.clamp(-hi, hi))
    }

    /// The penetration depth and local escape direction `m` (unit) of the
    /// local segment `a + t·d` meeting the box: `min h_D(m)` over the twelve
    /// facet normals of `D = box − segment`, the faces `±e_k` and the
    /// cross products `±(e_k × d)` of the box's edges with the segment, where
    /// `h_D(m) = Σ h_i·|m_i| − min(m·a, m·(a + d))`.
    fn escape(&self, a: &Vector3<f64>, d: &Vector3<f64>) -> (f64, Vector3<f64>) {
        let h = &self.half_extents;
        let b = a + d;
        let mut best = (f64::INFINITY, Vector3::zeros());
        let mut consider = |depth: f64, m: Vector3<f64>| {
            if depth < best.0 {
                best = (depth, m);
            }
        };
        for k in 0..3 {
            let e = Vector3::ith(k, 1.0);
            consider(h[k] - a[k].min(b[k]), e);
            consider(h[k] + a[k].max(b[k]), -e);
        }
        for k in 0..3 {
            let w = Vector3::<f64>::ith(k, 1.0).cross(d);
            let len = w.norm();
            if len == 0.0 {
                continue; // the segment is parallel to these edges
            }
            // m ⊥ d: the whole segment is at one height m·a along m.
            let m = w / len;
            let extent = h.dot(&m.abs());
            let k_a = m.dot(a);
            consider(extent - k_a, m);
            consider(extent + k_a, -m);
        }
        best
    }
}

/// Signed distance from the segment `a–b` (robot) to the box: the closest
/// points when apart; when the segment meets the box, the depth and escape
/// direction of [`OrientedBox::escape`], with the witnesses of the segment
/// pushed out by the depth.
pub(crate) fn segment_box(a: &Point3<f64>, b: &Point3<f64>, g: &OrientedBox) -> CoreContact {
    let (la, lb) = (g.to_local(a), g.to_local(b));
    let ld = lb - la;
    let t = closest_parameter(&la, &ld, &g.half_extents);
    let y = g.clamp(&(la + ld * t));
    if let Some(c) = CoreContact::apart(a + (b - a) * t, g.to_world(&y)) {
        return c;
    }
    let (depth, m) = g.escape(&la, &ld);
    let pushed = la + m * depth;
    let t = closest_parameter(&pushed, &ld, &g.half_extents);
    let y = g.clamp(&(pushed + ld * t));
    CoreContact::penetrating(depth, g.rotation * m, a + (b - a) * t, g.to_world(&y))
}
