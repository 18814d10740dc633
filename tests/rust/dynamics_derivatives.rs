//! Exact RNEA derivatives (tangent passes) against central finite
//! differences, and `∂τ/∂q̈` against the mass matrix.

use crate::common::{panda, ur5};
use adjconf::algorithm::{mass_matrix, rnea, rnea_partials, Data, RneaTangent};
use adjconf::model::Model;
use nalgebra::DMatrix;
use proptest::prelude::*;

fn check(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64]) {
    let n = model.dof();
    let mut data = Data::new(model);
    let mut tangent = RneaTangent::new(model);
    let mut tau = vec![0.0; n];
    let (mut dq, mut dqd) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
    rnea_partials(
        model,
        &mut data,
        &mut tangent,
        q,
        qd,
        qdd,
        &mut tau,
        &mut dq,
        &mut dqd,
    )
    .unwrap();
    let h = 1e-6;
    let eval = |q: &[f64], qd: &[f64], qdd: &[f64]| {
        let mut d = Data::new(model);
        let mut t = vec![0.0; n];
        rnea(model, &mut d, q, qd, qdd, &mut t).unwrap();
        t
    };
    for k in 0..n {
        for (which, jac) in [(0, &dq), (1, &dqd)] {
            let (mut p, mut m) = ((q.to_vec(), qd.to_vec()), (q.to_vec(), qd.to_vec()));
            if which == 0 {
                p.0[k] += h;
                m.0[k] -= h;
            } else {
                p.1[k] += h;
                m.1[k] -= h;
            }
            let (tp, tm) = (eval(&p.0, &p.1, qdd), eval(&m.0, &m.1, qdd));
            for r in 0..n {
                let fd = (tp[r] - tm[r]) / (2.0 * h);
                assert!(
                    (fd - jac[(r, k)]).abs() < 1e-5 * (1.0 + fd.abs()),
                    "{} d tau[{r}]/d {}[{k}]: exact {} vs fd {fd}",
                    model.name,
                    ["q", "qd"][which],
                    jac[(r, k)]
                );
            }
        }
    }
    // Along q̈ the derivative is the mass matrix.
    let mut m = DMatrix::zeros(n, n);
    mass_matrix(model, &mut data, q, &mut m).unwrap();
    tangent
        .primal(model, &mut data, q, qd, qdd, &model.gravity, &mut tau)
        .unwrap();
    let zero = vec![0.0; n];
    let mut col = vec![0.0; n];
    for k in 0..n {
        let mut e = vec![0.0; n];
        e[k] = 1.0;
        tangent
            .directional(&data, &zero, &zero, &e, &mut col)
            .unwrap();
        for r in 0..n {
            assert!((col[r] - m[(r, k)]).abs() < 1e-10, "d tau/d qdd vs M");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn tangent_rnea_equals_finite_differences(
        which in 0usize..3,
        q in prop::collection::vec(-1.5..1.5f64, 7),
        qd in prop::collection::vec(-2.0..2.0f64, 7),
        qdd in prop::collection::vec(-5.0..5.0f64, 7),
    ) {
        let model = match which { 0 => Model::puma560(), 1 => ur5(), _ => panda() };
        let n = model.dof();
        check(&model, &q[..n], &qd[..n], &qdd[..n]);
    }
}

/// The single-joint and rate-only tangents are [`RneaTangent::directional`]
/// along those sparse directions, to the bit (they only skip terms that
/// are exact zeros there), so a step NLP's derivatives are unchanged.
fn sparse_directions_match(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64], scale: [f64; 3]) {
    let n = model.dof();
    let mut data = Data::new(model);
    let mut tangent = RneaTangent::new(model);
    let mut tau = vec![0.0; n];
    tangent
        .primal(model, &mut data, q, qd, qdd, &model.gravity, &mut tau)
        .unwrap();
    let (mut dense, mut sparse) = (vec![0.0; n], vec![0.0; n]);
    let same = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .all(|(x, y)| x.to_bits() == y.to_bits() || (*x == 0.0 && *y == 0.0))
    };
    for l in 0..n {
        let (mut dq, mut dqd, mut dqdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        dq[l] = scale[0];
        dqd[l] = scale[1];
        dqdd[l] = scale[2];
        tangent
            .directional(&data, &dq, &dqd, &dqdd, &mut dense)
            .unwrap();
        tangent
            .joint_direction(&data, l, scale, &mut sparse)
            .unwrap();
        assert!(
            same(&dense, &sparse),
            "{} joint {l}: {dense:?} vs {sparse:?}",
            model.name
        );
    }
    let zero = vec![0.0; n];
    let rates: Vec<f64> = qd.iter().map(|v| v * scale[1]).collect();
    let accelerations: Vec<f64> = qdd.iter().map(|v| v * scale[2]).collect();
    tangent
        .directional(&data, &zero, &rates, &accelerations, &mut dense)
        .unwrap();
    tangent
        .rate_direction(&data, &rates, &accelerations, &mut sparse)
        .unwrap();
    assert!(
        same(&dense, &sparse),
        "{} rates: {dense:?} vs {sparse:?}",
        model.name
    );
    // Bad input is an error, not a panic.
    assert!(tangent
        .joint_direction(&data, n, scale, &mut sparse)
        .is_err());
    assert!(tangent
        .joint_direction(&data, 0, [f64::NAN, 0.0, 0.0], &mut sparse)
        .is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]
    #[test]
    fn sparse_tangents_equal_the_dense_tangent_to_the_bit(
        which in 0usize..3,
        q in prop::collection::vec(-2.5..2.5f64, 7),
        qd in prop::collection::vec(-2.0..2.0f64, 7),
        qdd in prop::collection::vec(-5.0..5.0f64, 7),
        scale in prop::array::uniform3(-3.0..3.0f64),
    ) {
        let model = match which { 0 => Model::puma560(), 1 => ur5(), _ => panda() };
        let n = model.dof();
        sparse_directions_match(&model, &q[..n], &qd[..n], &qdd[..n], scale);
    }
}
