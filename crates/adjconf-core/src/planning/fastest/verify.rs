//! The dense re-verification of the fastest trajectory, and the motion
//! checks its stages share.
//!
//! A candidate counts only when, checked independently of how it was
//! found: its whole curve stays within the joint limits (each span's exact
//! extrema); its clearance along the whole curve, by conservative
//! advancement span by span, stays at or above the margin (the tolerances
//! of every edge of the graph); and its torques and joint speeds hold the
//! limits on a time grid [`CHECK_PER_INTERVAL`] times finer than the
//! time-optimal parameterisation's own grid, where the time law is exact.
//! The clearance along a curve is a function of the curve alone (the same
//! advancement from the same start, deterministic), so it is computed once
//! per curve ([`CurveClearances`]) and shared by the curve's time laws and
//! the optimisation's last dip check, which runs this very check.

use super::FastestTrajectory;
use crate::algorithm::{rnea, Data};
use crate::collision::{
    motion_clearance, piece_clearance, MotionOptions, MotionProfile, PairClearance, Scene,
    ADVANCEMENT_RELATIVE, ADVANCEMENT_TOLERANCE, CLEARANCE_TOLERANCE,
};
use crate::error::Result;
use crate::model::Model;
use crate::trajectory::scaling::ratio_of;
use crate::trajectory::BSplinePath;

/// Torque and speed samples per grid interval of the time law in the
/// final check (10× is the least the SPEC allows; the time law is exact,
/// so this costs a few milliseconds).
pub(crate) const CHECK_PER_INTERVAL: usize = 20;

/// Relative tolerance of the torque and speed limits in the final check.
const LIMIT_TOLERANCE: f64 = 1e-9;

/// The obstacles and the clearance to keep from them.
#[derive(Debug, Clone, Copy)]
pub(crate) struct MotionCheck<'a> {
    /// The obstacles (`None`: free space).
    pub scene: Option<&'a Scene>,
    /// Clearance margin δ (m).
    pub margin: f64,
}

impl MotionCheck<'_> {
    fn options(&self) -> MotionOptions {
        MotionOptions {
            tolerance: ADVANCEMENT_TOLERANCE,
            relative_tolerance: ADVANCEMENT_RELATIVE,
            level: self.margin,
            stop_below: self.floor(),
            ..MotionOptions::default()
        }
    }

    /// The smallest clearance accepted.
    pub fn floor(&self) -> f64 {
        self.margin - CLEARANCE_TOLERANCE
    }
}

/// Whether the straight joint-space segment `a → b` keeps the margin along
/// its whole length.
pub(crate) fn segment_clearance_ok(
    model: &Model,
    data: &mut Data,
    check: &MotionCheck<'_>,
    a: &[f64],
    b: &[f64],
) -> Result<bool> {
    let Some(scene) = check.scene else {
        return Ok(true);
    };
    let along = motion_clearance(
        model,
        data,
        scene,
        a,
        b,
        MotionProfile::Straight,
        &check.options(),
    )?;
    Ok(along.complete && along.distance >= check.floor())
}

/// The smallest clearance along a B-spline path and, when it is below the
/// margin, where (`s`) and for which pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PathClearance {
    /// The smallest clearance found (m; ∞ without obstacles).
    pub distance: f64,
    /// The first place below the margin, if any.
    pub dip: Option<(f64, PairClearance)>,
    /// Whether the check covered the whole path.
    pub complete: bool,
}

/// The clearance along the whole of `path`, span by span.
pub(crate) fn path_clearance(
    model: &Model,
    data: &mut Data,
    check: &MotionCheck<'_>,
    path: &BSplinePath,
) -> Result<PathClearance> {
    let mut result = PathClearance {
        distance: f64::INFINITY,
        dip: None,
        complete: true,
    };
    let Some(scene) = check.scene else {
        return Ok(result);
    };
    let options = check.options();
    let spans = path.spans() as f64;
    path.for_each_piece(|i, piece| {
        let along = piece_clearance(model, data, scene, piece, &options)?;
        result.distance = result.distance.min(along.distance);
        if along.distance < check.floor() {
            if let Some(pair) = along.pair {
                result.dip = Some(((i as f64 + along.s) / spans, pair));
            }
            return Ok(false);
        }
        if !along.complete {
            result.complete = false;
            return Ok(false);
        }
        Ok(true)
    })?;
    Ok(result)
}

/// What the final check measured on an accepted trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Verified {
    /// The largest torque ratio on the check grid.
    pub torque_ratio: f64,
    /// The largest joint speed ratio `|q̇|/q̇_max` on the check grid (0
    /// without speed limits).
    pub speed_ratio: f64,
    /// The smallest clearance along the whole curve (m).
    pub clearance: f64,
}

/// The clearance of each curve checked so far: a curve's clearance does
/// not depend on its time law, so the two timings of one curve (and the
/// optimisation's last dip check of it) share one dense check. A curve
/// counts as the same only when its control points are equal bit for bit.
#[derive(Debug, Default)]
pub(crate) struct CurveClearances {
    curves: Vec<(BSplinePath, PathClearance)>,
}

