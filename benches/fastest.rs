//! The fastest-trajectory stage (SPEC §4 c) on its own, from the path of
//! each PUMA 560 benchmark: what a user waits for after the configuration
//! space is grown (shortcut, B-spline optimisation, time-optimal retiming,
//! dense re-verification).
//! `cargo bench -p adjconf --bench fastest`.

// `criterion_group!` expands to an undocumented `pub fn`.
#![allow(missing_docs)]

use adjconf::planning::{fastest, FastestSettings};
use adjconf::scenario::{builtin, Scenario};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn stage(c: &mut Criterion) {
    let mut group = c.benchmark_group("fastest stage");
    group.sample_size(10);
    for name in ["puma560_free", "puma560_sphere", "puma560_three_spheres"] {
        let text = builtin().iter().find(|(n, _)| *n == name).unwrap().1;
        let scenario = Scenario::from_toml_str(text, None).unwrap();
        let plan = scenario.plan(&|_, _| {}).unwrap();
        let configs = plan.path_configurations();
        let scene = scenario.scene().unwrap();
        let scene = (!scenario.obstacles.is_empty()).then_some(&scene);
        let margin = scenario.task.as_ref().unwrap().margin;
        let smoothed = plan.report.smoothed_path_time;
        let settings = FastestSettings::default();
        group.bench_function(name, |b| {
            b.iter(|| {
                black_box(fastest(
                    &scenario.model,
                    scene,
                    margin,
                    &configs,
                    smoothed,
                    &settings,
                ))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, stage);
criterion_main!(benches);
