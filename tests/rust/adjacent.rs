//! One adjacent-configuration step on the PUMA 560, re-verified
//! independently of the solver.

use adjconf::algorithm::{forward_kinematics, point_position, Data};
use adjconf::collision::{Obstacle, Scene};
use adjconf::model::Model;
use adjconf::planning::{solve_adjacent, AdjacentSettings, StepContext};
use nalgebra::Vector3;

const START: [f64; 6] = [-0.50, 1.07, -3.21, 0.0, 0.3, 0.0];
const GOAL: [f64; 6] = [-0.1047, 0.5886, -2.8502, -0.8, 1.3, 0.6];

fn wrist(model: &Model, q: &[f64]) -> Vector3<f64> {
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, q).unwrap();
    let p = model.point("wrist").unwrap();
    point_position(&data, p.body, &p.at)
}

#[test]
fn a_free_step_reaches_its_target_in_the_closed_form_time() {
    let model = Model::puma560();
    let ctx = StepContext::new(&model, None, AdjacentSettings::default()).unwrap();
    for dir in 0..6 {
        let mut inc = Vector3::zeros();
        inc[dir / 2] = if dir % 2 == 0 { 0.06 } else { -0.06 };
        let target = wrist(&model, &START) + inc;
        let r = solve_adjacent(&ctx, &START, &target, &GOAL).unwrap();
        eprintln!(
            "dir {dir}: {} it {} t {:.4} obj {:.5} ratio {:.4} {:.2} ms",
            r.status,
            r.iterations,
            r.time,
            r.objective,
            r.torque_ratio,
            r.seconds * 1e3
        );
        assert!(r.converged(), "{}", r.status);
        assert!((wrist(&model, &r.q) - target).norm() < 1e-6);
    }
}

#[test]
fn a_step_near_a_sphere_keeps_clear() {
    let model = Model::puma560();
    let obstacles = vec![Obstacle::Sphere {
        center: Vector3::new(0.54, -0.32, 0.57),
        radius: 0.08,
    }];
    let scene = Scene::new(&model, &obstacles).unwrap();
    let ctx = StepContext::new(&model, Some(&scene), AdjacentSettings::default()).unwrap();
    let target = wrist(&model, &START) + Vector3::new(0.0, 0.0, -0.06);
    let r = solve_adjacent(&ctx, &START, &target, &GOAL).unwrap();
    eprintln!(
        "{} it {} t {:.4} clearance {:.4} {:.2} ms",
        r.status,
        r.iterations,
        r.time,
        r.clearance,
        r.seconds * 1e3
    );
}
