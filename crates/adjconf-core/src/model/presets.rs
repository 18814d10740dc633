//! Built-in robots: the PUMA 560 (seed 001) and the planar 2R arm (seed 000).

use super::{DhConvention, DhRow, Inertia, JointKind, LinkCapsule, Model, NamedPoint};
use crate::error::{check_finite, Error, Result};
use nalgebra::{Matrix3, Vector3};
use serde::Deserialize;

/// The PUMA 560 parameters (standard DH, rigid body), exported from the
/// Robotics Toolbox for Python; see `data/robots/README.md`.
const PUMA560_JSON: &str = include_str!("../../data/robots/puma560.json");

/// The UR5 URDF (example-robot-data 6.0.0), shipped with the crate.
pub const UR5_URDF: &str = include_str!("../../data/robots/ur5.urdf");

/// The Franka Emika Panda URDF (example-robot-data 6.0.0), shipped with the crate.
pub const PANDA_URDF: &str = include_str!("../../data/robots/panda.urdf");

/// The UR5 SRDF (example-robot-data 6.0.0): the link pairs its
/// self-collision check skips.
pub const UR5_SRDF: &str = include_str!("../../data/robots/ur5.srdf");

/// The Panda SRDF (example-robot-data 6.0.0).
pub const PANDA_SRDF: &str = include_str!("../../data/robots/panda.srdf");

macro_rules! shipped_meshes {
    ($($path:literal),* $(,)?) => {
        &[$((
            concat!("package://example-robot-data/robots/", $path),
            include_bytes!(concat!("../../data/robots/example-robot-data/robots/", $path)),
        )),*]
    };
}

/// The collision meshes of the shipped URDFs, by their `package://` URI.
const SHIPPED_MESHES: &[(&str, &[u8])] = shipped_meshes!(
    "ur_description/meshes/ur5/collision/base.stl",
    "ur_description/meshes/ur5/collision/shoulder.stl",
    "ur_description/meshes/ur5/collision/upperarm.stl",
    "ur_description/meshes/ur5/collision/forearm.stl",
    "ur_description/meshes/ur5/collision/wrist1.stl",
    "ur_description/meshes/ur5/collision/wrist2.stl",
    "ur_description/meshes/ur5/collision/wrist3.stl",
    "panda_description/meshes/collision/link0.stl",
    "panda_description/meshes/collision/link1.stl",
    "panda_description/meshes/collision/link2.stl",
    "panda_description/meshes/collision/link3.stl",
    "panda_description/meshes/collision/link4.stl",
    "panda_description/meshes/collision/link5.stl",
    "panda_description/meshes/collision/link6.stl",
    "panda_description/meshes/collision/link7.stl",
    "panda_description/meshes/collision/hand.stl",
);

/// PUMA 560 actuator torque limits (N·m), the values used by the seed's
/// experiments and the scenario format's default.
pub const PUMA560_TAU_MAX: [f64; 6] = [97.6, 186.4, 89.4, 24.2, 20.1, 21.3];

#[derive(Deserialize)]
struct PumaFile {
    links: Vec<PumaLink>,
}

#[derive(Deserialize)]
struct PumaLink {
    a: f64,
    d: f64,
    alpha: f64,
    theta_offset: f64,
    qlim: [f64; 2],
    m: f64,
    r: [f64; 3],
    #[serde(rename = "I")]
    inertia: [[f64; 3]; 3],
}

/// Parameters of the planar 2R preset (SPEC §5).
#[derive(Debug, Clone, PartialEq)]
pub struct Planar2rParams {
    /// Link lengths `l1, l2` (m).
    pub lengths: [f64; 2],
    /// Link masses `m1, m2` (kg).
    pub masses: [f64; 2],
    /// Distances `lc1, lc2` of each link's centre of mass from its joint (m).
    pub com: [f64; 2],
    /// Link inertias about their centres of mass, normal to the plane
    /// (kg·m²); `None` for slender rods (`m·l²/12`).
    pub inertias: Option<[f64; 2]>,
    /// Link radius for collision (m); 0 for segments.
    pub link_radius: f64,
}

