//! The smoothed trajectory of SPEC §4(b) on every public PUMA 560
//! benchmark: no slower than the chain of rest-to-rest cubics, and, when
//! used, re-checked independently of the planner: it passes the path's
//! configurations, its torques stay within the limits on a grid 16 times
//! denser than the planner's check grid, its joints within their limits,
//! and it is collision-free on poses spaced so finely that no part moves
//! more than 0.1 mm between two of them. And the fallback: a spline slower
//! than the chain, outside the joint limits or colliding is not used.

use crate::common::{edge_times, spline_torque_ratio};
use adjconf::algorithm::{forward_kinematics, point_position, Data};
use adjconf::collision::{
    min_clearance, motion_clearance, MotionOptions, MotionProfile, Obstacle, Scene,
};
use adjconf::model::Model;
use adjconf::planning::smooth::smooth_every_sample;
use adjconf::planning::{plan, smooth, AdjacentSettings, Plan, Smoothing, StepContext};
use adjconf::scenario::{builtin, Scenario};
use adjconf::trajectory::spline_time::time_spline_every_sample;
use adjconf::trajectory::{time_spline, SplineTiming};

/// Torque ratio allowed above 1 on the 16 × denser re-sampling: the timing
/// saturates exactly on its check grid (256 samples per piece); between
/// those samples a torque can only exceed its sampled maximum by about
/// `(Δt)²/8 · |τ̈|`: measured at most 2e-7 above 1 on these scenes.
const DENSE_TORQUE_EPSILON: f64 = 1e-6;

/// Re-checks a used spline independently of the planner's own checks;
/// returns (dense torque ratio, sampled minimum clearance).
fn verify_spline(scenario: &Scenario, plan: &Plan) -> (f64, f64) {
    let model = &scenario.model;
    let spline = plan.smoothing.spline.as_ref().unwrap();
    let n = model.dof();
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    // Through the path's configurations, at rest at both ends.
    let configs = plan.path_configurations();
    assert_eq!(spline.knots().len(), configs.len());
    for (t, c) in spline.knots().iter().zip(&configs) {
        spline.evaluate(*t, &mut q, &mut qd, &mut qdd).unwrap();
        for (a, b) in q.iter().zip(c) {
            assert!((a - b).abs() < 1e-9, "{}: misses a waypoint", scenario.name);
        }
    }
    for t in [0.0, spline.duration()] {
        spline.evaluate(t, &mut q, &mut qd, &mut qdd).unwrap();
        assert!(
            qd.iter().all(|v| v.abs() < 1e-12),
            "{}: not at rest",
            scenario.name
        );
    }
    let per_piece = 16 * SplineTiming::default().check_samples;
    let ratio = spline_torque_ratio(model, spline, per_piece);
    assert!(
        ratio <= 1.0 + DENSE_TORQUE_EPSILON,
        "{}: dense torque ratio {ratio}",
        scenario.name
    );
    // Poses so close that the joints move by at most 1e-4 rad in total
    // (Σ|Δq_j|) between two of them, so no point of the arm (within 1 m of
    // every axis) moves more than 0.1 mm; checked with the plain clearance
    // query.
    let scene = scenario.scene().unwrap();
    let mut data = Data::new(model);
    let mut smallest = f64::INFINITY;
    let mut speed: f64 = 0.0; // the largest Σ|q̇_j|, sampled finely
    for k in 0..=20_000 {
        spline
            .evaluate(
                spline.duration() * k as f64 / 20_000.0,
                &mut q,
                &mut qd,
                &mut qdd,
            )
            .unwrap();
        speed = speed.max(qd.iter().map(|v| v.abs()).sum());
    }
    let dt = 5e-5 / speed;
    let (mut t, mut prev) = (0.0, configs[0].clone());
    loop {
        spline.evaluate(t, &mut q, &mut qd, &mut qdd).unwrap();
        for (x, joint) in q.iter().zip(&model.joints) {
            assert!(
                *x >= joint.limits[0] && *x <= joint.limits[1],
                "{}: joint '{}' at {x} leaves its limits at t = {t}",
                scenario.name,
                joint.name
            );
        }
        let moved: f64 = q.iter().zip(&prev).map(|(a, b)| (a - b).abs()).sum();
        assert!(moved <= 1e-4, "{}: step of {moved} rad", scenario.name);
        prev.copy_from_slice(&q);
        if let Some(c) = min_clearance(model, &mut data, &scene, &q, f64::NEG_INFINITY).unwrap() {
            smallest = smallest.min(c.distance);
        }
        if t >= spline.duration() {
            break;
        }
        t = (t + dt).min(spline.duration());
    }
    (ratio, smallest)
}

