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
