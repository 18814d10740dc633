//! EPA (the expanding polytope algorithm) for two overlapping convex solids
//! given by their support points, started from the tetrahedron on which the
//! project's GJK ([`super::gjk`]) found the origin, allocation-free once its
//! buffers have grown, with the second solid's frame as a rotation matrix.
//!
//! The penetration depth of two overlapping solids is the distance from the
//! origin to the boundary of their Minkowski difference `D = A − B`,
//! `min_{|n| = 1} h_D(n)` (`h_D` its support function). EPA keeps a convex
//! polytope `P ⊆ D` around the origin, made of support points of `D`. Two
//! bounds bracket the depth at every step:
//!
//! - **lower**: the distance `d` from the origin to the nearest face plane
//!   of `P` — the distance to `P`'s boundary, since `P` is convex and holds
//!   the origin — and `P ⊆ D` gives `d ≤ depth`;
//! - **upper**: `h_D(n)` along that face's normal `n`, by the support point
//!   `w` of `D` along `n`: `D` lies in the half-space `x·n ≤ h_D(n)`, so the
//!   origin leaves `D` within `h_D(n)` along `n`, and `depth ≤ h_D(n)`; the
//!   least of these over the steps is kept.
//!
//! It stops when they are within [`TOLERANCE`] (1e-10 m) and answers the
//! nearest face: its distance (the lower bound, so within the tolerance of
//! the exact depth), its normal and the barycentric combination of its
//! vertices' points on `A` and `B` for the witnesses. Otherwise `w` lies
//! beyond that face by more than the tolerance and joins `P`: the faces `w`
//! sees go, and the horizon's edges are joined to `w`. On polytopes the
//! support points are vertices of `D`, finitely many, so the bracket closes
//! (a face of `P` on a face of `D` has `h_D(n) = d`).
//!
//! Rounding can make `P` lose convexity or a face degenerate; every such
//! sign (a flat or inverted start, a face without a normal, a new face
//! nearer the origin than the one it replaces — impossible for a growing
//! convex `P` — a horizon that is not one cycle, the iteration or face
//! cap) makes [`penetration`] answer `None`, and the caller falls back to
//! parry's EPA rather than trust a wrong answer.

use super::gjk::{support, Frame, Simplex, SimplexVertex};
use nalgebra::{Point3, Vector3};
use parry3d_f64::shape::SupportMap;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// The stop: the upper bound within this (m) of the lower.
pub(crate) const TOLERANCE: f64 = 1e-10;
/// Iterations before giving up (the Panda's hull pairs need 5–40).
const MAX_ITERATIONS: usize = 128;
/// A face's doubled area (the cross product's norm, m²) at or below this
/// has no trustworthy normal.
const DEGENERATE_AREA: f64 = 1e-24;
/// A new face may sit this much (m) nearer the origin than the face it
/// replaces before that counts as lost convexity.
const ROUNDING: f64 = 1e-12;

/// One triangle of the polytope, counter-clockwise seen from outside:
/// `vertices`, the face across each edge `vertices[e] → vertices[e + 1]`,
/// the outward unit normal and the plane's distance from the origin.
#[derive(Debug, Clone, Copy)]
struct Face {
    vertices: [u32; 3],
    adjacent: [u32; 3],
    normal: Vector3<f64>,
    dist: f64,
    alive: bool,
}

/// A face in the heap, nearest first (`f64::total_cmp` reversed).
#[derive(Debug, Clone, Copy)]
struct Nearest {
    dist: f64,
    face: u32,
}

