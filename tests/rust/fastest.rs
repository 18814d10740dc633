//! The fastest trajectory of SPEC §4(c) on every public PUMA 560
//! benchmark, re-checked independently of the planner: sampled on a time
//! grid far finer than the planner's own checks, its torques recomputed by
//! plain RNEA stay within the limits, its joints within theirs, it starts
//! and ends at rest on the task's configurations, and it is collision-free
//! on poses so close that the joints move by at most 1e-4 rad in total
//! between two of them. It is never slower than the smoothed trajectory,
//! itself never slower than the chain of cubics, and on the free scene it
//! is at least as fast as the time-optimal motion along the straight
//! start–goal line (which is collision-free there, so an optimiser ending
//! above it would be broken).

use adjconf::algorithm::{rnea, Data};
use adjconf::collision::min_clearance;
use adjconf::planning::{Plan, TrajectoryKind};
use adjconf::scenario::{builtin, Scenario};
use adjconf::trajectory::{time_optimal, StraightPath, ToppSettings};

/// Torque ratio allowed above 1 on the re-sampling (the planner holds the
/// limits with a relative room of 1e-5 on its own check grid).
const DENSE_TORQUE_EPSILON: f64 = 1e-6;

fn puma_plans() -> Vec<(String, Scenario, Plan)> {
    builtin()
        .iter()
        .filter(|(n, _)| n.starts_with("puma560"))
        .map(|(name, text)| {
            let scenario = Scenario::from_toml_str(text, None).unwrap();
            let plan = scenario.plan(&|_, _| {}).unwrap();
            (name.to_string(), scenario, plan)
        })
        .collect()
}

