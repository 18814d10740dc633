//! The step shortcuts (certificates) change no plan: on every PUMA 560
//! benchmark the plan with them and the plan without them both equal the
//! fingerprint recorded before the shortcuts existed
//! (`tests/data/planning_baseline.json`, written by the example
//! `plan_fingerprint`): attempts, the converged and failed attempts, the
//! nodes, the connections, the path, its edge times and configurations.
//! Also: the time limit, and the typed failure kinds of the report.

use adjconf::planning::{plan, Neighbourhood, Plan, StepStatus};
use adjconf::scenario::{builtin, Scenario};
use serde_json::Value;

fn baseline() -> Vec<Value> {
    serde_json::from_str(include_str!("../data/planning_baseline.json")).unwrap()
}

fn scenario(name: &str) -> Scenario {
    let (_, text) = builtin().iter().find(|(n, _)| *n == name).unwrap();
    Scenario::from_toml_str(text, None).unwrap()
}

fn plan_with(scenario: &Scenario, shortcuts: bool, time_limit: f64) -> Plan {
    let mut task = scenario.task.as_ref().unwrap().plan_task(&scenario.solver);
    task.step.shortcuts = shortcuts;
    task.time_limit = time_limit;
    let scene = scenario.scene().unwrap();
    let scene = (!scenario.obstacles.is_empty()).then_some(&scene);
    plan(&scenario.model, scene, &task, &|_, _| {}).unwrap()
}