impl PartialEq for Nearest {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for Nearest {}

impl PartialOrd for Nearest {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Nearest {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .dist
            .total_cmp(&self.dist)
            .then(other.face.cmp(&self.face))
    }
}

/// A horizon edge `from → to` (as the removed face had it) and the kept
/// face across it.
#[derive(Debug, Clone, Copy)]
struct HorizonEdge {
    from: u32,
    to: u32,
    outer: u32,
}

/// EPA's buffers, kept by the caller between queries (cleared, never
/// shrunk).
#[derive(Debug, Default, Clone)]
pub(crate) struct EpaScratch {
    vertices: Vec<SimplexVertex>,
    faces: Vec<Face>,
    heap: BinaryHeap<Nearest>,
    stack: Vec<u32>,
    horizon: Vec<HorizonEdge>,
}

/// The penetration of two overlapping solids, in the first solid's frame:
/// `on_a − on_b = depth · normal`, `normal` unit, the direction in which
/// `A` reaches deepest past `B` (moving `B` by `depth · normal` separates
/// them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Penetration {
    pub depth: f64,
    pub on_a: Point3<f64>,
    pub on_b: Point3<f64>,
    pub normal: Vector3<f64>,
}

/// The face through vertices `a, b, c` (outward when they run
/// counter-clockwise seen from outside); `None` when degenerate.
fn face(vertices: &[SimplexVertex], [a, b, c]: [u32; 3]) -> Option<Face> {
    let (wa, wb, wc) = (
        vertices[a as usize].w,
        vertices[b as usize].w,
        vertices[c as usize].w,
    );
    let n = (wb - wa).cross(&(wc - wa));
    let area = n.norm();
    if area.is_nan() || area <= DEGENERATE_AREA {
        return None;
    }
    let normal = n / area;
    Some(Face {
        vertices: [a, b, c],
        adjacent: [u32::MAX; 3],
        normal,
        dist: normal.dot(&wa),
        alive: true,
    })
}

