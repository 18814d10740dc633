//! The smoothed trajectory of SPEC §4(b): one C² spline through the path's
//! configurations, timed as fast as the torque limits allow
//! ([`time_spline`]), checked for collision densely along its whole length,
//! and used only when it is no slower than the chain of rest-to-rest cubics
//! (a). Otherwise the plan says why and its smoothed trajectory is (a)
//! itself, so it is never worse than (a).

use super::step::StepContext;
use crate::algorithm::Data;
use crate::collision::{
    piece_clearance, MotionOptions, Scene, ADVANCEMENT_RELATIVE, ADVANCEMENT_TOLERANCE,
    CLEARANCE_TOLERANCE,
};
use crate::error::Result;
use crate::model::Model;
use crate::trajectory::spline_time::time_spline_every_sample;
use crate::trajectory::{time_spline, CubicSpline, SplineTiming, TimedSpline};
use std::time::Instant;

/// The smoothed trajectory of a plan and why it is or is not used.
#[derive(Debug, Clone, PartialEq)]
pub struct Smoothing {
    /// The spline when it is used; `None` when the smoothed trajectory is
    /// the chain of rest-to-rest cubics.
    pub spline: Option<CubicSpline>,
    /// The time of the candidate spline (s), NaN when none could be timed.
    pub candidate_time: f64,
    /// The candidate's largest torque ratio on its check grid (NaN when none).
    pub torque_ratio: f64,
    /// The candidate's smallest clearance along its whole length (m): ∞
    /// without obstacles, NaN when not checked.
    pub clearance: f64,
    /// `"used"`, or why the spline is not used.
    pub status: String,
    /// Wall time of the smoothing (s).
    pub seconds: f64,
}

impl Smoothing {
    /// Whether the smoothed trajectory is the spline.
    pub fn used(&self) -> bool {
        self.spline.is_some()
    }

    /// The smoothed trajectory's time given the path time (a): the
    /// spline's when it is used, else (a)'s.
    pub fn time(&self, path_time: f64) -> f64 {
        match &self.spline {
            Some(s) => s.duration(),
            None => path_time,
        }
    }

    fn rejected(status: String) -> Self {
        Smoothing {
            spline: None,
            candidate_time: f64::NAN,
            torque_ratio: f64::NAN,
            clearance: f64::NAN,
            status,
            seconds: 0.0,
        }
    }
}

/// The smoothed trajectory through `configs` (a path of `ctx.model`'s
/// configurations), whose rest-to-rest edges take `edge_times` (also the
/// spline's starting intervals), among `ctx.scene`'s obstacles with
/// `ctx.settings.margin`. Never fails: what goes wrong is the status.
pub fn smooth(ctx: &StepContext<'_>, configs: &[Vec<f64>], edge_times: &[f64]) -> Smoothing {
    smooth_timed_by(ctx, configs, edge_times, time_spline)
}

/// [`smooth`] with the spline timed by
/// [`time_spline_every_sample`](crate::trajectory::spline_time::time_spline_every_sample),
/// the timing as it was before its search stopped at the first deciding
/// sample: the same result, bit for bit (the equivalence test's reference).
#[doc(hidden)]
pub fn smooth_every_sample(
    ctx: &StepContext<'_>,
    configs: &[Vec<f64>],
    edge_times: &[f64],
) -> Smoothing {
    smooth_timed_by(ctx, configs, edge_times, time_spline_every_sample)
}

/// How the spline is timed: [`time_spline`] or its reference.
type Timing = fn(&Model, &mut Data, &[Vec<f64>], &[f64], &SplineTiming) -> Result<TimedSpline>;

fn smooth_timed_by(
    ctx: &StepContext<'_>,
    configs: &[Vec<f64>],
    edge_times: &[f64],
    timing: Timing,
) -> Smoothing {
    let started = Instant::now();
    let mut result = if configs.len() < 2 {
        Smoothing::rejected("not used: no path".into())
    } else {
        candidate(ctx, configs, edge_times, timing)
            .unwrap_or_else(|e| Smoothing::rejected(format!("not used: {e}")))
    };
    result.seconds = started.elapsed().as_secs_f64();
    result
}

/// Times the spline, then rejects it when slower than (a) or colliding.
fn candidate(
    ctx: &StepContext<'_>,
    configs: &[Vec<f64>],
    edge_times: &[f64],
    timing: Timing,
) -> Result<Smoothing> {
    let model = ctx.model;
    let mut data = Data::new(model);
    let timed = timing(
        model,
        &mut data,
        configs,
        edge_times,
        &SplineTiming::default(),
    )?;
    let mut result = Smoothing {
        spline: None,
        candidate_time: timed.time,
        torque_ratio: timed.torque_ratio,
        clearance: f64::INFINITY,
        status: String::new(),
        seconds: 0.0,
    };
    let path_time: f64 = edge_times.iter().sum();
    if timed.time > path_time {
        result.status = format!(
            "not used: the spline takes {:.4} s, more than the {path_time:.4} s of the rest-to-rest chain",
            timed.time
        );
        return Ok(result);
    }
    if let Some(scene) = ctx.scene {
        let margin = ctx.settings.margin;
        let (clearance, why) = spline_clearance(model, &mut data, scene, &timed.spline, margin)?;
        result.clearance = clearance;
        if let Some(why) = why {
            result.status = format!("not used: {why}");
            return Ok(result);
        }
    }
    result.status = "used".into();
    result.spline = Some(timed.spline);
    Ok(result)
}

/// The smallest clearance along the whole spline, each piece by
/// conservative advancement (the same tolerances as every edge of (a)),
/// and why it is not acceptable, if it is not.
fn spline_clearance(
    model: &Model,
    data: &mut Data,
    scene: &Scene,
    spline: &CubicSpline,
    margin: f64,
) -> Result<(f64, Option<String>)> {
    let floor = margin - CLEARANCE_TOLERANCE;
    let options = MotionOptions {
        tolerance: ADVANCEMENT_TOLERANCE,
        relative_tolerance: ADVANCEMENT_RELATIVE,
        level: margin,
        stop_below: floor,
        ..MotionOptions::default()
    };
    let mut smallest = f64::INFINITY;
    for (i, piece) in spline.pieces().enumerate() {
        let along = piece_clearance(model, data, scene, &piece, &options)?;
        smallest = smallest.min(along.distance);
        let t = spline.knots()[i] + along.s * piece.duration();
        if along.distance < floor {
            let pair = along
                .pair
                .map_or(String::new(), |p| format!(" ({})", scene.describe_pair(&p)));
            let why = format!(
                "the spline's clearance {:.4} m is below the margin {margin} m at t = {t:.4} s{pair}",
                along.distance
            );
            return Ok((smallest, Some(why)));
        }
        if !along.complete {
            let why = format!(
                "the dense collision check of piece {i} stopped after {} poses",
                along.poses
            );
            return Ok((smallest, Some(why)));
        }
    }
    Ok((smallest, None))
}
