//! The workspace prism of SPEC §4 and its lattice of grid nodes.

use crate::error::{check_finite, check_positive, Error, Result};
use nalgebra::Vector3;

/// Which lattice neighbours a node attempts to reach.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Neighbourhood {
    /// One increment along one axis.
    Six,
    /// Every node of the surrounding 3×3×3 block.
    TwentySix,
}

impl Neighbourhood {
    /// The offsets, in the order that breaks ties: the six axis directions
    /// `+x, −x, +y, −y, +z, −z` first, then (26-neighbourhood) the twelve
    /// edge diagonals and the eight corners, each group ordered by
    /// `(dx, dy, dz)` with `+1` before `−1` before `0`.
    pub fn offsets(self) -> Vec<[i32; 3]> {
        let mut out = vec![
            [1, 0, 0],
            [-1, 0, 0],
            [0, 1, 0],
            [0, -1, 0],
            [0, 0, 1],
            [0, 0, -1],
        ];
        if self == Neighbourhood::TwentySix {
            let order = [1, -1, 0];
            for nonzero in [2, 3] {
                for dx in order {
                    for dy in order {
                        for dz in order {
                            let d = [dx, dy, dz];
                            if d.iter().filter(|v| **v != 0).count() == nonzero {
                                out.push(d);
                            }
                        }
                    }
                }
            }
        }
        out
    }

    /// From the scenario value 6 or 26.
    pub fn from_count(count: u32) -> Result<Self> {
        match count {
            6 => Ok(Neighbourhood::Six),
            26 => Ok(Neighbourhood::TwentySix),
            _ => Err(Error::invalid(
                "task.neighbourhood",
                format!("must be 6 or 26, got {count}"),
            )),
        }
    }
}

/// The axis-aligned prism between the tracked point at the start and at the
/// goal, divided into `N_x × N_y × N_z` cells. Node `(i, j, k)` has number
/// `i + (N_x + 1)(j + (N_y + 1) k)`; the start is `(0, 0, 0)`, the goal
/// `(N_x, N_y, N_z)`. Increments are signed.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// The tracked point at the start (node 0).
    pub origin: Vector3<f64>,
    /// Signed increments `(x_f − x_i)/N_x, …` (0 on an axis of zero extent).
    pub increments: Vector3<f64>,
    /// `N_x, N_y, N_z`.
    pub cells: [usize; 3],
    /// The neighbourhood.
    pub neighbourhood: Neighbourhood,
}

impl Grid {
    /// The grid between `start` and `goal` points. Each axis needs cells > 0,
    /// except an axis of zero extent, which needs 0 cells.
    pub fn new(
        start: Vector3<f64>,
        goal: Vector3<f64>,
        cells: [usize; 3],
        neighbourhood: Neighbourhood,
    ) -> Result<Grid> {
        check_finite("grid start point", start.as_slice())?;
        check_finite("grid goal point", goal.as_slice())?;
        let mut increments = Vector3::zeros();
        for axis in 0..3 {
            let extent = goal[axis] - start[axis];
            let name = ["x", "y", "z"][axis];
            if extent.abs() < 1e-12 {
                if cells[axis] > 0 {
                    return Err(Error::invalid(
                        format!("task.cells[{axis}]"),
                        format!(
                            "the prism has zero extent along {name}: cells must be 0, got {}",
                            cells[axis]
                        ),
                    ));
                }
            } else if cells[axis] == 0 {
                return Err(Error::invalid(
                    format!("task.cells[{axis}]"),
                    format!("must be > 0 (the prism spans {extent:.4} m along {name})"),
                ));
            } else {
                increments[axis] = extent / cells[axis] as f64;
            }
        }
        Ok(Grid {
            origin: start,
            increments,
            cells,
            neighbourhood,
        })
    }

    /// Number of nodes per axis.
    pub fn nodes_per_axis(&self) -> [usize; 3] {
        [self.cells[0] + 1, self.cells[1] + 1, self.cells[2] + 1]
    }

    /// Total number of nodes.
    pub fn node_count(&self) -> usize {
        self.nodes_per_axis().iter().product()
    }

    /// The number of node `(i, j, k)`.
    pub fn number(&self, ijk: [usize; 3]) -> usize {
        let [nx, ny, _] = self.nodes_per_axis();
        ijk[0] + nx * (ijk[1] + ny * ijk[2])
    }

    /// The indices `(i, j, k)` of node `number`.
    pub fn indices(&self, number: usize) -> [usize; 3] {
        let [nx, ny, _] = self.nodes_per_axis();
        [number % nx, (number / nx) % ny, number / (nx * ny)]
    }

    /// The goal node's number.
    pub fn goal(&self) -> usize {
        self.number(self.cells)
    }

    /// The workspace point of node `number`.
    pub fn point(&self, number: usize) -> Vector3<f64> {
        let ijk = self.indices(number);
        self.origin
            + self.increments.component_mul(&Vector3::new(
                ijk[0] as f64,
                ijk[1] as f64,
                ijk[2] as f64,
            ))
    }

    /// The neighbour of `number` along `offset`, if inside the lattice.
    pub fn neighbour(&self, number: usize, offset: [i32; 3]) -> Option<usize> {
        let ijk = self.indices(number);
        let mut out = [0usize; 3];
        for a in 0..3 {
            let v = ijk[a] as i64 + offset[a] as i64;
            if v < 0 || v > self.cells[a] as i64 {
                return None;
            }
            out[a] = v as usize;
        }
        Some(self.number(out))
    }

    /// The largest step between neighbours as SPEC §6 measures it: the
    /// largest increment, times √3 for the 26-neighbourhood.
    pub fn largest_step(&self) -> f64 {
        let inc = self.increments.abs().max();
        match self.neighbourhood {
            Neighbourhood::Six => inc,
            Neighbourhood::TwentySix => inc * 3f64.sqrt(),
        }
    }

    /// Checks SPEC §6's rule: `r_min/2` must exceed the largest step, or every
    /// step breaks condition 2 at the tracked point.
    pub fn check_r_min(&self, r_min: f64) -> Result<()> {
        check_positive("task.r_min", r_min)?;
        let step = self.largest_step();
        if r_min / 2.0 <= step {
            return Err(Error::invalid(
                "task.r_min",
                format!(
                    "r_min/2 = {:.4} m is not above the largest grid step {step:.4} m: every step would \
                     move the tracked point further than condition 2 allows (use r_min > {:.4} or more cells)",
                    r_min / 2.0,
                    2.0 * step
                ),
            ));
        }
        Ok(())
    }
}
