//! The convex hull of a collision mesh as a support map that climbs the
//! hull's vertex graph instead of scanning every vertex.
//!
//! GJK and EPA ask a hull for its support point (the vertex farthest along
//! a direction) 10–40 times per pair. Parry's `ConvexPolyhedron` answers
//! by a linear scan over its 100–200 vertices; here the answer starts at
//! the precomputed support of a nearby direction (a cube map: 6 faces ×
//! 8 × 8 cells, found in O(1) from the direction's components) and moves to a strictly better neighbour on the hull's
//! edge graph while there is one. On a convex polytope a vertex that no
//! neighbour beats is a maximiser of the linear function (the simplex
//! method's optimality test), so the answer is exact: the same support
//! value as the scan (`hill_climb_matches_the_scan` below, and the coal
//! comparisons of the tests).

use super::kernel::{segment_segment, Facets, Overlap};
use nalgebra::{Matrix3, Point3, Vector3};
use parry3d_f64::shape::{ConvexPolyhedron, SupportMap};

/// Cells per edge of each face of the cube map that seeds the climb.
const CUBE_MAP_CELLS: usize = 8;

/// The cube-map cell of a direction: the face of its largest component
/// (axis and sign) and the cell of the other two components divided by it
/// (each in [−1, 1]). O(1), no dot products.
#[inline]
fn cube_map_cell(dir: &Vector3<f64>) -> usize {
    let a = dir.abs();
    let (axis, u, v) = if a.x >= a.y && a.x >= a.z {
        (0, dir.y, dir.z)
    } else if a.y >= a.z {
        (1, dir.z, dir.x)
    } else {
        (2, dir.x, dir.y)
    };
    let major = dir[axis];
    let face = 2 * axis + usize::from(major < 0.0);
    let scale = if major != 0.0 { 1.0 / major.abs() } else { 0.0 };
    let n = CUBE_MAP_CELLS as f64;
    // u/|major| in [−1, 1] → cell 0..n−1 (NaN maps to 0 via `as`).
    let cell = |x: f64| (((x * scale + 1.0) * 0.5 * n) as usize).min(CUBE_MAP_CELLS - 1);
    (face * CUBE_MAP_CELLS + cell(u)) * CUBE_MAP_CELLS + cell(v)
}

/// The direction at the centre of every cube-map cell, in cell order.
fn cube_map_directions() -> Vec<Vector3<f64>> {
    let n = CUBE_MAP_CELLS;
    let mut dirs = Vec::with_capacity(6 * n * n);
    for face in 0..6 {
        let (axis, sign) = (face / 2, if face % 2 == 0 { 1.0 } else { -1.0 });
        for i in 0..n {
            for j in 0..n {
                let u = (i as f64 + 0.5) / n as f64 * 2.0 - 1.0;
                let v = (j as f64 + 0.5) / n as f64 * 2.0 - 1.0;
                let mut d = Vector3::zeros();
                d[axis] = sign;
                // The two minor components in the order `cube_map_cell` reads them.
                let (iu, iv) = match axis {
                    0 => (1, 2),
                    1 => (2, 0),
                    _ => (0, 1),
                };
                d[iu] = u;
                d[iv] = v;
                dirs.push(d);
            }
        }
    }
    dirs
}

/// A mesh's convex hull, with its vertex graph for the climbing support.
#[derive(Debug, Clone)]
pub(crate) struct Hull {
    /// Parry's polyhedron (kept for the feature normals of a point query).
    polyhedron: ConvexPolyhedron,
    /// The hull's vertices (the polyhedron's points).
    points: Vec<Point3<f64>>,
    /// Neighbours of vertex `v`: `neighbours[first[v]..first[v + 1]]`.
    first: Vec<u32>,
    neighbours: Vec<u32>,
    /// The support vertex of the centre direction of each cube-map cell
    /// ([`cube_map_cell`]): where the climb starts.
    seeds: Vec<u32>,
    /// The hull's triangles as faces and edges, for the exact penetration
    /// depth of a box, segment or point by separating axes (`None` if the
    /// triangulation has a degenerate triangle: EPA then).
    facets: Option<Facets>,
    /// The supports along `+x, −x, +y, −y, +z, −z` (own frame): six
    /// vertices of the hull, whose convex hull lies inside it (the lower
    /// bounds of [`hull_penetration`]'s pruning).
    axis_supports: [Point3<f64>; 6],
    /// The vertices' centroid (an interior point) and the distance from it
    /// to the nearest face plane (the hull holds that ball): the first
    /// bounds of [`hull_penetration`]'s pruning.
    centre: Vector3<f64>,
    inradius: f64,
}

