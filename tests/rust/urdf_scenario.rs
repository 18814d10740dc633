//! The `[robot]` keys of URDF robots in scenario files: package_dirs, srdf,
//! self_collision, collision, ignore_missing_meshes.

use crate::common::{robot_path, ur5_self_colliding_pose};
use adjconf::scenario::Scenario;

fn robots_dir() -> std::path::PathBuf {
    robot_path("ur5.urdf").parent().unwrap().to_path_buf()
}

fn ur5_scenario(extra: &str) -> adjconf::Result<Scenario> {
    let text = format!("name = \"ur5\"\n[robot]\nurdf = \"ur5.urdf\"\ntip = \"tool0\"\n{extra}\n");
    Scenario::from_toml_str(&text, Some(&robots_dir()))
}

#[test]
fn urdf_scenarios_have_mesh_parts_and_self_collision() {
    let s = ur5_scenario("srdf = \"ur5.srdf\"").unwrap();
    let scene = s.scene().unwrap();
    let names: Vec<&str> = scene.parts().iter().map(|p| p.name.as_str()).collect();
    assert!(names.contains(&"forearm_link#0"), "{names:?}");
    assert_eq!(s.model.meshes.len(), 7);
    assert!(!scene.self_pairs().is_empty());
    let sc = s.model.self_collision.as_ref().unwrap();
    assert!(sc.is_disabled("upper_arm_link", "base_link"));
    // self_collision = false: no pairs.
    let off = ur5_scenario("self_collision = false").unwrap();
    assert!(off.scene().unwrap().self_pairs().is_empty());
    // Capsules: no hulls, one capsule per mesh.
    let caps = ur5_scenario("collision = \"capsules\"").unwrap();
    assert!(caps.model.meshes.is_empty());
    assert!(caps
        .model
        .capsules
        .iter()
        .any(|c| c.name == "forearm_link#0"));
}

#[test]
fn package_dirs_and_missing_meshes() {
    // A folder that does not hold the package: an error naming the file…
    let e = ur5_scenario("package_dirs = [\"/nonexistent\"]")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("link 'base_link'") && e.contains("base.stl"),
        "{e}"
    );
    // …or, on request, warnings and no meshes.
    let s =
        ur5_scenario("package_dirs = [\"/nonexistent\"]\nignore_missing_meshes = true").unwrap();
    assert!(s.model.meshes.is_empty());
    assert_eq!(s.model.warnings.len(), 7, "{:?}", s.model.warnings);
    // The right folder, relative to the scenario.
    let s = ur5_scenario("package_dirs = [\".\"]").unwrap();
    assert_eq!(s.model.meshes.len(), 7);
    let e = ur5_scenario("collision = \"spheres\"")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("robot.collision") && e.contains("capsules"),
        "{e}"
    );
}

#[test]
fn urdf_keys_are_refused_for_presets() {
    for key in [
        "srdf = \"ur5.srdf\"",
        "package_dirs = [\".\"]",
        "collision = \"capsules\"",
        "ignore_missing_meshes = true",
    ] {
        let text = format!("name = \"p\"\n[robot]\npreset = \"puma560\"\n{key}\n");
        let e = Scenario::from_toml_str(&text, None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("only with `urdf`"), "{key}: {e}");
    }
}

/// A start pose where the base and upper-arm meshes collide (Pinocchio +
/// coal reference): rejected without the SRDF, naming the self-collision.
#[test]
fn a_self_colliding_start_is_rejected_by_name() {
    let q = ur5_self_colliding_pose();
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.17}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let goal: Vec<f64> = q.iter().map(|x| x + 0.01).collect();
    let task = format!(
        "[task]\nstart = [{}]\ngoal = [{}]\ncells = [1, 1, 1]\n",
        list(&q),
        list(&goal)
    );
    let text = format!("name = \"ur5\"\n[robot]\nurdf = \"ur5.urdf\"\ntip = \"tool0\"\n{task}");
    let e = Scenario::from_toml_str(&text, Some(&robots_dir()))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("self-collision") && e.contains("task.start"),
        "{e}"
    );
}

/// A mesh left out under `ignore_missing_meshes` is listed in the plan's
/// report, not only in the scenario: the opt-out shows where results are read.
#[test]
fn ignored_meshes_are_listed_in_the_plan_report() {
    let task = "[task]\nstart = [-0.7464, -1.4626, 2.0296, -2.13, -1.5708, 0.0]\n\
                goal = [-0.6, -1.45, 1.95, -2.05, -1.5708, 0.1]\ncells = [1, 1, 1]\nr_min = 0.3\n\
                [[robot.point]]\nname = \"wrist\"\nlink = \"wrist_3_link\"\nat = [0.0, 0.0, 0.0]\n";
    let s = ur5_scenario(&format!(
        "package_dirs = [\"/nonexistent\"]\nignore_missing_meshes = true\ntracked = \"wrist\"\n\
         significant = [\"wrist\"]\n{task}"
    ))
    .unwrap();
    assert_eq!(s.model.warnings.len(), 7);
    let plan = s.plan(&|_, _| {}).unwrap();
    assert_eq!(plan.report.warnings, s.model.warnings);
    assert!(
        plan.report.warnings[0].contains("base.stl"),
        "{:?}",
        plan.report.warnings
    );
    let json = serde_json::to_value(&plan.report).unwrap();
    assert_eq!(json["warnings"].as_array().unwrap().len(), 7);
    // Nothing ignored: nothing listed.
    let full = ur5_scenario(&format!(
        "tracked = \"wrist\"\nsignificant = [\"wrist\"]\n{task}"
    ))
    .unwrap();
    assert!(full.plan(&|_, _| {}).unwrap().report.warnings.is_empty());
}
