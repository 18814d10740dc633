//! The constraint rows of a strategy's path that need more than one
//! instant: the clearance of an interval between optimisation samples,
//! the singular-margin rows, the gap between `C` and the nearest change of
//! a profile's acceleration, and the continuity rows at `C`.

use super::strategy::StrategyProblem;
use crate::cmspace::path::{CmPath, CmSegment, Switch};
use crate::cmspace::space::Parity;
use crate::trajectory::bang_bang::{BangBang, BangBangCase};
use std::ops::ControlFlow;

/// Clearance (m) the witness rows (instants where a dense re-check found
/// a violation) ask for: such a row holds one instant, and the dense
/// re-check's instants lie next to it.
pub(super) const CLEARANCE_MARGIN: f64 = 1e-3;

/// Below this interval clearance bound (m) an interval's clearance row is
/// the interval's minimum clearance instead of the bound.
const NEAR_OBSTACLE: f64 = 0.05;

/// Instants per optimisation interval near an obstacle where the
/// clearance is read before its minimum is refined.
const WINDOW_SAMPLES: usize = 16;

/// Sampled local minima within this distance (m) of the smallest are
/// refined too (two obstacles, or two links, passing in one interval).
const REFINE_BAND: f64 = 5e-3;

/// Golden-section steps of a refinement: the bracket of two instants'
/// spacing shrinks by 0.618 per step, to 2e-7 of it, so the refined
/// minimum is the interval's minimum to the round-off of the clearance
/// at a smooth minimum, and to (link speed × 2e-7 × spacing) at a kink.
const REFINE_STEPS: usize = 32;

/// The smallest value of `f` on `[lo, hi]` near its local minimum there,
/// by golden-section search; `f_lo`, `f_hi` are `f` at the ends (the
/// smaller of them bounds the result).
fn golden_minimum(f: &dyn Fn(f64) -> f64, lo: f64, hi: f64, f_lo: f64, f_hi: f64) -> f64 {
    const R: f64 = 0.618_033_988_749_894_9;
    let (mut a, mut b) = (lo, hi);
    let mut best = f_lo.min(f_hi);
    let mut x1 = b - R * (b - a);
    let mut x2 = a + R * (b - a);
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..REFINE_STEPS {
        best = best.min(f1).min(f2);
        if f1 <= f2 {
            b = x2;
            (x2, f2) = (x1, f1);
            x1 = b - R * (b - a);
            f1 = f(x1);
        } else {
            a = x1;
            (x1, f1) = (x2, f2);
            x2 = a + R * (b - a);
            f2 = f(x2);
        }
    }
    best.min(f1).min(f2)
}

/// Slack (m) of the singular-margin rows of a crossing (see
/// [`StrategyProblem::margin_rows`]): two intervals within the margin
/// whose bounds are equal make the row 0, which the SQP's epigraph (it
/// asks every row for `≥` [`crate::cmspace::minimax::Epigraph::MARGIN`])
/// would read as violated. Far below the dense re-check's tolerance on the
/// margin.
const MONOTONE_SLACK: f64 = 1e-7 + 1e-9;

/// Scale of the rows at `C` (curvature, continuity; m/s² → the metres of
/// the clearance rows).
pub(super) const CROSSING_ROW_SCALE: f64 = 1e-2;

/// One optimisation sample of a sub-path, kept for the interval to the
/// next.
#[derive(Clone, Copy)]
pub(super) struct OptSample {
    /// CM point.
    pub(super) c: [f64; 2],
    /// Its distance from the base.
    pub(super) radius: f64,
    /// Elbow and end point.
    points: [[f64; 2]; 2],
    /// The arm's clearance there.
    clearance: f64,
}

impl OptSample {
    pub(super) fn new(sp: &StrategyProblem<'_>, c: [f64; 2], parity: Parity) -> OptSample {
        let space = sp.ctx.space;
        let q = space.inverse_clamped(c, parity);
        let points = [space.elbow(q), space.end_point(q)];
        OptSample {
            c,
            radius: c[0].hypot(c[1]),
            points,
            clearance: space.clearance_of_links(sp.ctx.obstacles, points),
        }
    }
}

/// The larger displacement of the elbow and the end point between two
/// samples.
pub(super) fn displacement(a: &OptSample, b: &OptSample) -> f64 {
    a.points
        .iter()
        .zip(&b.points)
        .map(|(p, p0)| (p[0] - p0[0]).hypot(p[1] - p0[1]))
        .fold(0.0, f64::max)
}

