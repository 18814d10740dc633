//! The minimax problem of the planner and its epigraph form.
//!
//! A strategy's free variables `z` (bounded) give phase peaks `f_k(z)`
//! (squared CM accelerations) and constraints `g_j(z) ≥ 0` (clearance along
//! the path, the annulus, the curvature at a boundary crossing). The
//! planner wants `min_z max_k f_k(z)` subject to `g(z) ≥ 0`, i.e. the
//! epigraph NLP
//!
//! ```text
//! min s   s.t.   s − f_k(z) ≥ 0  (every phase),   g_j(z) ≥ 0,   lo ≤ z ≤ hi.
//! ```
//!
//! Two stages. [`solve`] searches globally enough for the planner's
//! multi-start: the clearance constraints come from path samples and are
//! only piecewise smooth, and a start far from feasibility has no useful
//! derivatives, so it minimises the exact penalty
//! `√(max_k f_k) + ρ·Σ max(0, −g_j)` derivative-free (Nelder–Mead restarts,
//! then a random-direction polish that escapes the kinks where several
//! phases share the peak — the seed's "each interval has the same peak").
//! [`polish_with_sqp`] then solves the [`Epigraph`] NLP from that point with
//! the project's SQP, which handles the kink exactly through the epigraph
//! variable `s`.

mod epigraph;

pub use epigraph::{polish_with_sqp, sqp_endpoint, sqp_endpoint_with, Epigraph};
use std::ops::{ControlFlow, Range};

/// A bounded minimax problem `min max_k f_k(z)` s.t. `g(z) ≥ 0`.
///
/// The free variables first define a candidate (the planner: a CM path);
/// its phases and constraints are read from it separately, so that a search
/// that only needs to know whether a point beats a value can stop reading
/// constraints as soon as the answer is no (see [`penalty`]).
pub trait MinimaxProblem {
    /// What the free variables define.
    type Candidate;
    /// Number of free variables.
    fn dim(&self) -> usize;
    /// Lower and upper bounds of the free variables.
    fn bounds(&self) -> (Vec<f64>, Vec<f64>);
    /// The candidate of `z`; `None` when `z` defines none (the point is
    /// rejected).
    fn candidate(&self, z: &[f64]) -> Option<Self::Candidate>;
    /// Appends the phase values `f_k` of `candidate` to `out`.
    fn phases(&self, candidate: &Self::Candidate, out: &mut Vec<f64>);
    /// Hands every constraint value `g_j` of `candidate` to `sink`, always
    /// in the same order, and stops when `sink` breaks.
    fn constraints(
        &self,
        candidate: &Self::Candidate,
        sink: &mut dyn FnMut(f64) -> ControlFlow<()>,
    ) -> ControlFlow<()>;

    /// Optionally, constraint rows (indices in the order of
    /// [`MinimaxProblem::constraints`]) that free variable `j` does not
    /// enter: a forward difference in `j` keeps their values at the base
    /// point instead of evaluating them. `None` (the default): `j` may
    /// enter every row.
    fn rows_independent_of(&self, j: usize) -> Option<Range<usize>> {
        let _ = j;
        None
    }

    /// [`MinimaxProblem::constraints`] without the rows `skip` (a range
    /// [`MinimaxProblem::rows_independent_of`] gave): the other rows'
    /// values, in their order. The default evaluates every row and drops
    /// those.
    fn constraints_without(
        &self,
        candidate: &Self::Candidate,
        skip: Range<usize>,
        sink: &mut dyn FnMut(f64) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        self.constraints(candidate, &mut skipping_rows(skip, sink))
    }
}

/// `sink` behind a filter that drops the rows `skip` (indices in the order
/// the rows are handed over), for the implementations of
/// [`MinimaxProblem::constraints_without`] that evaluate every row.
pub(crate) fn skipping_rows(
    skip: Range<usize>,
    sink: &mut dyn FnMut(f64) -> ControlFlow<()>,
) -> impl FnMut(f64) -> ControlFlow<()> + '_ {
    let mut index = 0;
    move |g| {
        let kept = !skip.contains(&index);
        index += 1;
        if kept {
            sink(g)
        } else {
            ControlFlow::Continue(())
        }
    }
}

