//! Time-optimal path parameterisation against the published reference of
//! the PUMA 560 (computed with toppra, and independently by integrating the
//! extremal path accelerations), a closed form, and bad inputs.

use crate::common::{fixture, vec_of};
use adjconf::algorithm::{rnea, Data};
use adjconf::model::{Model, Planar2rParams};
use adjconf::trajectory::topp::dense_torque_ratio;
use adjconf::trajectory::{time_optimal, Discretisation, StraightPath, ToppSettings};
use nalgebra::Vector3;

/// The PUMA with the reference problem's torque limits and its path.
fn reference_problem() -> (Model, StraightPath, serde_json::Value) {
    let reference = fixture("puma560_toppra_reference.json");
    let problem = &reference["problem"];
    let mut model = Model::puma560();
    for (joint, limit) in model.joints.iter_mut().zip(vec_of(&problem["tau_max"])) {
        joint.torque_limits = [-limit, limit];
    }
    let path = StraightPath::new(
        &model,
        &vec_of(&problem["q_start"]),
        &vec_of(&problem["q_end"]),
    )
    .unwrap();
    (model, path, reference)
}

#[test]
fn the_discretised_optimum_matches_toppra_on_its_grid() {
    let (model, path, reference) = reference_problem();
    let mut data = Data::new(&model);
    let settings = ToppSettings {
        grid_points: 100,
        check_per_interval: 0,
        discretisation: Discretisation::Collocation,
        ..ToppSettings::default()
    };
    let timing = time_optimal(&model, &mut data, &path, &settings).unwrap();
    let expected = reference["duration_s"].as_f64().unwrap();
    assert!(
        (timing.duration() - expected).abs() < 1e-6 * expected,
        "{} vs toppra {expected}",
        timing.duration()
    );
    let sd = vec_of(&reference["collocation_100"]["sd_at_gridpoints"]);
    assert_eq!(sd.len(), timing.sd.len());
    for (i, (ours, theirs)) in timing.sd.iter().zip(&sd).enumerate() {
        assert!(
            (ours - theirs).abs() < 1e-5 * (1.0 + theirs),
            "sd[{i}]: {ours} vs {theirs}"
        );
    }
}

#[test]
fn the_interpolation_scheme_matches_toppra_on_its_grid_and_holds_both_sides_of_every_grid_point() {
    let (model, path, reference) = reference_problem();
    let mut data = Data::new(&model);
    let settings = ToppSettings {
        grid_points: 100,
        check_per_interval: 0,
        discretisation: Discretisation::Interpolation,
        ..ToppSettings::default()
    };
    let timing = time_optimal(&model, &mut data, &path, &settings).unwrap();
    let expected = reference["interpolation_100"]["duration_ParametrizeConstAccel_s"]
        .as_f64()
        .unwrap();
    assert!(
        (timing.duration() - expected).abs() < 1e-6 * expected,
        "{} vs toppra {expected}",
        timing.duration()
    );
    let sd = vec_of(&reference["interpolation_100"]["sd_at_gridpoints"]);
    for (i, (ours, theirs)) in timing.sd.iter().zip(&sd).enumerate() {
        assert!(
            (ours - theirs).abs() < 1e-5 * (1.0 + theirs),
            "sd[{i}]: {ours} vs {theirs}"
        );
    }
    // At the end of each interval (path acceleration still u_i) the torques
    // hold the limits up to the toppra value's own rounding.
    let ratio = dense_torque_ratio(&model, &mut data, &path, &timing, 1).unwrap();
    assert!(ratio <= 1.0 + 1e-9, "{ratio}");
}

#[test]
fn a_fine_grid_approaches_the_continuous_optimum() {
    let (model, path, reference) = reference_problem();
    let mut data = Data::new(&model);
    let continuous = reference["continuous_optimum_independent"]["duration_s"]
        .as_f64()
        .unwrap();
    let settings = ToppSettings {
        grid_points: 2000,
        check_per_interval: 0,
        ..ToppSettings::default()
    };
    let timing = time_optimal(&model, &mut data, &path, &settings).unwrap();
    // toppra's own 2000-point collocation is 1.8e-5 s below it.
    assert!(
        (timing.duration() - continuous).abs() < 5e-5,
        "{} vs {continuous}",
        timing.duration()
    );
}

#[test]
fn the_checked_timing_keeps_every_torque_within_its_limit() {
    let (model, path, reference) = reference_problem();
    let mut data = Data::new(&model);
    let timing = time_optimal(&model, &mut data, &path, &ToppSettings::default()).unwrap();
    // Re-sampled four times finer than the check inside time_optimal.
    let ratio = dense_torque_ratio(&model, &mut data, &path, &timing, 40).unwrap();
    assert!(ratio <= 1.0 + 1e-3, "torque ratio {ratio}");
    // Independently of PathTiming::state: τ by RNEA at its own states.
    let n = model.dof();
    let (mut q, mut qd, mut qdd, mut tau) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    timing.state(&path, 0.5 * timing.duration(), &mut q, &mut qd, &mut qdd);
    rnea(&model, &mut data, &q, &qd, &qdd, &mut tau).unwrap();
    assert!(tau
        .iter()
        .zip(&model.joints)
        .all(|(t, j)| t.abs() <= j.torque_limits[1] * 1.001));
    // The price of the dense check is small: within 1 % of the discretised optimum.
    let plain = reference["duration_s"].as_f64().unwrap();
    assert!(timing.duration() >= plain * (1.0 - 1e-6) && timing.duration() < 1.01 * plain);
}

