//! The two time laws of a candidate curve (its own blend law at the
//! largest uniform speed, and the time-optimal parameterisation), each
//! checked densely before it may be kept.

use super::problem::timed_basis;
use super::trajectory::{blend_times, FastestTiming, FastestTrajectory, BLEND_CHECK_TIMES};
#[cfg(doc)]
use super::verify::CHECK_PER_INTERVAL;
use super::verify::{verify, CurveClearances, MotionCheck, Verified};
use crate::algorithm::{rnea_split, Data};
use crate::error::{Error, Result};
use crate::model::Model;
use crate::trajectory::scaling::largest_u;
use crate::trajectory::{time_optimal, BSplinePath, ToppSettings};

/// A candidate trajectory, timed but not yet checked, or the note that
/// says why it could not be timed.
pub(super) type Timed = std::result::Result<FastestTrajectory, String>;

/// A candidate that passed the dense check, with what the check measured.
pub(super) type Checked = (FastestTrajectory, Verified);

/// `path` (called `what` in the notes) timed by its own blend law and,
/// when `retime`, time-optimally: the two timings run side by side.
pub(super) fn timed_candidates(
    model: &Model,
    timer: &Retimer,
    path: &BSplinePath,
    what: &str,
    retime: bool,
) -> Vec<(String, Timed)> {
    let candidate = |optimal: bool| -> (String, Timed) {
        let mut data = Data::new(model);
        let (law, timed) = if optimal {
            ("time-optimally", timer.time(&mut data, path))
        } else {
            ("its own time law", blend_timing(model, &mut data, path))
        };
        let name = format!("{what} timed {law}");
        let timed = timed.map_err(|e| format!("{name}: not timed ({e})"));
        (name, timed)
    };
    if !retime {
        return vec![candidate(false)];
    }
    let (blend, optimal) = rayon::join(|| candidate(false), || candidate(true));
    vec![blend, optimal]
}

/// The fastest of `candidates` (named, in a fixed order) that passes the
/// dense check, the first of equals: they are checked fastest first, so
/// the slower ones are checked only when a faster one fails (a curve's
/// clearance once, in `curves`). The notes of the untimed and the rejected
/// go to `notes`.
pub(super) fn fastest_verified(
    model: &Model,
    check: &MotionCheck<'_>,
    curves: &mut CurveClearances,
    candidates: Vec<(String, Timed)>,
    notes: &mut Vec<String>,
) -> Result<Option<Checked>> {
    let mut timed = Vec::new();
    for (name, candidate) in candidates {
        match candidate {
            Ok(trajectory) => timed.push((name, trajectory)),
            Err(note) => notes.push(note),
        }
    }
    // Stable: equal durations keep their order.
    timed.sort_by(|a, b| a.1.duration().total_cmp(&b.1.duration()));
    let mut data = Data::new(model);
    for (name, trajectory) in timed {
        match verify(model, &mut data, check, curves, &trajectory)? {
            Ok(verified) => return Ok(Some((trajectory, verified))),
            Err(why) => notes.push(format!("{name}: rejected ({why})")),
        }
    }
    Ok(None)
}

/// The time-optimal parameterisation of a candidate curve, on a model
/// whose torque limits are tightened by [`TOPP_SAFETY`] so that the final
/// check passes on the true limits with room to spare. Its own check of
/// the torques between grid points (which tightens the limits where they
/// are exceeded) samples [`TOPP_CHECK_PER_INTERVAL`] times per interval:
/// enough to find the excess, which is smooth within an interval, while
/// the final check samples [`CHECK_PER_INTERVAL`] times. Its even grid holds
/// every knot of the curve (at least `grid_points` points, a whole number
/// per span), so the torque's corners at the knots fall on grid points,
/// where the dense check samples both sides.
pub(super) struct Retimer {
    strict: Model,
    grid_points: usize,
}

/// Relative tightening of the torque limits for the time-optimal timing.
const TOPP_SAFETY: f64 = 1e-5;

/// Samples per grid interval of the time-optimal parameterisation's own
/// torque check.
const TOPP_CHECK_PER_INTERVAL: usize = 4;

/// Most retimings with tightened speed limits (see [`Retimer::time`]).
const MAX_SPEED_TIGHTENINGS: usize = 3;