/// Fills the phase values `f_k(z)` and the constraints `g_j(z)`; `false`
/// when `z` defines no candidate.
pub fn evaluate<P: MinimaxProblem>(
    problem: &P,
    z: &[f64],
    phases: &mut Vec<f64>,
    constraints: &mut Vec<f64>,
) -> bool {
    phases.clear();
    constraints.clear();
    let Some(candidate) = problem.candidate(z) else {
        return false;
    };
    problem.phases(&candidate, phases);
    let _ = problem.constraints(&candidate, &mut |g| {
        constraints.push(g);
        ControlFlow::Continue(())
    });
    true
}

/// Result of [`solve`].
#[derive(Debug, Clone, PartialEq)]
pub struct MinimaxSolution {
    /// The free variables.
    pub z: Vec<f64>,
    /// `√(max_k f_k(z))`.
    pub value: f64,
    /// `Σ max(0, −g_j(z))`.
    pub violation: f64,
    /// Number of evaluations used.
    pub evaluations: usize,
}

impl MinimaxSolution {
    /// The solution at `z` as it stands (no evaluations counted); value and
    /// violation `+∞` when `z` defines no path.
    pub fn at<P: MinimaxProblem>(problem: &P, z: &[f64]) -> MinimaxSolution {
        let (value, violation) = merit(problem, z).unwrap_or((f64::INFINITY, f64::INFINITY));
        MinimaxSolution {
            z: z.to_vec(),
            value,
            violation,
            evaluations: 0,
        }
    }
}

/// Constraint values down to `−FEASIBILITY_TOLERANCE` count as met (the
/// constraints are in metres; this is far below any geometric resolution).
pub const FEASIBILITY_TOLERANCE: f64 = 1e-9;

/// Penalty weight on constraint violation (units of the objective per unit
/// of constraint).
const RHO: f64 = 1e4;

/// Value and violation of `z`; `None` when it defines no path.
pub fn merit<P: MinimaxProblem>(problem: &P, z: &[f64]) -> Option<(f64, f64)> {
    let (mut f, mut g) = (Vec::new(), Vec::new());
    if !evaluate(problem, z, &mut f, &mut g) {
        return None;
    }
    let violation = g.iter().fold(0.0, |sum, gj| sum + violation_of(*gj));
    Some((value_of(&f), violation))
}

/// `√(max_k f_k)`.
fn value_of(phases: &[f64]) -> f64 {
    phases.iter().cloned().fold(0.0, f64::max).sqrt()
}

/// How far `g_j` misses `g_j ≥ 0`, beyond the tolerance.
fn violation_of(g: f64) -> f64 {
    (-g - FEASIBILITY_TOLERANCE).max(0.0)
}

/// The exact penalty `√(max_k f_k) + ρ·Σ max(0, −g_j)` of `z` (`+∞` when
/// `z` defines no path) if it is below `cutoff`; otherwise some value
/// `≥ cutoff`, found without reading the remaining constraints. The
/// violations are summed in the order the problem gives them, and
/// floating-point addition of non-negative terms never decreases, so a
/// partial sum at the cutoff proves the whole one is: every comparison with
/// `cutoff` comes out as with the full evaluation.
pub fn penalty<P: MinimaxProblem>(problem: &P, z: &[f64], cutoff: f64) -> f64 {
    let Some(candidate) = problem.candidate(z) else {
        return f64::INFINITY;
    };
    let mut f = Vec::new();
    problem.phases(&candidate, &mut f);
    let value = value_of(&f);
    if value >= cutoff {
        return value;
    }
    let mut violation = 0.0;
    let _ = problem.constraints(&candidate, &mut |g| {
        let v = violation_of(g);
        violation += v;
        if v > 0.0 && value + RHO * violation >= cutoff {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    });
    value + RHO * violation
}

struct Scaled<'a, P: MinimaxProblem> {
    problem: &'a P,
    lo: Vec<f64>,
    hi: Vec<f64>,
    evaluations: usize,
}

