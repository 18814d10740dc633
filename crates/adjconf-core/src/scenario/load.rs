//! From the plain-data schema to a checked [`Scenario`]: build the robot,
//! the obstacles and the task, and apply the rules of SPEC §3 and §6.

use super::schema::{
    CapsuleEntry, CmTaskSection, JointEntry, LinkRef, ObstacleEntry, RobotSection, ScenarioFile,
    SolverSection, TaskSection,
};
use super::{CmTaskSpec, GoalParity, Neighbourhood, Scenario, SolverSpec, TaskSpec, Weights};
use crate::algorithm::{forward_kinematics, gravity_torque, point_position, Data};
use crate::collision::{min_clearance, Obstacle, Polygon, Scene, COLLISION_TOLERANCE};
use crate::error::{check_finite, check_len, Error, Result};
use crate::model::{
    DhConvention, DhRow, Inertia, JointKind, LinkCapsule, MeshCollision, Model, NamedPoint,
    Planar2rParams, SelfCollision, UrdfOptions,
};
use nalgebra::{Matrix3, Vector3};
use std::path::Path;

/// Coordinates and sizes beyond this (m) are rejected: they are typos, and
/// the geometry kernels square them.
const MAX_COORDINATE: f64 = 1e6;

/// Tolerance of the joint-limit check of start and goal (rad or m).
const LIMIT_TOLERANCE: f64 = 1e-9;

pub(super) fn load(text: &str, base_dir: Option<&Path>) -> Result<Scenario> {
    let file: ScenarioFile = parse(text)?;
    let (model, link_segments) = robot(&file.robot, base_dir)?;
    let obstacles = file
        .obstacles
        .iter()
        .enumerate()
        .map(|(i, o)| obstacle(&format!("obstacle[{i}]"), o))
        .collect::<Result<Vec<_>>>()?;
    let mut scenario = Scenario {
        name: file.name,
        model,
        obstacles,
        link_segments,
        task: None,
        cm_task: None,
        solver: solver(file.solver.as_ref())?,
    };
    let scene = scenario.scene()?;
    if let Some(t) = &file.task {
        scenario.task = Some(task(t, &scenario.model, &scene)?);
    }
    if let Some(t) = &file.cm_task {
        scenario.cm_task = Some(cm_task(t, &scenario.model)?);
    }
    Ok(scenario)
}

/// Deserialises with the key path of the first error: a type error or an
/// unknown key reads `obstacle[1].radius: invalid type …`, a syntax error
/// `scenario: TOML parse error at line …, column …`.
fn parse(text: &str) -> Result<ScenarioFile> {
    let deserializer = toml::Deserializer::new(text);
    serde_path_to_error::deserialize(deserializer).map_err(|e| path_error("", "scenario", e))
}

/// Deserialises one part of the schema from a value built by a caller
/// other than a file (the Python API): the same serde types and the same
/// error as [`parse`], with `prefix` in front of the key path, so that
/// `prefix = "rows"` names `rows[0].mass` where the file says
/// `robot.joint[0].mass`. `whole` names the value itself.
pub(super) fn parse_value<T: serde::de::DeserializeOwned>(
    prefix: &str,
    whole: &str,
    value: toml::Value,
) -> Result<T> {
    serde_path_to_error::deserialize(value).map_err(|e| path_error(prefix, whole, e))
}

/// The [`Error::Parse`] of a deserialisation error at a key path.
fn path_error<E: std::fmt::Display>(
    prefix: &str,
    whole: &str,
    e: serde_path_to_error::Error<E>,
) -> Error {
    let path = e.path().to_string();
    let reason = e.inner().to_string();
    let what = if path == "." || path.is_empty() {
        whole.to_string()
    } else if prefix.is_empty() || path.starts_with('[') {
        format!("{prefix}{path}")
    } else {
        format!("{prefix}.{path}")
    };
    Error::Parse {
        what,
        reason: reason.trim_end().to_string(),
    }
}

fn vec3(what: &str, v: &[f64]) -> Result<Vector3<f64>> {
    check_len(what, 3, v.len())?;
    check_finite(what, v)?;
    bounded(what, v)?;
    Ok(Vector3::new(v[0], v[1], v[2]))
}

