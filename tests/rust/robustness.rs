//! Bad sizes are errors naming the field and the limit, before anything
//! is allocated; long calls stop on their cancellation token.

use adjconf::cancel::Cancel;
use adjconf::error::check_count;
use adjconf::model::Model;
use adjconf::planning::{
    check_cells, plan, plan_cancellable, PlanTask, TrajectoryKind, MAX_PLAN_NODES, MAX_THREADS,
};
use adjconf::scenario::Scenario;
use adjconf::trajectory::{
    time_optimal, time_optimal_cancellable, StraightPath, ToppSettings, TorqueSamples,
    MAX_TORQUE_SAMPLES,
};
use adjconf::Error;
use proptest::prelude::*;

fn task() -> PlanTask {
    crate::planning::benchmark_task(1)
}

/// The field an `InvalidValue` names, or a panic saying what came instead.
fn field<T: std::fmt::Debug>(r: adjconf::Result<T>) -> String {
    match r {
        Err(Error::InvalidValue { what, .. }) => what,
        other => panic!("expected InvalidValue, got {other:?}"),
    }
}

fn free_scenario_with(replace: &str, by: &str) -> adjconf::Result<Scenario> {
    let text = adjconf::scenario::builtin()
        .iter()
        .find(|(name, _)| *name == "puma560_free")
        .unwrap()
        .1;
    assert!(text.contains(replace), "{replace} not in the scenario");
    Scenario::from_toml_str(&text.replace(replace, by), None)
}

#[test]
fn huge_cells_are_an_error_not_a_capacity_overflow() {
    let model = Model::puma560();
    for cells in [[10_000; 3], [usize::MAX; 3], [0, usize::MAX, 2]] {
        let t = PlanTask { cells, ..task() };
        assert_eq!(field(plan(&model, None, &t, &|_, _| {})), "task.cells");
    }
}

#[test]
fn too_many_threads_and_torque_samples_are_errors() {
    let model = Model::puma560();
    let t = PlanTask {
        threads: 1_000_000,
        ..task()
    };
    assert_eq!(field(plan(&model, None, &t, &|_, _| {})), "solver.threads");
    let mut t = task();
    t.step.torque_samples = 10_000_000;
    assert_eq!(field(plan(&model, None, &t, &|_, _| {})), "torque_samples");
    assert_eq!(field(TorqueSamples::new(usize::MAX, 6)), "torque_samples");
    assert!(TorqueSamples::new(MAX_TORQUE_SAMPLES, 6).is_ok());
}

#[test]
fn scenario_files_check_sizes_and_infinite_torque_limits_at_load() {
    let e = free_scenario_with("cells = [4, 3, 3]", "cells = [10000, 10000, 10000]");
    assert_eq!(field(e), "task.cells");
    let e = free_scenario_with("torque_samples = 21", "torque_samples = 10000000");
    assert_eq!(field(e), "task.torque_samples");
    let e = free_scenario_with(
        "\nr_min = 0.16",
        "\nr_min = 0.16\n\n[solver]\nthreads = 1000000",
    );
    assert_eq!(field(e), "solver.threads");
    let e = free_scenario_with(
        "preset = \"puma560\"",
        "preset = \"puma560\"\ntau_max = [inf, 186.4, 89.4, 24.2, 20.1, 21.3]",
    );
    assert_eq!(field(e), "robot.tau_max[0]");
    // The unchanged file still loads.
    assert!(free_scenario_with("\nr_min = 0.16", "\nr_min = 0.16").is_ok());
}

#[test]
fn topp_sizes_are_bounded() {
    let model = Model::puma560();
    let mut data = adjconf::algorithm::Data::new(&model);
    let path = StraightPath::new(&model, &[0.0; 6], &[0.3; 6]).unwrap();
    for (settings, what) in [
        (
            ToppSettings {
                grid_points: 1_000_000_000_000,
                ..Default::default()
            },
            "grid_points",
        ),
        (
            ToppSettings {
                grid_points: 1,
                ..Default::default()
            },
            "grid_points",
        ),
        (
            ToppSettings {
                check_per_interval: 1_000_000_000,
                ..Default::default()
            },
            "check_per_interval",
        ),
    ] {
        assert_eq!(
            field(time_optimal(&model, &mut data, &path, &settings)),
            what
        );
    }
}

