//! URDF collision meshes: the loaders on tiny files of each format, scale
//! and placement, `package://` resolution, missing files, the hull
//! clearance against coal's, bounding capsules, and a forearm that
//! penetrates an obstacle.

use crate::common::{check_clearance_gradient, fixture, repo_root, vec_of};
use adjconf::algorithm::{forward_kinematics, Data};
use adjconf::collision::{clearance, in_collision, Clearances, Obstacle, Scene};
use adjconf::model::{MeshCollision, Model, Pose, UrdfOptions};
use adjconf::Error;
use nalgebra::Vector3;
use std::path::PathBuf;

type V = Vector3<f64>;

fn data_dir() -> PathBuf {
    repo_root().join("tests/data/urdf")
}

/// A robot of one fixed link carrying one mesh collision element.
fn one_mesh_urdf(filename: &str, xyz: [f64; 3], rpy: [f64; 3], scale: Option<&str>) -> String {
    let scale = scale.map_or(String::new(), |s| format!(" scale=\"{s}\""));
    format!(
        r#"<robot name="probe"><link name="probe">
             <collision><origin xyz="{} {} {}" rpy="{} {} {}"/>
               <geometry><mesh filename="{filename}"{scale}/></geometry></collision>
           </link></robot>"#,
        xyz[0], xyz[1], xyz[2], rpy[0], rpy[1], rpy[2]
    )
}

fn in_data_dir() -> UrdfOptions {
    UrdfOptions {
        urdf_dir: Some(data_dir()),
        ..Default::default()
    }
}

/// The corners of the box [0, 0.1] × [0, 0.2] × [0, 0.3] every test mesh holds.
fn box_corners() -> Vec<V> {
    let mut c = Vec::new();
    for x in [0.0, 0.1] {
        for y in [0.0, 0.2] {
            for z in [0.0, 0.3] {
                c.push(V::new(x, y, z));
            }
        }
    }
    c
}

fn assert_same_points(what: &str, got: &[V], want: &[V], tol: f64) {
    assert_eq!(got.len(), want.len(), "{what}: {got:?}");
    for w in want {
        let nearest = got
            .iter()
            .map(|g| (g - w).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(nearest < tol, "{what}: no vertex near {w:?} in {got:?}");
    }
}

#[test]
fn every_mesh_format_loads_the_same_box() {
    for file in ["box_ascii.stl", "box_binary.stl", "box.obj", "box.dae"] {
        let urdf = one_mesh_urdf(file, [0.0; 3], [0.0; 3], None);
        let model = Model::from_urdf_str(&urdf, &in_data_dir()).unwrap();
        assert_eq!(model.meshes.len(), 1, "{file}");
        // f32 files: the vertices are exact to single precision.
        assert_same_points(file, &model.meshes[0].vertices, &box_corners(), 1e-7);
        assert_eq!(model.meshes[0].name, "probe#0");
    }
}

#[test]
fn mesh_scale_and_origin_are_applied() {
    let (xyz, rpy) = ([0.5, -0.2, 1.0], [0.3, -0.4, 1.2]);
    let urdf = one_mesh_urdf("box_binary.stl", xyz, rpy, Some("2 1 0.5"));
    let model = Model::from_urdf_str(&urdf, &in_data_dir()).unwrap();
    let pose = Pose::from_xyz_rpy(xyz, rpy);
    let want: Vec<V> = box_corners()
        .iter()
        .map(|c| pose.transform_point(&c.component_mul(&V::new(2.0, 1.0, 0.5))))
        .collect();
    assert_same_points("scaled", &model.meshes[0].vertices, &want, 1e-7);
}

#[test]
fn package_paths_resolve_through_package_dirs() {
    let urdf_path = data_dir().join("pkgroot/mypkg/urdf/robot.urdf");
    // Default: the folders above the URDF (pkgroot holds `mypkg`); the
    // second element is a path relative to the URDF's folder.
    let model = Model::from_urdf_file(&urdf_path, &UrdfOptions::default()).unwrap();
    assert_eq!(model.meshes.len(), 2);
    let scaled: Vec<V> = box_corners()
        .iter()
        .map(|c| c.component_mul(&V::new(2.0, 1.0, 0.5)) + V::new(0.5, 0.0, 0.0))
        .collect();
    assert_same_points("package://", &model.meshes[0].vertices, &scaled, 1e-7);
    let lifted: Vec<V> = box_corners()
        .iter()
        .map(|c| c + V::new(0.0, 0.0, 1.0))
        .collect();
    assert_same_points("relative", &model.meshes[1].vertices, &lifted, 1e-7);
    // Explicit package_dirs, from a string (relative paths against urdf_dir).
    let text = std::fs::read_to_string(&urdf_path).unwrap();
    let options = UrdfOptions {
        package_dirs: vec![PathBuf::from("/nonexistent"), data_dir().join("pkgroot")],
        urdf_dir: urdf_path.parent().map(PathBuf::from),
        ..Default::default()
    };
    assert_eq!(
        Model::from_urdf_str(&text, &options).unwrap().meshes.len(),
        2
    );
    // A package that is nowhere: the error names the link, the file, the reason.
    let options = UrdfOptions {
        package_dirs: vec![data_dir()],
        urdf_dir: urdf_path.parent().map(PathBuf::from),
        ..Default::default()
    };
    let msg = Model::from_urdf_str(&text, &options)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("link 'arm'"), "{msg}");
    assert!(msg.contains("package://mypkg/meshes/box.stl"), "{msg}");
    assert!(msg.contains("not found"), "{msg}");
}

