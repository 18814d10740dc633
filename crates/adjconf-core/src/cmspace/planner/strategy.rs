//! The minimax problem of one strategy: the CM path of a point of its free
//! variables, the phase peaks and the constraint rows the search and the
//! SQP read.

use super::{Context, Sampling, StrategyKind};
use crate::algorithm::{rnea, Data};
use crate::cmspace::minimax::{skipping_rows, MinimaxProblem};
use crate::cmspace::motion::joint_rates;
use crate::cmspace::path::{CmPath, CmSegment, Switch};
use crate::cmspace::space::{Boundary, Parity};
use crate::trajectory::bang_bang::BangBang;
use std::f64::consts::PI;
use std::ops::{ControlFlow, Range};
use std::sync::Mutex;

use super::rows::{
    crossing_continuity, switch_gaps, OptSample, CLEARANCE_MARGIN, CROSSING_ROW_SCALE,
};

/// Free variables of a boundary strategy's plain family: time to `C`,
/// polar angle of `C`, signed tangent speed there.
pub(crate) const PLAIN_SWITCH_VARS: usize = 3;

/// Free variables of a sub-path's split: x-fraction of `B` between the
/// ends, `y_B`, `v_yB`.
pub(super) const SPLIT_VARS: usize = 3;

/// A via point this close to a sub-path's end (fraction of its duration)
/// defines no split (the x-motion could not set its time).
const SPLIT_END_FRACTION: f64 = 0.02;

/// Largest speed (m/s) of `C` and of a via point, per metre of the outer
/// radius and second of the motion: four traversals of the annulus.
const SPEED_PER_RADIUS: f64 = 4.0;

/// The minimax problem of one strategy.
pub(super) struct StrategyProblem<'a> {
    pub(super) ctx: &'a Context<'a>,
    pub(super) kind: StrategyKind,
    /// Parity of each sub-path.
    pub(super) parities: Vec<Parity>,
    /// The goal CM point `E`.
    pub(super) e: [f64; 2],
    pub(super) lo: Vec<f64>,
    pub(super) hi: Vec<f64>,
    /// Where the constraints are read.
    pub(super) sampling: Sampling,
    /// Whether the free variables include the obstacle-peak split of each
    /// sub-path (a stay always has them: its plain family is one path).
    pub(super) splits: bool,
    /// Whether the joint velocities must be continuous through `C`
    /// ([`crossing_continuity`]); set for the refinement only.
    pub(super) continuous_crossing: bool,
    /// The singular margin in effect (m): the option, capped at half the
    /// start's and the goal's distance to the singular circles.
    pub(super) margin: f64,
    /// Smallest time (s) between `C` and a change of a profile's
    /// acceleration next to it: the output's sampling step.
    pub(super) switch_gap: f64,
    /// Whether the clearance rows are the interval bounds alone (for the
    /// derivative-free exploration: conservative, so what it finds is
    /// collision-free, and cheap, with no dense instants).
    pub(super) coarse: bool,
    /// Inverse-dynamics workspace for the torque rows (each thread works
    /// on its own [`StrategyProblem::fork`], so the lock is never
    /// contended).
    data: Mutex<Data>,
}

