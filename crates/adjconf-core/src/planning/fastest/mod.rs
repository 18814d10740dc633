//! The fastest trajectory of a plan (SPEC §4 c): the configuration space
//! says which way round the obstacles to go, local optimisation makes the
//! motion as fast as the torque, speed and joint limits and the clearance
//! allow.
//!
//! Stages, each in its own file:
//!
//! 1. `shortcut.rs`: the graph's path, shortcut by straight
//!    joint-space segments that keep the margin (the best polyline through
//!    the path's configurations, each segment timed rest to rest), and
//!    that polyline as a clamped cubic B-spline that follows it exactly
//!    (each corner a triple control point, where the curve stops).
//! 2. `timing.rs`: a curve timed by its own blend law and (when it does
//!    not stop on the way) by the time-optimal parameterisation; for the
//!    polyline these are the first candidates, feasible by construction.
//!    `trajectory.rs` is what a candidate is: a curve and a time law.
//! 3. `optimise.rs` with `problem.rs`: the minimum-time trajectory
//!    optimisation of that B-spline (free control points and duration;
//!    torques, joint speeds and clearance at samples, joint limits through
//!    the control points), solved by the project's SQP from the polyline
//!    (its QPs by the dual active-set method, `optim::dual_active_set`),
//!    with clearance rows added where the dense check finds a dip (as the
//!    step problem does). It runs beside stage 2 on the plan's threads.
//! 4. The optimised curve, timed both ways as in stage 2: the next
//!    candidates.
//! 5. `verify.rs`: the candidates are re-checked densely, fastest first
//!    (joint limits exactly, clearance by conservative advancement along
//!    the whole curve, torques and speeds on a grid 20× finer than the
//!    time law's); the first that passes is kept (so a slower one is
//!    checked only when every faster one failed), and it is used only
//!    when it beats the smoothed trajectory, so the plan's fastest time is
//!    never above the smoothed one (nor, therefore, the chain's).
//!
//! The time-optimal time law has a piecewise-constant path acceleration, so
//! the torques may switch abruptly (as any time-optimal motion's do); the
//! smoothed spline stays the choice with continuous torques.

mod optimise;
mod problem;
mod shortcut;
mod timing;
mod trajectory;
mod verify;

pub use self::trajectory::{FastestTiming, FastestTrajectory};

use self::optimise::optimise;
use self::shortcut::{polyline_spline, shortcut};
use self::timing::{fastest_verified, timed_candidates, Checked, Retimer};
use self::verify::{CurveClearances, MotionCheck};
use crate::algorithm::Data;
use crate::collision::Scene;
use crate::error::{check_nonnegative, Error, Result};
use crate::model::Model;
use crate::optim::SqpSettings;
use std::time::Instant;

/// Settings of the fastest trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct FastestSettings {
    /// Compute it at all (`false`: the plan's fastest trajectory is the
    /// smoothed one, and the report says so).
    pub enabled: bool,
    /// Control points of the B-spline on a single straight segment, ≥ 5;
    /// each corner of the shortcut polyline adds three.
    pub control_points: usize,
    /// Torque and speed samples of the optimisation per B-spline span, ≥ 2.
    pub samples_per_span: usize,
    /// Grid points of the time-optimal parameterisation, ≥ 10.
    pub grid_points: usize,
    /// Part–obstacle pairs farther than this (m) at a sample of the
    /// starting curve get no clearance row there; the dense check still
    /// covers them and adds rows where needed. (0.1 m: on the eleven
    /// benchmarks the fastest times are the same to 1e-7 s as with 0.15 m,
    /// so the rows of the pairs between did not bind, and the Panda's
    /// stage among obstacles costs 10 % less CPU.)
    pub activation_distance: f64,
    /// Weight `ε ≥ 0` of the smoothness term of the objective (see
    /// `problem.rs`): second differences of the control points.
    pub smoothness: f64,
    /// Clearance demanded above the margin at the optimisation's samples
    /// (m), so that the curve between samples keeps the margin itself.
    pub clearance_buffer: f64,
    /// Re-solves allowed when the dense check finds a clearance dip.
    pub extra_rounds: usize,
    /// The SQP's settings.
    pub sqp: SqpSettings,
}

