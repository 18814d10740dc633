//! The step NLP's inequality rows that change from round to round: which
//! torque rows and which clearance rows `(pose, part, obstacle)` are in the
//! NLP, and when left-out ones come back ([`ActiveRows::readmit`]) or a dip
//! found by the dense check adds a pose ([`ActiveRows::add_dip`]). Each
//! kind of re-solve has its own counter and its own named reason.

use super::dense::motion_speeds;
use super::StepContext;
use crate::algorithm::{forward_kinematics, Data};
use crate::collision::{pair_clearance, PairClearance, PairStarts, Scene};
use crate::error::Result;
use crate::model::Model;
use crate::trajectory::{blend, TorqueSamples};

/// A torque row of the NLP: sample, joint, upper (true) or lower bound.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct TorqueRow {
    pub sample: usize,
    pub joint: usize,
    pub upper: bool,
    pub limit: f64,
    pub scale: f64,
}

impl TorqueRow {
    /// Every finite torque limit at every sample.
    pub(super) fn all(model: &Model, samples: usize) -> Vec<TorqueRow> {
        let mut rows = Vec::new();
        for sample in 0..samples {
            for (joint, j) in model.joints.iter().enumerate() {
                let [lo, hi] = j.torque_limits;
                let scale = [lo.abs(), hi.abs()]
                    .into_iter()
                    .filter(|v| v.is_finite())
                    .fold(0.0, f64::max)
                    .max(1e-3);
                for (upper, limit) in [(true, hi), (false, lo)] {
                    if limit.is_finite() {
                        rows.push(TorqueRow {
                            sample,
                            joint,
                            upper,
                            limit,
                            scale,
                        });
                    }
                }
            }
        }
        rows
    }

    /// How much of the limit the torques `a·u + g` use (1 = saturated).
    fn ratio(&self, samples: &TorqueSamples, u: f64) -> f64 {
        let i = self.sample * samples.dof + self.joint;
        let tau = samples.inertial[i] * u + samples.gravity[i];
        tau / self.limit
    }
}

/// A clearance row of the NLP: the clearance of robot part `part` to
/// obstacle `obstacle` at the pose `s` of the cubic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct ClearanceRow {
    pub s: f64,
    pub part: usize,
    pub obstacle: usize,
}

/// Torque rows using at least this share of their limit at the start (or
/// violated at a result) enter the NLP; the others cannot bind nearby, and
/// the final check of every sample catches any that would. (0.3 before: the
/// PUMA's gravity-loaded shoulder then brought every sample into the NLP,
/// each costing n + 2 tangent RNEA passes per derivative; 0.6 gave the same
/// results on the benchmark steps in ~30 % less time.)
const TORQUE_ROW_ACTIVATION: f64 = 0.6;
/// A torque row counts as violated above `1 +` this share of its limit.
const TORQUE_RELATIVE_TOLERANCE: f64 = 1e-9;

/// Clearance rows (pose, pair) whose clearance at the start guess exceeds the
/// margin by more than this (m) are left out of the NLP: a step moves every
/// significant point by at most `r_min/2`, so such a row is far from binding.
const CLEARANCE_ROW_ACTIVATION: f64 = 0.1;
/// A left-out clearance row comes back (and the NLP is solved again from the
/// result) when its clearance at a result is within this of the margin, so
/// an accepted result satisfies every left-out row with room to spare: a KKT
/// point of the NLP with the rows is then a KKT point of the NLP without them.
const CLEARANCE_ROW_RECHECK: f64 = 0.02;
/// Times left-out clearance rows may be brought back before all come back.
const CLEARANCE_ROW_ROUNDS: usize = 2;

/// Why a converged NLP is solved again.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Readmit {
    /// Left-out clearance rows came near the margin at the result.
    Clearance,
    /// Left-out torque rows are violated at the result.
    Torque,
}

/// The rows in the NLP and the counters of the re-solves.
pub(super) struct ActiveRows {
    /// Sample poses `s > 0` with clearance rows (plus dips).
    poses: Vec<f64>,
    /// Part–obstacle pairs near at the step's start (plus dips' pairs).
    pairs: Vec<(usize, usize)>,
    /// Clearance rows far above the margin, left out.
    left_out: Vec<ClearanceRow>,
    every_torque_row: Vec<TorqueRow>,
    torque: Vec<TorqueRow>,
    /// Readmissions of left-out clearance rows so far.
    clearance_rounds: usize,
    /// Extra rounds (torque rows added, dips) so far, at most `extra_rounds`.
    extra_rounds: usize,
}

