//! The first stage of the fastest trajectory: shortcut the graph's path.
//!
//! The configuration space says which way round the obstacles to go; its
//! path visits every grid node on the way, a Cartesian staircase for the
//! wrist. Any two configurations of the path whose straight joint-space
//! segment is collision-free (conservative advancement, the margin held)
//! can be joined directly. Among the polylines through the path's
//! configurations (in order) made of such segments, this picks the one
//! whose segments, each timed rest to rest by the time-optimal
//! parameterisation, take the least time in total (a shortest path over
//! at most `W(W − 1)/2` candidate segments for `W` configurations).

use super::verify::{segment_clearance_ok, MotionCheck};
use crate::algorithm::Data;
use crate::error::Result;
use crate::model::Model;
use crate::trajectory::{time_optimal, BSplinePath, StraightPath, ToppSettings};

/// The shortcut polyline through `configs` (a path of `model`'s
/// configurations): the indices of the configurations it keeps, first and
/// last included, and its rest-to-rest time (s). `None` when even
/// consecutive configurations cannot be joined by a straight segment
/// (the caller then keeps its other trajectories).
pub(crate) fn shortcut(
    model: &Model,
    data: &mut Data,
    check: &MotionCheck<'_>,
    configs: &[Vec<f64>],
) -> Result<Option<(Vec<usize>, f64)>> {
    let w = configs.len();
    if w < 2 {
        return Ok(None);
    }
    // The best polyline over the segments not known to collide, timed and
    // checked lazily: a segment is timed (a coarse time-optimal
    // parameterisation) only when it lies on the best polyline by the
    // times known and the lower bounds of the others, and checked for
    // collision only when it lies on the best polyline of exact times (the
    // check costs far more than the timing). When every segment of that
    // polyline is timed and free, it is the best polyline of the free
    // segments: every other one takes at least its bound-or-time sum, which
    // is no shorter. A segment that cannot be timed or collides is ruled out
    // and the search runs again.
    let topp = ToppSettings {
        grid_points: 60,
        check_per_interval: 0,
        max_tightenings: 0,
        ..ToppSettings::default()
    };
    let mut segments: Vec<Vec<Segment>> = (0..w)
        .map(|i| {
            (i + 1..w)
                .map(|j| Segment::Bound(speed_bound(model, &configs[i], &configs[j])))
                .collect()
        })
        .collect();
    loop {
        let Some((kept, time)) = best_polyline(&segments) else {
            return Ok(None);
        };
        let mut settled = true;
        // Time the segments of this polyline first; only then check them.
        for pair in kept.windows(2) {
            let (i, j) = (pair[0], pair[1]);
            let segment = &mut segments[i][j - i - 1];
            if let Segment::Bound(_) = segment {
                let line = StraightPath::new(model, &configs[i], &configs[j])?;
                *segment = match time_optimal(model, data, &line, &topp) {
                    Ok(timing) => Segment::Timed(timing.duration(), None),
                    Err(_) => Segment::RuledOut,
                };
                settled = false;
            }
        }
        if !settled {
            continue;
        }
        for pair in kept.windows(2) {
            let (i, j) = (pair[0], pair[1]);
            let segment = &mut segments[i][j - i - 1];
            if let Segment::Timed(t, None) = *segment {
                let free = segment_clearance_ok(model, data, check, &configs[i], &configs[j])?;
                *segment = if free {
                    Segment::Timed(t, Some(true))
                } else {
                    Segment::RuledOut
                };
            }
            if *segment == Segment::RuledOut {
                settled = false;
                break;
            }
        }
        if settled {
            return Ok(Some((kept, time)));
        }
    }
}

/// What the shortcut knows of one straight segment.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Segment {
    /// Not timed yet: a lower bound of its time (s).
    Bound(f64),
    /// Its rest-to-rest time (s), and whether it is free (`None`: not
    /// checked yet).
    Timed(f64, Option<bool>),
    /// It cannot be timed or it collides.
    RuledOut,
}