fn arr2(what: &str, v: &[f64]) -> Result<[f64; 2]> {
    check_len(what, 2, v.len())?;
    check_finite(what, v)?;
    Ok([v[0], v[1]])
}

fn bounded(what: &str, v: &[f64]) -> Result<()> {
    match v.iter().position(|x| x.abs() > MAX_COORDINATE) {
        None => Ok(()),
        Some(i) => Err(Error::invalid(
            format!("{what}[{i}]"),
            format!("{} is beyond the supported ±{MAX_COORDINATE:e} m", v[i]),
        )),
    }
}

fn count(what: &str, v: i64, min: i64) -> Result<usize> {
    if v < min {
        return Err(Error::invalid(what, format!("must be >= {min}, got {v}")));
    }
    usize::try_from(v).map_err(|_| Error::invalid(what, format!("{v} is too large")))
}

fn not_for(what: &str, present: bool, reason: &str) -> Result<()> {
    if present {
        Err(Error::invalid(what, reason.to_string()))
    } else {
        Ok(())
    }
}

// ---------------------------------------------------------------------------
// [robot]
// ---------------------------------------------------------------------------

fn robot(r: &RobotSection, base_dir: Option<&Path>) -> Result<(Model, Vec<LinkCapsule>)> {
    let sources = [r.preset.is_some(), r.urdf.is_some(), r.dh.is_some()];
    if sources.iter().filter(|s| **s).count() != 1 {
        return Err(Error::invalid(
            "robot",
            "give exactly one of `preset`, `urdf`, `dh`",
        ));
    }
    let planar = r.preset.as_deref() == Some("planar2r");
    for (key, present) in [
        ("robot.lengths", r.lengths.is_some()),
        ("robot.masses", r.masses.is_some()),
        ("robot.com", r.com.is_some()),
        ("robot.inertias", r.inertias.is_some()),
        ("robot.link_radius", r.link_radius.is_some()),
    ] {
        not_for(key, present && !planar, "only for preset = \"planar2r\"")?;
    }
    not_for(
        "robot.base",
        r.base.is_some() && r.urdf.is_none(),
        "only with `urdf`",
    )?;
    not_for(
        "robot.tip",
        r.tip.is_some() && r.urdf.is_none(),
        "only with `urdf`",
    )?;
    for (key, present) in [
        ("robot.package_dirs", r.package_dirs.is_some()),
        ("robot.srdf", r.srdf.is_some()),
        ("robot.collision", r.collision.is_some()),
        (
            "robot.ignore_missing_meshes",
            r.ignore_missing_meshes.is_some(),
        ),
    ] {
        not_for(key, present && r.urdf.is_none(), "only with `urdf`")?;
    }
    not_for(
        "robot.joint",
        !r.joints.is_empty() && r.dh.is_none(),
        "[[robot.joint]] rows only with `dh`",
    )?;
    let mut segments = Vec::new();
    let mut model = if let Some(preset) = &r.preset {
        match preset.as_str() {
            "puma560" => Model::puma560(),
            // The shipped URDFs, their meshes compiled into the crate, so
            // the built-in scenarios load without any file.
            "ur5" => Model::ur5(),
            "panda" => Model::panda(),
            "planar2r" => {
                let defaults = Planar2rParams::default();
                let params = Planar2rParams {
                    lengths: r
                        .lengths
                        .as_deref()
                        .map_or(Ok(defaults.lengths), |v| arr2("robot.lengths", v))?,
                    masses: r
                        .masses
                        .as_deref()
                        .map_or(Ok(defaults.masses), |v| arr2("robot.masses", v))?,
                    com: r
                        .com
                        .as_deref()
                        .map_or(Ok(defaults.com), |v| arr2("robot.com", v))?,
                    inertias: r
                        .inertias
                        .as_deref()
                        .map(|v| arr2("robot.inertias", v))
                        .transpose()?,
                    link_radius: r.link_radius.unwrap_or(0.0),
                };
                bounded("robot.lengths", &params.lengths)?;
                bounded("robot.com", &params.com)?;
                let model =
                    Model::planar2r(&params).map_err(|e| rename(e, "planar2r.", "robot."))?;
                if params.link_radius == 0.0 {
                    // Links are bare segments: collision checks still see them.
                    for i in 0..2 {
                        segments.push(LinkCapsule {
                            name: format!("link{}", i + 1),
                            body: i + 1,
                            from: Vector3::new(-params.lengths[i], 0.0, 0.0),
                            to: Vector3::zeros(),
                            radius: 0.0,
                        });
                    }
                }
                model
            }
            other => {
                return Err(Error::UnknownName {
                    what: "robot.preset".into(),
                    name: other.into(),
                    hint: "; presets are: puma560, ur5, panda, planar2r".into(),
                })
            }
        }
    } else if let Some(urdf) = &r.urdf {
        let path = match base_dir {
            Some(dir) => dir.join(urdf),
            None => Path::new(urdf).to_path_buf(),
        };
        let relative = |p: &str| match base_dir {
            Some(dir) => dir.join(p),
            None => Path::new(p).to_path_buf(),
        };
        let collision = match r.collision.as_deref() {
            None | Some("hulls") => MeshCollision::Hulls,
            Some("capsules") => MeshCollision::Capsules,
            Some(other) => {
                return Err(Error::UnknownName {
                    what: "robot.collision".into(),
                    name: other.into(),
                    hint: "; choose \"hulls\" or \"capsules\"".into(),
                })
            }
        };
        let srdf = match &r.srdf {
            Some(file) => {
                let p = relative(file);
                Some(std::fs::read_to_string(&p).map_err(|e| Error::Parse {
                    what: "robot.srdf".into(),
                    reason: format!("{}: cannot read the file: {e}", p.display()),
                })?)
            }
            None => None,
        };
        let options = UrdfOptions {
            base: r.base.clone(),
            tip: r.tip.clone(),
            package_dirs: r
                .package_dirs
                .iter()
                .flatten()
                .map(|d| relative(d))
                .collect(),
            collision,
            ignore_missing_meshes: r.ignore_missing_meshes.unwrap_or(false),
            self_collision: r.self_collision.unwrap_or(true),
            srdf,
            ..Default::default()
        };
        Model::from_urdf_file(&path, &options).map_err(|e| match e {
            Error::Parse { reason, .. } => Error::Parse {
                what: "robot.urdf".into(),
                reason: format!("{}: {reason}", path.display()),
            },
            other => other,
        })?
    } else {
        let convention = match r.dh.as_deref().unwrap_or_default() {
            "standard" => DhConvention::Standard,
            "modified" => DhConvention::Modified,
            other => {
                return Err(Error::UnknownName {
                    what: "robot.dh".into(),
                    name: other.into(),
                    hint: "; conventions are: standard, modified".into(),
                })
            }
        };
        if r.joints.is_empty() {
            return Err(Error::invalid(
                "robot.joint",
                "a DH robot needs at least one [[robot.joint]] row",
            ));
        }
        let rows = r
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| dh_row(&format!("robot.joint[{i}]"), j))
            .collect::<Result<Vec<_>>>()?;
        Model::from_dh("dh", convention, &rows)?
    };
    match r.self_collision {
        // The ur5 / panda presets bring their SRDF's pairs: keep them.
        Some(true) if model.self_collision.is_none() => {
            model.self_collision = Some(SelfCollision::default());
        }
        Some(false) => model.self_collision = None,
        _ => {}
    }
    let n = model.dof();
    if let Some(g) = &r.gravity {
        model.gravity = vec3("robot.gravity", g)?;
    }
    torque_limits(&mut model, r.tau_max.as_deref(), r.tau_min.as_deref())?;
    if r.preset_capsules == Some(false) {
        model.capsules.clear();
        model.boxes.clear();
        model.meshes.clear();
        segments.clear();
    }
    for (i, p) in r.points.iter().enumerate() {
        let what = format!("robot.point[{i}]");
        let body = link(&model, &format!("{what}.link"), &p.link)?;
        let at = vec3(&format!("{what}.at"), &p.at)?;
        model.set_point(NamedPoint {
            name: p.name.clone(),
            body,
            at,
        })?;
    }
    for (i, c) in r.capsules.iter().enumerate() {
        let capsule = capsule(&model, &format!("robot.capsule[{i}]"), i, c)?;
        model.add_capsule(capsule)?;
    }
    if let Some(t) = &r.tracked {
        model
            .point(t)
            .map_err(|e| rename_what(e, "robot.tracked"))?;
        model.tracked_point = Some(t.clone());
    }
    if let Some(s) = &r.significant {
        for (i, name) in s.iter().enumerate() {
            model
                .point(name)
                .map_err(|e| rename_what(e, &format!("robot.significant[{i}]")))?;
        }
        model.significant_points = s.clone();
    }
    debug_assert_eq!(n, model.dof());
    model.validate()?;
    Ok((model, segments))
}

