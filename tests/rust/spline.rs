//! The clamped C² spline and its timing under the torque limits, against
//! independent oracles: one dense linear system of all the spline's
//! conditions in monomial form, the closed form for three equally spaced
//! points, finite differences, the rest-to-rest cubic and its closed-form
//! minimum time, and plain RNEA on grids denser than the timing's.

use crate::common::{edge_times, spline_torque_ratio};
use adjconf::algorithm::{rnea, Data};
use adjconf::model::Model;
use adjconf::trajectory::{time_spline, CubicSpline, RestToRestCubic, SplinePiece, SplineTiming};
use adjconf::Error;
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

/// The oracle: one joint's clamped C² spline as monomials
/// `q(τ) = c0 + c1 τ + c2 τ² + c3 τ³` on each piece `τ ∈ [0, h_i]`, from one
/// dense system of its `4(L − 1)` conditions (interpolation at both ends of
/// each piece, rest at both ends, equal first and second derivatives at the
/// interior knots), solved by LU.
fn monomial_oracle(values: &[f64], h: &[f64]) -> Vec<[f64; 4]> {
    let m = h.len();
    let mut a = DMatrix::zeros(4 * m, 4 * m);
    let mut b = DVector::zeros(4 * m);
    let d1 = |k: usize, t: f64| k as f64 * t.powi(k as i32 - 1);
    let d2 = |k: usize, t: f64| (k * (k - 1)) as f64 * t.powi(k as i32 - 2);
    let mut row = 0;
    for i in 0..m {
        a[(row, 4 * i)] = 1.0;
        b[row] = values[i];
        row += 1;
        for k in 0..4 {
            a[(row, 4 * i + k)] = h[i].powi(k as i32);
        }
        b[row] = values[i + 1];
        row += 1;
    }
    a[(row, 1)] = 1.0;
    row += 1;
    for k in 1..4 {
        a[(row, 4 * (m - 1) + k)] = d1(k, h[m - 1]);
    }
    row += 1;
    for i in 0..m - 1 {
        for k in 1..4 {
            a[(row, 4 * i + k)] = d1(k, h[i]);
        }
        a[(row, 4 * (i + 1) + 1)] = -1.0;
        row += 1;
        for k in 2..4 {
            a[(row, 4 * i + k)] = d2(k, h[i]);
        }
        a[(row, 4 * (i + 1) + 2)] = -2.0;
        row += 1;
    }
    assert_eq!(row, 4 * m);
    let x = a.lu().solve(&b).unwrap();
    (0..m)
        .map(|i| [x[4 * i], x[4 * i + 1], x[4 * i + 2], x[4 * i + 3]])
        .collect()
}

fn close(what: &str, a: f64, b: f64, tol: f64) -> std::result::Result<(), TestCaseError> {
    prop_assert!(
        (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs())),
        "{what}: {a} vs {b}"
    );
    Ok(())
}