/// A lower bound of the rest-to-rest time of the straight segment `a → b`:
/// no joint moves faster than its speed limit, so joint `k` takes at least
/// `|Δq_k| / q̇_max,k` (0 without speed limits); the time-optimal timing of
/// a straight segment holds the speed limits everywhere (its path speed is
/// monotone between grid points), a relative 1e-9 below for rounding.
fn speed_bound(model: &Model, a: &[f64], b: &[f64]) -> f64 {
    let bound = model
        .joints
        .iter()
        .zip(a.iter().zip(b))
        .filter(|(joint, _)| joint.velocity_limit.is_finite() && joint.velocity_limit > 0.0)
        .map(|(joint, (x, y))| (y - x).abs() / joint.velocity_limit)
        .fold(0.0f64, f64::max);
    bound * (1.0 - 1e-9)
}

/// The fastest polyline through the configurations in order (Dijkstra
/// over the DAG in order, `best[j] = min_i best[i] + time(i, j)`, the first
/// of equals kept), each segment at its time or its bound and the ruled
/// out ones left out (row `i` holds `j = i + 1, i + 2, …`): the kept
/// indices, first and last included, and the total.
fn best_polyline(segments: &[Vec<Segment>]) -> Option<(Vec<usize>, f64)> {
    let w = segments.len();
    let mut best = vec![f64::INFINITY; w];
    let mut parent = vec![usize::MAX; w];
    best[0] = 0.0;
    for i in 0..w - 1 {
        if !best[i].is_finite() {
            continue;
        }
        // Every later configuration is tried, so the result is the optimum
        // of the family, not a greedy farthest-visible choice.
        for j in i + 1..w {
            let time = match segments[i][j - i - 1] {
                Segment::Bound(t) | Segment::Timed(t, _) => t,
                Segment::RuledOut => continue,
            };
            let t = best[i] + time;
            if t < best[j] {
                best[j] = t;
                parent[j] = i;
            }
        }
    }
    if !best[w - 1].is_finite() {
        return None;
    }
    let mut kept = vec![w - 1];
    while let Some(&last) = kept.last() {
        if last == 0 {
            break;
        }
        kept.push(parent[last]);
    }
    kept.reverse();
    Some((kept, best[w - 1]))
}

