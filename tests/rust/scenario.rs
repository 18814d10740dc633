//! Scenario files: every shipped file loads with the values its comments
//! derive independently; bad files fail with an error naming the key; the
//! loader never panics on mutated files.

use crate::common::{repo_root, robot_path};
use adjconf::algorithm::Data;
use adjconf::collision::{clearance, in_collision, Clearances, Obstacle};
use adjconf::scenario::{builtin, GoalParity, Neighbourhood, Scenario};
use adjconf::Error;
use proptest::prelude::*;

fn scenarios_dir() -> std::path::PathBuf {
    repo_root().join("crates/adjconf-core/data/scenarios")
}

fn text_of(name: &str) -> &'static str {
    builtin().iter().find(|(n, _)| *n == name).unwrap().1
}

#[test]
fn every_shipped_file_loads_and_is_embedded() {
    let mut on_disk: Vec<String> = std::fs::read_dir(scenarios_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| {
            Scenario::from_path(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            p.file_stem().unwrap().to_string_lossy().into_owned()
        })
        .collect();
    on_disk.sort();
    let embedded: Vec<String> = builtin().iter().map(|(n, _)| n.to_string()).collect();
    assert_eq!(on_disk, embedded);
    for (name, text) in builtin() {
        let s = Scenario::from_toml_str(text, None).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(s.task.is_some() != s.cm_task.is_some(), "{name}: one task");
    }
}

#[test]
fn puma_files_match_the_grid_their_comments_derive() {
    let s = Scenario::from_toml_str(text_of("puma560_sphere"), None).unwrap();
    assert_eq!(s.name, "puma560-sphere");
    assert_eq!(s.model.dof(), 6);
    assert_eq!(s.model.capsules.len(), 5);
    assert_eq!(s.obstacles.len(), 1);
    match &s.obstacles[0] {
        Obstacle::Sphere { center, radius } => {
            assert_eq!(center.as_slice(), &[0.54, -0.32, 0.57]);
            assert_eq!(*radius, 0.08);
        }
        other => panic!("{other:?}"),
    }
    let t = s.task.unwrap();
    assert_eq!(t.cells, [4, 3, 3]);
    assert_eq!(t.neighbourhood, Neighbourhood::Six);
    assert_eq!(t.torque_samples, 21);
    assert_eq!(t.r_min, 0.16);
    // The file's comments: p_e(start) = (0.4196, -0.4002, 0.8008),
    // p_e(goal) = (0.6596, -0.2202, 0.6208), increments (+0.06, +0.06, -0.06).
    for k in 0..3 {
        assert!(
            (t.start_point[k] - [0.4196, -0.4002, 0.8008][k]).abs() < 2e-4,
            "{:?}",
            t.start_point
        );
        assert!(
            (t.goal_point[k] - [0.6596, -0.2202, 0.6208][k]).abs() < 2e-4,
            "{:?}",
            t.goal_point
        );
        assert!(
            (t.increments[k] - [0.06, 0.06, -0.06][k]).abs() < 1e-4,
            "{:?}",
            t.increments
        );
    }
    let plate = Scenario::from_toml_str(text_of("puma560_plate"), None).unwrap();
    assert!(
        matches!(plate.obstacles[0], Obstacle::Plate { half_thickness, .. } if half_thickness == 0.01)
    );
}

#[test]
fn planar_scene_has_segment_links_and_the_goal_parities_its_comments_state() {
    let s = Scenario::from_toml_str(text_of("doggett_table"), None).unwrap();
    let cm = s.cm_task.clone().unwrap();
    assert_eq!(cm.start, [-1.04, 1.43]);
    assert_eq!(cm.goal_point, [6.0, 0.6]);
    assert_eq!(cm.goal_parity, GoalParity::ElbowUp);
    assert_eq!(cm.duration, 1.0);
    assert_eq!(s.link_segments.len(), 2);
    let scene = s.scene().unwrap();
    assert_eq!(scene.parts().len(), 2);
    let mut data = Data::new(&s.model);
    // Comments: the start is free; the elbow-down goal crosses table and box;
    // the elbow-up goal touches the box top (clearance 0, angles to 1e-4).
    assert!(!in_collision(&s.model, &mut data, &scene, &[-1.04, 1.43]).unwrap());
    assert!(in_collision(&s.model, &mut data, &scene, &[-0.6174, 1.4341]).unwrap());
    let mut out = Clearances::new(&scene);
    clearance(&s.model, &mut data, &scene, &[0.8167, -1.4341], &mut out).unwrap();
    assert!(
        out.min_distance().abs() < 2e-3,
        "elbow-up goal clearance {}",
        out.min_distance()
    );
}

#[test]
fn urdf_and_dh_robots_load_with_their_options() {
    let text = r#"
name = "ur5"
[robot]
urdf = "ur5.urdf"
tip = "tool0"
tau_max = [150.0, 150.0, 150.0, 28.0, 28.0, 28.0]
preset_capsules = false
tracked = "tcp"
[[robot.point]]
name = "tcp"
link = "tool0"
at = [0.0, 0.0, 0.05]
[[robot.capsule]]
name = "forearm"
link = "forearm_link"
from = [0.0, 0.0, 0.0]
to = [0.39, 0.0, 0.0]
radius = 0.05
"#;
    let s = Scenario::from_toml_str(text, Some(robot_path("ur5.urdf").parent().unwrap())).unwrap();
    assert_eq!(s.model.dof(), 6);
    assert_eq!(s.model.capsules.len(), 1);
    assert_eq!(s.model.joints[3].torque_limits, [-28.0, 28.0]);
    assert_eq!(s.model.tracked_point.as_deref(), Some("tcp"));
    let dh = r#"
name = "two-link-dh"
[robot]
dh = "modified"
gravity = [0.0, -9.81, 0.0]
[[robot.joint]]
a = 0.0
limits = [-3.0, 3.0]
mass = 1.0
com = [0.25, 0.0, 0.0]
inertia = [[0.0, 0.0, 0.0], [0.0, 0.02, 0.0], [0.0, 0.0, 0.02]]
tau_max = 50.0
[[robot.joint]]
kind = "prismatic"
a = 0.5
limits = [0.0, 0.3]
tau_max = 20.0
tau_min = -10.0
[[robot.capsule]]
link = 2
from = [0.0, 0.0, 0.0]
to = [0.2, 0.0, 0.0]
radius = 0.03
"#;
    let s = Scenario::from_toml_str(dh, None).unwrap();
    assert_eq!(s.model.dof(), 2);
    assert_eq!(s.model.joints[1].torque_limits, [-10.0, 20.0]);
    assert_eq!(s.model.gravity.as_slice(), &[0.0, -9.81, 0.0]);
    assert_eq!(s.model.capsules[0].name, "capsule0");
}

// ---------------------------------------------------------------------------
// Bad files.
// ---------------------------------------------------------------------------

/// The data lines of a file (its comments repeat some of its keys).
fn without_comments(text: &str) -> String {
    text.lines()
        .filter(|l| !l.trim_start().starts_with('#'))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The PUMA sphere file with `find` replaced by `with` (which must occur).
fn edited(find: &str, with: &str) -> String {
    let text = without_comments(text_of("puma560_sphere"));
    assert!(text.contains(find), "fixture lacks {find}");
    text.replacen(find, with, 1)
}

fn rejects(text: &str, key: &str, why: &str) -> Error {
    let Err(e) = Scenario::from_toml_str(text, None) else {
        panic!("must be rejected (expected {key}: {why}):\n{text}")
    };
    let msg = e.to_string();
    assert!(msg.contains(key), "'{msg}' does not name {key}");
    assert!(msg.contains(why), "'{msg}' does not say {why}");
    e
}

#[test]
fn unknown_keys_are_errors_naming_the_key() {
    rejects(
        &edited("radius = 0.08", "radiu = 0.08"),
        "obstacle[0]",
        "unknown field `radiu`",
    );
    rejects(
        &edited(
            "preset = \"puma560\"",
            "preset = \"puma560\"\ntraked = \"wrist\"",
        ),
        "robot",
        "unknown field `traked`",
    );
    rejects(
        &edited("margin = 0.0", "margn = 0.0"),
        "task",
        "unknown field `margn`",
    );
    rejects(
        &format!(
            "{}\nfoo = 1",
            edited("name = \"puma560-sphere\"", "name = \"x\"\nbar = 2")
        ),
        "bar",
        "unknown field `bar`",
    );
    rejects(
        &edited(
            "weights = { a = 1.0, b = 1.0, c = 1.0 }",
            "weights = { a = 1.0, b = 1.0, d = 1.0 }",
        ),
        "task.weights",
        "unknown field `d`",
    );
    // A key of another obstacle kind.
    rejects(
        &edited("radius = 0.08", "radius = 0.08\nhalf_thickness = 0.1"),
        "obstacle[0].half_thickness",
        "not a key of a sphere",
    );
}

#[test]
fn wrong_types_are_errors_naming_the_key() {
    rejects(
        &edited("radius = 0.08", "radius = \"big\""),
        "obstacle[0].radius",
        "invalid type",
    );
    rejects(
        &edited("cells = [4, 3, 3]", "cells = [4, 3.5, 3]"),
        "task.cells[1]",
        "invalid type",
    );
    rejects(
        &edited("center = [0.54, -0.32, 0.57]", "center = 0.5"),
        "obstacle[0].center",
        "invalid type",
    );
    rejects(
        &edited("name = \"puma560-sphere\"", "name = 3"),
        "name",
        "invalid type",
    );
    // Syntax errors carry the position.
    rejects(
        &edited("radius = 0.08", "radius = = 0.08"),
        "scenario",
        "line",
    );
}

#[test]
fn bad_values_are_errors_naming_the_key() {
    for r in ["0.0", "-0.08", "nan", "inf"] {
        rejects(
            &edited("radius = 0.08", &format!("radius = {r}")),
            "obstacle[0].radius",
            "",
        );
    }
    rejects(
        &edited("center = [0.54, -0.32, 0.57]", "center = [0.54, nan, 0.57]"),
        "obstacle[0].center[1]",
        "finite",
    );
    rejects(
        &edited("center = [0.54, -0.32, 0.57]", "center = [0.54, 0.57]"),
        "obstacle[0].center",
        "expected length 3",
    );
    let plate = without_comments(text_of("puma560_plate"));
    let collinear = plate.replacen(
        "vertices = [[0.50, -0.45, 0.70], [0.50, -0.28, 0.70], [0.62, -0.45, 0.56]]",
        "vertices = [[0.50, -0.45, 0.70], [0.55, -0.45, 0.70], [0.60, -0.45, 0.70]]",
        1,
    );
    assert_ne!(collinear, plate);
    rejects(&collinear, "obstacle[0].vertices", "collinear");
    rejects(
        &plate.replacen("half_thickness = 0.01", "half_thickness = 0.0", 1),
        "obstacle[0].half_thickness",
        "> 0",
    );
    rejects(
        &edited("kind = \"sphere\"", "kind = \"spehre\""),
        "obstacle[0].kind",
        "spehre",
    );
    // A capsule on a link the robot does not have.
    rejects(
        &edited("[[obstacle]]", "[[robot.capsule]]\nlink = 7\nfrom = [0.0, 0.0, 0.0]\nto = [0.1, 0.0, 0.0]\nradius = 0.05\n\n[[obstacle]]"),
        "robot.capsule[0].link",
        "does not exist",
    );
    rejects(
        &edited("[[obstacle]]", "[[robot.capsule]]\nlink = 2\nfrom = [0.0, 0.0, 0.0]\nto = [0.1, 0.0, 0.0]\nradius = 0.0\n\n[[obstacle]]"),
        "robot.capsule[0].radius",
        "> 0",
    );
    rejects(
        &edited("preset = \"puma560\"", "preset = \"puma561\""),
        "robot.preset",
        "puma561",
    );
    rejects(
        &edited(
            "preset = \"puma560\"",
            "preset = \"puma560\"\ntracked = \"elbowz\"",
        ),
        "robot.tracked",
        "elbowz",
    );
    rejects(
        &edited(
            "preset = \"puma560\"",
            "preset = \"puma560\"\nlengths = [1.0, 1.0]",
        ),
        "robot.lengths",
        "planar2r",
    );
    rejects(
        &edited(
            "preset = \"puma560\"",
            "preset = \"puma560\"\ntau_max = [1.0, 2.0]",
        ),
        "robot.tau_max",
        "expected length 6",
    );
    rejects(
        &edited("[robot]", "[solver]\nthreads = -1\n\n[robot]"),
        "solver.threads",
        ">= 0",
    );
}

#[test]
fn task_rules_of_spec_section_3_and_6() {
    // r_min/2 not above the largest increment (0.06 m): say why, name task.r_min.
    let e = rejects(
        &edited("r_min = 0.16", "r_min = 0.12"),
        "task.r_min",
        "largest grid increment",
    );
    assert!(e.to_string().contains("infeasible"), "{e}");
    // 26-neighbourhood: √3 × 0.06 = 0.104 > 0.08.
    rejects(
        &edited("neighbourhood = 6", "neighbourhood = 26"),
        "task.r_min",
        "√3",
    );
    assert!(Scenario::from_toml_str(
        &edited("neighbourhood = 6\n", "neighbourhood = 26\n")
            .replace("r_min = 0.16", "r_min = 0.21"),
        None
    )
    .is_ok());
    rejects(
        &edited("neighbourhood = 6", "neighbourhood = 8"),
        "task.neighbourhood",
        "6 or 26",
    );
    // The default r_min is the smallest obstacle dimension (0.08 here): too small.
    rejects(&edited("r_min = 0.16", ""), "task.r_min", "defaulted");
    rejects(
        &edited("cells = [4, 3, 3]", "cells = [4, 0, 3]"),
        "task.cells[1]",
        "positive",
    );
    rejects(
        &edited("cells = [4, 3, 3]", "cells = [4, -3, 3]"),
        "task.cells[1]",
        "positive",
    );
    rejects(
        &edited("cells = [4, 3, 3]", "cells = [4, 3]"),
        "task.cells",
        "expected length 3",
    );
    rejects(
        &edited("torque_samples = 21", "torque_samples = 1"),
        "task.torque_samples",
        ">= 2",
    );
    rejects(
        &edited("margin = 0.0", "margin = -0.01"),
        "task.margin",
        ">= 0",
    );
    rejects(&edited("a = 1.0,", "a = -1.0,"), "task.weights.a", ">= 0");
    // Start outside the joint limits, start colliding, gravity beyond the limits.
    rejects(
        &edited("start = [-0.50,", "start = [-3.50,"),
        "task.start[0]",
        "outside the limits",
    );
    rejects(
        &edited(
            "center = [0.54, -0.32, 0.57]",
            "center = [0.4196, -0.4002, 0.8008]",
        ),
        "task.start",
        "collides",
    );
    rejects(
        &edited(
            "preset = \"puma560\"",
            "preset = \"puma560\"\ntau_max = [97.6, 10.0, 89.4, 24.2, 20.1, 21.3]",
        ),
        "task.start",
        "gravity torque of joint 1",
    );
    rejects(
        &edited("goal = [-0.1047,", "goal = [nan,"),
        "task.goal[0]",
        "finite",
    );
    rejects(
        &edited("goal = [-0.1047, 0.5886,", "goal = [-0.1047,"),
        "task.goal",
        "expected length 6",
    );
}

#[test]
fn planar_tasks_need_zero_cells_on_the_axis_of_zero_extent() {
    let base = r#"
name = "planar-grid"
[robot]
preset = "planar2r"
link_radius = 0.1
[task]
start = [0.3, 1.0]
goal = [0.6, 0.8]
r_min = 4.0
"#;
    rejects(
        &format!("{base}cells = [2, 2, 1]\n"),
        "task.cells[2]",
        "zero extent",
    );
    let s = Scenario::from_toml_str(&format!("{base}cells = [2, 2, 0]\n"), None).unwrap();
    assert_eq!(s.task.unwrap().cells, [2, 2, 0]);
    assert!(
        s.link_segments.is_empty(),
        "with a link radius the links are capsules"
    );
    let cm = r#"
name = "cm"
[robot]
preset = "puma560"
[cm_task]
start = [0.0, 1.0]
goal_point = [1.0, 1.0]
goal_parity = "elbow-up"
duration = 1.0
"#;
    rejects(cm, "cm_task", "2 joints");
    let planar_cm = cm.replace("preset = \"puma560\"", "preset = \"planar2r\"");
    rejects(
        &planar_cm.replace("duration = 1.0", "duration = 0.0"),
        "cm_task.duration",
        "> 0",
    );
    rejects(
        &planar_cm.replace("\"elbow-up\"", "\"elbow-sideways\""),
        "cm_task.goal_parity",
        "elbow-sideways",
    );
}

#[test]
fn missing_files_and_urdfs_name_the_path() {
    let e = Scenario::from_path(&scenarios_dir().join("nope.toml")).unwrap_err();
    assert!(e.to_string().contains("nope.toml"), "{e}");
    let e = Scenario::from_toml_str("name = \"u\"\n[robot]\nurdf = \"missing.urdf\"\n", None)
        .unwrap_err();
    assert!(
        e.to_string().contains("robot.urdf") && e.to_string().contains("missing.urdf"),
        "{e}"
    );
}

// ---------------------------------------------------------------------------
// The loader never panics.
// ---------------------------------------------------------------------------

/// The key an error names (a dotted path from the file's top level, or the
/// parse position).
fn names_a_key_or_position(e: &Error) -> bool {
    let msg = e.to_string();
    let tops = ["name", "robot", "obstacle", "task", "cm_task", "solver"];
    let what = match e {
        Error::SizeMismatch { what, .. }
        | Error::NonFinite { what, .. }
        | Error::InvalidValue { what, .. }
        | Error::UnknownName { what, .. }
        | Error::Parse { what, .. }
        | Error::Infeasible { what, .. } => what.clone(),
        _ => String::new(),
    };
    tops.iter().any(|t| what.starts_with(t))
        || msg.contains("line ")
        || (what == "scenario" && msg.contains('`'))
}

#[derive(Debug, Clone)]
enum Mutation {
    Byte(usize, u8),
    DropLine(usize),
    DuplicateLine(usize),
    Number(usize, String),
}

fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("0".to_string()),
        Just("-1".to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("1e308".to_string()),
        Just("99999999999999999999".to_string()),
        any::<f64>().prop_map(|x| format!("{x:?}")),
        (-5i64..30).prop_map(|x| x.to_string()),
        (-3.0..3.0f64).prop_map(|x| format!("{x:?}")),
    ]
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 32u8..127).prop_map(|(i, b)| Mutation::Byte(i, b)),
        any::<usize>().prop_map(Mutation::DropLine),
        any::<usize>().prop_map(Mutation::DuplicateLine),
        (any::<usize>(), number()).prop_map(|(i, x)| Mutation::Number(i, x)),
    ]
}

