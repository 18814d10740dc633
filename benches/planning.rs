//! The PUMA 560 adjacent-configuration step among three spheres (the
//! obstacles of `puma560_three_spheres.toml`): six steps from the benchmark
//! start, one increment of ±0.06 m along each axis, and one whole `plan` of
//! that scenario with and without the step shortcuts.
//!
//! Run: `cargo bench -p adjconf --bench planning`.

// criterion's macros generate undocumented items (`criterion_group!`
// expands to an undocumented `pub fn`).
#![allow(missing_docs)]

use adjconf::algorithm::{forward_kinematics, point_position, Data};
use adjconf::collision::{Obstacle, Scene};
use adjconf::model::Model;
use adjconf::planning::{plan, solve_adjacent, AdjacentSettings, StepContext};
use adjconf::scenario::Scenario;
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nalgebra::Vector3;
use std::time::Duration;

const START: [f64; 6] = [-0.50, 1.07, -3.21, 0.0, 0.3, 0.0];
const GOAL: [f64; 6] = [-0.1047, 0.5886, -2.8502, -0.8, 1.3, 0.6];
const SPHERES: [[f64; 3]; 3] = [
    [0.47, -0.21, 0.59],
    [0.48, -0.39, 0.60],
    [0.70, -0.40, 0.78],
];

fn steps(c: &mut Criterion) {
    let model = Model::puma560();
    let obstacles: Vec<Obstacle> = SPHERES
        .into_iter()
        .map(|centre| Obstacle::Sphere {
            center: Vector3::from(centre),
            radius: 0.05,
        })
        .collect();
    let scene = Scene::new(&model, &obstacles).unwrap();
    let ctx = StepContext::new(&model, Some(&scene), AdjacentSettings::default()).unwrap();
    let mut data = Data::new(&model);
    forward_kinematics(&model, &mut data, &START).unwrap();
    let p = model.point("wrist").unwrap();
    let wrist = point_position(&data, p.body, &p.at);
    let mut group = c.benchmark_group("adjacent_step");
    group
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    for (dir, name) in ["+x", "-x", "+y", "-y", "+z", "-z"].iter().enumerate() {
        let mut inc = Vector3::zeros();
        inc[dir / 2] = if dir % 2 == 0 { 0.06 } else { -0.06 };
        let target = wrist + inc;
        let r = solve_adjacent(&ctx, &START, &target, &GOAL).unwrap();
        eprintln!(
            "step {name}: {} after {} SQP iterations, t = {:.4} s",
            r.status, r.iterations, r.time
        );
        group.bench_function(format!("three_spheres_{name}"), |b| {
            b.iter(|| solve_adjacent(&ctx, &START, black_box(&target), &GOAL).unwrap())
        });
    }
    group.finish();
}

fn whole_plan(c: &mut Criterion) {
    let text = include_str!("../crates/adjconf-core/data/scenarios/puma560_three_spheres.toml");
    let scenario = Scenario::from_toml_str(text, None).unwrap();
    let scene = scenario.scene().unwrap();
    let mut group = c.benchmark_group("plan");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(10));
    // With the step shortcuts (certificates, the default) and without: the
    // same plan, the difference is the time of the failed attempts.
    for (name, shortcuts) in [
        ("puma560_three_spheres", true),
        ("puma560_three_spheres_no_shortcuts", false),
    ] {
        let mut task = scenario.task.as_ref().unwrap().plan_task(&scenario.solver);
        task.step.shortcuts = shortcuts;
        group.bench_function(name, |b| {
            b.iter(|| plan(&scenario.model, Some(&scene), &task, &|_, _| {}).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, steps, whole_plan);
criterion_main!(benches);