impl<'a> StrategyProblem<'a> {
    /// The problem of `kind` with the default bounds of its free variables
    /// (the plain family of a boundary strategy unless `splits`).
    pub(super) fn new(ctx: &'a Context<'a>, kind: StrategyKind, splits: bool) -> Self {
        let parities = kind.parities(ctx.start_parity);
        let end = *parities.last().expect("one parity at least");
        let e = ctx.goal[end.index()].cm;
        let margin = ctx
            .options
            .singular_margin
            .min(0.5 * ctx.annulus_margin(ctx.a))
            .min(0.5 * ctx.annulus_margin(e))
            .max(0.0);
        let mut sp = StrategyProblem {
            ctx,
            kind,
            parities,
            e,
            lo: Vec::new(),
            hi: Vec::new(),
            sampling: Sampling {
                samples: ctx.options.opt_samples,
                witnesses: vec![Vec::new(); 2],
            },
            splits: splits || matches!(kind, StrategyKind::Stay(_)),
            continuous_crossing: false,
            margin,
            switch_gap: ctx.duration / (ctx.options.samples - 1) as f64,
            coarse: false,
            data: Mutex::new(Data::new(ctx.model)),
        };
        let t = ctx.duration;
        let vmax = sp.vmax();
        let rout = ctx.space.outer_radius();
        if let StrategyKind::Switch(_) = kind {
            sp.lo.extend([0.05 * t, -2.0 * PI, -vmax]);
            sp.hi.extend([0.95 * t, 2.0 * PI, vmax]);
        }
        if sp.splits {
            for _ in 0..sp.parities.len() {
                sp.lo.extend([SPLIT_END_FRACTION, -1.5 * rout, -vmax]);
                sp.hi.extend([1.0 - SPLIT_END_FRACTION, 1.5 * rout, vmax]);
            }
        }
        sp
    }

    /// A copy with its own workspace (for another thread), with or without
    /// the obstacle-peak variables (bounds reset to the defaults then).
    pub(super) fn fork(&self, splits: bool) -> StrategyProblem<'a> {
        let mut sp = StrategyProblem::new(self.ctx, self.kind, splits);
        if sp.splits == self.splits {
            sp.lo.clone_from(&self.lo);
            sp.hi.clone_from(&self.hi);
        }
        sp.sampling = self.sampling.clone();
        sp.continuous_crossing = self.continuous_crossing;
        sp.coarse = self.coarse;
        sp
    }

    /// Largest speed of `C` and of a via point (m/s).
    pub(super) fn vmax(&self) -> f64 {
        SPEED_PER_RADIUS * self.ctx.space.outer_radius() / self.ctx.duration
    }

    /// The path of the free variables `z`, `None` when they define none.
    pub(super) fn path(&self, z: &[f64]) -> Option<CmPath> {
        let t = self.ctx.duration;
        let a = self.ctx.a;
        let via = |from: [f64; 2], to: [f64; 2], k: usize| {
            let at = self.split_offset(k);
            self.splits
                .then(|| split(from, to, &z[at..at + SPLIT_VARS]))
                .flatten()
        };
        match self.kind {
            StrategyKind::Stay(p) => {
                let seg = CmSegment::new(
                    (a, [0.0; 2]),
                    (self.e, [0.0; 2]),
                    0.0,
                    t,
                    p,
                    via(a, self.e, 0),
                )?;
                Some(CmPath {
                    segments: vec![seg],
                    switch: None,
                })
            }
            StrategyKind::Switch(b) => {
                let (tc, c, vc) = self.crossing(b, z);
                let s1 = CmSegment::new(
                    (a, [0.0; 2]),
                    (c, vc),
                    0.0,
                    tc,
                    self.parities[0],
                    via(a, c, 0),
                )?;
                let s2 = CmSegment::new(
                    (c, vc),
                    (self.e, [0.0; 2]),
                    tc,
                    t - tc,
                    self.parities[1],
                    via(c, self.e, 1),
                )?;
                Some(CmPath {
                    segments: vec![s1, s2],
                    switch: Some(Switch {
                        boundary: b,
                        time: tc,
                        point: c,
                        tangent_speed: z[2],
                    }),
                })
            }
        }
    }

    /// `(t_C, C, ċ(C))` of the free variables `z` of a crossing of `b`.
    pub(super) fn crossing(&self, b: Boundary, z: &[f64]) -> (f64, [f64; 2], [f64; 2]) {
        let (tc, phi, v) = (z[0], z[1], z[2]);
        let r = self.ctx.space.radius(b);
        let (s, c) = phi.sin_cos();
        (tc, [r * c, r * s], [-v * s, v * c])
    }

    /// Index of sub-path `k`'s split variables in `z`.
    fn split_offset(&self, k: usize) -> usize {
        let plain = match self.kind {
            StrategyKind::Stay(_) => 0,
            StrategyKind::Switch(_) => PLAIN_SWITCH_VARS,
        };
        plain + k * SPLIT_VARS
    }

    /// The torque rows `1 − |τ_j|/τ_max,j` at one instant of a sub-path
    /// (`1` where the configuration is singular: the limit of the sampler
    /// is checked on the result instead).
    fn torque_rows(
        &self,
        limits: [f64; 2],
        parity: Parity,
        state: ([f64; 2], [f64; 2], [f64; 2]),
        sink: &mut dyn FnMut(f64) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let (c, cd, cdd) = state;
        let q = self.ctx.space.inverse_clamped(c, parity);
        let mut tau = [0.0; 2];
        if let Some((qd, qdd)) = joint_rates(self.ctx.space, q, cd, cdd) {
            let mut data = self.data.lock().unwrap_or_else(|e| e.into_inner());
            if rnea(self.ctx.model, &mut data, &q, &qd, &qdd, &mut tau).is_err() {
                tau = [f64::INFINITY; 2];
            }
        }
        for j in 0..2 {
            sink(1.0 - tau[j].abs() / limits[j])?;
        }
        ControlFlow::Continue(())
    }
}

