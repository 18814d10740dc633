//! URDF velocity limits in the trajectory timings: the rest-to-rest cubic's
//! closed form (peak velocity 1.5·|Δq|/t), the TOPP (x = ṡ² ≤ (v/|q'|)² at
//! each grid point) and the spline timing; the PUMA (no velocity limits)
//! is unchanged.

use adjconf::algorithm::Data;
use adjconf::model::Model;
use adjconf::trajectory::{
    minimum_time, time_optimal, time_spline, RestToRestCubic, SplineTiming, StraightPath,
    ToppSettings, TorqueSamples,
};

const FROM: [f64; 6] = [0.0, -1.5, 1.0, -1.0, 0.5, 0.0];
const TO: [f64; 6] = [3.0, -1.0, 2.0, 0.5, 2.5, 4.0];

#[test]
fn the_cubic_minimum_time_honours_velocity_limits() {
    let model = Model::ur5();
    let mut data = Data::new(&model);
    let mut samples = TorqueSamples::new(21, 6).unwrap();
    samples.compute(&model, &mut data, &FROM, &TO).unwrap();
    let t = minimum_time(&model, &samples).unwrap();
    // The closed form: t ≥ 1.5·|Δq_k| / v_k for every joint.
    let needed = model
        .joints
        .iter()
        .zip(FROM.iter().zip(&TO))
        .map(|(j, (a, b))| 1.5 * (b - a).abs() / j.velocity_limit)
        .fold(0.0, f64::max);
    assert!(t.time >= needed * (1.0 - 1e-12), "{} < {needed}", t.time);
    // The UR5's 150 N·m motors are fast: here the velocity limit binds, and
    // the peak velocity (s = ½) of the binding joint is its limit exactly.
    let k = t.velocity_binding.expect("a velocity limit binds");
    assert!((t.time - needed).abs() < 1e-12 * needed);
    let (mut q, mut qd, mut qdd) = ([0.0; 6], [0.0; 6], [0.0; 6]);
    RestToRestCubic {
        from: &FROM,
        to: &TO,
    }
    .sample(0.5, t.time, &mut q, &mut qd, &mut qdd);
    for (i, j) in model.joints.iter().enumerate() {
        assert!(qd[i].abs() <= j.velocity_limit * (1.0 + 1e-12));
    }
    assert!((qd[k].abs() - model.joints[k].velocity_limit).abs() < 1e-9);
    // No velocity limits (PUMA): the torque-only result.
    let puma = Model::puma560();
    let from = [-0.50, 1.07, -3.21, 0.0, 0.3, 0.0];
    let to = [-0.1047, 0.5886, -2.8502, -0.8, 1.3, 0.6];
    let mut data = Data::new(&puma);
    samples.compute(&puma, &mut data, &from, &to).unwrap();
    let t = minimum_time(&puma, &samples).unwrap();
    assert!(t.velocity_binding.is_none() && t.binding.is_some());
}

#[test]
fn the_topp_honours_velocity_limits_at_every_grid_point() {
    use adjconf::trajectory::JointPath;
    let model = Model::ur5();
    let mut data = Data::new(&model);
    let path = StraightPath::new(&model, &FROM, &TO).unwrap();
    let timing = time_optimal(&model, &mut data, &path, &ToppSettings::default()).unwrap();
    let (mut q, mut dq, mut ddq) = ([0.0; 6], [0.0; 6], [0.0; 6]);
    let mut tightest: f64 = 0.0;
    for (s, sd) in timing.s.iter().zip(&timing.sd) {
        path.evaluate(*s, &mut q, &mut dq, &mut ddq);
        for (k, j) in model.joints.iter().enumerate() {
            let ratio = dq[k].abs() * sd / j.velocity_limit;
            assert!(ratio <= 1.0 + 1e-9, "joint {k} at s = {s}: {ratio}");
            tightest = tightest.max(ratio);
        }
    }
    // The limit is reached (the motion is velocity-bound, as for the cubic).
    assert!(tightest > 0.999, "{tightest}");
}