fn apply(text: &str, m: &Mutation) -> String {
    // Comments make most byte edits harmless: mutate the data lines only.
    let lines: Vec<&str> = text
        .lines()
        .filter(|l| !l.trim_start().starts_with('#'))
        .collect();
    let mut lines: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    match m {
        Mutation::Byte(i, b) => {
            let mut bytes = lines.join("\n").into_bytes();
            let k = i % bytes.len();
            bytes[k] = *b;
            return String::from_utf8(bytes).unwrap();
        }
        Mutation::DropLine(i) => {
            let k = i % lines.len();
            lines.remove(k);
        }
        Mutation::DuplicateLine(i) => {
            let k = i % lines.len();
            let l = lines[k].clone();
            lines.insert(k, l);
        }
        Mutation::Number(i, x) => {
            let joined = lines.join("\n");
            let spans: Vec<(usize, usize)> = {
                let b = joined.as_bytes();
                let mut v = Vec::new();
                let mut k = 0;
                while k < b.len() {
                    if b[k].is_ascii_digit()
                        && (k == 0 || !b[k - 1].is_ascii_alphanumeric() && b[k - 1] != b'_')
                    {
                        let s = if k > 0 && b[k - 1] == b'-' { k - 1 } else { k };
                        let mut e = k;
                        while e < b.len() && (b[e].is_ascii_digit() || b[e] == b'.' || b[e] == b'e')
                        {
                            e += 1;
                        }
                        v.push((s, e));
                        k = e;
                    } else {
                        k += 1;
                    }
                }
                v
            };
            if spans.is_empty() {
                return joined;
            }
            let (s, e) = spans[i % spans.len()];
            return format!("{}{}{}", &joined[..s], x, &joined[e..]);
        }
    }
    lines.join("\n")
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn mutated_benchmark_files_never_panic_and_errors_name_a_key(
        file in 0..12usize, mutations in prop::collection::vec(mutation(), 1..4),
    ) {
        let (name, text) = builtin()[file];
        let mut text = text.to_string();
        for m in &mutations {
            text = apply(&text, m);
        }
        match Scenario::from_toml_str(&text, None) {
            Ok(s) => {
                // What loads is usable: its scene builds and answers.
                let scene = s.scene().unwrap();
                let mut data = Data::new(&s.model);
                let q = vec![0.1; s.model.dof()];
                let _ = in_collision(&s.model, &mut data, &scene, &q);
            }
            Err(e) => prop_assert!(names_a_key_or_position(&e), "{name} {mutations:?}: '{e}'"),
        }
    }
}