impl<P: MinimaxProblem> Scaled<'_, P> {
    fn to_z(&self, u: &[f64]) -> Vec<f64> {
        u.iter()
            .zip(self.lo.iter().zip(&self.hi))
            .map(|(ui, (l, h))| l + ui.clamp(0.0, 1.0) * (h - l))
            .collect()
    }

    /// [`penalty`] at the unit-box point `u`: exact below `cutoff`.
    fn penalty(&mut self, u: &[f64], cutoff: f64) -> f64 {
        self.evaluations += 1;
        penalty(self.problem, &self.to_z(u), cutoff)
    }
}

/// Minimises the exact penalty from `z0` within `budget` evaluations.
pub fn solve<P: MinimaxProblem>(problem: &P, z0: &[f64], budget: usize) -> MinimaxSolution {
    search(problem, z0, budget * 3 / 4, budget)
}

/// Only the random-direction polish of [`solve`], from `z0`, within
/// `budget` evaluations: the last refinement of a local optimum.
pub fn refine<P: MinimaxProblem>(problem: &P, z0: &[f64], budget: usize) -> MinimaxSolution {
    search(problem, z0, 0, budget)
}

fn search<P: MinimaxProblem>(
    problem: &P,
    z0: &[f64],
    simplex_budget: usize,
    budget: usize,
) -> MinimaxSolution {
    let (lo, hi) = problem.bounds();
    let n = problem.dim();
    let mut s = Scaled {
        problem,
        lo,
        hi,
        evaluations: 0,
    };
    let mut u: Vec<f64> = z0
        .iter()
        .zip(s.lo.iter().zip(&s.hi))
        .map(|(z, (l, h))| ((z - l) / (h - l)).clamp(0.0, 1.0))
        .collect();
    let mut best = s.penalty(&u, f64::INFINITY);
    let mut step = 0.15;
    // Nelder–Mead restarts with shrinking simplices.
    while s.evaluations < simplex_budget && step > 1e-6 {
        let (u2, f2) = nelder_mead(&mut s, &u, step, simplex_budget);
        if f2 < best - 1e-12 * best.abs().max(1.0) {
            u = u2;
            best = f2;
        } else {
            step *= 0.25;
        }
    }
    // Random-direction polish: deterministic pseudo-random directions at
    // decreasing scales.
    let mut rng = 0x9e37_79b9_7f4a_7c15_u64;
    let mut scale = 1e-2;
    while s.evaluations < budget && scale > 1e-9 {
        let mut improved = false;
        for _ in 0..4 * n {
            let d: Vec<f64> = (0..n).map(|_| gaussian(&mut rng)).collect();
            let norm = d.iter().map(|x| x * x).sum::<f64>().sqrt().max(1e-300);
            for sign in [1.0, -1.0] {
                let trial: Vec<f64> = u
                    .iter()
                    .zip(&d)
                    .map(|(ui, di)| (ui + sign * scale * di / norm).clamp(0.0, 1.0))
                    .collect();
                let f = s.penalty(&trial, best);
                if f < best {
                    u = trial;
                    best = f;
                    improved = true;
                    break;
                }
            }
        }
        if !improved {
            scale *= 0.5;
        }
    }
    MinimaxSolution {
        evaluations: s.evaluations,
        ..MinimaxSolution::at(problem, &s.to_z(&u))
    }
}

