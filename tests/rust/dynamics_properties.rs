//! Properties of the dynamics that hold for any robot and state (proptest):
//! the Jacobians equal finite differences, `M` is symmetric positive
//! definite, RNEA agrees with CRBA and the gravity vector, the power balance
//! holds, and the planar 2R torques equal their closed form.

use crate::common::{panda, ur5};
use adjconf::algorithm::{
    center_of_mass, com_jacobian, forward_kinematics, gravity_torque, mass_matrix, point_jacobian,
    point_position, rnea, Data,
};
use adjconf::model::{DhConvention, DhRow, Inertia, JointKind, Model, Planar2rParams};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix3xX, Vector3};
use proptest::prelude::*;
use std::sync::OnceLock;

fn robots() -> &'static [Model] {
    static ROBOTS: OnceLock<Vec<Model>> = OnceLock::new();
    ROBOTS.get_or_init(|| vec![Model::puma560(), ur5(), panda()])
}

/// A state within joint limits (clamped to ±π for unlimited joints).
fn state(model: &Model, unit: &[f64]) -> Vec<f64> {
    model
        .joints
        .iter()
        .zip(unit)
        .map(|(j, u)| {
            let lo = j.limits[0].max(-std::f64::consts::PI);
            let hi = j.limits[1].min(std::f64::consts::PI);
            lo + (hi - lo) * u
        })
        .collect()
}

fn tau(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64]) -> DVector<f64> {
    let mut data = Data::new(model);
    let mut t = vec![0.0; model.dof()];
    rnea(model, &mut data, q, qd, qdd, &mut t).unwrap();
    DVector::from_vec(t)
}

fn mass(model: &Model, q: &[f64]) -> DMatrix<f64> {
    let mut data = Data::new(model);
    let mut m = DMatrix::zeros(model.dof(), model.dof());
    mass_matrix(model, &mut data, q, &mut m).unwrap();
    m
}

fn shifted(q: &[f64], j: usize, h: f64) -> Vec<f64> {
    let mut q = q.to_vec();
    q[j] += h;
    q
}

/// Checks every property on one robot at one random state.
fn check_properties(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64]) {
    let n = model.dof();
    let mut data = Data::new(model);
    let h = 1e-6;

    // Point Jacobian of the last body's point (0.1, 0.05, 0.2) vs central differences.
    let at = Vector3::new(0.1, 0.05, 0.2);
    forward_kinematics(model, &mut data, q).unwrap();
    let p = point_position(&data, n, &at);
    let mut jac = Matrix3xX::zeros(n);
    point_jacobian(model, &data, n, &p, &mut jac).unwrap();
    for j in 0..n {
        forward_kinematics(model, &mut data, &shifted(q, j, h)).unwrap();
        let plus = point_position(&data, n, &at);
        forward_kinematics(model, &mut data, &shifted(q, j, -h)).unwrap();
        let minus = point_position(&data, n, &at);
        let fd = (plus - minus) / (2.0 * h);
        assert!(
            (fd - jac.column(j)).norm() < 1e-7,
            "point jacobian column {j}: {fd} vs {}",
            jac.column(j)
        );
    }

    // COM Jacobian vs central differences.
    if model.moving_mass() > 0.0 {
        let mut jc = Matrix3xX::zeros(n);
        com_jacobian(model, &mut data, q, &mut jc).unwrap();
        for j in 0..n {
            let plus = center_of_mass(model, &mut data, &shifted(q, j, h)).unwrap();
            let minus = center_of_mass(model, &mut data, &shifted(q, j, -h)).unwrap();
            let fd = (plus - minus) / (2.0 * h);
            assert!((fd - jc.column(j)).norm() < 1e-7, "com jacobian column {j}");
        }
    }

    // M symmetric positive definite.
    let m = mass(model, q);
    assert!((&m - m.transpose()).abs().max() < 1e-12, "M not symmetric");
    let eig = m.clone().symmetric_eigenvalues();
    assert!(eig.min() > 0.0, "M not positive definite: {eig}");

    // rnea(q, qd, qdd) − rnea(q, qd, 0) = M qdd.
    let zero = vec![0.0; n];
    let diff = tau(model, q, qd, qdd) - tau(model, q, qd, &zero);
    let mqdd = &m * DVector::from_column_slice(qdd);
    assert!(
        (&diff - &mqdd).abs().max() < 1e-9,
        "rnea vs M qdd: {diff} vs {mqdd}"
    );

    // rnea(q, 0, 0) = g(q).
    let mut g = vec![0.0; n];
    gravity_torque(model, &mut data, q, &mut g).unwrap();
    let g = DVector::from_vec(g);
    assert!(
        (tau(model, q, &zero, &zero) - &g).abs().max() < 1e-9,
        "rnea(q,0,0) vs g(q)"
    );

    // Power balance: qdᵀ(τ − g) = qdᵀ M qdd + ½ qdᵀ Ṁ qd, Ṁ by central differences along qd.
    let qd_v = DVector::from_column_slice(qd);
    let qp: Vec<f64> = q.iter().zip(qd).map(|(a, b)| a + h * b).collect();
    let qm: Vec<f64> = q.iter().zip(qd).map(|(a, b)| a - h * b).collect();
    let m_dot = (mass(model, &qp) - mass(model, &qm)) / (2.0 * h);
    let lhs = qd_v.dot(&(tau(model, q, qd, qdd) - &g));
    let rhs = qd_v.dot(&mqdd) + 0.5 * qd_v.dot(&(&m_dot * &qd_v));
    assert!(
        (lhs - rhs).abs() < 1e-6 * (1.0 + lhs.abs()),
        "power balance: {lhs} vs {rhs}"
    );
}

