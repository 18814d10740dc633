//! Where the planning time of the URDF benchmarks goes: plans each named
//! builtin scenario (default: the UR5 and Panda families and the seven
//! PUMA 560 benchmarks, for the ratio), and prints per scenario the process
//! CPU time of the plan, and the attempts by outcome (count, median and
//! total wall time, SQP iterations), then the slowest attempts.
//!
//! `RAYON_NUM_THREADS=1 cargo run --release -p adjconf --example profile_urdf [-- NAME...]`
//! (one thread: the CPU time is then the plan's own), e.g. under `perf record`.
//! Each plan's fastest time and its fastest stage's wall time and status
//! follow; with `stage=N` the fastest stage alone is run N more times from
//! the plan's path and its least and median process CPU time printed;
//! with `-v` also the fastest time to every digit and the slowest attempts;
//! with `plans=N` each scenario is planned N − 1 more times and the least
//! and median process CPU of those plans printed (the PUMA mean is then
//! the mean of the least); `warm=0` starts the fastest stage's QPs cold.
//! The last lines give every other scenario's plan CPU (the least with
//! `plans=N`) over the PUMA mean.

#[path = "../../../benches/support/cpu.rs"]
mod cpu;
use adjconf::planning::{fastest, plan, StepStatus};
use adjconf::scenario::{builtin, Scenario};

