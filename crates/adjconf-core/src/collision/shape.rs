//! Core shapes and the one dispatch that gives the signed distance between
//! a robot core and an obstacle core, with witness points and normal.
//!
//! Every solid here is a convex *core* grown by a radius (a link capsule is
//! a segment and its radius, a plate a flat parallelogram and its
//! half-thickness, a box a cuboid and 0). For convex sets the signed distance
//! of the grown solids is the signed distance of the cores minus both radii,
//! so the kernels only meet points, segments, parallelograms, cuboids and
//! prisms. A segment core (every link capsule) has a closed-form kernel
//! against each obstacle core but the prism ([`super::kernel`]); the rest —
//! link boxes, and segments against polygon prisms — goes through parry's
//! GJK (exact on polytopes) and, when the cores overlap, EPA.

use super::hull::Hull;
use super::kernel::{
    any_normal, segment_box, segment_parallelogram, segment_point, segment_segment, CoreContact,
    OrientedBox, Parallelogram,
};
use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::query::details::contact_convex_polyhedron_ball;
use parry3d_f64::query::epa::EPA;
use parry3d_f64::query::gjk::{self, CSOPoint, GJKResult, VoronoiSimplex};
use parry3d_f64::query::point::local_point_projection_on_support_map;
use parry3d_f64::shape::{Ball, Cuboid, Segment, SupportMap};

impl SupportMap for Parallelogram {
    fn local_support_point(&self, dir: &Vector3<f64>) -> Point3<f64> {
        let mut best = self.corners[0];
        let mut best_dot = best.coords.dot(dir);
        for c in &self.corners[1..] {
            let d = c.coords.dot(dir);
            if d > best_dot {
                best = *c;
                best_dot = d;
            }
        }
        best
    }
}

/// A convex polygon of the plane `z = 0` extruded over `|z| ≤ half_height`
/// (a planar scene's obstacle), in world coordinates.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Prism {
    vertices: Vec<[f64; 2]>,
    half_height: f64,
}

impl Prism {
    /// The half-height is chosen so that leaving the prism through its top
    /// or bottom is never shorter than leaving it sideways for a robot that
    /// moves in the plane (it exceeds the polygon's diameter).
    pub(crate) fn new(vertices: &[nalgebra::Vector2<f64>]) -> Self {
        let mut diameter: f64 = 0.0;
        for a in vertices {
            for b in vertices {
                diameter = diameter.max((a - b).norm());
            }
        }
        Prism {
            vertices: vertices.iter().map(|v| [v.x, v.y]).collect(),
            half_height: 10.0 * diameter.max(1.0),
        }
    }
}

impl SupportMap for Prism {
    fn local_support_point(&self, dir: &Vector3<f64>) -> Point3<f64> {
        let mut best = self.vertices[0];
        let mut best_dot = best[0] * dir.x + best[1] * dir.y;
        for v in &self.vertices[1..] {
            let d = v[0] * dir.x + v[1] * dir.y;
            if d > best_dot {
                best = *v;
                best_dot = d;
            }
        }
        let z = if dir.z >= 0.0 {
            self.half_height
        } else {
            -self.half_height
        };
        Point3::new(best[0], best[1], z)
    }
}

/// A point as a support map: its own frame's origin.
struct Origin;

impl SupportMap for Origin {
    #[inline]
    fn local_support_point(&self, _dir: &Vector3<f64>) -> Point3<f64> {
        Point3::origin()
    }
}

/// The core of an obstacle, built once, in world coordinates.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum ObstacleCore {
    Point(Point3<f64>),
    Segment(Segment),
    Parallelogram(Parallelogram),
    /// A box: its frame for the kernel, its shape and pose for parry.
    Cuboid(OrientedBox, Cuboid, Isometry3<f64>),
    Prism(Prism),
}