/// Replaces a prefix of the field named by an error (`planar2r.` → `robot.`).
fn rename(e: Error, from: &str, to: &str) -> Error {
    match e {
        Error::InvalidValue { what, reason } => Error::InvalidValue {
            what: what.replacen(from, to, 1),
            reason,
        },
        Error::NonFinite { what, value } => Error::NonFinite {
            what: what.replacen(from, to, 1),
            value,
        },
        other => other,
    }
}

/// Names `what` as the key of an unknown-name error.
fn rename_what(e: Error, what: &str) -> Error {
    match e {
        Error::UnknownName { name, hint, .. } => Error::UnknownName {
            what: what.into(),
            name,
            hint,
        },
        other => other,
    }
}

fn link(model: &Model, what: &str, l: &LinkRef) -> Result<usize> {
    match l {
        LinkRef::Index(i) => {
            let body = usize::try_from(*i).unwrap_or(usize::MAX);
            model.check_body(what, body)?;
            Ok(body)
        }
        LinkRef::Name(name) => model.body_index(name).map_err(|e| rename_what(e, what)),
    }
}

fn capsule(model: &Model, what: &str, i: usize, c: &CapsuleEntry) -> Result<LinkCapsule> {
    let body = link(model, &format!("{what}.link"), &c.link)?;
    let from = vec3(&format!("{what}.from"), &c.from)?;
    let to = vec3(&format!("{what}.to"), &c.to)?;
    if !(c.radius.is_finite() && c.radius > 0.0 && c.radius <= MAX_COORDINATE) {
        return Err(Error::invalid(
            format!("{what}.radius"),
            format!("must be a finite number > 0, got {}", c.radius),
        ));
    }
    Ok(LinkCapsule {
        name: c.name.clone().unwrap_or_else(|| format!("capsule{i}")),
        body,
        from,
        to,
        radius: c.radius,
    })
}