impl Retimer {
    pub(super) fn new(model: &Model, grid_points: usize) -> Self {
        let mut strict = model.clone();
        for joint in &mut strict.joints {
            joint.torque_limits = joint.torque_limits.map(|l| l * (1.0 - TOPP_SAFETY));
            joint.velocity_limit *= 1.0 - TOPP_SAFETY;
        }
        Retimer {
            strict,
            grid_points,
        }
    }

    /// The time-optimal timing of `path`. The parameterisation bounds the
    /// joint speeds at its grid points only; between them (constant path
    /// acceleration, a curving tangent) a speed-limited joint can exceed
    /// its limit by a relative 1e-5 to 1e-4, and the final check would
    /// reject the candidate. So the speeds are measured at
    /// [`TOPP_CHECK_PER_INTERVAL`] samples per interval (the excess is
    /// smooth within an interval, largest near its middle, which the
    /// samples hold) and, when one exceeds the strict limit, the speed
    /// limits are tightened by the excess and the path timed again (at
    /// most [`MAX_SPEED_TIGHTENINGS`] times); the final check, on a grid
    /// [`CHECK_PER_INTERVAL`] times finer than the time law's, still decides.
    pub(super) fn time(&self, data: &mut Data, path: &BSplinePath) -> Result<FastestTrajectory> {
        let spans = path.spans();
        let per_span = (self.grid_points - 1).div_ceil(spans).max(1);
        let settings = ToppSettings {
            grid_points: spans * per_span + 1,
            check_per_interval: TOPP_CHECK_PER_INTERVAL,
            max_tightenings: 5,
            ..ToppSettings::default()
        };
        // With speed limits, the first timing only measures the speed
        // excess: without the dense torque check and its tightening rounds,
        // which change the path speed only where a torque binds, not where
        // a speed does.
        let probe_settings = ToppSettings {
            check_per_interval: 0,
            max_tightenings: 0,
            ..settings
        };
        let mut probe = self
            .strict
            .joints
            .iter()
            .any(|j| j.velocity_limit.is_finite());
        let mut tightened: Option<Model> = None;
        let mut round = 0;
        loop {
            let model = tightened.as_ref().unwrap_or(&self.strict);
            let round_settings = if probe { &probe_settings } else { &settings };
            let timing = time_optimal(model, data, path, round_settings)?;
            let trajectory = FastestTrajectory {
                path: path.clone(),
                timing: FastestTiming::TimeOptimal(timing),
            };
            let ratio = speed_ratio(&self.strict, &trajectory);
            if !probe && (ratio <= 1.0 || round == MAX_SPEED_TIGHTENINGS) {
                return Ok(trajectory);
            }
            probe = false;
            if ratio > 1.0 {
                // Tighten by the excess (the speed between grid points
                // scales with the limit), a little more so that the next
                // round usually passes (as the torque rounds do).
                let model = tightened.get_or_insert_with(|| self.strict.clone());
                for joint in &mut model.joints {
                    joint.velocity_limit *= (1.0 - TOPP_SAFETY) / ratio;
                }
                round += 1;
            }
        }
    }
}

/// The largest joint speed ratio `|q̇|/q̇_max` of `trajectory` against
/// `model`'s speed limits (the strict ones), [`TOPP_CHECK_PER_INTERVAL`]
/// samples per interval of its time law (0 without limits).
fn speed_ratio(model: &Model, trajectory: &FastestTrajectory) -> f64 {
    if model.joints.iter().all(|j| !j.velocity_limit.is_finite()) {
        return 0.0;
    }
    let n = model.dof();
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut ratio = 0.0f64;
    for t in trajectory.check_times(TOPP_CHECK_PER_INTERVAL) {
        trajectory.state(t, &mut q, &mut qd, &mut qdd);
        for (v, joint) in qd.iter().zip(&model.joints) {
            if joint.velocity_limit.is_finite() {
                ratio = ratio.max(v.abs() / joint.velocity_limit);
            }
        }
    }
    ratio
}

