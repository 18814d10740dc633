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