#[test]
fn a_cancelled_token_stops_plan_topp_and_sampling() {
    let model = Model::puma560();
    let cancelled = Cancel::new();
    cancelled.cancel();
    let r = plan_cancellable(&model, None, &task(), &|_, _| {}, &cancelled);
    assert!(matches!(r, Err(Error::Cancelled { .. })), "{r:?}");
    let mut data = adjconf::algorithm::Data::new(&model);
    let path = StraightPath::new(&model, &[0.0; 6], &[0.3; 6]).unwrap();
    let r = time_optimal_cancellable(&model, &mut data, &path, &Default::default(), &cancelled);
    assert!(matches!(r, Err(Error::Cancelled { .. })), "{r:?}");
    // A finished plan's trajectories stop too, and run without the flag.
    let done = plan(&model, None, &task(), &|_, _| {}).unwrap();
    let r = done.sampled_cancellable(&model, TrajectoryKind::Chain, 1e-3, &cancelled);
    assert!(matches!(r, Err(Error::Cancelled { .. })), "{r:?}");
    let free = done.sampled_cancellable(&model, TrajectoryKind::Chain, 1e-3, &Cancel::new());
    assert_eq!(free.unwrap(), done.trajectory(&model, 1e-3).unwrap());
}

#[test]
fn cancelling_from_another_thread_ends_a_running_plan() {
    let model = Model::puma560();
    let cancel = Cancel::new();
    // Cancel from the progress report of the first level: the plan is
    // under way and must end with Cancelled instead of a result.
    let trigger = cancel.clone();
    let r = plan_cancellable(
        &model,
        None,
        &task(),
        &move |_, _| trigger.cancel(),
        &cancel,
    );
    assert!(matches!(r, Err(Error::Cancelled { .. })), "{r:?}");
}

#[test]
fn the_fastest_stage_stops_its_optimisation_when_cancelled() {
    // The plan hands its token to the fastest stage's SQP: a cancelled one
    // ends the optimisation at once, and the stage says so instead of
    // using a half-optimised curve.
    let model = Model::puma560();
    let task = task();
    let done = plan(&model, None, &task, &|_, _| {}).unwrap();
    let configs = done.path_configurations();
    let smoothed = done.report.smoothed_path_time;
    let free = adjconf::planning::fastest(&model, None, 0.0, &configs, smoothed, &task.fastest);
    assert!(free.iterations > 0, "{}", free.status);
    let cancelled = Cancel::new();
    cancelled.cancel();
    let mut settings = task.fastest.clone();
    settings.sqp.cancel = Some(cancelled);
    let stopped = adjconf::planning::fastest(&model, None, 0.0, &configs, smoothed, &settings);
    assert!(!stopped.used());
    assert!(
        stopped.status.contains("sqp: cancelled"),
        "{}",
        stopped.status
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// `check_cells` accepts exactly the lattices of at most MAX_PLAN_NODES
    /// nodes (the product computed exactly in u128).
    #[test]
    fn check_cells_matches_the_exact_node_count(
        a in prop_oneof![0usize..200, any::<usize>()],
        b in prop_oneof![0usize..200, any::<usize>()],
        c in prop_oneof![0usize..200, any::<usize>()],
    ) {
        let exact = [a, b, c].iter().try_fold(1u128, |acc, &x| {
            acc.checked_mul(x as u128 + 1)
        });
        let fits = exact.is_some_and(|n| n <= MAX_PLAN_NODES as u128);
        prop_assert_eq!(check_cells(&[a, b, c]).is_ok(), fits);
    }

    /// `check_count` accepts exactly `[min, max]`.
    #[test]
    fn check_count_is_the_closed_interval(v in any::<usize>(), min in 0usize..100, span in 0usize..MAX_THREADS) {
        let max = min + span;
        prop_assert_eq!(check_count("x", v, min, max, "why").is_ok(), v >= min && v <= max);
    }
}
