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

use super::kernel::Facets;
use nalgebra::{Point3, Vector3};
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
        Some(Hull {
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
}
