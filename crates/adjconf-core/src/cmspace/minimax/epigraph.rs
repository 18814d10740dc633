//! The [`Epigraph`] NLP of a [`MinimaxProblem`] and its solve by the
//! project's SQP: the second stage of the minimax, from the point the
//! derivative-free stage ([`super::solve`]) found.

use super::{evaluate, merit, MinimaxProblem, FEASIBILITY_TOLERANCE};
use crate::error::Result;
use crate::optim::{Problem, Sqp, SqpSettings};
use nalgebra::DMatrix;
use rayon::prelude::*;
use std::ops::{ControlFlow, Range};
use std::sync::Mutex;

/// The epigraph NLP of a [`MinimaxProblem`] over `x = (s, z)`:
/// `min s` s.t. `s − √f_k(z) ≥ 0`, `g_j(z) ≥ 0`, `lo ≤ z ≤ hi`, for the
/// project's SQP ([`crate::optim::Sqp`]), with forward-difference Jacobians.
/// The number of phases and constraints is fixed at the point it is built
/// from; a point that defines no path (or other counts) reads as violating
/// every constraint by [`Epigraph::UNDEFINED`].
pub struct Epigraph<'a, P: MinimaxProblem> {
    problem: &'a P,
    phases: usize,
    constraints: usize,
    /// The last free variables [`Epigraph::fill`] was called with and its
    /// output: the SQP reads the constraints at the point it accepts, then
    /// their Jacobian there, whose base point is the same evaluation (a
    /// deterministic one, so reusing it changes no bit of the result).
    last: Mutex<(Vec<f64>, Vec<f64>)>,
    /// The stall stop's record of the accepted iterates
    /// ([`Epigraph::STALL_ITERATIONS`]).
    stall: Mutex<Stall>,
    /// Whether the stall stop ends the solve.
    stop_stalls: bool,
}

/// What the stall stop of an [`Epigraph`] solve remembers.
#[derive(Default)]
struct Stall {
    /// The last accepted iterate `(s, z)`.
    previous: Vec<f64>,
    /// Accepted iterates in a row that were feasible and moved less than
    /// [`Epigraph::STALL_STEP`].
    still: usize,
    /// Where the solve was stopped, once it was.
    stopped: Option<Vec<f64>>,
}

impl<'a, P: MinimaxProblem> Epigraph<'a, P> {
    /// The solve stops after this many accepted iterates in a row that
    /// meet every row (to [`FEASIBILITY_TOLERANCE`]) and move no variable
    /// by more than [`Epigraph::STALL_STEP`] (relative, at least 1): the
    /// rows are piecewise smooth and their forward differences noisy, so
    /// the KKT test never passes and the SQP otherwise creeps on until its
    /// line search or its iteration budget gives out.
    pub const STALL_ITERATIONS: usize = 3;

    /// Relative step of a still iterate (see [`Epigraph::STALL_ITERATIONS`]).
    pub const STALL_STEP: f64 = 1e-8;

    /// The SQP meets `g ≥ 0` to its feasibility tolerance only; asking for
    /// `g ≥ MARGIN` lands it strictly inside.
    pub const MARGIN: f64 = 1e-7;

    /// Violation reported for a point that defines no path.
    pub const UNDEFINED: f64 = -1e3;

    /// The epigraph NLP with the constraint counts of `z0`; `None` when `z0`
    /// defines no path.
    pub fn new(problem: &'a P, z0: &[f64]) -> Option<Self> {
        let (mut f, mut g) = (Vec::new(), Vec::new());
        evaluate(problem, z0, &mut f, &mut g).then_some(Epigraph {
            problem,
            phases: f.len(),
            constraints: g.len(),
            last: Mutex::new((Vec::new(), Vec::new())),
            stall: Mutex::new(Stall::default()),
            stop_stalls: false,
        })
    }

    /// Where the stall stop ended the solve, if it did.
    fn stopped_at(&self) -> Option<Vec<f64>> {
        self.stall
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .stopped
            .clone()
    }

    /// Whether the accepted iterate `x` meets every constraint row `g_j`
    /// (to [`FEASIBILITY_TOLERANCE`]; the phase rows only define `s`),
    /// read from the evaluation the line search accepted it with (`false`
    /// if that is not the last one recorded).
    fn feasible(&self, x: &[f64]) -> bool {
        let last = self.last.lock().unwrap_or_else(|e| e.into_inner());
        let z = &x[1..];
        let same = last.0.len() == z.len()
            && last
                .0
                .iter()
                .zip(z)
                .all(|(a, b)| a.to_bits() == b.to_bits());
        same && last.1.len() == self.phases + self.constraints
            && last.1[self.phases..]
                .iter()
                .all(|c| c + Self::MARGIN >= -FEASIBILITY_TOLERANCE)
    }