pub(super) fn dh_row(what: &str, j: &JointEntry) -> Result<DhRow> {
    let kind = match j.kind.as_deref().unwrap_or("revolute") {
        "revolute" => JointKind::Revolute,
        "prismatic" => JointKind::Prismatic,
        other => {
            return Err(Error::UnknownName {
                what: format!("{what}.kind"),
                name: other.into(),
                hint: "; kinds are: revolute, prismatic".into(),
            })
        }
    };
    for (key, v) in [
        ("a", j.a),
        ("alpha", j.alpha),
        ("d", j.d),
        ("theta", j.theta),
        ("offset", j.offset),
    ] {
        // A scalar key is named without an index (`[0]`) that the file lacks.
        let field = format!("{what}.{key}");
        if !v.is_finite() {
            return Err(Error::NonFinite {
                what: field,
                value: v,
            });
        }
        if v.abs() > MAX_COORDINATE {
            return Err(Error::invalid(
                field,
                format!("{v} is beyond the supported ±{MAX_COORDINATE:e} m"),
            ));
        }
    }
    let limits = match &j.limits {
        None => [f64::NEG_INFINITY, f64::INFINITY],
        Some(l) => {
            let what = format!("{what}.limits");
            check_len(&what, 2, l.len())?;
            if l.iter().any(|x| x.is_nan()) || l[0] > l[1] {
                return Err(Error::invalid(
                    what,
                    format!("need lower <= upper, got {l:?}"),
                ));
            }
            [l[0], l[1]]
        }
    };
    let com = match &j.com {
        None => Vector3::zeros(),
        Some(c) => vec3(&format!("{what}.com"), c)?,
    };
    let rotational = match &j.inertia {
        None => Matrix3::zeros(),
        Some(rows) => {
            let key = format!("{what}.inertia");
            check_len(&key, 3, rows.len())?;
            for (r, row) in rows.iter().enumerate() {
                check_len(&format!("{key}[{r}]"), 3, row.len())?;
                check_finite(&format!("{key}[{r}]"), row)?;
            }
            Matrix3::from_fn(|r, c| rows[r][c])
        }
    };
    let inertia = Inertia {
        mass: j.mass,
        com,
        rotational,
    };
    inertia.check(what)?;
    given_finite(&format!("{what}.tau_max"), j.tau_max)?;
    given_finite(&format!("{what}.tau_min"), j.tau_min)?;
    let hi = j.tau_max.unwrap_or(f64::INFINITY);
    let lo = j.tau_min.unwrap_or(-hi);
    check_torque_pair(&format!("{what}.tau_max"), lo, hi)?;
    Ok(DhRow {
        kind,
        a: j.a,
        alpha: j.alpha,
        d: j.d,
        theta: j.theta,
        offset: j.offset,
        limits,
        inertia,
        torque_limits: [lo, hi],
    })
}

