//! GJK (Gilbert–Johnson–Keerthi) distance between two convex solids given by
//! their support points, allocation-free, with the second solid's frame as
//! a rotation matrix (one matrix–vector product per support call, not two
//! quaternion rotations) and the closest point of each simplex found by the
//! Voronoi-region tests of Ericson (*Real-Time Collision Detection*, §5.1)
//! instead of parry's general projections.
//!
//! The iteration is the classic one: `v` is the point of the current simplex
//! (vertices in the Minkowski difference `A − B`) nearest the origin; the
//! support point `w` of `A − B` along `−v` either proves `v` optimal
//! (`|v|² − v·w ≤ ε |v|²`: no point of `A − B` is nearer the origin than
//! `v·w/|v|`) or joins the simplex, which keeps only the vertices of the
//! feature that holds `v`. On polytopes the support points are vertices, so
//! the iteration ends on the exact closest features (finitely many
//! simplices, the distance strictly falls) and the relative tolerance
//! `ε = 1e-12` only guards rounding; a support point already in the simplex,
//! a distance that stops falling, or 64 iterations end it too, with the last
//! (exact) simplex's closest points. When the origin lies in a tetrahedron
//! of the simplex, or on it, the solids overlap: the caller then finds the
//! depth (separating axes or EPA) from the simplex.

use nalgebra::{Matrix3, Point3, Vector3};
use parry3d_f64::shape::SupportMap;

/// Relative tolerance of the optimality test `|v|² − v·w ≤ ε |v|²`.
const RELATIVE: f64 = 1e-12;
/// `|v|²` at or below this (m²) counts as the origin on the simplex
/// (touching or overlapping solids).
const TOUCHING_SQUARED: f64 = 1e-28;
/// Iteration cap (a polytope pair needs far fewer; reached only by rounding
/// cycles, which end with the best simplex so far).
const MAX_ITERATIONS: usize = 64;

/// One vertex of the simplex: `w = a − b` with `a` on the first solid
/// (its frame) and `b` on the second (`b_local` in its own frame, `b` in the
/// first's).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SimplexVertex {
    pub w: Vector3<f64>,
    pub a: Point3<f64>,
    pub b_local: Point3<f64>,
    pub b: Point3<f64>,
}

/// The second solid's frame in the first's: `x₁ = rotation · x₂ + translation`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Frame {
    pub rotation: Matrix3<f64>,
    pub translation: Vector3<f64>,
}

/// Up to four affinely independent vertices.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Simplex {
    pub vertices: [SimplexVertex; 4],
    pub count: usize,
}

/// GJK's answer, in the first solid's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Distance {
    /// Apart: the closest points (`on_b − on_a = dist · normal`, `normal`
    /// unit from the first solid towards the second).
    Apart {
        dist: f64,
        on_a: Point3<f64>,
        on_b: Point3<f64>,
        normal: Vector3<f64>,
    },
    /// The origin is in (or on) the simplex: the solids overlap or touch.
    Overlap,
}

/// The closest point to the origin of a simplex, as barycentric weights of
/// the vertices it keeps (the others are dropped).
struct Closest {
    point: Vector3<f64>,
    weights: [f64; 4],
}

impl Simplex {
    /// An empty simplex.
    pub(crate) fn new() -> Simplex {
        let v = SimplexVertex {
            w: Vector3::zeros(),
            a: Point3::origin(),
            b_local: Point3::origin(),
            b: Point3::origin(),
        };
        Simplex {
            vertices: [v; 4],
            count: 0,
        }
    }

    /// Adds `v` when it keeps the vertices affinely independent (a
    /// degenerate vertex is left out: GJK finds its own).
    pub(crate) fn push_independent(&mut self, v: SimplexVertex) -> bool {
        let n = self.count;
        let ok = match n {
            0 => true,
            1 => (v.w - self.vertices[0].w).norm_squared() > 1e-24,
            2 => {
                let (a, b) = (self.vertices[0].w, self.vertices[1].w);
                (b - a).cross(&(v.w - a)).norm_squared() > 1e-30 * (b - a).norm_squared().max(1e-12)
            }
            3 => {
                let (a, b, c) = (self.vertices[0].w, self.vertices[1].w, self.vertices[2].w);
                let n = (b - a).cross(&(c - a));
                let det = n.dot(&(v.w - a));
                det * det > 1e-30 * n.norm_squared().max(1e-24)
            }
            _ => false,
        };
        if ok {
            self.vertices[n] = v;
            self.count += 1;
        }
        ok
    }

