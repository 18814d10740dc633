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
//! link boxes and hulls, through the project's GJK ([`own_gjk`]), and
//! segments against polygon prisms, through parry's — goes through GJK
//! (exact on polytopes) and, when the cores overlap, the exact depth by
//! separating axes when one side is a hull or box and the other a box, a
//! segment or a point ([`box_penetration`]) or by the faces of a large box
//! ([`box_face_penetration`]), else the project's EPA from GJK's final
//! tetrahedron ([`own_epa`]: two overlapping hulls), parry's EPA for the
//! degenerate overlaps that one declines.

use super::hull::Hull;
use super::kernel::epa as own_epa;
use super::kernel::gjk as own_gjk;
use super::kernel::{
    any_normal, box_face_penetration, box_penetration, segment_box, segment_parallelogram,
    segment_point, segment_segment, BoxFacets, BoxLike, CoreContact, FacetScratch, OrientedBox,
    Overlap, Parallelogram,
};
use nalgebra::{Isometry3, Matrix3, Point3, Vector3};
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
    /// Whether a GJK start kept from an earlier pose is still made of
    /// points of this core. A box and a hull keep theirs in their own
    /// frame, which moves with them; a capsule part's segment lives in
    /// world coordinates, which move with the pose, so the last query's
    /// points are no points of it now (EPA from such a simplex answered an
    /// overlap 2.7 cm off, `warm_started_polygon_clearance_equals_a_cold_query`).
    fn keeps_start(&self) -> bool {
        !matches!(self, RobotCore::Segment(_))
    }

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

/// The overlap solvers' buffers, kept by the caller between queries:
/// the EPAs' (the project's and parry's, whose
/// `contact_support_map_support_map` builds a new EPA, several vectors and
/// a heap, at every overlapping pair) and the face plane distances of the
/// separating-axis depth ([`box_penetration`]).
#[derive(Default)]
pub(crate) struct EpaBuffers {
    epa: EPA,
    own: own_epa::EpaScratch,
    facets: FacetScratch,
}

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
/// and when they overlap the exact depth by separating axes of `sides`
/// (when one is a polytope and the other a box, a segment or a point,
/// [`facet_overlap`]) or else EPA — what parry's
/// `contact_support_map_support_map` does — started from `warm`'s simplex
/// when it has one (see [`ContactStart`]) and with `warm`'s buffers.
/// `None` when EPA gives up on a degenerate (flat) overlap, or answers one
/// without a unit normal.
fn support_contact<G1, G2>(
    iso1: &Isometry3<f64>,
    g1: &G1,
    iso2: &Isometry3<f64>,
    g2: &G2,
    warm: Warm<'_>,
    sides: Option<(Side<'_>, Side<'_>)>,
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
        GJKResult::Intersection => {
            let facets = sides
                .and_then(|(robot, other)| facet_overlap(&robot, &other, &mut warm.epa.facets));
            if facets.is_some() {
                save_simplex(start, &simplex, &pos12);
                return facets;
            }
            warm.epa.epa.closest_points(&pos12, g1, g2, &simplex)
        }
        GJKResult::NoIntersection(_) | GJKResult::Proximity(_) => None,
    };
    save_simplex(start, &simplex, &pos12);
    let (p1, p2, n) = found?;
    contact_in_world(iso1, p1, p2, n)
}