/// The via point of a split: `u = (λ, y_B, v_yB)`, `x_B` at the fraction
/// `λ` between the ends' abscissae; no split when the ends share their
/// abscissa (the x-motion could not set the time at `B`).
pub(super) fn split(from: [f64; 2], to: [f64; 2], u: &[f64]) -> Option<(f64, f64, f64)> {
    if (to[0] - from[0]).abs() < 1e-6 {
        return None;
    }
    Some((from[0] + u[0] * (to[0] - from[0]), u[1], u[2]))
}

/// `(λ, y_B, v_yB)` reproducing the unsplit profile (the split at mid-x).
pub(super) fn no_split_guess(
    a: [f64; 2],
    va: [f64; 2],
    c: [f64; 2],
    vc: [f64; 2],
    t: f64,
) -> [f64; 3] {
    let x = BangBang::new_unchecked(a[0], va[0], c[0], vc[0], t);
    let y = BangBang::new_unchecked(a[1], va[1], c[1], vc[1], t);
    let xb = 0.5 * (a[0] + c[0]);
    let tb = x.time_at_position(xb).unwrap_or(t / 2.0);
    [0.5, y.position(tb), y.velocity(tb)]
}

/// Distance from the origin to the segment `[a, b]`.
pub(super) fn origin_segment_distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let len2 = d[0] * d[0] + d[1] * d[1];
    let t = if len2 > 0.0 {
        (-(a[0] * d[0] + a[1] * d[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a[0] + t * d[0]).hypot(a[1] + t * d[1])
}

impl MinimaxProblem for StrategyProblem<'_> {
    type Candidate = CmPath;

    fn dim(&self) -> usize {
        self.lo.len()
    }

    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (self.lo.clone(), self.hi.clone())
    }

    fn candidate(&self, z: &[f64]) -> Option<CmPath> {
        self.path(z)
    }

    fn phases(&self, path: &CmPath, out: &mut Vec<f64>) {
        for seg in &path.segments {
            seg.phase_peaks_squared(out);
        }
    }

    /// Rows, always in this order: per sub-path its samples (clearance,
    /// annulus, torque), its witness instants, its singular-margin rows;
    /// then the rows at `C`.
    fn constraints(
        &self,
        path: &CmPath,
        sink: &mut dyn FnMut(f64) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        self.rows_but(path, None, sink)
    }

    /// A split variable of one sub-path of a crossing enters its own
    /// sub-path's rows and the rows at `C`, never the other sub-path's
    /// (which is built from `t_C`, `C`, its tangent speed and its own
    /// split alone).
    fn rows_independent_of(&self, j: usize) -> Option<Range<usize>> {
        if !self.splits || !matches!(self.kind, StrategyKind::Switch(_)) {
            return None;
        }
        let k = j.checked_sub(PLAIN_SWITCH_VARS)? / SPLIT_VARS;
        Some(self.segment_row_range(1 - k.min(1)))
    }

    fn constraints_without(
        &self,
        path: &CmPath,
        skip: Range<usize>,
        sink: &mut dyn FnMut(f64) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let segment = (0..path.segments.len()).find(|&k| self.segment_row_range(k) == skip);
        match segment {
            Some(k) => self.rows_but(path, Some(k), sink),
            None => self.rows_but(path, None, &mut skipping_rows(skip, sink)),
        }
    }
}

