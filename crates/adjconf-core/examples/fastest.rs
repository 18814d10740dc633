//! The three trajectories of every PUMA 560 benchmark, and what the
//! fastest stage costs: `cargo run --release --example fastest [-- fine]`
//! (`fine`: the finer-grid variant, cells 8 × 6 × 6 and the
//! 26-neighbourhood).

use adjconf::planning::{plan, Neighbourhood};
use adjconf::scenario::{builtin, Scenario};

fn main() -> adjconf::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let fine = args.iter().any(|a| a == "fine");
    let iterations: Option<usize> = args
        .iter()
        .find_map(|a| a.strip_prefix("iterations=").and_then(|v| v.parse().ok()));
    let only: Vec<&String> = args
        .iter()
        .filter(|a| *a != "fine" && !a.contains('='))
        .collect();
    println!("| scenario | chain (s) | smoothed (s) | fastest (s) | planning (s) | fastest stage (s) | status |");
    println!("|---|---|---|---|---|---|---|");
    for (name, text) in builtin()
        .iter()
        .filter(|(n, _)| n.starts_with("puma560"))
        .filter(|(n, _)| only.is_empty() || only.iter().any(|o| n.ends_with(o.as_str())))
    {
        let scenario = Scenario::from_toml_str(text, None)?;
        let spec = scenario.task.as_ref().expect("a [task]");
        let mut task = spec.plan_task(&scenario.solver);
        if let Some(e) = args
            .iter()
            .find_map(|a| a.strip_prefix("smoothness=").and_then(|v| v.parse().ok()))
        {
            task.fastest.smoothness = e;
        }
        if let Some(k) = args
            .iter()
            .find_map(|a| a.strip_prefix("samples=").and_then(|v| v.parse().ok()))
        {
            task.fastest.samples_per_span = k;
        }
        if let Some(k) = iterations {
            task.fastest.sqp.max_iterations = k;
        }
        if fine {
            task.cells = [8, 6, 6];
            task.neighbourhood = Neighbourhood::TwentySix;
        }
        let scene = scenario.scene()?;
        let scene = (!scenario.obstacles.is_empty()).then_some(&scene);
        let result = plan(&scenario.model, scene, &task, &|_, _| {})?;
        let r = &result.report;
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
            "| {name} | {:.4} | {:.4} | {:.4} | {:.2} | {:.2} | {} |",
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
