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
    // Every segment's rest-to-rest time first, side by side on the plan's
    // threads (the timings are independent; `None`: not timed).
    let times = segment_times(model, configs)?;
    // The best polyline over the segments not known to collide, checked
    // lazily: a segment is checked for collision only when it lies on the
    // best polyline of the segments not yet ruled out (the check costs far
    // more than the timing). When every segment of that polyline is free,
    // it is the best polyline of the free segments too: each of those is a
    // candidate of the search, and none is faster. A colliding segment is
    // ruled out and the search runs again.
    let mut free: Vec<Vec<Option<bool>>> = times.iter().map(|row| vec![None; row.len()]).collect();
    loop {
        let Some((kept, time)) = best_polyline(&times, &free) else {
            return Ok(None);
        };
        let mut all_free = true;
        for pair in kept.windows(2) {
            let (i, j) = (pair[0], pair[1]);
            let known = &mut free[i][j - i - 1];
            if known.is_none() {
                *known = Some(segment_clearance_ok(
                    model,
                    data,
                    check,
                    &configs[i],
                    &configs[j],
                )?);
            }
            if *known == Some(false) {
                all_free = false;
                break;
            }
        }
        if all_free {
            return Ok(Some((kept, time)));
        }
    }
}

/// The fastest polyline through the configurations in order (Dijkstra
/// over the DAG in order, `best[j] = min_i best[i] + time(i, j)`, the first
/// of equals kept) over the timed segments not ruled out by `free`
/// (`Some(false)`; row `i` holds `j = i + 1, i + 2, …` as `times` does):
/// the kept indices, first and last included, and the total time.
fn best_polyline(
    times: &[Vec<Option<f64>>],
    free: &[Vec<Option<bool>>],
) -> Option<(Vec<usize>, f64)> {
    let w = times.len();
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
            let (Some(time), false) = (times[i][j - i - 1], free[i][j - i - 1] == Some(false))
            else {
                continue;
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

/// The rest-to-rest time of every straight segment `configs[i] → configs[j]`
/// (`j > i`; row `i` holds `j = i + 1, i + 2, …`), by a coarse time-optimal
/// parameterisation; `None` where it cannot be timed.
fn segment_times(model: &Model, configs: &[Vec<f64>]) -> Result<Vec<Vec<Option<f64>>>> {
    use rayon::prelude::*;
    let topp = ToppSettings {
        grid_points: 60,
        check_per_interval: 0,
        max_tightenings: 0,
        ..ToppSettings::default()
    };
    let w = configs.len();
    (0..w)
        .into_par_iter()
        .map(|i| {
            let mut data = Data::new(model);
            (i + 1..w)
                .map(|j| {
                    let segment = StraightPath::new(model, &configs[i], &configs[j])?;
                    Ok(time_optimal(model, &mut data, &segment, &topp)
                        .ok()
                        .map(|timing| timing.duration()))
                })
                .collect()
        })
        .collect()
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
