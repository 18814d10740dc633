//! The discrete configuration space of SPEC §4: level-by-level expansion
//! over the grid, connections between configured nodes, and the
//! minimum-time path.
//!
//! The expansion is generic over the step solver (a closure), so the graph
//! logic is independent of how one adjacent configuration is found. The
//! attempts of one level run in parallel; their results are merged in a
//! fixed order, so the graph is the same whatever the thread count.

use super::grid::Grid;
pub use super::step::StepResult;
use crate::error::{Error, Result};
use rayon::prelude::*;
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::sync::atomic::{AtomicUsize, Ordering as AtomicOrdering};
use std::time::Instant;

/// One attempt of the expansion.
#[derive(Debug, Clone, PartialEq)]
pub struct AttemptRecord {
    /// The frontier node it started from.
    pub from: usize,
    /// The neighbour it tried to reach.
    pub to: usize,
    /// Index of the direction in the neighbourhood's order.
    pub direction: usize,
    /// Expansion level (0 for attempts from the start node).
    pub level: usize,
    /// What the step solver returned.
    pub result: StepResult,
}

/// How an edge of the graph came about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EdgeKind {
    /// The attempt by which its target node was reached.
    Attempt,
    /// A cubic between two nodes configured otherwise (SPEC §4 "connections").
    Connection,
}

/// An undirected, timed edge between two configured nodes (a rest-to-rest
/// cubic takes the same torques in both directions: the velocity terms of
/// the dynamics are quadratic).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edge {
    /// One end (for attempts: the parent).
    pub from: usize,
    /// The other end (for attempts: the reached node).
    pub to: usize,
    /// Motion time (s).
    pub time: f64,
    /// Attempt or connection.
    pub kind: EdgeKind,
}

/// The expanded configuration space.
#[derive(Debug, Clone)]
pub struct ConfigurationSpace {
    /// The lattice.
    pub grid: Grid,
    /// The configuration held by each node, if any.
    pub configurations: Vec<Option<Vec<f64>>>,
    /// Arrival time along the expansion tree (s; the goal's is unknown: ∞).
    pub arrival: Vec<f64>,
    /// The node each node was reached from.
    pub parent: Vec<Option<usize>>,
    /// Every attempt, in the order they were made.
    pub attempts: Vec<AttemptRecord>,
    /// Tree edges and kept connections.
    pub edges: Vec<Edge>,
    /// Lattice edges between configured nodes that were tried as connections.
    pub connections_tried: usize,
    /// The expansion or the connections stopped at the time limit: what is
    /// here is what was done by then (attempts and connections not made are
    /// not counted).
    pub time_limited: bool,
}

/// Progress reports of the expansion: `(level, attempts so far)`.
pub type Progress<'a> = &'a (dyn Fn(usize, usize) + Sync);

/// Grows the configuration space from `q_start` (node 0). The goal node is
/// configured with `q_goal` from the start, never attempted and never
/// expanded. `step(q_from, from, to)` solves one attempt; `connect(q_a,
/// q_b)` returns the time of a valid cubic between two stored
/// configurations, or `None`.
pub fn expand<S, C>(
    grid: &Grid,
    q_start: &[f64],
    q_goal: &[f64],
    threads: usize,
    step: S,
    connect: C,
    progress: Progress<'_>,
) -> Result<ConfigurationSpace>
where
    S: Fn(&[f64], usize, usize) -> StepResult + Sync,
    C: Fn(&[f64], &[f64]) -> Option<f64> + Sync,
{
    expand_until(
        grid, q_start, q_goal, threads, step, connect, progress, None,
    )
}

/// Attempts between two progress reports inside a level, so that a large
/// level shows movement.
const PROGRESS_EVERY: usize = 64;

