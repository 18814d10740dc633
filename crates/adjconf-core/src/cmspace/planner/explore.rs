//! The derivative-free exploration of a boundary strategy's whole family
//! (with the obstacle-peak variables), which the plain scan cannot see:
//! paths that need the via points to go around an obstacle's image.

use super::scan::{verified, Hints, Start};
use super::search::rank_cmp;
use super::strategy::{no_split_guess, StrategyProblem};
use crate::cmspace::minimax::{self, MinimaxSolution};
use crate::cmspace::space::Boundary;
use rayon::prelude::*;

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
/// Four more (the tangent away from `E`, `t_C` at 0.3 or 0.7 of the
/// motion, the second via point nudged down) were dropped: on the doggett,
/// tall-wall and outer-wins scenes, with and without the singular margin,
/// none of them was ever among the [`FINALS`] (BENCHMARKS.md), so the plans
/// are bit for bit the same with half the scouts.
const START_VARIANTS: [(f64, Option<f64>, f64, f64); 4] = [
    (1.0, None, 0.0, 0.0),
    (1.0, None, 1.0, 0.0),
    (1.0, None, -1.0, 0.0),
    (1.0, None, 0.0, 1.0),
];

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

/// The derivative-free exploration of a boundary strategy's whole family:
/// scouts from [`START_VARIANTS`] at a few boundary angles (each within a
/// window of half a circle around its angle), the best [`FINALS`] run on,
/// then each made to pass the dense re-check (the SQP from it if it does
/// not). The verified ones, as starts.
pub(super) fn explore(plain: &StrategyProblem<'_>, b: Boundary, free: &[f64]) -> Vec<Start> {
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

            let z = match verified(&full, &sol.z, &mut Hints::default()) {
                Some(_) => sol.z,
                None => minimax::sqp_endpoint(&full, &sol.z, ctx.options.budget)?,
            };
            let check = verified(&full, &z, &mut Hints::default())?;
            Some(Start {
                cell: [0; 3],
                peak: MinimaxSolution::at(&full, &z).value,
                z,
                check,
            })
        })
        .collect()
}