/// The core of a robot part at the current configuration, in world
/// coordinates (a box and a hull keep their own frame).
#[derive(Debug, Clone, Copy)]
pub(crate) enum RobotCore<'s> {
    Segment(Segment),
    Cuboid(Cuboid, Isometry3<f64>),
    /// A mesh's convex hull (built once by the scene), at its pose.
    Hull(&'s Hull, Isometry3<f64>),
}

/// A robot core as a support map in its own frame (a segment's frame is
/// the world), so that any two robot cores can meet in GJK / EPA
/// (self-collision pairs) with one change of frame per support call.
enum LocalCore<'c> {
    Segment(&'c Segment),
    Cuboid(&'c Cuboid),
    Hull(&'c Hull),
}

impl SupportMap for LocalCore<'_> {
    #[inline]
    fn local_support_point(&self, dir: &Vector3<f64>) -> Point3<f64> {
        match self {
            LocalCore::Segment(s) => s.local_support_point(dir),
            LocalCore::Cuboid(c) => c.local_support_point(dir),
            LocalCore::Hull(h) => h.local_support_point(dir),
        }
    }
}

impl<'s> RobotCore<'s> {
    /// The core in its own frame, and that frame.
    fn local(&self) -> (LocalCore<'_>, Isometry3<f64>) {
        match self {
            RobotCore::Segment(s) => (LocalCore::Segment(s), Isometry3::identity()),
            RobotCore::Cuboid(c, iso) => (LocalCore::Cuboid(c), *iso),
            RobotCore::Hull(h, iso) => (LocalCore::Hull(h), *iso),
        }
    }
}

/// Where GJK starts for one pair: the vertices of the simplex it ended on
/// at the pair's previous query, each as the two shapes' points in their
/// own frames (`count` 0: no previous query). Any points of the two
/// shapes make a valid start (their differences lie in the Minkowski
/// difference), so a stale start costs iterations, never exactness; at a
/// nearby pose the old closest features usually still are the closest,
/// and GJK only confirms them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ContactStart {
    points: [[Point3<f64>; 2]; 4],
    count: u8,
}

impl ContactStart {
    /// No previous query: GJK starts along the line of the frame origins.
    pub(crate) fn none() -> ContactStart {
        ContactStart {
            points: [[Point3::origin(); 2]; 4],
            count: 0,
        }
    }
}

/// EPA's buffers, kept by the caller between queries (parry's
/// `contact_support_map_support_map` builds a new EPA, several vectors and
/// a heap, at every overlapping pair).
#[derive(Default)]
pub(crate) struct EpaBuffers(EPA);

impl Clone for EpaBuffers {
    /// Buffers hold no result between queries: a clone starts empty.
    fn clone(&self) -> Self {
        EpaBuffers::default()
    }
}

impl std::fmt::Debug for EpaBuffers {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("EpaBuffers")
    }
}

/// A pair's GJK start and the EPA buffers a query may reuse.
pub(crate) struct Warm<'w> {
    /// Read before GJK, overwritten with its final simplex after.
    pub start: &'w mut ContactStart,
    /// Reused by EPA when the cores overlap.
    pub epa: &'w mut EpaBuffers,
}

