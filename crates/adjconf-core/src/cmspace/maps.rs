//! CM images of Cartesian obstacles, one map per parity (seed figs. 5–6).
//!
//! A CM point belongs to the image of parity `p` when the configuration of
//! that parity with this CM collides. The maps store the arm's signed
//! clearance on a grid over the annulus' bounding square, so that the image
//! is the set `clearance < 0` and plots can draw its outline.

use super::space::{Boundary, CmSpace, Parity};
use crate::collision::Polygon;

/// Clearance fields of both parities on a square grid.
#[derive(Debug, Clone, PartialEq)]
pub struct CmMaps {
    /// Grid abscissae (m), increasing.
    pub x: Vec<f64>,
    /// Grid ordinates (m), increasing.
    pub y: Vec<f64>,
    /// Signed clearance per parity (`[elbow-up, elbow-down]`), row-major
    /// `y × x` (index `iy·nx + ix`); NaN outside the annulus.
    pub clearance: [Vec<f64>; 2],
}

impl CmMaps {
    /// The maps of `obstacles` on a `resolution × resolution` grid over
    /// `[−R, R]²`, `R` the outer radius.
    pub fn build(space: &CmSpace, obstacles: &[Polygon], resolution: usize) -> CmMaps {
        let n = resolution.max(2);
        let r = space.outer_radius();
        let axis: Vec<f64> = (0..n)
            .map(|i| -r + 2.0 * r * i as f64 / (n - 1) as f64)
            .collect();
        let mut clearance = [vec![f64::NAN; n * n], vec![f64::NAN; n * n]];
        for (iy, &y) in axis.iter().enumerate() {
            for (ix, &x) in axis.iter().enumerate() {
                if !space.contains([x, y]) {
                    continue;
                }
                for p in Parity::BOTH {
                    let q = space.inverse_clamped([x, y], p);
                    clearance[p.index()][iy * n + ix] = space.clearance(obstacles, q);
                }
            }
        }
        CmMaps {
            x: axis.clone(),
            y: axis,
            clearance,
        }
    }

    /// Whether the grid node `(ix, iy)` lies in the image of `parity`.
    pub fn collides(&self, parity: Parity, ix: usize, iy: usize) -> bool {
        self.clearance[parity.index()][iy * self.x.len() + ix] < 0.0
    }

    /// Area (m²) of the image of `parity`, counted on the grid.
    pub fn image_area(&self, parity: Parity) -> f64 {
        let h = self.x[1] - self.x[0];
        let cells = self.clearance[parity.index()]
            .iter()
            .filter(|c| **c < 0.0)
            .count();
        cells as f64 * h * h
    }
}

/// The arm's clearance on a boundary circle at `n` equally spaced polar
/// angles starting at −π: `(angle, clearance)`. On a boundary both parities
/// share one configuration.
pub fn boundary_clearance(
    space: &CmSpace,
    obstacles: &[Polygon],
    boundary: Boundary,
    n: usize,
) -> Vec<(f64, f64)> {
    let r = space.radius(boundary);
    (0..n)
        .map(|i| {
            let phi = -std::f64::consts::PI + 2.0 * std::f64::consts::PI * i as f64 / n as f64;
            let q = space.inverse_clamped([r * phi.cos(), r * phi.sin()], Parity::ElbowUp);
            (phi, space.clearance(obstacles, q))
        })
        .collect()
}