/// A torque limit that is given must be finite: leaving it out is how a
/// joint has no limit, and an infinite limit written out is most likely a
/// mistake that would make every torque ratio 0.
fn given_finite(what: &str, v: Option<f64>) -> Result<()> {
    match v {
        Some(x) if !x.is_finite() => Err(Error::invalid(
            what,
            format!("must be finite, got {x} (leave the key out for no limit)"),
        )),
        _ => Ok(()),
    }
}

fn check_torque_pair(what: &str, lo: f64, hi: f64) -> Result<()> {
    if lo.is_nan() || hi.is_nan() || hi <= 0.0 || lo >= 0.0 {
        return Err(Error::invalid(
            what,
            format!("need tau_min < 0 < tau_max, got [{lo}, {hi}]"),
        ));
    }
    Ok(())
}

fn torque_limits(
    model: &mut Model,
    tau_max: Option<&[f64]>,
    tau_min: Option<&[f64]>,
) -> Result<()> {
    let n = model.dof();
    if let Some(hi) = tau_max {
        check_len("robot.tau_max", n, hi.len())?;
        for (i, v) in hi.iter().enumerate() {
            given_finite(&format!("robot.tau_max[{i}]"), Some(*v))?;
        }
    }
    if let Some(lo) = tau_min {
        check_len("robot.tau_min", n, lo.len())?;
        for (i, v) in lo.iter().enumerate() {
            given_finite(&format!("robot.tau_min[{i}]"), Some(*v))?;
        }
    }
    for i in 0..n {
        let [lo0, hi0] = model.joints[i].torque_limits;
        let hi = tau_max.map_or(hi0, |v| v[i]);
        let lo = match (tau_min, tau_max) {
            (Some(v), _) => v[i],
            (None, Some(_)) => -hi,
            (None, None) => lo0,
        };
        let what = if tau_min.is_some() && (lo >= 0.0 || lo.is_nan()) {
            format!("robot.tau_min[{i}]")
        } else {
            format!("robot.tau_max[{i}]")
        };
        check_torque_pair(&what, lo, hi)?;
        model.joints[i].torque_limits = [lo, hi];
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// [[obstacle]]
// ---------------------------------------------------------------------------

fn obstacle(what: &str, o: &ObstacleEntry) -> Result<Obstacle> {
    let keys: [(&str, bool); 8] = [
        ("center", o.center.is_some()),
        ("radius", o.radius.is_some()),
        ("from", o.from.is_some()),
        ("to", o.to.is_some()),
        ("vertices", o.vertices.is_some()),
        ("half_thickness", o.half_thickness.is_some()),
        ("half_extents", o.half_extents.is_some()),
        ("rotation", o.rotation.is_some()),
    ];
    let (required, optional): (&[&str], &[&str]) = match o.kind.as_str() {
        "sphere" => (&["center", "radius"], &[]),
        "cylinder" | "capsule" => (&["from", "to", "radius"], &[]),
        "plate" => (&["vertices", "half_thickness"], &[]),
        "box" => (&["center", "half_extents"], &["rotation"]),
        "polygon" => (&["vertices"], &[]),
        other => {
            return Err(Error::UnknownName {
                what: format!("{what}.kind"),
                name: other.into(),
                hint: "; kinds are: sphere, cylinder, capsule, plate, box, polygon".into(),
            })
        }
    };
    for (key, present) in keys {
        let wanted = required.contains(&key) || optional.contains(&key);
        if present && !wanted {
            return Err(Error::invalid(
                format!("{what}.{key}"),
                format!("is not a key of a {} obstacle", o.kind),
            ));
        }
        if !present && required.contains(&key) {
            return Err(Error::invalid(
                format!("{what}.{key}"),
                format!("is required for a {} obstacle", o.kind),
            ));
        }
    }
    let v3 = |key: &str, v: &Option<Vec<f64>>| {
        vec3(&format!("{what}.{key}"), v.as_deref().unwrap_or(&[]))
    };
    let size = |key: &str, v: Option<f64>| -> Result<f64> {
        let v = v.unwrap_or(f64::NAN);
        bounded(&format!("{what}.{key}"), &[v]).map_err(|_| {
            Error::invalid(
                format!("{what}.{key}"),
                format!("{v} is beyond ±{MAX_COORDINATE:e} m"),
            )
        })?;
        Ok(v)
    };
    let obstacle = match o.kind.as_str() {
        "sphere" => Obstacle::Sphere {
            center: v3("center", &o.center)?,
            radius: size("radius", o.radius)?,
        },
        "cylinder" => Obstacle::Cylinder {
            from: v3("from", &o.from)?,
            to: v3("to", &o.to)?,
            radius: size("radius", o.radius)?,
        },
        "capsule" => Obstacle::Capsule {
            from: v3("from", &o.from)?,
            to: v3("to", &o.to)?,
            radius: size("radius", o.radius)?,
        },
        "plate" => {
            let key = format!("{what}.vertices");
            let v = o.vertices.as_deref().unwrap_or(&[]);
            check_len(&key, 3, v.len())?;
            Obstacle::Plate {
                vertices: [
                    vec3(&format!("{key}[0]"), &v[0])?,
                    vec3(&format!("{key}[1]"), &v[1])?,
                    vec3(&format!("{key}[2]"), &v[2])?,
                ],
                half_thickness: size("half_thickness", o.half_thickness)?,
            }
        }
        "box" => Obstacle::Box {
            center: v3("center", &o.center)?,
            half_extents: v3("half_extents", &o.half_extents)?,
            rpy: match &o.rotation {
                None => [0.0; 3],
                Some(r) => {
                    let r = vec3(&format!("{what}.rotation"), r)?;
                    [r.x, r.y, r.z]
                }
            },
        },
        _ => {
            let key = format!("{what}.vertices");
            let v = o.vertices.as_deref().unwrap_or(&[]);
            let mut vertices = Vec::with_capacity(v.len());
            for (i, p) in v.iter().enumerate() {
                let p = arr2(&format!("{key}[{i}]"), p)?;
                bounded(&format!("{key}[{i}]"), &p)?;
                vertices.push(p);
            }
            Obstacle::Polygon(Polygon::new(what, &vertices)?)
        }
    };
    obstacle.validate(what)?;
    Ok(obstacle)
}

// ---------------------------------------------------------------------------
// [task], [cm_task], [solver]
// ---------------------------------------------------------------------------

fn check_pose(model: &Model, scene: &Scene, data: &mut Data, what: &str, q: &[f64]) -> Result<()> {
    model.check_within_limits(what, q, LIMIT_TOLERANCE)?;
    if let Some(c) = min_clearance(model, data, scene, q, -COLLISION_TOLERANCE)? {
        if c.distance < -COLLISION_TOLERANCE {
            return Err(Error::Infeasible {
                what: what.into(),
                reason: format!(
                    "the configuration collides: {} penetrates by {:.6} m",
                    scene.describe_pair(&c),
                    -c.distance
                ),
            });
        }
    }
    let mut tau = vec![0.0; model.dof()];
    gravity_torque(model, data, q, &mut tau)?;
    for (i, (t, j)) in tau.iter().zip(&model.joints).enumerate() {
        let [lo, hi] = j.torque_limits;
        if !t.is_finite() || *t < lo || *t > hi {
            return Err(Error::Infeasible {
                what: what.into(),
                reason: format!(
                    "the gravity torque of joint {i} ({t:.6} N·m) is outside its limits [{lo}, {hi}]: the robot cannot hold this pose"
                ),
            });
        }
    }
    Ok(())
}

pub(super) fn task(t: &TaskSection, model: &Model, scene: &Scene) -> Result<TaskSpec> {
    let mut data = Data::new(model);
    check_pose(model, scene, &mut data, "task.start", &t.start)?;
    check_pose(model, scene, &mut data, "task.goal", &t.goal)?;
    let tracked = model.tracked_point.as_deref().ok_or_else(|| {
        Error::invalid(
            "robot.tracked",
            "a [task] needs a tracked point (robot.tracked)",
        )
    })?;
    let point = model.point(tracked)?.clone();
    forward_kinematics(model, &mut data, &t.start)?;
    let p0 = point_position(&data, point.body, &point.at);
    forward_kinematics(model, &mut data, &t.goal)?;
    let p1 = point_position(&data, point.body, &point.at);
    check_len("task.cells", 3, t.cells.len())?;
    let mut cells = [0usize; 3];
    let mut increments = [0.0; 3];
    for k in 0..3 {
        let what = format!("task.cells[{k}]");
        let extent = p1[k] - p0[k];
        let zero_extent = extent.abs() <= 1e-9;
        if t.cells[k] < 0 || (t.cells[k] == 0 && !zero_extent) {
            return Err(Error::invalid(
                what,
                format!(
                    "must be a positive number of cells, got {} (the prism's extent on this axis is {extent:.6} m)",
                    t.cells[k]
                ),
            ));
        }
        if zero_extent && t.cells[k] > 0 {
            return Err(Error::invalid(
                what,
                format!(
                    "the prism has zero extent on this axis (start and goal points share it), so it must have 0 cells, got {}",
                    t.cells[k]
                ),
            ));
        }
        cells[k] = count(&what, t.cells[k], 0)?;
        if cells[k] > 0 {
            increments[k] = extent / cells[k] as f64;
        }
    }
    crate::planning::check_cells(&cells)?;
    let neighbourhood = match t.neighbourhood.unwrap_or(6) {
        6 => Neighbourhood::Six,
        26 => Neighbourhood::TwentySix,
        other => {
            return Err(Error::invalid(
                "task.neighbourhood",
                format!("must be 6 or 26, got {other}"),
            ))
        }
    };
    let weight = |key: &str, v: Option<f64>| -> Result<f64> {
        let v = v.unwrap_or(1.0);
        if !(v.is_finite() && v >= 0.0) {
            return Err(Error::invalid(
                format!("task.weights.{key}"),
                format!("must be finite and >= 0, got {v}"),
            ));
        }
        Ok(v)
    };
    let w = t.weights.clone().unwrap_or(super::schema::WeightsEntry {
        a: None,
        b: None,
        c: None,
    });
    let weights = Weights {
        a: weight("a", w.a)?,
        b: weight("b", w.b)?,
        c: weight("c", w.c)?,
    };
    let torque_samples = count("task.torque_samples", t.torque_samples.unwrap_or(21), 2)?;
    crate::error::check_count(
        "task.torque_samples",
        torque_samples,
        2,
        crate::trajectory::MAX_TORQUE_SAMPLES,
        "each sample is an inverse-dynamics evaluation in every iteration of every step",
    )?;
    let margin = t.margin.unwrap_or(0.0);
    if !(margin.is_finite() && margin >= 0.0) {
        return Err(Error::invalid(
            "task.margin",
            format!("must be finite and >= 0, got {margin}"),
        ));
    }
    let r_min = match t.r_min {
        Some(r) => {
            if !(r.is_finite() && r > 0.0) {
                return Err(Error::invalid(
                    "task.r_min",
                    format!("must be a finite number > 0, got {r}"),
                ));
            }
            r
        }
        None => scene
            .obstacles()
            .iter()
            .map(Obstacle::min_dimension)
            .reduce(f64::min)
            .ok_or_else(|| {
                Error::invalid(
                    "task.r_min",
                    "is required when there are no obstacles (its default is the smallest obstacle dimension)",
                )
            })?,
    };
    let largest = increments.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let (step, how) = match neighbourhood {
        Neighbourhood::Six => (largest, "the largest grid increment"),
        Neighbourhood::TwentySix => (
            largest * 3f64.sqrt(),
            "√3 × the largest grid increment (26-neighbourhood)",
        ),
    };
    if r_min / 2.0 <= step {
        return Err(Error::invalid(
            "task.r_min",
            format!(
                "r_min/2 = {:.6} m is not above {how} = {step:.6} m: the tracked point moves one step per attempt but condition 2 allows each significant point at most r_min/2, so every step would be infeasible; raise r_min{} or use more cells",
                r_min / 2.0,
                if t.r_min.is_none() { " (it defaulted to the smallest obstacle dimension)" } else { "" }
            ),
        ));
    }
    Ok(TaskSpec {
        start: t.start.clone(),
        goal: t.goal.clone(),
        cells,
        start_point: [p0.x, p0.y, p0.z],
        goal_point: [p1.x, p1.y, p1.z],
        increments,
        neighbourhood,
        weights,
        torque_samples,
        margin,
        r_min,
    })
}

fn cm_task(t: &CmTaskSection, model: &Model) -> Result<CmTaskSpec> {
    if model.dof() != 2 {
        return Err(Error::invalid(
            "cm_task",
            format!(
                "centre-of-mass planning needs the planar 2R robot (2 joints), this one has {}",
                model.dof()
            ),
        ));
    }
    let start = arr2("cm_task.start", &t.start)?;
    let goal_point = arr2("cm_task.goal_point", &t.goal_point)?;
    bounded("cm_task.goal_point", &goal_point)?;
    let goal_parity = GoalParity::from_name("cm_task.goal_parity", &t.goal_parity)?;
    if !(t.duration.is_finite() && t.duration > 0.0) {
        return Err(Error::invalid(
            "cm_task.duration",
            format!("must be a finite number > 0, got {}", t.duration),
        ));
    }
    Ok(CmTaskSpec {
        start,
        goal_point,
        goal_parity,
        duration: t.duration,
    })
}

pub(super) fn solver(s: Option<&SolverSection>) -> Result<SolverSpec> {
    let d = SolverSpec::default();
    let Some(s) = s else { return Ok(d) };
    let tolerance = s.tolerance.unwrap_or(d.tolerance);
    if !(tolerance.is_finite() && tolerance > 0.0) {
        return Err(Error::invalid(
            "solver.tolerance",
            format!("must be a finite number > 0, got {tolerance}"),
        ));
    }
    let time_limit = s.time_limit.unwrap_or(d.time_limit);
    if time_limit.is_nan() || time_limit <= 0.0 {
        return Err(Error::invalid(
            "solver.time_limit",
            format!("must be a number of seconds > 0, got {time_limit}"),
        ));
    }
    Ok(SolverSpec {
        max_iterations: count("solver.max_iterations", s.max_iterations.unwrap_or(100), 1)?,
        tolerance,
        threads: {
            let threads = count("solver.threads", s.threads.unwrap_or(0), 0)?;
            crate::error::check_count(
                "solver.threads",
                threads,
                0,
                crate::planning::MAX_THREADS,
                "more threads than cores is no faster and each reserves a stack; 0 = all cores",
            )?;
            threads
        },
        time_limit,
    })
}
