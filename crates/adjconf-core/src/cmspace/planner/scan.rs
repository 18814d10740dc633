//! The scan of a strategy's plain family: a grid of its free variables,
//! the closed-form peak of every grid point, and the test of the grid
//! points for feasibility in order of increasing peak, so that the first
//! that passes is the grid's optimum (every grid point below it was tested
//! and failed); then finer grids around a start.
//!
//! A boundary strategy scans `(t_C, C's polar angle over the collision-free
//! arcs, signed tangent speed)`; a stay's plain family is one path, so it
//! scans its via point instead. A grid point is feasible when it passes the
//! cheap tests (the annulus and the arm's clearance at the optimisation
//! samples), the sampled constraint rows and the dense re-check on the
//! robot.

use super::check::{dense_check, DenseCheck, SearchReport};
use super::strategy::StrategyProblem;
use super::StrategyKind;
use crate::cmspace::maps::boundary_clearance;
use crate::cmspace::minimax::{self, MinimaxProblem};
use crate::cmspace::path::CmPath;
use crate::cmspace::space::Boundary;
use crate::trajectory::bang_bang::BangBang;
use rayon::prelude::*;
use std::ops::ControlFlow;

/// Grid points tested after the first feasible one while looking for more
/// distinct starts; beyond it the remaining starts are left out.
const EXTRA_CHECKS: usize = 6000;

/// Grid points whose peak exceeds the best feasible one's by this factor
/// are not refined.
const START_PEAK_RATIO: f64 = 1.5;

/// Two starts are distinct when they differ by more than this many grid
/// steps in some variable.
const DISTINCT_STEPS: usize = 2;

/// Finer scans around a start: levels, values per variable and level, and
/// the half width of each level in steps of the level before.
const ZOOM_LEVELS: usize = 2;
const ZOOM_VALUES: usize = 9;
const ZOOM_HALF_WIDTH: f64 = 1.5;

/// Grid of a stay's via point: x-fractions, then values of `y_B` and
/// `v_yB` over their bounds.
const STAY_FRACTIONS: [f64; 5] = [0.2, 0.35, 0.5, 0.65, 0.8];
const STAY_VALUES: usize = 24;

/// A scan grid: values per variable; flat indices run the last variable
/// fastest.
pub(super) struct Grid {
    /// The variables' names.
    pub(super) variables: [&'static str; 3],
    /// The values of each variable.
    pub(super) axes: [Vec<f64>; 3],
}

impl Grid {
    /// Per-variable indices of the flat index `i`.
    fn indices(&self, i: usize) -> [usize; 3] {
        let (n1, n2) = (self.axes[1].len(), self.axes[2].len());
        [i / (n1 * n2), (i / n2) % n1, i % n2]
    }

    fn point(&self, i: usize) -> [f64; 3] {
        let [a, b, c] = self.indices(i);
        [self.axes[0][a], self.axes[1][b], self.axes[2][c]]
    }

    fn steps(&self) -> [f64; 3] {
        self.axes.each_ref().map(|v| {
            if v.len() > 1 {
                (v[1] - v[0]).abs()
            } else {
                0.0
            }
        })
    }

    pub(super) fn report(&self, candidates: usize) -> SearchReport {
        SearchReport {
            variables: self.variables,
            values: self.axes.each_ref().map(Vec::len),
            steps: self.steps(),
            candidates,
            checked: 0,
            grid_peak_force: f64::NAN,
            refined: 0,
        }
    }

    /// The grid of [`ZOOM_VALUES`] per variable over `centre ± ZOOM_HALF_WIDTH`
    /// steps of `steps`, inside `[lo, hi]`.
    fn around(&self, centre: &[f64], steps: [f64; 3], lo: &[f64], hi: &[f64]) -> Grid {
        let axis = |d: usize| {
            let w = ZOOM_HALF_WIDTH * steps[d];
            linspace(
                (centre[d] - w).max(lo[d]),
                (centre[d] + w).min(hi[d]),
                ZOOM_VALUES,
            )
        };
        Grid {
            variables: self.variables,
            axes: [axis(0), axis(1), axis(2)],
        }
    }
}

/// `n` values evenly over `[lo, hi]`, both ends included.
pub(super) fn linspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
        .collect()
}

