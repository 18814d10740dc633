//! `adjconf.Scenario`: a loaded scenario file and its collision queries.

use crate::arrays::{as_array, read_vector};
use crate::errors::IntoPyResult;
use crate::robot::Robot;
use adjconf::algorithm::Data;
use adjconf::collision::{
    clearance, in_collision, motion_clearance, Clearances, MotionOptions, MotionProfile, Obstacle,
    Scene,
};
use adjconf::scenario;
use numpy::ndarray::{Array1, Array2};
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

    /// All clearances at `q`, GIL released.
    fn compute(&self, py: Python<'_>, q: &[f64]) -> PyResult<Clearances> {
        let (model, scene) = (&self.inner.model, &self.scene);
        py.detach(|| {
            let mut data = Data::new(model);
            let mut out = Clearances::new(scene);
            clearance(model, &mut data, scene, q, &mut out).map(|_| out)
        })
        .py()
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
        let q = self.configuration("q", q)?;
        let out = self.compute(py, &q)?;
        let p = out.pairs.len();
        let rows = |f: &dyn Fn(&adjconf::collision::PairClearance) -> [f64; 3]| {
            let v: Vec<f64> = out.pairs.iter().flat_map(f).collect();
            Array2::from_shape_vec((p, 3), v).expect("P rows of 3")
        };
        let d = PyDict::new(py);
        d.set_item(
            "distance",
            Array1::from_iter(out.pairs.iter().map(|c| c.distance)).into_pyarray(py),
        )?;
        d.set_item(
            "capsule",
            Array1::from_iter(out.pairs.iter().map(|c| c.part as i64)).into_pyarray(py),
        )?;
        d.set_item(
            "obstacle",
            Array1::from_iter(out.pairs.iter().map(|c| c.obstacle as i64)).into_pyarray(py),
        )?;
        d.set_item(
            "witness_robot",
            rows(&|c| c.witness_robot.into()).into_pyarray(py),
        )?;
        d.set_item(
            "witness_obstacle",
            rows(&|c| c.witness_obstacle.into()).into_pyarray(py),
        )?;
        d.set_item("normal", rows(&|c| c.normal.into()).into_pyarray(py))?;
        Ok(d)
    }

    /// The gradient of every clearance with respect to `q`, shape `(P, n)`.
    fn clearance_gradient<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let q = self.configuration("q", q)?;
        let out = self.compute(py, &q)?;
        let (p, n) = (out.gradient.nrows(), out.gradient.ncols());
        let a = Array2::from_shape_fn((p, n), |(i, j)| out.gradient[(i, j)]);
        Ok(a.into_pyarray(py))
    }

    /// Whether `q` collides (some clearance below −1e-9 m; touching is not colliding).
    fn in_collision(&self, py: Python<'_>, q: &Bound<'_, PyAny>) -> PyResult<bool> {
        let q = self.configuration("q", q)?;
        let (model, scene) = (&self.inner.model, &self.scene);
        py.detach(|| in_collision(model, &mut Data::new(model), scene, &q))
            .py()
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
        let m = py
            .detach(|| {
                motion_clearance(
                    model,
                    &mut Data::new(model),
                    scene,
                    &q0,
                    &q1,
                    profile,
                    &options,
                )
            })
            .map_err(|e| match e {
                adjconf::Error::InvalidValue { what, reason } if what == "options.tolerance" => {
                    adjconf::Error::InvalidValue {
                        what: "tolerance".into(),
                        reason,
                    }
                }
                other => other,
            })
            .py()?;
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