/// The independent re-check; returns (torque ratio, smallest clearance).
fn recheck(name: &str, scenario: &Scenario, plan: &Plan) -> (f64, f64) {
    let model = &scenario.model;
    let task = scenario.task.as_ref().unwrap();
    let n = model.dof();
    let coarse = plan.fastest_trajectory(model, 1e-4).unwrap();
    let speed = coarse
        .qd
        .chunks(n)
        .map(|v| v.iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    // Steps of at most 5e-5 rad in Σ|q̇|·dt, so consecutive poses (with the
    // speed's growth between coarse samples) stay within 1e-4 rad.
    let dt = 5e-5 / speed;
    let traj = plan.fastest_trajectory(model, dt).unwrap();
    let rows = traj.t.len();
    let duration = *traj.t.last().unwrap();
    assert!(
        (duration - plan.report.fastest_time).abs() < 1e-12,
        "{name}"
    );
    let (first, last) = (&traj.q[..n], &traj.q[(rows - 1) * n..]);
    for (a, b) in first.iter().zip(&task.start) {
        assert!((a - b).abs() < 1e-9, "{name}: does not start at the start");
    }
    for (a, b) in last.iter().zip(&task.goal) {
        assert!((a - b).abs() < 1e-9, "{name}: does not end at the goal");
    }
    for v in traj.qd[..n].iter().chain(&traj.qd[(rows - 1) * n..]) {
        assert!(v.abs() < 1e-9, "{name}: not at rest at an end ({v})");
    }
    let scene = scenario.scene().unwrap();
    let mut data = Data::new(model);
    let mut tau = vec![0.0; n];
    let (mut ratio, mut smallest) = (0.0f64, f64::INFINITY);
    let mut worst_at = 0.0;
    for i in 0..rows {
        let (q, qd, qdd) = (
            &traj.q[i * n..(i + 1) * n],
            &traj.qd[i * n..(i + 1) * n],
            &traj.qdd[i * n..(i + 1) * n],
        );
        if i > 0 {
            let moved: f64 = q
                .iter()
                .zip(&traj.q[(i - 1) * n..i * n])
                .map(|(a, b)| (a - b).abs())
                .sum();
            assert!(moved <= 1e-4, "{name}: step of {moved} rad");
        }
        for (x, joint) in q.iter().zip(&model.joints) {
            assert!(
                *x >= joint.limits[0] - 1e-12 && *x <= joint.limits[1] + 1e-12,
                "{name}: joint '{}' at {x} leaves its limits",
                joint.name
            );
        }
        rnea(model, &mut data, q, qd, qdd, &mut tau).unwrap();
        for (t, joint) in tau.iter().zip(&model.joints) {
            let [lo, hi] = joint.torque_limits;
            let r = if *t >= 0.0 { t / hi } else { t / lo };
            if r > ratio {
                ratio = r;
                worst_at = traj.t[i];
            }
        }
        if !scenario.obstacles.is_empty() {
            if let Some(c) = min_clearance(model, &mut data, &scene, q, f64::NEG_INFINITY).unwrap()
            {
                smallest = smallest.min(c.distance);
            }
        }
    }
    assert!(
        ratio <= 1.0 + DENSE_TORQUE_EPSILON,
        "{name}: torque ratio {ratio} on the re-sampling at t = {worst_at} of {duration} ({:?})",
        plan.fastest.trajectory.as_ref().map(|f| match &f.timing {
            adjconf::planning::FastestTiming::Blend { .. } => "blend".to_string(),
            adjconf::planning::FastestTiming::TimeOptimal(t) =>
                format!("topp {:?}", &t.t[t.t.len() - 3..]),
        })
    );
    // Within 1e-4 rad no point of the arm moves by more than 0.1 mm.
    assert!(
        smallest >= task.margin - 2e-4,
        "{name}: comes within {smallest} m of an obstacle"
    );
    (ratio, smallest)
}

#[test]
fn fastest_trajectory_rechecked_independently_and_no_slower_than_smoothed_or_chain_on_every_puma_benchmark(
) {
    let mut rows = Vec::new();
    for (name, scenario, plan) in puma_plans() {
        let r = &plan.report;
        assert!(r.goal_reached, "{name}");
        assert!(r.smoothed_path_time <= r.path_time, "{name}");
        assert!(
            r.fastest_time <= r.smoothed_path_time,
            "{name}: fastest {} > smoothed {}",
            r.fastest_time,
            r.smoothed_path_time
        );
        assert_eq!(r.fastest_used, plan.fastest.used(), "{name}");
        let (ratio, clearance) = if plan.fastest.used() {
            recheck(&name, &scenario, &plan)
        } else {
            assert_eq!(r.fastest_time, r.smoothed_path_time, "{name}");
            (f64::NAN, f64::NAN)
        };
        if name == "puma560_free" {
            let task = scenario.task.as_ref().unwrap();
            let model = &scenario.model;
            let line = StraightPath::new(model, &task.start, &task.goal).unwrap();
            let mut data = Data::new(model);
            let straight = time_optimal(model, &mut data, &line, &ToppSettings::default())
                .unwrap()
                .duration();
            assert!(
                r.fastest_time <= 1.005 * straight,
                "free: fastest {} above the straight line's time-optimal {straight}",
                r.fastest_time
            );
        }
        rows.push(format!(
            "{name:<26} chain {:.4}  smoothed {:.4}  fastest {:.4}  ratio − 1 = {:.1e}  clearance {clearance:.4}  [{}]",
            r.path_time,
            r.smoothed_path_time,
            r.fastest_time,
            ratio - 1.0,
            r.fastest_status
        ));
    }
    eprintln!("{}", rows.join("\n"));
}

#[test]
fn trajectories_are_sampled_every_dt_exactly_and_end_at_their_end() {
    let (_, text) = builtin()
        .iter()
        .find(|(n, _)| *n == "puma560_free")
        .unwrap();
    let scenario = Scenario::from_toml_str(text, None).unwrap();
    let plan = scenario.plan(&|_, _| {}).unwrap();
    let dt = 1e-3;
    for (kind, total) in [
        (TrajectoryKind::Chain, plan.report.path_time),
        (TrajectoryKind::Smoothed, plan.report.smoothed_path_time),
        (TrajectoryKind::Fastest, plan.report.fastest_time),
    ] {
        let traj = plan.sampled(&scenario.model, kind, dt).unwrap();
        let last = traj.t.len() - 1;
        for (i, t) in traj.t[..last].iter().enumerate() {
            assert_eq!(*t, i as f64 * dt, "{kind:?}: sample {i}");
        }
        assert!(
            (traj.t[last] - total).abs() < 1e-12,
            "{kind:?} ends at {}",
            traj.t[last]
        );
        assert!(traj.t[last] - traj.t[last - 1] <= dt + 1e-15);
    }
    // A step that would take more samples than one call returns is refused
    // up front, naming dt.
    let e = plan
        .sampled(&scenario.model, TrajectoryKind::Chain, 1e-12)
        .unwrap_err();
    assert!(e.to_string().contains("dt"), "{e}");
    assert!("quick"
        .parse::<TrajectoryKind>()
        .unwrap_err()
        .to_string()
        .contains("kind"));
}

#[test]
fn a_plan_with_the_fastest_stage_switched_off_says_so_and_keeps_the_smoothed_trajectory() {
    let (_, text) = builtin()
        .iter()
        .find(|(n, _)| *n == "puma560_sphere")
        .unwrap();
    let scenario = Scenario::from_toml_str(text, None).unwrap();
    let mut task = scenario.task.as_ref().unwrap().plan_task(&scenario.solver);
    task.fastest.enabled = false;
    let scene = scenario.scene().unwrap();
    let plan = adjconf::planning::plan(&scenario.model, Some(&scene), &task, &|_, _| {}).unwrap();
    assert!(!plan.report.fastest_used);
    assert_eq!(plan.report.fastest_time, plan.report.smoothed_path_time);
    assert!(plan.report.fastest_status.contains("switched off"));
    let fast = plan
        .sampled(&scenario.model, TrajectoryKind::Fastest, 0.01)
        .unwrap();
    let smooth = plan
        .sampled(&scenario.model, TrajectoryKind::Smoothed, 0.01)
        .unwrap();
    assert_eq!(fast, smooth);
}

/// On a speed-limited URDF arm the time-optimal retiming of the optimised
/// curve bounds the joint speeds only at its grid points; the stage
/// measures the excess between them and retimes with tightened speed
/// limits, so the kept trajectory is the time-optimal one (not the curve's
/// slower blend law) and its joints keep their URDF speed limits: checked
/// here by the mean speed over every 1e-4 s step of the sampled motion
/// (`|Δq|/Δt` never exceeds the largest speed within the step), besides
/// the torques on the same samples.
#[test]
fn a_speed_limited_arm_keeps_its_time_optimal_candidate_within_the_speed_limits() {
    use adjconf::planning::FastestTiming;
    for name in ["ur5_free", "panda_free"] {
        let text = builtin()
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, t)| *t)
            .unwrap();
        let scenario = Scenario::from_toml_str(text, None).unwrap();
        let plan = scenario.plan(&|_, _| {}).unwrap();
        let model = &scenario.model;
        let trajectory = plan.fastest.trajectory.as_ref().expect("used");
        assert!(
            matches!(trajectory.timing, FastestTiming::TimeOptimal(_)),
            "{name}: {}",
            plan.report.fastest_status
        );
        assert!(plan.report.fastest_time < plan.report.smoothed_path_time);
        let dt = 1e-4;
        let n = model.dof();
        let traj = plan.fastest_trajectory(model, dt).unwrap();
        let mut data = Data::new(model);
        let mut tau = vec![0.0; n];
        let (mut speed, mut torque) = (0.0f64, 0.0f64);
        for i in 0..traj.t.len() {
            let q = &traj.q[i * n..(i + 1) * n];
            if i > 0 {
                let step = traj.t[i] - traj.t[i - 1];
                for (k, joint) in model.joints.iter().enumerate() {
                    let mean = (q[k] - traj.q[(i - 1) * n + k]).abs() / step;
                    speed = speed.max(mean / joint.velocity_limit);
                }
            }
            rnea(
                model,
                &mut data,
                q,
                &traj.qd[i * n..(i + 1) * n],
                &traj.qdd[i * n..(i + 1) * n],
                &mut tau,
            )
            .unwrap();
            for (k, joint) in model.joints.iter().enumerate() {
                let [lo, hi] = joint.torque_limits;
                torque = torque.max(tau[k] / hi).max(tau[k] / lo);
            }
        }
        assert!(speed <= 1.0 + 1e-9, "{name}: speed ratio {speed}");
        // The mean over a step is at least 99 % of the limit somewhere: the
        // motion is speed-limited (else this test checks nothing new).
        assert!(speed > 0.99, "{name}: speed ratio {speed}");
        assert!(
            torque <= 1.0 + DENSE_TORQUE_EPSILON,
            "{name}: torque ratio {torque}"
        );
    }
}