#[test]
fn a_missing_mesh_is_an_error_unless_ignored_then_a_warning() {
    let urdf = one_mesh_urdf("no_such_file.stl", [0.0; 3], [0.0; 3], None);
    let e = Model::from_urdf_str(&urdf, &in_data_dir()).unwrap_err();
    assert!(matches!(e, Error::Model { .. }), "{e:?}");
    let msg = e.to_string();
    for part in ["link 'probe'", "no_such_file.stl", "file not found"] {
        assert!(msg.contains(part), "{msg}");
    }
    let options = UrdfOptions {
        ignore_missing_meshes: true,
        ..in_data_dir()
    };
    let model = Model::from_urdf_str(&urdf, &options).unwrap();
    assert!(model.meshes.is_empty());
    assert_eq!(model.warnings.len(), 1);
    assert!(
        model.warnings[0].contains("no_such_file.stl"),
        "{:?}",
        model.warnings
    );
    // An unreadable file (not a mesh) is an error too, with the parser's reason.
    let urdf = one_mesh_urdf("../README.md", [0.0; 3], [0.0; 3], None);
    let msg = Model::from_urdf_str(&urdf, &in_data_dir())
        .unwrap_err()
        .to_string();
    assert!(msg.contains("README.md"), "{msg}");
}

#[test]
fn ur5_and_panda_have_one_part_per_collision_element() {
    let ur5 = Model::ur5();
    let scene = Scene::new(&ur5, &[]).unwrap();
    let names: Vec<&str> = scene.parts().iter().map(|p| p.name.as_str()).collect();
    for link in [
        "base_link",
        "shoulder_link",
        "upper_arm_link",
        "forearm_link",
        "wrist_1_link",
        "wrist_2_link",
        "wrist_3_link",
    ] {
        assert!(names.contains(&format!("{link}#0").as_str()), "{names:?}");
    }
    assert_eq!(ur5.meshes.len(), 7);
    let panda = Model::panda();
    assert_eq!(panda.meshes.len(), 9); // link0..link7 and the hand
    assert_eq!(panda.boxes.len(), 8); // four boxes per finger
    assert!(ur5.warnings.is_empty() && panda.warnings.is_empty());
}

/// Signed distance of the hull of each shipped mesh, placed at a pose,
/// against spheres and boxes, against coal's GJK/EPA on the same hull
/// (tests/data/hull_clearance.json, scripts/make_hull_testdata.py).
#[test]
fn hull_clearance_matches_coal() {
    let robots = repo_root().join("crates/adjconf-core/data/robots");
    let reference = fixture("hull_clearance.json");
    let cases = reference["cases"].as_array().unwrap();
    assert!(cases.len() >= 100);
    let mut worst: f64 = 0.0;
    for (i, case) in cases.iter().enumerate() {
        let mesh = robots.join(case["mesh"].as_str().unwrap());
        let xyz = vec_of(&case["xyz"]);
        let rpy = vec_of(&case["rpy"]);
        let urdf = one_mesh_urdf(
            mesh.to_str().unwrap(),
            [xyz[0], xyz[1], xyz[2]],
            [rpy[0], rpy[1], rpy[2]],
            None,
        );
        let model = Model::from_urdf_str(&urdf, &UrdfOptions::default()).unwrap();
        let o = &case["obstacle"];
        let v3 = |k: &str| {
            let v = vec_of(&o[k]);
            V::new(v[0], v[1], v[2])
        };
        let obstacle = match o["kind"].as_str().unwrap() {
            "sphere" => Obstacle::Sphere {
                center: v3("center"),
                radius: o["radius"].as_f64().unwrap(),
            },
            _ => Obstacle::Box {
                center: v3("center"),
                half_extents: v3("half_extents"),
                rpy: v3("rpy").into(),
            },
        };
        let scene = Scene::new(&model, &[obstacle]).unwrap();
        let mut data = Data::new(&model);
        let mut out = Clearances::new(&scene);
        clearance(&model, &mut data, &scene, &[], &mut out).unwrap();
        let c = out.pairs[0];
        let want = case["distance"].as_f64().unwrap();
        let err = (c.distance - want).abs();
        worst = worst.max(err);
        assert!(
            err < 1e-6,
            "case {i} ({}, {}): adjconf {} vs coal {want}",
            case["mesh"],
            o["kind"],
            c.distance
        );
        let along = c.witness_obstacle - c.witness_robot;
        assert!(
            (along - c.normal * c.distance).norm() < 1e-8,
            "case {i}: {c:?}"
        );
    }
    eprintln!("hull clearance vs coal: worst difference {worst:.3e} m");
}