impl Hull {
    /// The hull of `points` (`None` when they are degenerate: fewer than 4
    /// or all in one plane).
    pub(crate) fn new(points: &[Point3<f64>]) -> Option<Hull> {
        // What `ConvexPolyhedron::from_convex_hull` does, keeping the
        // triangles (the polyhedron merges nearly coplanar ones, whose
        // normals then are off by up to 1e-4 rad: too coarse for facets).
        let (vertices, triangles) = parry3d_f64::transformation::try_convex_hull(points).ok()?;
        let facets = Facets::of_hull(&vertices, &triangles);
        let polyhedron = ConvexPolyhedron::from_convex_mesh(vertices, &triangles)?;
        let points = polyhedron.points().to_vec();
        let n = points.len();
        let mut adjacency: Vec<Vec<u32>> = vec![Vec::new(); n];
        for e in polyhedron.edges() {
            let (a, b) = (e.vertices.x, e.vertices.y);
            if a != b {
                adjacency[a as usize].push(b);
                adjacency[b as usize].push(a);
            }
        }
        let mut first = Vec::with_capacity(n + 1);
        let mut neighbours = Vec::new();
        for list in &mut adjacency {
            list.sort_unstable();
            list.dedup();
            first.push(neighbours.len() as u32);
            neighbours.extend_from_slice(list);
        }
        first.push(neighbours.len() as u32);
        let seeds = cube_map_directions()
            .iter()
            .map(|d| scan(&points, d) as u32)
            .collect();
        let axis_supports = std::array::from_fn(|k| {
            let mut d = Vector3::zeros();
            d[k / 2] = if k % 2 == 0 { 1.0 } else { -1.0 };
            points[scan(&points, &d)]
        });
        let centre = points.iter().map(|p| p.coords).sum::<Vector3<f64>>() / n as f64;
        // Without facets no pair depth by separating axes uses it: 0 is a
        // valid (the weakest) inradius.
        let inradius = facets.as_ref().map_or(0.0, |f| {
            f.normals()
                .iter()
                .zip(f.offsets())
                .map(|(m, h)| h - m.dot(&centre))
                .fold(f64::INFINITY, f64::min)
                .max(0.0)
        });
        Some(Hull {
            axis_supports,
            centre,
            inradius,
            polyhedron,
            points,
            first,
            neighbours,
            seeds,
            facets,
        })
    }

    /// The hull's triangles as faces and edges (see the field).
    pub(crate) fn facets(&self) -> Option<&Facets> {
        self.facets.as_ref()
    }

    /// Parry's polyhedron of the same hull.
    pub(crate) fn polyhedron(&self) -> &ConvexPolyhedron {
        &self.polyhedron
    }

    /// The hull's vertices.
    pub(crate) fn points(&self) -> &[Point3<f64>] {
        &self.points
    }

    /// The neighbours of vertex `v` on the hull's edge graph.
    #[inline]
    fn neighbours(&self, v: usize) -> &[u32] {
        &self.neighbours[self.first[v] as usize..self.first[v + 1] as usize]
    }

    /// Index of a vertex farthest along `dir`, by climbing from the
    /// support of the direction's cube-map cell.
    pub(crate) fn support_index(&self, dir: &Vector3<f64>) -> usize {
        let mut v = self.seeds[cube_map_cell(dir)];
        let mut best = self.points[v as usize].coords.dot(dir);
        loop {
            let at = v as usize;
            let mut moved = false;
            for &w in &self.neighbours[self.first[at] as usize..self.first[at + 1] as usize] {
                let x = self.points[w as usize].coords.dot(dir);
                if x > best {
                    best = x;
                    v = w;
                    moved = true;
                }
            }
            if !moved {
                return v as usize;
            }
        }
    }
}

