//! A segment against a flat parallelogram (the core of a plate).

use super::segment::closest_segment_segment;
use super::CoreContact;
use nalgebra::{Point3, Vector3};

/// A flat parallelogram (the core of a plate), in world coordinates, with
/// the frame the kernel needs computed once: its points are
/// `P1 + s·u + t·v` for `(s, t) ∈ [0, 1]²`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Parallelogram {
    /// `P1, P2, P2 + P3 − P1, P3`: around the boundary, so that edge `i`
    /// runs from corner `i` to corner `i + 1 (mod 4)`.
    pub(crate) corners: [Point3<f64>; 4],
    /// `P2 − P1` and `P3 − P1`.
    u: Vector3<f64>,
    v: Vector3<f64>,
    /// Unit normal `u × v / |u × v|`.
    normal: Vector3<f64>,
    /// The dual basis in the plane: `(x − P1)·dual_u = s` and
    /// `(x − P1)·dual_v = t` for every `x` (the normal part drops out).
    dual_u: Vector3<f64>,
    dual_v: Vector3<f64>,
}

impl Parallelogram {
    /// From `P1, P2, P3` (not collinear: checked by `Obstacle::validate`);
    /// the fourth corner is `P2 + P3 − P1`.
    pub(crate) fn new(p: &[Vector3<f64>; 3]) -> Self {
        let (u, v) = (p[1] - p[0], p[2] - p[0]);
        let normal = u.cross(&v).normalize();
        let dual_u = v.cross(&normal) / u.dot(&v.cross(&normal));
        let dual_v = normal.cross(&u) / v.dot(&normal.cross(&u));
        Parallelogram {
            corners: [
                p[0].into(),
                p[1].into(),
                (p[1] + p[2] - p[0]).into(),
                p[2].into(),
            ],
            u,
            v,
            normal,
            dual_u,
            dual_v,
        }
    }

    /// Height of `x` above the plane, along the normal.
    #[inline]
    fn height(&self, x: &Point3<f64>) -> f64 {
        (x - self.corners[0]).dot(&self.normal)
    }

    /// The coordinates `(s, t)` of `x`'s projection onto the plane.
    #[inline]
    fn coordinates(&self, x: &Point3<f64>) -> (f64, f64) {
        let r = x - self.corners[0];
        (r.dot(&self.dual_u), r.dot(&self.dual_v))
    }

    #[inline]
    fn contains_projection(&self, (s, t): (f64, f64)) -> bool {
        (0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&t)
    }

    #[inline]
    fn edge(&self, i: usize) -> (&Point3<f64>, &Point3<f64>) {
        (&self.corners[i], &self.corners[(i + 1) % 4])
    }

    /// The closest points `(x on the segment, y on the parallelogram)` of a
    /// segment that does not cross the parallelogram's interior. The closest
    /// pair has an end point over the face, or a point of an edge (a pair
    /// interior to both can slide, keeping its distance, until one reaches a
    /// boundary). Only edges whose outer side some end point's projection
    /// reaches can hold it: a point's nearest point of a convex polygon lies
    /// on an edge with the point on its outer side, and a segment with both
    /// ends inside an edge's half-plane lies inside it.
    fn closest_apart(&self, a: &Point3<f64>, b: &Point3<f64>) -> (Point3<f64>, Point3<f64>) {
        let (ha, hb) = (self.height(a), self.height(b));
        let (ca, cb) = (self.coordinates(a), self.coordinates(b));
        let (inside_a, inside_b) = (self.contains_projection(ca), self.contains_projection(cb));
        if inside_a && inside_b && ha * hb > 0.0 {
            // The whole segment projects inside, on one side: its height is
            // the distance, linear along it, so the nearer end is closest.
            let (x, h) = if ha.abs() <= hb.abs() {
                (a, ha)
            } else {
                (b, hb)
            };
            return (*x, x - self.normal * h);
        }
        let mut best = (f64::INFINITY, *a, *a);
        let mut consider = |x: Point3<f64>, y: Point3<f64>| {
            let d2 = (y - x).norm_squared();
            if d2 < best.0 {
                best = (d2, x, y);
            }
        };
        if inside_a {
            consider(*a, a - self.normal * ha);
        }
        if inside_b {
            consider(*b, b - self.normal * hb);
        }
        // Edges 0 (t = 0), 1 (s = 1), 2 (t = 1), 3 (s = 0).
        let outside = |(s, t): (f64, f64)| [t < 0.0, s > 1.0, t > 1.0, s < 0.0];
        let (out_a, out_b) = (outside(ca), outside(cb));
        for i in (0..4).filter(|&i| out_a[i] || out_b[i]) {
            let (c, d) = self.edge(i);
            let (s, t) = closest_segment_segment(a, b, c, d);
            consider(a + (b - a) * s, c + (d - c) * t);
        }
        (best.1, best.2)
    }

    /// The penetration depth and escape direction `m` (unit) of a segment
    /// that meets the parallelogram: `min h_D(m)` over the six facet normals
    /// of `D = parallelogram − segment`, `±normal` and `±(edge × segment)`.
    fn escape(&self, a: &Point3<f64>, b: &Point3<f64>) -> (f64, Vector3<f64>) {
        let (ha, hb) = (self.height(a), self.height(b));
        // Through a face: lift the lower end to the plane, or push the
        // upper one down to it.
        let mut best = (-ha.min(hb), self.normal);
        if ha.max(hb) < best.0 {
            best = (ha.max(hb), -self.normal);
        }
        // Sideways, past the edges parallel to `edge`: `m ⊥ edge, segment`,
        // so the segment is one height along `m` and the parallelogram's
        // extent along `m` is `[min, max](0, m·other)` from P1.
        let d = b - a;
        let r = a - self.corners[0];
        for (edge, other) in [(&self.u, &self.v), (&self.v, &self.u)] {
            let w = edge.cross(&d);
            let len = w.norm();
            if len == 0.0 {
                continue; // parallel to that edge: no such facet
            }
            let m = w / len;
            let (k, o) = (m.dot(&r), m.dot(other));
            for (depth, dir) in [(o.max(0.0) - k, m), ((-o).max(0.0) + k, -m)] {
                if depth < best.0 {
                    best = (depth, dir);
                }
            }
        }
        best
    }
}

/// Signed distance from the segment `a–b` (robot) to the parallelogram:
/// closest points when apart; when the segment meets it (crossing its
/// interior, touching it, or lying in its plane across it), the depth and
/// escape direction of [`Parallelogram::escape`], with the witnesses of the
/// segment pushed out by the depth.
pub(crate) fn segment_parallelogram(
    a: &Point3<f64>,
    b: &Point3<f64>,
    g: &Parallelogram,
) -> CoreContact {
    let (ha, hb) = (g.height(a), g.height(b));
    let crosses = ha * hb < 0.0 && {
        let crossing = a + (b - a) * (ha / (ha - hb));
        g.contains_projection(g.coordinates(&crossing))
    };
    if !crosses {
        let (x, y) = g.closest_apart(a, b);
        if let Some(c) = CoreContact::apart(x, y) {
            return c;
        }
    }
    let (depth, m) = g.escape(a, b);
    let shift = m * depth;
    let (x, y) = g.closest_apart(&(a + shift), &(b + shift));
    CoreContact::penetrating(depth, m, x - shift, y)
}