impl Planar2rParams {
    /// Checks every field; errors name it with `prefix` (`"planar2r."`
    /// for the preset, `"params."` for the CM space): values must be finite,
    /// lengths positive, masses and inertias non-negative with a positive
    /// total mass, the link radius non-negative, and the rod inertias
    /// `m·l²` representable.
    pub(crate) fn validate(&self, prefix: &str) -> Result<()> {
        check_finite(&format!("{prefix}lengths"), &self.lengths)?;
        check_finite(&format!("{prefix}masses"), &self.masses)?;
        check_finite(&format!("{prefix}com"), &self.com)?;
        for i in 0..2 {
            if self.lengths[i] <= 0.0 {
                return Err(Error::invalid(
                    format!("{prefix}lengths[{i}]"),
                    format!("must be > 0, got {}", self.lengths[i]),
                ));
            }
            if self.masses[i] < 0.0 {
                return Err(Error::invalid(
                    format!("{prefix}masses[{i}]"),
                    format!("must be >= 0, got {}", self.masses[i]),
                ));
            }
        }
        if let Some(inertias) = &self.inertias {
            check_finite(&format!("{prefix}inertias"), inertias)?;
            if let Some(i) = inertias.iter().position(|v| *v < 0.0) {
                return Err(Error::invalid(
                    format!("{prefix}inertias[{i}]"),
                    format!("must be >= 0, got {}", inertias[i]),
                ));
            }
        }
        if !(self.link_radius.is_finite() && self.link_radius >= 0.0) {
            return Err(Error::invalid(
                format!("{prefix}link_radius"),
                format!("must be finite and >= 0, got {}", self.link_radius),
            ));
        }
        for i in 0..2 {
            // The rod inertia m·l²/12 must stay a finite number.
            let rod = self.masses[i] * self.lengths[i] * self.lengths[i];
            if !rod.is_finite() {
                return Err(Error::invalid(
                    format!("{prefix}lengths[{i}]"),
                    format!(
                        "{} m with mass {} kg is too large: the link inertia overflows",
                        self.lengths[i], self.masses[i]
                    ),
                ));
            }
        }
        if self.masses[0] + self.masses[1] <= 0.0 {
            return Err(Error::invalid(
                format!("{prefix}masses"),
                "the total mass must be > 0",
            ));
        }
        Ok(())
    }
}

impl Default for Planar2rParams {
    /// The second seed's robot: `l = 4 m`, `m = 0.5 kg`, `lc = 2 m`.
    fn default() -> Self {
        Planar2rParams {
            lengths: [4.0, 4.0],
            masses: [0.5, 0.5],
            com: [2.0, 2.0],
            inertias: None,
            link_radius: 0.0,
        }
    }
}

impl Model {
    /// The PUMA 560 (rigid body only), with its named points (`elbow` =
    /// origin of DH frame 2, `wrist` = origin of frame 4, `tool` = (0, 0, 0.1)
    /// in frame 6; tracked: wrist; significant: elbow, wrist, tool) and its
    /// collision capsules (column, upper arm, elbow stub, forearm, tool).
    pub fn puma560() -> Model {
        // The embedded file is part of the crate and covered by the tests
        // against the reference vectors, so failing here is a build defect.
        Self::puma560_from_json(PUMA560_JSON).expect("embedded PUMA 560 parameters are valid")
    }

    /// The UR5 from its shipped URDF, chain `world` → `tool0`, with its
    /// collision meshes (convex hulls) and self-collision minus the pairs
    /// of its SRDF.
    pub fn ur5() -> Model {
        let options = super::UrdfOptions {
            tip: Some("tool0".into()),
            srdf: Some(UR5_SRDF.into()),
            ..Default::default()
        };
        // Shipped files, covered by the reference-vector tests.
        Model::from_urdf_text(
            UR5_URDF,
            &options,
            super::mesh::MeshFiles::Embedded(SHIPPED_MESHES),
        )
        .expect("shipped UR5 URDF is valid")
    }

    /// The Panda arm from its shipped URDF, chain `panda_link0` →
    /// `panda_hand_tcp`, fingers locked at 0 (7 joints), with its collision
    /// meshes and self-collision minus the pairs of its SRDF.
    pub fn panda() -> Model {
        let options = super::UrdfOptions {
            tip: Some("panda_hand_tcp".into()),
            srdf: Some(PANDA_SRDF.into()),
            ..Default::default()
        };
        Model::from_urdf_text(
            PANDA_URDF,
            &options,
            super::mesh::MeshFiles::Embedded(SHIPPED_MESHES),
        )
        .expect("shipped Panda URDF is valid")
    }

