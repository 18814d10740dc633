//! Prints, as JSON, what the planner returns on every PUMA 560 benchmark
//! (and on the three-spheres scene with two finer grids): Table 2's counts,
//! the converged and failed attempts, the nodes, the path, its edge times
//! and configurations. `tests/data/planning_baseline.json` was written by
//! this program before the step shortcuts existed; the test
//! `plan_equivalence` compares today's plans with it.
//!
//! Run: `cargo run --release -p adjconf --example plan_fingerprint > tests/data/planning_baseline.json`
//! (`--no-shortcuts`: every attempt solved; `--small`: the seven benchmarks only;
//! `--graph-only`: no fastest trajectory, for profiling the graph;
//! `--robot ur5`: another robot's benchmarks;
//! `--only NAME`: only the plans whose name contains NAME, e.g. `12x9x9`;
//! `--clarabel-steps`: the step QPs solved by Clarabel alone, as before the
//! dual active-set method served them, to compare both in one build;
//! `--attempts`: also every attempt's result and the smoothed trajectory's,
//! floats as their bits, to show that two builds return the same numbers).

#[path = "../../../benches/support/cpu.rs"]
mod cpu;
use adjconf::planning::{plan, Neighbourhood, StepStatus};
use adjconf::scenario::{builtin, Scenario};
use serde_json::{json, Value};

/// What the command line changes in each plan.
struct Options {
    shortcuts: bool,
    graph_only: bool,
    clarabel_steps: bool,
    attempts: bool,
}

/// A float's bits in hex: equal strings are equal numbers, NaNs and signed
/// zeros included.
fn bits(x: f64) -> String {
    format!("{:016x}", x.to_bits())
}

/// Every attempt's result (all but its wall time) and the smoothed
/// trajectory's, floats as bits.
fn attempt_details(plan: &adjconf::planning::Plan) -> Value {
    let attempts: Vec<Value> = plan
        .space
        .attempts
        .iter()
        .map(|a| {
            let r = &a.result;
            json!({
                "from": a.from,
                "to": a.to,
                "level": a.level,
                "status": format!("{:?}", r.status),
                "q": r.q.iter().map(|&x| bits(x)).collect::<Vec<_>>(),
                "time": bits(r.time),
                "objective": bits(r.objective),
                "iterations": r.iterations,
                "torque_ratio": bits(r.torque_ratio),
                "clearance": bits(r.clearance),
            })
        })
        .collect();
    let s = &plan.smoothing;
    json!({
        "attempts": attempts,
        "smoothing": {
            "spline": format!("{:?}", s.spline),
            "candidate_time": bits(s.candidate_time),
            "torque_ratio": bits(s.torque_ratio),
            "clearance": bits(s.clearance),
            "status": s.status,
        },
    })
}

/// The process's CPU time so far; NaN where `/proc/self/stat` does not
/// exist. Under load the wall time of a plan says little; its CPU time
/// compares builds.
fn process_cpu_seconds() -> f64 {
    cpu::process_cpu_seconds().unwrap_or(f64::NAN)
}