/// A grid point that passed the dense re-check.
pub(super) struct Start {
    /// Its grid indices (`[0; 3]` for a start of the exploration).
    pub(super) cell: [usize; 3],
    /// Its free variables.
    pub(super) z: Vec<f64>,
    /// Its peak CM acceleration.
    pub(super) peak: f64,
    /// Its dense re-check.
    pub(super) check: DenseCheck,
}

/// The peak CM acceleration of every grid point (`+∞` where it defines
/// no path, or one that does not curve away from the boundary at `C`).
pub(super) fn grid_peaks(sp: &StrategyProblem<'_>, grid: &Grid) -> Vec<f64> {
    let inner = grid.axes[1].len() * grid.axes[2].len();
    (0..grid.axes[0].len())
        .into_par_iter()
        .flat_map_iter(|i0| {
            (0..inner).map(move |rest| plain_peak(sp, &grid.point(i0 * inner + rest)))
        })
        .collect()
}

/// The peak of the plain family's point `z` (see [`grid_peaks`]): closed
/// form for a crossing, from the path for a stay's via point.
fn plain_peak(sp: &StrategyProblem<'_>, z: &[f64]) -> f64 {
    let StrategyKind::Switch(b) = sp.kind else {
        return sp.path(z).map_or(f64::INFINITY, |p| p.peak_acceleration());
    };
    let (t, a, e) = (sp.ctx.duration, sp.ctx.a, sp.e);
    let (tc, c, vc) = sp.crossing(b, z);
    let x1 = BangBang::new_unchecked(a[0], 0.0, c[0], vc[0], tc);
    let y1 = BangBang::new_unchecked(a[1], 0.0, c[1], vc[1], tc);
    let x2 = BangBang::new_unchecked(c[0], vc[0], e[0], 0.0, t - tc);
    let y2 = BangBang::new_unchecked(c[1], vc[1], e[1], 0.0, t - tc);
    // r̈ on each side of C, (c·c̈ + v²)/r, away from the boundary.
    let r = sp.ctx.space.radius(b);
    let away = match b {
        Boundary::Inner => 1.0,
        Boundary::Outer => -1.0,
    };
    let v2 = vc[0] * vc[0] + vc[1] * vc[1];
    let rdd = |ax: f64, ay: f64| away * (c[0] * ax + c[1] * ay + v2) / r;
    let rdd_min = sp.ctx.options.crossing_radial_acceleration;
    if rdd(x1.state(tc).2, y1.state(tc).2) < rdd_min
        || rdd(x2.state(0.0).2, y2.state(0.0).2) < rdd_min
    {
        return f64::INFINITY;
    }
    x1.peak().hypot(y1.peak()).max(x2.peak().hypot(y2.peak()))
}

/// The grid of a boundary strategy's plain family.
pub(super) fn switch_grid(sp: &StrategyProblem<'_>, b: Boundary) -> Result<Grid, String> {
    let ctx = sp.ctx;
    let [n_t, n_phi, n_v] = ctx.options.scan;
    let free: Vec<f64> = boundary_clearance(ctx.space, ctx.obstacles, b, n_phi)
        .into_iter()
        .filter(|(_, c)| *c > 0.0)
        .map(|(phi, _)| phi)
        .collect();
    if free.is_empty() {
        return Err(format!("the whole {} boundary collides", b.name()));
    }
    // Speeds at the cell centres: no grid point has the tangent speed 0,
    // at which the path could not curve away from the boundary.
    let vmax = sp.vmax();
    let dv = 2.0 * vmax / n_v as f64;
    let speeds: Vec<f64> = (0..n_v).map(|i| -vmax + dv * (i as f64 + 0.5)).collect();
    Ok(Grid {
        variables: ["t_C", "C angle", "tangent speed"],
        axes: [linspace(sp.lo[0], sp.hi[0], n_t), free, speeds],
    })
}