/// CPU time of this process (s); NaN where `/proc/self/stat` does not exist.
fn process_cpu() -> f64 {
    cpu::process_cpu_seconds().unwrap_or(f64::NAN)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let verbose = args.iter().any(|a| a == "-v");
    let plan_runs: usize = args
        .iter()
        .find_map(|a| a.strip_prefix("plans=")?.parse().ok())
        .unwrap_or(1);
    let stage_runs: usize = args
        .iter()
        .find_map(|a| a.strip_prefix("stage=")?.parse().ok())
        .unwrap_or(0);
    // `iterations=N`: the fastest stage's SQP iteration limit.
    let iterations: Option<usize> = args
        .iter()
        .find_map(|a| a.strip_prefix("iterations=")?.parse().ok());
    // `activation=D`: the fastest stage's clearance-row activation distance (m).
    let activation: Option<f64> = args
        .iter()
        .find_map(|a| a.strip_prefix("activation=")?.parse().ok());
    // `warm=0`: the fastest stage's QPs start cold (as before the warm start).
    let warm: Option<bool> = args
        .iter()
        .find_map(|a| a.strip_prefix("warm=")?.parse::<u8>().ok())
        .map(|v| v != 0);
    let names: Vec<String> = args
        .iter()
        .filter(|a| *a != "-v" && !a.contains('='))
        .cloned()
        .collect();
    let chosen = |n: &str| {
        if names.is_empty() {
            n.starts_with("ur5") || n.starts_with("panda") || n.starts_with("puma560")
        } else {
            names.iter().any(|m| m == n)
        }
    };
    let mut puma_total = 0.0;
    let mut puma_count = 0;
    // The other robots' counted plan CPU, for their ratio to the PUMA mean.
    let mut others: Vec<(String, f64)> = Vec::new();
    for (name, text) in builtin().iter().filter(|(n, _)| chosen(n)) {
        let scenario = Scenario::from_toml_str(text, None).expect("a builtin scenario");
        let mut task = scenario
            .task
            .as_ref()
            .expect("a [task]")
            .plan_task(&scenario.solver);
        if let Some(k) = iterations {
            task.fastest.sqp.max_iterations = k;
        }
        if let Some(w) = warm {
            task.fastest.sqp.dual_active_set_warm_start = w;
        }
        if let Some(d) = activation {
            task.fastest.activation_distance = d;
        }
        let scene = scenario.scene().expect("the benchmark's scene");
        let has_pairs = scene.pair_count() > 0;
        let scene = has_pairs.then_some(&scene);
        let cpu0 = process_cpu();
        let p = plan(&scenario.model, scene, &task, &|_, _| {}).expect("the benchmark plans");
        let cpu = process_cpu() - cpu0;
        // `plans=N`: N − 1 more plans, timed by the nanosecond clock.
        let mut plan_cpus: Vec<f64> = (1..plan_runs)
            .map(|_| {
                let start = cpu::precise_process_cpu_seconds();
                std::hint::black_box(
                    plan(&scenario.model, scene, &task, &|_, _| {}).expect("the benchmark plans"),
                );
                cpu::precise_process_cpu_seconds() - start
            })
            .collect();
        plan_cpus.sort_by(f64::total_cmp);
        let counted = plan_cpus.first().copied().unwrap_or(cpu);
        if name.starts_with("puma560") {
            puma_total += counted;
            puma_count += 1;
        } else {
            others.push((name.to_string(), counted));
        }
        let r = &p.report;
        println!(
            "{name}: {} attempts, {} converged, plan CPU {:.2} s, wall {:.2} s",
            r.attempts, r.converged, cpu, r.planning_seconds
        );
        if !plan_cpus.is_empty() {
            println!(
                "  {} more plans: CPU least {:.4} s, median {:.4} s",
                plan_cpus.len(),
                plan_cpus[0],
                plan_cpus[plan_cpus.len() / 2]
            );
        }
        println!(
            "  fastest: {:.7} s (smoothed {:.4} s), stage wall {:.3} s, {}",
            r.fastest_time, r.smoothed_path_time, r.fastest_seconds, r.fastest_status
        );
        if verbose {
            // Every digit, to tell a change below 1e-7 s from none.
            println!("  fastest time exactly: {:?} s", r.fastest_time);
        }
        if stage_runs > 0 {
            let configs = p.path_configurations();
            let mut cpus: Vec<f64> = (0..stage_runs)
                .map(|_| {
                    let start = cpu::precise_process_cpu_seconds();
                    std::hint::black_box(fastest(
                        &scenario.model,
                        scene,
                        task.step.margin,
                        &configs,
                        r.smoothed_path_time,
                        &task.fastest,
                    ));
                    cpu::precise_process_cpu_seconds() - start
                })
                .collect();
            cpus.sort_by(f64::total_cmp);
            println!(
                "  fastest stage alone, {stage_runs} runs: CPU least {:.4} s, median {:.4} s",
                cpus[0],
                cpus[cpus.len() / 2]
            );
        }
        let mut by_kind: Vec<(String, Vec<(f64, usize)>)> = Vec::new();
        for a in &p.space.attempts {
            let kind = match &a.result.status {
                StepStatus::Converged => "converged".to_string(),
                other => other.kind(),
            };
            let entry = (1e3 * a.result.seconds, a.result.iterations);
            match by_kind.iter_mut().find(|(k, _)| *k == kind) {
                Some((_, v)) => v.push(entry),
                None => by_kind.push((kind, vec![entry])),
            }
        }
        for (kind, v) in &mut by_kind {
            v.sort_by(|a, b| a.0.total_cmp(&b.0));
            let total: f64 = v.iter().map(|e| e.0).sum();
            let iterations: usize = v.iter().map(|e| e.1).sum();
            println!(
                "  {kind}: {} attempts, median {:.2} ms, total {:.0} ms, iterations mean {:.1} max {}",
                v.len(),
                v[v.len() / 2].0,
                total,
                iterations as f64 / v.len() as f64,
                v.iter().map(|e| e.1).max().unwrap_or(0)
            );
        }
        if verbose {
            let mut slow: Vec<_> = p.space.attempts.iter().collect();
            slow.sort_by(|a, b| b.result.seconds.total_cmp(&a.result.seconds));
            for a in slow.iter().take(12) {
                println!(
                    "    {} -> {}: {:.1} ms, {} iterations, {}, clearance {:.4}",
                    a.from,
                    a.to,
                    1e3 * a.result.seconds,
                    a.result.iterations,
                    a.result.status.kind(),
                    a.result.clearance
                );
            }
        }
    }
    if puma_count > 0 {
        println!(
            "PUMA: {puma_count} scenarios, {:.2} s CPU, mean {:.3} s",
            puma_total,
            puma_total / puma_count as f64
        );
        // The measure: each URDF benchmark's plan over the PUMA mean.
        for (name, counted) in &others {
            println!(
                "{name} / PUMA mean: {:.3}× ({counted:.4} s)",
                counted * puma_count as f64 / puma_total
            );
        }
    }
}