impl ActiveRows {
    /// The rows of the first round: the nearby `pairs` (see
    /// [`nearby_pairs`]) at every sample pose, torque rows loaded at the
    /// start guess `q0` (torques of `q_from → q0` in `samples`, at `u0`),
    /// clearance rows not far above the margin along `q_from → q0`.
    pub fn new(
        ctx: &StepContext<'_>,
        data: &mut Data,
        samples: &TorqueSamples,
        q_from: &[f64],
        q0: &[f64],
        u0: f64,
        pairs: Vec<(usize, usize)>,
    ) -> Result<Self> {
        let settings = &ctx.settings;
        let ns = settings.torque_samples;
        let poses: Vec<f64> = (1..ns).map(|j| j as f64 / (ns - 1) as f64).collect();
        let every_torque_row = TorqueRow::all(ctx.model, ns);
        let torque = every_torque_row
            .iter()
            .copied()
            .filter(|r| r.ratio(samples, u0) >= TORQUE_ROW_ACTIVATION)
            .collect();
        let mut rows = ActiveRows {
            poses,
            pairs,
            left_out: Vec::new(),
            every_torque_row,
            torque,
            clearance_rounds: 0,
            extra_rounds: 0,
        };
        if let Some(scene) = ctx.scene {
            let every = rows.every_clearance_row();
            let left_out_above = settings.margin + CLEARANCE_ROW_ACTIVATION;
            let d = row_clearances(ctx.model, scene, data, q_from, q0, &every, left_out_above)?;
            rows.left_out = every
                .into_iter()
                .zip(d)
                .filter(|(_, d)| *d > settings.margin + CLEARANCE_ROW_ACTIVATION)
                .map(|(r, _)| r)
                .collect();
        }
        Ok(rows)
    }

    fn every_clearance_row(&self) -> Vec<ClearanceRow> {
        self.poses
            .iter()
            .flat_map(|&s| {
                self.pairs
                    .iter()
                    .map(move |&(part, obstacle)| ClearanceRow { s, part, obstacle })
            })
            .collect()
    }

    /// The clearance rows in the NLP, pose by pose.
    pub fn clearance(&self) -> Vec<ClearanceRow> {
        // The left-out rows, sorted, looked up by bisection (the plain
        // `contains` scan over hundreds of rows for each of hundreds of
        // rows was a few per cent of a Panda step).
        let key = |r: &ClearanceRow| (r.s.to_bits(), r.part, r.obstacle);
        let mut left_out: Vec<_> = self.left_out.iter().map(key).collect();
        left_out.sort_unstable();
        self.every_clearance_row()
            .into_iter()
            .filter(|r| left_out.binary_search(&key(r)).is_err())
            .collect()
    }

    /// The torque rows in the NLP.
    pub fn torque(&self) -> &[TorqueRow] {
        &self.torque
    }

    /// Extra rounds used so far (torque rows added, dips constrained).
    pub fn extra_rounds(&self) -> usize {
        self.extra_rounds
    }