impl StrategyProblem<'_> {
    /// Every row of `path` in order, but those of sub-path `skip`.
    fn rows_but(
        &self,
        path: &CmPath,
        skip: Option<usize>,
        sink: &mut dyn FnMut(f64) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let mut interval_bounds = Vec::with_capacity(self.sampling.samples);
        for k in 0..path.segments.len() {
            if Some(k) == skip {
                continue;
            }
            #[cfg(debug_assertions)]
            let mut count = 0;
            #[cfg(debug_assertions)]
            let sink = &mut |g| {
                count += 1;
                sink(g)
            };
            let flow = self.segment_rows(path, k, &mut interval_bounds, sink);
            #[cfg(debug_assertions)]
            if flow.is_continue() {
                let range = self.segment_row_range(k);
                debug_assert_eq!(count, range.end - range.start, "rows of sub-path {k}");
            }
            flow?;
        }
        self.crossing_rows(path, sink)
    }

    /// The indices of sub-path `k`'s rows among all rows (its rows come
    /// in sub-path order, before the rows at `C`): per interval a
    /// clearance row and an annulus row (none at `C`), per sample two
    /// torque rows with torque limits, per witness instant a clearance
    /// row (and its torque rows), and the singular-margin rows.
    fn segment_row_range(&self, k: usize) -> Range<usize> {
        let n = self.sampling.samples;
        let crossing = usize::from(matches!(self.kind, StrategyKind::Switch(_)));
        let torque = if self.ctx.options.torque_limits.is_some() {
            2
        } else {
            0
        };
        let count = |k: usize| {
            let witnesses = self.sampling.witnesses.get(k).map_or(0, Vec::len);
            let margin = if self.margin > 0.0 { n - crossing } else { 0 };
            n + (n - crossing) + torque * (n + 1) + witnesses * (1 + torque) + margin
        };
        let start: usize = (0..k).map(count).sum();
        start..start + count(k)
    }
}