impl Default for FastestSettings {
    fn default() -> Self {
        FastestSettings {
            enabled: true,
            control_points: 12,
            samples_per_span: 3,
            grid_points: 1000,
            activation_distance: 0.1,
            clearance_buffer: 0.002,
            smoothness: 1e-2,
            extra_rounds: 3,
            sqp: SqpSettings {
                max_iterations: 20,
                tol_stationarity: 1e-6,
                tol_feasibility: 1e-7,
                tol_complementarity: 1e-6,
                time_limit: 10.0,
                dual_active_set_qp: true,
                dual_active_set_warm_start: true,
                working_set_guess: false,
                ..SqpSettings::default()
            },
        }
    }
}

impl FastestSettings {
    /// Checks every field, naming the first bad one as `fastest.<field>`.
    pub fn validate(&self) -> Result<()> {
        // The upper bounds refuse sizes that would only exhaust memory or time.
        let within = |what: &str, v: usize, min: usize, max: usize| {
            if (min..=max).contains(&v) {
                Ok(())
            } else {
                Err(Error::invalid(
                    format!("fastest.{what}"),
                    format!("must be in [{min}, {max}], got {v}"),
                ))
            }
        };
        within("control_points", self.control_points, 5, 200)?;
        within("samples_per_span", self.samples_per_span, 2, 100)?;
        within("grid_points", self.grid_points, 10, 100_000)?;
        check_nonnegative("fastest.smoothness", self.smoothness)?;
        check_nonnegative("fastest.clearance_buffer", self.clearance_buffer)?;
        check_nonnegative("fastest.activation_distance", self.activation_distance)?;
        self.sqp.validate()
    }
}

/// The fastest trajectory of a plan, or why the smoothed one stands in.
#[derive(Debug, Clone, PartialEq)]
pub struct Fastest {
    /// The trajectory when it is used (faster than the smoothed one);
    /// `None` when the plan's fastest trajectory is the smoothed one.
    pub trajectory: Option<FastestTrajectory>,
    /// The best verified candidate's time (s), NaN when there was none.
    pub candidate_time: f64,
    /// Indices of the path configurations the shortcut kept.
    pub shortcut: Vec<usize>,
    /// SQP iterations over all rounds.
    pub iterations: usize,
    /// The used trajectory's largest torque ratio on the check grid (NaN
    /// when not used).
    pub torque_ratio: f64,
    /// The used trajectory's smallest clearance (m; ∞ without obstacles,
    /// NaN when not used).
    pub clearance: f64,
    /// What was done, or why the smoothed trajectory stands in.
    pub status: String,
    /// Wall time of this stage (s).
    pub seconds: f64,
}

impl Fastest {
    /// Whether the fastest trajectory is its own (not the smoothed one).
    pub fn used(&self) -> bool {
        self.trajectory.is_some()
    }

    /// The plan's fastest time given its smoothed time.
    pub fn time(&self, smoothed_time: f64) -> f64 {
        self.trajectory
            .as_ref()
            .map_or(smoothed_time, FastestTrajectory::duration)
    }

    fn stand_in(status: String) -> Self {
        Fastest {
            trajectory: None,
            candidate_time: f64::NAN,
            shortcut: Vec::new(),
            iterations: 0,
            torque_ratio: f64::NAN,
            clearance: f64::NAN,
            status,
            seconds: 0.0,
        }
    }
}

/// The fastest trajectory through the path `configs` of `model` among
/// `scene`'s obstacles with clearance `margin`, used when faster than
/// `smoothed_time` (the plan's smoothed trajectory). Never fails: what
/// goes wrong is the status.
pub fn fastest(
    model: &Model,
    scene: Option<&Scene>,
    margin: f64,
    configs: &[Vec<f64>],
    smoothed_time: f64,
    settings: &FastestSettings,
) -> Fastest {
    let started = Instant::now();
    let mut result = if !settings.enabled {
        Fastest::stand_in("not computed (switched off): the smoothed trajectory stands in".into())
    } else if configs.len() < 2 {
        Fastest::stand_in("not computed: no path".into())
    } else {
        search(model, scene, margin, configs, smoothed_time, settings)
            .unwrap_or_else(|e| Fastest::stand_in(format!("not used: {e}")))
    };
    result.seconds = started.elapsed().as_secs_f64();
    result
}

