//! The penetration depth of a box (or a segment, or a point) overlapping a
//! convex polytope (a mesh hull or another box), exact, by the separating
//! axes of their Minkowski difference.
//!
//! For overlapping convex solids `A` and `B` the penetration depth is
//! `δ = min_{|u|=1} g(u)` with `g(u) = h_A(u) + h_B(−u)` the support
//! function of `A − B` (`h_X(u) = max_{x∈X} u·x`), and on polytopes the
//! minimum is attained at a facet normal of `A − B`. Those are the face
//! normals of `A`, the face normals of `B` and, for an edge of `A` and an
//! edge of `B` whose arcs on the two Gauss maps cross, the normal at the
//! crossing. Every candidate is a unit vector, so `g` there is at least `δ`,
//! and the facet normals are among them: the smallest candidate value is
//! `δ` exactly (what EPA approximates by iterations, at several times the
//! cost on a hull of 300 faces).
//!
//! The box's side is cheap in closed form: with centre `c`, unit axes `R_i`
//! and half-extents `h_i`, `h_B(−u) = −u·c + Σ h_i |u·R_i|`. Its edges run
//! along the axes, and the arcs of the four edges along `R_i` make up the
//! great circle orthogonal to `R_i`: an edge of `A` between faces of normals
//! `n₁`, `n₂` crosses it exactly when `(n₁·R_i)(n₂·R_i) < 0`, at
//! `u ∝ |n₁·R_i| n₂ + |n₂·R_i| n₁`, where `h_A(u)` is `u` dotted with any
//! point of the edge. So the candidates cost one pass over `A`'s faces (four
//! dot products each) and one over its edges (sign tests), plus the six box
//! faces (a support of `A` each). A segment is a box with one non-zero
//! half-extent (edges along that axis only), a point a box with none.

use nalgebra::{Matrix3, Point3, Vector3};

/// An edge of a polytope for the crossing test: its two faces and its ends
/// (in the polytope's frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FacetEdge {
    faces: [u32; 2],
    ends: [Point3<f64>; 2],
    /// The cosine between the two faces' normals.
    cosine: f64,
}

/// A convex polytope's faces and edges (own frame): unit outward normals
/// (also by component, for the pass over every face), offsets `h(n)`, the
/// edges between faces and each face's edges.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Facets {
    normals: Vec<Vector3<f64>>,
    nx: Vec<f64>,
    ny: Vec<f64>,
    nz: Vec<f64>,
    offsets: Vec<f64>,
    edges: Vec<FacetEdge>,
    /// Face `f`'s edges: `face_edges[first[f]..first[f + 1]]`.
    first: Vec<u32>,
    face_edges: Vec<u32>,
    /// The largest distance of a vertex from the vertices' centroid.
    radius: f64,
}

/// Borrowed [`Facets`] (a box's live on the stack).
#[derive(Clone, Copy)]
pub(crate) struct FacetsRef<'a> {
    normals: &'a [Vector3<f64>],
    nx: &'a [f64],
    ny: &'a [f64],
    nz: &'a [f64],
    offsets: &'a [f64],
    edges: &'a [FacetEdge],
    first: &'a [u32],
    face_edges: &'a [u32],
}

/// Each face's edges in compressed rows.
fn edges_of_faces(faces: usize, edges: &[FacetEdge]) -> (Vec<u32>, Vec<u32>) {
    let mut lists = vec![Vec::new(); faces];
    for (e, edge) in edges.iter().enumerate() {
        for &f in &edge.faces {
            lists[f as usize].push(e as u32);
        }
    }
    let mut first = Vec::with_capacity(faces + 1);
    let mut list = Vec::new();
    for l in lists {
        first.push(list.len() as u32);
        list.extend(l);
    }
    first.push(list.len() as u32);
    (first, list)
}

