//! The Panda clearance bench's scene and random pose sets, shared by
//! `benches/collision.rs` and `examples/profile_panda_clearance.rs` so the
//! profile runs exactly the queries the bench times.

use adjconf::collision::Obstacle;
use adjconf::model::Model;
use nalgebra::Vector3;

/// The five obstacles around the Panda: two spheres, a box, the floor slab
/// and a capsule.
pub fn obstacles() -> [Obstacle; 5] {
    [
        Obstacle::Sphere {
            center: Vector3::new(0.45, 0.2, 0.5),
            radius: 0.08,
        },
        Obstacle::Sphere {
            center: Vector3::new(-0.3, -0.4, 0.6),
            radius: 0.1,
        },
        Obstacle::Box {
            center: Vector3::new(0.5, -0.3, 0.15),
            half_extents: Vector3::new(0.1, 0.15, 0.15),
            rpy: [0.0, 0.0, 0.3],
        },
        Obstacle::Box {
            center: Vector3::new(0.0, 0.0, -0.05),
            half_extents: Vector3::new(1.0, 1.0, 0.04),
            rpy: [0.0, 0.0, 0.0],
        },
        Obstacle::Capsule {
            from: Vector3::new(-0.5, 0.5, 0.2),
            to: Vector3::new(0.5, 0.5, 0.9),
            radius: 0.04,
        },
    ]
}

/// Joint `i`'s wave value of configuration `k`, in [−1, 1].
fn wave(k: usize, i: usize) -> f64 {
    (0.37 * i as f64 + 1.3 * k as f64).sin()
}

/// 64 configurations ±1.2 rad about zero (half of them outside the limits
/// of joints 4 and 6, folding the fingers into link 5).
pub fn poses_about_zero() -> Vec<Vec<f64>> {
    (0..64)
        .map(|k| (0..7).map(|i| 1.2 * wave(k, i)).collect())
        .collect()
}

/// 64 configurations spread over `model`'s joint limits (the planner only
/// meets those).
pub fn poses_within_limits(model: &Model) -> Vec<Vec<f64>> {
    (0..64)
        .map(|k| {
            model
                .joints
                .iter()
                .enumerate()
                .map(|(i, j)| {
                    let [lo, hi] = j.limits;
                    0.5 * (lo + hi) + 0.45 * (hi - lo) * wave(k, i)
                })
                .collect()
        })
        .collect()
}