/// The gradient of a hull pair is the derivative of its distance (central
/// differences, where the closest points are unique).
#[test]
fn hull_clearance_gradient_matches_finite_differences() {
    let model = Model::ur5();
    let obstacles = [
        Obstacle::Sphere {
            center: V::new(0.3, 0.3, 0.5),
            radius: 0.05,
        },
        Obstacle::Box {
            center: V::new(-0.3, 0.2, 0.3),
            half_extents: V::new(0.05, 0.1, 0.08),
            rpy: [0.2, 0.1, -0.3],
        },
    ];
    let scene = Scene::new(&model, &obstacles).unwrap();
    let q = [0.3, -1.2, 1.4, -0.5, 0.8, 0.2];
    let checked = check_clearance_gradient(&model, &scene, &q, 0..scene.pair_count(), |_, _, _| {});
    assert!(checked > 50);
}

/// A sphere placed on the forearm between the elbow and the wrist: the
/// forearm's mesh (not the tool) penetrates it.
#[test]
fn forearm_mesh_penetrating_a_sphere_is_a_collision() {
    let model = Model::ur5();
    let q = [0.4, -1.0, 1.2, -0.6, 1.0, 0.0];
    let mut data = Data::new(&model);
    forward_kinematics(&model, &mut data, &q).unwrap();
    let pose_of = |link: &str| {
        let f = model.frame(link).unwrap();
        data.body_poses[f.body].compose(&f.placement).translation
    };
    // The forearm link frame sits at the elbow; wrist_1 at the wrist.
    let middle = 0.5 * (pose_of("forearm_link") + pose_of("wrist_1_link"));
    let sphere = Obstacle::Sphere {
        center: middle,
        radius: 0.03,
    };
    let free = Scene::new(&model, &[]).unwrap();
    assert!(!in_collision(&model, &mut data, &free, &q).unwrap());
    let scene = Scene::new(&model, &[sphere]).unwrap();
    assert!(in_collision(&model, &mut data, &scene, &q).unwrap());
    let mut out = Clearances::new(&scene);
    clearance(&model, &mut data, &scene, &q, &mut out).unwrap();
    let worst = out.min().unwrap();
    assert_eq!(scene.parts()[worst.part].name, "forearm_link#0");
    assert!(worst.distance < -0.03, "{worst:?}");
    // The tool is far from it.
    let tool = scene
        .parts()
        .iter()
        .position(|p| p.name == "wrist_3_link#0")
        .unwrap();
    assert!(out.pairs[tool].distance > 0.1);
}

/// `collision = capsules`: one capsule per mesh that holds every vertex.
#[test]
fn bounding_capsules_hold_every_mesh_vertex() {
    let robots = repo_root().join("crates/adjconf-core/data/robots");
    let hulls = Model::from_urdf_file(
        &robots.join("ur5.urdf"),
        &UrdfOptions {
            tip: Some("tool0".into()),
            ..Default::default()
        },
    )
    .unwrap();
    let capsules = Model::from_urdf_file(
        &robots.join("ur5.urdf"),
        &UrdfOptions {
            tip: Some("tool0".into()),
            collision: MeshCollision::Capsules,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(capsules.meshes.is_empty());
    for mesh in &hulls.meshes {
        let c = capsules
            .capsules
            .iter()
            .find(|c| c.name == mesh.name)
            .unwrap();
        assert_eq!(c.body, mesh.body);
        let d = c.to - c.from;
        let mut max_gap: f64 = f64::NEG_INFINITY;
        for v in &mesh.vertices {
            let t = if d.norm_squared() > 0.0 {
                ((v - c.from).dot(&d) / d.norm_squared()).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let dist = (v - (c.from + d * t)).norm();
            assert!(
                dist <= c.radius + 1e-12,
                "{}: vertex {v:?} outside",
                mesh.name
            );
            max_gap = max_gap.max(dist - c.radius);
        }
        // Tight: some vertex touches the surface.
        assert!(
            max_gap > -1e-9,
            "{}: capsule not tight ({max_gap})",
            mesh.name
        );
    }
}