/// Stages 1–5 of the module docs.
fn search(
    model: &Model,
    scene: Option<&Scene>,
    margin: f64,
    configs: &[Vec<f64>],
    smoothed_time: f64,
    settings: &FastestSettings,
) -> Result<Fastest> {
    settings.validate()?;
    let mut data = Data::new(model);
    let check = MotionCheck { scene, margin };
    let Some((kept, _)) = shortcut(model, &mut data, &check, configs)? else {
        return Ok(Fastest::stand_in(
            "not used: consecutive path configurations are not joined by a collision-free straight segment"
                .into(),
        ));
    };
    let waypoints: Vec<&[f64]> = kept.iter().map(|&i| configs[i].as_slice()).collect();
    let initial = polyline_spline(model.dof(), &waypoints, settings.control_points)?;
    let timer = Retimer::new(model, settings.grid_points);

    // A curve that stops on the way (a polyline's corner: the curve's
    // tangent vanishes there) is not retimed time-optimally: at a grid point
    // where the path stands still its path acceleration is unconstrained,
    // and the discretised time law is no longer close to a feasible motion.
    // The polyline's candidates and the optimisation are independent: they
    // run side by side on the plan's threads.
    let (mut candidates, optimised) = rayon::join(
        || {
            timed_candidates(
                model,
                &timer,
                &initial,
                "shortcut polyline",
                kept.len() == 2,
            )
        },
        || optimise(model, scene, margin, &initial, settings, &mut data, &check),
    );
    let mut notes = Vec::new();
    let optimised = optimised?;
    let iterations = optimised.as_ref().map_or(0, |o| o.2);
    let mut curves = CurveClearances::default();
    match optimised {
        Some((path, clearance, _, sqp_status)) => {
            curves.record(&path, clearance);
            candidates.extend(timed_candidates(
                model,
                &timer,
                &path,
                "optimised curve",
                true,
            ));
            if !sqp_status.is_empty() {
                notes.push(sqp_status);
            }
        }
        None => notes.push("optimisation not started: the polyline cannot be timed".into()),
    }
    let best = fastest_verified(model, &check, &mut curves, candidates, &mut notes)?;
    Ok(outcome(
        best,
        kept,
        configs.len(),
        iterations,
        &notes,
        smoothed_time,
    ))
}

/// The stage's result from its best candidate (used only when faster than
/// `smoothed_time`), with a status that says what was done: the shortcut
/// (`kept` of `path_length` configurations), the SQP iterations and the
/// notes.
fn outcome(
    best: Option<Checked>,
    kept: Vec<usize>,
    path_length: usize,
    iterations: usize,
    notes: &[String],
    smoothed_time: f64,
) -> Fastest {
    let segments = kept.len() - 1;
    let summary = format!(
        "shortcut through {} of {path_length} path configurations ({segments} straight segment{}), {iterations} SQP iterations",
        kept.len(),
        if segments == 1 { "" } else { "s" }
    );
    let notes = if notes.is_empty() {
        String::new()
    } else {
        format!("; {}", notes.join("; "))
    };
    let Some((trajectory, verified)) = best else {
        let mut out = Fastest::stand_in(format!(
            "not used: no candidate passed the dense check; {summary}{notes}"
        ));
        out.shortcut = kept;
        out.iterations = iterations;
        return out;
    };
    let time = trajectory.duration();
    let mut out = Fastest {
        trajectory: None,
        candidate_time: time,
        shortcut: kept,
        iterations,
        torque_ratio: f64::NAN,
        clearance: f64::NAN,
        status: String::new(),
        seconds: 0.0,
    };
    if time < smoothed_time {
        out.status = format!("used: {time:.4} s; {summary}{notes}");
        out.torque_ratio = verified.torque_ratio;
        out.clearance = verified.clearance;
        out.trajectory = Some(trajectory);
    } else {
        out.status = format!(
            "not used: the best candidate takes {time:.4} s, no faster than the smoothed {smoothed_time:.4} s; {summary}{notes}"
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_settings_are_named_errors() {
        let bad = [
            FastestSettings {
                control_points: 4,
                ..Default::default()
            },
            FastestSettings {
                control_points: 10_000,
                ..Default::default()
            },
            FastestSettings {
                samples_per_span: 1,
                ..Default::default()
            },
            FastestSettings {
                grid_points: 3,
                ..Default::default()
            },
            FastestSettings {
                clearance_buffer: f64::NAN,
                ..Default::default()
            },
            FastestSettings {
                activation_distance: -1.0,
                ..Default::default()
            },
        ];
        for (settings, field) in bad.iter().zip([
            "fastest.control_points",
            "fastest.control_points",
            "fastest.samples_per_span",
            "fastest.grid_points",
            "fastest.clearance_buffer",
            "fastest.activation_distance",
        ]) {
            let e = settings.validate().unwrap_err().to_string();
            assert!(e.contains(field), "{e} does not name {field}");
        }
        assert!(FastestSettings::default().validate().is_ok());
    }
}
