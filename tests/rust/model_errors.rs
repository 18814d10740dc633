//! Bad input to the model and the algorithms gives an error that names the
//! field, never a panic or a NaN (SPEC §6).

use crate::common::robot_path;
use adjconf::algorithm::{center_of_mass, mass_matrix, point_jacobian, rnea, Data};
use adjconf::model::{DhConvention, DhRow, Inertia, Model, Planar2rParams, UrdfOptions};
use adjconf::Error;
use nalgebra::{DMatrix, Matrix3, Matrix3xX, Vector3};

fn message(e: Error) -> String {
    e.to_string()
}

fn ur5_text() -> String {
    std::fs::read_to_string(robot_path("ur5.urdf")).unwrap()
}

/// The UR5's meshes resolve from the folder of the shipped file.
fn with_tip(tip: &str) -> UrdfOptions {
    UrdfOptions {
        tip: Some(tip.into()),
        urdf_dir: robot_path("ur5.urdf").parent().map(Into::into),
        ..Default::default()
    }
}

#[test]
fn malformed_urdf_is_a_parse_error() {
    let e = Model::from_urdf_str("<robot name='x'><link name='a'>", &UrdfOptions::default())
        .unwrap_err();
    assert!(matches!(e, Error::Parse { .. }), "{e}");
}

#[test]
fn missing_tip_link_is_named() {
    let e = Model::from_urdf_str(&ur5_text(), &with_tip("no_such_link")).unwrap_err();
    let m = message(e);
    assert!(m.contains("tip link") && m.contains("no_such_link"), "{m}");
}

#[test]
fn tip_not_below_base_has_no_chain() {
    let options = UrdfOptions {
        base: Some("forearm_link".into()),
        tip: Some("shoulder_link".into()),
        ..Default::default()
    };
    let m = message(Model::from_urdf_str(&ur5_text(), &options).unwrap_err());
    assert!(m.contains("no chain"), "{m}");
}

#[test]
fn negative_urdf_mass_is_rejected() {
    let text = ur5_text().replacen("<mass value=\"3.7\"/>", "<mass value=\"-3.7\"/>", 1);
    assert_ne!(text, ur5_text(), "fixture changed: mass 3.7 not found");
    let m = message(Model::from_urdf_str(&text, &with_tip("tool0")).unwrap_err());
    assert!(m.contains("mass") && m.contains("shoulder_link"), "{m}");
}

#[test]
fn unsupported_joint_type_is_rejected() {
    let text = ur5_text().replacen("type=\"revolute\"", "type=\"floating\"", 1);
    let m = message(Model::from_urdf_str(&text, &with_tip("tool0")).unwrap_err());
    assert!(m.contains("not supported"), "{m}");
}

#[test]
fn locking_an_unknown_joint_is_rejected() {
    let mut options = with_tip("tool0");
    options.locked.insert("nope".into(), 0.1);
    let m = message(Model::from_urdf_str(&ur5_text(), &options).unwrap_err());
    assert!(m.contains("nope"), "{m}");
}

fn row_with(inertia: Inertia) -> DhRow {
    DhRow {
        a: 0.5,
        inertia,
        ..DhRow::default()
    }
}

#[test]
fn negative_dh_mass_is_rejected() {
    let row = row_with(Inertia {
        mass: -1.0,
        ..Inertia::ZERO
    });
    let m = message(Model::from_dh("r", DhConvention::Standard, &[row]).unwrap_err());
    assert!(m.contains("link 1") && m.contains("mass"), "{m}");
}

#[test]
fn non_psd_and_asymmetric_inertias_are_rejected() {
    let not_psd = row_with(Inertia {
        mass: 1.0,
        com: Vector3::zeros(),
        rotational: Matrix3::from_diagonal(&Vector3::new(1.0, -0.5, 1.0)),
    });
    let m = message(Model::from_dh("r", DhConvention::Standard, &[not_psd]).unwrap_err());
    assert!(m.contains("positive semi-definite"), "{m}");
    let mut asym = Matrix3::identity();
    asym[(0, 1)] = 0.3;
    let asymmetric = row_with(Inertia {
        mass: 1.0,
        com: Vector3::zeros(),
        rotational: asym,
    });
    let m = message(Model::from_dh("r", DhConvention::Standard, &[asymmetric]).unwrap_err());
    assert!(m.contains("symmetric"), "{m}");
}

#[test]
fn nan_dh_parameter_is_rejected() {
    let row = DhRow {
        a: f64::NAN,
        ..DhRow::default()
    };
    assert!(matches!(
        Model::from_dh("r", DhConvention::Modified, &[row]).unwrap_err(),
        Error::NonFinite { .. }
    ));
}

#[test]
fn bad_planar_parameters_are_named() {
    let bad = Planar2rParams {
        lengths: [4.0, -1.0],
        ..Default::default()
    };
    let m = message(Model::planar2r(&bad).unwrap_err());
    assert!(m.contains("planar2r.lengths[1]"), "{m}");
}

#[test]
fn wrong_lengths_and_nan_states_are_errors() {
    let model = Model::puma560();
    let mut data = Data::new(&model);
    let mut tau = [0.0; 6];
    let ok = [0.1; 6];
    let e = rnea(&model, &mut data, &[0.0; 5], &ok, &ok, &mut tau).unwrap_err();
    assert_eq!(
        e,
        Error::SizeMismatch {
            what: "q".into(),
            expected: 6,
            got: 5
        }
    );
    let mut qd = ok;
    qd[2] = f64::NAN;
    let m = message(rnea(&model, &mut data, &ok, &qd, &ok, &mut tau).unwrap_err());
    assert!(m.contains("qd[2]"), "{m}");
    let mut small = DMatrix::zeros(5, 6);
    assert!(mass_matrix(&model, &mut data, &ok, &mut small).is_err());
    let mut jac = Matrix3xX::zeros(6);
    let m = message(point_jacobian(&model, &data, 9, &Vector3::zeros(), &mut jac).unwrap_err());
    assert!(m.contains("link 9"), "{m}");
    let other = Model::planar2r(&Planar2rParams::default()).unwrap();
    let mut wrong_data = Data::new(&other);
    assert!(center_of_mass(&model, &mut wrong_data, &ok).is_err());
}
