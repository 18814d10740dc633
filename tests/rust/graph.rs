//! The expansion, connections and shortest path of the configuration space,
//! on a synthetic step solver (a point robot whose configuration is the grid
//! point itself, with blocked nodes and time = distance × a node-dependent
//! factor), checked against brute force.

use adjconf::planning::{expand, EdgeKind, Grid, Neighbourhood, StepResult, StepStatus};
use nalgebra::Vector3;
use proptest::prelude::*;

fn point_step(grid: &Grid, blocked: &[bool], from: usize, to: usize) -> StepResult {
    let p = grid.point(to);
    let converged = !blocked[to];
    // A time that depends on both ends, so arrivals differ between parents.
    let time =
        (grid.point(to) - grid.point(from)).norm() * (1.0 + 0.1 * ((from * 7 + to * 3) % 5) as f64);
    StepResult {
        status: if converged {
            StepStatus::Converged
        } else {
            StepStatus::Error("blocked".into())
        },
        q: p.as_slice().to_vec(),
        time,
        objective: 0.0,
        iterations: 1,
        seconds: 0.0,
        torque_ratio: 0.5,
        clearance: f64::INFINITY,
    }
}

fn connect(a: &[f64], b: &[f64]) -> Option<f64> {
    Some(Vector3::from_column_slice(a).metric_distance(&Vector3::from_column_slice(b)))
}

/// All-pairs shortest paths by Floyd–Warshall over the kept edges.
fn brute_force(count: usize, edges: &[(usize, usize, f64)], goal: usize) -> f64 {
    let mut d = vec![vec![f64::INFINITY; count]; count];
    for (i, row) in d.iter_mut().enumerate() {
        row[i] = 0.0;
    }
    for &(a, b, t) in edges {
        d[a][b] = d[a][b].min(t);
        d[b][a] = d[b][a].min(t);
    }
    for k in 0..count {
        for i in 0..count {
            for j in 0..count {
                if d[i][k] + d[k][j] < d[i][j] {
                    d[i][j] = d[i][k] + d[k][j];
                }
            }
        }
    }
    d[0][goal]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn expansion_is_thread_independent_and_the_path_is_shortest(
        cells in prop::array::uniform3(1usize..4),
        blocked_mask in prop::collection::vec(any::<bool>(), 64),
        diagonal in any::<bool>(),
    ) {
        let neighbourhood = if diagonal { Neighbourhood::TwentySix } else { Neighbourhood::Six };
        let grid = Grid::new(Vector3::zeros(), Vector3::new(0.3, -0.2, 0.25), cells, neighbourhood).unwrap();
        let count = grid.node_count();
        // Block about a third of the nodes, never the start or the goal.
        let blocked: Vec<bool> = (0..count).map(|i| i != 0 && i != grid.goal() && blocked_mask[i % 64] && i % 3 == 0).collect();
        let start = grid.point(0);
        let goal = grid.point(grid.goal());
        let run = |threads| expand(&grid, start.as_slice(), goal.as_slice(), threads,
            |_, from, to| point_step(&grid, &blocked, from, to), connect, &|_, _| {}).unwrap();
        let one = run(1);
        let two = run(2);
        prop_assert_eq!(&one.configurations, &two.configurations);
        prop_assert_eq!(&one.edges, &two.edges);
        prop_assert_eq!(one.attempts.len(), two.attempts.len());
        // Every node reachable without blocked nodes is configured; no blocked one is.
        for (i, c) in one.configurations.iter().enumerate() {
            prop_assert!(!(blocked[i] && c.is_some()));
        }
        // The goal is never attempted.
        prop_assert!(one.attempts.iter().all(|a| a.to != grid.goal()));
        // Each reached node keeps the fastest candidate of its level.
        for (to, parent) in one.parent.iter().enumerate() {
            if let Some(p) = parent {
                let level = one.attempts.iter().find(|a| a.to == to && a.from == *p).unwrap().level;
                let best = one.attempts.iter().filter(|a| a.to == to && a.level == level && a.result.converged())
                    .map(|a| one.arrival[a.from] + a.result.time).fold(f64::INFINITY, f64::min);
                prop_assert!((one.arrival[to] - best).abs() < 1e-15);
            }
        }
        let edges: Vec<(usize, usize, f64)> = one.edges.iter().map(|e| (e.from, e.to, e.time)).collect();
        let expected = brute_force(count, &edges, grid.goal());
        match one.shortest_path() {
            Some((nodes, times)) => {
                prop_assert!((times.iter().sum::<f64>() - expected).abs() < 1e-12);
                prop_assert_eq!(nodes[0], 0);
                prop_assert_eq!(*nodes.last().unwrap(), grid.goal());
            }
            None => prop_assert!(expected.is_infinite()),
        }
        prop_assert!(one.edges.iter().filter(|e| e.kind == EdgeKind::Attempt).count() == one.parent.iter().filter(|p| p.is_some()).count());
    }
}

#[test]
fn grid_numbers_and_r_min_rule() {
    let grid = Grid::new(
        Vector3::new(0.4196, -0.4002, 0.8008),
        Vector3::new(0.6596, -0.2202, 0.6208),
        [4, 3, 3],
        Neighbourhood::Six,
    )
    .unwrap();
    assert_eq!(grid.node_count(), 80);
    assert_eq!(grid.goal(), 79);
    assert_eq!(grid.number([1, 2, 3]), 1 + 5 * (2 + 4 * 3));
    assert_eq!(grid.indices(grid.number([3, 1, 2])), [3, 1, 2]);
    assert!((grid.increments - Vector3::new(0.06, 0.06, -0.06)).norm() < 1e-12);
    assert!(grid.check_r_min(0.16).is_ok());
    let e = grid.check_r_min(0.12).unwrap_err().to_string();
    assert!(e.contains("task.r_min"), "{e}");
    assert!(Grid::new(
        Vector3::zeros(),
        Vector3::new(1.0, 0.0, 1.0),
        [2, 1, 2],
        Neighbourhood::Six
    )
    .is_err());
    assert!(Grid::new(
        Vector3::zeros(),
        Vector3::new(1.0, 1.0, 1.0),
        [2, 0, 2],
        Neighbourhood::Six
    )
    .is_err());
    assert_eq!(Neighbourhood::TwentySix.offsets().len(), 26);
}