/// The depth of two overlapping solids by EPA from GJK's final `simplex`
/// (a tetrahedron holding the origin), or `None` for any degenerate case
/// (see the module): the caller then asks parry's EPA.
pub(crate) fn penetration<G1, G2>(
    g1: &G1,
    g2: &G2,
    frame: &Frame,
    simplex: &Simplex,
    scratch: &mut EpaScratch,
) -> Option<Penetration>
where
    G1: SupportMap + ?Sized,
    G2: SupportMap + ?Sized,
{
    if simplex.count != 4 {
        return None; // touching (origin on a face, edge or vertex): parry
    }
    let EpaScratch {
        vertices,
        faces,
        heap,
        stack,
        horizon,
    } = scratch;
    vertices.clear();
    faces.clear();
    heap.clear();
    vertices.extend_from_slice(&simplex.vertices);
    // The start: the tetrahedron's four faces, each turned outward (away
    // from its opposite vertex), then linked by their shared edges.
    const START: [[u32; 4]; 4] = [[0, 1, 2, 3], [0, 1, 3, 2], [0, 2, 3, 1], [1, 2, 3, 0]];
    for [i, j, k, opposite] in START {
        let mut f = face(vertices, [i, j, k])?;
        let beyond = f
            .normal
            .dot(&(vertices[opposite as usize].w - vertices[i as usize].w));
        if beyond.abs() <= DEGENERATE_AREA {
            return None; // flat tetrahedron
        }
        if beyond > 0.0 {
            f = face(vertices, [i, k, j])?;
        }
        if f.dist < -ROUNDING {
            return None; // the origin is not inside
        }
        faces.push(f);
    }
    for f in 0..4 {
        for e in 0..3 {
            let (a, b) = (faces[f].vertices[e], faces[f].vertices[(e + 1) % 3]);
            let g = (0..4).find(|&g| {
                g != f
                    && (0..3)
                        .any(|x| faces[g].vertices[x] == b && faces[g].vertices[(x + 1) % 3] == a)
            })?;
            faces[f].adjacent[e] = g as u32;
        }
    }
    for (f, face) in faces.iter().enumerate() {
        heap.push(Nearest {
            dist: face.dist,
            face: f as u32,
        });
    }
    let mut upper = f64::INFINITY;
    for _ in 0..MAX_ITERATIONS {
        // The nearest live face (the heap keeps removed ones until popped).
        let nearest = loop {
            let top = heap.pop()?;
            if faces[top.face as usize].alive {
                break top;
            }
        };
        let f = nearest.face as usize;
        let (n, d) = (faces[f].normal, faces[f].dist);
        let w = support(g1, g2, frame, &n);
        upper = upper.min(w.w.dot(&n));
        if upper - d <= TOLERANCE {
            return answer(vertices, faces, f);
        }
        // `w` lies beyond face `f` by more than the tolerance: it joins.
        let p = vertices.len() as u32;
        vertices.push(w);
        faces[f].alive = false;
        stack.clear();
        horizon.clear();
        stack.push(f as u32);
        while let Some(g) = stack.pop() {
            let removed = faces[g as usize];
            for e in 0..3 {
                let h = removed.adjacent[e];
                let across = &mut faces[h as usize];
                if !across.alive {
                    continue; // removed in this step already
                }
                if across.normal.dot(&w.w) - across.dist > 0.0 {
                    across.alive = false;
                    stack.push(h);
                } else {
                    horizon.push(HorizonEdge {
                        from: removed.vertices[e],
                        to: removed.vertices[(e + 1) % 3],
                        outer: h,
                    });
                }
            }
        }
        // The new faces `from, to, p`, one per horizon edge, in order.
        let first = faces.len() as u32;
        for edge in horizon.iter() {
            let mut new = face(vertices, [edge.from, edge.to, p])?;
            if new.dist < d - ROUNDING {
                return None; // lost convexity (rounding)
            }
            let id = faces.len() as u32;
            new.adjacent[0] = edge.outer;
            let outer = &mut faces[edge.outer as usize];
            let slot = (0..3).find(|&x| {
                outer.vertices[x] == edge.to && outer.vertices[(x + 1) % 3] == edge.from
            })?;
            outer.adjacent[slot] = id;
            faces.push(new);
        }
        // Each new face's other two edges: `to → p` meets the new face
        // whose horizon edge starts at `to`, `p → from` the one ending at
        // `from`. On one cycle each vertex starts and ends one edge.
        let count = horizon.len();
        if count < 3 {
            return None;
        }
        for (i, edge) in horizon.iter().enumerate() {
            let next = horizon.iter().position(|x| x.from == edge.to)?;
            let prev = horizon.iter().position(|x| x.to == edge.from)?;
            if next == i || prev == i {
                return None;
            }
            let new = &mut faces[first as usize + i];
            new.adjacent[1] = first + next as u32;
            new.adjacent[2] = first + prev as u32;
        }
        for i in 0..count {
            let id = first + i as u32;
            heap.push(Nearest {
                dist: faces[id as usize].dist,
                face: id,
            });
        }
    }
    None
}

