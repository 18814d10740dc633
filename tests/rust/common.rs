//! Shared helpers of the integration tests.

use adjconf::algorithm::{rnea, Data};
use adjconf::collision::{clearance, Clearances, Obstacle, Scene};
use adjconf::model::{Model, UrdfOptions};
use adjconf::trajectory::{minimum_time, CubicSpline, TorqueSamples};
use std::path::PathBuf;

/// The repository root (tests read fixtures from `tests/data/` and robots
/// from `crates/adjconf-core/data/robots/`).
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A test fixture as JSON.
pub fn fixture(name: &str) -> serde_json::Value {
    let path = repo_root().join("tests/data").join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

/// A robot file shipped with the crate.
pub fn robot_path(name: &str) -> PathBuf {
    repo_root()
        .join("crates/adjconf-core/data/robots")
        .join(name)
}

/// The UR5 from its URDF (base = root `world`, tip = `tool0`).
pub fn ur5() -> Model {
    Model::from_urdf_file(
        &robot_path("ur5.urdf"),
        &UrdfOptions {
            tip: Some("tool0".into()),
            ..Default::default()
        },
    )
    .unwrap()
}

/// The Panda from its URDF, fingers locked at 0 (tip = `panda_hand_tcp`).
pub fn panda() -> Model {
    Model::from_urdf_file(
        &robot_path("panda.urdf"),
        &UrdfOptions {
            tip: Some("panda_hand_tcp".into()),
            ..Default::default()
        },
    )
    .unwrap()
}

/// A JSON array of numbers as a vector.
pub fn vec_of(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// A JSON array of rows as a vector of rows.
pub fn rows_of(v: &serde_json::Value) -> Vec<Vec<f64>> {
    v.as_array().unwrap().iter().map(vec_of).collect()
}

/// Asserts `|a − b| ≤ tol` element-wise, naming `what`.
pub fn assert_close(what: &str, a: &[f64], b: &[f64], tol: f64) {
    assert_eq!(a.len(), b.len(), "{what}: lengths differ");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= tol,
            "{what}[{i}]: {x} vs {y} (diff {:.3e} > {tol:.1e})",
            (x - y).abs()
        );
    }
}

/// The closed-form minimum time of each rest-to-rest edge between
/// consecutive `points`, on `samples` torque samples.
pub fn edge_times(model: &Model, points: &[Vec<f64>], samples: usize) -> Vec<f64> {
    let mut data = Data::new(model);
    let mut torques = TorqueSamples::new(samples, model.dof()).unwrap();
    points
        .windows(2)
        .map(|w| {
            torques.compute(model, &mut data, &w[0], &w[1]).unwrap();
            minimum_time(model, &torques).unwrap().time
        })
        .collect()
}

/// The largest torque ratio of `spline` at `per_piece + 1` evenly spaced
/// times of each piece, by plain RNEA.
pub fn spline_torque_ratio(model: &Model, spline: &CubicSpline, per_piece: usize) -> f64 {
    let n = model.dof();
    let mut data = Data::new(model);
    let (mut q, mut qd, mut qdd, mut tau) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut worst: f64 = 0.0;
    for (i, h) in spline.intervals().iter().enumerate() {
        for k in 0..=per_piece {
            let t = spline.knots()[i] + h * k as f64 / per_piece as f64;
            spline.evaluate(t, &mut q, &mut qd, &mut qdd).unwrap();
            rnea(model, &mut data, &q, &qd, &qdd, &mut tau).unwrap();
            for (x, joint) in tau.iter().zip(&model.joints) {
                let [lo, hi] = joint.torque_limits;
                worst = worst.max(x / hi).max(x / lo);
            }
        }
    }
    worst
}

/// Compares the clearance gradient of the scene pairs `pairs` at `q` with
/// central differences (step 1e-6 rad), to within `1e-4·(1 + |g|)`. Pairs
/// within 1 mm are skipped (touching or overlapping: EPA's gradient is not
/// smooth there). `also(pair, joint, gradient)` sees every checked entry;
/// returns how many were checked.
pub fn check_clearance_gradient(
    model: &Model,
    scene: &Scene,
    q: &[f64],
    pairs: std::ops::Range<usize>,
    mut also: impl FnMut(usize, usize, f64),
) -> usize {
    let mut data = Data::new(model);
    let mut out = Clearances::new(scene);
    clearance(model, &mut data, scene, q, &mut out).unwrap();
    let base = out.clone();
    let h = 1e-6;
    let mut checked = 0;
    for j in 0..q.len() {
        let (mut qp, mut qm) = (q.to_vec(), q.to_vec());
        qp[j] += h;
        qm[j] -= h;
        clearance(model, &mut data, scene, &qp, &mut out).unwrap();
        let plus: Vec<f64> = out.pairs.iter().map(|p| p.distance).collect();
        clearance(model, &mut data, scene, &qm, &mut out).unwrap();
        for k in pairs.clone() {
            if base.pairs[k].distance <= 1e-3 {
                continue;
            }
            let fd = (plus[k] - out.pairs[k].distance) / (2.0 * h);
            let g = base.gradient[(k, j)];
            assert!(
                (fd - g).abs() < 1e-4 * (1.0 + g.abs()),
                "pair {k} ({}), joint {j}: gradient {g} vs finite difference {fd}",
                scene.describe_pair(&base.pairs[k])
            );
            also(k, j, g);
            checked += 1;
        }
    }
    checked
}

/// The UR5 reference pose (Pinocchio + coal, `self_collision.json`) where
/// the base and upper-arm meshes collide.
pub fn ur5_self_colliding_pose() -> Vec<f64> {
    let reference = fixture("self_collision.json");
    let case = reference["robots"]["ur5"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| {
            c["pairs"].as_array().unwrap().iter().any(|p| {
                p["a"] == "base_link#0"
                    && p["b"] == "upper_arm_link#0"
                    && p["meshes_collide"] == true
            })
        })
        .expect("a reference pose with base–upper arm contact");
    vec_of(&case["q"])
}

/// A sphere, a turned box and a slanted capsule around the Panda's
/// workspace: the self-collision tests' scene.
pub fn panda_obstacles() -> Vec<Obstacle> {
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