/// The grid of a stay's via point.
pub(super) fn stay_grid(sp: &StrategyProblem<'_>) -> Grid {
    Grid {
        variables: ["via x-fraction", "y_B", "v_yB"],
        axes: [
            STAY_FRACTIONS.to_vec(),
            linspace(sp.lo[1], sp.hi[1], STAY_VALUES),
            linspace(sp.lo[2], sp.hi[2], STAY_VALUES),
        ],
    }
}

/// Whether `path` meets every constraint row of `sp`, reading them only
/// until the first that fails.
fn meets_rows(sp: &StrategyProblem<'_>, path: &CmPath) -> bool {
    sp.constraints(path, &mut |g| {
        if g < -minimax::FEASIBILITY_TOLERANCE {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    })
    .is_continue()
}

/// Whether the CM stays in the annulus at the optimisation samples: the
/// cheapest test, no inverse kinematics.
fn stays_in_annulus(sp: &StrategyProblem<'_>, path: &CmPath) -> bool {
    let n = sp.sampling.samples;
    let (lo, hi) = (sp.ctx.space.inner_radius(), sp.ctx.space.outer_radius());
    path.segments.iter().all(|seg| {
        (0..=n).all(|i| {
            let c = seg.state(seg.duration * i as f64 / n as f64).0;
            let r = c[0].hypot(c[1]);
            r >= lo - 1e-9 && r <= hi + 1e-9
        })
    })
}

/// The optimisation samples `(sub-path, index)` where the last rejected
/// grid points collided, most recent first: grid points close in peak are
/// often close in space, so one of these rejects the next point with one
/// or two clearance queries instead of a sweep over the samples.
#[derive(Default)]
pub(super) struct Hints(Vec<(usize, usize)>);

/// Most samples [`Hints`] remembers.
const HINTS: usize = 8;

impl Hints {
    /// Moves `at` to the front (dropping the oldest beyond [`HINTS`]).
    fn record(&mut self, at: (usize, usize)) {
        if let Some(p) = self.0.iter().position(|&h| h == at) {
            self.0.remove(p);
        } else if self.0.len() == HINTS {
            self.0.pop();
        }
        self.0.insert(0, at);
    }
}

/// Whether the arm collides at an optimisation sample of `path` other
/// than the start and the goal (where contact is allowed). Such a sample
/// fails its interval's clearance row as well, so this is the cheap first
/// clearance test of [`verified`]: with `only_hints` the samples of
/// `hints` alone, else the others; the sample found goes to the front of
/// `hints`.
fn collides_at_a_sample(
    sp: &StrategyProblem<'_>,
    path: &CmPath,
    hints: &mut Hints,
    only_hints: bool,
) -> bool {
    let n = sp.sampling.samples;
    let last = path.segments.len() - 1;
    let collides = |k: usize, i: usize| {
        let seg = &path.segments[k];
        let c = seg.state(seg.duration * i as f64 / n as f64).0;
        sp.ctx.clearance(c, seg.parity) < -SAMPLE_COLLISION
    };
    let range = |k: usize| usize::from(k == 0)..=if k == last { n - 1 } else { n };
    let found = if only_hints {
        hints
            .0
            .iter()
            .copied()
            .find(|&(k, i)| k <= last && range(k).contains(&i) && collides(k, i))
    } else {
        (0..=last)
            .flat_map(|k| range(k).map(move |i| (k, i)))
            .find(|&at| !hints.0.contains(&at) && collides(at.0, at.1))
    };
    found.inspect(|&at| hints.record(at)).is_some()
}

/// Penetration (m) at an optimisation sample that [`collides_at_a_sample`]
/// calls a collision: above the contact tolerances of the rows.
const SAMPLE_COLLISION: f64 = 1e-8;

/// The dense re-check of `z`'s path when it passes (after the cheaper
/// annulus test, the clearance at the samples and the sampled rows).
/// `hints`: see [`collides_at_a_sample`].
pub(super) fn verified(
    sp: &StrategyProblem<'_>,
    z: &[f64],
    hints: &mut Hints,
) -> Option<DenseCheck> {
    let path = sp.path(z)?;
    // Cheapest first: a collision where the last points collided, the
    // annulus, a collision anywhere, the rows.
    if collides_at_a_sample(sp, &path, hints, true)
        || !stays_in_annulus(sp, &path)
        || collides_at_a_sample(sp, &path, hints, false)
        || !meets_rows(sp, &path)
    {
        return None;
    }
    let check = dense_check(sp, &path);
    check.failure.is_none().then_some(check)
}

/// The grid points in order of increasing peak (ties by index), tested
/// until the first that passes the dense re-check, then for up to
/// [`EXTRA_CHECKS`] more, keeping up to `wanted` distinct ones, best first.
pub(super) fn scan(
    sp: &StrategyProblem<'_>,
    grid: &Grid,
    peaks: &[f64],
    wanted: usize,
    checked: &mut usize,
) -> Vec<Start> {
    let mut order: Vec<(f64, u32)> = peaks
        .iter()
        .enumerate()
        .filter(|(_, p)| p.is_finite())
        .map(|(i, &p)| (p, i as u32))
        .collect();
    order.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let n_angles = grid.axes[1].len();
    let mut chosen: Vec<Start> = Vec::new();
    let mut after_first = 0;
    let mut hints = Hints::default();
    for &(peak, i) in &order {
        if sp.ctx.cancel.is_cancelled() {
            break;
        }
        if let Some(first) = chosen.first() {
            after_first += 1;
            if chosen.len() >= wanted
                || after_first > EXTRA_CHECKS
                || peak > START_PEAK_RATIO * first.peak
            {
                break;
            }
        }
        let cell = grid.indices(i as usize);
        let distinct = chosen.iter().all(|other| {
            (0..3).any(|d| {
                let gap = cell[d].abs_diff(other.cell[d]);
                // The angles are periodic on the full circle.
                let gap = if d == 1 { gap.min(n_angles - gap) } else { gap };
                gap > DISTINCT_STEPS
            })
        });
        if !distinct {
            continue;
        }
        *checked += 1;
        let z = grid.point(i as usize).to_vec();
        if let Some(check) = verified(sp, &z, &mut hints) {
            chosen.push(Start {
                cell,
                z,
                peak,
                check,
            });
        }
    }
    chosen
}

/// A start of the plain family after the finer scans around it: the best
/// verified point of each finer grid, if it beats the one before.
pub(super) fn zoom(plain: &StrategyProblem<'_>, grid: &Grid, start: &Start) -> Start {
    // With `continuous_crossing` the finer grids ask for the continuity
    // rows too, so the polish starts from points that meet them.
    let mut sp = plain.fork(plain.splits);
    sp.continuous_crossing =
        plain.ctx.options.continuous_crossing && matches!(plain.kind, StrategyKind::Switch(_));
    let (mut z, mut check) = (start.z.clone(), start.check.clone());
    let (mut value, mut steps) = (start.peak, grid.steps());
    for _ in 0..ZOOM_LEVELS {
        let local = grid.around(&z, steps, &sp.lo, &sp.hi);
        steps = local.steps();
        let peaks = grid_peaks(&sp, &local);
        let mut unused = 0;
        if let Some(best) = scan(&sp, &local, &peaks, 1, &mut unused).pop() {
            if best.peak < value {
                (z, check, value) = (best.z, best.check, best.peak);
            }
        }
    }
    Start {
        cell: start.cell,
        z,
        peak: value,
        check,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn grid_indices_round_trip() {
        let grid = Grid {
            variables: ["a", "b", "c"],
            axes: [linspace(0.0, 1.0, 3), vec![0.0, PI], linspace(-1.0, 1.0, 5)],
        };
        for i in 0..30 {
            let [a, b, c] = grid.indices(i);
            assert_eq!((a * 2 + b) * 5 + c, i);
        }
        assert_eq!(grid.point(29), [1.0, PI, 1.0]);
        assert_eq!(grid.steps(), [0.5, PI, 0.5]);
    }
}
