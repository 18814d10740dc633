//! The search of one strategy: an exhaustive scan of a grid of its free
//! variables in order of increasing peak force, a finer scan around the
//! best distinct grid points, then the project's SQP on the epigraph from
//! each, first on the plain variables, then with the obstacle-peak ones.
//!
//! A boundary strategy scans its plain family (no obstacle-peak split):
//! `(t_C, C's polar angle over the collision-free arcs, signed tangent
//! speed)`. Its peak force is closed form (bang-bang peaks), so the whole
//! grid is evaluated; the grid points are then tested for feasibility in
//! order of increasing peak (the sampled constraint rows first, then the
//! dense re-check on the robot), so the first feasible one is the grid's
//! optimum: every grid point below it was tested and failed. A stay's plain
//! family is one path; it scans its via point instead.
//!
//! Every point the search keeps has passed the dense re-check: an SQP
//! point that fails it gets the failing instant as one more constraint row
//! and one more solve, and otherwise falls back along the segment to the
//! verified point it came from.

use super::check::{dense_check, DenseCheck, SearchReport};
use super::strategy::{no_split_guess, StrategyProblem};
use super::{Context, Sampling, StrategyKind};
use crate::cmspace::maps::boundary_clearance;
use crate::cmspace::minimax::{self, MinimaxProblem, MinimaxSolution};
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

/// SQP solves per stage: the first, and one more for each instant where
/// the dense re-check found a violation, added as a constraint row.
const SQP_ROUNDS: usize = 3;

/// Bisection steps back along the segment from a verified point to an SQP
/// point that failed the dense re-check.
const FALLBACK_STEPS: usize = 8;

/// Grid of a stay's via point: x-fractions, then values of `y_B` and
/// `v_yB` over their bounds.
const STAY_FRACTIONS: [f64; 5] = [0.2, 0.35, 0.5, 0.65, 0.8];
const STAY_VALUES: usize = 24;

/// The derivative-free exploration of a boundary strategy's whole family
/// (with the obstacle-peak variables), which the plain scan cannot see:
/// boundary angles, scouts' and finals' evaluation budgets, finals.
const EXPLORE_ANGLES: usize = 4;
const SCOUT_BUDGET: usize = 160;
const FINAL_BUDGET: usize = 1000;
const FINALS: usize = 2;

/// The exploration's start variants per boundary angle: tangent direction
/// (towards `E` or away), `t_C` (`None`: in proportion to the distances
/// `A → C → E`, else this fraction of the motion) and the via points of
/// the two sub-paths nudged up or down by a quarter of the annulus' width.
const START_VARIANTS: [(f64, Option<f64>, f64, f64); 8] = [
    (1.0, None, 0.0, 0.0),
    (-1.0, None, 0.0, 0.0),
    (1.0, Some(0.7), 0.0, 0.0),
    (1.0, Some(0.3), 0.0, 0.0),
    (1.0, None, 1.0, 0.0),
    (1.0, None, -1.0, 0.0),
    (1.0, None, 0.0, 1.0),
    (1.0, None, 0.0, -1.0),
];

/// What the search of a strategy found.
pub(super) struct Found {
    pub(super) path: CmPath,
    pub(super) solution: MinimaxSolution,
    pub(super) sampling: Sampling,
    pub(super) check: DenseCheck,
    pub(super) report: SearchReport,
}