/// [`expand`] that stops at `deadline`: no attempt or connection starts
/// after it (those running finish), the level under way is merged with
/// what finished, no further level starts, and
/// [`ConfigurationSpace::time_limited`] says so.
pub fn expand_until<S, C>(
    grid: &Grid,
    q_start: &[f64],
    q_goal: &[f64],
    threads: usize,
    step: S,
    connect: C,
    progress: Progress<'_>,
    deadline: Option<Instant>,
) -> Result<ConfigurationSpace>
where
    S: Fn(&[f64], usize, usize) -> StepResult + Sync,
    C: Fn(&[f64], &[f64]) -> Option<f64> + Sync,
{
    let mut space = ConfigurationSpace::seeded(grid, q_start, q_goal);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::invalid("solver.threads", e.to_string()))?;
    let mut frontier = vec![0usize];
    let mut level = 0;
    while !frontier.is_empty() {
        if past(deadline) {
            space.time_limited = true;
            break;
        }
        let tasks = space.level_tasks(&frontier);
        let before = space.attempts.len();
        let configurations = &space.configurations;
        let done = AtomicUsize::new(0);
        let results: Vec<Option<StepResult>> = pool.install(|| {
            tasks
                .par_iter()
                .map(|&(from, _, to)| {
                    if past(deadline) {
                        return None;
                    }
                    let q_from = configurations[from].as_deref().unwrap_or(q_start);
                    let r = step(q_from, from, to);
                    let finished = done.fetch_add(1, AtomicOrdering::Relaxed) + 1;
                    if finished % PROGRESS_EVERY == 0 {
                        progress(level, before + finished);
                    }
                    Some(r)
                })
                .collect()
        });
        // Attempts the time limit left out are not made: drop them.
        let planned = tasks.len();
        let (tasks, results): (Vec<_>, Vec<StepResult>) = tasks
            .into_iter()
            .zip(results)
            .filter_map(|(t, r)| r.map(|r| (t, r)))
            .unzip();
        let cut_short = tasks.len() < planned;
        frontier = space.adopt_level(tasks, results, level);
        progress(level, space.attempts.len());
        level += 1;
        if cut_short {
            space.time_limited = true;
            break;
        }
    }
    space.add_connections(&pool, connect, deadline);
    Ok(space)
}

/// Whether the plan's deadline has passed.
fn past(deadline: Option<Instant>) -> bool {
    deadline.is_some_and(|d| Instant::now() >= d)
}

/// One adjacent attempt of a level: `(from, direction, to)`.
type Task = (usize, usize, usize);

impl ConfigurationSpace {
    /// The space before any attempt: the start configured (and the goal,
    /// when it is another node).
    fn seeded(grid: &Grid, q_start: &[f64], q_goal: &[f64]) -> Self {
        let count = grid.node_count();
        let goal = grid.goal();
        let mut space = ConfigurationSpace {
            grid: grid.clone(),
            configurations: vec![None; count],
            arrival: vec![f64::INFINITY; count],
            parent: vec![None; count],
            attempts: Vec::new(),
            edges: Vec::new(),
            connections_tried: 0,
            time_limited: false,
        };
        space.configurations[0] = Some(q_start.to_vec());
        space.arrival[0] = 0.0;
        if goal != 0 {
            space.configurations[goal] = Some(q_goal.to_vec());
        }
        space
    }

    /// The attempts of the level after `frontier`, in a fixed order:
    /// frontier node, then direction; towards unconfigured nodes only.
    fn level_tasks(&self, frontier: &[usize]) -> Vec<Task> {
        let grid = &self.grid;
        let goal = grid.goal();
        let offsets = grid.neighbourhood.offsets();
        frontier
            .iter()
            .flat_map(|&from| {
                offsets
                    .iter()
                    .enumerate()
                    .filter_map(move |(d, off)| grid.neighbour(from, *off).map(|to| (from, d, to)))
            })
            .filter(|&(_, _, to)| to != goal && self.configurations[to].is_none())
            .collect()
    }

    /// Records a level's attempts and configures each newly reached node
    /// with its fastest arrival (ties go to the earlier task, i.e. the
    /// smaller parent, then the earlier direction); returns those nodes,
    /// the next frontier.
    fn adopt_level(
        &mut self,
        tasks: Vec<Task>,
        results: Vec<StepResult>,
        level: usize,
    ) -> Vec<usize> {
        let mut best: Vec<Option<usize>> = vec![None; self.configurations.len()];
        for (t, ((from, _, to), r)) in tasks.iter().zip(&results).enumerate() {
            if !r.converged() {
                continue;
            }
            let arrival = self.arrival[*from] + r.time;
            let better = match best[*to] {
                None => true,
                Some(b) => arrival < self.arrival[tasks[b].0] + results[b].time,
            };
            if better {
                best[*to] = Some(t);
            }
        }
        let mut next = Vec::new();
        for (to, chosen) in best.iter().enumerate() {
            if let Some(t) = *chosen {
                let (from, _, _) = tasks[t];
                let r = &results[t];
                self.configurations[to] = Some(r.q.clone());
                self.arrival[to] = self.arrival[from] + r.time;
                self.parent[to] = Some(from);
                self.edges.push(Edge {
                    from,
                    to,
                    time: r.time,
                    kind: EdgeKind::Attempt,
                });
                next.push(to);
            }
        }
        for ((from, direction, to), result) in tasks.into_iter().zip(results) {
            self.attempts.push(AttemptRecord {
                from,
                to,
                direction,
                level,
                result,
            });
        }
        next
    }