    /// [`Epigraph::fill`] at `z`, a forward-difference point whose
    /// variation leaves the constraint rows `skip` as they are at the
    /// base point, whose values `base` holds: those are copied, the
    /// others evaluated (the same values [`Epigraph::fill`] gives).
    fn fill_without(&self, z: &[f64], skip: Range<usize>, base: &[f64], c: &mut [f64]) {
        let undefined = |c: &mut [f64]| c.iter_mut().for_each(|v| *v = Self::UNDEFINED);
        let Some(candidate) = self.problem.candidate(z) else {
            return undefined(c);
        };
        let mut f = Vec::with_capacity(self.phases);
        self.problem.phases(&candidate, &mut f);
        if f.len() != self.phases || skip.end > self.constraints {
            return undefined(c);
        }
        for (k, fk) in f.iter().enumerate() {
            c[k] = -fk.sqrt();
        }
        let rows = &mut c[self.phases..];
        let mut index = 0;
        let mut overflow = false;
        let _ = self
            .problem
            .constraints_without(&candidate, skip.clone(), &mut |g| {
                if index == skip.start {
                    index = skip.end;
                }
                match rows.get_mut(index) {
                    Some(r) => *r = g - Self::MARGIN,
                    None => overflow = true,
                }
                index += 1;
                ControlFlow::Continue(())
            });
        if index == skip.start {
            index = skip.end;
        }
        if overflow || index != self.constraints {
            return undefined(c);
        }
        let at = self.phases + skip.start..self.phases + skip.end;
        c[at.clone()].copy_from_slice(&base[at]);
    }

    fn fill(&self, z: &[f64], c: &mut [f64]) {
        let (mut f, mut g) = (Vec::new(), Vec::new());
        let ok = evaluate(self.problem, z, &mut f, &mut g)
            && f.len() == self.phases
            && g.len() == self.constraints;
        if !ok {
            c[1..].iter_mut().for_each(|v| *v = Self::UNDEFINED);
            c[0] = Self::UNDEFINED;
            return;
        }
        for (k, fk) in f.iter().enumerate() {
            c[k] = -fk.sqrt();
        }
        for (cj, gj) in c[self.phases..].iter_mut().zip(&g) {
            *cj = gj - Self::MARGIN;
        }
    }
}