/// The minimum over an interval of the clearance read at
/// `values[j]` = `clearance(j)` for `j = 0 … WINDOW_SAMPLES`: every
/// sampled local minimum within [`REFINE_BAND`] of the smallest is
/// refined by golden-section search between its neighbours. A smooth
/// function of the free variables wherever one local minimum is the
/// smallest (unlike the sampled minimum, which jumps between
/// instants).
fn interval_minimum(values: &[f64], clearance: &dyn Fn(f64) -> f64) -> f64 {
    let last = values.len() - 1;
    let smallest = values.iter().copied().fold(f64::INFINITY, f64::min);
    let mut min = smallest;
    for j in 0..=last {
        let left = if j > 0 { values[j - 1] } else { f64::INFINITY };
        let right = if j < last {
            values[j + 1]
        } else {
            f64::INFINITY
        };
        if values[j] > left || values[j] > right || values[j] > smallest + REFINE_BAND {
            continue;
        }
        let (lo, hi) = (j.saturating_sub(1), (j + 1).min(last));
        let refined = golden_minimum(clearance, lo as f64, hi as f64, values[lo], values[hi]);
        min = min.min(refined);
    }
    min
}

impl StrategyProblem<'_> {
    /// The clearance row of the interval between the optimisation samples
    /// `i − 1` and `i` of `seg`. A link point moves at most the larger
    /// displacement of the links' ends on the interval, so its clearance
    /// is at least `(d0 + d1 − moved)/2`; while that bound is above
    /// [`NEAR_OBSTACLE`] it is the row (the interval is clear), otherwise
    /// the row is the interval's minimum clearance
    /// ([`StrategyProblem::interval_minimum`]), so a point the SQP finds
    /// feasible passes any denser check. The start's and the goal's own
    /// clearance (contact allowed) are not read: their intervals take the
    /// smallest clearance at [`WINDOW_SAMPLES`] interior instants.
    pub(super) fn window_clearance(
        &self,
        seg: &CmSegment,
        i: usize,
        before: &OptSample,
        here: &OptSample,
        first: bool,
        last: bool,
    ) -> f64 {
        let moved = displacement(before, here);
        let bound = 0.5 * (before.clearance + here.clearance - moved);
        let contact = self.ctx.options.contact_tolerance;
        let ends = match (first, last) {
            (true, true) => f64::INFINITY,
            (true, false) => here.clearance,
            (false, true) => before.clearance,
            (false, false) => before.clearance.min(here.clearance),
        };
        if self.coarse {
            return if first || last { ends + contact } else { bound };
        }
        if bound > NEAR_OBSTACLE {
            return bound;
        }
        let n = self.sampling.samples as f64;
        let at = |j: f64| (i as f64 - 1.0 + j / WINDOW_SAMPLES as f64) / n;
        let clearance = |s: f64| {
            self.ctx
                .clearance(seg.state(s * seg.duration).0, seg.parity)
        };
        let mut values = [0.0; WINDOW_SAMPLES + 1];
        values[0] = before.clearance;
        values[WINDOW_SAMPLES] = here.clearance;
        for (j, v) in values.iter_mut().enumerate().take(WINDOW_SAMPLES).skip(1) {
            *v = clearance(at(j as f64));
        }
        // The start's and goal's windows end in contact: the interior
        // instants only (a refined minimum would find the contact).
        if first || last {
            let inner = &values[1..WINDOW_SAMPLES];
            return inner.iter().copied().fold(ends, f64::min) + contact;
        }
        interval_minimum(&values, &|j| clearance(at(j)))
    }

    /// The singular-margin rows of sub-path `k` from its interval lower
    /// bounds `b_j` of the distance to the singular circles: a stay keeps
    /// `b_j ≥ m`; a crossing may come closer only on its approach to `C`,
    /// so `min(b_j, m)` may not increase towards `C` (then every interval
    /// farther from `C` than the first one within `m` keeps `m`).
    ///
    /// That rule is written as `b_j ≥ min(b_{j+1}, m)` (`j + 1` the
    /// interval nearer `C`), which holds exactly when
    /// `min(b_j, m) ≥ min(b_{j+1}, m)` does, with a gradient wherever it
    /// could bind: far from `C` it reads `b_j − m`, clearly positive. The
    /// form `min(b_j, m) − min(b_{j+1}, m)` was a constant 0 (plus the
    /// slack) there, rows 1e-9 from binding with no gradient: with them
    /// the SQP's active-set guess answered none of the QPs of the doggett
    /// inner polish (0 of 47 and 0 of 55; 11 of 16 and 22 of 25 with this
    /// form) and the polish took twice the iterations (32 and 41; 14 and
    /// 19).
    pub(super) fn margin_rows(
        &self,
        k: usize,
        crossing: bool,
        bounds: &[f64],
        sink: &mut dyn FnMut(f64) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let m = self.margin;
        if m <= 0.0 {
            return ControlFlow::Continue(());
        }
        let capped = |j: usize| bounds[j].min(m);
        if !crossing {
            for b in bounds {
                sink(b - m)?;
            }
        } else if k == 0 {
            for j in 0..bounds.len() - 1 {
                sink(bounds[j] - capped(j + 1) + MONOTONE_SLACK)?;
            }
        } else {
            for j in 1..bounds.len() {
                sink(bounds[j] - capped(j - 1) + MONOTONE_SLACK)?;
            }
        }
        ControlFlow::Continue(())
    }
}