impl StrategyProblem<'_> {
    /// The rows of sub-path `k` of `path`: per interval between the
    /// optimisation samples its clearance and annulus rows, per sample its
    /// torque rows, then the witness instants and the singular-margin rows
    /// (`interval_bounds`: a buffer for the annulus bounds).
    fn segment_rows(
        &self,
        path: &CmPath,
        k: usize,
        interval_bounds: &mut Vec<f64>,
        sink: &mut dyn FnMut(f64) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let n = self.sampling.samples;
        let last_segment = path.segments.len() - 1;
        let crossing = path.switch.is_some();
        let space = self.ctx.space;
        let limits = self.ctx.options.torque_limits;
        let seg = &path.segments[k];
        let dt = seg.duration / n as f64;
        let stray = seg.peak_acceleration() * dt * dt / 8.0;
        interval_bounds.clear();
        let mut prev: Option<OptSample> = None;
        for i in 0..=n {
            let tl = seg.duration * i as f64 / n as f64;
            let state = seg.state(tl);
            let here = OptSample::new(self, state.0, seg.parity);
            if let Some(before) = prev {
                let (first, last) = (k == 0 && i == 1, k == last_segment && i == n);
                sink(self.window_clearance(seg, i, &before, &here, first, last))?;
                // Inside the annulus on the whole interval: the path
                // strays from the chord between two samples by at most
                // a·Δt²/8, and the chord's distances to the circles are
                // exact. The intervals at C are covered by the curvature
                // rows.
                let outer = space.outer_radius() - before.radius.max(here.radius);
                let inner = origin_segment_distance(before.c, here.c) - space.inner_radius();
                let bound = outer.min(inner) - stray;
                interval_bounds.push(bound);
                let at_c = crossing && ((k == 0 && i == n) || (k == 1 && i == 1));
                if !at_c {
                    sink(bound + 1e-9)?;
                }
            }
            if let Some(limits) = limits {
                self.torque_rows(limits, seg.parity, state, sink)?;
            }
            prev = Some(here);
        }
        for &s in self
            .sampling
            .witnesses
            .get(k)
            .map_or(&[][..], Vec::as_slice)
        {
            let state = seg.state(s * seg.duration);
            sink(self.ctx.clearance(state.0, seg.parity) - CLEARANCE_MARGIN)?;
            if let Some(limits) = limits {
                self.torque_rows(limits, seg.parity, state, sink)?;
            }
        }
        self.margin_rows(k, crossing, interval_bounds, sink)
    }

    /// The rows at the crossing point `C` of `path` (none for a stay): the
    /// curvature away from the boundary on both sides, no change of a
    /// profile's acceleration next to `C`, and with `continuous_crossing`
    /// the continuity rows.
    fn crossing_rows(
        &self,
        path: &CmPath,
        sink: &mut dyn FnMut(f64) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let (Some(sw), Some(sides)) = (path.switch, path.crossing_states()) else {
            return ControlFlow::Continue(());
        };
        // Tangent at C, the path must curve away from the boundary on both
        // sides: r̈ = (c·c̈ + v²)/r ≥ 0 on the inner circle, ≤ 0 on the outer.
        let sign = match sw.boundary {
            Boundary::Inner => 1.0,
            Boundary::Outer => -1.0,
        };
        let r = self.ctx.space.radius(sw.boundary);
        let rdd = sides.map(|(c, cd, cdd)| {
            (c[0] * cdd[0] + c[1] * cdd[1] + cd[0] * cd[0] + cd[1] * cd[1]) / r
        });
        for side in rdd {
            // Strictly away: with r̈ → 0 the crossing joint velocity
            // √(r·r̈/(L1·L2)) vanishes and q̈ grows like |t − t_C|^(−1/2).
            sink(
                (sign * side - self.ctx.options.crossing_radial_acceleration) * CROSSING_ROW_SCALE,
            )?;
        }
        for gap in switch_gaps(path) {
            // A profile that changes its acceleration right next to C
            // jumps the joint velocities twice within that time (the joint
            // velocities at C follow r̈ on each side): a spike of q̈ the
            // samples would not even resolve.
            sink((gap - self.switch_gap).min(self.switch_gap) / self.switch_gap)?;
        }
        if self.continuous_crossing {
            crossing_continuity(path, sw, rdd, sink)?;
        }
        ControlFlow::Continue(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn origin_segment_distance_is_the_nearest_point_of_the_segment() {
        // The foot of the perpendicular inside the segment.
        assert!((origin_segment_distance([-1.0, 2.0], [1.0, 2.0]) - 2.0).abs() < 1e-15);
        // The foot outside: the nearer end.
        assert!((origin_segment_distance([3.0, 4.0], [6.0, 8.0]) - 5.0).abs() < 1e-15);
        // A point.
        assert!((origin_segment_distance([0.0, -3.0], [0.0, -3.0]) - 3.0).abs() < 1e-15);
        // Through the origin.
        assert_eq!(origin_segment_distance([-1.0, -1.0], [1.0, 1.0]), 0.0);
    }

    #[test]
    fn split_places_the_via_point_between_the_abscissae() {
        assert_eq!(
            split([1.0, 0.0], [3.0, 5.0], &[0.25, 0.7, -2.0]),
            Some((1.5, 0.7, -2.0))
        );
        assert_eq!(split([1.0, 0.0], [1.0, 5.0], &[0.5, 0.0, 0.0]), None);
    }
}