impl<P: MinimaxProblem + Sync> Problem for Epigraph<'_, P> {
    fn num_variables(&self) -> usize {
        1 + self.problem.dim()
    }

    fn num_inequalities(&self) -> usize {
        self.phases + self.constraints
    }

    fn bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
        let (l, h) = self.problem.bounds();
        lo[0] = 0.0;
        lo[1..].copy_from_slice(&l);
        hi[1..].copy_from_slice(&h);
    }

    fn objective(&self, x: &[f64]) -> Result<f64> {
        Ok(x[0])
    }

    fn gradient(&self, _x: &[f64], grad: &mut [f64]) -> Result<()> {
        grad.iter_mut().for_each(|g| *g = 0.0);
        grad[0] = 1.0;
        Ok(())
    }

    fn inequalities(&self, x: &[f64], c: &mut [f64]) -> Result<()> {
        self.fill(&x[1..], c);
        let mut last = self.last.lock().unwrap_or_else(|e| e.into_inner());
        last.0.clear();
        last.0.extend_from_slice(&x[1..]);
        last.1.clear();
        last.1.extend_from_slice(c);
        drop(last);
        for v in &mut c[..self.phases] {
            *v += x[0];
        }
        Ok(())
    }

    /// The stall stop (see [`Epigraph::STALL_ITERATIONS`]): an `Err` ends
    /// the solve, and [`sqp_endpoint`] takes the point recorded here.
    fn iteration_done(&self, _iteration: usize, x: &[f64], _objective: f64) -> Result<()> {
        let feasible = self.feasible(x);
        let mut stall = self.stall.lock().unwrap_or_else(|e| e.into_inner());
        let step = if stall.previous.len() == x.len() {
            x.iter()
                .zip(&stall.previous)
                .map(|(a, b)| (a - b).abs() / a.abs().max(1.0))
                .fold(0.0, f64::max)
        } else {
            f64::INFINITY
        };
        stall.still = if feasible && step <= Self::STALL_STEP {
            stall.still + 1
        } else {
            0
        };
        stall.previous.clear();
        stall.previous.extend_from_slice(x);
        if self.stop_stalls && stall.still >= Self::STALL_ITERATIONS {
            stall.stopped = Some(x.to_vec());
            return Err(crate::error::Error::Cancelled {
                what: "cmspace polish (stalled)".into(),
            });
        }
        Ok(())
    }

    fn inequality_jacobian(&self, x: &[f64], jac: &mut DMatrix<f64>) -> Result<()> {
        let m = self.num_inequalities();
        let z = &x[1..];
        let mut base = vec![0.0; m];
        {
            let last = self.last.lock().unwrap_or_else(|e| e.into_inner());
            let same = last.0.len() == z.len()
                && last
                    .0
                    .iter()
                    .zip(z)
                    .all(|(a, b)| a.to_bits() == b.to_bits());
            if same && last.1.len() == m {
                base.copy_from_slice(&last.1);
            } else {
                drop(last);
                self.fill(z, &mut base);
            }
        }
        jac.fill(0.0);
        for k in 0..self.phases {
            jac[(k, 0)] = 1.0;
        }
        let (lo, hi) = self.problem.bounds();
        // One forward difference per variable, in parallel (each column is
        // computed alone, so the Jacobian does not depend on the thread
        // count): the polish is the longest stage of a strategy, and the
        // other strategies end before it.
        let columns: Vec<(f64, Vec<f64>)> = (0..z.len())
            .into_par_iter()
            .map(|j| {
                // Step inwards at an upper bound so the point stays defined.
                let mut h = 1e-7 * z[j].abs().max(1.0);
                if z[j] + h > hi[j] && z[j] - h >= lo[j] {
                    h = -h;
                }
                let mut bumped_z = z.to_vec();
                bumped_z[j] += h;
                let mut bumped = vec![0.0; m];
                match self.problem.rows_independent_of(j) {
                    // Rows the variable does not enter keep their base
                    // values (the difference is 0 there, bit for bit).
                    Some(skip) if !skip.is_empty() && base[0] != Self::UNDEFINED => {
                        self.fill_without(&bumped_z, skip, &base, &mut bumped)
                    }
                    _ => self.fill(&bumped_z, &mut bumped),
                }
                (h, bumped)
            })
            .collect();
        for (j, (h, bumped)) in columns.iter().enumerate() {
            for i in 0..m {
                jac[(i, j + 1)] = (bumped[i] - base[i]) / h;
            }
        }
        Ok(())
    }
}

/// Refines `z` with the project's SQP on the [`Epigraph`] NLP (at most
/// `max_iterations`); returns the new point when the SQP ends at a point
/// with no violation and, if `z` had none, a smaller merit value (the merit
/// is what the planner ranks by).
pub fn polish_with_sqp<P: MinimaxProblem + Sync>(
    problem: &P,
    z: &[f64],
    max_iterations: usize,
) -> Option<Vec<f64>> {
    let (value, violation) = merit(problem, z)?;
    let z2 = sqp_endpoint(problem, z, max_iterations)?;
    let (v2, viol2) = merit(problem, &z2)?;
    (viol2 <= 0.0 && (v2 < value || violation > 0.0)).then_some(z2)
}

/// Where the project's SQP on the [`Epigraph`] NLP from `z` ends (at most
/// `max_iterations`), whatever its status; `None` when `z` defines no
/// path or the SQP cannot start.
pub fn sqp_endpoint<P: MinimaxProblem + Sync>(
    problem: &P,
    z: &[f64],
    max_iterations: usize,
) -> Option<Vec<f64>> {
    sqp_endpoint_with(problem, z, max_iterations, false)
}

/// [`sqp_endpoint`], which with `stop_stalls` also ends the solve once
/// [`Epigraph::STALL_ITERATIONS`] accepted iterates in a row are feasible
/// and still (the point it ends at is the last of them).
pub fn sqp_endpoint_with<P: MinimaxProblem + Sync>(
    problem: &P,
    z: &[f64],
    max_iterations: usize,
    stop_stalls: bool,
) -> Option<Vec<f64>> {
    let (value, _) = merit(problem, z)?;
    let mut nlp = Epigraph::new(problem, z)?;
    nlp.stop_stalls = stop_stalls;
    let settings = SqpSettings {
        max_iterations,
        ..SqpSettings::default()
    };
    let sqp = Sqp::new(settings).ok()?;
    let mut x0 = Vec::with_capacity(z.len() + 1);
    x0.push(value);
    x0.extend_from_slice(z);
    let result = match sqp.solve(&nlp, &x0) {
        Ok(result) => result,
        // The stall stop ends the solve by an error; any other error
        // leaves no point.
        Err(_) => {
            let x = nlp.stopped_at()?;
            return Some(x[1..].to_vec());
        }
    };
    Some(result.x[1..].to_vec())
}
