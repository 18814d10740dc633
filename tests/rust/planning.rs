//! End-to-end planning on the PUMA 560 benchmarks, every edge re-verified
//! by an independent checker, and thread-count independence.

use adjconf::algorithm::{forward_kinematics, point_position, rnea, Data};
use adjconf::collision::{
    clearance, motion_clearance, Clearances, MotionOptions, MotionProfile, Obstacle, Scene,
};
use adjconf::model::Model;
use adjconf::planning::{plan, AdjacentSettings, EdgeKind, Neighbourhood, Plan, PlanTask};
use adjconf::trajectory::RestToRestCubic;
use nalgebra::Vector3;

const START: [f64; 6] = [-0.50, 1.07, -3.21, 0.0, 0.3, 0.0];
const GOAL: [f64; 6] = [-0.1047, 0.5886, -2.8502, -0.8, 1.3, 0.6];

pub fn benchmark_task(threads: usize) -> PlanTask {
    PlanTask {
        start: START.to_vec(),
        goal: GOAL.to_vec(),
        cells: [4, 3, 3],
        neighbourhood: Neighbourhood::Six,
        step: AdjacentSettings::default(),
        threads,
        fastest: Default::default(),
        time_limit: f64::INFINITY,
    }
}

fn point(model: &Model, data: &mut Data, name: &str, q: &[f64]) -> Vector3<f64> {
    forward_kinematics(model, data, q).unwrap();
    let p = model.point(name).unwrap();
    point_position(data, p.body, &p.at)
}

/// The obstacle of `puma560_sphere.toml`.
fn sphere_scene(model: &Model) -> Scene {
    let obstacles = vec![Obstacle::Sphere {
        center: Vector3::new(0.54, -0.32, 0.57),
        radius: 0.08,
    }];
    Scene::new(model, &obstacles).unwrap()
}

/// Re-checks every edge of a plan with plain RNEA, FK and the dense
/// collision check, independently of the solver's own verification.
fn verify_plan(model: &Model, scene: Option<&Scene>, plan: &Plan, task: &PlanTask) {
    let grid = &plan.space.grid;
    let mut data = Data::new(model);
    let n = model.dof();
    let ns = task.step.torque_samples;
    for edge in &plan.space.edges {
        let a = plan.space.configurations[edge.from].as_ref().unwrap();
        let b = plan.space.configurations[edge.to].as_ref().unwrap();
        if edge.kind == EdgeKind::Attempt {
            // Tracked point on its grid node.
            let w = point(model, &mut data, "wrist", b);
            assert!(
                (w - grid.point(edge.to)).norm() < 1e-6,
                "edge {edge:?}: wrist off its node"
            );
        }
        // Condition 2.
        for name in ["elbow", "wrist", "tool"] {
            let d = (point(model, &mut data, name, a) - point(model, &mut data, name, b)).norm();
            assert!(
                d <= 0.5 * task.step.r_min + 1e-6,
                "edge {edge:?}: {name} moved {d}"
            );
        }
        // Torques at the samples within limits, one saturated (closed-form time).
        let cubic = RestToRestCubic { from: a, to: b };
        let (mut q, mut qd, mut qdd, mut tau) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut worst: f64 = 0.0;
        for j in 0..ns {
            cubic.sample(
                j as f64 / (ns - 1) as f64,
                edge.time,
                &mut q,
                &mut qd,
                &mut qdd,
            );
            rnea(model, &mut data, &q, &qd, &qdd, &mut tau).unwrap();
            for (t, joint) in tau.iter().zip(&model.joints) {
                worst = worst
                    .max(t / joint.torque_limits[1])
                    .max(t / joint.torque_limits[0]);
            }
        }
        assert!(
            worst <= 1.0 + 1e-9 && worst > 1.0 - 1e-6,
            "edge {edge:?}: sample torque ratio {worst}"
        );
        // No collision along the motion.
        if let Some(scene) = scene {
            let c = motion_clearance(
                model,
                &mut data,
                scene,
                a,
                b,
                MotionProfile::Cubic,
                &MotionOptions {
                    tolerance: 1e-6,
                    ..Default::default()
                },
            )
            .unwrap();
            assert!(
                c.distance >= task.step.margin - 2e-6,
                "edge {edge:?}: clearance {}",
                c.distance
            );
        }
    }
    if let Some(path) = &plan.path {
        assert_eq!(path[0], 0);
        assert_eq!(*path.last().unwrap(), grid.goal());
        let sum: f64 = plan.path_edge_times.iter().sum();
        assert!((sum - plan.report.path_time).abs() < 1e-12);
    }
}

#[test]
fn free_benchmark_plans_verifies_and_is_thread_independent() {
    let model = Model::puma560();
    let one = plan(&model, None, &benchmark_task(1), &|_, _| {}).unwrap();
    let two = plan(&model, None, &benchmark_task(2), &|_, _| {}).unwrap();
    eprintln!("{:#?}", one.report);
    assert_eq!(one.space.configurations, two.space.configurations);
    assert_eq!(one.space.edges, two.space.edges);
    assert_eq!(one.path, two.path);
    assert!(one.report.goal_reached);
    assert_eq!(
        one.report.converged, one.report.attempts,
        "every free step is feasible: {:?}",
        one.report.failures
    );
    verify_plan(&model, None, &one, &benchmark_task(1));
}

