//! `adjconf.Robot`: a robot model and its kinematics and dynamics.

use crate::arrays::{
    as_array, check_output_size, check_same_batch, output, read_count, read_states, read_vector,
    States,
};
use crate::cancel::{guarded, run_cancellable};
use crate::errors::{to_py_err, IntoPyResult};
use crate::values::to_value;
use adjconf::algorithm::{self, Data};
use adjconf::cancel::Cancel;
use adjconf::error::check_positive;
use adjconf::model::{DhConvention, MeshCollision, Model, Planar2rParams, UrdfOptions};
use adjconf::Error;
use nalgebra::{DMatrix, Matrix3xX, Vector3};
use numpy::PyArrayDyn;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;
use std::collections::HashMap;
use std::sync::Arc;

/// A robot model: a serial chain with its inertias, limits, named points and
/// collision capsules. Every method accepts one state of shape `(n,)` or a
/// batch of shape `(N, n)` and returns numpy arrays (batches run with the
/// GIL released).
#[pyclass(name = "Robot", module = "adjconf", frozen)]
#[derive(Clone)]
pub struct Robot {
    /// The shared, immutable model.
    pub model: Arc<Model>,
}

impl Robot {
    /// Wraps a core model.
    pub fn from_model(model: Model) -> Robot {
        Robot {
            model: Arc::new(model),
        }
    }

    /// Resolves a point `at` given in the frame of `link` (an index or a
    /// name) into its body and body coordinates.
    fn locate(
        &self,
        link: &Bound<'_, PyAny>,
        at: &Bound<'_, PyAny>,
    ) -> PyResult<(usize, Vector3<f64>)> {
        let at = Vector3::from_column_slice(&read_vector("at", &as_array("at", at)?, 3)?);
        if let Ok(i) = link.extract::<i64>() {
            let i = usize::try_from(i)
                .map_err(|_| to_py_err(Error::invalid("link", format!("{i} is negative"))))?;
            self.model.check_body("link", i).py()?;
            Ok((i, at))
        } else if let Ok(name) = link.extract::<String>() {
            self.model.locate(&name, &at).py()
        } else {
            Err(pyo3::exceptions::PyTypeError::new_err(
                "link: must be an int or a str",
            ))
        }
    }

    /// The states named `what` (`q`, `qd`, `qdd`): one (n,) or a batch (N, n)
    /// of this robot's joint vectors, read and checked once for every method.
    fn states(&self, what: &str, obj: &Bound<'_, PyAny>) -> PyResult<States> {
        read_states(what, &as_array(what, obj)?, self.model.dof())
    }

    /// Runs `per_state(data, k, q_k, out_k)` over every state of `q` with
    /// the GIL released; large batches are split over the cores (each state
    /// is independent, so the numbers do not depend on the split), and
    /// poll for Ctrl-C. The output size is checked before it is allocated,
    /// and a non-finite result is an error naming `what` and the state
    /// (huge velocities overflow to NaN, which is no answer).
    fn map_states<F>(
        &self,
        py: Python<'_>,
        what: &str,
        q: &States,
        item: usize,
        per_state: F,
    ) -> PyResult<Vec<f64>>
    where
        F: Fn(&Model, &mut Data, usize, &[f64], &mut [f64]) -> adjconf::Result<()> + Send + Sync,
    {
        self.map_states_with(
            py,
            what,
            q,
            item,
            |_| (),
            |model, (data, ()), k, qk, out| per_state(model, data, k, qk, out),
        )
    }

