//! What the Panda clearance query of `benches/collision.rs` is made of: the
//! same scene (the Panda's 9 mesh hulls and 8 finger boxes among 5
//! obstacles, 44 self pairs) and pose sets, `clearance_within(…, 0.1 m)`
//! with gradients looped, and per pair kind (hull or box against an
//! obstacle kind, or against another part) how many pairs per pose are
//! exact, how many of those overlap, and their distances.
//!
//! `cargo run --release -p adjconf --example profile_panda_clearance [-- SET [SECONDS | Nx]]`
//! with `SET` one of `zero` (±1.2 rad about zero, default), `limits` (spread
//! over the joint limits); loops the query for `SECONDS` of CPU time (default
//! 3), or exactly `N` times over the set (`Nx`, for callgrind), and prints
//! the CPU time per query, e.g. under `perf record`.

#[path = "../../../benches/support/cpu.rs"]
mod cpu;
#[path = "../../../benches/support/panda_scene.rs"]
mod panda_scene;
use adjconf::algorithm::Data;
use adjconf::collision::{clearance_within, Clearances, PartShape, Scene};
use adjconf::model::Model;
use std::collections::BTreeMap;

/// CPU time of this process (s): the loop below runs until it has spent
/// the time asked for, so it needs the clock.
fn process_cpu() -> f64 {
    cpu::process_cpu_seconds().expect("the process CPU time from /proc/self/stat (Linux)")
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let set = args.first().map_or("zero", String::as_str);
    // `SECONDS` of CPU time, or `Nx`: exactly N rounds of the pose set (the
    // same work in every run, for instruction counts under callgrind).
    let rounds: Option<usize> = args
        .get(1)
        .and_then(|s| s.strip_suffix('x'))
        .and_then(|s| s.parse().ok());
    let seconds: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(3.0);
    let model = Model::panda();
    let obstacles = panda_scene::obstacles();
    let scene = Scene::new(&model, &obstacles).expect("the bench's scene");
    let qs = match set {
        "limits" => panda_scene::poses_within_limits(&model),
        _ => panda_scene::poses_about_zero(),
    };
    let mut data = Data::new(&model);
    let mut out = Clearances::new(&scene);
    let m = obstacles.len();
    let kind = |p: usize| match scene.parts()[p].shape {
        PartShape::Capsule { .. } => "capsule",
        PartShape::Box { .. } => "box",
        PartShape::Hull { .. } => "hull",
    };
    let pair_kind = |k: usize| {
        let (part, obstacle) = scene.pair(k);
        if obstacle < m {
            format!("{} - {}", kind(part), obstacles[obstacle].kind())
        } else {
            let other = scene.self_pairs()[obstacle - m].1;
            format!("{} - {} (self)", kind(part), kind(other))
        }
    };
    // Per kind: exact pairs, overlapping ones, their distances.
    let mut counts: BTreeMap<String, (usize, usize, Vec<f64>)> = BTreeMap::new();
    let mut names: BTreeMap<String, usize> = BTreeMap::new();
    for q in &qs {
        clearance_within(&model, &mut data, &scene, q, 0.1, &mut out).expect("a query");
        for k in 0..scene.pair_count() {
            let (part, obstacle) = scene.pair(k);
            if !out.exact[k] || !scene_moves(&scene, part, obstacle, m) {
                continue;
            }
            let entry = counts.entry(pair_kind(k)).or_default();
            entry.0 += 1;
            entry.1 += usize::from(out.pairs[k].distance < 0.0);
            entry.2.push(out.pairs[k].distance);
            let other = if obstacle < m {
                format!("obstacle[{obstacle}]")
            } else {
                scene.parts()[scene.self_pairs()[obstacle - m].1]
                    .name
                    .clone()
            };
            *names
                .entry(format!("{} - {other}", scene.parts()[part].name))
                .or_default() += 1;
        }
    }
    let n = qs.len() as f64;
    println!("set {set}: exact pairs per pose at 0.1 m (moving parts), by kind");
    for (kind, (exact, overlapping, d)) in &counts {
        let (lo, hi) = d
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        println!(
            "  {kind:<28} {:5.2} exact, {:5.2} overlapping, distances {lo:+.3} .. {hi:+.3} m",
            *exact as f64 / n,
            *overlapping as f64 / n
        );
    }
    println!("by pair:");
    for (name, count) in &names {
        println!("  {name:<44} {:5.2}", *count as f64 / n);
    }
    let start = process_cpu();
    let mut queries = 0usize;
    while rounds.map_or(process_cpu() - start < seconds, |n| queries < n * qs.len()) {
        for q in &qs {
            clearance_within(&model, &mut data, &scene, q, 0.1, &mut out).expect("a query");
        }
        queries += qs.len();
    }
    println!(
        "{queries} queries, {:.2} µs CPU per query",
        (process_cpu() - start) / queries as f64 * 1e6
    );
}

/// Whether pair (`part`, `obstacle`) moves with the joints (a self pair, or
/// a part off the base): the base's obstacle pairs are computed once.
fn scene_moves(scene: &Scene, part: usize, obstacle: usize, m: usize) -> bool {
    obstacle >= m || scene.parts()[part].body > 0
}
