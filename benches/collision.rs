//! Collision queries on the PUMA 560: its 5 capsules against 10 obstacles of
//! mixed kinds (3 spheres, 2 cylinders, 1 capsule, 2 plates, 2 boxes), with
//! gradients; the early-stopping feasibility check; a dense motion check.

// criterion's macros generate undocumented items.
#![allow(missing_docs)]

// The test scene, the same as the collision tests'.
#[path = "../tests/rust/mixed_obstacles.rs"]
mod mixed_obstacles;
use mixed_obstacles::mixed_obstacles;

// The Panda scene and pose sets, the same as the profiling example's.
#[path = "support/panda_scene.rs"]
mod panda_scene;

use adjconf::algorithm::Data;
use adjconf::collision::{
    clearance, clearance_within, in_collision, motion_clearance, Clearances, MotionOptions,
    MotionProfile, Obstacle, PartShape, Scene,
};
use adjconf::model::Model;
use criterion::{black_box, criterion_group, criterion_main, Criterion};

fn configurations(count: usize) -> Vec<Vec<f64>> {
    (0..count)
        .map(|k| {
            (0..6)
                .map(|i| 2.0 * (0.37 * i as f64 + 1.3 * k as f64).sin())
                .collect()
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let model = Model::puma560();
    let scene = Scene::new(&model, &mixed_obstacles()).unwrap();
    let mut data = Data::new(&model);
    let mut out = Clearances::new(&scene);
    let qs = configurations(64);
    let mut group = c.benchmark_group("puma560_5x10");
    let mut k = 0;
    group.bench_function("clearance_with_gradients", |b| {
        b.iter(|| {
            k = (k + 1) % qs.len();
            clearance(&model, &mut data, &scene, black_box(&qs[k]), &mut out).unwrap();
            black_box(out.pairs[0].distance)
        })
    });
    group.bench_function("in_collision", |b| {
        b.iter(|| {
            k = (k + 1) % qs.len();
            black_box(in_collision(&model, &mut data, &scene, black_box(&qs[k])).unwrap())
        })
    });
    let (q0, q1) = (
        vec![-0.5, 1.07, -3.21, 0.0, 0.3, 0.0],
        vec![-0.1047, 0.5886, -2.8502, -0.8, 1.3, 0.6],
    );
    group.bench_function("motion_clearance_cubic_1mm", |b| {
        let options = MotionOptions {
            tolerance: 1e-3,
            ..Default::default()
        };
        b.iter(|| {
            motion_clearance(
                &model,
                &mut data,
                &scene,
                black_box(&q0),
                &q1,
                MotionProfile::Cubic,
                &options,
            )
            .unwrap()
        })
    });
    group.finish();
}

/// The full query on scenes of one obstacle kind at a time (the same
/// obstacles and poses as above): the time above the empty scene (forward
/// kinematics and checks), divided by the pair count, is the cost of one
/// pair of that kind with its gradient row.
fn bench_by_kind(c: &mut Criterion) {
    let model = Model::puma560();
    let all = mixed_obstacles();
    let qs = configurations(64);
    let mut group = c.benchmark_group("puma560_by_kind");
    group
        .warm_up_time(std::time::Duration::from_secs(1))
        .measurement_time(std::time::Duration::from_secs(3));
    for (kind, indices) in [
        ("none", &[][..]),
        ("spheres_3", &[0, 1, 2][..]),
        ("capsules_and_cylinders_3", &[3, 4, 5][..]),
        ("plates_2", &[6, 7][..]),
        ("boxes_2", &[8, 9][..]),
    ] {
        let chosen: Vec<Obstacle> = indices.iter().map(|&i| all[i].clone()).collect();
        let scene = Scene::new(&model, &chosen).unwrap();
        let mut data = Data::new(&model);
        let mut out = Clearances::new(&scene);
        let mut k = 0;
        group.bench_function(kind, |b| {
            b.iter(|| {
                k = (k + 1) % qs.len();
                clearance(&model, &mut data, &scene, black_box(&qs[k]), &mut out).unwrap();
                black_box(out.pairs.first().map(|p| p.distance))
            })
        });
    }
    group.finish();
}

/// The 7-DOF Panda with its mesh hulls (9) and finger boxes (8) among 5
/// obstacles, plus its self-collision pairs (SRDF-filtered): the clearance
/// query with gradients, and the early-stopping check.
fn bench_panda_meshes(c: &mut Criterion) {
    bench_panda_meshes_as(c, "panda");
}

fn bench_panda_meshes_as<M: criterion::measurement::Measurement>(
    c: &mut Criterion<M>,
    prefix: &str,
) {
    use nalgebra::Vector3;
    let model = Model::panda();
    let obstacles = panda_scene::obstacles();
    let scene = Scene::new(&model, &obstacles).unwrap();
    let mut data = Data::new(&model);
    // The configurations of the first measurements: ±1.2 rad about zero
    // (half of them outside the limits of joints 4 and 6, folding the
    // fingers into link 5), and as many spread over the joint limits (the
    // planner only meets those), each 64, cycled.
    let about_zero = panda_scene::poses_about_zero();
    let within_limits = panda_scene::poses_within_limits(&model);
    let (plan_dense, plan_rows) = panda_plan_poses();
    // The plan's dense-check poses out of order: the same poses without the
    // coherence of a motion (each query far from the one before).
    let mut plan_dense_shuffled = plan_dense.clone();
    let mut state = 0x9e37_79b9_7f4a_7c15_u64;
    for i in (1..plan_dense_shuffled.len()).rev() {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        plan_dense_shuffled.swap(i, (state % (i as u64 + 1)) as usize);
    }
    let name = format!(
        "{prefix}_{}parts_x5_{}self",
        scene.parts().len(),
        scene.self_pairs().len()
    );
    let mut group = c.benchmark_group(name);
    let m = obstacles.len();
    // Pairs that meet a hull or a box part (GJK / EPA when exact), and of
    // those the ones on a moving part (the base's are computed once).
    let polytope = |p: usize| !matches!(scene.parts()[p].shape, PartShape::Capsule { .. });
    let moving_polytope_pairs: Vec<usize> = (0..scene.pair_count())
        .filter(|&k| {
            let (part, obstacle) = scene.pair(k);
            let other = (obstacle >= m).then(|| scene.self_pairs()[obstacle - m].1);
            (polytope(part) || other.is_some_and(polytope))
                && (scene.parts()[part].body > 0 || other.is_some())
        })
        .collect();
    // The plan's poses among the plan's own obstacles (the ball and the
    // table of `panda_obstacles`) and three of the above that its path does
    // not meet (the second sphere, the floor, the capsule): the random sets'
    // box would hold the hand at the plan's start.
    let plan_obstacles = [
        Obstacle::Sphere {
            center: Vector3::new(0.64, -0.02, 0.46),
            radius: 0.06,
        },
        Obstacle::Box {
            center: Vector3::new(0.6, 0.0, 0.04),
            half_extents: Vector3::new(0.2, 0.45, 0.04),
            rpy: [0.0, 0.0, 0.0],
        },
        obstacles[1].clone(),
        obstacles[3].clone(),
        obstacles[4].clone(),
    ];
    let plan_scene = Scene::new(&model, &plan_obstacles).unwrap();
    for (label, qs, scene) in [
        ("", &about_zero, &scene),
        ("_within_limits", &within_limits, &scene),
        ("_plan_dense", &plan_dense, &plan_scene),
        ("_plan_dense_shuffled", &plan_dense_shuffled, &plan_scene),
        ("_plan_rows", &plan_rows, &plan_scene),
    ] {
        // Buffers (and GJK starts) of this scene, the sequence's first
        // query cold.
        let mut out = Clearances::new(scene);
        // What the query is made of: how many pairs reach GJK at each
        // distance (printed once).
        for within in [0.1, 0.25, f64::INFINITY] {
            let (mut exact, mut overlapping) = (0, 0);
            for q in qs {
                clearance_within(&model, &mut data, scene, q, within, &mut out).unwrap();
                for &k in &moving_polytope_pairs {
                    exact += usize::from(out.exact[k]);
                    overlapping += usize::from(out.exact[k] && out.pairs[k].distance < 0.0);
                }
            }
            eprintln!(
                "configurations{label}, within {within} m: {:.1} of {} pairs of a moving hull or box per pose exact (GJK; {:.1} of them overlapping: separating axes, box faces or EPA), {} pairs in all",
                exact as f64 / qs.len() as f64,
                moving_polytope_pairs.len(),
                overlapping as f64 / qs.len() as f64,
                scene.pair_count()
            );
        }
        // The counting pass above warmed the starts: begin cold again.
        out = Clearances::new(scene);
        let mut k = 0;
        group.bench_function(format!("clearance_with_gradients{label}"), |b| {
            b.iter(|| {
                k = (k + 1) % qs.len();
                clearance(&model, &mut data, scene, black_box(&qs[k]), &mut out).unwrap();
                black_box(out.pairs[0].distance)
            })
        });
        group.bench_function(format!("in_collision{label}"), |b| {
            b.iter(|| {
                k = (k + 1) % qs.len();
                black_box(in_collision(&model, &mut data, scene, black_box(&qs[k])).unwrap())
            })
        });
        // Exact for every pair within `within` m, a proven lower bound (the
        // bounding shapes', with its gradient) for the hull and box pairs
        // beyond: 0.25 m is the step's activation distance, 0.1 m its row
        // activation; −∞ bounds every hull or box pair (no GJK): forward
        // kinematics, the closed-form bounds, the exact capsule pairs, every
        // gradient.
        for (within, name) in [
            (f64::NEG_INFINITY, "-inf_no_gjk"),
            (0.1, "0.1m_with_gradients"),
            (0.25, "0.25m_with_gradients"),
        ] {
            group.bench_function(format!("clearance_within_{name}{label}"), |b| {
                b.iter(|| {
                    k = (k + 1) % qs.len();
                    clearance_within(
                        &model,
                        &mut data,
                        scene,
                        black_box(&qs[k]),
                        within,
                        &mut out,
                    )
                    .unwrap();
                    black_box(out.pairs[0].distance)
                })
            });
        }
    }
    group.finish();
}

/// Pose sequences the planner really queries, from one plan of the
/// shipped `panda_obstacles` benchmark (planned here, on this build): for
/// each of its first 16 converged step attempts, from the attempt's start
/// node to its result,
/// - the dense check's 101 evenly spaced poses along the step's cubic
///   (`dense_clearance`'s pose loop; its conservative advancement adds
///   poses between these), in the order it queries them: consecutive
///   poses ~1 % of a step apart;
/// - the step NLP's 20 clearance-row poses at the converged result
///   (`s = j/20`, `j = 1..20`, 21 torque samples), in order: consecutive
///   poses 5 % of a step apart (the NLP itself queries each row pose again
///   at the next iterate, nearer than that).
fn panda_plan_poses() -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    use adjconf::planning::{plan, StepStatus};
    use adjconf::scenario::{builtin, Scenario};
    use adjconf::trajectory::blend;
    let text = builtin()
        .iter()
        .find(|(n, _)| *n == "panda_obstacles")
        .expect("the shipped panda_obstacles benchmark")
        .1;
    let scenario = Scenario::from_toml_str(text, None).expect("a builtin scenario");
    let task = scenario
        .task
        .as_ref()
        .expect("a [task]")
        .plan_task(&scenario.solver);
    let scene = scenario.scene().expect("the benchmark's scene");
    let p = plan(&scenario.model, Some(&scene), &task, &|_, _| {}).expect("the benchmark plans");
    let (mut dense, mut rows) = (Vec::new(), Vec::new());
    let along = |q0: &[f64], q1: &[f64], s: f64| -> Vec<f64> {
        let h = blend(s).0;
        q0.iter().zip(q1).map(|(a, b)| a + (b - a) * h).collect()
    };
    for a in p
        .space
        .attempts
        .iter()
        .filter(|a| a.result.status == StepStatus::Converged)
        .take(16)
    {
        let from = p.space.configurations[a.from]
            .as_ref()
            .expect("an attempt starts at a configured node");
        for j in 0..101 {
            dense.push(along(from, &a.result.q, j as f64 / 100.0));
        }
        for j in 1..21 {
            rows.push(along(from, &a.result.q, j as f64 / 20.0));
        }
    }
    (dense, rows)
}

/// Thread CPU time: on a shared, loaded machine
/// the time the query costs, without the time the thread waits for a core.
struct ThreadCpuTime;

/// Seconds of CPU time this thread has used (`CLOCK_THREAD_CPUTIME_ID`).
fn thread_cpu_seconds() -> f64 {
    let t = rustix::time::clock_gettime(rustix::time::ClockId::ThreadCPUTime);
    t.tv_sec as f64 + 1e-9 * t.tv_nsec as f64
}

impl criterion::measurement::Measurement for ThreadCpuTime {
    type Intermediate = f64;
    type Value = f64;
    fn start(&self) -> f64 {
        thread_cpu_seconds()
    }
    fn end(&self, start: f64) -> f64 {
        (thread_cpu_seconds() - start) * 1e9
    }
    fn add(&self, a: &f64, b: &f64) -> f64 {
        a + b
    }
    fn zero(&self) -> f64 {
        0.0
    }
    fn to_f64(&self, v: &f64) -> f64 {
        *v
    }
    fn formatter(&self) -> &dyn criterion::measurement::ValueFormatter {
        &CpuMicroseconds
    }
}

/// Prints CPU nanoseconds as µs.
struct CpuMicroseconds;

impl criterion::measurement::ValueFormatter for CpuMicroseconds {
    fn scale_values(&self, _typical: f64, values: &mut [f64]) -> &'static str {
        values.iter_mut().for_each(|v| *v *= 1e-3);
        "µs (CPU)"
    }
    fn scale_throughputs(
        &self,
        _typical: f64,
        _throughput: &criterion::Throughput,
        values: &mut [f64],
    ) -> &'static str {
        self.scale_values(0.0, values)
    }
    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

/// The Panda group again, timed in thread CPU time (`panda_cpu`).
fn bench_panda_meshes_cpu(c: &mut Criterion<ThreadCpuTime>) {
    bench_panda_meshes_as(c, "panda_cpu");
}

criterion_group!(benches, bench, bench_by_kind, bench_panda_meshes);
criterion_group! {
    name = cpu;
    config = Criterion::default().with_measurement(ThreadCpuTime);
    targets = bench_panda_meshes_cpu
}
criterion_main!(benches, cpu);