/// A scan grid: values per variable; flat indices run the last variable
/// fastest.
struct Grid {
    variables: [&'static str; 3],
    axes: [Vec<f64>; 3],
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

    fn report(&self, candidates: usize) -> SearchReport {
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
fn linspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
        .collect()
}

/// A grid point that passed the dense re-check.
struct Start {
    cell: [usize; 3],
    z: Vec<f64>,
    peak: f64,
    check: DenseCheck,
}

/// Searches strategy `kind` (which applies to the task).
pub(super) fn search(ctx: &Context<'_>, kind: StrategyKind) -> Result<Found, String> {
    let plain = StrategyProblem::new(ctx, kind, false);
    let grid = match kind {
        StrategyKind::Switch(b) => switch_grid(&plain, b)?,
        StrategyKind::Stay(_) => stay_grid(&plain),
    };
    let peaks = grid_peaks(&plain, &grid);
    let mut report = grid.report(peaks.len());
    let starts = scan(
        &plain,
        &grid,
        &peaks,
        ctx.options.starts,
        &mut report.checked,
    );
    let Some(first) = starts.first() else {
        return Err(format!(
            "no point of the scan grid ({} points of {} × {} × {}) passes the dense re-check",
            peaks.len(),
            grid.variables[0],
            grid.variables[1],
            grid.variables[2]
        ));
    };
    report.grid_peak_force = ctx.space.total_mass * first.peak;
    report.refined = starts.len();
    // Each start refined alone (in parallel), the best kept (the earliest
    // of equals): the result does not depend on the thread count.
    let explored = match kind {
        StrategyKind::Switch(b) => explore(&plain, b, &grid.axes[1]),
        StrategyKind::Stay(_) => Vec::new(),
    };
    let best = starts
        .par_iter()
        .chain(explored.par_iter())
        .map(|start| refine(&plain, &grid, start))
        .collect::<Vec<_>>()
        .into_iter()
        .reduce(|best, other| {
            if rank_cmp(&other.solution, &best.solution).is_lt() {
                other
            } else {
                best
            }
        })
        .expect("one start at least");
    let path = best
        .problem
        .path(&best.solution.z)
        .ok_or("the optimiser found no path")?;
    Ok(Found {
        path,
        solution: best.solution,
        sampling: best.problem.sampling.clone(),
        check: best.check,
        report,
    })
}

/// The peak CM acceleration of every grid point (`+∞` where it defines
/// no path, or one that does not curve away from the boundary at `C`).
fn grid_peaks(sp: &StrategyProblem<'_>, grid: &Grid) -> Vec<f64> {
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
fn switch_grid(sp: &StrategyProblem<'_>, b: Boundary) -> Result<Grid, String> {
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
fn stay_grid(sp: &StrategyProblem<'_>) -> Grid {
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

/// The dense re-check of `z`'s path when it passes (after the cheaper
/// annulus test and sampled rows).
fn verified(sp: &StrategyProblem<'_>, z: &[f64]) -> Option<DenseCheck> {
    let path = sp.path(z)?;
    if !stays_in_annulus(sp, &path) || !meets_rows(sp, &path) {
        return None;
    }
    let check = dense_check(sp, &path);
    check.failure.is_none().then_some(check)
}

/// The grid points in order of increasing peak (ties by index), tested
/// until the first that passes the dense re-check, then for up to
/// [`EXTRA_CHECKS`] more, keeping up to `wanted` distinct ones, best first.
fn scan(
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
    for &(peak, i) in &order {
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
        if let Some(check) = verified(sp, &z) {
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

/// Starting angles on a boundary: the free angles nearest to `A`'s and
/// `E`'s polar angles and their bisector, then free angles spread evenly.
fn boundary_starts(free: &[f64], a: [f64; 2], e: [f64; 2], n: usize) -> Vec<f64> {
    use crate::cmspace::space::wrap;
    let nearest = |phi: f64| {
        *free
            .iter()
            .min_by(|x, y| wrap(**x - phi).abs().total_cmp(&wrap(**y - phi).abs()))
            .expect("a free angle")
    };
    let (pa, pe) = (a[1].atan2(a[0]), e[1].atan2(e[0]));
    let mut out: Vec<f64> = Vec::new();
    for phi in [pa + wrap(pe - pa) / 2.0, pa, pe] {
        let phi = nearest(phi);
        if out.iter().all(|o| wrap(o - phi).abs() > 0.05) {
            out.push(phi);
        }
    }
    let spacing = std::f64::consts::PI / n as f64;
    for k in 0..free.len() {
        // Stride through the free angles in a fixed order that spreads them.
        let phi = free[(k * (free.len() / 2 + 1)) % free.len()];
        if out.len() >= n {
            break;
        }
        if out.iter().all(|o| wrap(o - phi).abs() > spacing) {
            out.push(phi);
        }
    }
    out.truncate(n);
    out
}

/// Orders minimax solutions: no violation first, then by value (others by
/// violation).
fn rank(s: &MinimaxSolution) -> (bool, f64) {
    if s.violation > 0.0 {
        (true, s.violation)
    } else {
        (false, s.value)
    }
}

fn rank_cmp(a: &MinimaxSolution, b: &MinimaxSolution) -> std::cmp::Ordering {
    let (ra, rb) = (rank(a), rank(b));
    ra.0.cmp(&rb.0).then(ra.1.total_cmp(&rb.1))
}

/// The derivative-free exploration of a boundary strategy's whole family:
/// scouts from [`START_VARIANTS`] at a few boundary angles (each within a
/// window of half a circle around its angle), the best [`FINALS`] run on,
/// then each made to pass the dense re-check (the SQP from it if it does
/// not). The verified ones, as starts.
fn explore(plain: &StrategyProblem<'_>, b: Boundary, free: &[f64]) -> Vec<Start> {
    let ctx = plain.ctx;
    let (t, a, e) = (ctx.duration, ctx.a, plain.e);
    let r = ctx.space.radius(b);
    let nudge = 0.25 * (ctx.space.outer_radius() - ctx.space.inner_radius());
    let template = plain.fork(true);
    let mut scouts: Vec<StrategyProblem<'_>> = Vec::new();
    let mut points: Vec<Vec<f64>> = Vec::new();
    for phi0 in boundary_starts(free, a, e, EXPLORE_ANGLES) {
        let c = [r * phi0.cos(), r * phi0.sin()];
        let tangent = [-phi0.sin(), phi0.cos()];
        let d_ac = (c[0] - a[0]).hypot(c[1] - a[1]);
        let d_ce = (e[0] - c[0]).hypot(e[1] - c[1]);
        let tc_even = (t * d_ac / (d_ac + d_ce)).clamp(0.2 * t, 0.8 * t);
        let towards = tangent[0] * (e[0] - a[0]) + tangent[1] * (e[1] - a[1]);
        for (sign, tc, d1, d2) in START_VARIANTS {
            let tc = tc.map_or(tc_even, |f| f * t);
            let v = sign * towards.signum() * (d_ac + d_ce) / t;
            let vc = [v * tangent[0], v * tangent[1]];
            let mut s1 = no_split_guess(a, [0.0; 2], c, vc, tc);
            s1[1] += d1 * nudge;
            let mut s2 = no_split_guess(c, vc, e, [0.0; 2], t - tc);
            s2[1] += d2 * nudge;
            let mut sp = template.fork(true);
            sp.coarse = true;
            sp.lo[1] = phi0 - std::f64::consts::FRAC_PI_2;
            sp.hi[1] = phi0 + std::f64::consts::FRAC_PI_2;
            points.push([tc, phi0, v].into_iter().chain(s1).chain(s2).collect());
            scouts.push(sp);
        }
    }
    let mut scouted: Vec<(MinimaxSolution, usize)> = scouts
        .par_iter()
        .zip(points.par_iter())
        .enumerate()
        .map(|(i, (sp, z))| (minimax::solve(sp, z, SCOUT_BUDGET), i))
        .collect();
    scouted.sort_by(|x, y| rank_cmp(&x.0, &y.0).then(x.1.cmp(&y.1)));
    scouted.truncate(FINALS);
    scouted
        .par_iter()
        .filter_map(|(s0, i)| {
            let sol = minimax::solve(&scouts[*i], &s0.z, FINAL_BUDGET);
            let mut full = scouts[*i].fork(true);
            full.coarse = false;

            let z = match verified(&full, &sol.z) {
                Some(_) => sol.z,
                None => minimax::sqp_endpoint(&full, &sol.z, ctx.options.budget)?,
            };
            let check = verified(&full, &z)?;
            Some(Start {
                cell: [0; 3],
                peak: MinimaxSolution::at(&full, &z).value,
                z,
                check,
            })
        })
        .collect()
}

/// A refined start: its problem (sampling, family), solution and check.
struct Refined<'a> {
    problem: StrategyProblem<'a>,
    solution: MinimaxSolution,
    check: DenseCheck,
}

/// Refines one start: finer scans around it, the SQP on the plain
/// family, then (for a boundary strategy) the SQP with the obstacle-peak
/// variables from the unsplit profile of the plain optimum. Every stage
/// keeps a verified point no worse than the one it got.
fn refine<'a>(plain: &StrategyProblem<'a>, grid: &Grid, start: &Start) -> Refined<'a> {
    if start.z.len() > plain.dim() {
        // An explored start of the whole family: the SQP only.
        let mut sp = plain.fork(true);
        sp.continuous_crossing =
            plain.ctx.options.continuous_crossing && matches!(sp.kind, StrategyKind::Switch(_));
        let mut solution = MinimaxSolution::at(&sp, &start.z);
        let mut check = start.check.clone();
        improve(&mut sp, &mut solution, &mut check);
        return Refined {
            problem: sp,
            solution,
            check,
        };
    }
    let mut sp = plain.fork(plain.splits);
    sp.continuous_crossing =
        plain.ctx.options.continuous_crossing && matches!(sp.kind, StrategyKind::Switch(_));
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
    let mut solution = MinimaxSolution::at(&sp, &z);
    improve(&mut sp, &mut solution, &mut check);
    if sp.splits {
        return Refined {
            problem: sp,
            solution,
            check,
        };
    }
    let Some(path) = sp.path(&solution.z) else {
        return Refined {
            problem: sp,
            solution,
            check,
        };
    };
    let mut split = sp.fork(true);
    let mut z = solution.z.clone();
    for seg in &path.segments {
        let (from, to) = (seg.state(0.0), seg.state(seg.duration));
        z.extend(no_split_guess(from.0, from.1, to.0, to.1, seg.duration));
    }
    let mut split_solution = MinimaxSolution::at(&split, &z);
    let mut split_check = check.clone();
    improve(&mut split, &mut split_solution, &mut split_check);
    if split_solution.value < solution.value {
        Refined {
            problem: split,
            solution: split_solution,
            check: split_check,
        }
    } else {
        Refined {
            problem: sp,
            solution,
            check,
        }
    }
}

/// Improves the verified point `sol` (its dense re-check `check`) with the
/// SQP: a result that fails the dense re-check adds the failing instant as
/// a constraint row and is solved again (up to [`SQP_ROUNDS`] solves);
/// when none passes, the last is pulled back along the segment towards
/// `sol` as far as the dense re-check allows. `sol` changes only to a
/// verified point of smaller peak.
fn improve(sp: &mut StrategyProblem<'_>, sol: &mut MinimaxSolution, check: &mut DenseCheck) {
    let z0 = sol.z.clone();
    let iterations = sp.ctx.options.budget;
    let mut from = z0.clone();
    let mut last: Option<Vec<f64>> = None;
    for _ in 0..SQP_ROUNDS {
        let Some(z) = minimax::sqp_endpoint(sp, &from, iterations) else {
            break;
        };
        let end = MinimaxSolution::at(sp, &z);
        let result = sp.path(&z).map(|path| (dense_check(sp, &path), path));
        let Some((result, path)) = result else {
            break;
        };
        last = Some(z.clone());
        if end.violation > 0.0 {
            break;
        }
        let Some(failure) = &result.failure else {
            if end.value < sol.value {
                (*sol, *check) = (end, result);
                last = None;
            }
            break;
        };
        let Some((k, s)) = failure.witness(&path) else {
            break;
        };
        sp.sampling.witnesses[k].push(s);
        from = z;
    }
    let Some(z1) = last else {
        return;
    };
    // Bisection on the segment z0 → z1 for the farthest verified point.
    let (mut lo, mut hi) = (0.0, 1.0);
    let mut best: Option<(Vec<f64>, DenseCheck)> = None;
    for _ in 0..FALLBACK_STEPS {
        let mid = 0.5 * (lo + hi);
        let z: Vec<f64> = z0.iter().zip(&z1).map(|(a, b)| a + mid * (b - a)).collect();
        match verified(sp, &z) {
            Some(c) => {
                lo = mid;
                best = Some((z, c));
            }
            None => hi = mid,
        }
    }
    if let Some((z, c)) = best {
        let candidate = MinimaxSolution::at(sp, &z);
        if candidate.value < sol.value {
            (*sol, *check) = (candidate, c);
        }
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
