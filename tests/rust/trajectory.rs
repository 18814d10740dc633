//! The rest-to-rest cubic and its closed-form minimum time.

use adjconf::algorithm::{rnea, Data};
use adjconf::model::Model;
use adjconf::trajectory::{minimum_time, torque_ratio, RestToRestCubic, TorqueSamples};
use adjconf::Error;
use proptest::prelude::*;

/// The largest torque ratio at the N_s samples of the cubic of duration t,
/// by plain RNEA (an oracle independent of the a/t² + g split).
fn sample_ratio(model: &Model, from: &[f64], to: &[f64], t: f64, samples: usize) -> f64 {
    let n = model.dof();
    let mut data = Data::new(model);
    let (mut q, mut qd, mut qdd, mut tau) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let cubic = RestToRestCubic { from, to };
    let mut worst: f64 = 0.0;
    for j in 0..samples {
        cubic.sample(
            j as f64 / (samples - 1) as f64,
            t,
            &mut q,
            &mut qd,
            &mut qdd,
        );
        rnea(model, &mut data, &q, &qd, &qdd, &mut tau).unwrap();
        for (x, joint) in tau.iter().zip(&model.joints) {
            let [lo, hi] = joint.torque_limits;
            worst = worst.max(if *x > 0.0 { x / hi } else { x / lo });
        }
    }
    worst
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]
    #[test]
    fn minimum_time_makes_the_binding_torque_exactly_saturate(
        step in prop::collection::vec(-0.3..0.3f64, 6),
    ) {
        let model = Model::puma560();
        let from = [-0.50, 1.07, -3.21, 0.0, 0.3, 0.0];
        let to: Vec<f64> = from.iter().zip(&step).map(|(a, b)| a + b).collect();
        let mut data = Data::new(&model);
        let mut samples = TorqueSamples::new(21, 6).unwrap();
        samples.compute(&model, &mut data, &from, &to).unwrap();
        let t = minimum_time(&model, &samples).unwrap();
        prop_assert!(t.time > 0.0 && t.binding.is_some());
        let at = sample_ratio(&model, &from, &to, t.time, 21);
        prop_assert!((at - 1.0).abs() < 1e-9, "ratio at t* = {at}");
        prop_assert!(sample_ratio(&model, &from, &to, 0.999 * t.time, 21) > 1.0);
        prop_assert!(sample_ratio(&model, &from, &to, 1.001 * t.time, 21) < 1.0);
        // The dense ratio between samples can only be larger.
        let dense = torque_ratio(&model, &mut data, &from, &to, t.time, 201).unwrap();
        prop_assert!(dense >= at - 1e-12);
    }
}

#[test]
fn a_pose_that_gravity_alone_overloads_is_infeasible() {
    let mut model = Model::puma560();
    model.joints[1].torque_limits = [-5.0, 5.0];
    let q = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]; // arm stretched: joint 2 holds ~ 37 N·m
    let mut data = Data::new(&model);
    let mut samples = TorqueSamples::new(5, 6).unwrap();
    samples.compute(&model, &mut data, &q, &q).unwrap();
    let e = minimum_time(&model, &samples).unwrap_err();
    assert!(matches!(e, Error::Infeasible { .. }), "{e}");
    assert!(e.to_string().contains("joint2"), "{e}");
}

#[test]
fn no_motion_takes_no_time_and_bad_sample_counts_are_rejected() {
    let model = Model::puma560();
    let q = [0.0, 0.7854, -3.1416, 0.0, 0.7854, 0.0];
    let mut data = Data::new(&model);
    let mut samples = TorqueSamples::new(3, 6).unwrap();
    samples.compute(&model, &mut data, &q, &q).unwrap();
    assert_eq!(minimum_time(&model, &samples).unwrap().time, 0.0);
    assert!(TorqueSamples::new(1, 6).is_err());
    assert!(torque_ratio(&model, &mut data, &q, &q, -1.0, 11).is_err());
}