/// For each profile next to `C`, the time between `C` and its nearest
/// change of acceleration there (its switch or the via point's piece
/// boundary), or the sub-path's duration when it changes nowhere near:
/// `[x, y, via]` of the sub-path before `C`, then after.
pub(super) fn switch_gaps(path: &CmPath) -> [f64; 6] {
    let [before, after] = [&path.segments[0], &path.segments[1]];
    let to_end = |p: &BangBang| match p.case() {
        BangBangCase::OneSwitch if p.switch_time() > 0.5 * p.duration() => {
            p.duration() - p.switch_time()
        }
        _ => p.duration(),
    };
    let from_start = |p: &BangBang| match p.case() {
        BangBangCase::OneSwitch if p.switch_time() < 0.5 * p.duration() => p.switch_time(),
        _ => p.duration(),
    };
    let last_y = &before.y.last().expect("one y piece at least").1;
    let first_y = &after.y[0].1;
    [
        to_end(&before.x),
        to_end(last_y),
        before.via.map_or(before.duration, |v| {
            before.start_time + before.duration - v.time
        }),
        from_start(&after.x),
        from_start(first_y),
        after
            .via
            .map_or(after.duration, |v| v.time - after.start_time),
    ]
}

/// The constraints of [`super::CmOptions::continuous_crossing`] on a path
/// through `C` with the one-sided radial accelerations
/// `rdd = [r̈(C⁻), r̈(C⁺)]`.
///
/// At the singular point `θ̇2² = ‖c‖·r̈/(L1·L2)` (see
/// [`CmPath::crossing_joint_velocities`]), so the joint velocities are
/// continuous through `C` exactly when `r̈` is: `r̈(C⁻) = r̈(C⁺)` to a
/// relative [`CONTINUITY_TOLERANCE`]. The one-sided limits describe the
/// motion near `C` only if no bang-bang switch changes the radial part of the
/// CM acceleration right next to it, so the radial acceleration must also
/// stay within the tolerance over a window of [`CONTINUITY_WINDOW`] of each
/// sub-path on either side.
pub(super) fn crossing_continuity(
    path: &CmPath,
    sw: Switch,
    rdd: [f64; 2],
    sink: &mut dyn FnMut(f64) -> ControlFlow<()>,
) -> ControlFlow<()> {
    let r = sw.point[0].hypot(sw.point[1]);
    let radial = |a: [f64; 2]| (sw.point[0] * a[0] + sw.point[1] * a[1]) / r;
    let [before, after] = [&path.segments[0], &path.segments[1]];
    let drift = |seg: &CmSegment, edge: f64, inside: f64| {
        radial(seg.state(inside).2) - radial(seg.state(edge).2)
    };
    let tol = CONTINUITY_TOLERANCE * rdd[0].abs().max(rdd[1].abs());
    for gap in [
        rdd[0] - rdd[1],
        drift(
            before,
            before.duration,
            (1.0 - CONTINUITY_WINDOW) * before.duration,
        ),
        drift(after, 0.0, CONTINUITY_WINDOW * after.duration),
    ] {
        // |gap| ≤ tol as two inequalities, scaled like the curvature rows.
        sink((tol - gap) * CROSSING_ROW_SCALE)?;
        sink((tol + gap) * CROSSING_ROW_SCALE)?;
    }
    ControlFlow::Continue(())
}

/// Relative tolerance on the radial acceleration's continuity at `C`: the
/// joint velocities there go as `√r̈`, so they then agree to half of it
/// (0.05 %).
pub const CONTINUITY_TOLERANCE: f64 = 1e-3;

/// The window on each side of `C`, as a fraction of the sub-path's
/// duration, over which the radial CM acceleration may not switch.
pub const CONTINUITY_WINDOW: f64 = 0.02;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interval_minimum_finds_the_bottom_of_a_sharp_pass_between_instants() {
        // A link end passing a corner at 10 m/s, 0.1 mm away at its
        // closest, between two of the instants: the distance is
        // √(d² + v²(t − t*)²), a V with a 10 µs rounded bottom.
        let (d, v, dt) = (1e-4, 10.0, 1e-3);
        let f = |j: f64| (d * d + (v * dt * (j - 5.5)).powi(2)).sqrt();
        let values: Vec<f64> = (0..=WINDOW_SAMPLES).map(|j| f(j as f64)).collect();
        let sampled = values.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(
            sampled > 10.0 * d,
            "the instants miss the bottom: {sampled}"
        );
        let min = interval_minimum(&values, &f);
        assert!((min - d).abs() < 1e-9, "{min}");
        // Two passes: the deeper one wins, also when sampled shallower.
        let g = |j: f64| f(j).min(2e-3 + (j - 12.6).abs() * 1e-3);
        let values: Vec<f64> = (0..=WINDOW_SAMPLES).map(|j| g(j as f64)).collect();
        assert!((interval_minimum(&values, &g) - d).abs() < 1e-9);
    }
}