/// The contact of a parry GJK/EPA answer: `p1`, `p2` and the normal `n`
/// in the first core's frame (placed by `iso1`); `None` when `n` is not a
/// unit vector (a degenerate, flat overlap).
fn contact_in_world(
    iso1: &Isometry3<f64>,
    p1: Point3<f64>,
    p2: Point3<f64>,
    n: nalgebra::Unit<Vector3<f64>>,
) -> Option<CoreContact> {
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

/// [`support_contact`] with the project's own GJK ([`own_gjk::distance`]:
/// rotation matrices, Ericson's simplex regions) instead of parry's, for
/// the pairs of a box or hull part; the overlap depth by separating axes of
/// `sides`, else the project's EPA from GJK's final simplex
/// ([`own_epa::penetration`]: within 1e-10 m of the exact depth), else —
/// when that one declines a degenerate overlap — parry's EPA. The same
/// warm start: `warm`'s simplex at the new pose, updated after.
fn own_support_contact<G1, G2>(
    iso1: &Isometry3<f64>,
    g1: &G1,
    iso2: &Isometry3<f64>,
    g2: &G2,
    warm: Warm<'_>,
    sides: Option<(Side<'_>, Side<'_>)>,
) -> Option<CoreContact>
where
    G1: SupportMap,
    G2: SupportMap,
{
    let pos12 = iso1.inv_mul(iso2);
    let frame = own_gjk::Frame {
        rotation: pos12.rotation.to_rotation_matrix().into_inner(),
        translation: pos12.translation.vector,
    };
    let start = &mut *warm.start;
    let mut simplex = own_gjk::Simplex::new();
    for &[a, b] in &start.points[..usize::from(start.count)] {
        simplex.push_independent(own_gjk::vertex(&frame, a, b));
    }
    let result = own_gjk::distance(g1, g2, &frame, &mut simplex);
    start.count = simplex.count as u8;
    for (slot, v) in start
        .points
        .iter_mut()
        .zip(&simplex.vertices[..simplex.count])
    {
        *slot = [v.a, v.b_local];
    }
    match result {
        own_gjk::Distance::Apart {
            dist,
            on_a,
            on_b,
            normal,
        } => Some(CoreContact {
            dist,
            robot: iso1 * on_a,
            obstacle: iso1 * on_b,
            normal: iso1 * normal,
        }),
        own_gjk::Distance::Overlap => {
            if let Some(c) =
                sides.and_then(|(robot, other)| facet_overlap(&robot, &other, &mut warm.epa.facets))
            {
                return Some(c);
            }
            if let Some(p) = own_epa::penetration(g1, g2, &frame, &simplex, &mut warm.epa.own) {
                return Some(CoreContact {
                    dist: -p.depth,
                    robot: iso1 * p.on_a,
                    obstacle: iso1 * p.on_b,
                    normal: iso1 * p.normal,
                });
            }
            // A degenerate case of the own EPA (see its module): parry's.
            let mut voronoi = VoronoiSimplex::new();
            let vertices = &simplex.vertices[..simplex.count];
            voronoi.reset(CSOPoint::new(vertices[0].a, vertices[0].b));
            for v in &vertices[1..] {
                voronoi.add_point(CSOPoint::new(v.a, v.b));
            }
            let (p1, p2, n) = warm.epa.epa.closest_points(&pos12, g1, g2, &voronoi)?;
            contact_in_world(iso1, p1, p2, n)
        }
    }
}

/// Keeps GJK's final simplex as the pair's next start (the second shape's
/// points back in its own frame).
fn save_simplex(start: &mut ContactStart, simplex: &VoronoiSimplex, pos12: &Isometry3<f64>) {
    let dim = simplex.dimension();
    start.count = dim as u8 + 1;
    for i in 0..=dim {
        let v = simplex.point(i);
        start.points[i] = [v.orig1, pos12.inverse_transform_point(&v.orig2)];
    }
}

/// One solid of a pair as the separating-axis depth sees it (world frame).
#[derive(Clone, Copy)]
enum Side<'a> {
    Hull(&'a Hull, &'a Isometry3<f64>),
    Cuboid(&'a Cuboid, &'a Isometry3<f64>),
    Segment(&'a Segment),
    Point(&'a Point3<f64>),
}

impl<'a> Side<'a> {
    /// The side of a robot core.
    fn of_robot(core: &'a RobotCore<'a>) -> Side<'a> {
        match core {
            RobotCore::Segment(s) => Side::Segment(s),
            RobotCore::Cuboid(c, iso) => Side::Cuboid(c, iso),
            RobotCore::Hull(h, iso) => Side::Hull(h, iso),
        }
    }

    /// The solid as a box (centre, axes, half-extents; world frame), for a
    /// box, a segment or a point.
    fn box_like(&self) -> Option<BoxLike> {
        Some(match *self {
            Side::Hull(..) => return None,
            Side::Cuboid(c, iso) => BoxLike {
                centre: iso.translation.vector,
                axes: iso.rotation.to_rotation_matrix().into_inner(),
                half: c.half_extents,
            },
            Side::Segment(s) => {
                let d = s.b - s.a;
                let len = d.norm();
                let x = if len > 0.0 { d / len } else { Vector3::x() };
                let y = any_normal(&x);
                BoxLike {
                    centre: nalgebra::center(&s.a, &s.b).coords,
                    axes: Matrix3::from_columns(&[x, y, x.cross(&y)]),
                    half: Vector3::new(0.5 * len, 0.0, 0.0),
                }
            }
            Side::Point(p) => BoxLike {
                centre: p.coords,
                axes: Matrix3::identity(),
                half: Vector3::zeros(),
            },
        })
    }
}

/// The exact penetration of two overlapping solids by separating axes
/// ([`box_penetration`]) when one is a polytope (a hull with facets, else a
/// box) and the other a box, a segment or a point (smaller than the hull);
/// `None` for the other pairs (two hulls: EPA), for a hull without facets,
/// a box-like solid larger than the hull, or when the
/// candidates find the solids apart (a touching pair GJK called
/// overlapping: EPA decides).
fn facet_overlap(
    robot: &Side<'_>,
    other: &Side<'_>,
    scratch: &mut FacetScratch,
) -> Option<CoreContact> {
    // The polytope `A` and whether it is the robot's side.
    let (a, b, robot_is_a) = match (robot, other) {
        (Side::Hull(..), Side::Hull(..)) => return None,
        (_, Side::Hull(..)) | (Side::Segment(_) | Side::Point(_), Side::Cuboid(..)) => {
            (other, robot, false)
        }
        (Side::Hull(..), _) | (Side::Cuboid(..), Side::Segment(_) | Side::Point(_)) => {
            (robot, other, true)
        }
        (Side::Cuboid(..), Side::Cuboid(..)) => (other, robot, false),
        _ => return None,
    };
    let world = b.box_like()?;
    let local = |iso: &Isometry3<f64>| {
        let r = iso.rotation.to_rotation_matrix().into_inner();
        BoxLike {
            centre: r.tr_mul(&(world.centre - iso.translation.vector)),
            axes: r.tr_mul(&world.axes),
            half: world.half,
        }
    };
    let (o, iso): (Overlap, &Isometry3<f64>) = match *a {
        Side::Hull(hull, iso) => {
            let facets = hull.facets()?;
            // A box as large as the hull is near every face, and all its
            // edges cross: then the box's own faces when one of them alone
            // decides the depth (a floor under a link), else EPA. A segment
            // has one axis of edges, so its separating axes stay cheaper
            // than EPA however long it is (a long capsule through a link).
            let large = world.half.norm() > facets.radius();
            if large && world.half.iter().filter(|&&x| x > 0.0).count() > 1 {
                let o = box_face_penetration(|u| hull.local_support_point(u), &local(iso))?;
                return Some(contact_of(o, iso, robot_is_a));
            }
            let o = box_penetration(
                facets.view(),
                |u| hull.local_support_point(u),
                &local(iso),
                scratch,
            );
            (o, iso)
        }
        Side::Cuboid(c, iso) => {
            let h = c.half_extents;
            let o = box_penetration(
                BoxFacets::new(&h).view(),
                |u| Point3::from(u.map(f64::signum).component_mul(&h)),
                &local(iso),
                scratch,
            );
            (o, iso)
        }
        _ => return None,
    };
    // NaN or negative: not a proven overlap.
    if o.depth.is_nan() || o.depth < 0.0 {
        return None;
    }
    Some(contact_of(o, iso, robot_is_a))
}

/// The contact of an [`Overlap`] found in the frame `iso` of the polytope
/// `A`, with `A` on the robot's side or not.
fn contact_of(o: Overlap, iso: &Isometry3<f64>, robot_is_a: bool) -> CoreContact {
    let (u, on_a, on_b) = (iso * o.u, iso * o.on_a, iso * o.on_b);
    if robot_is_a {
        CoreContact {
            dist: -o.depth,
            robot: on_a,
            obstacle: on_b,
            normal: u,
        }
    } else {
        CoreContact {
            dist: -o.depth,
            robot: on_b,
            obstacle: on_a,
            normal: -u,
        }
    }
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
    if !robot.keeps_start() {
        warm.start.count = 0;
    }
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
        (RobotCore::Segment(s), ObstacleCore::Prism(g)) => {
            support_contact(&id, s, &id, g, warm, None)
        }
        (RobotCore::Cuboid(c, iso), ObstacleCore::Point(p)) => point_contact(iso, c, p),
        (RobotCore::Cuboid(c, iso), ObstacleCore::Segment(s)) => {
            let sides = (Side::Cuboid(c, iso), Side::Segment(s));
            own_support_contact(iso, c, &id, s, warm, Some(sides))
        }
        (RobotCore::Cuboid(c, iso), ObstacleCore::Parallelogram(g)) => {
            own_support_contact(iso, c, &id, g, warm, None)
        }
        (RobotCore::Cuboid(c, iso), ObstacleCore::Cuboid(_, c2, iso2)) => {
            let sides = (Side::Cuboid(c, iso), Side::Cuboid(c2, iso2));
            own_support_contact(iso, c, iso2, c2, warm, Some(sides))
        }
        (RobotCore::Cuboid(c, iso), ObstacleCore::Prism(g)) => {
            own_support_contact(iso, c, &id, g, warm, None)
        }
        (RobotCore::Hull(h, iso), ObstacleCore::Point(p)) => {
            // GJK on the hull and the point (warm-started, EPA inside);
            // parry's projection for a point on the surface, where GJK
            // knows no direction and the feature normal answers.
            let at = Isometry3::translation(p.x, p.y, p.z);
            own_support_contact(
                iso,
                *h,
                &at,
                &Origin,
                warm,
                Some((Side::Hull(h, iso), Side::Point(p))),
            )
            .filter(|c| c.dist.abs() > parry3d_f64::math::DEFAULT_EPSILON)
            .or_else(|| hull_point_contact(iso, h, p))
        }
        (RobotCore::Hull(h, iso), ObstacleCore::Segment(s)) => {
            let sides = (Side::Hull(h, iso), Side::Segment(s));
            own_support_contact(iso, *h, &id, s, warm, Some(sides))
        }
        (RobotCore::Hull(h, iso), ObstacleCore::Parallelogram(g)) => {
            own_support_contact(iso, *h, &id, g, warm, None)
        }
        (RobotCore::Hull(h, iso), ObstacleCore::Cuboid(_, c2, iso2)) => {
            let sides = (Side::Hull(h, iso), Side::Cuboid(c2, iso2));
            own_support_contact(iso, *h, iso2, c2, warm, Some(sides))
        }
        (RobotCore::Hull(h, iso), ObstacleCore::Prism(g)) => {
            own_support_contact(iso, *h, &id, g, warm, None)
        }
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
    if !robot.keeps_start() || !other.keeps_start() {
        warm.start.count = 0;
    }
    let sides = (Side::of_robot(robot), Side::of_robot(other));
    own_support_contact(&iso_a, &a, &iso_b, &b, warm, Some(sides))
        .unwrap_or_else(|| degenerate_overlap(robot))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Model;
    use nalgebra::UnitQuaternion;

    /// xorshift in [−1, 1).
    fn rng(seed: u64) -> impl FnMut() -> f64 {
        let mut uniform = crate::test_support::uniform(seed);
        move || uniform() * 2.0 - 1.0
    }

    /// The same pair through the facets and through EPA (no sides).
    fn both(
        robot: &RobotCore,
        obstacle: &ObstacleCore,
        sides: Option<(Side, Side)>,
    ) -> (Option<CoreContact>, Option<CoreContact>) {
        let (mut s1, mut s2) = (ContactStart::none(), ContactStart::none());
        let (mut b1, mut b2) = (EpaBuffers::default(), EpaBuffers::default());
        let run = |start: &mut ContactStart, epa: &mut EpaBuffers, sides| {
            let warm = Warm { start, epa };
            let id = Isometry3::identity();
            match (robot, obstacle) {
                (RobotCore::Hull(h, iso), ObstacleCore::Cuboid(_, c, iso2)) => {
                    support_contact(iso, *h, iso2, c, warm, sides)
                }
                (RobotCore::Hull(h, iso), ObstacleCore::Segment(s)) => {
                    support_contact(iso, *h, &id, s, warm, sides)
                }
                (RobotCore::Hull(h, iso), ObstacleCore::Point(p)) => {
                    let at = Isometry3::translation(p.x, p.y, p.z);
                    support_contact(iso, *h, &at, &Origin, warm, sides)
                }
                (RobotCore::Cuboid(c, iso), ObstacleCore::Cuboid(_, c2, iso2)) => {
                    support_contact(iso, c, iso2, c2, warm, sides)
                }
                _ => unreachable!(),
            }
        };
        (run(&mut s1, &mut b1, sides), run(&mut s2, &mut b2, None))
    }

    /// The separating-axis depth of a box, a segment, a point in the
    /// Panda's link-5 hull and of a box in a box equals EPA's (parry) to
    /// 1e-7 m, and its witnesses are on the solids' surfaces one depth
    /// apart along the normal.
    #[test]
    fn facet_depth_matches_epa() {
        let model = Model::panda();
        let mesh = model
            .meshes
            .iter()
            .find(|m| m.name.starts_with("panda_link5"))
            .unwrap();
        let points: Vec<Point3<f64>> = mesh.vertices.iter().map(|v| Point3::from(*v)).collect();
        let hull = Hull::new(&points).unwrap();
        assert!(hull.facets().is_some());
        let mut rand = rng(0x2545_f491_4f6c_dd1d);
        let mut rotation =
            || UnitQuaternion::from_scaled_axis(Vector3::new(rand(), rand(), rand()) * 3.0);
        let hull_iso =
            Isometry3::from_parts(nalgebra::Translation3::new(0.1, -0.2, 0.3), rotation());
        let mut rand = rng(0x9e37_79b9_7f4a_7c15);
        let (mut compared, mut worst) = (0, 0.0f64);
        for k in 0..3000 {
            // Near a random hull vertex, in world coordinates.
            let v = points[(rand().abs() * points.len() as f64) as usize % points.len()];
            let centre = hull_iso * v + Vector3::new(rand(), rand(), rand()) * 0.03;
            let q = UnitQuaternion::from_scaled_axis(Vector3::new(rand(), rand(), rand()) * 3.0);
            let half = Vector3::new(rand().abs(), rand().abs(), rand().abs()) * 0.03
                + Vector3::repeat(0.002);
            let box_iso = Isometry3::from_parts(centre.coords.into(), q);
            let cuboid = Cuboid::new(half);
            let segment = Segment::new(centre, centre + q * Vector3::x() * 0.05);
            let robot = RobotCore::Hull(&hull, hull_iso);
            let robot_box = RobotCore::Cuboid(Cuboid::new(half * 1.5), hull_iso);
            let obstacles = [
                ObstacleCore::Cuboid(
                    OrientedBox::new(centre.coords, q.to_rotation_matrix().into_inner(), half),
                    cuboid,
                    box_iso,
                ),
                ObstacleCore::Segment(segment),
                ObstacleCore::Point(centre),
            ];
            let which = k % 4;
            let (r, o) = if which == 3 {
                (&robot_box, &obstacles[0])
            } else {
                (&robot, &obstacles[which])
            };
            let sides = match (r, o) {
                (RobotCore::Hull(h, iso), ObstacleCore::Cuboid(_, c, iso2)) => {
                    (Side::Hull(h, iso), Side::Cuboid(c, iso2))
                }
                (RobotCore::Hull(h, iso), ObstacleCore::Segment(s)) => {
                    (Side::Hull(h, iso), Side::Segment(s))
                }
                (RobotCore::Hull(h, iso), ObstacleCore::Point(p)) => {
                    (Side::Hull(h, iso), Side::Point(p))
                }
                (RobotCore::Cuboid(c, iso), ObstacleCore::Cuboid(_, c2, iso2)) => {
                    (Side::Cuboid(c, iso), Side::Cuboid(c2, iso2))
                }
                _ => unreachable!(),
            };
            let (Some(facets), Some(epa)) = both(r, o, Some(sides)) else {
                continue;
            };
            if epa.dist >= 0.0 {
                assert_eq!(facets, epa, "apart: the same GJK answer");
                continue;
            }
            compared += 1;
            let direct = facet_overlap(&sides.0, &sides.1, &mut FacetScratch::default());
            assert_eq!(direct, Some(facets), "case {k}: the facets answered");
            let err = (facets.dist - epa.dist).abs();
            worst = worst.max(err);
            assert!(
                err < 1e-7,
                "case {k} ({which}): facets {facets:?} epa {epa:?}"
            );
            assert!((facets.normal.norm() - 1.0).abs() < 1e-12);
            let along = facets.obstacle - facets.robot;
            assert!(
                (along - facets.normal * facets.dist).norm() < 1e-12,
                "{facets:?}"
            );
        }
        assert!(compared > 300, "{compared} overlapping cases");
        eprintln!("facet depth vs EPA: {compared} overlaps, worst difference {worst:.2e} m");
    }

    /// The project's GJK against parry's on random pairs of the Panda's
    /// hulls, boxes and segments, cold and warm-started from the same
    /// pair's query at a nearby pose: the same verdict (apart or overlapping) and, apart,
    /// the same distance to 1e-9 m with witnesses one distance apart along
    /// the normal; overlapping, the same depth (to 1e-9 m where the
    /// separating axes decide both; two hulls go through parry's EPA from
    /// the two GJKs' different final simplices, which agree to EPA's own
    /// accuracy only, 1e-3 m here).
    #[test]
    fn own_gjk_matches_parry() {
        let model = Model::panda();
        let hulls: Vec<Hull> = model
            .meshes
            .iter()
            .map(|m| {
                let p: Vec<Point3<f64>> = m.vertices.iter().map(|v| Point3::from(*v)).collect();
                Hull::new(&p).unwrap()
            })
            .collect();
        let mut rand = rng(0x1234_5678_9abc_def1);
        let (mut apart, mut overlapping, mut worst, mut worst_epa) = (0, 0, 0.0f64, 0.0f64);
        let mut epa = EpaBuffers::default();
        for k in 0..4000 {
            let mut pose = |scale: f64| {
                Isometry3::from_parts(
                    nalgebra::Translation3::new(rand() * scale, rand() * scale, rand() * scale),
                    UnitQuaternion::from_scaled_axis(Vector3::new(rand(), rand(), rand()) * 3.0),
                )
            };
            let iso1 = pose(0.05);
            let iso2 = pose(0.18);
            // The same pair at a nearby pose before (the warm start's).
            let nudge = pose(0.01);
            let nudge = Isometry3::from_parts(
                nudge.translation,
                UnitQuaternion::from_scaled_axis(nudge.rotation.scaled_axis() * 0.02),
            );
            let prev1 = nudge * iso1;
            let h1 = &hulls[k % hulls.len()];
            let h2 = &hulls[(k / hulls.len() + 3) % hulls.len()];
            let cuboid = Cuboid::new(Vector3::new(0.02, 0.03, 0.05));
            let seg = Segment::new(Point3::new(-0.1, 0.0, 0.0), Point3::new(0.1, 0.02, 0.0));
            let kind = k % 4;
            // The segment is fixed in the world (an obstacle's core).
            let seg = Segment::new(iso2 * seg.a, iso2 * seg.b);
            let run = |own: bool,
                       iso1: &Isometry3<f64>,
                       start: &mut ContactStart,
                       epa: &mut EpaBuffers| {
                let iso1 = *iso1;
                let warm = Warm { start, epa };
                let id = Isometry3::identity();
                match kind {
                    0 => {
                        let sides = (Side::Hull(h1, &iso1), Side::Hull(h2, &iso2));
                        if own {
                            own_support_contact(&iso1, h1, &iso2, h2, warm, Some(sides))
                        } else {
                            support_contact(&iso1, h1, &iso2, h2, warm, Some(sides))
                        }
                    }
                    1 => {
                        let sides = (Side::Hull(h1, &iso1), Side::Cuboid(&cuboid, &iso2));
                        if own {
                            own_support_contact(&iso1, h1, &iso2, &cuboid, warm, Some(sides))
                        } else {
                            support_contact(&iso1, h1, &iso2, &cuboid, warm, Some(sides))
                        }
                    }
                    2 => {
                        let c1 = Cuboid::new(Vector3::new(0.04, 0.01, 0.03));
                        let sides = (Side::Cuboid(&c1, &iso1), Side::Cuboid(&cuboid, &iso2));
                        if own {
                            own_support_contact(&iso1, &c1, &iso2, &cuboid, warm, Some(sides))
                        } else {
                            support_contact(&iso1, &c1, &iso2, &cuboid, warm, Some(sides))
                        }
                    }
                    _ => {
                        let sides = (Side::Hull(h1, &iso1), Side::Segment(&seg));
                        if own {
                            own_support_contact(&iso1, h1, &id, &seg, warm, Some(sides))
                        } else {
                            support_contact(&iso1, h1, &id, &seg, warm, Some(sides))
                        }
                    }
                }
            };
            let reference = run(
                false,
                &iso1,
                &mut ContactStart::none(),
                &mut EpaBuffers::default(),
            );
            let cold = run(true, &iso1, &mut ContactStart::none(), &mut epa);
            // Warm: the same pair queried at the nearby pose first.
            let mut start = ContactStart::none();
            run(true, &prev1, &mut start, &mut epa);
            let warm = run(true, &iso1, &mut start, &mut epa);
            let (Some(r), Some(c), Some(w)) = (reference, cold, warm) else {
                panic!("case {k}: no answer {reference:?} {cold:?} {warm:?}");
            };
            for (label, x) in [("cold", c), ("warm", w)] {
                assert!(
                    (x.normal.norm() - 1.0).abs() < 1e-9,
                    "case {k} {label}: {x:?}"
                );
                let along = x.obstacle - x.robot;
                assert!(
                    (along - x.normal * x.dist).norm() < 1e-9,
                    "case {k} {label}: {x:?}"
                );
                if r.dist.abs() < 1e-9 {
                    continue; // touching: either verdict
                }
                assert_eq!(
                    x.dist > 0.0,
                    r.dist > 0.0,
                    "case {k} {label}: {x:?} vs {r:?}"
                );
                let err = (x.dist - r.dist).abs();
                // Two overlapping hulls: parry's EPA from different
                // simplices, which stops within its tolerance.
                let by_epa = r.dist < 0.0 && kind == 0;
                let tolerance = if by_epa { 1e-3 } else { 1e-9 };
                assert!(
                    err < tolerance,
                    "case {k} ({kind}) {label}: {x:?} vs parry {r:?}"
                );
                if by_epa {
                    worst_epa = worst_epa.max(err);
                } else {
                    worst = worst.max(err);
                }
            }
            if r.dist > 0.0 {
                apart += 1;
            } else {
                overlapping += 1;
            }
        }
        assert!(
            apart > 1000 && overlapping > 500,
            "{apart} apart, {overlapping} overlapping"
        );
        eprintln!(
            "own GJK vs parry: {apart} apart, {overlapping} overlapping, worst {worst:.2e} m (hull-hull EPA {worst_epa:.2e} m)"
        );
    }

    /// A large box (a floor slab) under a hull and a long segment through
    /// it: the depth by the box's faces ([`box_face_penetration`], where it
    /// applies) and by the segment's separating axes equals EPA's (parry)
    /// to 1e-7 m, with witnesses one depth apart along the normal; where the
    /// face rule does not apply, the answer is EPA's itself.
    #[test]
    fn large_box_and_long_segment_depths_match_epa() {
        let model = Model::panda();
        let mut by_rule = [0usize; 2];
        let mut compared = 0;
        let (mut worst, mut epa_gap) = (0.0f64, 0.0f64);
        for name in ["panda_link5", "panda_link2", "panda_hand"] {
            let mesh = model
                .meshes
                .iter()
                .find(|m| m.name.starts_with(name))
                .unwrap();
            let points: Vec<Point3<f64>> = mesh.vertices.iter().map(|v| Point3::from(*v)).collect();
            let hull = Hull::new(&points).unwrap();
            let mut rand = rng(0x5851_f42d_4c95_7f2d);
            for k in 0..1500 {
                let mut rotation =
                    || UnitQuaternion::from_scaled_axis(Vector3::new(rand(), rand(), rand()) * 3.0);
                let hull_iso =
                    Isometry3::from_parts(nalgebra::Translation3::new(0.1, -0.2, 0.3), rotation());
                let q = rotation();
                let robot = RobotCore::Hull(&hull, hull_iso);
                let (obstacle, which) = if k % 2 == 0 {
                    // The slab's top face `depth` above the hull's lowest
                    // point along its normal, shifted sideways.
                    let half = Vector3::new(1.0, 0.8, 0.04);
                    let n = q * Vector3::z();
                    let deepest = hull_iso * hull.local_support_point(&(hull_iso.inverse() * -n));
                    let depth = 0.07 * rand().abs() + 1e-4;
                    let side = q * Vector3::new(rand() * 0.5, rand() * 0.5, 0.0);
                    let centre = deepest + n * (depth - half.z) + side;
                    let iso = Isometry3::from_parts(centre.coords.into(), q);
                    (
                        ObstacleCore::Cuboid(
                            OrientedBox::new(
                                centre.coords,
                                q.to_rotation_matrix().into_inner(),
                                half,
                            ),
                            Cuboid::new(half),
                            iso,
                        ),
                        0,
                    )
                } else {
                    // A 1.2 m segment through a point near the hull's centre.
                    let centre = hull_iso * hull.points()[k % hull.points().len()]
                        + Vector3::new(rand(), rand(), rand()) * 0.03;
                    let d = q * Vector3::x() * 0.6;
                    (
                        ObstacleCore::Segment(Segment::new(centre - d, centre + d)),
                        1,
                    )
                };
                let sides = match &obstacle {
                    ObstacleCore::Cuboid(_, c, iso2) => {
                        (Side::Hull(&hull, &hull_iso), Side::Cuboid(c, iso2))
                    }
                    ObstacleCore::Segment(seg) => {
                        (Side::Hull(&hull, &hull_iso), Side::Segment(seg))
                    }
                    _ => unreachable!(),
                };
                let (Some(facets), Some(epa)) = both(&robot, &obstacle, Some(sides)) else {
                    continue;
                };
                if epa.dist >= 0.0 {
                    continue;
                }
                compared += 1;
                let direct = facet_overlap(&sides.0, &sides.1, &mut FacetScratch::default());
                if let Some(d) = direct {
                    assert_eq!(d, facets, "case {k}: the rule answered");
                    by_rule[which] += 1;
                } else {
                    assert_eq!(facets, epa, "case {k}: EPA answered");
                    continue;
                }
                // EPA's polytope grows inside the Minkowski difference: its
                // depth is at most the exact one (and it may stop short).
                assert!(
                    epa.dist >= facets.dist - 1e-9,
                    "case {k}: {facets:?} {epa:?}"
                );
                epa_gap = epa_gap.max(epa.dist - facets.dist);
                // The reference: every separating axis of the two solids
                // (hull faces, box faces, all edge crossings), unpruned.
                let reference = match &obstacle {
                    ObstacleCore::Cuboid(_, c, iso2) => {
                        let r = hull_iso.rotation.to_rotation_matrix().into_inner();
                        let axes = iso2.rotation.to_rotation_matrix().into_inner();
                        let b = BoxLike {
                            centre: r
                                .tr_mul(&(iso2.translation.vector - hull_iso.translation.vector)),
                            axes: r.tr_mul(&axes),
                            half: c.half_extents,
                        };
                        all_axes_depth(&hull, &b)
                    }
                    // The segment's own answer is the separating axes:
                    // EPA is the reference (to its tolerance).
                    _ => -epa.dist,
                };
                let err = (facets.dist + reference).abs();
                worst = worst.max(err);
                assert!(
                    err < 1e-7,
                    "case {k} ({which}, {name}): rule {facets:?} reference {reference}"
                );
                assert!((facets.normal.norm() - 1.0).abs() < 1e-12);
                let along = facets.obstacle - facets.robot;
                assert!(
                    (along - facets.normal * facets.dist).norm() < 1e-12,
                    "{facets:?}"
                );
            }
        }
        assert!(
            by_rule[0] > 300 && by_rule[1] > 300,
            "{by_rule:?} of {compared}"
        );
        eprintln!(
            "large box / long segment: {compared} overlaps, {by_rule:?} by faces / axes, worst difference {worst:.2e} m, EPA short by up to {epa_gap:.2e} m"
        );
    }

    /// The depth of a box in a hull over every separating axis (no
    /// pruning): the smallest of `h_A(u) + h_B(−u)` over the hull's face
    /// normals, the box's and the crossings of every hull edge's arc with
    /// the box's three great circles, each support value by a scan of the
    /// hull's vertices.
    fn all_axes_depth(hull: &Hull, b: &BoxLike) -> f64 {
        let facets = hull.facets().unwrap();
        let pts = hull.points();
        let h_a = |u: &Vector3<f64>| {
            pts.iter()
                .map(|p| p.coords.dot(u))
                .fold(f64::NEG_INFINITY, f64::max)
        };
        let h_b_minus = |u: &Vector3<f64>| {
            -u.dot(&b.centre)
                + (0..3)
                    .map(|i| b.half[i] * u.dot(&b.axes.column(i)).abs())
                    .sum::<f64>()
        };
        let g = |u: &Vector3<f64>| h_a(u) + h_b_minus(u);
        let mut best = f64::INFINITY;
        for n in facets.normals() {
            best = best.min(g(n));
        }
        for i in 0..3 {
            let r = b.axes.column(i).into_owned();
            best = best.min(g(&r)).min(g(&-r));
            for [f1, f2] in facets.edge_faces() {
                let (n1, n2) = (facets.normals()[f1 as usize], facets.normals()[f2 as usize]);
                let (s1, s2) = (n1.dot(&r), n2.dot(&r));
                if s1 * s2 < 0.0 {
                    let u = (n2 * s1.abs() + n1 * s2.abs()).normalize();
                    best = best.min(g(&u));
                }
            }
        }
        best
    }
}