    fn puma560_from_json(text: &str) -> Result<Model> {
        let file: PumaFile = serde_json::from_str(text).map_err(|e| Error::Parse {
            what: "puma560.json".into(),
            reason: e.to_string(),
        })?;
        let rows: Vec<DhRow> = file
            .links
            .iter()
            .zip(PUMA560_TAU_MAX)
            .map(|(l, tau)| DhRow {
                kind: JointKind::Revolute,
                a: l.a,
                alpha: l.alpha,
                d: l.d,
                theta: 0.0,
                offset: l.theta_offset,
                limits: l.qlim,
                inertia: Inertia {
                    mass: l.m,
                    com: Vector3::from(l.r),
                    rotational: Matrix3::from_fn(|i, j| l.inertia[i][j]),
                },
                torque_limits: [-tau, tau],
            })
            .collect();
        let mut model = Model::from_dh("puma560", DhConvention::Standard, &rows)?;
        for (name, body, at) in [
            ("elbow", 2, [0.0, 0.0, 0.0]),
            ("wrist", 4, [0.0, 0.0, 0.0]),
            ("tool", 6, [0.0, 0.0, 0.1]),
        ] {
            model.set_point(NamedPoint {
                name: name.into(),
                body,
                at: Vector3::from(at),
            })?;
        }
        for (name, body, from, to, radius) in [
            ("column", 0, [0.0, 0.0, 0.0], [0.0, 0.0, 0.6718], 0.10),
            ("upper_arm", 2, [-0.4318, 0.0, 0.0], [0.0, 0.0, 0.0], 0.08),
            ("elbow_stub", 2, [0.0, 0.0, 0.0], [0.0, 0.0, 0.15005], 0.06),
            ("forearm", 3, [0.0, 0.0, 0.0], [0.0, 0.0, 0.4318], 0.06),
            ("tool", 6, [0.0, 0.0, 0.0], [0.0, 0.0, 0.1], 0.04),
        ] {
            model.add_capsule(LinkCapsule {
                name: name.into(),
                body,
                from: Vector3::from(from),
                to: Vector3::from(to),
                radius,
            })?;
        }
        model.tracked_point = Some("wrist".into());
        model.significant_points = vec!["elbow".into(), "wrist".into(), "tool".into()];
        model.validate()?;
        Ok(model)
    }

    /// The planar 2R arm moving in the horizontal plane (joint axes along z,
    /// gravity along −z, so gravity loads no joint). Named points `elbow`
    /// (origin of frame 1) and `end` (origin of frame 2); capsules `link1`,
    /// `link2` only when `link_radius > 0`. Joint limits are ±∞, torque
    /// limits ±∞.
    pub fn planar2r(params: &Planar2rParams) -> Result<Model> {
        params.validate("planar2r.")?;
        let rows: Vec<DhRow> = (0..2)
            .map(|i| {
                let (l, m, lc) = (params.lengths[i], params.masses[i], params.com[i]);
                // Standard DH frame {i} sits at the distal end of link i, x along the link.
                let mut inertia = Inertia::slender_rod_x(m, l, lc - l);
                if let Some(iz) = params.inertias {
                    inertia.rotational[(2, 2)] = iz[i];
                }
                DhRow {
                    a: l,
                    inertia,
                    ..DhRow::default()
                }
            })
            .collect();
        let mut model = Model::from_dh("planar2r", DhConvention::Standard, &rows)?;
        for (name, body) in [("elbow", 1), ("end", 2)] {
            model.set_point(NamedPoint {
                name: name.into(),
                body,
                at: Vector3::zeros(),
            })?;
        }
        if params.link_radius > 0.0 {
            for i in 0..2 {
                model.add_capsule(LinkCapsule {
                    name: format!("link{}", i + 1),
                    body: i + 1,
                    from: Vector3::new(-params.lengths[i], 0.0, 0.0),
                    to: Vector3::zeros(),
                    radius: params.link_radius,
                })?;
            }
        }
        model.tracked_point = Some("end".into());
        model.validate()?;
        Ok(model)
    }
}
