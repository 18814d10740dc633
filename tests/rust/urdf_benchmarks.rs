//! The UR5 and Panda benchmark families shipped with the crate (free space
//! and among obstacles, mesh hulls, self-collision): they load from the
//! built-in list, the obstacle scenes block the straight joint-space line,
//! and every returned plan is re-checked independently of the planner —
//! the clearance query at poses at most 1e-3 rad apart along each
//! trajectory, the torques by plain RNEA against the URDF's effort limits,
//! the velocities against its velocity limits, and the ends against the
//! task's start and goal.

use adjconf::algorithm::{forward_kinematics, rnea, Data};
use adjconf::collision::{
    clearance, min_clearance, Clearances, Scene, ADVANCEMENT_TOLERANCE, CLEARANCE_TOLERANCE,
};
use adjconf::planning::{SampledTrajectory, TrajectoryKind};
use adjconf::scenario::{builtin, Scenario};

/// Largest joint step between two checked poses (rad).
const DENSE_STEP: f64 = 1e-3;

fn scenario(name: &str) -> Scenario {
    let (_, text) = builtin()
        .iter()
        .find(|(n, _)| *n == name)
        .unwrap_or_else(|| panic!("{name} is not built in"));
    Scenario::from_toml_str(text, None).unwrap()
}

const FAMILY: [&str; 4] = ["ur5_free", "ur5_obstacles", "panda_free", "panda_obstacles"];

#[test]
fn the_families_load_with_meshes_and_self_collision() {
    for name in FAMILY {
        let s = scenario(name);
        let scene = s.scene().unwrap();
        let (meshes, dof) = if name.starts_with("ur5") {
            (7, 6)
        } else {
            (9, 7)
        };
        assert_eq!(s.model.dof(), dof, "{name}");
        assert_eq!(s.model.meshes.len(), meshes, "{name}");
        assert!(
            scene.parts().iter().any(|p| p.name.ends_with("#0")),
            "{name}"
        );
        assert!(!scene.self_pairs().is_empty(), "{name}: self-collision on");
        assert!(
            s.model.warnings.is_empty(),
            "{name}: {:?}",
            s.model.warnings
        );
        // The URDF's limits: effort as the torque limit, velocity as the
        // joint velocity limit (UR5: 150 / 28 N m, 3.15 / 3.2 rad/s; Panda:
        // 87 / 12 N m, 2.175 / 2.61 rad/s).
        let (tau0, tau_last, v0, v_last) = if dof == 6 {
            (150.0, 28.0, 3.15, 3.2)
        } else {
            (87.0, 12.0, 2.175, 2.61)
        };
        let (first, last) = (&s.model.joints[0], &s.model.joints[dof - 1]);
        assert_eq!(first.torque_limits, [-tau0, tau0], "{name}");
        assert_eq!(last.torque_limits, [-tau_last, tau_last], "{name}");
        assert_eq!(
            (first.velocity_limit, last.velocity_limit),
            (v0, v_last),
            "{name}"
        );
    }
}

#[test]
fn the_obstacle_scenes_block_the_straight_joint_line() {
    for name in ["ur5_obstacles", "panda_obstacles"] {
        let s = scenario(name);
        let scene = s.scene().unwrap();
        let task = s.task.as_ref().unwrap();
        let mut data = Data::new(&s.model);
        let poses = 400;
        let deepest = (0..=poses)
            .map(|k| {
                let u = k as f64 / poses as f64;
                let q: Vec<f64> = task
                    .start
                    .iter()
                    .zip(&task.goal)
                    .map(|(a, b)| a + u * (b - a))
                    .collect();
                min_clearance(&s.model, &mut data, &scene, &q, f64::NEG_INFINITY)
                    .unwrap()
                    .unwrap()
                    .distance
            })
            .fold(f64::INFINITY, f64::min);
        assert!(deepest < -0.02, "{name}: the line clears by {deepest}");
        // In free space the same line is collision-free (only the robot's
        // own parts could meet).
        let free = scenario(&name.replace("obstacles", "free"));
        let free_scene = free.scene().unwrap();
        for k in 0..=poses {
            let u = k as f64 / poses as f64;
            let q: Vec<f64> = task
                .start
                .iter()
                .zip(&task.goal)
                .map(|(a, b)| a + u * (b - a))
                .collect();
            let c = min_clearance(&free.model, &mut data, &free_scene, &q, f64::NEG_INFINITY)
                .unwrap()
                .unwrap();
            assert!(c.distance > 0.0, "{name}: self-collision at u = {u}");
        }
    }
}

