//! Kinematics and dynamics on the PUMA 560, UR5 and Panda: forward
//! kinematics, RNEA, gravity, mass matrix (CRBA), centre of mass.

// criterion's macros generate undocumented items.
#![allow(missing_docs)]

use adjconf::algorithm::{
    center_of_mass, forward_kinematics, gravity_torque, mass_matrix, rnea, Data,
};
use adjconf::model::Model;
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nalgebra::DMatrix;

fn state(n: usize, phase: f64) -> Vec<f64> {
    (0..n).map(|i| (0.37 * i as f64 + phase).sin()).collect()
}

fn bench_robot(c: &mut Criterion, name: &str, model: &Model) {
    let n = model.dof();
    let mut data = Data::new(model);
    let q = state(n, 0.1);
    let qd = state(n, 0.7);
    let qdd = state(n, 1.3);
    let mut tau = vec![0.0; n];
    let mut m = DMatrix::zeros(n, n);
    let mut group = c.benchmark_group(name);
    group.bench_function("forward_kinematics", |b| {
        b.iter(|| forward_kinematics(model, &mut data, black_box(&q)).unwrap())
    });
    group.bench_function("rnea", |b| {
        b.iter(|| {
            rnea(
                model,
                &mut data,
                black_box(&q),
                black_box(&qd),
                black_box(&qdd),
                &mut tau,
            )
            .unwrap()
        })
    });
    group.bench_function("gravity_torque", |b| {
        b.iter(|| gravity_torque(model, &mut data, black_box(&q), &mut tau).unwrap())
    });
    group.bench_function("mass_matrix", |b| {
        b.iter(|| mass_matrix(model, &mut data, black_box(&q), &mut m).unwrap())
    });
    group.bench_function("center_of_mass", |b| {
        b.iter(|| center_of_mass(model, &mut data, black_box(&q)).unwrap())
    });
    group.finish();
}

fn dynamics(c: &mut Criterion) {
    bench_robot(c, "puma560", &Model::puma560());
    bench_robot(c, "ur5", &Model::ur5());
    bench_robot(c, "panda", &Model::panda());
}

criterion_group!(benches, dynamics);
criterion_main!(benches);