#[test]
fn smoothed_trajectory_is_no_slower_than_the_cubic_chain_on_every_puma_benchmark() {
    let mut rows = Vec::new();
    for (name, text) in builtin().iter().filter(|(n, _)| n.starts_with("puma560")) {
        let scenario = Scenario::from_toml_str(text, None).unwrap();
        let plan = scenario.plan(&|_, _| {}).unwrap();
        let r = &plan.report;
        assert!(r.goal_reached, "{name}");
        assert!(
            r.smoothed_path_time <= r.path_time,
            "{name}: smoothed {} > {}",
            r.smoothed_path_time,
            r.path_time
        );
        assert_eq!(r.smoothing_used, plan.smoothing.used());
        let (ratio, clearance) = if plan.smoothing.used() {
            let margin = scenario.task.as_ref().unwrap().margin;
            let (ratio, clearance) = verify_spline(&scenario, &plan);
            assert!(
                clearance >= margin - 2e-4,
                "{name}: the spline comes within {clearance} m of an obstacle"
            );
            (ratio, clearance)
        } else {
            assert_eq!(r.smoothed_path_time, r.path_time, "{name}");
            (f64::NAN, f64::NAN)
        };
        rows.push(format!(
            "{name:<26} path {:.4} s  smoothed {:.4} s ({:.1} %)  {}  dense ratio − 1 = {:.1e}  clearance {clearance:.4}  {:.1} ms  [{}]",
            r.path_time,
            r.smoothed_path_time,
            100.0 * r.smoothed_path_time / r.path_time,
            if r.smoothing_used { "used" } else { "NOT used" },
            ratio - 1.0,
            1e3 * r.smoothing_seconds,
            r.smoothing_status
        ));
    }
    eprintln!("{}", rows.join("\n"));
}

/// A corner in joint space (joint 1, then joint 2) and its rest-to-rest
/// edge times: the chain of cubics runs along the corner, the spline
/// overshoots it.
fn corner(model: &Model) -> (Vec<Vec<f64>>, Vec<f64>) {
    let a = vec![-0.50, 1.07, -3.21, 0.0, 0.3, 0.0];
    let mut b = a.clone();
    b[0] += 1.2;
    let mut c = b.clone();
    c[1] -= 0.5;
    let configs = vec![a, b, c];
    let times = edge_times(model, &configs, 21);
    (configs, times)
}

#[test]
fn a_spline_slower_than_the_chain_or_outside_the_limits_is_not_used() {
    let model = Model::puma560();
    let (configs, times) = corner(&model);
    let ctx = StepContext::new(&model, None, AdjacentSettings::default()).unwrap();
    let used = smooth(&ctx, &configs, &times);
    assert!(used.used(), "{}", used.status);
    assert!(used.candidate_time < times.iter().sum::<f64>());
    // Claim a chain ten times faster than it is: the spline is slower.
    let fast: Vec<f64> = times.iter().map(|t| 0.1 * t).collect();
    let slower = smooth(&ctx, &configs, &fast);
    assert!(
        !slower.used() && slower.status.contains("more than"),
        "{}",
        slower.status
    );
    assert!(slower.candidate_time > fast.iter().sum::<f64>());
    assert_eq!(
        slower.time(0.5),
        0.5,
        "the smoothed time is then the chain's"
    );
    // A joint limit just above the corner: the spline overshoots it.
    let mut tight = Model::puma560();
    tight.joints[0].limits[1] = configs[1][0] + 1e-9;
    let ctx = StepContext::new(&tight, None, AdjacentSettings::default()).unwrap();
    let outside = smooth(&ctx, &configs, &times);
    assert!(
        !outside.used() && outside.status.contains("outside the limits"),
        "{}",
        outside.status
    );
    // No path, or a path the spline cannot take, is a status, not an error.
    assert!(smooth(&ctx, &configs[..1], &[]).status.contains("no path"));
    assert!(smooth(&ctx, &configs, &times[..1])
        .status
        .contains("intervals"));
}

