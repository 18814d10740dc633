//! The constraint rows of a strategy's path that need more than one
//! instant: the clearance of an interval between optimisation samples,
//! the singular-margin rows, the gap between `C` and the nearest change of
//! a profile's acceleration, and the continuity rows at `C`.

use super::strategy::StrategyProblem;
use crate::cmspace::path::{CmPath, CmSegment, Switch};
use crate::cmspace::space::Parity;
use crate::trajectory::bang_bang::{BangBang, BangBangCase};
use std::ops::ControlFlow;

/// Clearance (m) the optimisation asks for between its samples: the dense
/// re-check, whose instants lie between the rows' instants, then finds no
/// penetration where the SQP sits on an obstacle; 1 mm costs about 0.1 %
/// of peak force.
pub(super) const CLEARANCE_MARGIN: f64 = 1e-3;

/// Below this interval clearance bound (m) an interval's clearance row is
/// read at [`WINDOW_SAMPLES`] instants instead of bounded.
const NEAR_OBSTACLE: f64 = 0.05;

/// Instants per optimisation interval near an obstacle.
const WINDOW_SAMPLES: usize = 32;

/// Length scale (m) of the smooth minimum over an interval's instants.
const SOFT_MIN_SCALE: f64 = 1e-3;

/// `−s·ln Σ exp(−v_j/s)` with `s` = [`SOFT_MIN_SCALE`]: at most the
/// minimum and at least `min − s·ln n` (2 mm for 8 values), and smooth,
/// so the SQP's differences do not jump when the nearest instant changes.
fn soft_min(values: &[f64]) -> f64 {
    let min = values.iter().copied().fold(f64::INFINITY, f64::min);
    if !min.is_finite() {
        return min;
    }
    let sum: f64 = values
        .iter()
        .map(|v| (-(v - min) / SOFT_MIN_SCALE).exp())
        .sum();
    min - SOFT_MIN_SCALE * sum.ln()
}

/// Slack (m) of the singular-margin rows of a crossing, `min(b_j, m)` not
/// increasing towards `C`: far from `C` both sides of such a row are `m`
/// and the row is 0, which the SQP's epigraph (it asks every row for
/// `≥` [`crate::cmspace::minimax::Epigraph::MARGIN`]) would read as
/// violated, declaring every crossing locally infeasible. Far below the
/// dense re-check's tolerance on the margin.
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

impl StrategyProblem<'_> {
    /// The clearance row of the interval between the optimisation samples
    /// `i − 1` and `i` of `seg`. A link point moves at most the larger
    /// displacement of the links' ends on the interval, so its clearance
    /// is at least `(d0 + d1 − moved)/2`; while that bound is above
    /// [`NEAR_OBSTACLE`] it is the row (the interval is clear), otherwise
    /// the row is the smallest clearance at [`WINDOW_SAMPLES`] instants
    /// across the interval (what a dense check sees). The start's and the
    /// goal's own clearance (contact allowed) are not read.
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
        let ends = match (first, last) {
            (true, true) => f64::INFINITY,
            (true, false) => here.clearance,
            (false, true) => before.clearance,
            (false, false) => before.clearance.min(here.clearance),
        };
        let (margin, contact) = if first || last {
            (0.0, self.ctx.options.contact_tolerance)
        } else {
            (CLEARANCE_MARGIN, 0.0)
        };
        let bound = 0.5 * (before.clearance + here.clearance - moved);
        if self.coarse {
            return if first || last {
                ends + contact
            } else {
                bound - margin
            };
        }
        if bound > NEAR_OBSTACLE {
            return bound - margin;
        }
        let n = self.sampling.samples as f64;
        let mut values = [ends; WINDOW_SAMPLES];
        for (j, v) in values.iter_mut().enumerate().skip(1) {
            let s = (i as f64 - 1.0 + j as f64 / WINDOW_SAMPLES as f64) / n;
            *v = self
                .ctx
                .clearance(seg.state(s * seg.duration).0, seg.parity);
        }
        // The start's and goal's windows end in contact: the hard minimum
        // (a smooth one would fall below zero there).
        if first || last {
            values.iter().copied().fold(f64::INFINITY, f64::min) + contact
        } else {
            soft_min(&values) - margin
        }
    }

    /// The singular-margin rows of sub-path `k` from its interval lower
    /// bounds `b_j` of the distance to the singular circles: a stay keeps
    /// `b_j ≥ m`; a crossing may come closer only on its approach to `C`,
    /// so `min(b_j, m)` may not increase towards `C` (then every interval
    /// farther from `C` than the first one within `m` keeps `m`).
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
                sink(capped(j) - capped(j + 1) + MONOTONE_SLACK)?;
            }
        } else {
            for j in 1..bounds.len() {
                sink(capped(j) - capped(j - 1) + MONOTONE_SLACK)?;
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
