//! Closest points of a point and a segment, and of two segments: the
//! kernels of capsule–sphere and capsule–capsule (and cylinder) pairs, and
//! the building blocks of the plate kernel.

use super::CoreContact;
use nalgebra::{Point3, Unit, Vector3};

/// A unit vector normal to `d` (any one; used where the normal is not
/// determined, when two cores just touch at a crossing).
pub(crate) fn any_normal(d: &Vector3<f64>) -> Vector3<f64> {
    let helper = if d.x.abs() < 0.9 * d.norm() {
        Vector3::x()
    } else {
        Vector3::y()
    };
    Unit::try_new(d.cross(&helper), 0.0)
        .map(|u| u.into_inner())
        .unwrap_or_else(Vector3::z)
}

/// The parameter `t ∈ [0, 1]` of the point of segment `a + t·(b − a)`
/// closest to `p` (0 for a zero-length segment).
#[inline]
pub(crate) fn closest_on_segment(p: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>) -> f64 {
    let d = b - a;
    let dd = d.norm_squared();
    if dd > 0.0 {
        ((p - a).dot(&d) / dd).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// The parameters `(s, t) ∈ [0, 1]²` of the closest points `p1 + s·(q1 − p1)`
/// and `p2 + t·(q2 − p2)` of two segments (Ericson, *Real-Time Collision
/// Detection* §5.1.9). Zero-length segments are points; nearly parallel
/// segments take `s = 0` first, which is exact for parallel ones (every
/// point of the overlap is closest) and, for a relative test at the
/// rounding level, loses less than the general formula's cancellation would.
#[inline]
pub(crate) fn closest_segment_segment(
    p1: &Point3<f64>,
    q1: &Point3<f64>,
    p2: &Point3<f64>,
    q2: &Point3<f64>,
) -> (f64, f64) {
    let (d1, d2, r) = (q1 - p1, q2 - p2, p1 - p2);
    let (a, e, f) = (d1.norm_squared(), d2.norm_squared(), d2.dot(&r));
    if a == 0.0 && e == 0.0 {
        return (0.0, 0.0);
    }
    if a == 0.0 {
        return (0.0, (f / e).clamp(0.0, 1.0));
    }
    let c = d1.dot(&r);
    if e == 0.0 {
        return ((-c / a).clamp(0.0, 1.0), 0.0);
    }
    let b = d1.dot(&d2);
    let denom = a * e - b * b;
    let s = if denom > f64::EPSILON * a * e {
        ((b * f - c * e) / denom).clamp(0.0, 1.0)
    } else {
        0.0
    };
    // The point of the second segment closest to the first's point s; when
    // it falls off an end, clamp it and project back.
    let t = (b * s + f) / e;
    if t < 0.0 {
        ((-c / a).clamp(0.0, 1.0), 0.0)
    } else if t > 1.0 {
        (((b - c) / a).clamp(0.0, 1.0), 1.0)
    } else {
        (s, t)
    }
}

/// Signed distance from the segment `a–b` (robot) to the point `p`: a
/// projection. On the segment the depth is 0 (their difference is flat) and
/// any direction normal to the segment is a normal.
pub(crate) fn segment_point(a: &Point3<f64>, b: &Point3<f64>, p: &Point3<f64>) -> CoreContact {
    let x = a + (b - a) * closest_on_segment(p, a, b);
    CoreContact::apart(x, *p).unwrap_or_else(|| CoreContact {
        dist: 0.0,
        robot: x,
        obstacle: *p,
        normal: any_normal(&(b - a)),
    })
}

/// The `dist` that [`CoreContact::apart`] gives the closest points `x`
/// (robot) and `y`, or 0 where they touch (the value the kernels then
/// report): the same bits.
#[inline]
fn apart_distance(x: &Point3<f64>, y: &Point3<f64>) -> f64 {
    let dist = (y - x).norm();
    if dist > super::TOUCHING {
        dist
    } else {
        0.0
    }
}

/// The `dist` of [`segment_point`] alone, to the bit, without its
/// witnesses' normal (for callers that need the distance of most pairs and
/// the contact of few).
#[inline]
pub(crate) fn segment_point_distance(a: &Point3<f64>, b: &Point3<f64>, p: &Point3<f64>) -> f64 {
    let x = a + (b - a) * closest_on_segment(p, a, b);
    apart_distance(&x, p)
}

/// The `dist` of [`segment_segment`] alone, to the bit, as
/// [`segment_point_distance`].
#[inline]
pub(crate) fn segment_segment_distance(
    a: &Point3<f64>,
    b: &Point3<f64>,
    c: &Point3<f64>,
    d: &Point3<f64>,
) -> f64 {
    let (s, t) = closest_segment_segment(a, b, c, d);
    let (x, y) = (a + (b - a) * s, c + (d - c) * t);
    apart_distance(&x, &y)
}

/// Signed distance from the segment `a–b` (robot) to the segment `c–d`.
/// Crossing segments have depth 0; the normal is then their common
/// perpendicular (any normal of the robot's segment when they are parallel).
pub(crate) fn segment_segment(
    a: &Point3<f64>,
    b: &Point3<f64>,
    c: &Point3<f64>,
    d: &Point3<f64>,
) -> CoreContact {
    let (s, t) = closest_segment_segment(a, b, c, d);
    let (x, y) = (a + (b - a) * s, c + (d - c) * t);
    CoreContact::apart(x, y).unwrap_or_else(|| CoreContact {
        dist: 0.0,
        robot: x,
        obstacle: y,
        normal: Unit::try_new((b - a).cross(&(d - c)), 1e-14)
            .map(|u| u.into_inner())
            .unwrap_or_else(|| any_normal(&(b - a))),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The distance-only kernels give the full kernels' `dist` to the bit:
    /// on random segments and points, crossing and touching ones (the
    /// fallback), parallel and zero-length segments included.
    #[test]
    fn distance_only_kernels_equal_the_full_kernels_to_the_bit() {
        let mut uniform = crate::test_support::uniform(0xbb67_ae85_84ca_a73b);
        let mut point = || Point3::new(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5);
        let mut cases = Vec::new();
        for _ in 0..2000 {
            cases.push([point(), point(), point(), point()]);
        }
        let (a, b) = (Point3::new(-1.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0));
        // Crossing, touching at an end, parallel, degenerate.
        cases.push([
            a,
            b,
            Point3::new(0.0, -1.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
        ]);
        cases.push([a, b, b, Point3::new(2.0, 1.0, 0.0)]);
        cases.push([
            a,
            b,
            Point3::new(-0.5, 0.3, 0.0),
            Point3::new(0.5, 0.3, 0.0),
        ]);
        cases.push([a, a, b, b]);
        cases.push([
            a,
            b,
            Point3::new(0.25, 0.0, 0.0),
            Point3::new(0.25, 0.0, 0.0),
        ]);
        let mut touching = 0;
        for [a, b, c, d] in cases {
            let full = segment_segment(&a, &b, &c, &d).dist;
            let fast = segment_segment_distance(&a, &b, &c, &d);
            assert_eq!(full.to_bits(), fast.to_bits(), "{a} {b} {c} {d}");
            let full = segment_point(&a, &b, &c).dist;
            assert_eq!(full.to_bits(), segment_point_distance(&a, &b, &c).to_bits());
            touching += usize::from(fast == 0.0);
        }
        assert!(touching >= 3, "{touching}");
    }
}