impl Facets {
    /// The faces and edges of the convex hull `triangles` of `points`
    /// (outward normals). `None` when a triangle is degenerate (no normal)
    /// or an edge does not have exactly two triangles: the caller then has
    /// no exact depth by facets and keeps EPA.
    pub(crate) fn of_hull(points: &[Point3<f64>], triangles: &[[u32; 3]]) -> Option<Facets> {
        if points.is_empty() {
            return None;
        }
        let centroid = points.iter().map(|p| p.coords).sum::<Vector3<f64>>() / points.len() as f64;
        let mut normals = Vec::with_capacity(triangles.len());
        let mut offsets = Vec::with_capacity(triangles.len());
        for t in triangles {
            let [a, b, c] = t.map(|i| points.get(i as usize).copied());
            let (a, b, c) = (a?, b?, c?);
            let n = (b - a).cross(&(c - a));
            let len = n.norm();
            let scale = (b - a).norm().max((c - a).norm()).powi(2);
            if len.is_nan() || len <= 1e-14 * scale {
                return None;
            }
            let mut n = n / len;
            if n.dot(&(centroid - a.coords)) > 0.0 {
                n = -n;
            }
            // The support value itself (not the plane through the
            // triangle): an exact h_A(n) even where rounding left the
            // hull a hair non-convex.
            let offset = points
                .iter()
                .map(|p| p.coords.dot(&n))
                .fold(f64::NEG_INFINITY, f64::max);
            normals.push(n);
            offsets.push(offset);
        }
        // Each undirected edge with the triangles on its two sides.
        let mut sides: std::collections::HashMap<(u32, u32), Vec<u32>> =
            std::collections::HashMap::new();
        for (f, t) in triangles.iter().enumerate() {
            for k in 0..3 {
                let (i, j) = (t[k], t[(k + 1) % 3]);
                sides
                    .entry((i.min(j), i.max(j)))
                    .or_default()
                    .push(f as u32);
            }
        }
        let mut edges = Vec::with_capacity(sides.len());
        let mut keys: Vec<_> = sides.into_iter().collect();
        keys.sort_unstable();
        for ((i, j), faces) in keys {
            if faces.len() != 2 {
                return None;
            }
            edges.push(FacetEdge {
                faces: [faces[0], faces[1]],
                ends: [points[i as usize], points[j as usize]],
                cosine: normals[faces[0] as usize].dot(&normals[faces[1] as usize]),
            });
        }
        let (first, face_edges) = edges_of_faces(normals.len(), &edges);
        let radius = points
            .iter()
            .map(|p| (p.coords - centroid).norm())
            .fold(0.0, f64::max);
        Some(Facets {
            radius,
            nx: normals.iter().map(|n| n.x).collect(),
            ny: normals.iter().map(|n| n.y).collect(),
            nz: normals.iter().map(|n| n.z).collect(),
            normals,
            offsets,
            edges,
            first,
            face_edges,
        })
    }

    /// The borrowed view.
    pub(crate) fn view(&self) -> FacetsRef<'_> {
        FacetsRef {
            normals: &self.normals,
            nx: &self.nx,
            ny: &self.ny,
            nz: &self.nz,
            offsets: &self.offsets,
            edges: &self.edges,
            first: &self.first,
            face_edges: &self.face_edges,
        }
    }

    /// The unit outward face normals (tests: reference depths).
    #[cfg(test)]
    pub(crate) fn normals(&self) -> &[Vector3<f64>] {
        &self.normals
    }

    /// Each edge's two faces (tests: reference depths).
    #[cfg(test)]
    pub(crate) fn edge_faces(&self) -> impl Iterator<Item = [u32; 2]> + '_ {
        self.edges.iter().map(|e| e.faces)
    }

    /// The largest distance of a vertex from the vertices' centroid: a
    /// box-like solid much larger than this reaches every face (see
    /// [`box_penetration`]'s pruning), where EPA is the cheaper answer.
    pub(crate) fn radius(&self) -> f64 {
        self.radius
    }
}

/// A box's faces and edges in its own frame: faces `2i` (`+e_i`) and
/// `2i + 1` (`−e_i`), the twelve edges between them.
pub(crate) struct BoxFacets {
    normals: [Vector3<f64>; 6],
    nx: [f64; 6],
    ny: [f64; 6],
    nz: [f64; 6],
    offsets: [f64; 6],
    edges: [FacetEdge; 12],
    first: [u32; 7],
    face_edges: [u32; 24],
}