#[test]
fn a_colliding_spline_is_not_used_and_the_plan_falls_back_to_the_chain() {
    let model = Model::puma560();
    let (configs, times) = corner(&model);
    let mut data = Data::new(&model);
    let timed = time_spline(
        &model,
        &mut data,
        &configs,
        &times,
        &SplineTiming::default(),
    )
    .unwrap();
    // A 1 cm sphere at the tool tip where the spline strays farthest from
    // the tool tip's path along the chain (its cubics run along the straight
    // segments between the waypoints).
    let tool = model.point("tool").unwrap();
    let tip = |q: &[f64], data: &mut Data| {
        forward_kinematics(&model, data, q).unwrap();
        point_position(data, tool.body, &tool.at)
    };
    let mut chain_tips = Vec::new();
    for w in configs.windows(2) {
        for k in 0..=2000 {
            let s = k as f64 / 2000.0;
            let q: Vec<f64> = w[0]
                .iter()
                .zip(&w[1])
                .map(|(a, b)| a + (b - a) * s)
                .collect();
            chain_tips.push(tip(&q, &mut data));
        }
    }
    let spline = &timed.spline;
    let (mut q, mut qd, mut qdd) = (vec![0.0; 6], vec![0.0; 6], vec![0.0; 6]);
    let (mut farthest, mut centre) = (0.0, chain_tips[0]);
    for k in 0..=2000 {
        spline
            .evaluate(
                spline.duration() * k as f64 / 2000.0,
                &mut q,
                &mut qd,
                &mut qdd,
            )
            .unwrap();
        let x = tip(&q, &mut data);
        let d = chain_tips
            .iter()
            .map(|c| (c - x).norm())
            .fold(f64::INFINITY, f64::min);
        if d > farthest {
            (farthest, centre) = (d, x);
        }
    }
    assert!(
        farthest > 0.06,
        "the spline strays only {farthest} m from the chain"
    );
    let sphere = Obstacle::Sphere {
        center: centre,
        radius: 0.01,
    };
    let scene = Scene::new(&model, &[sphere]).unwrap();
    // The chain of cubics misses the sphere.
    for w in configs.windows(2) {
        let c = motion_clearance(
            &model,
            &mut data,
            &scene,
            &w[0],
            &w[1],
            MotionProfile::Cubic,
            &MotionOptions::default(),
        )
        .unwrap();
        assert!(
            c.distance > 0.0,
            "the chain hits the sphere: {}",
            c.distance
        );
    }
    let ctx = StepContext::new(&model, Some(&scene), AdjacentSettings::default()).unwrap();
    let smoothing = smooth(&ctx, &configs, &times);
    assert!(!smoothing.used(), "{}", smoothing.status);
    assert!(
        smoothing.status.contains("clearance") && smoothing.clearance < 0.0,
        "{}",
        smoothing.status
    );
    assert!((smoothing.candidate_time - timed.time).abs() < 1e-12);

    // In a plan, the smoothed trajectory is then the chain itself.
    let scenario = Scenario::from_toml_str(
        builtin()
            .iter()
            .find(|(n, _)| *n == "puma560_free")
            .unwrap()
            .1,
        None,
    )
    .unwrap();
    let mut plan = scenario.plan(&|_, _| {}).unwrap();
    assert!(plan.smoothing.used());
    let spline_samples = plan.smoothed_trajectory(&model, 0.01).unwrap();
    assert!((spline_samples.t.last().unwrap() - plan.report.smoothed_path_time).abs() < 1e-12);
    assert_eq!(
        plan.smoothed_knot_times(),
        plan.smoothing.spline.as_ref().unwrap().knots()
    );
    plan.smoothing = smoothing;
    let chain = plan.trajectory(&model, 0.01).unwrap();
    assert_eq!(plan.smoothed_trajectory(&model, 0.01).unwrap(), chain);
    let knots = plan.smoothed_knot_times();
    assert_eq!(knots.len(), plan.path_edge_times.len() + 1);
    assert!((knots.last().unwrap() - plan.report.path_time).abs() < 1e-12);
    assert!(plan.smoothed_trajectory(&model, 0.0).is_err());
}