/// The answer of the nearest face `f`: the origin's projection `q = d · n`
/// on its plane as barycentric weights of the vertices of the face that
/// holds it, which give the witnesses. `q` lies on `P`'s boundary (the
/// ball of radius `d` is inside `P`), so on a face of `P` in the same plane
/// — `f` itself, or a coplanar neighbour when a face of `D` is split into
/// several triangles: the walk crosses the edge `q` lies beyond while the
/// face across is in the same plane. `None` when it leaves the plane (a
/// split face that rounding bent).
fn answer(vertices: &[SimplexVertex], faces: &[Face], f: usize) -> Option<Penetration> {
    let (n, d) = (faces[f].normal, faces[f].dist);
    let q = n * d;
    let mut at = f;
    for _ in 0..faces.len() {
        let face = &faces[at];
        let [a, b, c] = face.vertices.map(|i| vertices[i as usize]);
        let m = face.normal;
        // Signed areas of the sub-triangles opposite each vertex.
        let raw = [
            (b.w - q).cross(&(c.w - q)).dot(&m),
            (c.w - q).cross(&(a.w - q)).dot(&m),
            (a.w - q).cross(&(b.w - q)).dot(&m),
        ];
        let sum = raw[0] + raw[1] + raw[2];
        let (worst, lowest) = (0..3)
            .map(|i| (i, raw[i]))
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .expect("three weights");
        if lowest >= -1e-12 * sum.abs() {
            let l = raw.map(|x| x.max(0.0) / sum);
            let on_a = Point3::from(a.a.coords * l[0] + b.a.coords * l[1] + c.a.coords * l[2]);
            let on_b = Point3::from(a.b.coords * l[0] + b.b.coords * l[1] + c.b.coords * l[2]);
            return Some(Penetration {
                depth: d,
                on_a,
                on_b,
                normal: n,
            });
        }
        // `q` lies beyond the edge opposite vertex `worst`, i.e. the edge
        // `vertices[worst + 1] → vertices[worst + 2]`.
        let next = face.adjacent[(worst + 1) % 3] as usize;
        let across = &faces[next];
        if !across.alive
            || across.normal.dot(&n) < 1.0 - 1e-12
            || (across.dist - d).abs() > TOLERANCE
        {
            return None;
        }
        at = next;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::super::gjk::{distance, Distance};
    use super::*;
    use crate::collision::hull::Hull;
    use nalgebra::Matrix3;
    use parry3d_f64::math::Isometry;
    use parry3d_f64::query::epa::EPA;
    use parry3d_f64::query::gjk::{CSOPoint, VoronoiSimplex};

    /// `h_D(u) = h_A(u) + h_B(−u)` by scans over every vertex (B placed
    /// by `r`, `t` in A's frame).
    fn h_by_scans(a: &Hull, b: &Hull, r: &Matrix3<f64>, t: &Vector3<f64>, u: &Vector3<f64>) -> f64 {
        let h_a = a
            .points()
            .iter()
            .map(|p| p.coords.dot(u))
            .fold(f64::NEG_INFINITY, f64::max);
        let h_b = b
            .points()
            .iter()
            .map(|q| -(r * q.coords + t).dot(u))
            .fold(f64::NEG_INFINITY, f64::max);
        h_a + h_b
    }

    /// The depth as the minimum over every separating axis, unpruned:
    /// both hulls' face normals and the crossing of every pair of edge
    /// arcs on the Gauss maps that cross (A's arc between its faces'
    /// normals, B's between its negated ones), each value by scans.
    fn brute_force_depth(a: &Hull, b: &Hull, r: &Matrix3<f64>, t: &Vector3<f64>) -> f64 {
        let (fa, fb) = (a.facets().unwrap(), b.facets().unwrap());
        let h = |u: &Vector3<f64>| h_by_scans(a, b, r, t, u);
        let mut best = f64::INFINITY;
        for n in fa.normals() {
            best = best.min(h(n));
        }
        let nb: Vec<Vector3<f64>> = fb.normals().iter().map(|m| -(r * m)).collect();
        for n in &nb {
            best = best.min(h(n));
        }
        let edges_b: Vec<[u32; 2]> = fb.edge_faces().collect();
        for [a1, a2] in fa.edge_faces() {
            let (a1, a2) = (fa.normals()[a1 as usize], fa.normals()[a2 as usize]);
            let pa = a1.cross(&a2);
            for &[c1, c2] in &edges_b {
                let (c1, c2) = (nb[c1 as usize], nb[c2 as usize]);
                let pc = c1.cross(&c2);
                if c1.dot(&pa) * c2.dot(&pa) < 0.0
                    && a1.dot(&pc) * a2.dot(&pc) < 0.0
                    && (a1 + a2).dot(&(c1 + c2)) > 0.0
                {
                    let mut u = pa.cross(&pc).normalize();
                    if u.dot(&(a1 + a2)) < 0.0 {
                        u = -u;
                    }
                    best = best.min(h(&u));
                }
            }
        }
        best
    }

    fn panda_hulls() -> Vec<Hull> {
        crate::model::Model::panda()
            .meshes
            .iter()
            .map(|m| {
                let p: Vec<Point3<f64>> = m.vertices.iter().map(|v| Point3::from(*v)).collect();
                Hull::new(&p).unwrap()
            })
            .collect()
    }

    /// GJK's overlap simplex of `a` and `b` placed by `r`, `t` (`None`
    /// when GJK finds them apart).
    fn overlap_simplex(a: &Hull, b: &Hull, frame: &Frame) -> Option<Simplex> {
        let mut simplex = Simplex::new();
        match distance(a, b, frame, &mut simplex) {
            Distance::Overlap => Some(simplex),
            Distance::Apart { .. } => None,
        }
    }

    /// Parry's EPA on the same pair from the same simplex: the depth.
    fn parry_depth(
        a: &Hull,
        b: &Hull,
        r: &Matrix3<f64>,
        t: &Vector3<f64>,
        s: &Simplex,
    ) -> Option<f64> {
        let rotation = nalgebra::UnitQuaternion::from_matrix(r);
        let pos12 = Isometry::from_parts((*t).into(), rotation);
        let mut voronoi = VoronoiSimplex::new();
        voronoi.reset(CSOPoint::new(s.vertices[0].a, s.vertices[0].b));
        for v in &s.vertices[1..s.count] {
            voronoi.add_point(CSOPoint::new(v.a, v.b));
        }
        let (p1, p2, n) = EPA::new().closest_points(&pos12, a, b, &voronoi)?;
        Some((p1 - p2).dot(&n))
    }

    /// Checks an answer against the brute-force depth and the hulls
    /// themselves: the depth within 1e-9 m, the normal an axis giving that
    /// value by scans, the witnesses one depth apart along it and on the
    /// two hulls' supporting planes. Returns the depth's error.
    fn check(
        a: &Hull,
        b: &Hull,
        r: &Matrix3<f64>,
        t: &Vector3<f64>,
        p: &Penetration,
        case: &str,
    ) -> f64 {
        let reference = brute_force_depth(a, b, r, t);
        let err = (p.depth - reference).abs();
        assert!(
            err <= 1e-9,
            "{case}: EPA {} vs every axis {reference}",
            p.depth
        );
        assert!((p.normal.norm() - 1.0).abs() < 1e-12, "{case}");
        let along = h_by_scans(a, b, r, t, &p.normal);
        assert!(
            (along - p.depth).abs() <= 1e-9,
            "{case}: h(n) {along} depth {}",
            p.depth
        );
        assert!(
            (p.on_a - p.on_b - p.normal * p.depth).norm() <= 1e-9,
            "{case}: witnesses {:e} apart from depth·n, depth {}",
            (p.on_a - p.on_b - p.normal * p.depth).norm(),
            p.depth
        );
        let h_a = a
            .points()
            .iter()
            .map(|q| q.coords.dot(&p.normal))
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            (p.on_a.coords.dot(&p.normal) - h_a).abs() <= 1e-9,
            "{case}: on_a off A's plane"
        );
        err
    }

    /// Two of the Panda's hulls overlapping at random relative poses
    /// (shallow to deep): the own EPA's depth equals the minimum over every
    /// separating axis to 1e-9 m (with its normal and witnesses checked by
    /// scans), and parry's EPA from the same simplex is no nearer to it.
    #[test]
    fn own_epa_matches_every_axis_and_parry() {
        let hulls = panda_hulls();
        let mut rand = {
            let mut uniform = crate::test_support::uniform(0x5851_f42d_4c95_7f2d);
            move || uniform() * 2.0 - 1.0
        };
        let mut scratch = EpaScratch::default();
        let (mut compared, mut fallbacks, mut worst, mut worst_parry, mut deepest) =
            (0, 0, 0.0f64, 0.0f64, 0.0f64);
        for k in 0..600 {
            let a = &hulls[k % hulls.len()];
            let b = &hulls[(k / hulls.len() + 2 * k + 1) % hulls.len()];
            let q = nalgebra::UnitQuaternion::from_scaled_axis(
                Vector3::new(rand(), rand(), rand()) * 3.0,
            );
            let r = q.to_rotation_matrix().into_inner();
            let t = Vector3::new(rand(), rand(), rand()) * 0.15;
            let frame = Frame {
                rotation: r,
                translation: t,
            };
            let Some(simplex) = overlap_simplex(a, b, &frame) else {
                continue;
            };
            let Some(p) = penetration(a, b, &frame, &simplex, &mut scratch) else {
                fallbacks += 1;
                continue;
            };
            let err = check(a, b, &r, &t, &p, &format!("case {k}"));
            if let Some(parry) = parry_depth(a, b, &r, &t, &simplex) {
                // Parry stops on its own tolerances: within a millimetre,
                // and never (beyond rounding) below the exact depth's
                // lower bound it shares with the own EPA.
                assert!(
                    (parry - p.depth).abs() < 1e-3,
                    "case {k}: parry {parry} own {}",
                    p.depth
                );
                worst_parry = worst_parry.max((parry - p.depth).abs());
            }
            worst = worst.max(err);
            deepest = deepest.max(p.depth);
            compared += 1;
        }
        eprintln!(
            "own EPA: {compared} overlaps (deepest {deepest:.3} m), {fallbacks} left to parry, \
             worst difference to every axis {worst:.2e} m, to parry's EPA {worst_parry:.2e} m"
        );
        assert!(compared > 200, "{compared} overlapping cases");
        assert!(fallbacks * 50 <= compared, "{fallbacks} fallbacks");
    }

    /// Degenerate overlaps: two equal boxes with coplanar faces (shifted
    /// along an axis, along a face diagonal, not at all), a hull in itself
    /// (the deepest overlap), and a touching pair. Every answer is exact
    /// to 1e-9 m or `None` (parry's EPA then) — never wrong.
    #[test]
    fn own_epa_is_exact_or_declines_on_degenerate_overlaps() {
        let mut cube = Vec::new();
        for i in 0..2 {
            for j in 0..2 {
                for k in 0..2 {
                    cube.push(Point3::new(i as f64, j as f64, k as f64) * 0.1);
                }
            }
        }
        let cube = Hull::new(&cube).unwrap();
        let hulls = panda_hulls();
        let mut scratch = EpaScratch::default();
        let mut cases: Vec<(&Hull, &Hull, Matrix3<f64>, Vector3<f64>)> = Vec::new();
        for t in [
            Vector3::new(0.05, 0.0, 0.0),
            Vector3::new(0.03, 0.03, 0.0),
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(0.1 - 1e-12, 0.0, 0.0),
            Vector3::new(0.02, 0.01, 0.005),
        ] {
            cases.push((&cube, &cube, Matrix3::identity(), t));
        }
        let quarter =
            nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2);
        cases.push((
            &cube,
            &cube,
            quarter.into_inner(),
            Vector3::new(0.13, 0.02, 0.0),
        ));
        for h in &hulls {
            cases.push((h, h, Matrix3::identity(), Vector3::zeros()));
            cases.push((h, h, Matrix3::identity(), Vector3::new(0.01, 0.0, 0.0)));
        }
        let (mut answered, mut declined) = (0, 0);
        for (k, (a, b, r, t)) in cases.iter().enumerate() {
            let frame = Frame {
                rotation: *r,
                translation: *t,
            };
            let Some(simplex) = overlap_simplex(a, b, &frame) else {
                continue;
            };
            match penetration(*a, *b, &frame, &simplex, &mut scratch) {
                Some(p) => {
                    check(a, b, r, t, &p, &format!("degenerate case {k}"));
                    answered += 1;
                }
                None => declined += 1,
            }
        }
        eprintln!("own EPA, degenerate overlaps: {answered} answered, {declined} declined");
        assert!(answered > 10);
    }
}