impl BoxFacets {
    /// The facets of the box `|x_i| ≤ h_i`.
    pub(crate) fn new(h: &Vector3<f64>) -> BoxFacets {
        let mut normals = [Vector3::zeros(); 6];
        let mut offsets = [0.0; 6];
        for i in 0..3 {
            normals[2 * i][i] = 1.0;
            normals[2 * i + 1][i] = -1.0;
            offsets[2 * i] = h[i];
            offsets[2 * i + 1] = h[i];
        }
        let mut edges = [FacetEdge {
            faces: [0, 0],
            ends: [Point3::origin(); 2],
            cosine: 0.0,
        }; 12];
        let mut k = 0;
        let face = |axis: usize, s: f64| (2 * axis + usize::from(s < 0.0)) as u32;
        for i in 0..3 {
            let (j, l) = ((i + 1) % 3, (i + 2) % 3);
            for sj in [1.0, -1.0] {
                for sl in [1.0, -1.0] {
                    let mut p = Vector3::zeros();
                    p[j] = sj * h[j];
                    p[l] = sl * h[l];
                    let mut along = Vector3::zeros();
                    along[i] = h[i];
                    edges[k] = FacetEdge {
                        faces: [face(j, sj), face(l, sl)],
                        ends: [Point3::from(p - along), Point3::from(p + along)],
                        cosine: 0.0,
                    };
                    k += 1;
                }
            }
        }
        // Every face has four edges.
        let mut first = [0u32; 7];
        let mut face_edges = [0u32; 24];
        let mut fill = [0usize; 6];
        for f in 0..6 {
            first[f + 1] = 4 * (f as u32 + 1);
        }
        for (e, edge) in edges.iter().enumerate() {
            for &f in &edge.faces {
                let f = f as usize;
                face_edges[4 * f + fill[f]] = e as u32;
                fill[f] += 1;
            }
        }
        BoxFacets {
            nx: normals.map(|n| n.x),
            ny: normals.map(|n| n.y),
            nz: normals.map(|n| n.z),
            normals,
            offsets,
            edges,
            first,
            face_edges,
        }
    }

    /// The borrowed view.
    pub(crate) fn view(&self) -> FacetsRef<'_> {
        FacetsRef {
            normals: &self.normals,
            nx: &self.nx,
            ny: &self.ny,
            nz: &self.nz,
            offsets: &self.offsets,
            edges: &self.edges,
            first: &self.first,
            face_edges: &self.face_edges,
        }
    }
}

/// A box, a segment or a point as the second solid, in the polytope's
/// frame: centre, unit axes (columns), half-extents (≥ 0; a segment has
/// one non-zero, a point none).
#[derive(Debug, Clone, Copy)]
pub(crate) struct BoxLike {
    pub centre: Vector3<f64>,
    pub axes: Matrix3<f64>,
    pub half: Vector3<f64>,
}

/// The penetration of a [`BoxLike`] `B` into a polytope `A`, in `A`'s
/// frame: `depth = δ` (negative when the candidates prove the solids
/// apart: the caller asked on overlapping ones), `u` the unit direction out
/// of `A` along which `B` leaves (the minimiser), and witnesses `on_a ∈ A`,
/// `on_b ∈ B` with `on_a − on_b = depth · u`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Overlap {
    pub depth: f64,
    pub u: Vector3<f64>,
    pub on_a: Point3<f64>,
    pub on_b: Point3<f64>,
}

/// Buffers of [`box_penetration`], reused between calls: every face's
/// plane distance, and the faces that may be within reach.
#[derive(Debug, Clone, Default)]
pub(crate) struct FacetScratch {
    rho: Vec<f64>,
    near: Vec<u32>,
}

/// Which candidate won.
enum Best {
    Face(usize),
    BoxFace(usize, f64),
    Edge(usize, usize, Vector3<f64>),
}

