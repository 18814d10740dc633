//! The six steps of the planning bench (three spheres), for profiling:
//! status, SQP iterations and time of each, then the CPU time per step.
//! `cargo run --release --example profile_step [-- REPEATS]`, e.g. under
//! `perf record`.

use adjconf::algorithm::{forward_kinematics, point_position, Data};
use adjconf::collision::{Obstacle, Scene};
use adjconf::model::Model;
use adjconf::planning::{solve_adjacent, AdjacentSettings, StepContext};
use nalgebra::Vector3;

const START: [f64; 6] = [-0.50, 1.07, -3.21, 0.0, 0.3, 0.0];
const GOAL: [f64; 6] = [-0.1047, 0.5886, -2.8502, -0.8, 1.3, 0.6];

fn wrist(model: &Model, q: &[f64]) -> Vector3<f64> {
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, q).expect("FK of the start");
    let p = model.point("wrist").expect("the PUMA's wrist point");
    point_position(&data, p.body, &p.at)
}

fn main() -> adjconf::Result<()> {
    let model = Model::puma560();
    let obstacles: Vec<Obstacle> = [
        [0.47, -0.21, 0.59],
        [0.48, -0.39, 0.60],
        [0.70, -0.40, 0.78],
    ]
    .into_iter()
    .map(|c| Obstacle::Sphere {
        center: Vector3::from(c),
        radius: 0.05,
    })
    .collect();
    let scene = Scene::new(&model, &obstacles)?;
    let ctx = StepContext::new(&model, Some(&scene), AdjacentSettings::default())?;
    let repeats: usize = std::env::args()
        .nth(1)
        .and_then(|v| v.parse().ok())
        .unwrap_or(5);
    // CPU time of this thread (ns), from the scheduler's statistics: on a
    // shared machine it is far steadier than wall time.
    let cpu_ns = || -> Option<f64> {
        let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
        text.split_whitespace().next()?.parse().ok()
    };
    let mut cpu = [0.0f64; 6];
    for round in 0..repeats {
        for (dir, total) in cpu.iter_mut().enumerate() {
            let mut inc = Vector3::zeros();
            inc[dir / 2] = if dir % 2 == 0 { 0.06 } else { -0.06 };
            let target = wrist(&model, &START) + inc;
            let before = cpu_ns();
            let r = solve_adjacent(&ctx, &START, &target, &GOAL)?;
            if let (Some(a), Some(b)) = (before, cpu_ns()) {
                *total += b - a;
            }
            if round == 0 {
                println!(
                    "dir {dir}: {} it {} t {:.6} obj {:.8} {:.2} ms",
                    r.status,
                    r.iterations,
                    r.time,
                    r.objective,
                    r.seconds * 1e3
                );
            }
        }
    }
    let per_step: Vec<String> = cpu
        .iter()
        .map(|ns| format!("{:.3}", ns / repeats as f64 * 1e-6))
        .collect();
    println!(
        "CPU ms per step (+x, -x, +y, -y, +z, -z): {}",
        per_step.join(", ")
    );
    Ok(())
}
