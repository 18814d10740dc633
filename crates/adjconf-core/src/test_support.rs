//! What the unit tests share.

use crate::algorithm::Motion;
use crate::model::{Model, Pose};

/// A pose's rotation (column by column) then translation, as bits: two
/// poses are equal to the bit when these are.
pub(crate) fn pose_bits(p: &Pose) -> Vec<u64> {
    p.rotation
        .iter()
        .chain(p.translation.iter())
        .map(|x| x.to_bits())
        .collect()
}

/// A motion's angular then linear part, as bits.
pub(crate) fn motion_bits(m: &Motion) -> Vec<u64> {
    m.angular
        .iter()
        .chain(m.linear.iter())
        .map(|x| x.to_bits())
        .collect()
}

/// A seeded xorshift stream of uniform numbers in `[0, 1)`: random
/// configurations and clouds that are the same on every run and machine.
pub(crate) fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A random configuration of `model` within its limits (and ±3 rad), one
/// draw of `uniform` per joint.
pub(crate) fn random_configuration(model: &Model, uniform: &mut impl FnMut() -> f64) -> Vec<f64> {
    model
        .joints
        .iter()
        .map(|j| {
            let [lo, hi] = j.limits;
            let (lo, hi) = (lo.max(-3.0), hi.min(3.0));
            lo + (hi - lo) * uniform()
        })
        .collect()
}

/// A random motion `q0 → q1` of `model`: `q0` a [`random_configuration`],
/// `q1` up to `reach` from it in each joint, clamped to the limits.
pub(crate) fn random_motion(
    model: &Model,
    uniform: &mut impl FnMut() -> f64,
    reach: f64,
) -> (Vec<f64>, Vec<f64>) {
    let q0 = random_configuration(model, uniform);
    let q1 = model
        .joints
        .iter()
        .zip(&q0)
        .map(|(j, a)| {
            let [lo, hi] = j.limits;
            (a + reach * (2.0 * uniform() - 1.0)).clamp(lo, hi)
        })
        .collect();
    (q0, q1)
}

/// The UR5 and Panda builtin benchmarks whose scene has pairs to check
/// (obstacles or self pairs), each with its scene: the URDF robots' tests
/// of the motion checks.
pub(crate) fn urdf_benchmark_scenes() -> Vec<(crate::scenario::Scenario, crate::collision::Scene)> {
    crate::scenario::builtin()
        .iter()
        .filter(|(name, _)| name.starts_with("ur5") || name.starts_with("panda"))
        .map(|(_, text)| {
            let scenario = crate::scenario::Scenario::from_toml_str(text, None).unwrap();
            let scene = scenario.scene().unwrap();
            (scenario, scene)
        })
        .filter(|(_, scene)| scene.pair_count() > 0)
        .collect()
}

/// A sphere, a turned box and a slanted capsule around the UR5's and the
/// Panda's workspace: the collision unit tests' obstacles.
pub(crate) fn arm_obstacles() -> Vec<crate::collision::Obstacle> {
    use crate::collision::Obstacle;
    use nalgebra::Vector3;
    vec![
        Obstacle::Sphere {
            center: Vector3::new(0.45, 0.2, 0.5),
            radius: 0.08,
        },
        Obstacle::Box {
            center: Vector3::new(0.5, -0.3, 0.15),
            half_extents: Vector3::new(0.1, 0.15, 0.15),
            rpy: [0.0, 0.0, 0.3],
        },
        Obstacle::Capsule {
            from: Vector3::new(-0.5, 0.5, 0.2),
            to: Vector3::new(0.5, 0.5, 0.9),
            radius: 0.04,
        },
    ]
}
