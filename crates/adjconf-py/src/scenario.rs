//! `adjconf.Scenario`: a loaded scenario file and its collision queries.

use crate::arrays::{as_array, check_output_size, output, read_states, read_vector, States};
use crate::cancel::{guarded, run_cancellable};
use crate::errors::IntoPyResult;
use crate::robot::Robot;
use adjconf::algorithm::Data;
use adjconf::cancel::Cancel;
use adjconf::collision::{
    clearance, in_collision, motion_clearance, Clearances, MotionOptions, MotionProfile, Obstacle,
    Scene,
};
use adjconf::scenario;
use numpy::ndarray::{Array1, Array2, ArrayD, IxDyn};
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// A scenario: robot, obstacles and task, as read from a TOML file.
#[pyclass(name = "Scenario", module = "adjconf", frozen)]
pub struct Scenario {
    pub(crate) inner: scenario::Scenario,
    pub(crate) scene: Scene,
    pub(crate) robot: Robot,
}

impl Scenario {
    fn wrap(inner: scenario::Scenario) -> PyResult<Scenario> {
        let scene = inner.scene().py()?;
        let robot = Robot::from_model(inner.model.clone());
        Ok(Scenario {
            inner,
            scene,
            robot,
        })
    }

    pub(crate) fn configuration(&self, what: &str, q: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
        read_vector(what, &as_array(what, q)?, self.inner.model.dof())
    }

    /// Reads `q` as one configuration `(n,)` or a batch `(N, n)`.
    fn states(&self, what: &str, q: &Bound<'_, PyAny>) -> PyResult<States> {
        read_states(what, &as_array(what, q)?, self.inner.model.dof())
    }

    /// Runs `per_state(data, q_k, out)` over every state of `q` with the GIL
    /// released (polling for Ctrl-C on large batches); the results'
    /// size, `item` numbers per state, is checked before allocating.
    fn map_states<T: Send>(
        &self,
        py: Python<'_>,
        what: &str,
        q: &States,
        item: usize,
        per_state: impl Fn(&mut Data, &mut Clearances, &[f64]) -> adjconf::Result<T> + Send + Sync,
    ) -> PyResult<Vec<T>> {
        check_output_size("q", q.count, item)?;
        let (model, scene) = (&self.inner.model, &self.scene);
        let n = model.dof();
        let work = |cancel: &Cancel| -> adjconf::Result<Vec<T>> {
            let mut data = Data::new(model);
            let mut buffers = Clearances::new(scene);
            let mut out = Vec::with_capacity(q.count);
            for k in 0..q.count {
                if k % 256 == 0 {
                    cancel.check(what)?;
                }
                out.push(per_state(&mut data, &mut buffers, q.row(k, n))?);
            }
            Ok(out)
        };
        if q.count > 256 {
            run_cancellable(py, what, work)
        } else {
            guarded(py, what, || py.detach(|| work(&Cancel::new())).py())
        }
    }

    /// All clearances at each state of `q`.
    fn compute(&self, py: Python<'_>, what: &str, q: &States) -> PyResult<Vec<Clearances>> {
        let (model, scene) = (&self.inner.model, &self.scene);
        let item = scene.pair_count() * (10 + model.dof());
        self.map_states(py, what, q, item, |data, out, qk| {
            clearance(model, data, scene, qk, out)?;
            Ok(out.clone())
        })
    }
}

fn vec3<'py>(py: Python<'py>, v: &nalgebra::Vector3<f64>) -> Bound<'py, numpy::PyArray1<f64>> {
    v.as_slice().to_vec().into_pyarray(py)
}

fn obstacle_dict<'py>(py: Python<'py>, o: &Obstacle) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("kind", o.kind())?;
    match o {
        Obstacle::Sphere { center, radius } => {
            d.set_item("center", vec3(py, center))?;
            d.set_item("radius", radius)?;
        }
        Obstacle::Cylinder { from, to, radius } | Obstacle::Capsule { from, to, radius } => {
            d.set_item("from", vec3(py, from))?;
            d.set_item("to", vec3(py, to))?;
            d.set_item("radius", radius)?;
        }
        Obstacle::Plate {
            vertices,
            half_thickness,
        } => {
            let rows: Vec<f64> = vertices.iter().flat_map(|v| v.iter().copied()).collect();
            let a = Array2::from_shape_vec((3, 3), rows).expect("3 vertices of 3 coordinates");
            d.set_item("vertices", a.into_pyarray(py))?;
            d.set_item("half_thickness", half_thickness)?;
        }
        Obstacle::Box {
            center,
            half_extents,
            rpy,
        } => {
            d.set_item("center", vec3(py, center))?;
            d.set_item("half_extents", vec3(py, half_extents))?;
            d.set_item("rotation", rpy.to_vec().into_pyarray(py))?;
        }
        Obstacle::Polygon(p) => {
            let rows: Vec<f64> = p.vertices().iter().flat_map(|v| [v.x, v.y]).collect();
            let a = Array2::from_shape_vec((p.vertices().len(), 2), rows)
                .expect("vertices of 2 coordinates");
            d.set_item("vertices", a.into_pyarray(py))?;
        }
    }
    Ok(d)
}