impl CurveClearances {
    /// Records `clearance`, the [`path_clearance`] of `path` under the
    /// check that [`verify`] is given.
    pub fn record(&mut self, path: &BSplinePath, clearance: PathClearance) {
        if self.find(path).is_none() {
            self.curves.push((path.clone(), clearance));
        }
    }

    fn find(&self, path: &BSplinePath) -> Option<PathClearance> {
        self.curves
            .iter()
            .find(|(known, _)| known == path)
            .map(|(_, clearance)| *clearance)
    }

    /// The clearance of `path`: recorded, or checked now (and recorded).
    fn of(
        &mut self,
        model: &Model,
        data: &mut Data,
        check: &MotionCheck<'_>,
        path: &BSplinePath,
    ) -> Result<PathClearance> {
        if let Some(known) = self.find(path) {
            return Ok(known);
        }
        let clearance = path_clearance(model, data, check, path)?;
        self.curves.push((path.clone(), clearance));
        Ok(clearance)
    }
}

/// The final, independent check of a candidate (see the module docs):
/// `Ok(Ok(verified))`, or `Ok(Err(why))` when it fails. Its curve's
/// clearance comes from `curves` when that curve was checked before.
pub(crate) fn verify(
    model: &Model,
    data: &mut Data,
    check: &MotionCheck<'_>,
    curves: &mut CurveClearances,
    trajectory: &FastestTrajectory,
) -> Result<std::result::Result<Verified, String>> {
    let ranges = trajectory.path.ranges()?;
    for (k, ([lo, hi], joint)) in ranges.iter().zip(&model.joints).enumerate() {
        let [qlo, qhi] = joint.limits;
        if *lo < qlo - 1e-12 || *hi > qhi + 1e-12 {
            return Ok(Err(format!(
                "joint {k} ('{}') reaches [{lo:.4}, {hi:.4}] rad, outside its limits [{qlo}, {qhi}]",
                joint.name
            )));
        }
    }
    // The clearance and the torques are independent checks: side by side
    // (the clearance only when this curve has not been checked yet).
    let (clearance, ratios) = match curves.find(&trajectory.path) {
        Some(known) => (Ok(known), limit_ratios(model, trajectory)),
        None => rayon::join(
            || curves.of(model, data, check, &trajectory.path),
            || limit_ratios(model, trajectory),
        ),
    };
    let clearance = clearance?;
    if let Some((s, pair)) = clearance.dip {
        return Ok(Err(format!(
            "its clearance {:.4} m is below the margin {} m at s = {s:.4} (part {} against obstacle {})",
            pair.distance, check.margin, pair.part, pair.obstacle
        )));
    }
    if !clearance.complete {
        return Ok(Err(
            "the dense collision check did not cover the whole path".into(),
        ));
    }
    let (torque_ratio, speed_ratio) = ratios?;
    if torque_ratio > 1.0 + LIMIT_TOLERANCE {
        return Ok(Err(format!(
            "a torque reaches {torque_ratio:.6} of its limit between the optimiser's samples"
        )));
    }
    if speed_ratio > 1.0 + LIMIT_TOLERANCE {
        return Ok(Err(format!(
            "a joint speed reaches {speed_ratio:.6} of its limit"
        )));
    }
    Ok(Ok(Verified {
        torque_ratio,
        speed_ratio,
        clearance: clearance.distance,
    }))
}

/// The largest torque ratio `|τ|/τ_max` and joint speed ratio
/// `|q̇|/q̇_max` of `trajectory` on the check grid (plain RNEA), the grid
/// split in chunks over the threads.
fn limit_ratios(model: &Model, trajectory: &FastestTrajectory) -> Result<(f64, f64)> {
    use rayon::prelude::*;
    let times = trajectory.check_times(CHECK_PER_INTERVAL);
    let chunk = times
        .len()
        .div_ceil(4 * rayon::current_num_threads())
        .max(64);
    times
        .par_chunks(chunk)
        .map(|times| {
            let mut data = Data::new(model);
            let n = model.dof();
            let (mut q, mut qd, mut qdd, mut tau) =
                (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            let (mut torque_ratio, mut speed_ratio) = (0.0f64, 0.0f64);
            for &t in times {
                trajectory.state(t, &mut q, &mut qd, &mut qdd);
                rnea(model, &mut data, &q, &qd, &qdd, &mut tau)?;
                torque_ratio = torque_ratio.max(ratio_of(model, &tau));
                for (k, joint) in model.joints.iter().enumerate() {
                    if joint.velocity_limit.is_finite() {
                        speed_ratio = speed_ratio.max(qd[k].abs() / joint.velocity_limit);
                    }
                }
            }
            Ok((torque_ratio, speed_ratio))
        })
        .try_reduce(|| (0.0, 0.0), |a, b| Ok((a.0.max(b.0), a.1.max(b.1))))
}