/// The exact penetration depth of `b` into the polytope `a` (module docs).
/// `support_a` is `A`'s support point along a direction; `scratch` reused
/// buffers.
pub(crate) fn box_penetration(
    a: FacetsRef<'_>,
    support_a: impl Fn(&Vector3<f64>) -> Point3<f64>,
    b: &BoxLike,
    scratch: &mut FacetScratch,
) -> Overlap {
    let FacetScratch { rho, near } = scratch;
    let (c, r, h) = (&b.centre, &b.axes, &b.half);
    let axis = |i: usize| r.column(i).into_owned();
    let (r0, r1, r2) = (axis(0), axis(1), axis(2));
    // Every face's plane distance ρ_f, and the faces that may be within
    // reach: a face's value is at most ρ_f + |h| (|Σ h_i n·R_i| ≤ |h|), so
    // none beyond the smallest ρ so far plus |h| can win.
    let reach = h.norm();
    // One tight pass for the distances (no branch but the minimum's), a
    // second for the faces within reach of the final minimum.
    let faces = a.offsets.len();
    rho.clear();
    rho.extend((0..faces).map(|f| a.offsets[f] - (a.nx[f] * c.x + a.ny[f] * c.y + a.nz[f] * c.z)));
    let (mut nearest, mut rho_min) = (0, f64::INFINITY);
    for (f, &v) in rho.iter().enumerate() {
        if v < rho_min {
            rho_min = v;
            nearest = f;
        }
    }
    near.clear();
    let limit = rho_min + reach;
    near.extend(
        rho.iter()
            .enumerate()
            .filter(|&(_, &v)| v <= limit)
            .map(|(f, _)| f as u32),
    );
    let box_terms =
        |u: &Vector3<f64>| h.x * u.dot(&r0).abs() + h.y * u.dot(&r1).abs() + h.z * u.dot(&r2).abs();
    let mut best = Best::Face(nearest);
    let mut best_value = rho_min + box_terms(&a.normals[nearest]);
    // B's faces: u = ±R_i, g = h_A(u) ∓ R_i·c + h_i ≥ ρ_min + h_i (c
    // inside A: no support of A − c is below ρ_min).
    for i in 0..3 {
        if rho_min >= 0.0 && rho_min + h[i] >= best_value {
            continue;
        }
        for sign in [1.0, -1.0] {
            let u = axis(i) * sign;
            let g = support_a(&u).coords.dot(&u) - u.dot(c) + h[i];
            if g < best_value {
                best_value = g;
                best = Best::BoxFace(i, sign);
            }
        }
    }
    // A's faces within reach, and their edges (each from its face of the
    // smaller ρ, which is within reach whenever the edge may win).
    for &f in near.iter() {
        let f = f as usize;
        if rho[f] > best_value {
            continue;
        }
        let n = &a.normals[f];
        let sf = [n.dot(&r0), n.dot(&r1), n.dot(&r2)];
        let g = rho[f] + h.x * sf[0].abs() + h.y * sf[1].abs() + h.z * sf[2].abs();
        if g < best_value {
            best_value = g;
            best = Best::Face(f);
        }
        for &e in &a.face_edges[a.first[f] as usize..a.first[f + 1] as usize] {
            let edge = &a.edges[e as usize];
            let other = if edge.faces[0] as usize == f {
                edge.faces[1]
            } else {
                edge.faces[0]
            } as usize;
            if rho[other] < rho[f] || (rho[other] == rho[f] && other < f) {
                continue;
            }
            let n_other = &a.normals[other];
            let so = [n_other.dot(&r0), n_other.dot(&r1), n_other.dot(&r2)];
            for i in 0..3 {
                if h[i] == 0.0 || sf[i] * so[i] >= 0.0 {
                    continue;
                }
                // The crossing of the edge's arc with the circle ⊥ R_i,
                // d = |s_f| n_o + |s_o| n (unnormalised), and g(d)·|d| from
                // the faces' own numbers: d·(x − c) = |s_f| ρ_o + |s_o| ρ_f
                // for a point x of the edge (on both planes), d·R_j from
                // the faces' dot products.
                let (wf, wo) = (sf[i].abs(), so[i].abs());
                let len2 = wf * wf + wo * wo + 2.0 * wf * wo * edge.cosine;
                if len2.is_nan() || len2 <= 0.0 {
                    continue;
                }
                let along = |j: usize| (wf * so[j] + wo * sf[j]).abs();
                let scaled = wf * rho[other]
                    + wo * rho[f]
                    + h.x * along(0)
                    + h.y * along(1)
                    + h.z * along(2);
                let len = len2.sqrt();
                let g = scaled / len;
                if g < best_value {
                    best_value = g;
                    best = Best::Edge(e as usize, i, (n_other * wf + n * wo) / len);
                }
            }
        }
    }
    // B's point farthest along −u (the centre of its supporting feature).
    let support_b = |u: &Vector3<f64>| -> Point3<f64> {
        let mut p = *c;
        for i in 0..3 {
            let x = u.dot(&axis(i));
            if x != 0.0 {
                p -= axis(i) * (h[i] * x.signum());
            }
        }
        Point3::from(p)
    };
    let depth = best_value;
    match best {
        Best::Face(f) => {
            let u = a.normals[f];
            let on_b = support_b(&u);
            Overlap {
                depth,
                u,
                on_a: on_b + u * depth,
                on_b,
            }
        }
        Best::BoxFace(i, sign) => {
            let u = axis(i) * sign;
            let on_a = support_a(&u);
            Overlap {
                depth,
                u,
                on_a,
                on_b: on_a - u * depth,
            }
        }
        Best::Edge(e, i, u) => {
            // The edges' closest points: on A's edge, and B's edge along
            // R_i through B's support along −u.
            let edge = &a.edges[e];
            let mid = support_b(&u).coords;
            let half = axis(i) * h[i];
            let c = super::segment_segment(
                &edge.ends[0],
                &edge.ends[1],
                &Point3::from(mid - half),
                &Point3::from(mid + half),
            );
            Overlap {
                depth,
                u,
                on_a: c.robot,
                on_b: c.robot - u * depth,
            }
        }
    }
}