fn unit_vec(n: usize) -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(0.0..1.0f64, n)
}

fn rate_vec(n: usize, bound: f64) -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(-bound..bound, n)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn dynamics_properties_hold_on_the_three_robots(
        which in 0usize..3,
        u in unit_vec(7),
        qd in rate_vec(7, 2.0),
        qdd in rate_vec(7, 5.0),
    ) {
        let model = &robots()[which];
        let n = model.dof();
        let q = state(model, &u[..n]);
        check_properties(model, &q, &qd[..n], &qdd[..n]);
    }

    #[test]
    fn dynamics_properties_hold_on_random_dh_chains(
        modified in any::<bool>(),
        rows in prop::collection::vec(
            (any::<bool>(), -0.5..0.5f64, -3.2..3.2f64, -0.5..0.5f64, -1.0..1.0f64,
             0.1..5.0f64, prop::array::uniform3(-0.2..0.2f64), prop::array::uniform3(0.01..0.5f64)),
            1..7),
        u in unit_vec(7),
        qd in rate_vec(7, 2.0),
        qdd in rate_vec(7, 5.0),
    ) {
        let rows: Vec<DhRow> = rows.iter().map(|&(prismatic, a, alpha, d, offset, mass, com, diag)| DhRow {
            kind: if prismatic { JointKind::Prismatic } else { JointKind::Revolute },
            a, alpha, d, offset,
            limits: [-1.0, 1.0],
            inertia: Inertia {
                mass,
                com: Vector3::from(com),
                // A physically valid tensor: principal moments obey the triangle inequality.
                rotational: Matrix3::from_diagonal(&Vector3::new(diag[0] + diag[1], diag[1] + diag[2], diag[0] + diag[2])),
            },
            ..DhRow::default()
        }).collect();
        let convention = if modified { DhConvention::Modified } else { DhConvention::Standard };
        let model = Model::from_dh("random", convention, &rows).unwrap();
        let n = model.dof();
        let q = state(&model, &u[..n]);
        check_properties(&model, &q, &qd[..n], &qdd[..n]);
    }

    #[test]
    fn planar_2r_torques_equal_the_closed_form(
        l in prop::array::uniform2(0.5..5.0f64),
        m in prop::array::uniform2(0.1..3.0f64),
        frac in prop::array::uniform2(0.1..0.9f64),
        q in prop::array::uniform2(-3.0..3.0f64),
        qd in prop::array::uniform2(-2.0..2.0f64),
        qdd in prop::array::uniform2(-5.0..5.0f64),
    ) {
        let lc = [l[0] * frac[0], l[1] * frac[1]];
        let model = Model::planar2r(&Planar2rParams { lengths: l, masses: m, com: lc, ..Default::default() }).unwrap();
        // Textbook 2R dynamics (Spong), links as slender rods, I = m l² / 12 about the COM.
        let i1 = m[0] * l[0] * l[0] / 12.0;
        let i2 = m[1] * l[1] * l[1] / 12.0;
        let c2 = q[1].cos();
        let s2 = q[1].sin();
        let m11 = m[0] * lc[0].powi(2) + i1 + m[1] * (l[0].powi(2) + lc[1].powi(2) + 2.0 * l[0] * lc[1] * c2) + i2;
        let m12 = m[1] * (lc[1].powi(2) + l[0] * lc[1] * c2) + i2;
        let m22 = m[1] * lc[1].powi(2) + i2;
        let hh = m[1] * l[0] * lc[1] * s2;
        let tau1 = m11 * qdd[0] + m12 * qdd[1] - hh * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]);
        let tau2 = m12 * qdd[0] + m22 * qdd[1] + hh * qd[0] * qd[0];
        let t = tau(&model, &q, &qd, &qdd);
        prop_assert!((t[0] - tau1).abs() < 1e-9 * (1.0 + tau1.abs()), "{} vs {}", t[0], tau1);
        prop_assert!((t[1] - tau2).abs() < 1e-9 * (1.0 + tau2.abs()), "{} vs {}", t[1], tau2);
    }
}