/// Parry's GJK (exact distance, unbounded) on two support-mapped cores,
/// EPA when they overlap — what parry's `contact_support_map_support_map`
/// does — started from `warm`'s simplex when it has one (see
/// [`ContactStart`]) and with `warm`'s EPA buffers. `None` when EPA gives
/// up on a degenerate (flat) overlap, or answers one without a unit
/// normal.
fn support_contact<G1, G2>(
    iso1: &Isometry3<f64>,
    g1: &G1,
    iso2: &Isometry3<f64>,
    g2: &G2,
    warm: Warm<'_>,
) -> Option<CoreContact>
where
    G1: SupportMap,
    G2: SupportMap,
{
    let pos12 = iso1.inv_mul(iso2);
    let mut simplex = VoronoiSimplex::new();
    let start = &mut *warm.start;
    if start.count == 0 {
        // Parry's own start: along the line of the two frames' origins.
        let dir =
            nalgebra::Unit::try_new(pos12.translation.vector, parry3d_f64::math::DEFAULT_EPSILON)
                .unwrap_or_else(Vector3::x_axis);
        simplex.reset(CSOPoint::from_shapes(&pos12, g1, g2, &dir));
    } else {
        let point = |[a, b]: [Point3<f64>; 2]| CSOPoint::new(a, pos12 * b);
        simplex.reset(point(start.points[0]));
        for &p in &start.points[1..usize::from(start.count)] {
            // A point the simplex rejects (degenerate at the new pose) is
            // left out: GJK finds its own.
            simplex.add_point(point(p));
        }
    }
    let found = match gjk::closest_points(&pos12, g1, g2, f64::INFINITY, true, &mut simplex) {
        GJKResult::ClosestPoints(p1, p2, n) => Some((p1, p2, n)),
        GJKResult::Intersection => warm.epa.0.closest_points(&pos12, g1, g2, &simplex),
        GJKResult::NoIntersection(_) | GJKResult::Proximity(_) => None,
    };
    let dim = simplex.dimension();
    start.count = dim as u8 + 1;
    for i in 0..=dim {
        let v = simplex.point(i);
        start.points[i] = [v.orig1, pos12.inverse_transform_point(&v.orig2)];
    }
    // `p2` in the first core's frame, as `n`.
    let (p1, p2, n) = found?;
    if (n.norm() - 1.0).abs() >= 1e-6 {
        return None;
    }
    Some(CoreContact {
        dist: (p2 - p1).dot(&n),
        robot: iso1 * p1,
        obstacle: iso1 * p2,
        normal: iso1 * n.into_inner(),
    })
}

/// Signed distance between a support-mapped core and a point (exact: a
/// projection onto the core).
fn point_contact<G>(iso1: &Isometry3<f64>, g1: &G, point: &Point3<f64>) -> Option<CoreContact>
where
    G: SupportMap + parry3d_f64::shape::Shape,
{
    let pos12 = iso1.inv_mul(&Isometry3::translation(point.x, point.y, point.z));
    // A zero-radius ball answers every distance (prediction unbounded).
    contact_convex_polyhedron_ball(&pos12, g1, &Ball::new(0.0), f64::INFINITY).map(|c| {
        CoreContact {
            dist: c.dist,
            robot: iso1 * c.point1,
            obstacle: *point,
            normal: iso1 * c.normal1.into_inner(),
        }
    })
}

/// Signed distance between a hull and a point: the projection by GJK (EPA
/// inside) on the hull's climbing support map, as parry's polyhedron–ball
/// contact does with its scanning one; a point on the surface (no direction
/// to the projection) takes parry's feature normal.
fn hull_point_contact(
    iso1: &Isometry3<f64>,
    hull: &Hull,
    point: &Point3<f64>,
) -> Option<CoreContact> {
    let local = iso1.inverse_transform_point(point);
    let proj =
        local_point_projection_on_support_map(hull, &mut VoronoiSimplex::new(), &local, false);
    let diff = proj.point - local;
    let len = diff.norm();
    if len <= parry3d_f64::math::DEFAULT_EPSILON {
        return point_contact(iso1, hull.polyhedron(), point);
    }
    let dir = diff / len;
    let (dist, normal) = if proj.is_inside {
        (-len, dir)
    } else {
        (len, -dir)
    };
    Some(CoreContact {
        dist,
        robot: iso1 * proj.point,
        obstacle: *point,
        normal: iso1 * normal,
    })
}

/// When EPA gives up (only on a flat overlap, which the parry pairs, all
/// with a solid core, should not produce), the cores touch or cross: report
/// a zero core distance at the robot core's centre.
fn degenerate_overlap(robot: &RobotCore) -> CoreContact {
    let (p, d) = match robot {
        RobotCore::Segment(s) => (nalgebra::center(&s.a, &s.b), s.b - s.a),
        RobotCore::Cuboid(_, iso) | RobotCore::Hull(_, iso) => {
            (Point3::from(iso.translation.vector), Vector3::z())
        }
    };
    CoreContact {
        dist: 0.0,
        robot: p,
        obstacle: p,
        normal: any_normal(&d),
    }
}