/// Buffers of [`hull_penetration`], reused between calls: every face's
/// plane distance to the other hull's centre (both hulls), and the values
/// of `A`'s faces computed so far.
#[derive(Debug, Clone, Default)]
pub(crate) struct HullPairScratch {
    rho_a: Vec<f64>,
    rho_b: Vec<f64>,
    /// Per face of `A`, once computed: `g(n_f)` and `B`'s support vertex
    /// along `−n_f` (`u32::MAX`: not yet).
    face_a: Vec<(f64, u32)>,
}

/// Which candidate axis of [`hull_penetration`] won.
#[derive(Clone, Copy)]
enum HullAxis {
    /// A face of `A`, with `B`'s support vertex along its inward normal.
    FaceA(usize, usize),
    /// A face of `B`, with `A`'s support vertex along the axis.
    FaceB(usize, usize),
    /// `A`'s edge `e` against `B`'s edge `(v, w)`, at the crossing of their
    /// arcs, parameter `t` along `A`'s arc.
    Edge(usize, usize, usize, f64),
}

/// Steps of one arc's walk over `B`'s Gauss map beyond which the walk
/// gives up (rounding cycles only; an arc crosses a few of `B`'s edges).
const MAX_WALK: usize = 256;

/// The exact penetration depth of two overlapping hulls, `B` placed in
/// `A`'s frame by `x = rotation · y + translation`, in `A`'s frame (the
/// [`Overlap`] convention: `u` out of `A`, `on_a − on_b = depth · u`);
/// `None` when a hull has no facets or a walk does not end (the caller then
/// keeps EPA). docs/collision.md, "Two hulls by separating axes", has the
/// derivation.
///
/// The depth is `min g(u)`, `g(u) = h_A(u) + h_B(−u)`, over the facet
/// normals of `A − B`: `A`'s face normals, `B`'s (negated) and, for an edge
/// of `A` and one of `B` whose arcs on the Gauss maps cross, the crossing.
/// Every candidate is a unit vector, so the smallest candidate value is the
/// depth exactly. Pruning, by proven lower bounds against the best value so
/// far (each a value `g` cannot go below, so a pruned candidate cannot
/// win): for a face of `A` at plane distance `ρ_f` from `B`'s centre,
/// `g(n_f) ≥ ρ_f + r_B` (`B` holds the ball of its inradius `r_B` about its
/// centre), then `g(n_f) ≥ max_j (h_A(n_f) − n_f·p_j)` over `B`'s six axis
/// supports `p_j`; the same with `A`'s for `B`'s faces. On an edge's arc
/// between the normals `n₁`, `n₂`, at `u(t) ∝ n₁ + t (n₂ − n₁)`, the value
/// times `|n₁ + t (n₂ − n₁)| ≤ 1` is `G(t)`, the largest of lines `G_q(t)`
/// over `B`'s vertices `q`: so the same two bounds with the smaller of the
/// two faces' distances (when not negative), and then the least over
/// `[0, 1]` of the larger of the two lines of the faces' own support
/// vertices, exact at the arc's ends. The edge crossings on an arc that
/// is left are found by walking it: `B`'s support along
/// `−(n₁ + t (n₂ − n₁))` is a vertex that changes, as `t` grows from 0 to
/// 1, exactly where the arc crosses an arc of `B` (a parametric linear
/// programme on `B`'s vertex graph, each step to the neighbour that takes
/// over first), so every crossing of the arc is visited.
pub(crate) fn hull_penetration(
    a: &Hull,
    b: &Hull,
    rotation: &Matrix3<f64>,
    translation: &Vector3<f64>,
    scratch: &mut HullPairScratch,
) -> Option<Overlap> {
    let (fa, fb) = (a.facets()?, b.facets()?);
    let rt = rotation.transpose();
    // Each hull's centre in the other's frame, and the plane distances of
    // every face to it (one pass each over the faces' normal components).
    let cb = rotation * b.centre + translation;
    let ca = rt * (a.centre - translation);
    let (ax, ay, az) = fa.normal_components();
    let (bx, by, bz) = fb.normal_components();
    let (offsets_a, offsets_b) = (fa.offsets(), fb.offsets());
    let HullPairScratch {
        rho_a,
        rho_b,
        face_a: known,
    } = scratch;
    known.clear();
    known.resize(offsets_a.len(), (f64::NAN, u32::MAX));
    rho_a.clear();
    rho_a.extend(
        (0..offsets_a.len()).map(|f| offsets_a[f] - (ax[f] * cb.x + ay[f] * cb.y + az[f] * cb.z)),
    );
    rho_b.clear();
    rho_b.extend(
        (0..offsets_b.len()).map(|g| offsets_b[g] - (bx[g] * ca.x + by[g] * ca.y + bz[g] * ca.z)),
    );
    // The other hull's axis supports (in its partner's frame), for the
    // second, tighter bound of the candidates the first leaves.
    let pb = b.axis_supports.map(|q| rotation * q.coords + translation);
    let pa = a.axis_supports.map(|p| rt * (p.coords - translation));
    let six_a = |f: usize| -> [f64; 6] {
        std::array::from_fn(|j| {
            offsets_a[f] - (ax[f] * pb[j].x + ay[f] * pb[j].y + az[f] * pb[j].z)
        })
    };
    let max6 = |r: [f64; 6]| r.into_iter().fold(f64::NEG_INFINITY, f64::max);
    let six_b = |g: usize| {
        pa.iter()
            .map(|p| offsets_b[g] - (bx[g] * p.x + by[g] * p.y + bz[g] * p.z))
            .fold(f64::NEG_INFINITY, f64::max)
    };
    // Exact values of the face candidates.
    let face_a_value = |f: usize| -> (f64, usize) {
        let n = &fa.normals()[f];
        let v = rt * n;
        let q = b.support_index(&-v);
        let value = offsets_a[f] - n.dot(translation) - v.dot(&b.points[q].coords);
        (value, q)
    };
    let mut face_a = |f: usize| -> (f64, usize) {
        if known[f].1 == u32::MAX {
            let (value, q) = face_a_value(f);
            known[f] = (value, q as u32);
        }
        (known[f].0, known[f].1 as usize)
    };
    let face_b = |g: usize| -> (f64, usize) {
        let rm = rotation * fb.normals()[g];
        let p = a.support_index(&-rm);
        (
            offsets_b[g] + rm.dot(&(translation - a.points[p].coords)),
            p,
        )
    };
    // A first upper bound: each hull's face nearest the other's centre.
    let nearest = |rho: &[f64]| {
        let mut k = 0;
        for (i, &r) in rho.iter().enumerate() {
            if r < rho[k] {
                k = i;
            }
        }
        k
    };
    let (f0, g0) = (nearest(rho_a), nearest(rho_b));
    let (value, q) = face_a(f0);
    let (mut best, mut axis) = (value, HullAxis::FaceA(f0, q));
    let (value, p) = face_b(g0);
    if value < best {
        best = value;
        axis = HullAxis::FaceB(g0, p);
    }
    // Faces: `g ≥ ρ + r_in` (the other hull holds the ball of its inradius
    // about its centre), then the six points' bound, then the value.
    for f in 0..rho_a.len() {
        if rho_a[f] + b.inradius < best && max6(six_a(f)) < best {
            let (value, q) = face_a(f);
            if value < best {
                best = value;
                axis = HullAxis::FaceA(f, q);
            }
        }
    }
    for g in 0..rho_b.len() {
        if rho_b[g] + a.inradius < best && six_b(g) < best {
            let (value, p) = face_b(g);
            if value < best {
                best = value;
                axis = HullAxis::FaceB(g, p);
            }
        }
    }
    // The edges of A whose arc may hold a better crossing, each walked.
    for (e, edge) in fa.edges().iter().enumerate() {
        let [f1, f2] = edge.faces.map(|f| f as usize);
        // On the arc the value is a positive combination of the two faces'
        // plane distances divided by a norm at most 1: at least their
        // minimum when that is not negative.
        let m = rho_a[f1].min(rho_a[f2]);
        if m >= 0.0 && m + b.inradius >= best {
            continue;
        }
        let (r1, r2) = (six_a(f1), six_a(f2));
        let low = (0..6)
            .map(|j| r1[j].min(r2[j]))
            .fold(f64::NEG_INFINITY, f64::max);
        if low >= best {
            continue;
        }
        let (n1, n2) = (fa.normals()[f1], fa.normals()[f2]);
        let d = n2 - n1;
        let (v1, dv) = (rt * n1, rt * d);
        let x = edge.ends[0].coords - translation;
        // Along the arc, `G(t) = |u(t)| g(u(t))` is the largest of the
        // lines `G_q(t) = (n₁ + t d)·x − (v₁ + t dv)·q` over B's vertices
        // `q` (convex), and `g ≥ G` where `G > 0`: the two faces' support
        // vertices give two of those lines, exact at the ends, and the
        // least of their maximum over [0, 1] is a lower bound.
        let ((g1, q1), (g2, q2)) = (face_a(f1), face_a(f2));
        let slope = |q: usize| d.dot(&x) - dv.dot(&b.points[q].coords);
        let (s1, s2) = (slope(q1), slope(q2));
        let low = if s1 >= 0.0 {
            g1
        } else if s2 <= 0.0 {
            g2
        } else {
            // G_q1(t) = g1 + s1 t, G_q2(t) = g2 + s2 (t − 1) meet at t*.
            let t_meet = ((g2 - s2 - g1) / (s1 - s2)).clamp(0.0, 1.0);
            (g1 + s1 * t_meet).max(g2 + s2 * (t_meet - 1.0))
        };
        if low >= best {
            continue;
        }
        let mut vertex = q1;
        let mut t = 0.0;
        let mut steps = 0;
        loop {
            steps += 1;
            if steps > MAX_WALK {
                return None;
            }
            let qv = b.points[vertex].coords;
            // The neighbour that takes over first as t grows: φ(w) − φ(v)
            // = a_w + t b_w with φ(y) = −(v₁ + t dv)·y.
            let (mut next, mut t_next, mut slope) = (None, 1.0, 0.0);
            for &w in b.neighbours(vertex) {
                let diff = b.points[w as usize].coords - qv;
                let b_w = -dv.dot(&diff);
                if b_w <= 0.0 {
                    continue;
                }
                let t_w = (v1.dot(&diff) / b_w).max(t);
                if t_w < t_next || (t_w == t_next && next.is_some() && b_w > slope) {
                    (next, t_next, slope) = (Some(w as usize), t_w, b_w);
                }
            }
            let Some(w) = next else { break };
            // The crossing of A's arc with the arc of B's edge (v, w).
            let un = n1 + d * t_next;
            let len = un.norm();
            let value = (un.dot(&x) - (v1 + dv * t_next).dot(&qv)) / len;
            if value < best {
                best = value;
                axis = HullAxis::Edge(e, vertex, w, t_next);
            }
            vertex = w;
            t = t_next;
        }
    }
    let depth = best;
    if !depth.is_finite() {
        return None;
    }
    let place_b = |q: usize| Point3::from(rotation * b.points[q].coords + translation);
    Some(match axis {
        HullAxis::FaceA(f, q) => {
            let u = fa.normals()[f];
            let on_b = place_b(q);
            Overlap {
                depth,
                u,
                on_a: on_b + u * depth,
                on_b,
            }
        }
        HullAxis::FaceB(g, p) => {
            let u = -(rotation * fb.normals()[g]);
            let on_a = a.points[p];
            Overlap {
                depth,
                u,
                on_a,
                on_b: on_a - u * depth,
            }
        }
        HullAxis::Edge(e, v, w, t) => {
            let edge = &fa.edges()[e];
            let [f1, f2] = edge.faces.map(|f| f as usize);
            let un = fa.normals()[f1] + (fa.normals()[f2] - fa.normals()[f1]) * t;
            let u = un / un.norm();
            let c = segment_segment(&edge.ends[0], &edge.ends[1], &place_b(v), &place_b(w));
            Overlap {
                depth,
                u,
                on_a: c.robot,
                on_b: c.robot - u * depth,
            }
        }
    })
}