fn pairs(plan: &Plan, converged: bool) -> Vec<Value> {
    plan.space
        .attempts
        .iter()
        .filter(|a| a.result.converged() == converged)
        .map(|a| serde_json::json!([a.from, a.to]))
        .collect()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(1.0)
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// Asserts that `plan` has the recorded fingerprint `want`.
fn assert_same(label: &str, plan: &Plan, want: &Value) {
    let r = &plan.report;
    let count = |key: &str| want[key].as_u64().unwrap() as usize;
    assert_eq!(r.attempts, count("attempts"), "{label}: attempts");
    assert_eq!(r.converged, count("converged"), "{label}: converged");
    assert_eq!(
        r.nodes_configured,
        count("nodes_configured"),
        "{label}: nodes"
    );
    assert_eq!(r.connections, count("connections"), "{label}: connections");
    assert_eq!(r.connections_tried, count("connections_tried"), "{label}");
    assert_eq!(r.levels, count("levels"), "{label}: levels");
    assert_eq!(
        pairs(plan, true),
        *want["converged_attempts"].as_array().unwrap(),
        "{label}: converged set"
    );
    assert_eq!(
        pairs(plan, false),
        *want["failed_attempts"].as_array().unwrap(),
        "{label}: failed set"
    );
    let path: Vec<usize> = want["path"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_u64().unwrap() as usize)
        .collect();
    assert_eq!(plan.path.as_ref(), Some(&path), "{label}: path");
    assert!(
        close(r.path_time, want["path_time"].as_f64().unwrap()),
        "{label}: path time {}",
        r.path_time
    );
    assert!(
        close(
            r.mean_motion_time,
            want["mean_motion_time"].as_f64().unwrap()
        ),
        "{label}"
    );
    let times = floats(&want["path_edge_times"]);
    assert_eq!(plan.path_edge_times.len(), times.len(), "{label}");
    for (a, b) in plan.path_edge_times.iter().zip(&times) {
        assert!(close(*a, *b), "{label}: edge time {a} vs {b}");
    }
    let configurations = want["path_configurations"].as_array().unwrap();
    for (q, w) in plan.path_configurations().iter().zip(configurations) {
        for (a, b) in q.iter().zip(floats(w)) {
            assert!(close(*a, b), "{label}: path configuration {a} vs {b}");
        }
    }
}

#[test]
fn shortcuts_leave_every_puma_benchmark_plan_as_recorded_before_them() {
    let recorded = baseline();
    let mut certified = 0;
    for (name, _) in builtin().iter().filter(|(n, _)| n.starts_with("puma560")) {
        let want = recorded.iter().find(|v| v["name"] == *name).unwrap();
        let s = scenario(name);
        let with = plan_with(&s, true, f64::INFINITY);
        let without = plan_with(&s, false, f64::INFINITY);
        assert_same(&format!("{name} with shortcuts"), &with, want);
        assert_same(&format!("{name} without shortcuts"), &without, want);
        assert!(without
            .space
            .attempts
            .iter()
            .all(|a| !matches!(a.result.status, StepStatus::Certified(_))));
        certified += with
            .space
            .attempts
            .iter()
            .filter(|a| matches!(a.result.status, StepStatus::Certified(_)))
            .count();
    }
    // The shortcuts do something: most failures on the obstacle scenes are certified.
    assert!(certified > 100, "only {certified} attempts certified");
}

/// The two finer three-spheres grids of the fingerprint (about a minute
/// without shortcuts, so only the plan with them is compared).
#[test]
#[ignore]
fn shortcuts_leave_the_fine_three_spheres_grids_as_recorded() {
    let recorded = baseline();
    for (cells, neighbourhood) in [
        ([8, 6, 6], Neighbourhood::TwentySix),
        ([12, 9, 9], Neighbourhood::Six),
    ] {
        let mut s = scenario("puma560_three_spheres");
        let task = s.task.as_mut().unwrap();
        task.cells = cells;
        task.neighbourhood = neighbourhood;
        let name = format!(
            "puma560_three_spheres_{}x{}x{}_n{}",
            cells[0],
            cells[1],
            cells[2],
            if neighbourhood == Neighbourhood::Six {
                6
            } else {
                26
            }
        );
        let want = recorded
            .iter()
            .find(|v| v["name"] == name.as_str())
            .unwrap();
        assert_same(&name, &plan_with(&s, true, f64::INFINITY), want);
    }
}

#[test]
fn a_time_limit_ends_the_plan_with_what_it_has_and_says_so() {
    let s = scenario("puma560_three_spheres");
    let full = plan_with(&s, false, f64::INFINITY);
    assert!(!full.report.time_limit_reached);
    let cut = plan_with(&s, false, 0.02);
    assert!(cut.report.time_limit_reached);
    assert!(cut.report.attempts < full.report.attempts);
    // What was done is a prefix of the full plan's work, level by level.
    for (a, b) in cut.space.attempts.iter().zip(&full.space.attempts) {
        if a.level < cut.report.levels.saturating_sub(1) {
            assert_eq!(
                (a.from, a.to, a.result.converged()),
                (b.from, b.to, b.result.converged())
            );
        }
    }
    let mut task = s.task.as_ref().unwrap().plan_task(&s.solver);
    for bad in [0.0, -1.0, f64::NAN] {
        task.time_limit = bad;
        let e = plan(&s.model, None, &task, &|_, _| {}).unwrap_err();
        assert!(e.to_string().contains("solver.time_limit"), "{e}");
    }
    let text = include_str!("../../crates/adjconf-core/data/scenarios/puma560_free.toml");
    let e =
        Scenario::from_toml_str(&format!("{text}\n[solver]\ntime_limit = 0\n"), None).unwrap_err();
    assert!(e.to_string().contains("solver.time_limit"), "{e}");
    let ok =
        Scenario::from_toml_str(&format!("{text}\n[solver]\ntime_limit = 2.5\n"), None).unwrap();
    assert_eq!(ok.solver.time_limit, 2.5);
}

#[test]
fn table_2_groups_failures_by_kind_not_by_wording() {
    let s = scenario("puma560_two_spheres");
    let p = plan_with(&s, true, f64::INFINITY);
    let failed: Vec<_> = p
        .space
        .attempts
        .iter()
        .filter(|a| !a.result.converged())
        .collect();
    let total: usize = p.report.failures.iter().map(|(_, c)| c).sum();
    assert_eq!(total, failed.len());
    for (kind, count) in &p.report.failures {
        assert!(
            !kind.chars().any(|c| c.is_ascii_digit()),
            "a kind holds a number: {kind}"
        );
        let matching = failed
            .iter()
            .filter(|a| a.result.status.kind() == *kind)
            .count();
        assert_eq!(matching, *count, "{kind}");
    }
    // The messages still carry the numbers.
    let certified = failed
        .iter()
        .find(|a| matches!(a.result.status, StepStatus::Certified(_)))
        .unwrap();
    assert!(certified.result.status.to_string().contains("joint boxes"));
}