#[test]
fn a_single_joint_without_gravity_is_bang_bang_in_closed_form() {
    // Planar 2R, no gravity, joint 1 moves alone: τ₁ = M₁₁(q₂) s̈ Δq and
    // the minimum time is 2 √(Δq M₁₁ / τ_max) with the switch half-way
    // (joint 2 is given a limit it cannot reach).
    let mut model = Model::planar2r(&Planar2rParams::default()).unwrap();
    model.gravity = Vector3::zeros();
    let tau_max = 5.0;
    model.joints[0].torque_limits = [-tau_max, tau_max];
    model.joints[1].torque_limits = [-1e6, 1e6];
    let mut data = Data::new(&model);
    let (q0, q1) = ([0.2, 0.7], [1.4, 0.7]);
    let mut m = nalgebra::DMatrix::zeros(2, 2);
    adjconf::algorithm::mass_matrix(&model, &mut data, &q0, &mut m).unwrap();
    let expected = 2.0 * ((q1[0] - q0[0]) * m[(0, 0)] / tau_max).sqrt();
    let path = StraightPath::new(&model, &q0, &q1).unwrap();
    let settings = ToppSettings {
        grid_points: 101,
        check_per_interval: 0,
        ..ToppSettings::default()
    };
    let timing = time_optimal(&model, &mut data, &path, &settings).unwrap();
    assert!(
        (timing.duration() - expected).abs() < 1e-9 * expected,
        "{} vs {expected}",
        timing.duration()
    );
    let (s, sd, _) = timing.at(0.5 * expected);
    assert!((s - 0.5).abs() < 1e-9 && sd > 0.0);
}

#[test]
fn bad_inputs_are_errors_that_say_what() {
    let (model, path, _) = reference_problem();
    let mut data = Data::new(&model);
    let one_point = ToppSettings {
        grid_points: 1,
        ..ToppSettings::default()
    };
    let e = time_optimal(&model, &mut data, &path, &one_point).unwrap_err();
    assert!(e.to_string().contains("grid_points"), "{e}");
    assert!(StraightPath::new(&model, &[0.0; 5], &[0.0; 6]).is_err());
    assert!(StraightPath::new(&model, &[f64::NAN; 6], &[0.0; 6]).is_err());
    // Limits below the static gravity torque: no speed is admissible.
    let mut weak = model.clone();
    for j in &mut weak.joints {
        j.torque_limits = [-0.01, 0.01];
    }
    let e = time_optimal(&weak, &mut data, &path, &ToppSettings::default()).unwrap_err();
    assert!(e.to_string().contains("torque limits"), "{e}");
    // Standing still takes no time.
    let still = StraightPath::new(&model, &[0.1; 6], &[0.1; 6]).unwrap();
    let timing = time_optimal(&model, &mut data, &still, &ToppSettings::default()).unwrap();
    assert_eq!(timing.duration(), 0.0);
    let other = Model::planar2r(&Planar2rParams::default()).unwrap();
    let short = StraightPath::new(&other, &[0.0; 2], &[1.0; 2]).unwrap();
    assert!(time_optimal(&model, &mut data, &short, &ToppSettings::default()).is_err());
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(16))]
    /// The rest-to-rest cubic follows the same straight path with one
    /// particular time law, so the time-optimal one can only be faster;
    /// and whatever the path, the checked timing keeps the torques within
    /// their limits when re-sampled more finely than it was checked.
    #[test]
    fn never_slower_than_the_rest_to_rest_cubic_on_the_same_path(
        step in proptest::collection::vec(-0.4..0.4f64, 6),
    ) {
        use adjconf::trajectory::{minimum_time, TorqueSamples};
        let model = Model::puma560();
        let from = [-0.50, 1.07, -3.21, 0.0, 0.3, 0.0];
        let to: Vec<f64> = from.iter().zip(&step).map(|(a, b)| a + b).collect();
        let mut data = Data::new(&model);
        let mut samples = TorqueSamples::new(401, 6).unwrap();
        samples.compute(&model, &mut data, &from, &to).unwrap();
        let cubic = minimum_time(&model, &samples).unwrap().time;
        let path = StraightPath::new(&model, &from, &to).unwrap();
        let timing = time_optimal(&model, &mut data, &path, &ToppSettings::default()).unwrap();
        proptest::prop_assert!(timing.duration() > 0.0 && timing.duration().is_finite());
        proptest::prop_assert!(timing.duration() <= cubic, "TOPP {} > cubic {cubic}", timing.duration());
        let ratio = dense_torque_ratio(&model, &mut data, &path, &timing, 40).unwrap();
        proptest::prop_assert!(ratio <= 1.0 + 2e-3, "ratio {ratio}");
    }
}