/// The dispatch: signed distance between a robot core and an obstacle core
/// (GJK started from and updating `warm`, see [`ContactStart`]).
pub(crate) fn core_contact(
    robot: &RobotCore,
    obstacle: &ObstacleCore,
    warm: Warm<'_>,
) -> CoreContact {
    let id = Isometry3::identity();
    let found = match (robot, obstacle) {
        (RobotCore::Segment(s), ObstacleCore::Point(p)) => return segment_point(&s.a, &s.b, p),
        (RobotCore::Segment(s), ObstacleCore::Segment(o)) => {
            return segment_segment(&s.a, &s.b, &o.a, &o.b)
        }
        (RobotCore::Segment(s), ObstacleCore::Parallelogram(g)) => {
            return segment_parallelogram(&s.a, &s.b, g)
        }
        (RobotCore::Segment(s), ObstacleCore::Cuboid(g, ..)) => return segment_box(&s.a, &s.b, g),
        (RobotCore::Segment(s), ObstacleCore::Prism(g)) => support_contact(&id, s, &id, g, warm),
        (RobotCore::Cuboid(c, iso), ObstacleCore::Point(p)) => point_contact(iso, c, p),
        (RobotCore::Cuboid(c, iso), ObstacleCore::Segment(s)) => {
            support_contact(iso, c, &id, s, warm)
        }
        (RobotCore::Cuboid(c, iso), ObstacleCore::Parallelogram(g)) => {
            support_contact(iso, c, &id, g, warm)
        }
        (RobotCore::Cuboid(c, iso), ObstacleCore::Cuboid(_, c2, iso2)) => {
            support_contact(iso, c, iso2, c2, warm)
        }
        (RobotCore::Cuboid(c, iso), ObstacleCore::Prism(g)) => {
            support_contact(iso, c, &id, g, warm)
        }
        (RobotCore::Hull(h, iso), ObstacleCore::Point(p)) => {
            // GJK on the hull and the point (warm-started, EPA inside);
            // parry's projection for a point on the surface, where GJK
            // knows no direction and the feature normal answers.
            let at = Isometry3::translation(p.x, p.y, p.z);
            support_contact(iso, *h, &at, &Origin, warm)
                .filter(|c| c.dist.abs() > parry3d_f64::math::DEFAULT_EPSILON)
                .or_else(|| hull_point_contact(iso, h, p))
        }
        (RobotCore::Hull(h, iso), ObstacleCore::Segment(s)) => {
            support_contact(iso, *h, &id, s, warm)
        }
        (RobotCore::Hull(h, iso), ObstacleCore::Parallelogram(g)) => {
            support_contact(iso, *h, &id, g, warm)
        }
        (RobotCore::Hull(h, iso), ObstacleCore::Cuboid(_, c2, iso2)) => {
            support_contact(iso, *h, iso2, c2, warm)
        }
        (RobotCore::Hull(h, iso), ObstacleCore::Prism(g)) => support_contact(iso, *h, &id, g, warm),
    };
    found.unwrap_or_else(|| degenerate_overlap(robot))
}

/// Signed distance between two robot cores (a self-collision pair), the
/// normal pointing from `robot` towards `other`: closed form for two
/// segments, GJK / EPA otherwise (started from and updating `warm`).
pub(crate) fn robot_robot_contact(
    robot: &RobotCore,
    other: &RobotCore,
    warm: Warm<'_>,
) -> CoreContact {
    if let (RobotCore::Segment(a), RobotCore::Segment(b)) = (robot, other) {
        return segment_segment(&a.a, &a.b, &b.a, &b.b);
    }
    let ((a, iso_a), (b, iso_b)) = (robot.local(), other.local());
    support_contact(&iso_a, &a, &iso_b, &b, warm).unwrap_or_else(|| degenerate_overlap(robot))
}
