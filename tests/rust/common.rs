//! Shared helpers of the integration tests.

use adjconf::model::{Model, UrdfOptions};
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