#[test]
fn sphere_benchmark_plans_around_the_sphere() {
    let model = Model::puma560();
    let scene = sphere_scene(&model);
    let task = benchmark_task(2);
    let p = plan(&model, Some(&scene), &task, &|_, _| {}).unwrap();
    eprintln!("{:#?}", p.report);
    verify_plan(&model, Some(&scene), &p, &task);
}

/// The wrist joints of `q` re-sampled on a grid, the arm joints moved by
/// damped least squares so that the wrist centre lies on `target`.
fn brute_force_candidates(model: &Model, q_from: &[f64], target: &Vector3<f64>) -> Vec<Vec<f64>> {
    use adjconf::algorithm::point_jacobian;
    use nalgebra::{Matrix3, Matrix3xX};
    let mut data = Data::new(model);
    let wrist = model.point("wrist").unwrap();
    let mut q = q_from.to_vec();
    let mut jac = Matrix3xX::zeros(6);
    for _ in 0..50 {
        forward_kinematics(model, &mut data, &q).unwrap();
        let p = point_position(&data, wrist.body, &wrist.at);
        let err = target - p;
        if err.norm() < 1e-12 {
            break;
        }
        point_jacobian(model, &data, wrist.body, &p, &mut jac).unwrap();
        let j3 = jac.fixed_columns::<3>(0).into_owned();
        let dq = j3.transpose()
            * (j3 * j3.transpose() + Matrix3::identity() * 1e-10)
                .try_inverse()
                .unwrap()
            * err;
        for k in 0..3 {
            q[k] += dq[k];
        }
    }
    let steps: Vec<f64> = (-4..=4).map(|i| 0.2 * i as f64).collect();
    let mut out = Vec::new();
    for &a in &steps {
        for &b in &steps {
            for &c in &[-0.6, 0.0, 0.6] {
                let mut candidate = q.clone();
                candidate[3] += a;
                candidate[4] += b;
                candidate[5] += c;
                if model.check_within_limits("q", &candidate, 0.0).is_ok() {
                    out.push(candidate);
                }
            }
        }
    }
    out
}

/// Every attempt of a plan that failed (certified or solved) has no
/// brute-force solution: no wrist orientation on a grid, with the arm on the
/// source's inverse-kinematics branch putting the wrist on the target,
/// gives a step within condition 2 that is collision-free along the whole
/// motion (checked to 1e-6 m). On every obstacle benchmark.
#[test]
fn attempts_declared_infeasible_have_no_brute_force_solution() {
    use adjconf::planning::StepStatus;
    use adjconf::scenario::{builtin, Scenario};
    let model = Model::puma560();
    let mut certified = 0;
    for (name, text) in builtin()
        .iter()
        .filter(|(n, _)| n.starts_with("puma560") && *n != "puma560_free")
    {
        let scenario = Scenario::from_toml_str(text, None).unwrap();
        let scene = scenario.scene().unwrap();
        let p = scenario.plan(&|_, _| {}).unwrap();
        let margin = scenario.task.as_ref().unwrap().margin;
        let half_r = 0.5 * scenario.task.as_ref().unwrap().r_min;
        let mut data = Data::new(&model);
        let failed: Vec<_> = p
            .space
            .attempts
            .iter()
            .filter(|a| !a.result.converged())
            .collect();
        assert!(
            !failed.is_empty(),
            "{name}: the obstacles block some targets"
        );
        for a in failed {
            certified += usize::from(matches!(a.result.status, StepStatus::Certified(_)));
            let q_from = p.space.configurations[a.from].as_ref().unwrap();
            let target = p.space.grid.point(a.to);
            let from_points: Vec<_> = ["elbow", "wrist", "tool"]
                .iter()
                .map(|n| point(&model, &mut data, n, q_from))
                .collect();
            for candidate in brute_force_candidates(&model, q_from, &target) {
                if (point(&model, &mut data, "wrist", &candidate) - target).norm() > 1e-6 {
                    continue; // the arm cannot put the wrist there from this branch
                }
                let within = ["elbow", "wrist", "tool"]
                    .iter()
                    .zip(&from_points)
                    .all(|(n, p0)| (point(&model, &mut data, n, &candidate) - p0).norm() <= half_r);
                if !within {
                    continue;
                }
                // The end pose by the one clearance query, the way there by
                // conservative advancement (default options: complete runs).
                let mut end = Clearances::new(&scene);
                clearance(&model, &mut data, &scene, &candidate, &mut end).unwrap();
                let end_min = end
                    .pairs
                    .iter()
                    .map(|c| c.distance)
                    .fold(f64::INFINITY, f64::min);
                let mut c = motion_clearance(
                    &model,
                    &mut data,
                    &scene,
                    q_from,
                    &candidate,
                    MotionProfile::Cubic,
                    &MotionOptions::default(),
                )
                .unwrap();
                assert!(
                    c.complete || c.distance < margin,
                    "{name}: an incomplete motion check"
                );
                c.distance = c.distance.min(end_min);
                assert!(
                    c.distance < margin,
                    "{name}: attempt {} -> {} was declared infeasible ({}) but a brute-force step with clearance {} exists",
                    a.from,
                    a.to,
                    a.result.status,
                    c.distance
                );
            }
        }
    }
    assert!(
        certified > 100,
        "only {certified} certified attempts were checked"
    );
}