    /// Whether the result `q` (at `u = 1/t²`) of a converged NLP must be
    /// solved again with more rows, and which: left-out clearance rows near
    /// the margin come back (those no longer far; all of them after
    /// [`CLEARANCE_ROW_ROUNDS`]); left-out torque rows it violates bring
    /// every loaded torque row in (at most `extra_rounds` times).
    pub fn readmit(
        &mut self,
        ctx: &StepContext<'_>,
        data: &mut Data,
        samples: &mut TorqueSamples,
        q_from: &[f64],
        q: &[f64],
        u: f64,
    ) -> Result<Option<Readmit>> {
        let margin = ctx.settings.margin;
        if let (Some(scene), false) = (ctx.scene, self.left_out.is_empty()) {
            // Both thresholds below are at most margin + CLEARANCE_ROW_ACTIVATION.
            let above = margin + CLEARANCE_ROW_ACTIVATION.max(CLEARANCE_ROW_RECHECK);
            let d = row_clearances(ctx.model, scene, data, q_from, q, &self.left_out, above)?;
            if d.iter().any(|d| *d < margin + CLEARANCE_ROW_RECHECK) {
                if self.clearance_rounds < CLEARANCE_ROW_ROUNDS {
                    self.left_out = self
                        .left_out
                        .iter()
                        .zip(d)
                        .filter(|(_, d)| *d > margin + CLEARANCE_ROW_ACTIVATION)
                        .map(|(r, _)| *r)
                        .collect();
                } else {
                    self.left_out.clear();
                }
                self.clearance_rounds += 1;
                return Ok(Some(Readmit::Clearance));
            }
        }
        samples.compute(ctx.model, data, q_from, q)?;
        let outside = |r: &&TorqueRow| !self.torque.contains(r);
        let violated = self
            .every_torque_row
            .iter()
            .filter(outside)
            .any(|r| r.ratio(samples, u) > 1.0 + TORQUE_RELATIVE_TOLERANCE);
        if violated && self.extra_rounds < ctx.settings.extra_rounds {
            self.extra_rounds += 1;
            let more: Vec<TorqueRow> = self
                .every_torque_row
                .iter()
                .filter(outside)
                .filter(|r| r.ratio(samples, u) >= TORQUE_ROW_ACTIVATION)
                .copied()
                .collect();
            self.torque.extend(more);
            return Ok(Some(Readmit::Torque));
        }
        Ok(None)
    }

    /// Constrains the pose `s` where the dense check found a dip (and its
    /// pair, if new), when an extra round is left; `false` when none is.
    pub fn add_dip(&mut self, ctx: &StepContext<'_>, s: f64, pair: Option<(usize, usize)>) -> bool {
        if self.extra_rounds >= ctx.settings.extra_rounds {
            return false;
        }
        self.extra_rounds += 1;
        self.poses.push(s);
        if let Some(pair) = pair {
            if !self.pairs.contains(&pair) {
                self.pairs.push(pair);
            }
        }
        true
    }
}

/// The part–obstacle pairs closer than the activation distance with the
/// robot placed (in `data`) at the step's start.
pub(super) fn nearby_pairs(ctx: &StepContext<'_>, data: &Data) -> Vec<(usize, usize)> {
    let mut pairs = Vec::new();
    if let Some(scene) = ctx.scene {
        // Every pair, obstacle and self-collision alike.
        for k in 0..scene.pair_count() {
            let (part, obstacle) = scene.pair(k);
            let near = |d: f64| d < ctx.settings.activation_distance;
            // A hull or box pair whose closed-form bound is not near is not
            // near either: no exact distance needed (the same pairs result).
            if scene.pair_has_polytope(part, obstacle)
                && !near(scene.pair_lower_bound(data, part, obstacle))
            {
                continue;
            }
            if near(pair_clearance(scene, data, part, obstacle).distance) {
                pairs.push((part, obstacle));
            }
        }
    }
    pairs
}

/// Walks `rows` along the cubic `q_from → q`, placing the robot (into
/// `data`, pose in `pose`) once per run of rows at the same `s`, and hands
/// each row's index, the row, `h(s)` and the placed robot to `visit`.
fn walk_rows(
    model: &Model,
    data: &mut Data,
    pose: &mut [f64],
    (q_from, q): (&[f64], &[f64]),
    rows: &[ClearanceRow],
    mut visit: impl FnMut(usize, &ClearanceRow, f64, &Data) -> Result<()>,
) -> Result<()> {
    let mut last_s = f64::NAN;
    let mut h = 0.0;
    for (r, row) in rows.iter().enumerate() {
        if row.s != last_s {
            h = blend(row.s).0;
            for k in 0..q.len() {
                pose[k] = q_from[k] + (q[k] - q_from[k]) * h;
            }
            forward_kinematics(model, data, pose)?;
            last_s = row.s;
        }
        visit(r, row, h, data)?;
    }
    Ok(())
}