// ---------------------------------------------------------------------------
// The same keys as values (the Python API's front door).
// ---------------------------------------------------------------------------

fn table(text: &str) -> adjconf::scenario::values::Table {
    text.parse().unwrap()
}

#[test]
fn plan_options_are_the_files_keys() {
    use adjconf::scenario::values::Value;
    let s = Scenario::from_toml_str(text_of("puma560_sphere"), None).unwrap();
    // No options: the loaded task.
    let base = s.plan_task_with(table("")).unwrap();
    assert_eq!(base, s.task.as_ref().unwrap().plan_task(&s.solver));
    // A weights table replaces only the weights it gives; solver keys go to [solver].
    let t = s
        .plan_task_with(table(
            "weights = { b = 3.0 }\nmargin = 0.01\ntolerance = 1e-7\nfastest = false",
        ))
        .unwrap();
    assert_eq!(t.step.weights, [1.0, 3.0, 1.0]);
    assert_eq!(t.step.margin, 0.01);
    assert_eq!(t.step.sqp.tol_stationarity, 1e-7);
    assert!(!t.fastest.enabled && base.fastest.enabled);
    // The file's own edit gives the same task.
    let edited = edited(
        "weights = { a = 1.0, b = 1.0, c = 1.0 }",
        "weights = { a = 1.0, b = 3.0, c = 1.0 }",
    )
    .replacen("margin = 0.0", "margin = 0.01", 1)
    .replacen("[task]", "[solver]\ntolerance = 1e-7\n[task]", 1);
    let file = Scenario::from_toml_str(&edited, None).unwrap();
    let mut from_file = file.task.as_ref().unwrap().plan_task(&file.solver);
    from_file.fastest.enabled = false;
    assert_eq!(t, from_file);
    // Errors name the file's keys.
    for (options, key, why) in [
        ("cels = [1, 1, 1]", "task.cels", "unknown field `cels`"),
        ("margin = \"big\"", "task.margin", "invalid type"),
        ("margin = -1.0", "task.margin", ">= 0"),
        (
            "weights = { d = 1.0 }",
            "task.weights.d",
            "unknown field `d`",
        ),
        ("threads = -1", "solver.threads", ">= 0"),
        ("fastest = 1", "fastest", "invalid type"),
        ("r_min = 0.05", "task.r_min", "r_min/2"),
    ] {
        let e = s.plan_task_with(table(options)).unwrap_err().to_string();
        assert!(e.starts_with(&format!("{key}:")), "{options}: {e}");
        assert!(e.contains(why), "{options}: {e}");
    }
    // DH rows as values: `rows[i].key` for the file's `robot.joint[i].key`.
    let rows: Value = table("rows = [{ a = 0.5, mass = 1.0 }, { a = 0.4, mass = -1.0 }]")
        .remove("rows")
        .unwrap();
    let e = adjconf::scenario::values::dh_rows("rows", rows).unwrap_err();
    assert!(e.to_string().starts_with("rows[1].mass:"), "{e}");
}