#[test]
fn the_spline_timing_honours_velocity_limits_between_its_samples_too() {
    let model = Model::ur5();
    let mut data = Data::new(&model);
    let mid: Vec<f64> = FROM
        .iter()
        .zip(&TO)
        .map(|(a, b)| 0.5 * (a + b) + 0.2)
        .collect();
    let points = [FROM.to_vec(), mid, TO.to_vec()];
    let timed = time_spline(
        &model,
        &mut data,
        &points,
        &[1.0, 1.0],
        &SplineTiming::default(),
    )
    .unwrap();
    // Far denser than the timing's own samples: the speed's peak inside a
    // piece (where q̈ changes sign) lies between them.
    let per_piece = 20 * SplineTiming::default().check_samples;
    let (mut q, mut qd, mut qdd) = ([0.0; 6], [0.0; 6], [0.0; 6]);
    let mut tightest: f64 = 0.0;
    for piece in timed.spline.pieces() {
        for i in 0..=per_piece {
            piece
                .sample(i as f64 / per_piece as f64, &mut q, &mut qd, &mut qdd)
                .unwrap();
            for (k, j) in model.joints.iter().enumerate() {
                let ratio = qd[k].abs() / j.velocity_limit;
                assert!(ratio <= 1.0 + 1e-9, "joint {k}: {ratio}");
                tightest = tightest.max(ratio);
            }
        }
    }
    assert!(tightest > 0.99, "{tightest}");
}

/// The step NLP holds a velocity row per joint (the cubic's peak velocity
/// `1.5·|Δq|/t` in closed form): with the UR5's velocity limits cut to
/// 0.25 rad/s, so that they bind, the step optimises the true motion time.
/// Solved without the limits (torques alone) and then timed under them, the
/// same step ends with a larger objective (seed eq. 11, same weights); the
/// step's own time honours every limit.
#[test]
fn the_step_nlp_honours_velocity_limits() {
    use adjconf::planning::{solve_adjacent, StepContext};
    use adjconf::scenario::{builtin, Scenario};
    let (_, text) = builtin().iter().find(|(n, _)| *n == "ur5_free").unwrap();
    let scenario = Scenario::from_toml_str(text, None).unwrap();
    let task = scenario.task.as_ref().unwrap().plan_task(&scenario.solver);
    let mut slow = scenario.model.clone();
    for j in &mut slow.joints {
        j.velocity_limit = 0.25;
    }
    let mut free = scenario.model.clone();
    for j in &mut free.joints {
        j.velocity_limit = f64::INFINITY;
    }
    let ctx = StepContext::new(&slow, None, task.step.clone()).unwrap();
    let ctx_free = StepContext::new(&free, None, task.step.clone()).unwrap();
    let mut data = Data::new(&slow);
    let (q_from, q_goal) = (task.start.clone(), task.goal.clone());
    let from = ctx.tracked_position(&mut data, &q_from).unwrap();
    let mut samples = TorqueSamples::new(21, 6).unwrap();
    let w = task.step.weights[0];
    let mut compared = 0;
    for axis in 0..3 {
        let mut target = from;
        target[axis] += 0.06;
        let r = solve_adjacent(&ctx, &q_from, &target, &q_goal).unwrap();
        let r_free = solve_adjacent(&ctx_free, &q_from, &target, &q_goal).unwrap();
        assert!(
            r.converged() && r_free.converged(),
            "{:?} {:?}",
            r.status,
            r_free.status
        );
        let needed = q_from
            .iter()
            .zip(&r.q)
            .map(|(a, b)| 1.5 * (b - a).abs() / 0.25)
            .fold(0.0, f64::max);
        assert!(r.time >= needed * (1.0 - 1e-9), "{} < {needed}", r.time);
        // The torque-only step timed under the velocity limits.
        samples
            .compute(&slow, &mut data, &q_from, &r_free.q)
            .unwrap();
        let t = minimum_time(&slow, &samples).unwrap().time;
        let retimed = r_free.objective - w * r_free.time * r_free.time + w * t * t;
        assert!(
            r.objective < retimed - 1e-6,
            "axis {axis}: objective {} with the rows, {retimed} without",
            r.objective
        );
        compared += 1;
    }
    assert_eq!(compared, 3);
}