/// Every output of the timing and of the smoothing, bit for bit (all but
/// the wall time).
fn assert_same_smoothing(label: &str, got: &Smoothing, want: &Smoothing) {
    assert_eq!(got.spline, want.spline, "{label}: spline");
    for (what, a, b) in [
        ("candidate_time", got.candidate_time, want.candidate_time),
        ("torque_ratio", got.torque_ratio, want.torque_ratio),
        ("clearance", got.clearance, want.clearance),
    ] {
        assert_eq!(a.to_bits(), b.to_bits(), "{label}: {what} {a} vs {b}");
    }
    assert_eq!(got.status, want.status, "{label}: status");
}

/// The timing's search stops evaluating a shape at the first sample that
/// proves it no faster; on every PUMA 560 benchmark's path it returns what
/// evaluating every sample of every shape returns (the reference kept for
/// this comparison): the same spline, time, torque ratio, binding, shape
/// count, and so the same smoothing. Also with velocity limits that bind
/// (the peak-speed bounds of the search) and with a position limit the
/// spline's overshoot meets (shapes rejected before any dynamics).
#[test]
fn smoothing_stopping_at_the_first_violation_equals_evaluating_every_sample() {
    let mut compared = 0;
    for (name, text) in builtin().iter().filter(|(n, _)| n.starts_with("puma560")) {
        let scenario = Scenario::from_toml_str(text, None).unwrap();
        let mut task = scenario.task.as_ref().unwrap().plan_task(&scenario.solver);
        task.fastest.enabled = false;
        let scene = scenario.scene().unwrap();
        let scene = (!scenario.obstacles.is_empty()).then_some(&scene);
        let model = &scenario.model;
        let planned = plan(model, scene, &task, &|_, _| {}).unwrap();
        let configs = planned.path_configurations();
        let edges = &planned.path_edge_times;
        let ctx = StepContext::new(model, scene, task.step.clone()).unwrap();
        let reference = smooth_every_sample(&ctx, &configs, edges);
        assert!(reference.used(), "{name}: {}", reference.status);
        assert_same_smoothing(name, &planned.smoothing, &reference);
        assert_same_smoothing(name, &smooth(&ctx, &configs, edges), &reference);

        let mut variants = vec![(name.to_string(), model.clone())];
        let mut slow = model.clone();
        for joint in &mut slow.joints {
            joint.velocity_limit = 3.0;
        }
        variants.push((format!("{name}, 3 rad/s"), slow));
        // Joint 1's upper limit just above the waypoints' largest value:
        // some shapes overshoot it, others not.
        let mut tight = model.clone();
        let top = configs
            .iter()
            .map(|c| c[1])
            .fold(f64::NEG_INFINITY, f64::max);
        tight.joints[1].limits[1] = top + 1e-3;
        variants.push((format!("{name}, tight joint 2"), tight));
        let settings = SplineTiming::default();
        for (label, model) in &variants {
            let mut data = Data::new(model);
            let got = time_spline(model, &mut data, &configs, edges, &settings);
            let want = time_spline_every_sample(model, &mut data, &configs, edges, &settings);
            match (got, want) {
                (Ok(got), Ok(want)) => {
                    assert_eq!(got, want, "{label}");
                    assert_eq!(got.time.to_bits(), want.time.to_bits(), "{label}");
                    compared += 1;
                }
                (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string(), "{label}"),
                (a, b) => panic!("{label}: {a:?} vs {b:?}"),
            }
        }
        // The velocity limits bind: the spline is slower than without them.
        let mut data = Data::new(&variants[1].1);
        let slow = time_spline(&variants[1].1, &mut data, &configs, edges, &settings).unwrap();
        assert!(
            slow.time > reference.candidate_time * 1.01,
            "{name}: 3 rad/s does not bind ({} s vs {} s)",
            slow.time,
            reference.candidate_time
        );
    }
    assert!(compared >= 14, "only {compared} timings compared");
}