    /// [`Robot::map_states`] with a per-worker workspace `W` made once by
    /// `init` beside the worker's `Data`, so that a method needing buffers
    /// (the RNEA derivatives' tangent and matrices) allocates nothing per
    /// state.
    fn map_states_with<W, I, F>(
        &self,
        py: Python<'_>,
        what: &str,
        q: &States,
        item: usize,
        init: I,
        per_state: F,
    ) -> PyResult<Vec<f64>>
    where
        I: Fn(&Model) -> W + Send + Sync,
        F: Fn(&Model, &mut (Data, W), usize, &[f64], &mut [f64]) -> adjconf::Result<()>
            + Send
            + Sync,
    {
        /// States per parallel task: large enough to amortise the task.
        const CHUNK: usize = 2048;
        check_output_size("q", q.count, item)?;
        let n = self.model.dof();
        let model = &*self.model;
        let work = |cancel: &Cancel| -> adjconf::Result<Vec<f64>> {
            let mut out = vec![0.0; q.count * item];
            if item == 0 {
                return Ok(out);
            }
            out.par_chunks_mut(item * CHUNK)
                .enumerate()
                .try_for_each_init(
                    || (Data::new(model), init(model)),
                    |workspace, (c, chunk)| {
                        cancel.check(what)?;
                        for (i, o) in chunk.chunks_mut(item).enumerate() {
                            let k = c * CHUNK + i;
                            per_state(model, workspace, k, q.row(k, n), o)?;
                            if let Some(j) = o.iter().position(|v| !v.is_finite()) {
                                let at = if q.batched {
                                    format!("{what}: state {k}, result [{j}]")
                                } else {
                                    format!("{what}: result [{j}]")
                                };
                                return Err(Error::NonFinite {
                                    what: format!("{at} (the inputs are too large for f64)"),
                                    value: o[j],
                                });
                            }
                        }
                        Ok(())
                    },
                )?;
            Ok(out)
        };
        if q.count > CHUNK {
            run_cancellable(py, what, work)
        } else {
            guarded(py, what, || py.detach(|| work(&Cancel::new())).py())
        }
    }
}

/// A numpy array handed back to Python.
type Array<'py> = Bound<'py, PyArrayDyn<f64>>;

/// The URDF import options of `from_urdf` / `from_urdf_string`.
fn urdf_options(
    base: Option<String>,
    tip: Option<String>,
    locked: Option<HashMap<String, f64>>,
    package_dirs: Option<Vec<std::path::PathBuf>>,
    srdf: Option<std::path::PathBuf>,
    self_collision: bool,
    collision: &str,
    ignore_missing_meshes: bool,
) -> PyResult<UrdfOptions> {
    let collision = match collision {
        "hulls" => MeshCollision::Hulls,
        "capsules" => MeshCollision::Capsules,
        other => {
            return Err(to_py_err(Error::invalid(
                "collision",
                format!("must be 'hulls' or 'capsules', got '{other}'"),
            )))
        }
    };
    let srdf = match srdf {
        Some(path) => Some(std::fs::read_to_string(&path).map_err(|e| {
            to_py_err(Error::Parse {
                what: "srdf".into(),
                reason: format!("{}: cannot read the file: {e}", path.display()),
            })
        })?),
        None => None,
    };
    Ok(UrdfOptions {
        base,
        tip,
        locked: locked.unwrap_or_default(),
        package_dirs: package_dirs.unwrap_or_default(),
        srdf,
        self_collision,
        collision,
        ignore_missing_meshes,
        ..Default::default()
    })
}

