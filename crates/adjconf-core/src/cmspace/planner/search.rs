//! The search of one strategy: the scan of its plain family
//! ([`super::scan`]), the exploration of its whole family
//! ([`super::explore`]), then the project's SQP on the epigraph from the
//! best distinct starts, first on the plain variables, then with the
//! obstacle-peak ones.
//!
//! Every point the search keeps has passed the dense re-check: an SQP
//! point that fails it gets the failing instant as one more constraint row
//! and one more solve, and otherwise falls back along the segment to the
//! verified point it came from.

use super::check::{dense_check, DenseCheck, SearchReport};
use super::explore::explore;
use super::scan::{grid_peaks, scan, stay_grid, switch_grid, verified, zoom, Grid, Hints, Start};
use super::strategy::{no_split_guess, StrategyProblem};
use super::{Context, Sampling, StrategyKind};
use crate::cmspace::minimax::{self, MinimaxProblem, MinimaxSolution};
use crate::cmspace::path::CmPath;
use rayon::prelude::*;

/// SQP solves per stage: the first, and one more for each instant where
/// the dense re-check found a violation, added as a constraint row.
const SQP_ROUNDS: usize = 3;

/// A start is polished only while its peak is within this factor of the
/// best polished result so far (the starts in order of peak): on the
/// doggett scene the SQP gains at most 1.1 % from a plain start (inner
/// 30.47 → 30.16 N, outer 115.25 → 113.94 N), so a start 1.5 % above the
/// best result would not beat it.
const POLISH_RATIO: f64 = 1.015;

/// Bisection steps back along the segment from a verified point to an SQP
/// point that failed the dense re-check.
const FALLBACK_STEPS: usize = 8;

/// What the search of a strategy found.
pub(super) struct Found {
    pub(super) path: CmPath,
    pub(super) solution: MinimaxSolution,
    pub(super) sampling: Sampling,
    pub(super) check: DenseCheck,
    pub(super) report: SearchReport,
}

/// Searches strategy `kind` (which applies to the task).
pub(super) fn search(ctx: &Context<'_>, kind: StrategyKind) -> Result<Found, String> {
    let plain = StrategyProblem::new(ctx, kind, false);
    let grid = match plain.kind {
        StrategyKind::Switch(b) => switch_grid(&plain, b)?,
        StrategyKind::Stay(_) => stay_grid(&plain),
    };
    // The scan (serial: in order of peak) and the exploration (which needs
    // only the grid's free angles) side by side: a core that another
    // strategy leaves idle takes the exploration's scouts while the scan
    // runs. Each is deterministic alone.
    let (scanned, explored) = rayon::join(
        || scan_starts(&plain, &grid),
        || match kind {
            StrategyKind::Switch(b) => explore(&plain, b, &grid.axes[1]),
            StrategyKind::Stay(_) => Vec::new(),
        },
    );
    let (starts, report) = scanned?;
    // The grid starts zoomed (in parallel, each alone), then every start
    // polished in order of peak.
    let mut candidates: Vec<Start> = starts
        .par_iter()
        .map(|start| zoom(&plain, &grid, start))
        .collect();
    candidates.extend(explored);
    let best = polish_in_order(&plain, &candidates)?;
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

/// The scan of the plain family of `plain`'s strategy on `grid`: the best
/// distinct verified grid points (at least one) and the scan's report.
fn scan_starts(
    plain: &StrategyProblem<'_>,
    grid: &Grid,
) -> Result<(Vec<Start>, SearchReport), String> {
    let ctx = plain.ctx;
    let peaks = grid_peaks(plain, grid);
    if ctx.cancel.is_cancelled() {
        return Err("cancelled".into());
    }
    let mut report = grid.report(peaks.len());
    let starts = scan(plain, grid, &peaks, ctx.options.starts, &mut report.checked);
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
    Ok((starts, report))
}

/// Polishes the verified `candidates` in order of peak, each only while
/// it is within [`POLISH_RATIO`] of the best feasible result so far, and
/// keeps the best (the earliest of equals): the result does not depend on
/// the thread count.
fn polish_in_order<'a>(
    plain: &StrategyProblem<'a>,
    candidates: &[Start],
) -> Result<Refined<'a>, String> {
    let mut order: Vec<usize> = (0..candidates.len()).collect();
    order.sort_by(|&i, &j| {
        candidates[i]
            .peak
            .total_cmp(&candidates[j].peak)
            .then(i.cmp(&j))
    });
    let mut best: Option<Refined<'a>> = None;
    for i in order {
        if plain.ctx.cancel.is_cancelled() {
            return Err("cancelled".into());
        }
        let start = &candidates[i];
        if let Some(b) = &best {
            // A best that still violates a row (the continuity rows of
            // `continuous_crossing` are met by the polish only) cuts off
            // nothing.
            if b.solution.violation <= 0.0 && start.peak > POLISH_RATIO * b.solution.value {
                continue;
            }
        }
        let r = polish(plain, start);
        if best
            .as_ref()
            .is_none_or(|b| rank_cmp(&r.solution, &b.solution).is_lt())
        {
            best = Some(r);
        }
    }
    best.ok_or_else(|| "no start to polish".into())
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

pub(super) fn rank_cmp(a: &MinimaxSolution, b: &MinimaxSolution) -> std::cmp::Ordering {
    let (ra, rb) = (rank(a), rank(b));
    ra.0.cmp(&rb.0).then(ra.1.total_cmp(&rb.1))
}

/// A refined start: its problem (sampling, family), solution and check.
struct Refined<'a> {
    problem: StrategyProblem<'a>,
    solution: MinimaxSolution,
    check: DenseCheck,
}

/// Polishes one start with the SQP: an explored start of the whole
/// family directly; a start of the plain family on the plain variables,
/// then (for a boundary strategy) with the obstacle-peak variables from
/// the unsplit profile of the plain optimum. Every stage keeps a verified
/// point no worse than the one it got.
fn polish<'a>(plain: &StrategyProblem<'a>, start: &Start) -> Refined<'a> {
    let crossing = matches!(plain.kind, StrategyKind::Switch(_));
    let mut sp = plain.fork(plain.splits || start.z.len() > plain.dim());
    sp.continuous_crossing = plain.ctx.options.continuous_crossing && crossing;
    let mut solution = MinimaxSolution::at(&sp, &start.z);
    let mut check = start.check.clone();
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
        // The stall stop for the stage with the obstacle-peak variables
        // only: the plain stage's end point is that stage's start, and the
        // split SQP from a point 1e-8 away ends elsewhere (stopping the
        // plain stage when it stalls moved the doggett inner result from
        // 30.162 to 30.177 N).
        let Some(z) = minimax::sqp_endpoint_with(sp, &from, iterations, sp.splits) else {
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
            // Verified: kept if better; either way no fallback (the
            // SQP converged to a verified point; the bisection is for
            // points that fail the re-check).
            if end.value < sol.value {
                (*sol, *check) = (end, result);
            }
            last = None;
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
        match verified(sp, &z, &mut Hints::default()) {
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
