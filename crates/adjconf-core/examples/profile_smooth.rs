//! Times the smoothed trajectory (SPEC §4 b) of each PUMA 560 benchmark's
//! path by process CPU time, apart from the planning: each benchmark is
//! planned once (no fastest trajectory), then `smooth` is run on its path
//! `--repeat N` times (default 20). Prints, per benchmark, the median CPU
//! time of one smoothing and a fingerprint of its outputs (the bits of the
//! candidate time, torque ratio and clearance, and the status), so that two
//! builds run one after the other can be compared for speed and for equal
//! results.
//!
//! Run: `cargo run --release -p adjconf --example profile_smooth -- [--repeat N] [--only NAME] [--plans]`
//! (`--plans`: time N whole plans instead, for profiling them under perf).

/// Process CPU time (s): the shared machine's load does not count.
#[path = "../../../benches/support/cpu.rs"]
mod cpu_clock;
use adjconf::planning::{plan, smooth, StepContext};
use adjconf::scenario::{builtin, Scenario};
use cpu_clock::precise_process_cpu_seconds as cpu;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let value = |flag: &str| {
        args.iter()
            .position(|a| a == flag)
            .and_then(|i| args.get(i + 1))
    };
    let repeat: usize = value("--repeat").map_or(20, |s| s.parse().expect("--repeat N"));
    let only = value("--only");
    let plans = args.iter().any(|a| a == "--plans");
    for (name, text) in builtin().iter().filter(|(n, _)| n.starts_with("puma560")) {
        if only.is_some_and(|o| !name.contains(o.as_str())) {
            continue;
        }
        let scenario = Scenario::from_toml_str(text, None).expect("a builtin scenario");
        let mut task = scenario
            .task
            .as_ref()
            .expect("a [task]")
            .plan_task(&scenario.solver);
        task.fastest.enabled = false;
        let scene = scenario.scene().expect("the benchmark's scene");
        let scene = (!scenario.obstacles.is_empty()).then_some(&scene);
        let model = &scenario.model;
        let planned = plan(model, scene, &task, &|_, _| {}).expect("the benchmark plans");
        let mut times = Vec::with_capacity(repeat);
        if plans {
            for _ in 0..repeat {
                let start = cpu();
                std::hint::black_box(plan(model, scene, &task, &|_, _| {}).expect("plans"));
                times.push(cpu() - start);
            }
            println!(
                "{name}: plan {:.2} ms CPU (median of {repeat})",
                1e3 * median(times)
            );
            continue;
        }
        let ctx = StepContext::new(model, scene, task.step.clone()).expect("the context");
        let configs = planned.path_configurations();
        let edges = &planned.path_edge_times;
        let mut last = None;
        for _ in 0..repeat {
            let start = cpu();
            let s = smooth(&ctx, &configs, edges);
            times.push(cpu() - start);
            last = Some(s);
        }
        let s = last.expect("repeat >= 1");
        println!(
            "{name}: smoothing {:.3} ms CPU (median of {repeat}); time {:016x} ratio {:016x} clearance {:016x} '{}'",
            1e3 * median(times),
            s.candidate_time.to_bits(),
            s.torque_ratio.to_bits(),
            s.clearance.to_bits(),
            s.status
        );
    }
}