/// The clamped cubic B-spline that runs exactly along the polyline
/// `waypoints`: one control point at each end, three at each corner (the
/// curve stops there), and `base - 2` more spread along the segments by
/// length, so every four consecutive control points lie on one segment.
pub(super) fn polyline_spline(
    dof: usize,
    waypoints: &[&[f64]],
    base: usize,
) -> Result<BSplinePath> {
    let segments = waypoints.len() - 1;
    let lengths: Vec<f64> = waypoints
        .windows(2)
        .map(|w| {
            w[0].iter()
                .zip(w[1])
                .map(|(a, b)| (b - a).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    let total: f64 = lengths.iter().sum();
    let interior = base - 2;
    // Largest-remainder apportionment of the interior points by length.
    let mut counts: Vec<usize> = lengths
        .iter()
        .map(|l| {
            if total > 0.0 {
                (interior as f64 * l / total).floor() as usize
            } else {
                0
            }
        })
        .collect();
    let mut order: Vec<usize> = (0..segments).collect();
    order.sort_by(|&a, &b| {
        let frac = |i: usize| {
            if total > 0.0 {
                interior as f64 * lengths[i] / total - counts[i] as f64
            } else {
                0.0
            }
        };
        frac(b).total_cmp(&frac(a)).then(a.cmp(&b))
    });
    let assigned: usize = counts.iter().sum();
    for &i in order.iter().cycle().take(interior - assigned) {
        counts[i] += 1;
    }
    let mut points = Vec::with_capacity((base + 3 * segments) * dof);
    points.extend_from_slice(waypoints[0]);
    for (i, w) in waypoints.windows(2).enumerate() {
        let (a, b) = (w[0], w[1]);
        for k in 1..=counts[i] {
            let f = k as f64 / (counts[i] + 1) as f64;
            points.extend(a.iter().zip(b).map(|(x, y)| x + f * (y - x)));
        }
        let corners = if i + 1 < segments { 3 } else { 1 };
        for _ in 0..corners {
            points.extend_from_slice(b);
        }
    }
    BSplinePath::new(dof, points)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::JointPath;

    /// Distance of `p` from the segment `a → b`.
    fn segment_distance(p: &[f64], a: &[f64], b: &[f64]) -> f64 {
        let ab: Vec<f64> = a.iter().zip(b).map(|(x, y)| y - x).collect();
        let ap: Vec<f64> = a.iter().zip(p).map(|(x, y)| y - x).collect();
        let len2: f64 = ab.iter().map(|v| v * v).sum();
        let f = (ap.iter().zip(&ab).map(|(x, y)| x * y).sum::<f64>() / len2).clamp(0.0, 1.0);
        ap.iter()
            .zip(&ab)
            .map(|(x, y)| (x - f * y).powi(2))
            .sum::<f64>()
            .sqrt()
    }

    /// The lazy search (segments timed and checked only on the current
    /// best polyline) against the exhaustive one: every segment timed and
    /// checked, then the best polyline of the free ones, on a PUMA path
    /// among obstacles and on a UR5 path among obstacles (speed limits:
    /// the timings' lower bounds at work).
    #[test]
    fn the_lazy_shortcut_is_the_best_polyline_of_every_free_segment() {
        use crate::scenario::{builtin, Scenario};
        for name in ["puma560_two_spheres", "ur5_obstacles"] {
            let text = builtin().iter().find(|(n, _)| *n == name).unwrap().1;
            let scenario = Scenario::from_toml_str(text, None).unwrap();
            let plan = scenario.plan(&|_, _| {}).unwrap();
            let configs = plan.path_configurations();
            let model = &scenario.model;
            let scene = scenario.scene().unwrap();
            let task = scenario.task.as_ref().unwrap().plan_task(&scenario.solver);
            let check = MotionCheck {
                scene: Some(&scene),
                margin: task.step.margin,
            };
            let mut data = Data::new(model);
            let topp = ToppSettings {
                grid_points: 60,
                check_per_interval: 0,
                max_tightenings: 0,
                ..ToppSettings::default()
            };
            let w = configs.len();
            let mut every = Vec::new();
            let mut checked = 0;
            for i in 0..w {
                let mut row = Vec::new();
                for j in i + 1..w {
                    let line = StraightPath::new(model, &configs[i], &configs[j]).unwrap();
                    let time = time_optimal(model, &mut data, &line, &topp).map(|t| t.duration());
                    let free =
                        segment_clearance_ok(model, &mut data, &check, &configs[i], &configs[j])
                            .unwrap();
                    checked += 1;
                    row.push(match (time, free) {
                        (Ok(t), true) => Segment::Timed(t, Some(true)),
                        _ => Segment::RuledOut,
                    });
                }
                every.push(row);
            }
            let reference = best_polyline(&every).unwrap();
            let lazy = shortcut(model, &mut data, &check, &configs)
                .unwrap()
                .unwrap();
            assert_eq!(lazy.0, reference.0, "{name}");
            assert_eq!(lazy.1, reference.1, "{name}");
            assert!(reference.0.len() >= 3, "{name}: the straight line collides");
            assert!(checked > 20, "{name}");
        }
    }

    #[test]
    fn the_polyline_spline_runs_exactly_along_the_polyline_and_stops_at_its_corners() {
        let w: [&[f64]; 3] = [&[0.0, 0.0], &[1.0, 0.0], &[1.0, 2.0]];
        let path = polyline_spline(2, &w, 12).unwrap();
        assert_eq!(path.control_point_count(), 12 + 3);
        let (mut q, mut dq, mut ddq) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        let mut corner_distance = f64::INFINITY;
        for k in 0..=10_000 {
            path.evaluate(k as f64 / 10_000.0, &mut q, &mut dq, &mut ddq);
            let d = segment_distance(&q, w[0], w[1]).min(segment_distance(&q, w[1], w[2]));
            assert!(
                d < 1e-12,
                "off the polyline by {d} at s = {}",
                k as f64 / 1e4
            );
            corner_distance = corner_distance.min(((q[0] - 1.0).powi(2) + q[1].powi(2)).sqrt());
        }
        // The curve reaches the corner (its speed vanishes there, so the
        // samples bunch up around it).
        assert!(corner_distance < 1e-6, "{corner_distance}");
        path.evaluate(0.0, &mut q, &mut dq, &mut ddq);
        assert_eq!(q, [0.0, 0.0]);
        path.evaluate(1.0, &mut q, &mut dq, &mut ddq);
        assert!((q[0] - 1.0).abs() < 1e-12 && (q[1] - 2.0).abs() < 1e-12);
    }
}
