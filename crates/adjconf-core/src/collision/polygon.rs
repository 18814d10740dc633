//! Convex polygons of planar scenes and their signed distance to segments
//! (the planar robot's links).

use crate::error::{check_finite, Error, Result};
use nalgebra::Vector2;

/// A convex polygon in the plane, vertices counter-clockwise.
#[derive(Debug, Clone, PartialEq)]
pub struct Polygon {
    vertices: Vec<Vector2<f64>>,
    /// Unit outward normal of each edge `i → i + 1` with the polygon's own
    /// extent `(lo, hi)` along it: fixed by the vertices, and the
    /// separating-axis test of every distance query needs them.
    edge_axes: Vec<(Vector2<f64>, (f64, f64))>,
    /// Centre and radius of a circle containing the polygon (centred at the
    /// vertices' mean), for [`Polygon::distance_lower_bound`].
    circle: (Vector2<f64>, f64),
}

fn cross(a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Distance from `p` to the segment `[a, b]`.
pub fn point_segment_distance(p: &Vector2<f64>, a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    point_segment_distance_squared(p, a, b).sqrt()
}

fn point_segment_distance_squared(p: &Vector2<f64>, a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + ab * t - p).norm_squared()
}

impl Polygon {
    /// A convex polygon from counter-clockwise vertices; errors name `what`
    /// when there are fewer than 3 vertices, a number is not finite, or the
    /// polygon is not strictly convex and counter-clockwise.
    pub fn new(what: &str, vertices: &[[f64; 2]]) -> Result<Polygon> {
        if vertices.len() < 3 {
            return Err(Error::invalid(
                format!("{what}.vertices"),
                format!(
                    "a polygon needs at least 3 vertices, got {}",
                    vertices.len()
                ),
            ));
        }
        for (i, v) in vertices.iter().enumerate() {
            check_finite(&format!("{what}.vertices[{i}]"), v)?;
        }
        let vertices: Vec<Vector2<f64>> =
            vertices.iter().map(|v| Vector2::new(v[0], v[1])).collect();
        let n = vertices.len();
        let scale = vertices.iter().map(|v| v.norm()).fold(1.0, f64::max);
        for i in 0..n {
            let (a, b, c) = (vertices[i], vertices[(i + 1) % n], vertices[(i + 2) % n]);
            let turn = cross(&(b - a), &(c - b));
            if turn <= 1e-12 * scale * scale {
                return Err(Error::invalid(
                    format!("{what}.vertices"),
                    format!(
                        "must be a strictly convex polygon listed counter-clockwise (vertex {} turns {})",
                        (i + 1) % n,
                        if turn < 0.0 { "clockwise" } else { "straight" }
                    ),
                ));
            }
        }
        // A convex CCW polygon turns by exactly 2π; more means it winds twice.
        let winding: f64 = (0..n)
            .map(|i| {
                let (a, b, c) = (vertices[i], vertices[(i + 1) % n], vertices[(i + 2) % n]);
                let (u, v) = (b - a, c - b);
                cross(&u, &v).atan2(u.dot(&v))
            })
            .sum();
        if (winding - std::f64::consts::TAU).abs() > 1e-6 {
            return Err(Error::invalid(
                format!("{what}.vertices"),
                "must not wind around more than once",
            ));
        }
        let edge_axes = (0..n)
            .map(|i| {
                let e = vertices[(i + 1) % n] - vertices[i];
                let axis = Vector2::new(e.y, -e.x).normalize();
                (axis, Self::project(&vertices, &axis))
            })
            .collect();
        let centre = vertices.iter().sum::<Vector2<f64>>() / n as f64;
        let radius = vertices
            .iter()
            .map(|v| (v - centre).norm())
            .fold(0.0, f64::max);
        Ok(Polygon {
            vertices,
            edge_axes,
            circle: (centre, radius),
        })
    }

    /// The vertices, counter-clockwise.
    pub fn vertices(&self) -> &[Vector2<f64>] {
        &self.vertices
    }

    /// Whether `p` lies inside or on the polygon.
    pub fn contains(&self, p: &Vector2<f64>) -> bool {
        let n = self.vertices.len();
        (0..n).all(|i| {
            cross(
                &(self.vertices[(i + 1) % n] - self.vertices[i]),
                &(p - self.vertices[i]),
            ) >= 0.0
        })
    }

