//! The three trajectories of every PUMA 560 benchmark, and what the
//! fastest stage costs: `cargo run --release --example fastest [-- fine]`
//! (`fine`: the finer-grid variant, cells 8 × 6 × 6 and the
//! 26-neighbourhood).
//!
//! With `cpu`, four more columns: the plan without its fastest stage and
//! that stage alone from the plan's path, each the least of five runs, in
//! wall seconds and in process CPU seconds (every thread; a loaded machine
//! inflates those less).

#[path = "../../../benches/support/cpu.rs"]
mod cpu;
use adjconf::collision::Scene;
use adjconf::planning::{fastest, plan, Fastest, Neighbourhood, Plan, PlanTask};
use adjconf::scenario::{builtin, Scenario};

/// The value of the argument `key=value`, if given and parsable.
fn value<T: std::str::FromStr>(args: &[String], key: &str) -> Option<T> {
    args.iter()
        .find_map(|a| a.strip_prefix(key)?.strip_prefix('=')?.parse().ok())
}

/// The fastest stage alone, along `configs` (the path of `result`).
fn stage(
    scenario: &Scenario,
    scene: Option<&Scene>,
    task: &PlanTask,
    result: &Plan,
    configs: &[Vec<f64>],
) -> Fastest {
    fastest(
        &scenario.model,
        scene,
        task.step.margin,
        configs,
        result.report.smoothed_path_time,
        &task.fastest,
    )
}

fn main() -> adjconf::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let fine = args.iter().any(|a| a == "fine");
    let only: Vec<&String> = args
        .iter()
        .filter(|a| *a != "fine" && *a != "cpu" && !a.contains('='))
        .collect();
    println!("| scenario | chain (s) | smoothed (s) | fastest (s) | planning (s) | fastest stage (s) | status | planning CPU (s) | stage CPU (s) | planning wall, least (s) | stage wall, least (s) |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for (name, text) in builtin()
        .iter()
        .filter(|(n, _)| n.starts_with("puma560"))
        .filter(|(n, _)| only.is_empty() || only.iter().any(|o| n.ends_with(o.as_str())))
    {
        let scenario = Scenario::from_toml_str(text, None)?;
        let spec = scenario.task.as_ref().expect("a [task]");
        let mut task = spec.plan_task(&scenario.solver);
        if let Some(e) = value(&args, "smoothness") {
            task.fastest.smoothness = e;
        }
        if let Some(k) = value(&args, "samples") {
            task.fastest.samples_per_span = k;
        }
        if let Some(k) = value(&args, "iterations") {
            task.fastest.sqp.max_iterations = k;
        }
        // `qp=interior`: the SQP's QPs as before the dual active-set
        // method (the checked guess, then Clarabel).
        if args.iter().any(|a| a == "qp=interior") {
            task.fastest.sqp.dual_active_set_qp = false;
            task.fastest.sqp.working_set_guess = true;
        }
        if fine {
            task.cells = [8, 6, 6];
            task.neighbourhood = Neighbourhood::TwentySix;
        }
        let scene = scenario.scene()?;
        let scene = (!scenario.obstacles.is_empty()).then_some(&scene);
        let result = plan(&scenario.model, scene, &task, &|_, _| {})?;
        let r = &result.report;
        // `repeat=N`: the stage alone N more times (for a profiler).
        if let Some(k) = value::<usize>(&args, "repeat") {
            let configs = result.path_configurations();
            for _ in 0..k {
                std::hint::black_box(stage(&scenario, scene, &task, &result, &configs));
            }
            continue;
        }
        let [graph_cpu, stage_cpu, graph_wall, stage_wall] = if args.iter().any(|a| a == "cpu") {
            stage_costs(&scenario, scene, &task, &result)?
        } else {
            [f64::NAN; 4]
        };
        let fast = result.fastest_trajectory(&scenario.model, 1e-4)?;
        let n = scenario.model.dof();
        let peak: Vec<String> = (0..n)
            .map(|j| {
                let v = fast
                    .qd
                    .iter()
                    .skip(j)
                    .step_by(n)
                    .fold(0.0f64, |m, v| m.max(v.abs()));
                format!("{v:.1}")
            })
            .collect();
        eprintln!("{name}: peak joint speeds (rad/s) {}", peak.join(" "));
        println!(
            "| {name} | {:.4} | {:.4} | {:.4} | {:.2} | {:.2} | {} | {graph_cpu:.3} | {stage_cpu:.3} | {graph_wall:.3} | {stage_wall:.3} |",
            r.path_time,
            r.smoothed_path_time,
            r.fastest_time,
            r.planning_seconds,
            r.fastest_seconds,
            r.fastest_status
        );
    }
    Ok(())
}

/// The least of five runs of the plan without its fastest stage and of
/// the stage alone from `result`'s path: `[plan CPU, stage CPU, plan wall,
/// stage wall]` (s).
fn stage_costs(
    scenario: &Scenario,
    scene: Option<&Scene>,
    task: &PlanTask,
    result: &Plan,
) -> adjconf::Result<[f64; 4]> {
    let cpu = cpu::precise_process_cpu_seconds;
    let mut graph_only = task.clone();
    graph_only.fastest.enabled = false;
    let configs = result.path_configurations();
    let mut least = [f64::INFINITY; 4];
    for _ in 0..5 {
        let (start, wall) = (cpu(), std::time::Instant::now());
        plan(&scenario.model, scene, &graph_only, &|_, _| {})?;
        least[0] = least[0].min(cpu() - start);
        least[2] = least[2].min(wall.elapsed().as_secs_f64());
        let (start, wall) = (cpu(), std::time::Instant::now());
        std::hint::black_box(stage(scenario, scene, task, result, &configs));
        least[1] = least[1].min(cpu() - start);
        least[3] = least[3].min(wall.elapsed().as_secs_f64());
    }
    Ok(least)
}