/// `path` run along the blend law as fast as the torque and speed limits
/// allow at the times of its dense check (the closed form of SPEC §3),
/// less [`TOPP_SAFETY`] so that the dense check passes between samples.
fn blend_timing(model: &Model, data: &mut Data, path: &BSplinePath) -> Result<FastestTrajectory> {
    let times = blend_times(path.spans(), BLEND_CHECK_TIMES);
    let u = largest_blend_u(model, data, path, &times)?.ok_or_else(|| Error::Infeasible {
        what: "fastest".into(),
        reason: "gravity alone exceeds a torque limit on the curve".into(),
    })?;
    Ok(FastestTrajectory {
        path: path.clone(),
        timing: FastestTiming::Blend {
            duration: 1.0 / (u * (1.0 - 2.0 * TOPP_SAFETY)).sqrt(),
        },
    })
}

/// The largest `u = 1/T²` of the blend law along `path` at the unit
/// `times` (the closed form of SPEC §3, and the speed
/// limits `u·ċ² ≤ q̇_max²`), or `None` when gravity alone exceeds a limit
/// or nothing moves.
pub(super) fn largest_blend_u(
    model: &Model,
    data: &mut Data,
    path: &BSplinePath,
    times: &[f64],
) -> Result<Option<f64>> {
    let n = model.dof();
    let samples = times.len();
    let (mut q, mut c1, mut c2) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut a, mut g) = (vec![0.0; samples * n], vec![0.0; samples * n]);
    let mut u_speed = f64::INFINITY;
    for (j, &tau) in times.iter().enumerate() {
        let basis = timed_basis(path, tau);
        path.evaluate_with(&basis, &mut q, &mut c1, &mut c2);
        rnea_split(
            model,
            data,
            &q,
            &c1,
            &c2,
            &mut a[j * n..(j + 1) * n],
            &mut g[j * n..(j + 1) * n],
        )?;
        for (k, joint) in model.joints.iter().enumerate() {
            if joint.velocity_limit.is_finite() && c1[k] != 0.0 {
                u_speed = u_speed.min((joint.velocity_limit / c1[k]).powi(2));
            }
        }
    }
    let Ok(bound) = largest_u(model, &a, &g) else {
        return Ok(None);
    };
    let u = bound.u.min(u_speed);
    Ok((u.is_finite() && u > 0.0).then_some(u))
}

#[cfg(test)]
mod tests {
    use super::super::shortcut::polyline_spline;
    use super::*;

    #[test]
    fn polylines_are_timed_and_pass_the_dense_check() {
        let model = Model::puma560();
        let mut data = Data::new(&model);
        let a = [0.0, 0.7854, -3.1416, 0.0, 0.7854, 0.0];
        let b = [0.3, 0.6, -3.0, 0.0, 0.7, 0.0];
        let c = [0.6, 0.5, -2.9, 0.0, 0.6, 0.0];
        let check = MotionCheck {
            scene: None,
            margin: 0.0,
        };
        // With a corner: along the blend law (the curve stops at the corner).
        let corner = polyline_spline(6, &[&a, &b, &c], 12).unwrap();
        let timed = blend_timing(&model, &mut data, &corner).unwrap();
        let verified = verify(
            &model,
            &mut data,
            &check,
            &mut CurveClearances::default(),
            &timed,
        )
        .unwrap();
        assert!(verified.is_ok(), "{verified:?}");
        // A straight segment, time-optimally: within 1 % of the straight
        // line's own time-optimal timing on a fine grid (the same curve,
        // parameterised unevenly, so the grid's discretisation differs).
        let line = polyline_spline(6, &[&a, &c], 12).unwrap();
        let timed = Retimer::new(&model, 1000).time(&mut data, &line).unwrap();
        let verified = verify(
            &model,
            &mut data,
            &check,
            &mut CurveClearances::default(),
            &timed,
        )
        .unwrap();
        assert!(verified.is_ok(), "{verified:?}");
        let straight = crate::trajectory::StraightPath::new(&model, &a, &c).unwrap();
        let reference = time_optimal(
            &model,
            &mut data,
            &straight,
            &ToppSettings {
                grid_points: 1000,
                ..Default::default()
            },
        )
        .unwrap()
        .duration();
        assert!(
            timed.duration() <= 1.01 * reference,
            "{} vs {reference}",
            timed.duration()
        );
        assert!(
            timed.duration() >= 0.99 * reference,
            "{} vs {reference}",
            timed.duration()
        );
    }
}