/// The exact penetration of a convex solid `A` (by its support points)
/// into a box `B` when `B`'s faces alone decide it, in `A`'s frame (the
/// [`Overlap`] convention: `u` is the direction out of `A` along which `B`
/// leaves, `on_a − on_b = depth · u`); `None` when neither rule below
/// applies (then the caller needs another method). Both rules use the same
/// six support points of `A`, along `±R_i` (`B`'s axes); docs/collision.md,
/// "A solid under the faces of a large box", has the proofs.
///
/// - **Slab**: along axis `k`, `A` leaves the slab `|R_k·(x − c)| ≤ h_k`
///   by the shorter of the pushes up and down,
///   `d_k = min(R_k·c + h_k + h_A(−R_k), h_A(R_k) − R_k·c + h_k)`, which is
///   the depth of `A` in that infinite slab (their Minkowski difference is a
///   slab along `R_k`). `B` lies in the slab, so `δ ≤ d_k`; and when `A`'s
///   extent along each other axis `j` stays within `B`'s by `d_k`
///   (`h_A(±R_j) ∓ R_j·c + d_k ≤ h_j`), every translation shorter than `d_k`
///   leaves a point of the slab in `A` that is also within `B`'s side
///   planes: `δ ≥ d_k`, so `δ = d_k`. A floor slab under a link.
/// - **Face**: for a face `f` of `B` (normal `n_f`), `p_f` the point of `A`
///   deepest below it (support along `−n_f`) and `d_f = h_B(n_f) − n_f·p_f`
///   (an upper bound of `δ`: the push `d_f·n_f` separates). For the face of
///   the smallest `d_f`, if `p_f` is no nearer any other face plane of `B`
///   (`h_B(n_g) − n_g·p_f ≥ d_f`), the ball of radius `d_f` about `p_f` lies
///   in `B`, so every shorter translation leaves `p_f` inside `B`: `δ = d_f`.
///
/// Six support points of `A` and a few dozen flops: the answer for a large
/// box, where the separating axes of [`box_penetration`] would reach every
/// face and edge of `A`.
pub(crate) fn box_face_penetration(
    support_a: impl Fn(&Vector3<f64>) -> Point3<f64>,
    b: &BoxLike,
) -> Option<Overlap> {
    let (c, h) = (&b.centre, &b.half);
    let axis = |i: usize| b.axes.column(i).into_owned();
    // Per axis i: the points of A farthest along +R_i and −R_i, and A's
    // extent beyond B's centre plane on each side, R_i·(p − c).
    let mut high = [Point3::origin(); 3];
    let mut low = [Point3::origin(); 3];
    let mut above = [0.0; 3]; // max over A of R_i·(x − c)
    let mut below = [0.0; 3]; // max over A of −R_i·(x − c)
    for i in 0..3 {
        let r = axis(i);
        high[i] = support_a(&r);
        low[i] = support_a(&-r);
        let rc = r.dot(c);
        above[i] = r.dot(&high[i].coords) - rc;
        below[i] = rc - r.dot(&low[i].coords);
    }
    let mut best: Option<Overlap> = None;
    let mut consider = |o: Overlap| {
        if o.depth.is_finite() && o.depth > 0.0 && best.is_none_or(|b| o.depth < b.depth) {
            best = Some(o);
        }
    };
    // Face k = (axis i, sign s): normal s·R_i, offset h_B = s·R_i·c + h_i;
    // A's deepest point below it and the push that lifts A out.
    for i in 0..3 {
        let r = axis(i);
        // Up: out through +R_i (A moves along +R_i, B leaves along −R_i).
        let up = h[i] + below[i];
        let down = h[i] + above[i];
        let sides_hold = |d: f64| {
            (0..3)
                .filter(|&j| j != i)
                .all(|j| above[j] + d <= h[j] && below[j] + d <= h[j])
        };
        let (d, u, p) = if up <= down {
            (up, -r, low[i])
        } else {
            (down, r, high[i])
        };
        if sides_hold(d) {
            consider(Overlap {
                depth: d,
                u,
                on_a: p,
                on_b: p - u * d,
            });
        }
        // The face rule for both faces of this axis.
        for (d, u, p) in [(up, -r, low[i]), (down, r, high[i])] {
            // p's distance to every face plane of B: h_j ∓ R_j·(p − c).
            let proven = (0..3).all(|j| {
                let x = axis(j).dot(&(p.coords - c));
                let (to_plus, to_minus) = (h[j] - x, h[j] + x);
                // The face itself is at distance d; every other one no nearer.
                let own = j == i;
                let plus_ok = (own && u == -axis(j)) || to_plus >= d;
                let minus_ok = (own && u == axis(j)) || to_minus >= d;
                plus_ok && minus_ok
            });
            if proven {
                consider(Overlap {
                    depth: d,
                    u,
                    on_a: p,
                    on_b: p - u * d,
                });
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_facets_are_a_box() {
        let h = Vector3::new(0.3, 0.2, 0.1);
        let f = BoxFacets::new(&h);
        for e in &f.edges {
            for &face in &e.faces {
                let n = f.normals[face as usize];
                for p in &e.ends {
                    assert!((p.coords.dot(&n) - f.offsets[face as usize]).abs() < 1e-15);
                }
            }
        }
    }

    #[test]
    fn depth_of_a_box_in_a_box_is_the_least_push() {
        // A unit cube A; B a small axis-aligned box pushed 0.05 into its
        // top face, nearer the top than any other face.
        let fa = BoxFacets::new(&Vector3::new(0.5, 0.5, 0.5));
        let support = |u: &Vector3<f64>| {
            Point3::new(0.5 * u.x.signum(), 0.5 * u.y.signum(), 0.5 * u.z.signum())
        };
        let b = BoxLike {
            centre: Vector3::new(0.1, -0.2, 0.5 + 0.1 - 0.05),
            axes: Matrix3::identity(),
            half: Vector3::new(0.1, 0.1, 0.1),
        };
        let o = box_penetration(fa.view(), support, &b, &mut FacetScratch::default());
        assert!((o.depth - 0.05).abs() < 1e-15, "{o:?}");
        assert!((o.u - Vector3::z()).norm() < 1e-15);
        assert!((o.on_a - o.on_b - o.u * o.depth).norm() < 1e-15);
    }
}
