//! The URDF loader on the defects real files showed, each reproduced by a
//! small file: texture and inertia rounding, inertias fixed to the base,
//! tip ties, mimic joints, joint types off the chain, missing limits,
//! `locked` values, empty and truncated files, very large trees.

use crate::common::robot_path;
use adjconf::model::{Model, UrdfOptions};
use adjconf::Error;
use std::collections::HashMap;

const INERTIAL: &str = r#"<inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>"#;

fn link(name: &str) -> String {
    format!(r#"<link name="{name}">{INERTIAL}</link>"#)
}

fn joint(name: &str, kind: &str, parent: &str, child: &str, extra: &str) -> String {
    format!(
        r#"<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>{extra}</joint>"#
    )
}

const LIMIT: &str = r#"<limit lower="-1" upper="1" effort="5" velocity="2"/>"#;

/// base → a → b (two revolute joints) plus whatever `extra` adds.
fn robot(extra: &str) -> String {
    format!(
        "<robot name='t'>{}{}{}{}{}{extra}</robot>",
        link("base"),
        link("a"),
        link("b"),
        joint("j1", "revolute", "base", "a", LIMIT),
        joint("j2", "revolute", "a", "b", LIMIT),
    )
}

fn load(text: &str, tip: Option<&str>) -> adjconf::Result<Model> {
    Model::from_urdf_str(
        text,
        &UrdfOptions {
            tip: tip.map(Into::into),
            ..Default::default()
        },
    )
}

fn err(text: &str, tip: Option<&str>) -> String {
    load(text, tip).unwrap_err().to_string()
}

#[test]
fn an_empty_texture_is_ignored() {
    let text = robot(r#"<material name="m"><color rgba="1 0 0 1"/><texture/></material>"#);
    assert_eq!(load(&text, Some("b")).unwrap().dof(), 2);
}

#[test]
fn inertia_rounding_of_zero_is_accepted() {
    let text = robot("").replace(
        r#"<link name="b"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>"#,
        r#"<link name="b"><inertial><mass value="1"/><inertia ixx="0" ixy="1e-20" ixz="0" iyy="0" iyz="0" izz="1e-20"/>"#,
    );
    assert!(text.contains("1e-20"));
    assert_eq!(load(&text, Some("b")).unwrap().dof(), 2);
    // A real negative inertia is still rejected.
    let bad = text.replace(r#"izz="1e-20""#, r#"izz="-0.01""#);
    assert!(err(&bad, Some("b")).contains("link 'b'"));
}

#[test]
fn a_bad_inertia_fixed_to_the_base_is_a_warning() {
    let text = robot(&format!(
        "{}{}",
        r#"<link name="pedestal"><inertial><mass value="1"/><inertia ixx="-1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>"#,
        joint("fix", "fixed", "base", "pedestal", "")
    ));
    let model = load(&text, Some("b")).unwrap();
    assert_eq!(model.warnings.len(), 1);
    assert!(
        model.warnings[0].contains("pedestal"),
        "{:?}",
        model.warnings
    );
    // On a moving body it stays an error.
    let moving = text.replace(
        r#"<parent link="base"/><child link="pedestal"/>"#,
        r#"<parent link="b"/><child link="pedestal"/>"#,
    );
    assert!(err(&moving, Some("b")).contains("pedestal"));
}

#[test]
fn tip_ties_list_the_candidates_and_harmless_ties_are_resolved() {
    // Two branches of two moving joints each.
    let text = robot(&format!(
        "{}{}{}",
        link("c"),
        joint("j3", "revolute", "a", "c", LIMIT),
        ""
    ));
    let m = err(&text, None);
    assert!(
        m.contains("several tip links") && m.contains("b") && m.contains("c"),
        "{m}"
    );
    // Two frames fixed to the same last link (ee_link and tool0 on a UR): one chain.
    let text = robot(&format!(
        "{}{}{}{}",
        link("ee"),
        link("tool"),
        joint("f1", "fixed", "b", "ee", ""),
        joint("f2", "fixed", "b", "tool", "")
    ));
    let model = load(&text, None).unwrap();
    assert_eq!(model.dof(), 2);
    // The shipped UR5 needs no tip.
    let ur5 = Model::from_urdf_file(&robot_path("ur5.urdf"), &UrdfOptions::default()).unwrap();
    assert_eq!(ur5.dof(), 6);
}

#[test]
fn mimic_joints_are_never_silent() {
    // On the chain: an error naming both joints.
    let text = robot("");
    let on_chain = text.replacen(
        &format!(r#"<child link="b"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>{LIMIT}"#),
        &format!(r#"<child link="b"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>{LIMIT}<mimic joint="j1"/>"#),
        1,
    );
    assert_ne!(on_chain, text);
    let m = err(&on_chain, Some("b"));
    assert!(
        m.contains("j2") && m.contains("mimic") && m.contains("j1"),
        "{m}"
    );
    // Off the chain: locked at multiplier · value + offset of the joint it follows.
    let fingers = robot(&format!(
        "{}{}{}{}",
        link("f1"),
        link("f2"),
        joint(
            "g1",
            "prismatic",
            "b",
            "f1",
            r#"<limit lower="0" upper="0.04" effort="5" velocity="1"/>"#
        ),
        joint(
            "g2",
            "prismatic",
            "b",
            "f2",
            r#"<limit lower="-0.1" upper="0.1" effort="5" velocity="1"/><mimic joint="g1" multiplier="-2" offset="0.01"/>"#
        ),
    ));
    let options = UrdfOptions {
        tip: Some("b".into()),
        locked: HashMap::from([("g1".to_string(), 0.03)]),
        ..Default::default()
    };
    let model = Model::from_urdf_str(&fingers, &options).unwrap();
    let z = |name: &str| model.frame(name).unwrap().placement.translation.z;
    assert!((z("f1") - (0.1 + 0.03)).abs() < 1e-12);
    assert!((z("f2") - (0.1 + (-2.0 * 0.03 + 0.01))).abs() < 1e-12);
    // A mimic joint cannot be given its own value.
    let options = UrdfOptions {
        tip: Some("b".into()),
        locked: HashMap::from([("g2".to_string(), 0.0)]),
        ..Default::default()
    };
    let m = Model::from_urdf_str(&fingers, &options)
        .unwrap_err()
        .to_string();
    assert!(m.contains("g2") && m.contains("mimics"), "{m}");
}

/// A mimic of a joint the file does not define (example-robot-data's
/// `alex_psyonic_hands.urdf`, which Pinocchio loads): the joint loads as an
/// ordinary one, locked at 0, and a warning names both joints.
#[test]
fn a_mimic_of_an_undefined_joint_is_a_warning() {
    let fingers = robot(&format!(
        "{}{}",
        link("f1"),
        joint(
            "g1",
            "prismatic",
            "b",
            "f1",
            r#"<limit lower="-0.1" upper="0.1" effort="5" velocity="1"/><mimic joint="nowhere" multiplier="2" offset="0.01"/>"#
        ),
    ));
    let model = load(&fingers, Some("b")).unwrap();
    assert!((model.frame("f1").unwrap().placement.translation.z - 0.1).abs() < 1e-12);
    let w = model.warnings.join("\n");
    assert!(w.contains("g1") && w.contains("nowhere"), "{w}");
}

#[test]
fn planar_floating_spherical_joints_off_the_chain_are_locked() {
    for kind in ["planar", "floating", "spherical"] {
        let text = robot(&format!(
            "{}{}",
            link("free"),
            joint("odd", kind, "a", "free", "")
        ));
        let model = load(&text, Some("b")).unwrap();
        assert_eq!(model.dof(), 2, "{kind}");
        assert!(model.frame("free").is_ok());
        // On the chain it is an error naming the joint.
        let m = err(&text, Some("free"));
        assert!(
            m.contains("odd") && m.contains("not supported"),
            "{kind}: {m}"
        );
    }
}

#[test]
fn a_revolute_joint_without_limit_is_rejected_by_name() {
    let text = robot("").replacen(LIMIT, "", 1);
    let m = err(&text, Some("b"));
    assert!(m.contains("'j1'") && m.contains("<limit>"), "{m}");
    // A continuous joint needs none.
    let text = text.replacen(
        r#"name="j1" type="revolute""#,
        r#"name="j1" type="continuous""#,
        1,
    );
    assert_eq!(load(&text, Some("b")).unwrap().dof(), 2);
}

#[test]
fn locked_values_are_checked() {
    let text = robot(&format!(
        "{}{}{}{}",
        link("f"),
        link("g"),
        joint("side", "revolute", "a", "f", LIMIT),
        joint("weld", "fixed", "b", "g", "")
    ));
    let with = |name: &str, v: f64| {
        Model::from_urdf_str(
            &text,
            &UrdfOptions {
                tip: Some("b".into()),
                locked: HashMap::from([(name.to_string(), v)]),
                ..Default::default()
            },
        )
    };
    assert!(with("side", 0.5).is_ok());
    let m = with("weld", 0.1).unwrap_err().to_string();
    assert!(m.contains("weld") && m.contains("Fixed"), "{m}");
    let m = with("side", 2.0).unwrap_err().to_string();
    assert!(m.contains("outside") && m.contains("[-1, 1]"), "{m}");
    let e = with("nope", 0.0).unwrap_err();
    assert!(matches!(e, Error::UnknownName { .. }));
    assert!(e.to_string().contains("side"), "{e}");
}

#[test]
fn empty_and_truncated_files_say_what_is_wrong() {
    let m = err("<robot name='empty'></robot>", None);
    assert!(m.contains("no <link>"), "{m}");
    let e = load("<robot name='x'>\n  <link name='a'>", None).unwrap_err();
    assert!(matches!(e, Error::Parse { .. }), "{e}");
    let m = e.to_string();
    assert!(m.contains("truncated") && m.contains("line 2"), "{m}");
    // Other XML errors carry their position (line:column).
    let m = err("<robot name='x'>\n<link name='a'></robot>", None);
    assert!(m.contains("invalid XML") && m.contains("2:"), "{m}");
}

#[test]
fn ten_thousand_links_off_the_chain_do_not_overflow_the_stack() {
    let n = 10_000;
    let mut extra = String::new();
    // A fixed chain 10,000 links deep hanging from link a.
    let mut parent = "a".to_string();
    for i in 0..n {
        let name = format!("x{i}");
        extra.push_str(&format!(r#"<link name="{name}"/>"#));
        extra.push_str(&joint(&format!("xj{i}"), "fixed", &parent, &name, ""));
        parent = name;
    }
    let text = robot(&extra);
    // Run on a small stack: a recursive walk would need far more.
    let handle = std::thread::Builder::new()
        .stack_size(256 * 1024)
        .spawn(move || load(&text, Some("b")).map(|m| m.frames.len()))
        .unwrap();
    assert_eq!(handle.join().unwrap().unwrap(), n + 3);
}