/// Waypoints (L × 2) and intervals for the property tests.
fn waypoints() -> impl Strategy<Value = (Vec<Vec<f64>>, Vec<f64>)> {
    (2..8usize).prop_flat_map(|l| {
        (
            prop::collection::vec(prop::collection::vec(-2.0..2.0f64, 2), l),
            prop::collection::vec(0.05..2.0f64, l - 1),
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn spline_matches_a_dense_solve_of_its_conditions((points, h) in waypoints()) {
        let spline = CubicSpline::new(&points, &h).unwrap();
        let (mut q, mut qd, mut qdd) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        for j in 0..2 {
            let values: Vec<f64> = points.iter().map(|p| p[j]).collect();
            let oracle = monomial_oracle(&values, &h);
            for (i, [c0, c1, c2, c3]) in oracle.iter().enumerate() {
                for s in [0.0, 0.2, 0.5, 0.9] {
                    let tau = s * h[i];
                    spline.evaluate(spline.knots()[i] + tau, &mut q, &mut qd, &mut qdd).unwrap();
                    close("q", q[j], c0 + tau * (c1 + tau * (c2 + tau * c3)), 1e-9)?;
                    close("qd", qd[j], c1 + tau * (2.0 * c2 + 3.0 * tau * c3), 1e-9)?;
                    close("qdd", qdd[j], 2.0 * c2 + 6.0 * tau * c3, 1e-9)?;
                }
            }
        }
    }

    #[test]
    fn spline_interpolates_is_c2_at_its_knots_and_starts_and_ends_at_rest((points, h) in waypoints()) {
        let spline = CubicSpline::new(&points, &h).unwrap();
        let (mut q, mut qd, mut qdd) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        for (t, p) in spline.knots().iter().zip(&points) {
            spline.evaluate(*t, &mut q, &mut qd, &mut qdd).unwrap();
            close("q at knot", q[0], p[0], 1e-12)?;
            close("q at knot", q[1], p[1], 1e-12)?;
        }
        for t in [0.0, spline.duration()] {
            spline.evaluate(t, &mut q, &mut qd, &mut qdd).unwrap();
            prop_assert!(qd[0].abs() < 1e-12 && qd[1].abs() < 1e-12, "moving at t = {t}: {qd:?}");
        }
        // Both sides of every interior knot: the end of one piece, the start of the next.
        let (mut l, mut ld, mut ldd) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        for i in 1..points.len() - 1 {
            spline.piece(i - 1).unwrap().sample(1.0, &mut l, &mut ld, &mut ldd).unwrap();
            spline.piece(i).unwrap().sample(0.0, &mut q, &mut qd, &mut qdd).unwrap();
            for j in 0..2 {
                close("q", l[j], q[j], 1e-10)?;
                close("qd", ld[j], qd[j], 1e-9)?;
                close("qdd", ldd[j], qdd[j], 1e-8)?;
            }
        }
        // Derivatives against central differences inside the pieces.
        let d = 1e-6;
        let (mut qp, mut qm, mut vp, mut vm, mut scratch) = ([0.0; 2], [0.0; 2], [0.0; 2], [0.0; 2], [0.0; 2]);
        for i in 0..h.len() {
            let t = spline.knots()[i] + 0.37 * h[i];
            spline.evaluate(t, &mut q, &mut qd, &mut qdd).unwrap();
            spline.evaluate(t + d, &mut qp, &mut vp, &mut scratch).unwrap();
            spline.evaluate(t - d, &mut qm, &mut vm, &mut scratch).unwrap();
            for j in 0..2 {
                close("qd vs differences", qd[j], (qp[j] - qm[j]) / (2.0 * d), 1e-5)?;
                close("qdd vs differences", qdd[j], (vp[j] - vm[j]) / (2.0 * d), 1e-5)?;
            }
        }
    }
}

#[test]
fn three_equally_spaced_points_match_the_closed_form() {
    // C² at the middle knot with v0 = v2 = 0: 4h·v1 = 3(q2 − q0), so
    // v1 = 3(q2 − q0)/(4h); and the first piece starts with
    // q̈(0) = (6(q1 − q0) − 2h·v1)/h².
    let (q0, q1, q2, h) = (0.3, 1.1, -0.4, 0.7);
    let spline = CubicSpline::new(&[[q0], [q1], [q2]], &[h, h]).unwrap();
    let (mut q, mut qd, mut qdd) = ([0.0], [0.0], [0.0]);
    spline.evaluate(h, &mut q, &mut qd, &mut qdd).unwrap();
    let v1 = 3.0 * (q2 - q0) / (4.0 * h);
    assert!(
        (q[0] - q1).abs() < 1e-14 && (qd[0] - v1).abs() < 1e-12,
        "{q:?} {qd:?}"
    );
    spline.evaluate(0.0, &mut q, &mut qd, &mut qdd).unwrap();
    let a0 = (6.0 * (q1 - q0) - 2.0 * h * v1) / (h * h);
    assert!((qdd[0] - a0).abs() < 1e-12, "{} vs {a0}", qdd[0]);
}

#[test]
fn two_waypoints_make_the_rest_to_rest_cubic() {
    let (from, to) = ([0.1, -0.5, 2.0], [0.7, 0.2, 1.5]);
    let spline = CubicSpline::new(&[from, to], &[0.4]).unwrap();
    let cubic = RestToRestCubic {
        from: &from,
        to: &to,
    };
    let (mut a, mut ad, mut add) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    let (mut b, mut bd, mut bdd) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    for k in 0..=10 {
        let s = k as f64 / 10.0;
        spline.evaluate(0.4 * s, &mut a, &mut ad, &mut add).unwrap();
        cubic.sample(s, 0.4, &mut b, &mut bd, &mut bdd);
        for j in 0..3 {
            assert!((a[j] - b[j]).abs() < 1e-14);
            assert!((ad[j] - bd[j]).abs() < 1e-12);
            assert!((add[j] - bdd[j]).abs() < 1e-11);
        }
    }
}

#[test]
fn ranges_are_exact_and_catch_the_overshoot_between_waypoints() {
    // A short piece between two equal waypoints, entered and left fast:
    // the spline overshoots them.
    let spline = CubicSpline::new(&[[0.0], [1.0], [1.0], [0.0]], &[1.0, 0.2, 1.0]).unwrap();
    let [lo, hi] = spline.ranges()[0];
    let (mut q, mut qd, mut qdd) = ([0.0], [0.0], [0.0]);
    let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
    let k = 200_000;
    for i in 0..=k {
        spline
            .evaluate(
                spline.duration() * i as f64 / k as f64,
                &mut q,
                &mut qd,
                &mut qdd,
            )
            .unwrap();
        min = min.min(q[0]);
        max = max.max(q[0]);
    }
    assert!(max > 1.01, "the spline overshoots: {max}");
    assert!(
        hi >= max - 1e-14 && hi <= max + 1e-9,
        "{hi} vs sampled {max}"
    );
    assert!(
        lo <= min + 1e-14 && lo >= min - 1e-9,
        "{lo} vs sampled {min}"
    );
}

fn names(e: &Error, field: &str) {
    assert!(e.to_string().contains(field), "'{e}' does not name {field}");
}

#[test]
fn bad_spline_inputs_give_clear_errors_and_leave_the_spline_unchanged() {
    names(&CubicSpline::new(&[[0.0]], &[]).unwrap_err(), "at least 2");
    let empty: [[f64; 0]; 2] = [[], []];
    names(&CubicSpline::new(&empty, &[1.0]).unwrap_err(), "points[0]");
    let ragged = [vec![0.0, 1.0], vec![0.0]];
    let e = CubicSpline::new(&ragged, &[1.0]).unwrap_err();
    assert!(matches!(e, Error::SizeMismatch { .. }), "{e}");
    names(&e, "points[1]");
    let e = CubicSpline::new(&[[0.0, 1.0], [f64::NAN, 0.0]], &[1.0]).unwrap_err();
    assert!(matches!(e, Error::NonFinite { .. }), "{e}");
    names(&e, "points[1][0]");
    names(
        &CubicSpline::new(&[[0.0], [1.0]], &[1.0, 1.0]).unwrap_err(),
        "intervals",
    );
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = CubicSpline::new(&[[0.0], [1.0], [2.0]], &[1.0, bad]).unwrap_err();
        names(&e, "intervals[1]");
        names(&e, "must be finite and > 0");
    }
    names(
        &CubicSpline::new(&[[0.0], [1.0], [2.0]], &[f64::MAX, f64::MAX]).unwrap_err(),
        "overflows",
    );
    let mut spline = CubicSpline::new(&[[0.0], [1.0], [0.5]], &[1.0, 2.0]).unwrap();
    let before = spline.clone();
    assert!(spline.set_intervals(&[1.0, -2.0]).is_err());
    assert_eq!(spline, before);
    let (mut q, mut qd, mut qdd) = ([0.0], [0.0], [0.0]);
    names(
        &spline
            .evaluate(f64::NAN, &mut q, &mut qd, &mut qdd)
            .unwrap_err(),
        "t",
    );
    names(
        &spline
            .evaluate(0.5, &mut q, &mut [0.0; 2], &mut qdd)
            .unwrap_err(),
        "qd",
    );
    // Outside [0, T] the spline rests at its ends.
    spline.evaluate(-1.0, &mut q, &mut qd, &mut qdd).unwrap();
    assert_eq!((q[0], qd[0]), (0.0, 0.0));
    spline.evaluate(99.0, &mut q, &mut qd, &mut qdd).unwrap();
    assert!((q[0] - 0.5).abs() < 1e-15 && qd[0].abs() < 1e-15);
    assert!(spline.piece(2).is_none());
    names(
        &SplinePiece::new(&[0.0], &[0.0, 1.0], &[1.0], &[0.0], 1.0).unwrap_err(),
        "v0",
    );
    names(
        &SplinePiece::new(&[0.0], &[0.0], &[1.0], &[0.0], 0.0).unwrap_err(),
        "duration",
    );
    names(
        &SplinePiece::new(&[0.0], &[0.0], &[f64::NAN], &[0.0], 1.0).unwrap_err(),
        "q1[0]",
    );
}

// ---------------------------------------------------------------------------
// Timing under the torque limits (PUMA 560).
// ---------------------------------------------------------------------------

const START: [f64; 6] = [-0.50, 1.07, -3.21, 0.0, 0.3, 0.0];
const GOAL: [f64; 6] = [-0.1047, 0.5886, -2.8502, -0.8, 1.3, 0.6];

/// Five waypoints from the benchmark start to its goal, off the straight line.
fn puma_waypoints() -> Vec<Vec<f64>> {
    (0..5)
        .map(|i| {
            let s = i as f64 / 4.0;
            let bump = (std::f64::consts::PI * s).sin();
            START
                .iter()
                .zip(&GOAL)
                .enumerate()
                .map(|(j, (a, b))| {
                    a + (b - a) * s + 0.1 * bump * if j % 2 == 0 { 1.0 } else { -1.0 }
                })
                .collect()
        })
        .collect()
}

#[test]
fn timed_spline_saturates_the_torques_on_a_denser_grid_and_beats_the_cubic_chain() {
    let model = Model::puma560();
    let mut data = Data::new(&model);
    let points = puma_waypoints();
    let edges = edge_times(&model, &points, 21);
    let settings = SplineTiming::default();
    let timed = time_spline(&model, &mut data, &points, &edges, &settings).unwrap();
    let chain: f64 = edges.iter().sum();
    eprintln!(
        "spline {:.4} s, chain {chain:.4} s, {} shapes",
        timed.time, timed.evaluations
    );
    assert!(timed.time < chain, "{} vs {chain}", timed.time);
    assert!((timed.spline.duration() - timed.time).abs() < 1e-15);
    // 16 × denser than the check grid, which is 16 × denser than the shaping grid.
    let dense = spline_torque_ratio(&model, &timed.spline, 16 * settings.check_samples);
    assert!(dense <= 1.0 + 1e-6, "dense ratio {dense}");
    assert!(
        (timed.torque_ratio - 1.0).abs() < 1e-9,
        "check ratio {}",
        timed.torque_ratio
    );
    // As fast as the limits allow: 0.5 % faster and some torque is exceeded.
    let faster: Vec<f64> = timed.spline.intervals().iter().map(|h| 0.995 * h).collect();
    let quicker = CubicSpline::new(&points, &faster).unwrap();
    assert!(spline_torque_ratio(&model, &quicker, settings.check_samples) > 1.0);
    // Within the joint limits, and the binding torque is where it says.
    for (joint, [lo, hi]) in model.joints.iter().zip(timed.spline.ranges()) {
        assert!(lo >= joint.limits[0] && hi <= joint.limits[1]);
    }
    let (t, joint) = timed.binding.unwrap();
    let (mut q, mut qd, mut qdd, mut tau) = ([0.0; 6], [0.0; 6], [0.0; 6], [0.0; 6]);
    timed.spline.evaluate(t, &mut q, &mut qd, &mut qdd).unwrap();
    rnea(&model, &mut data, &q, &qd, &qdd, &mut tau).unwrap();
    let [lo, hi] = model.joints[joint].torque_limits;
    assert!((tau[joint] / hi).max(tau[joint] / lo) > 1.0 - 1e-9);
}

#[test]
fn a_spline_of_two_waypoints_takes_the_cubics_minimum_time() {
    let model = Model::puma560();
    let mut data = Data::new(&model);
    let points = [START.to_vec(), GOAL.to_vec()];
    let settings = SplineTiming::default();
    // The rest-to-rest minimum on the same grid as the spline's check.
    let exact = edge_times(&model, &points, settings.check_samples + 1)[0];
    let timed = time_spline(&model, &mut data, &points, &[1.0], &settings).unwrap();
    assert!(
        (timed.time - exact).abs() < 1e-12 * exact,
        "{} vs {exact}",
        timed.time
    );
}

#[test]
fn bad_timing_inputs_give_clear_errors() {
    let model = Model::puma560();
    let mut data = Data::new(&model);
    let points = puma_waypoints();
    let h = [0.1; 4];
    let d = SplineTiming::default();
    let bad = [
        (SplineTiming { samples: 1, ..d }, "samples"),
        (
            SplineTiming {
                check_samples: 100,
                ..d
            },
            "check_samples",
        ),
        (
            SplineTiming {
                max_evaluations: 0,
                ..d
            },
            "max_evaluations",
        ),
    ];
    for (settings, field) in bad {
        names(
            &time_spline(&model, &mut data, &points, &h, &settings).unwrap_err(),
            field,
        );
    }
    let short: Vec<Vec<f64>> = points.iter().map(|p| p[..5].to_vec()).collect();
    names(
        &time_spline(&model, &mut data, &short, &h, &d).unwrap_err(),
        "points[0]",
    );
    names(
        &time_spline(&model, &mut data, &points, &h[..3], &d).unwrap_err(),
        "intervals",
    );
    let still = vec![START.to_vec(); 3];
    names(
        &time_spline(&model, &mut data, &still, &[0.1, 0.1], &d).unwrap_err(),
        "coincide",
    );
    // A pose on the way that gravity alone overloads.
    let mut weak = Model::puma560();
    weak.joints[1].torque_limits = [-5.0, 5.0];
    let e = time_spline(&weak, &mut data, &points, &h, &d).unwrap_err();
    assert!(matches!(e, Error::Infeasible { .. }), "{e}");
    names(&e, "joint2");
    // A joint that overshoots its limit between two waypoints on it (see
    // `ranges_are_exact_and_catch_the_overshoot_between_waypoints`).
    let plateau: Vec<Vec<f64>> = [0.0, 0.3, 0.3, 0.0]
        .iter()
        .map(|dq| {
            let mut q = START.to_vec();
            q[0] += dq;
            q
        })
        .collect();
    let mut tight = Model::puma560();
    tight.joints[0].limits[1] = START[0] + 0.3 + 1e-9;
    let e = time_spline(&tight, &mut data, &plateau, &[1.0, 0.2, 1.0], &d).unwrap_err();
    names(&e, "outside the limits");
    assert!(time_spline(&Model::puma560(), &mut data, &plateau, &[1.0, 0.2, 1.0], &d).is_ok());
}