fn fingerprint(name: &str, scenario: &Scenario, options: &Options) -> Value {
    let mut task = scenario
        .task
        .as_ref()
        .expect("a [task]")
        .plan_task(&scenario.solver);
    task.step.shortcuts = options.shortcuts;
    if options.graph_only {
        task.fastest.enabled = false;
    }
    if options.clarabel_steps {
        task.step.sqp.dual_active_set_qp = false;
        task.step.sqp.dual_active_set_elastic_qp = false;
    }
    let scene = scenario.scene().expect("the benchmark's scene");
    let scene = (!scenario.obstacles.is_empty()).then_some(&scene);
    let cpu_before = process_cpu_seconds();
    let plan = plan(&scenario.model, scene, &task, &|_, _| {}).expect("the benchmark plans");
    let cpu = process_cpu_seconds() - cpu_before;
    let plan_threads = task.threads;
    let details = options.attempts.then(|| attempt_details(&plan));
    let r = &plan.report;
    let attempts = &plan.space.attempts;
    let pairs = |converged: bool| -> Vec<[usize; 2]> {
        attempts
            .iter()
            .filter(|a| a.result.converged() == converged)
            .map(|a| [a.from, a.to])
            .collect()
    };
    let task = scenario.task.as_ref().expect("a [task]");
    // Where the time goes: attempt seconds by outcome (median and total, ms).
    let mut by_kind: Vec<(String, Vec<f64>)> = Vec::new();
    let mut boxes = Vec::new();
    for a in attempts {
        let kind = match &a.result.status {
            StepStatus::Converged => "converged".to_string(),
            StepStatus::Certified(c) => {
                boxes.push(c.boxes as f64);
                "certified".to_string()
            }
            other => other.kind(),
        };
        match by_kind.iter_mut().find(|(k, _)| *k == kind) {
            Some((_, v)) => v.push(1e3 * a.result.seconds),
            None => by_kind.push((kind, vec![1e3 * a.result.seconds])),
        }
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
    };
    for (kind, v) in &mut by_kind {
        let total: f64 = v.iter().sum();
        eprintln!(
            "  {kind}: {} attempts, median {:.3} ms, total {:.1} ms",
            v.len(),
            median(v),
            total
        );
    }
    // How well the levels can keep the threads busy: a level lasts at
    // least its longest attempt and at least its attempts' sum over the
    // threads, so the attempts' sum over the threads divided by the sum of
    // those per-level bounds caps the graph's parallel efficiency (the
    // attempts' own times are wall times inside the workers).
    let threads = match plan_threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        t => t,
    } as f64;
    let levels = attempts.iter().map(|a| a.level + 1).max().unwrap_or(0);
    let (mut total, mut bound) = (0.0, 0.0);
    for level in 0..levels {
        let times = attempts
            .iter()
            .filter(|a| a.level == level)
            .map(|a| a.result.seconds);
        let (sum, longest) = times.fold((0.0, 0.0f64), |(s, m), t| (s + t, m.max(t)));
        total += sum;
        bound += (sum / threads).max(longest);
    }
    if bound > 0.0 {
        eprintln!(
            "  levels: {levels}, attempts {:.1} ms in all; efficiency on {threads} threads at most {:.1} %",
            1e3 * total,
            100.0 * total / threads / bound
        );
    }
    if !boxes.is_empty() {
        eprintln!("  certificate boxes: median {}", median(&mut boxes));
    }
    eprintln!(
        "{name}: {} attempts, {} converged, {:.3} s, failures {:?}",
        r.attempts, r.converged, r.planning_seconds, r.failures
    );
    eprintln!(
        "  plan CPU (graph, smoothing{}): {cpu:.2} s",
        if options.graph_only { "" } else { ", fastest" }
    );
    let mut out = json!({
        "name": name,
        "cells": task.cells,
        "neighbourhood": if task.neighbourhood == Neighbourhood::Six { 6 } else { 26 },
        "attempts": r.attempts,
        "converged": r.converged,
        "mean_motion_time": r.mean_motion_time,
        "nodes_configured": r.nodes_configured,
        "connections": r.connections,
        "connections_tried": r.connections_tried,
        "levels": r.levels,
        "goal_reached": r.goal_reached,
        "path": plan.path,
        "path_time": r.path_time,
        "path_edge_times": plan.path_edge_times,
        "path_configurations": plan.path_configurations(),
        "converged_attempts": pairs(true),
        "failed_attempts": pairs(false),
        "planning_seconds": r.planning_seconds,
    });
    if let Some(details) = details {
        out["details"] = details;
    }
    out
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let options = Options {
        shortcuts: !args.iter().any(|a| a == "--no-shortcuts"),
        graph_only: args.iter().any(|a| a == "--graph-only"),
        clarabel_steps: args.iter().any(|a| a == "--clarabel-steps"),
        attempts: args.iter().any(|a| a == "--attempts"),
    };
    let small = args.iter().any(|a| a == "--small");
    // `--only NAME`: only the plans whose name contains NAME (for profiling one).
    let only = args
        .iter()
        .position(|a| a == "--only")
        .and_then(|i| args.get(i + 1))
        .map_or("", String::as_str);
    let mut out = Vec::new();
    // `--robot NAME`: that robot's benchmarks instead of the PUMA 560's.
    let robot = args
        .iter()
        .position(|a| a == "--robot")
        .and_then(|i| args.get(i + 1))
        .map_or("puma560", String::as_str);
    for (name, text) in builtin()
        .iter()
        .filter(|(n, _)| n.starts_with(robot) && n.contains(only))
    {
        let scenario = Scenario::from_toml_str(text, None).expect("a builtin scenario");
        out.push(fingerprint(name, &scenario, &options));
    }
    let seconds: f64 = out
        .iter()
        .map(|v| v["planning_seconds"].as_f64().unwrap_or(0.0))
        .sum();
    eprintln!("the benchmarks' graphs in all: {seconds:.3} s");
    if small {
        println!("{}", serde_json::to_string_pretty(&out).expect("JSON"));
        return;
    }
    let (_, text) = builtin()
        .iter()
        .find(|(n, _)| *n == "puma560_three_spheres")
        .expect("the three-spheres benchmark");
    for (cells, neighbourhood) in [
        ([8, 6, 6], Neighbourhood::TwentySix),
        ([12, 9, 9], Neighbourhood::Six),
    ] {
        let mut scenario = Scenario::from_toml_str(text, None).expect("a builtin scenario");
        let task = scenario.task.as_mut().expect("a [task]");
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
        if !name.contains(only) {
            continue;
        }
        out.push(fingerprint(&name, &scenario, &options));
    }
    println!("{}", serde_json::to_string_pretty(&out).expect("JSON"));
}