    /// The closest point of the simplex to the origin; keeps only the
    /// vertices of its feature. `None` when the origin is inside the
    /// tetrahedron.
    fn reduce(&mut self) -> Option<Closest> {
        let c = match self.count {
            1 => Closest {
                point: self.vertices[0].w,
                weights: [1.0, 0.0, 0.0, 0.0],
            },
            2 => self.segment(0, 1),
            3 => self.triangle(0, 1, 2),
            _ => return self.tetrahedron(),
        };
        self.keep(&c);
        Some(c)
    }

    /// Drops the vertices of zero weight (weights follow the vertices).
    fn keep(&mut self, c: &Closest) {
        let mut kept = 0;
        for i in 0..self.count {
            if c.weights[i] > 0.0 {
                self.vertices[kept] = self.vertices[i];
                kept += 1;
            }
        }
        // Weights sum to 1, so one is positive; never leave it empty.
        self.count = kept.max(1);
    }

    /// Closest point of segment `i–j` (weights in slots `i`, `j`).
    fn segment(&self, i: usize, j: usize) -> Closest {
        let (a, b) = (self.vertices[i].w, self.vertices[j].w);
        let ab = b - a;
        let len2 = ab.norm_squared();
        let t = if len2 > 0.0 {
            (-a.dot(&ab) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let mut weights = [0.0; 4];
        if t <= 0.0 {
            weights[i] = 1.0;
            return Closest { point: a, weights };
        }
        if t >= 1.0 {
            weights[j] = 1.0;
            return Closest { point: b, weights };
        }
        weights[i] = 1.0 - t;
        weights[j] = t;
        Closest {
            point: a + ab * t,
            weights,
        }
    }

    /// Closest point of triangle `i, j, k` (Ericson's Voronoi regions).
    fn triangle(&self, i: usize, j: usize, k: usize) -> Closest {
        let (a, b, c) = (self.vertices[i].w, self.vertices[j].w, self.vertices[k].w);
        let (ab, ac) = (b - a, c - a);
        let mut weights = [0.0; 4];
        let d1 = -ab.dot(&a);
        let d2 = -ac.dot(&a);
        if d1 <= 0.0 && d2 <= 0.0 {
            weights[i] = 1.0;
            return Closest { point: a, weights };
        }
        let d3 = -ab.dot(&b);
        let d4 = -ac.dot(&b);
        if d3 >= 0.0 && d4 <= d3 {
            weights[j] = 1.0;
            return Closest { point: b, weights };
        }
        let vc = d1 * d4 - d3 * d2;
        if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
            let t = d1 / (d1 - d3);
            weights[i] = 1.0 - t;
            weights[j] = t;
            return Closest {
                point: a + ab * t,
                weights,
            };
        }
        let d5 = -ab.dot(&c);
        let d6 = -ac.dot(&c);
        if d6 >= 0.0 && d5 <= d6 {
            weights[k] = 1.0;
            return Closest { point: c, weights };
        }
        let vb = d5 * d2 - d1 * d6;
        if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
            let t = d2 / (d2 - d6);
            weights[i] = 1.0 - t;
            weights[k] = t;
            return Closest {
                point: a + ac * t,
                weights,
            };
        }
        let va = d3 * d6 - d5 * d4;
        if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
            let t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
            weights[j] = 1.0 - t;
            weights[k] = t;
            return Closest {
                point: b + (c - b) * t,
                weights,
            };
        }
        let sum = va + vb + vc;
        if sum.is_nan() || sum <= 0.0 {
            // A degenerate triangle: its best edge.
            return [self.segment(i, j), self.segment(i, k), self.segment(j, k)]
                .into_iter()
                .min_by(|x, y| x.point.norm_squared().total_cmp(&y.point.norm_squared()))
                .expect("three edges");
        }
        let (v, w) = (vb / sum, vc / sum);
        weights[i] = 1.0 - v - w;
        weights[j] = v;
        weights[k] = w;
        Closest {
            point: a + ab * v + ac * w,
            weights,
        }
    }

    /// Closest point of the tetrahedron, or `None` with the origin inside:
    /// the nearest of the faces the origin is outside of (Ericson §5.1.6).
    fn tetrahedron(&mut self) -> Option<Closest> {
        const FACES: [[usize; 4]; 4] = [[0, 1, 2, 3], [0, 1, 3, 2], [0, 2, 3, 1], [1, 2, 3, 0]];
        let w = |i: usize| self.vertices[i].w;
        let mut best: Option<Closest> = None;
        for [i, j, k, opposite] in FACES {
            let n = (w(j) - w(i)).cross(&(w(k) - w(i)));
            let origin_side = -n.dot(&w(i));
            let opposite_side = n.dot(&(w(opposite) - w(i)));
            // Outside this face (or a flat tetrahedron): a candidate.
            if origin_side * opposite_side < 0.0 || opposite_side == 0.0 {
                let c = self.triangle(i, j, k);
                if best
                    .as_ref()
                    .is_none_or(|b| c.point.norm_squared() < b.point.norm_squared())
                {
                    best = Some(c);
                }
            }
        }
        let c = best?;
        self.keep(&c);
        Some(c)
    }
}

