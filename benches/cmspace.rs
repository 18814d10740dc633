//! One full centre-of-mass-space plan of the doggett table-and-box scene:
//! both CM maps and all four strategies (multi-start minimax, SQP polish,
//! dense re-check, sampling with inverse dynamics).

// `criterion_group!` expands to an undocumented `pub fn`.
#![allow(missing_docs)]

use adjconf::cmspace::{plan, CmMaps, CmOptions, CmProblem, CmSpace, GoalParity};
use adjconf::collision::Polygon;
use adjconf::model::Planar2rParams;
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn doggett() -> CmProblem {
    CmProblem {
        params: Planar2rParams::default(),
        obstacles: vec![
            Polygon::new(
                "table",
                &[[5.0, -1.0], [8.0, -1.0], [8.0, -0.2], [5.0, -0.2]],
            )
            .unwrap(),
            Polygon::new("box", &[[5.5, -0.2], [6.5, -0.2], [6.5, 0.6], [5.5, 0.6]]).unwrap(),
        ],
        start: [-1.04, 1.43],
        goal_point: [6.0, 0.6],
        goal_parity: GoalParity::ElbowUp,
        duration: 1.0,
    }
}

fn bench(c: &mut Criterion) {
    let problem = doggett();
    let options = CmOptions::default();
    let mut group = c.benchmark_group("cmspace");
    group.sample_size(10);
    group.bench_function("plan_doggett_default", |b| {
        b.iter(|| plan(black_box(&problem), black_box(&options)).unwrap())
    });
    let no_margin = CmOptions {
        singular_margin: 0.0,
        ..CmOptions::default()
    };
    group.bench_function("plan_doggett_margin0", |b| {
        b.iter(|| plan(black_box(&problem), black_box(&no_margin)).unwrap())
    });
    let space = CmSpace::new(&problem.params).unwrap();
    group.bench_function("maps_121x121", |b| {
        b.iter(|| CmMaps::build(black_box(&space), black_box(&problem.obstacles), 121))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