    /// Connections: every other lattice edge between configured nodes,
    /// tried by `connect` on `pool` until the deadline.
    fn add_connections<C>(
        &mut self,
        pool: &rayon::ThreadPool,
        connect: C,
        deadline: Option<Instant>,
    ) where
        C: Fn(&[f64], &[f64]) -> Option<f64> + Sync,
    {
        let grid = &self.grid;
        let offsets = grid.neighbourhood.offsets();
        let mut pairs = Vec::new();
        for a in 0..self.configurations.len() {
            if self.configurations[a].is_none() {
                continue;
            }
            for off in &offsets {
                if let Some(b) = grid.neighbour(a, *off) {
                    let tree_edge = self.parent[b] == Some(a) || self.parent[a] == Some(b);
                    if b > a && self.configurations[b].is_some() && !tree_edge {
                        pairs.push((a, b));
                    }
                }
            }
        }
        let configurations = &self.configurations;
        let times: Vec<Option<Option<f64>>> = pool.install(|| {
            pairs
                .par_iter()
                .map(|&(a, b)| {
                    if past(deadline) {
                        return None;
                    }
                    Some(match (&configurations[a], &configurations[b]) {
                        (Some(qa), Some(qb)) => connect(qa, qb),
                        _ => None,
                    })
                })
                .collect()
        });
        let tried = times.iter().filter(|t| t.is_some()).count();
        self.connections_tried = tried;
        if tried < pairs.len() {
            self.time_limited = true;
        }
        for ((a, b), t) in pairs.into_iter().zip(times) {
            if let Some(Some(time)) = t {
                self.edges.push(Edge {
                    from: a,
                    to: b,
                    time,
                    kind: EdgeKind::Connection,
                });
            }
        }
    }
}

#[derive(PartialEq)]
struct Queued {
    time: f64,
    node: usize,
}

impl Eq for Queued {}

impl Ord for Queued {
    fn cmp(&self, other: &Self) -> Ordering {
        // Min-heap on time, then on node number for determinism.
        other
            .time
            .total_cmp(&self.time)
            .then_with(|| other.node.cmp(&self.node))
    }
}

impl PartialOrd for Queued {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl ConfigurationSpace {
    /// The minimum-time path from the start to the goal (Dijkstra), as node
    /// numbers with the time of each edge; `None` when the goal is not
    /// connected.
    pub fn shortest_path(&self) -> Option<(Vec<usize>, Vec<f64>)> {
        let count = self.configurations.len();
        let mut adjacency: Vec<Vec<(usize, f64)>> = vec![Vec::new(); count];
        for e in &self.edges {
            adjacency[e.from].push((e.to, e.time));
            adjacency[e.to].push((e.from, e.time));
        }
        let goal = self.grid.goal();
        let mut dist = vec![f64::INFINITY; count];
        let mut previous: Vec<Option<(usize, f64)>> = vec![None; count];
        let mut heap = BinaryHeap::new();
        dist[0] = 0.0;
        heap.push(Queued { time: 0.0, node: 0 });
        while let Some(Queued { time, node }) = heap.pop() {
            if time > dist[node] {
                continue;
            }
            if node == goal {
                break;
            }
            for &(next, t) in &adjacency[node] {
                let candidate = time + t;
                if candidate < dist[next] {
                    dist[next] = candidate;
                    previous[next] = Some((node, t));
                    heap.push(Queued {
                        time: candidate,
                        node: next,
                    });
                }
            }
        }
        if !dist[goal].is_finite() {
            return None;
        }
        let (mut nodes, mut times) = (vec![goal], Vec::new());
        let mut at = goal;
        while let Some((p, t)) = previous[at] {
            nodes.push(p);
            times.push(t);
            at = p;
        }
        nodes.reverse();
        times.reverse();
        Some((nodes, times))
    }

    /// Number of configured nodes (the start and the goal included).
    pub fn nodes_configured(&self) -> usize {
        self.configurations.iter().filter(|c| c.is_some()).count()
    }
}
