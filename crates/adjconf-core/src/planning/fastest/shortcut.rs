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
use crate::trajectory::{time_optimal, StraightPath, ToppSettings};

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
    let topp = ToppSettings {
        grid_points: 60,
        check_per_interval: 0,
        max_tightenings: 0,
        ..ToppSettings::default()
    };
    // Dijkstra over a DAG in order: best[j] = min_i best[i] + time(i, j).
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
            if !segment_clearance_ok(model, data, check, &configs[i], &configs[j])? {
                continue;
            }
            let segment = StraightPath::new(model, &configs[i], &configs[j])?;
            let Ok(timing) = time_optimal(model, data, &segment, &topp) else {
                continue;
            };
            let t = best[i] + timing.duration();
            if t < best[j] {
                best[j] = t;
                parent[j] = i;
            }
        }
    }
    if !best[w - 1].is_finite() {
        return Ok(None);
    }
    let mut kept = vec![w - 1];
    while let Some(&last) = kept.last() {
        if last == 0 {
            break;
        }
        kept.push(parent[last]);
    }
    kept.reverse();
    Ok(Some((kept, best[w - 1])))
}
