//! Kinematics and dynamics against the reference vectors of Pinocchio and
//! the Robotics Toolbox (`tests/data/*_rigid_body.json`), to 1e-9 absolute.

use crate::common::{assert_close, fixture, panda, rows_of, ur5, vec_of};
use adjconf::algorithm::{
    center_of_mass, com_jacobian, forward_kinematics, frame_jacobian, gravity_torque, mass_matrix,
    point_jacobian, rnea, Data,
};
use adjconf::model::Model;
use nalgebra::{DMatrix, Matrix3xX, Matrix6xX, Vector3};

const TOL: f64 = 1e-9;

/// Checks the fields every reference file has: tau, gravity, M, COM and its Jacobian.
fn check_dynamics(model: &Model, case: &serde_json::Value, label: &str) {
    let n = model.dof();
    let mut data = Data::new(model);
    let q = vec_of(&case["q"]);
    let qd = vec_of(&case["qd"]);
    let qdd = vec_of(&case["qdd"]);
    let mut tau = vec![0.0; n];
    rnea(model, &mut data, &q, &qd, &qdd, &mut tau).unwrap();
    assert_close(&format!("{label} tau"), &tau, &vec_of(&case["tau"]), TOL);
    gravity_torque(model, &mut data, &q, &mut tau).unwrap();
    assert_close(
        &format!("{label} gravity"),
        &tau,
        &vec_of(&case["gravity_torque"]),
        TOL,
    );
    let mut m = DMatrix::zeros(n, n);
    mass_matrix(model, &mut data, &q, &mut m).unwrap();
    for (i, row) in rows_of(&case["mass_matrix"]).iter().enumerate() {
        let ours: Vec<f64> = (0..n).map(|j| m[(i, j)]).collect();
        assert_close(&format!("{label} M row {i}"), &ours, row, TOL);
    }
    let c = center_of_mass(model, &mut data, &q).unwrap();
    assert_close(
        &format!("{label} com"),
        c.as_slice(),
        &vec_of(&case["com"]),
        TOL,
    );
    let mut jc = Matrix3xX::zeros(n);
    com_jacobian(model, &mut data, &q, &mut jc).unwrap();
    for (i, row) in rows_of(&case["com_jacobian"]).iter().enumerate() {
        let ours: Vec<f64> = (0..n).map(|j| jc[(i, j)]).collect();
        assert_close(&format!("{label} com_jacobian row {i}"), &ours, row, TOL);
    }
}

#[test]
fn puma560_matches_toolbox_and_pinocchio() {
    let file = fixture("puma560_rigid_body.json");
    let model = Model::puma560();
    let mut data = Data::new(&model);
    for (k, case) in file["cases"].as_array().unwrap().iter().enumerate() {
        let label = format!("puma case {k}");
        check_dynamics(&model, case, &label);
        let q = vec_of(&case["q"]);
        forward_kinematics(&model, &mut data, &q).unwrap();
        for (i, origin) in rows_of(&case["frame_origins"]).iter().enumerate() {
            let p = data.body_poses[i].translation;
            assert_close(&format!("{label} frame {i}"), p.as_slice(), origin, TOL);
        }
        let mut jw = Matrix3xX::zeros(6);
        let wrist = model.point("wrist").unwrap();
        let p = data.body_poses[wrist.body].transform_point(&wrist.at);
        point_jacobian(&model, &data, wrist.body, &p, &mut jw).unwrap();
        for (i, row) in rows_of(&case["wrist_jacobian"]).iter().enumerate() {
            let ours: Vec<f64> = (0..6).map(|j| jw[(i, j)]).collect();
            assert_close(&format!("{label} wrist jacobian row {i}"), &ours, row, TOL);
        }
    }
}

fn check_urdf_robot(model: &Model, file: &serde_json::Value) {
    let n = model.dof();
    let names: Vec<&str> = file["joint_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    let ours: Vec<&str> = model.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(ours, names);
    assert!((model.moving_mass() - file["moving_mass"].as_f64().unwrap()).abs() < 1e-9);
    let total: f64 = model.bodies.iter().map(|b| b.inertia.mass).sum();
    assert!((total - file["total_mass"].as_f64().unwrap()).abs() < 1e-9);
    let frame_names: Vec<&str> = file["frame_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    let tool = model.frame(file["tool_frame"].as_str().unwrap()).unwrap();
    let mut data = Data::new(model);
    for (k, case) in file["cases"].as_array().unwrap().iter().enumerate() {
        let label = format!("{} case {k}", model.name);
        check_dynamics(model, case, &label);
        let q = vec_of(&case["q"]);
        forward_kinematics(model, &mut data, &q).unwrap();
        for (name, origin) in frame_names.iter().zip(rows_of(&case["frame_origins"])) {
            let f = model.frame(name).unwrap();
            let p = data.body_poses[f.body].transform_point(&f.placement.translation);
            assert_close(&format!("{label} frame {name}"), p.as_slice(), &origin, TOL);
        }
        let mut jt = Matrix6xX::zeros(n);
        let p: Vector3<f64> =
            data.body_poses[tool.body].transform_point(&tool.placement.translation);
        frame_jacobian(model, &data, tool.body, &p, &mut jt).unwrap();
        for (i, row) in rows_of(&case["tool_jacobian"]).iter().enumerate() {
            let ours: Vec<f64> = (0..n).map(|j| jt[(i, j)]).collect();
            assert_close(&format!("{label} tool jacobian row {i}"), &ours, row, TOL);
        }
    }
}

#[test]
fn ur5_urdf_matches_pinocchio() {
    check_urdf_robot(&ur5(), &fixture("ur5_rigid_body.json"));
}

#[test]
fn panda_urdf_with_locked_fingers_matches_pinocchio() {
    check_urdf_robot(&panda(), &fixture("panda_rigid_body.json"));
}

#[test]
fn shipped_urdf_presets_equal_the_files() {
    // The presets read their meshes from the crate and their SRDF: the same
    // model as the files, up to where the meshes came from.
    let same = |mut preset: Model, mut file: Model, srdf: &str| {
        let text = std::fs::read_to_string(crate::common::robot_path(srdf)).unwrap();
        let sc = preset.self_collision.take().unwrap();
        assert_eq!(
            sc.disabled.len(),
            text.matches("<disable_collisions").count()
        );
        file.self_collision = None;
        for m in preset.meshes.iter_mut().chain(file.meshes.iter_mut()) {
            m.source.clear();
        }
        assert_eq!(preset, file);
    };
    same(Model::ur5(), ur5(), "ur5.srdf");
    same(Model::panda(), panda(), "panda.srdf");
}
