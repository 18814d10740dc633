//! Stage 3 of the fastest trajectory: the minimum-time optimisation of the
//! shortcut polyline's B-spline (`problem.rs`) solved by the project's SQP,
//! with clearance rows added where the dense check finds a dip.

use super::problem::{ClearancePose, MinimumTimeProblem};
use super::timing::largest_blend_u;
use super::verify::{path_clearance, MotionCheck, PathClearance};
use super::FastestSettings;
use crate::algorithm::Data;
use crate::collision::{clearance, Clearances, Scene};
use crate::error::Result;
use crate::model::Model;
use crate::optim::Sqp;
use crate::trajectory::BSplinePath;

/// What stage 3 returns: the optimised curve, its dense clearance (the
/// last round's dip check, which the final check reuses), the SQP
/// iterations and a note on how the SQP ended (empty when it converged).
pub(super) type Optimised = (BSplinePath, PathClearance, usize, String);

/// Stage 3: the minimum-time optimisation from `initial`, or `None` when
/// the curve cannot be timed at a uniform speed (gravity alone over a
/// limit).
pub(super) fn optimise(
    model: &Model,
    scene: Option<&Scene>,
    margin: f64,
    initial: &BSplinePath,
    settings: &FastestSettings,
    data: &mut Data,
    check: &MotionCheck<'_>,
) -> Result<Option<Optimised>> {
    let samples = settings.samples_per_span * initial.spans() + 1;
    let sample_times: Vec<f64> = (0..samples)
        .map(|j| j as f64 / (samples - 1) as f64)
        .collect();
    let Some(u0) = largest_blend_u(model, data, initial, &sample_times)? else {
        return Ok(None);
    };
    let mut poses = initial_clearance_poses(model, data, scene, initial, samples, settings)?;
    let sqp = Sqp::new(settings.sqp.clone())?;
    let mut x: Option<Vec<f64>> = None;
    let mut iterations = 0;
    for round in 0..=settings.extra_rounds {
        let problem = MinimumTimeProblem::new(
            model,
            scene,
            margin + settings.clearance_buffer,
            initial,
            u0,
            settings.smoothness,
            samples,
            poses,
        );
        let x0 = x.take().unwrap_or_else(|| problem.start(initial));
        let result = sqp.solve(&problem, &x0)?;
        iterations += result.iterations;
        let path = problem.path(&result.x);
        let note = if result.status.is_converged() {
            String::new()
        } else {
            format!(
                "the SQP ended with {:?} after {} iterations",
                result.status, result.iterations
            )
        };
        let along = path_clearance(model, data, check, &path)?;
        match (along.dip, scene) {
            (Some((s, _)), Some(scene)) if round < settings.extra_rounds => {
                poses = problem.into_clearance_poses();
                poses.push(clearance_pose(model, data, scene, &path, s, settings)?);
                x = Some(result.x);
            }
            _ => return Ok(Some((path, along, iterations, note))),
        }
    }
    unreachable!("the last round returns")
}

/// Clearance rows at every sample of the starting curve for the pairs
/// closer than the activation distance there.
fn initial_clearance_poses(
    model: &Model,
    data: &mut Data,
    scene: Option<&Scene>,
    path: &BSplinePath,
    samples: usize,
    settings: &FastestSettings,
) -> Result<Vec<ClearancePose>> {
    let Some(scene) = scene else {
        return Ok(Vec::new());
    };
    let mut poses = Vec::new();
    for j in 0..samples {
        let pose = clearance_pose(
            model,
            data,
            scene,
            path,
            j as f64 / (samples - 1) as f64,
            settings,
        )?;
        if !pose.pairs.is_empty() {
            poses.push(pose);
        }
    }
    Ok(poses)
}

/// The clearance rows at `path(s)`: the pairs closer than the activation
/// distance there (at least the closest one).
fn clearance_pose(
    model: &Model,
    data: &mut Data,
    scene: &Scene,
    path: &BSplinePath,
    s: f64,
    settings: &FastestSettings,
) -> Result<ClearancePose> {
    let n = model.dof();
    let (mut q, mut c1, mut c2) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let basis = path.basis(s);
    path.evaluate_with(&basis, &mut q, &mut c1, &mut c2);
    let mut out = Clearances::new(scene);
    clearance(model, data, scene, &q, &mut out)?;
    let mut pairs: Vec<usize> = (0..out.pairs.len())
        .filter(|&k| out.pairs[k].distance < settings.activation_distance)
        .collect();
    if pairs.is_empty() {
        if let Some(k) = (0..out.pairs.len())
            .min_by(|&a, &b| out.pairs[a].distance.total_cmp(&out.pairs[b].distance))
        {
            pairs.push(k);
        }
    }
    Ok(ClearancePose { basis, pairs })
}

#[cfg(test)]
mod tests {
    use super::super::shortcut::polyline_spline;
    use super::*;
    use crate::optim::recording;
    use crate::scenario::{builtin, Scenario};

    /// The fastest stage's own QPs, recorded while its SQP runs on the UR5
    /// and Panda benchmarks (92 variables, about a thousand rows, dense
    /// BFGS Hessians): each solved warm from the previous one's active
    /// rows gives the cold start's step and multipliers to 1e-9 of their
    /// size, and once the active sets settle with a fraction of the cold
    /// start's changes of the active set.
    #[test]
    fn warm_started_fastest_stage_qps_give_the_cold_solution() {
        for name in ["panda_obstacles", "ur5_free"] {
            let text = builtin().iter().find(|(n, _)| *n == name).unwrap().1;
            let scenario = Scenario::from_toml_str(text, None).unwrap();
            let spec = scenario.task.as_ref().unwrap();
            let task = spec.plan_task(&scenario.solver);
            let scene = scenario.scene().unwrap();
            let scene = (scene.pair_count() > 0).then_some(&scene);
            let model = &scenario.model;
            let mut settings = task.fastest.clone();
            settings.sqp.max_iterations = 8;
            settings.extra_rounds = 0;
            let waypoints = [spec.start.as_slice(), spec.goal.as_slice()];
            let initial =
                polyline_spline(model.dof(), &waypoints, settings.control_points).unwrap();
            let margin = task.step.margin;
            let check = MotionCheck { scene, margin };
            let mut data = Data::new(model);
            recording::start();
            let optimised = optimise(model, scene, margin, &initial, &settings, &mut data, &check);
            let qps = recording::take();
            assert!(optimised.unwrap().is_some(), "{name}");
            let replays = recording::replay(&qps);
            let answered: Vec<_> = replays.iter().flatten().collect();
            assert!(
                answered.len() >= 8,
                "{name}: {} of {} QPs",
                answered.len(),
                qps.len()
            );
            let (mut warm, mut cold) = (0, 0);
            for (k, r) in answered.iter().enumerate() {
                assert!(
                    r.step_difference <= 1e-9 * r.step_size.max(1.0)
                        && r.multiplier_difference <= 1e-9 * r.multiplier_size.max(1.0),
                    "{name} QP {k}: {r:?}"
                );
                if k > 0 {
                    assert!(r.started_warm, "{name} QP {k}: {r:?}");
                    warm += r.changes.0;
                    cold += r.changes.1;
                }
            }
            assert!(2 * warm < cold, "{name}: {warm} changes warm, {cold} cold");
        }
    }
}
