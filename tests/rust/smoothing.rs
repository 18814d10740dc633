//! The smoothed trajectory of SPEC §4(b) on every public PUMA 560
//! benchmark: no slower than the chain of rest-to-rest cubics, and, when
//! used, re-checked independently of the planner: it passes the path's
//! configurations, its torques stay within the limits on a grid 16 times
//! denser than the planner's check grid, its joints within their limits,
//! and it is collision-free on poses spaced so finely that no part moves
//! more than 0.1 mm between two of them.

use adjconf::algorithm::{rnea, Data};
use adjconf::collision::min_clearance;
use adjconf::model::Model;
use adjconf::planning::Plan;
use adjconf::scenario::{builtin, Scenario};
use adjconf::trajectory::{CubicSpline, SplineTiming};

/// Torque ratio allowed above 1 on the 16 × denser re-sampling: the timing
/// saturates exactly on its check grid (256 samples per piece); between
/// those samples a torque can only exceed its sampled maximum by about
/// `(Δt)²/8 · |τ̈|`, measured below 1e-5 on these scenes.
const DENSE_TORQUE_EPSILON: f64 = 1e-4;

/// The largest torque ratio of `spline` at `per_piece` evenly spaced times
/// of each piece, by plain RNEA.
fn dense_torque_ratio(model: &Model, spline: &CubicSpline, per_piece: usize) -> f64 {
    let n = model.dof();
    let mut data = Data::new(model);
    let (mut q, mut qd, mut qdd, mut tau) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut worst: f64 = 0.0;
    for (i, h) in spline.intervals().iter().enumerate() {
        for k in 0..=per_piece {
            let t = spline.knots()[i] + h * k as f64 / per_piece as f64;
            spline.evaluate(t, &mut q, &mut qd, &mut qdd).unwrap();
            rnea(model, &mut data, &q, &qd, &qdd, &mut tau).unwrap();
            for (x, joint) in tau.iter().zip(&model.joints) {
                let [lo, hi] = joint.torque_limits;
                worst = worst.max(x / hi).max(x / lo);
            }
        }
    }
    worst
}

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
        assert!(qd.iter().all(|v| v.abs() < 1e-12), "{}: not at rest", scenario.name);
    }
    let per_piece = 16 * SplineTiming::default().check_samples;
    let ratio = dense_torque_ratio(model, spline, per_piece);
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
            .evaluate(spline.duration() * k as f64 / 20_000.0, &mut q, &mut qd, &mut qdd)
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
            "{name:<26} path {:.4} s  smoothed {:.4} s ({:.1} %)  {}  dense ratio {ratio:.7}  clearance {clearance:.4}  {:.1} ms  [{}]",
            r.path_time,
            r.smoothed_path_time,
            100.0 * r.smoothed_path_time / r.path_time,
            if r.smoothing_used { "used" } else { "NOT used" },
            1e3 * r.smoothing_seconds,
            r.smoothing_status
        ));
    }
    eprintln!("{}", rows.join("\n"));
}