/// [`walk_rows`] handing each row's index, `h(s)`, the placed robot and its
/// pair clearance to `visit`. A hull or box row's GJK starts from its
/// simplex at the last walk (`starts`, one per row of the caller's list, of
/// which `rows` begins at row `first`: the solver's iterates come at nearby
/// poses).
#[allow(clippy::too_many_arguments)]
pub(super) fn for_each_clearance_row(
    model: &Model,
    scene: &Scene,
    data: &mut Data,
    pose: &mut [f64],
    q_from: &[f64],
    q: &[f64],
    rows: &[ClearanceRow],
    (starts, first): (&mut PairStarts, usize),
    mut visit: impl FnMut(usize, f64, &Data, PairClearance) -> Result<()>,
) -> Result<()> {
    walk_rows(model, data, pose, (q_from, q), rows, |r, row, h, data| {
        let c = starts.pair_clearance(scene, data, first + r, row.part, row.obstacle);
        visit(r, h, data, c)
    })
}

/// The clearance of each row along the cubic `q_from → q`, or a lower
/// bound of it that already exceeds `above`: the callers only compare the
/// values with thresholds at most `above`, which such a bound passes
/// exactly as the clearance would. The bounds: for a hull or box pair, its
/// closed-form bound (the bounding spheres' first, a few flops); for any
/// pair evaluated at an earlier pose of the walk, that value less how far
/// its parts may have moved since (the lever bounds of the dense check,
/// `V·|h − h'|`: a signed distance is 1-Lipschitz in each solid's motion).
/// A pose whose rows are all carried above `above` is not placed at all.
fn row_clearances(
    model: &Model,
    scene: &Scene,
    data: &mut Data,
    q_from: &[f64],
    q: &[f64],
    rows: &[ClearanceRow],
    above: f64,
) -> Result<Vec<f64>> {
    let mut pose = vec![0.0; q.len()];
    let mut out = vec![f64::NAN; rows.len()];
    let (speed, self_speed) = motion_speeds(model, scene, q_from, q);
    let m = scene.obstacles().len();
    let pair_speed = |part: usize, obstacle: usize| {
        if obstacle < m {
            speed[part]
        } else {
            self_speed[obstacle - m]
        }
    };
    // Each pair's last value (exact or a lower bound) and its pose's h.
    let mut anchor = vec![(f64::NEG_INFINITY, 0.0); scene.pair_count()];
    let pair_index = |part: usize, obstacle: usize| {
        if obstacle < m {
            part * m + obstacle
        } else {
            scene.obstacle_pair_count() + (obstacle - m)
        }
    };
    let mut start = 0;
    while start < rows.len() {
        let s = rows[start].s;
        let end = start + rows[start..].iter().take_while(|r| r.s == s).count();
        let h = blend(s).0;
        // Rows whose carried bound already stands above `above`.
        let mut needed = false;
        for (r, row) in rows.iter().enumerate().take(end).skip(start) {
            let (d, at) = anchor[pair_index(row.part, row.obstacle)];
            let carried = d - pair_speed(row.part, row.obstacle) * (h - at).abs() - CARRIED_SLACK;
            if carried > above {
                out[r] = carried;
            } else {
                needed = true;
            }
        }
        if needed {
            for k in 0..q.len() {
                pose[k] = q_from[k] + (q[k] - q_from[k]) * h;
            }
            forward_kinematics(model, data, &pose)?;
            for (r, row) in rows.iter().enumerate().take(end).skip(start) {
                if !out[r].is_nan() {
                    continue;
                }
                let d = row_value(scene, data, row, above);
                anchor[pair_index(row.part, row.obstacle)] = (d, h);
                out[r] = d;
            }
        }
        start = end;
    }
    Ok(out)
}

/// A carried bound counts only when it exceeds `above` by this (m) as well:
/// far more than a kernel's rounding.
const CARRIED_SLACK: f64 = 1e-6;

/// Row `row`'s clearance at the pose in `data`, or, for a hull or box
/// pair whose closed-form bound exceeds `above`, that bound.
fn row_value(scene: &Scene, data: &Data, row: &ClearanceRow, above: f64) -> f64 {
    if scene.pair_has_polytope(row.part, row.obstacle) {
        // The bounding spheres' bound first (a few flops), the
        // bounding shapes' only when that is not above.
        let spheres = scene.distance_lower_bound(data, row.part, row.obstacle);
        let bound = if spheres > above {
            spheres
        } else {
            scene.pair_lower_bound(data, row.part, row.obstacle)
        };
        if bound > above {
            return bound;
        }
    }
    pair_clearance(scene, data, row.part, row.obstacle).distance
}