#[pymethods]
impl Scenario {
    /// Reads a scenario file (paths inside it are relative to its folder).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Scenario> {
        Self::wrap(scenario::Scenario::from_path(&path).py()?)
    }

    /// Parses scenario text; `base_dir` resolves relative paths (a URDF).
    #[staticmethod]
    #[pyo3(signature = (text, base_dir=None))]
    fn from_toml(text: &str, base_dir: Option<PathBuf>) -> PyResult<Scenario> {
        Self::wrap(scenario::Scenario::from_toml_str(text, base_dir.as_deref()).py()?)
    }

    /// The benchmark scenarios shipped with the package: `{name: text}`.
    #[staticmethod]
    fn builtin(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        let d = PyDict::new(py);
        for (name, text) in scenario::builtin() {
            d.set_item(name, text)?;
        }
        Ok(d)
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// The robot (an `adjconf.Robot`).
    #[getter]
    fn robot(&self) -> Robot {
        self.robot.clone()
    }

    /// The obstacles in file order: dicts with `kind` and its parameters.
    #[getter]
    fn obstacles<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.inner
            .obstacles
            .iter()
            .map(|o| obstacle_dict(py, o))
            .collect()
    }

    /// Names of the collision parts (capsules in model order, bare link
    /// segments, boxes, then mesh hulls; URDF parts are `"<link>#<k>"`),
    /// indexing `clearances(q)["capsule"]`.
    #[getter]
    fn parts(&self) -> Vec<String> {
        self.scene.parts().iter().map(|p| p.name.clone()).collect()
    }

    /// The self-collision pairs `(part, other)` as part indices; pair
    /// `P·M + s` of `clearances(q)` is `self_pairs[s]` (its "obstacle"
    /// index is then `M + s`).
    #[getter]
    fn self_pairs(&self) -> Vec<(usize, usize)> {
        self.scene.self_pairs().to_vec()
    }

    /// What loading left out on request (`ignore_missing_meshes`) and other
    /// warnings of the robot import; plans report them too.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.inner.model.warnings.clone()
    }

    /// The signed clearance of every part × obstacle pair at `q` (shape
    /// `(n,)`): a dict of numpy arrays `distance` (P,), `capsule` (P,),
    /// `obstacle` (P,), `witness_robot` (P, 3), `witness_obstacle` (P, 3),
    /// `normal` (P, 3). Distances are negative on penetration; normals
    /// point from the robot to the obstacle.
    fn clearances<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let q = self.states("q", q)?;
        let all = self.compute(py, "clearances", &q)?;
        let p = self.scene.pair_count();
        let column = |f: &dyn Fn(&adjconf::collision::PairClearance) -> f64| -> Vec<f64> {
            all.iter().flat_map(|c| c.pairs.iter().map(f)).collect()
        };
        let rows = |f: &dyn Fn(&adjconf::collision::PairClearance) -> [f64; 3]| -> Vec<f64> {
            all.iter()
                .flat_map(|c| c.pairs.iter().flat_map(f))
                .collect()
        };
        let index = |f: &dyn Fn(&adjconf::collision::PairClearance) -> usize| {
            let v: Vec<i64> = all
                .iter()
                .flat_map(|c| c.pairs.iter().map(|x| f(x) as i64))
                .collect();
            let mut shape = if q.batched { vec![q.count] } else { vec![] };
            shape.push(p);
            ArrayD::from_shape_vec(IxDyn(&shape), v).expect("N x P indices")
        };
        let d = PyDict::new(py);
        d.set_item("distance", output(py, &q, &[p], column(&|c| c.distance)))?;
        d.set_item("capsule", index(&|c| c.part).into_pyarray(py))?;
        d.set_item("obstacle", index(&|c| c.obstacle).into_pyarray(py))?;
        d.set_item(
            "witness_robot",
            output(py, &q, &[p, 3], rows(&|c| c.witness_robot.into())),
        )?;
        d.set_item(
            "witness_obstacle",
            output(py, &q, &[p, 3], rows(&|c| c.witness_obstacle.into())),
        )?;
        d.set_item(
            "normal",
            output(py, &q, &[p, 3], rows(&|c| c.normal.into())),
        )?;
        Ok(d)
    }

    /// The gradient of every clearance with respect to `q`: shape `(P, n)`,
    /// or `(N, P, n)` for a batch `(N, n)`.
    fn clearance_gradient<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, numpy::PyArrayDyn<f64>>> {
        let q = self.states("q", q)?;
        let all = self.compute(py, "clearance_gradient", &q)?;
        let (p, n) = (self.scene.pair_count(), self.inner.model.dof());
        let values: Vec<f64> = all
            .iter()
            .flat_map(|c| (0..p).flat_map(move |i| (0..n).map(move |j| c.gradient[(i, j)])))
            .collect();
        Ok(output(py, &q, &[p, n], values))
    }

    /// Whether `q` collides (some clearance below −1e-9 m; touching is not
    /// colliding): a bool, or a bool array `(N,)` for a batch `(N, n)`.
    fn in_collision<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let q = self.states("q", q)?;
        let model = &self.inner.model;
        let scene = &self.scene;
        let hits = self.map_states(py, "in_collision", &q, 1, |data, _, qk| {
            in_collision(model, data, scene, qk)
        })?;
        if q.batched {
            Ok(Array1::from(hits).into_pyarray(py).into_any())
        } else {
            Ok(pyo3::types::PyBool::new(py, hits[0]).to_owned().into_any())
        }
    }

    /// The minimum clearance along the rest-to-rest cubic from `q0` to `q1`
    /// (or the straight segment, `profile="straight"`), by conservative
    /// advancement: a dict with `distance`, `s` (where it occurs), `capsule`,
    /// `obstacle` (None without pairs) and `poses` (poses evaluated). The
    /// true minimum is at most `tolerance` (m) below `distance`.
    #[pyo3(signature = (q0, q1, profile="cubic", tolerance=1e-4))]
    fn motion_clearance<'py>(
        &self,
        py: Python<'py>,
        q0: &Bound<'py, PyAny>,
        q1: &Bound<'py, PyAny>,
        profile: &str,
        tolerance: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let q0 = self.configuration("q0", q0)?;
        let q1 = self.configuration("q1", q1)?;
        let profile = match profile {
            "cubic" => MotionProfile::Cubic,
            "straight" => MotionProfile::Straight,
            other => {
                return Err(crate::errors::to_py_err(adjconf::Error::invalid(
                    "profile",
                    format!("must be 'cubic' or 'straight', got '{other}'"),
                )))
            }
        };
        let options = MotionOptions {
            tolerance,
            ..Default::default()
        };
        let (model, scene) = (&self.inner.model, &self.scene);
        let m = run_cancellable(py, "motion_clearance", |_| {
            let m = motion_clearance(
                model,
                &mut Data::new(model),
                scene,
                &q0,
                &q1,
                profile,
                &options,
            )
            .map_err(|e| match e {
                adjconf::Error::InvalidValue { what, reason } if what == "options.tolerance" => {
                    adjconf::Error::InvalidValue {
                        what: "tolerance".into(),
                        reason,
                    }
                }
                other => other,
            })?;
            // Stopping at the pose budget would report a distance whose
            // stated tolerance no longer holds.
            if !m.complete {
                return Err(adjconf::Error::invalid(
                    "tolerance",
                    format!(
                        "{tolerance} m needs more than {} poses along this motion: raise it",
                        options.max_poses
                    ),
                ));
            }
            Ok(m)
        })?;
        let d = PyDict::new(py);
        d.set_item("distance", m.distance)?;
        d.set_item("s", m.s)?;
        d.set_item("capsule", m.pair.map(|c| c.part))?;
        d.set_item("obstacle", m.pair.map(|c| c.obstacle))?;
        d.set_item("poses", m.poses)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, robot={:?}, obstacles={})",
            self.inner.name,
            self.inner.model.name,
            self.inner.obstacles.len()
        )
    }
}

/// Adds `Scenario` to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Scenario>()
}