fn gaussian(state: &mut u64) -> f64 {
    let mut uniform = || {
        // xorshift64*
        *state ^= *state >> 12;
        *state ^= *state << 25;
        *state ^= *state >> 27;
        ((state.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    let (a, b) = (uniform(), uniform());
    (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
}

/// A Nelder–Mead simplex: vertices and their penalties.
type Simplex = Vec<(Vec<f64>, f64)>;

/// Clamps a point into the unit box.
fn clamp_unit(v: Vec<f64>) -> Vec<f64> {
    v.into_iter().map(|x| x.clamp(0.0, 1.0)).collect()
}

/// The simplex of size `step` at `u0`: `u0` and one vertex per axis
/// (stepping inwards at an upper bound).
fn initial_simplex<P: MinimaxProblem>(s: &mut Scaled<'_, P>, u0: &[f64], step: f64) -> Simplex {
    let n = u0.len();
    let mut simplex: Simplex = Vec::with_capacity(n + 1);
    let f0 = s.penalty(u0, f64::INFINITY);
    simplex.push((u0.to_vec(), f0));
    for i in 0..n {
        let mut v = u0.to_vec();
        v[i] += if v[i] + step <= 1.0 { step } else { -step };
        let v = clamp_unit(v);
        let f = s.penalty(&v, f64::INFINITY);
        simplex.push((v, f));
    }
    simplex
}

/// Whether a sorted simplex has collapsed: its size or the spread of its
/// values is at round-off.
fn collapsed(simplex: &Simplex) -> bool {
    let n = simplex.len() - 1;
    let spread = simplex[n].1 - simplex[0].1;
    let size = simplex[1..]
        .iter()
        .map(|(v, _)| {
            v.iter()
                .zip(&simplex[0].0)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    size < 1e-9 || (spread.is_finite() && spread < 1e-13 * simplex[0].1.abs().max(1.0))
}

/// One Nelder–Mead step on a sorted simplex: reflection, expansion or
/// contraction of the worst vertex, else a shrink towards the best;
/// `true` when it shrank.
fn nelder_mead_step<P: MinimaxProblem>(s: &mut Scaled<'_, P>, simplex: &mut Simplex) -> bool {
    let n = simplex.len() - 1;
    let centroid: Vec<f64> = (0..n)
        .map(|j| simplex[..n].iter().map(|(v, _)| v[j]).sum::<f64>() / n as f64)
        .collect();
    let along = |t: f64, worst: &[f64]| -> Vec<f64> {
        clamp_unit(
            centroid
                .iter()
                .zip(worst)
                .map(|(c, w)| c + t * (c - w))
                .collect(),
        )
    };
    // Each trial is evaluated exactly only as far as a comparison below
    // needs: a reflection no better than the worst vertex is only ever
    // compared with it, an expansion only with the reflection, a
    // contraction only with the smaller of the two.
    let worst = simplex[n].0.clone();
    let xr = along(1.0, &worst);
    let fr = s.penalty(&xr, simplex[n].1);
    if fr < simplex[0].1 {
        let xe = along(2.0, &worst);
        let fe = s.penalty(&xe, fr);
        simplex[n] = if fe < fr { (xe, fe) } else { (xr, fr) };
        return false;
    }
    if fr < simplex[n - 1].1 {
        simplex[n] = (xr, fr);
        return false;
    }
    let xc = if fr < simplex[n].1 {
        along(0.5, &worst)
    } else {
        along(-0.5, &worst)
    };
    let fc = s.penalty(&xc, simplex[n].1.min(fr));
    if fc < simplex[n].1.min(fr) {
        simplex[n] = (xc, fc);
        return false;
    }
    let best = simplex[0].0.clone();
    for item in simplex.iter_mut().skip(1) {
        let v: Vec<f64> = item
            .0
            .iter()
            .zip(&best)
            .map(|(a, b)| b + 0.5 * (a - b))
            .collect();
        let f = s.penalty(&v, f64::INFINITY);
        *item = (v, f);
    }
    true
}

/// One Nelder–Mead run in the unit box from `u0` with simplex size `step`.
fn nelder_mead<P: MinimaxProblem>(
    s: &mut Scaled<'_, P>,
    u0: &[f64],
    step: f64,
    budget: usize,
) -> (Vec<f64>, f64) {
    let mut simplex = initial_simplex(s, u0, step);
    let mut stall = 0;
    while s.evaluations < budget {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        if collapsed(&simplex) {
            break;
        }
        if nelder_mead_step(s, &mut simplex) {
            stall += 1;
            if stall > 50 {
                break;
            }
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    simplex.swap_remove(0)
}
