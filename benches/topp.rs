//! Time-optimal parameterisation of the PUMA 560 reference path (the
//! straight joint-space segment of `tests/data/puma560_toppra_reference.json`)
//! on 100 and 1000 grid points, with and without the dense torque re-check.
//! `benches/bench_topp.py` times toppra on the same problem.
//!
//! Run: `cargo bench -p adjconf --bench topp`.

// `criterion_group!` expands to an undocumented `pub fn`.
#![allow(missing_docs)]

use adjconf::algorithm::Data;
use adjconf::model::Model;
use adjconf::trajectory::{time_optimal, StraightPath, ToppSettings};
use criterion::{black_box, criterion_group, criterion_main, Criterion};

const Q_START: [f64; 6] = [
    0.0,
    0.785_398_163_397_448_3,
    -3.141_592_653_589_793,
    0.0,
    0.785_398_163_397_448_3,
    0.0,
];
const Q_END: [f64; 6] = [
    0.5,
    0.385_398_163_397_448_26,
    -2.541_592_653_589_793,
    0.3,
    0.485_398_163_397_448_3,
    0.2,
];

fn bench(c: &mut Criterion) {
    let model = Model::puma560();
    let mut data = Data::new(&model);
    let path = StraightPath::new(&model, &Q_START, &Q_END).unwrap();
    for grid_points in [100, 1000] {
        for (tag, check) in [("plain", 0), ("checked", 10)] {
            let settings = ToppSettings {
                grid_points,
                check_per_interval: check,
                ..ToppSettings::default()
            };
            let t = time_optimal(&model, &mut data, &path, &settings).unwrap();
            eprintln!("grid {grid_points} {tag}: duration {:.10} s", t.duration());
            c.bench_function(&format!("topp/{grid_points}/{tag}"), |b| {
                b.iter(|| time_optimal(&model, &mut data, black_box(&path), &settings).unwrap())
            });
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