/// Samples `kind` so that no joint moves more than [`DENSE_STEP`] between
/// two samples (checked).
fn dense(s: &Scenario, plan: &adjconf::planning::Plan, kind: TrajectoryKind) -> SampledTrajectory {
    let n = s.model.dof();
    let coarse = plan.sampled(&s.model, kind, 0.01).unwrap();
    let duration = *coarse.t.last().unwrap();
    let speed = coarse.qd.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    // Peak speed between the coarse samples is within 10 % of the sampled
    // one for these smooth trajectories; the step is checked below anyway.
    let dt = 0.5 * DENSE_STEP / (1.1 * speed).max(1e-9);
    let t = plan.sampled(&s.model, kind, dt.min(duration)).unwrap();
    for k in 1..t.t.len() {
        let step = (0..n)
            .map(|j| (t.q[k * n + j] - t.q[(k - 1) * n + j]).abs())
            .fold(0.0, f64::max);
        assert!(step <= DENSE_STEP, "{kind:?}: {step} rad between samples");
    }
    t
}

/// The checks of one returned trajectory; returns its smallest clearance.
fn recheck(
    s: &Scenario,
    scene: &Scene,
    plan: &adjconf::planning::Plan,
    kind: TrajectoryKind,
) -> f64 {
    let model = &s.model;
    let n = model.dof();
    let task = s.task.as_ref().unwrap();
    let t = dense(s, plan, kind);
    let count = t.t.len();
    let (first, last) = (&t.q[..n], &t.q[(count - 1) * n..]);
    for j in 0..n {
        assert!((first[j] - task.start[j]).abs() < 1e-9, "{kind:?}: start");
        assert!((last[j] - task.goal[j]).abs() < 1e-9, "{kind:?}: goal");
        assert!(t.qd[j].abs() < 1e-9 && t.qd[(count - 1) * n + j].abs() < 1e-9);
    }
    let mut data = Data::new(model);
    let mut out = Clearances::new(scene);
    let mut tau = vec![0.0; n];
    let mut smallest = f64::INFINITY;
    for k in 0..count {
        let r = k * n..(k + 1) * n;
        let (q, qd, qdd) = (&t.q[r.clone()], &t.qd[r.clone()], &t.qdd[r]);
        // Every pair, obstacles and self, by the full query after plain FK.
        forward_kinematics(model, &mut data, q).unwrap();
        clearance(model, &mut data, scene, q, &mut out).unwrap();
        smallest = smallest.min(out.min_distance());
        rnea(model, &mut data, q, qd, qdd, &mut tau).unwrap();
        for (j, joint) in model.joints.iter().enumerate() {
            let [lo, hi] = joint.torque_limits;
            let slack = 1e-6 * hi.abs().max(lo.abs());
            assert!(
                tau[j] <= hi + slack && tau[j] >= lo - slack,
                "{kind:?}: joint {j} torque {} outside [{lo}, {hi}] at t = {}",
                tau[j],
                t.t[k]
            );
            assert!(
                qd[j].abs() <= joint.velocity_limit * (1.0 + 1e-6),
                "{kind:?}: joint {j} speed {} above {} at t = {}",
                qd[j],
                joint.velocity_limit,
                t.t[k]
            );
            assert!(q[j] >= joint.limits[0] - 1e-9 && q[j] <= joint.limits[1] + 1e-9);
        }
    }
    // SPEC §3: a motion clears the margin (0 here) to the dense check's
    // tolerances.
    assert!(
        smallest >= -(ADVANCEMENT_TOLERANCE + CLEARANCE_TOLERANCE),
        "{kind:?}: clearance {smallest}"
    );
    smallest
}

fn plan_and_recheck(name: &str) {
    let s = scenario(name);
    let scene = s.scene().unwrap();
    let plan = s.plan(&|_, _| {}).unwrap();
    assert!(plan.report.goal_reached, "{name}: {:?}", plan.report);
    assert!(plan.report.warnings.is_empty());
    let configs = plan.path_configurations();
    assert_eq!(configs.first(), s.task.as_ref().map(|t| &t.start));
    assert_eq!(configs.last(), s.task.as_ref().map(|t| &t.goal));
    for kind in [
        TrajectoryKind::Chain,
        TrajectoryKind::Smoothed,
        TrajectoryKind::Fastest,
    ] {
        recheck(&s, &scene, &plan, kind);
    }
}

#[test]
fn ur5_free_plan_rechecked_densely() {
    plan_and_recheck("ur5_free");
}

#[test]
fn ur5_obstacles_plan_rechecked_densely() {
    plan_and_recheck("ur5_obstacles");
}

#[test]
fn panda_free_plan_rechecked_densely() {
    plan_and_recheck("panda_free");
}

#[test]
fn panda_obstacles_plan_rechecked_densely() {
    plan_and_recheck("panda_obstacles");
}