/// Index of a point of `points` farthest along `dir` (linear scan).
pub(crate) fn scan(points: &[Point3<f64>], dir: &Vector3<f64>) -> usize {
    let mut best = 0;
    let mut best_dot = f64::NEG_INFINITY;
    for (i, p) in points.iter().enumerate() {
        let d = p.coords.dot(dir);
        if d > best_dot {
            best_dot = d;
            best = i;
        }
    }
    best
}

impl SupportMap for Hull {
    #[inline]
    fn local_support_point(&self, dir: &Vector3<f64>) -> Point3<f64> {
        self.points[self.support_index(dir)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points of a noisy ellipsoid (many coplanar-free vertices) and of a
    /// cube with points on its faces and edges (ties and flat faces).
    fn clouds() -> Vec<Vec<Point3<f64>>> {
        let mut rand = crate::test_support::uniform(0x2545_f491_4f6c_dd1d);
        let mut ellipsoid = Vec::new();
        for _ in 0..400 {
            let v = Vector3::new(rand() - 0.5, rand() - 0.5, rand() - 0.5).normalize();
            ellipsoid.push(Point3::new(0.3 * v.x, 0.1 * v.y, 0.05 * v.z));
        }
        let mut cube = Vec::new();
        for i in 0..5 {
            for j in 0..5 {
                for k in 0..5 {
                    cube.push(Point3::new(i as f64, j as f64, k as f64) * 0.25);
                }
            }
        }
        vec![ellipsoid, cube]
    }

    #[test]
    fn cube_map_cells_hold_their_centre_directions() {
        for (k, d) in cube_map_directions().iter().enumerate() {
            assert_eq!(cube_map_cell(d), k, "{d:?}");
            assert_eq!(cube_map_cell(&(d * 3.5)), k, "{d:?}");
        }
        assert!(
            cube_map_cell(&Vector3::new(f64::NAN, 0.0, 0.0)) < 6 * CUBE_MAP_CELLS * CUBE_MAP_CELLS
        );
    }

    #[test]
    fn hill_climb_matches_the_scan() {
        let mut rand = {
            let mut uniform = crate::test_support::uniform(0x9e37_79b9_7f4a_7c15);
            move || uniform() * 2.0 - 1.0
        };
        for cloud in clouds() {
            let hull = Hull::new(&cloud).unwrap();
            for k in 0..5000 {
                let dir = if k < 6 * CUBE_MAP_CELLS * CUBE_MAP_CELLS {
                    cube_map_directions()[k]
                } else if k < 400 {
                    // Axes, zero and non-finite directions: any vertex is
                    // an answer to zero; none panics.
                    let mut d = Vector3::zeros();
                    d[k % 3] = if k % 2 == 0 { 1.0 } else { -1.0 };
                    if k % 7 == 0 {
                        d = Vector3::zeros();
                    }
                    d
                } else {
                    Vector3::new(rand(), rand(), rand())
                };
                let climbed = hull.points()[hull.support_index(&dir)].coords.dot(&dir);
                let scanned = hull.points()[scan(hull.points(), &dir)].coords.dot(&dir);
                assert_eq!(climbed, scanned, "direction {dir:?}");
            }
        }
    }

    /// `g(u) = h_A(u) + h_B(−u)` by scans over every vertex (B placed by
    /// `rotation`, `translation` in A's frame).
    fn g_by_scans(a: &Hull, b: &Hull, r: &Matrix3<f64>, t: &Vector3<f64>, u: &Vector3<f64>) -> f64 {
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

    /// The depth over every separating axis, unpruned: both hulls' face
    /// normals and the crossing of every pair of edge arcs that cross (A's
    /// arc between its faces' normals, B's between its negated ones), each
    /// value by scans.
    fn brute_force_depth(a: &Hull, b: &Hull, r: &Matrix3<f64>, t: &Vector3<f64>) -> f64 {
        let (fa, fb) = (a.facets().unwrap(), b.facets().unwrap());
        let g = |u: &Vector3<f64>| g_by_scans(a, b, r, t, u);
        let mut best = f64::INFINITY;
        for n in fa.normals() {
            best = best.min(g(n));
        }
        let nb: Vec<Vector3<f64>> = fb.normals().iter().map(|m| -(r * m)).collect();
        for n in &nb {
            best = best.min(g(n));
        }
        for ea in fa.edges() {
            let (a1, a2) = (
                fa.normals()[ea.faces[0] as usize],
                fa.normals()[ea.faces[1] as usize],
            );
            let pa = a1.cross(&a2);
            for eb in fb.edges() {
                let (c1, c2) = (nb[eb.faces[0] as usize], nb[eb.faces[1] as usize]);
                let pc = c1.cross(&c2);
                if c1.dot(&pa) * c2.dot(&pa) < 0.0
                    && a1.dot(&pc) * a2.dot(&pc) < 0.0
                    && (a1 + a2).dot(&(c1 + c2)) > 0.0
                {
                    let mut u = pa.cross(&pc).normalize();
                    if u.dot(&(a1 + a2)) < 0.0 {
                        u = -u;
                    }
                    best = best.min(g(&u));
                }
            }
        }
        best
    }

    /// Two of the Panda's hulls overlapping at random relative poses: the
    /// pruned depth equals the unpruned separating-axis depth to 1e-12 m,
    /// its axis gives that value by scans, and its witnesses lie one depth
    /// apart along it, on the two hulls' surfaces (support values).
    #[test]
    fn hull_pair_depth_matches_every_axis() {
        let model = crate::model::Model::panda();
        let hulls: Vec<Hull> = model
            .meshes
            .iter()
            .map(|m| {
                let p: Vec<Point3<f64>> = m.vertices.iter().map(|v| Point3::from(*v)).collect();
                Hull::new(&p).unwrap()
            })
            .collect();
        let mut rand = {
            let mut uniform = crate::test_support::uniform(0x5851_f42d_4c95_7f2d);
            move || uniform() * 2.0 - 1.0
        };
        let mut scratch = HullPairScratch::default();
        let (mut compared, mut worst, mut deepest) = (0, 0.0f64, 0.0f64);
        for k in 0..400 {
            let a = &hulls[k % hulls.len()];
            let b = &hulls[(k / hulls.len() + 2 * k + 1) % hulls.len()];
            let q = nalgebra::UnitQuaternion::from_scaled_axis(
                Vector3::new(rand(), rand(), rand()) * 3.0,
            );
            let r = q.to_rotation_matrix().into_inner();
            // Offsets up to the hulls' size: shallow to deep overlaps.
            let t = Vector3::new(rand(), rand(), rand()) * 0.15;
            let reference = brute_force_depth(a, b, &r, &t);
            if reference <= 1e-6 {
                continue; // apart or touching
            }
            let o = hull_penetration(a, b, &r, &t, &mut scratch).expect("a depth");
            let err = (o.depth - reference).abs();
            assert!(
                err < 1e-12,
                "case {k}: {} vs every axis {reference}",
                o.depth
            );
            assert!((o.u.norm() - 1.0).abs() < 1e-12);
            assert!(
                (g_by_scans(a, b, &r, &t, &o.u) - o.depth).abs() < 1e-12,
                "case {k}"
            );
            assert!((o.on_a - o.on_b - o.u * o.depth).norm() < 1e-12, "case {k}");
            // on_a on A's supporting plane along u, on_b on B's along −u.
            let h_a = a
                .points()
                .iter()
                .map(|p| p.coords.dot(&o.u))
                .fold(f64::NEG_INFINITY, f64::max);
            assert!((o.on_a.coords.dot(&o.u) - h_a).abs() < 1e-12, "case {k}");
            worst = worst.max(err);
            deepest = deepest.max(reference);
            compared += 1;
        }
        assert!(compared > 150, "{compared} overlapping cases");
        eprintln!("hull pair depth: {compared} overlaps (deepest {deepest:.3} m), worst difference {worst:.2e} m");
    }
}