/// The support vertex of `A − B` along `dir` (first frame).
#[inline]
pub(crate) fn support<G1, G2>(g1: &G1, g2: &G2, frame: &Frame, dir: &Vector3<f64>) -> SimplexVertex
where
    G1: SupportMap + ?Sized,
    G2: SupportMap + ?Sized,
{
    let a = g1.local_support_point(dir);
    let b_local = g2.local_support_point(&-frame.rotation.tr_mul(dir));
    let b = Point3::from(frame.rotation * b_local.coords + frame.translation);
    SimplexVertex {
        w: a - b,
        a,
        b_local,
        b,
    }
}

/// A vertex of `A − B` from a point of each solid (the second in its own
/// frame), e.g. a previous query's simplex at the new pose.
pub(crate) fn vertex(frame: &Frame, a: Point3<f64>, b_local: Point3<f64>) -> SimplexVertex {
    let b = Point3::from(frame.rotation * b_local.coords + frame.translation);
    SimplexVertex {
        w: a - b,
        a,
        b_local,
        b,
    }
}

/// GJK from `simplex` (empty: from the support along the line of the
/// frames' origins), leaving in it the final simplex (the overlap's, or the
/// closest features').
pub(crate) fn distance<G1, G2>(g1: &G1, g2: &G2, frame: &Frame, simplex: &mut Simplex) -> Distance
where
    G1: SupportMap + ?Sized,
    G2: SupportMap + ?Sized,
{
    if simplex.count == 0 {
        let t = frame.translation;
        let dir = if t.norm_squared() > 1e-30 {
            t
        } else {
            Vector3::x()
        };
        simplex.push_independent(support(g1, g2, frame, &dir));
    }
    let Some(mut closest) = simplex.reduce() else {
        return Distance::Overlap;
    };
    let mut best = closest.point.norm_squared();
    for _ in 0..MAX_ITERATIONS {
        if best <= TOUCHING_SQUARED {
            return Distance::Overlap;
        }
        let v = closest.point;
        let w = support(g1, g2, frame, &-v);
        // No point of A − B is nearer the origin than v·w/|v|.
        if best - v.dot(&w.w) <= RELATIVE * best {
            break;
        }
        let before = *simplex;
        if !simplex.push_independent(w) {
            break; // a vertex already spanned: v is as good as it gets
        }
        match simplex.reduce() {
            None => return Distance::Overlap,
            Some(c) => {
                let d = c.point.norm_squared();
                if d >= best {
                    // No progress (rounding): keep the previous simplex.
                    *simplex = before;
                    break;
                }
                best = d;
                closest = c;
            }
        }
    }
    apart(simplex, &closest)
}

/// The closest points of the simplex's feature holding `closest` (its
/// weights follow the reduced vertices).
fn apart(simplex: &Simplex, closest: &Closest) -> Distance {
    let mut on_a = Vector3::zeros();
    let mut on_b = Vector3::zeros();
    // Weights of the kept vertices, in order (`keep` packed them).
    let weights = packed(closest);
    for (v, &l) in simplex.vertices[..simplex.count].iter().zip(&weights) {
        on_a += v.a.coords * l;
        on_b += v.b.coords * l;
    }
    let dist = closest.point.norm();
    Distance::Apart {
        dist,
        on_a: Point3::from(on_a),
        on_b: Point3::from(on_b),
        normal: -closest.point / dist,
    }
}

/// The non-zero weights of `closest`, in vertex order (as [`Simplex::keep`]
/// packs the vertices).
fn packed(closest: &Closest) -> [f64; 4] {
    let mut out = [0.0; 4];
    let mut k = 0;
    for &l in &closest.weights {
        if l > 0.0 {
            out[k] = l;
            k += 1;
        }
    }
    if k == 0 {
        out[0] = 1.0;
    }
    out
}