#[pymethods]
impl Robot {
    /// A built-in robot: `"puma560"`, `"ur5"`, `"panda"` (URDFs shipped
    /// with the package) or `"planar2r"` (with optional
    /// `lengths`, `masses`, `com` (centre-of-mass distances), `inertias`,
    /// `link_radius`).
    #[staticmethod]
    #[pyo3(signature = (name, *, lengths=None, masses=None, com=None, inertias=None, link_radius=0.0))]
    fn preset(
        name: &str,
        lengths: Option<&Bound<'_, PyAny>>,
        masses: Option<&Bound<'_, PyAny>>,
        com: Option<&Bound<'_, PyAny>>,
        inertias: Option<&Bound<'_, PyAny>>,
        link_radius: f64,
    ) -> PyResult<Robot> {
        let pair = |what: &str, v: Option<&Bound<'_, PyAny>>| -> PyResult<Option<[f64; 2]>> {
            v.map(|v| {
                let values = read_vector(what, &as_array(what, v)?, 2)?;
                Ok([values[0], values[1]])
            })
            .transpose()
        };
        let (lengths, masses, com, inertias) = (
            pair("lengths", lengths)?,
            pair("masses", masses)?,
            pair("com", com)?,
            pair("inertias", inertias)?,
        );
        match name {
            "puma560" | "ur5" | "panda" => {
                if lengths.is_some() || masses.is_some() || com.is_some() || inertias.is_some() {
                    return Err(to_py_err(Error::invalid(
                        "preset",
                        format!("{name} takes no parameters"),
                    )));
                }
                Ok(Robot::from_model(match name {
                    "puma560" => Model::puma560(),
                    "ur5" => Model::ur5(),
                    _ => Model::panda(),
                }))
            }
            "planar2r" => {
                let d = Planar2rParams::default();
                let params = Planar2rParams {
                    lengths: lengths.unwrap_or(d.lengths),
                    masses: masses.unwrap_or(d.masses),
                    com: com.unwrap_or(d.com),
                    inertias,
                    link_radius,
                };
                Model::planar2r(&params).map(Robot::from_model).py()
            }
            other => Err(to_py_err(Error::UnknownName {
                what: "preset".into(),
                name: other.into(),
                hint: "; presets are puma560, ur5, panda, planar2r".into(),
            })),
        }
    }

    /// A robot from a URDF file: the chain from `base` (default: the root
    /// link) to `tip` (default: the deepest link when unique); joints off the
    /// chain are locked at 0 or at the values of `locked` (name → value).
    /// Collision meshes (`package://NAME/...` looked up in `package_dirs`,
    /// default the folders above the file) become convex hulls, or bounding
    /// capsules with `collision="capsules"`; `srdf` (a file) disables
    /// self-collision pairs; a mesh that cannot be read is an error unless
    /// `ignore_missing_meshes`, then listed in `warnings`.
    #[staticmethod]
    #[pyo3(signature = (path, base=None, tip=None, locked=None, package_dirs=None, srdf=None, self_collision=true, collision="hulls", ignore_missing_meshes=false))]
    fn from_urdf(
        path: std::path::PathBuf,
        base: Option<String>,
        tip: Option<String>,
        locked: Option<HashMap<String, f64>>,
        package_dirs: Option<Vec<std::path::PathBuf>>,
        srdf: Option<std::path::PathBuf>,
        self_collision: bool,
        collision: &str,
        ignore_missing_meshes: bool,
    ) -> PyResult<Robot> {
        let options = urdf_options(
            base,
            tip,
            locked,
            package_dirs,
            srdf,
            self_collision,
            collision,
            ignore_missing_meshes,
        )?;
        Model::from_urdf_file(&path, &options)
            .map(Robot::from_model)
            .py()
    }

    /// A robot from URDF text (see `from_urdf`); relative mesh paths resolve
    /// against the current directory, `package://` through `package_dirs`.
    #[staticmethod]
    #[pyo3(signature = (text, base=None, tip=None, locked=None, package_dirs=None, srdf=None, self_collision=true, collision="hulls", ignore_missing_meshes=false))]
    fn from_urdf_string(
        text: &str,
        base: Option<String>,
        tip: Option<String>,
        locked: Option<HashMap<String, f64>>,
        package_dirs: Option<Vec<std::path::PathBuf>>,
        srdf: Option<std::path::PathBuf>,
        self_collision: bool,
        collision: &str,
        ignore_missing_meshes: bool,
    ) -> PyResult<Robot> {
        let options = urdf_options(
            base,
            tip,
            locked,
            package_dirs,
            srdf,
            self_collision,
            collision,
            ignore_missing_meshes,
        )?;
        Model::from_urdf_str(text, &options)
            .map(Robot::from_model)
            .py()
    }

    /// What the import left out on request (`ignore_missing_meshes`), and
    /// invalid inertias of links fixed to the base.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.model.warnings.clone()
    }

    /// A robot from a DH table: a list of dicts with the keys of a scenario
    /// file's `[[robot.joint]]` rows, parsed and checked as the file's are:
    /// `kind` (`"revolute"`/`"prismatic"`), `a`, `alpha`, `d`, `theta`,
    /// `offset`, `limits`, `mass`, `com`, `inertia` (3×3 about the COM),
    /// `tau_max`, `tau_min`. Errors name `rows[i].key` where the file says
    /// `robot.joint[i].key`; an unknown key or a wrong type is a
    /// `ParseError`, as in the file.
    #[staticmethod]
    #[pyo3(signature = (rows, convention="standard", name="dh"))]
    fn from_dh(rows: &Bound<'_, PyAny>, convention: &str, name: &str) -> PyResult<Robot> {
        let convention = match convention {
            "standard" => DhConvention::Standard,
            "modified" => DhConvention::Modified,
            other => {
                return Err(to_py_err(Error::invalid(
                    "convention",
                    format!("must be 'standard' or 'modified', got '{other}'"),
                )))
            }
        };
        // The scenario file's parser and checks of `[[robot.joint]]`.
        let rows = adjconf::scenario::values::dh_rows("rows", to_value("rows", rows)?).py()?;
        if rows.is_empty() {
            return Err(to_py_err(Error::invalid(
                "rows",
                "a DH table needs at least one row (a robot without joints cannot move)",
            )));
        }
        Model::from_dh(name, convention, &rows)
            .map(Robot::from_model)
            .py()
    }

    /// The robot's name.
    #[getter]
    fn name(&self) -> String {
        self.model.name.clone()
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.model.dof()
    }

    /// Joint names, in q order.
    #[getter]
    fn names(&self) -> Vec<String> {
        self.model.joints.iter().map(|j| j.name.clone()).collect()
    }

    /// Link (body) names: the base first, then one per joint.
    #[getter]
    fn link_names(&self) -> Vec<String> {
        self.model.bodies.iter().map(|b| b.name.clone()).collect()
    }

    /// Joint limits, shape (n, 2): lower, upper.
    #[getter]
    fn joint_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        let v = self.model.joints.iter().flat_map(|j| j.limits).collect();
        pairs(py, self.model.dof(), v)
    }

    /// Torque limits, shape (n, 2): lower, upper.
    #[getter]
    fn torque_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        let v = self
            .model
            .joints
            .iter()
            .flat_map(|j| j.torque_limits)
            .collect();
        pairs(py, self.model.dof(), v)
    }

    /// The gravity vector in the base frame (m/s²).
    #[getter]
    fn gravity_vector(&self) -> [f64; 3] {
        self.model.gravity.into()
    }

    /// Named points: name → (link index, position in the link frame).
    #[getter]
    fn points(&self) -> HashMap<String, (usize, [f64; 3])> {
        self.model
            .points
            .iter()
            .map(|p| (p.name.clone(), (p.body, p.at.into())))
            .collect()
    }

    /// Collision capsules: a list of dicts (name, link, from, to, radius).
    #[getter]
    fn capsules<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.model
            .capsules
            .iter()
            .map(|c| {
                let d = PyDict::new(py);
                d.set_item("name", &c.name)?;
                d.set_item("link", c.body)?;
                d.set_item("from", <[f64; 3]>::from(c.from))?;
                d.set_item("to", <[f64; 3]>::from(c.to))?;
                d.set_item("radius", c.radius)?;
                Ok(d)
            })
            .collect()
    }

    /// The tracked point's name (the point that follows the workspace grid).
    #[getter]
    fn tracked_point(&self) -> Option<String> {
        self.model.tracked_point.clone()
    }

    /// The significant points' names (condition 2).
    #[getter]
    fn significant_points(&self) -> Vec<String> {
        self.model.significant_points.clone()
    }

    /// Homogeneous poses of the base and every link frame: (n+1, 4, 4), or (N, n+1, 4, 4).
    fn frames<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = self.model.dof();
        let q = self.states("q", q)?;
        let item = 16 * (n + 1);
        let out = self.map_states(py, "frames", &q, item, |model, data, _, qk, out| {
            algorithm::forward_kinematics(model, data, qk)?;
            for (b, pose) in data.body_poses.iter().enumerate() {
                let m = pose.to_matrix();
                for r in 0..4 {
                    for c in 0..4 {
                        out[16 * b + 4 * r + c] = m[(r, c)];
                    }
                }
            }
            Ok(())
        })?;
        Ok(output(py, &q, &[n + 1, 4, 4], out))
    }

    /// World position of the point `at` (link coordinates) on `link`: (3,) or (N, 3).
    fn point<'py>(
        &self,
        py: Python<'py>,
        link: &Bound<'py, PyAny>,
        at: &Bound<'py, PyAny>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (body, at) = self.locate(link, at)?;
        let q = self.states("q", q)?;
        let out = self.map_states(py, "point", &q, 3, |model, data, _, qk, out| {
            algorithm::forward_kinematics(model, data, qk)?;
            out.copy_from_slice(algorithm::point_position(data, body, &at).as_slice());
            Ok(())
        })?;
        Ok(output(py, &q, &[3], out))
    }

    /// Jacobian ∂p/∂q of the point `at` on `link`: (3, n) or (N, 3, n).
    fn point_jacobian<'py>(
        &self,
        py: Python<'py>,
        link: &Bound<'py, PyAny>,
        at: &Bound<'py, PyAny>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (body, at) = self.locate(link, at)?;
        let n = self.model.dof();
        let q = self.states("q", q)?;
        let out = self.map_states(
            py,
            "point_jacobian",
            &q,
            3 * n,
            |model, data, _, qk, out| {
                algorithm::forward_kinematics(model, data, qk)?;
                let p = algorithm::point_position(data, body, &at);
                let mut jac = Matrix3xX::zeros(n);
                algorithm::point_jacobian(model, data, body, &p, &mut jac)?;
                write_row_major(&jac, out);
                Ok(())
            },
        )?;
        Ok(output(py, &q, &[3, n], out))
    }

    /// Inverse dynamics τ = M(q) q̈ + C(q, q̇) q̇ + g(q): (n,) or (N, n).
    fn rnea<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = self.model.dof();
        let q = self.states("q", q)?;
        let qd = self.states("qd", qd)?;
        let qdd = self.states("qdd", qdd)?;
        check_same_batch(&q, &qd, "qd")?;
        check_same_batch(&q, &qdd, "qdd")?;
        let out = self.map_states(py, "rnea", &q, n, |model, data, k, qk, out| {
            algorithm::rnea(model, data, qk, qd.row(k, n), qdd.row(k, n), out)
        })?;
        Ok(output(py, &q, &[n], out))
    }

    /// Partial derivatives of inverse dynamics at `(q, q̇, q̈)`, exact (tangent
    /// RNEA, not finite differences): `(dtau_dq, dtau_dqd)`, each (n, n) or
    /// (N, n, n) with `[.., i, j] = ∂τ_i/∂x_j`. `∂τ/∂q̈` is
    /// [`mass_matrix`](Self::mass_matrix).
    fn rnea_derivatives<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
    ) -> PyResult<(Array<'py>, Array<'py>)> {
        let n = self.model.dof();
        let q = self.states("q", q)?;
        let qd = self.states("qd", qd)?;
        let qdd = self.states("qdd", qdd)?;
        check_same_batch(&q, &qd, "qd")?;
        check_same_batch(&q, &qdd, "qdd")?;
        let nn = n * n;
        let both = self.map_states_with(
            py,
            "rnea_derivatives",
            &q,
            2 * nn,
            |model| {
                let tangent = algorithm::RneaTangent::new(model);
                (
                    tangent,
                    vec![0.0; n],
                    DMatrix::zeros(n, n),
                    DMatrix::zeros(n, n),
                )
            },
            |model, (data, (tangent, tau, by_q, by_qd)), k, qk, out| {
                algorithm::rnea_partials(
                    model,
                    data,
                    tangent,
                    qk,
                    qd.row(k, n),
                    qdd.row(k, n),
                    tau,
                    by_q,
                    by_qd,
                )?;
                // nalgebra stores column-major; numpy wants row-major.
                let (first, second) = out.split_at_mut(nn);
                first.copy_from_slice(by_q.transpose().as_slice());
                second.copy_from_slice(by_qd.transpose().as_slice());
                Ok(())
            },
        )?;
        let (mut by_q, mut by_qd) = (
            Vec::with_capacity(q.count * nn),
            Vec::with_capacity(q.count * nn),
        );
        // A 0-DOF robot has empty matrices (and `chunks(0)` would panic).
        if nn > 0 {
            for state in both.chunks(2 * nn) {
                by_q.extend_from_slice(&state[..nn]);
                by_qd.extend_from_slice(&state[nn..]);
            }
        }
        Ok((
            output(py, &q, &[n, n], by_q),
            output(py, &q, &[n, n], by_qd),
        ))
    }

    /// Time-optimal rest-to-rest motion along the straight joint-space
    /// segment `q_start → q_end` under the torque limits (TOPP by
    /// reachability on `grid_points` points, torques re-checked at
    /// `check_per_interval` times per grid interval, 0 for none; the limits
    /// imposed on both sides of every grid point with
    /// `discretisation="interpolation"`, the default, or at each grid point
    /// only with `"collocation"`, toppra's two schemes). Returns a
    /// dict: `duration`, the grid `s`, `sd` (path speed there), `sdd` (per
    /// interval), `t_grid`, `torque_ratio` (dense re-check), `limit_scale`,
    /// and the motion sampled every `dt` seconds: `t`, `q`, `qd`, `qdd`, `tau`.
    #[pyo3(
        signature = (q_start, q_end, *, grid_points=None, check_per_interval=None, dt=0.001, discretisation="interpolation"),
        text_signature = "($self, q_start, q_end, *, grid_points=100, check_per_interval=10, dt=0.001, discretisation='interpolation')"
    )]
    fn time_optimal_line<'py>(
        &self,
        py: Python<'py>,
        q_start: &Bound<'py, PyAny>,
        q_end: &Bound<'py, PyAny>,
        grid_points: Option<&Bound<'py, PyAny>>,
        check_per_interval: Option<&Bound<'py, PyAny>>,
        dt: f64,
        discretisation: &str,
    ) -> PyResult<Bound<'py, PyDict>> {
        use adjconf::planning::MAX_TRAJECTORY_SAMPLES;
        use adjconf::trajectory::{
            time_optimal_cancellable, Discretisation, StraightPath, ToppSettings,
        };
        let discretisation = match discretisation {
            "interpolation" => Discretisation::Interpolation,
            "collocation" => Discretisation::Collocation,
            other => {
                return Err(to_py_err(Error::invalid(
                    "discretisation",
                    format!("must be \"interpolation\" or \"collocation\", got {other:?}"),
                )))
            }
        };
        use numpy::IntoPyArray;
        let n = self.model.dof();
        let q0 = read_vector("q_start", &as_array("q_start", q_start)?, n)?;
        let q1 = read_vector("q_end", &as_array("q_end", q_end)?, n)?;
        // A motion the joints cannot make is no answer, however fast.
        self.model.check_within_limits("q_start", &q0, 0.0).py()?;
        self.model.check_within_limits("q_end", &q1, 0.0).py()?;
        check_positive("dt", dt).py()?;
        let defaults = ToppSettings::default();
        let settings = ToppSettings {
            grid_points: grid_points
                .map(|v| read_count("grid_points", v))
                .transpose()?
                .unwrap_or(defaults.grid_points),
            check_per_interval: check_per_interval
                .map(|v| read_count("check_per_interval", v))
                .transpose()?
                .unwrap_or(defaults.check_per_interval),
            discretisation,
            ..defaults
        };
        let model = &*self.model;
        let (timing, samples) = run_cancellable(py, "time_optimal_line", |cancel| {
            let path = StraightPath::new(model, &q0, &q1)?;
            let mut data = Data::new(model);
            let timing = time_optimal_cancellable(model, &mut data, &path, &settings, cancel)?;
            // The sample count is checked before the arrays are allocated.
            let steps = (timing.duration() / dt).ceil();
            if steps.is_nan() || steps >= MAX_TRAJECTORY_SAMPLES as f64 {
                return Err(Error::invalid(
                    "dt",
                    format!(
                        "{dt} s over {:.4} s would give more than {MAX_TRAJECTORY_SAMPLES} samples",
                        timing.duration()
                    ),
                ));
            }
            let count = steps as usize + 1;
            let mut rows = [(); 5].map(|_| Vec::with_capacity(count * n));
            let (mut q, mut qd, mut qdd, mut tau) =
                (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            for k in 0..count {
                if k % 4096 == 0 {
                    cancel.check("time_optimal_line")?;
                }
                let t = (k as f64 * dt).min(timing.duration());
                timing.state(&path, t, &mut q, &mut qd, &mut qdd);
                algorithm::rnea(model, &mut data, &q, &qd, &qdd, &mut tau)?;
                rows[0].push(t);
                rows[1].extend_from_slice(&q);
                rows[2].extend_from_slice(&qd);
                rows[3].extend_from_slice(&qdd);
                rows[4].extend_from_slice(&tau);
            }
            Ok((timing, (count, rows)))
        })?;
        let (count, [t, q, qd, qdd, tau]) = samples;
        let d = PyDict::new(py);
        d.set_item("duration", timing.duration())?;
        d.set_item("torque_ratio", timing.torque_ratio)?;
        d.set_item("limit_scale", timing.limit_scale)?;
        d.set_item("s", timing.s.into_pyarray(py))?;
        d.set_item("sd", timing.sd.into_pyarray(py))?;
        d.set_item("sdd", timing.sdd.into_pyarray(py))?;
        d.set_item("t_grid", timing.t.into_pyarray(py))?;
        d.set_item("t", t.into_pyarray(py))?;
        for (key, values) in [("q", q), ("qd", qd), ("qdd", qdd), ("tau", tau)] {
            let array = numpy::ndarray::Array2::from_shape_vec((count, n), values)
                .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
            d.set_item(key, array.into_pyarray(py))?;
        }
        Ok(d)
    }

    /// Gravity torque g(q): (n,) or (N, n).
    fn gravity<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = self.model.dof();
        let q = self.states("q", q)?;
        let out = self.map_states(py, "gravity", &q, n, |model, data, _, qk, out| {
            algorithm::gravity_torque(model, data, qk, out)
        })?;
        Ok(output(py, &q, &[n], out))
    }

    /// Mass matrix M(q): (n, n) or (N, n, n).
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = self.model.dof();
        let q = self.states("q", q)?;
        let out = self.map_states(py, "mass_matrix", &q, n * n, |model, data, _, qk, out| {
            let mut m = DMatrix::zeros(n, n);
            algorithm::mass_matrix(model, data, qk, &mut m)?;
            // Symmetric, so column-major storage is also row-major.
            out.copy_from_slice(m.as_slice());
            Ok(())
        })?;
        Ok(output(py, &q, &[n, n], out))
    }

    /// Centre of mass of the moving links: (3,) or (N, 3).
    fn com<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let q = self.states("q", q)?;
        let out = self.map_states(py, "com", &q, 3, |model, data, _, qk, out| {
            out.copy_from_slice(algorithm::center_of_mass(model, data, qk)?.as_slice());
            Ok(())
        })?;
        Ok(output(py, &q, &[3], out))
    }

    /// Jacobian of the centre of mass: (3, n) or (N, 3, n).
    fn com_jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = self.model.dof();
        let q = self.states("q", q)?;
        let out = self.map_states(py, "com_jacobian", &q, 3 * n, |model, data, _, qk, out| {
            let mut jac = Matrix3xX::zeros(n);
            algorithm::com_jacobian(model, data, qk, &mut jac)?;
            write_row_major(&jac, out);
            Ok(())
        })?;
        Ok(output(py, &q, &[3, n], out))
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot(name={:?}, dof={})",
            self.model.name,
            self.model.dof()
        )
    }
}

fn write_row_major(jac: &Matrix3xX<f64>, out: &mut [f64]) {
    let n = jac.ncols();
    for r in 0..3 {
        for c in 0..n {
            out[r * n + c] = jac[(r, c)];
        }
    }
}

fn pairs<'py>(py: Python<'py>, n: usize, values: Vec<f64>) -> Bound<'py, PyArrayDyn<f64>> {
    let one = States {
        values: Vec::new(),
        count: 1,
        batched: false,
    };
    output(py, &one, &[n, 2], values)
}

/// Adds the robot class to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Robot>()
}