    fn project(points: &[Vector2<f64>], axis: &Vector2<f64>) -> (f64, f64) {
        points
            .iter()
            .map(|p| p.dot(axis))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                (lo.min(x), hi.max(x))
            })
    }

    /// Signed distance between the segment `[a, b]` and the polygon:
    /// the Euclidean distance when they are apart, minus the penetration
    /// depth (the shortest translation that separates them) when they
    /// overlap. Subtract a link radius to get a capsule's clearance.
    pub fn signed_distance_to_segment(&self, a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
        let n = self.vertices.len();
        let segment = [*a, *b];
        // Separating-axis test over the polygon's edge normals and the
        // segment's normal; for convex sets the smallest overlap is the
        // penetration depth.
        let gap = |(p_lo, p_hi): (f64, f64), axis: &Vector2<f64>| {
            let (s_lo, s_hi) = Self::project(&segment, axis);
            (s_lo - p_hi).max(p_lo - s_hi)
        };
        let mut max_gap = self
            .edge_axes
            .iter()
            .fold(f64::NEG_INFINITY, |m, (axis, extent)| {
                m.max(gap(*extent, axis))
            });
        let ab = b - a;
        if ab.norm() > 0.0 {
            let axis = Vector2::new(-ab.y, ab.x).normalize();
            max_gap = max_gap.max(gap(Self::project(&self.vertices, &axis), &axis));
        }
        if max_gap <= 0.0 {
            return max_gap;
        }
        // Apart: the closest pair has a vertex of one set on the other.
        // (Squared distances, one square root: the root is monotone and
        // correctly rounded, so the result is the same.)
        let mut d2 = f64::INFINITY;
        for i in 0..n {
            let (p, q) = (self.vertices[i], self.vertices[(i + 1) % n]);
            d2 = d2
                .min(point_segment_distance_squared(a, &p, &q))
                .min(point_segment_distance_squared(b, &p, &q))
                .min(point_segment_distance_squared(&p, a, b));
        }
        d2.sqrt()
    }

    /// A lower bound of [`Polygon::signed_distance_to_segment`] for the price
    /// of one point–segment distance: the segment's distance to a circle
    /// around the polygon, `−∞` when the segment meets the circle (then the
    /// two may overlap and no such bound holds).
    pub fn distance_lower_bound(&self, a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
        let (centre, radius) = &self.circle;
        let d = point_segment_distance(centre, a, b) - radius;
        if d > 0.0 {
            d
        } else {
            f64::NEG_INFINITY
        }
    }

    /// The smallest characteristic dimension: the smallest width (the
    /// smallest extent over the edge normals).
    pub fn min_width(&self) -> f64 {
        self.edge_axes
            .iter()
            .map(|(_, (lo, hi))| hi - lo)
            .fold(f64::INFINITY, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> Polygon {
        Polygon::new("p", &[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]).unwrap()
    }

    #[test]
    fn separated_segment_has_euclidean_distance() {
        let d =
            square().signed_distance_to_segment(&Vector2::new(2.0, 2.0), &Vector2::new(3.0, 2.0));
        assert!((d - 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn crossing_segment_has_negative_depth() {
        // Horizontal segment through the middle: shortest escape is 0.5 up or down.
        let d =
            square().signed_distance_to_segment(&Vector2::new(-1.0, 0.5), &Vector2::new(2.0, 0.5));
        assert!((d + 0.5).abs() < 1e-12, "{d}");
    }

    #[test]
    fn touching_is_zero() {
        let d =
            square().signed_distance_to_segment(&Vector2::new(0.5, 1.0), &Vector2::new(0.5, 2.0));
        assert!(d.abs() < 1e-12);
    }

    #[test]
    fn circle_bound_is_below_the_distance_and_void_when_the_circle_is_met() {
        let p = square();
        let (a, b) = (Vector2::new(3.0, -1.0), Vector2::new(3.0, 4.0));
        let bound = p.distance_lower_bound(&a, &b);
        // Circle: centre (0.5, 0.5), radius √2/2; the segment is 2.5 from it.
        assert!((bound - (2.5 - 0.5f64.sqrt())).abs() < 1e-12, "{bound}");
        assert!(bound <= p.signed_distance_to_segment(&a, &b));
        // Through the circle (here even through the square): no bound.
        let (a, b) = (Vector2::new(-1.0, 0.5), Vector2::new(2.0, 0.5));
        assert_eq!(p.distance_lower_bound(&a, &b), f64::NEG_INFINITY);
    }

    #[test]
    fn clockwise_and_nonconvex_are_rejected() {
        assert!(Polygon::new("p", &[[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]]).is_err());
        assert!(Polygon::new(
            "p",
            &[[0.0, 0.0], [2.0, 0.0], [1.0, 0.2], [2.0, 1.0], [0.0, 1.0]]
        )
        .is_err());
        assert!(Polygon::new("p", &[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]).is_err());
    }
}
