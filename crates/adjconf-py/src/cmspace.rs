//! `adjconf._core._cm_plan`: the centre-of-mass-space planner behind
//! `adjconf.cmspace.plan`.
//!
//! Takes plain arguments (numbers, vertex lists, option dict), runs
//! [`adjconf::cmspace::plan`] with the GIL released, and returns a dict of
//! numbers and numpy arrays that `python/adjconf/cmspace.py` wraps.

use crate::arrays::{as_array, read_count, read_vector};
use crate::cancel::run_cancellable;
use crate::errors::{to_py_err, IntoPyResult};
use adjconf::cmspace::{self, CmOptions, CmPlan, CmProblem, GoalParity, Parity};
use adjconf::collision::Polygon;
use adjconf::model::Planar2rParams;
use adjconf::Error;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// The keys of the `options` dict, as the fields of [`CmOptions`].
const OPTION_KEYS: &str = "grid, samples, check_samples, opt_samples, starts, budget, single_map, \
contact_tolerance, crossing_radial_acceleration, continuous_crossing, singular_margin, torque_limits, \
scan";

fn pairs<'py>(py: Python<'py>, rows: &[[f64; 2]]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    numpy::ndarray::Array2::from_shape_vec((rows.len(), 2), flat)
        .expect("rows of two")
        .into_pyarray(py)
}

/// The option `key`'s value as a `T`; a value of the wrong type is a
/// `TypeError` naming the key, as a bad value names it.
fn read<'py, T: FromPyObject<'py>>(key: &str, v: &Bound<'py, PyAny>, what: &str) -> PyResult<T> {
    v.extract()
        .map_err(|_| PyTypeError::new_err(format!("options.{key}: must be {what}")))
}

fn options_from(dict: Option<&Bound<'_, PyDict>>) -> PyResult<CmOptions> {
    let mut o = CmOptions::default();
    let Some(d) = dict else { return Ok(o) };
    for (k, v) in d.iter() {
        let key: String = k
            .extract()
            .map_err(|_| PyTypeError::new_err("options: keys must be strings"))?;
        let what = format!("options.{key}");
        match key.as_str() {
            "grid" => o.grid = read_count(&what, &v)?,
            "samples" => o.samples = read_count(&what, &v)?,
            "check_samples" => o.check_samples = read_count(&what, &v)?,
            "opt_samples" => o.opt_samples = read_count(&what, &v)?,
            "starts" => o.starts = read_count(&what, &v)?,
            "budget" => o.budget = read_count(&what, &v)?,
            "single_map" => o.single_map = read(&key, &v, "a bool")?,
            "contact_tolerance" => o.contact_tolerance = read(&key, &v, "a number")?,
            "crossing_radial_acceleration" => {
                o.crossing_radial_acceleration = read(&key, &v, "a number")?
            }
            "continuous_crossing" => o.continuous_crossing = read(&key, &v, "a bool")?,
            "singular_margin" => o.singular_margin = read(&key, &v, "a number")?,
            "torque_limits" => {
                o.torque_limits = read(&key, &v, "None or two numbers (N·m)")?;
            }
            "scan" => {
                let items: Vec<Bound<'_, PyAny>> = v
                    .try_iter()
                    .and_then(|it| it.collect())
                    .map_err(|_| PyTypeError::new_err("options.scan: must be three integers"))?;
                if items.len() != 3 {
                    return Err(to_py_err(Error::SizeMismatch {
                        what: "options.scan".into(),
                        expected: 3,
                        got: items.len(),
                    }));
                }
                for (k, item) in items.iter().enumerate() {
                    o.scan[k] = read_count(&format!("options.scan[{k}]"), item)?;
                }
            }
            other => {
                return Err(to_py_err(Error::UnknownName {
                    what: "option".into(),
                    name: other.into(),
                    hint: format!("; options are {OPTION_KEYS}"),
                }))
            }
        }
    }
    Ok(o)
}

/// Reads an optional pair of numbers, naming `what` (as `masses[1]`) when
/// it is not two finite numbers.
fn read_pair(what: &str, v: Option<&Bound<'_, PyAny>>) -> PyResult<Option<[f64; 2]>> {
    v.map(|v| {
        let values = read_vector(what, &as_array(what, v)?, 2)?;
        Ok([values[0], values[1]])
    })
    .transpose()
}

fn plan_to_dict<'py>(py: Python<'py>, p: &CmPlan) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    let space = PyDict::new(py);
    space.set_item("L1", p.space.l1)?;
    space.set_item("L2", p.space.l2)?;
    space.set_item("total_mass", p.space.total_mass)?;
    space.set_item("inner_radius", p.space.inner_radius())?;
    space.set_item("outer_radius", p.space.outer_radius())?;
    space.set_item("lengths", p.space.params.lengths.to_vec())?;
    out.set_item("space", space)?;
    let maps = PyDict::new(py);
    let n = p.maps.x.len();
    maps.set_item("x", p.maps.x.clone().into_pyarray(py))?;
    maps.set_item("y", p.maps.y.clone().into_pyarray(py))?;
    for par in Parity::BOTH {
        let grid = numpy::ndarray::Array2::from_shape_vec(
            (p.maps.y.len(), n),
            p.maps.clearance[par.index()].clone(),
        )
        .expect("grid shape");
        maps.set_item(par.name(), grid.into_pyarray(py))?;
    }
    out.set_item("maps", maps)?;
    out.set_item("start", p.start.to_vec())?;
    out.set_item("start_cm", p.start_cm.to_vec())?;
    out.set_item("start_parity", p.start_parity.name())?;
    let goal = PyDict::new(py);
    for par in Parity::BOTH {
        let g = &p.goal[par.index()];
        let d = PyDict::new(py);
        d.set_item("q", g.q.to_vec())?;
        d.set_item("cm", g.cm.to_vec())?;
        d.set_item("clearance", g.clearance)?;
        goal.set_item(par.name(), d)?;
    }
    out.set_item("goal", goal)?;
    out.set_item("goal_parity", p.goal_parity.name())?;
    out.set_item("single_map", p.single_map)?;
    out.set_item("duration", p.duration)?;
    let strategies = PyList::empty(py);
    for s in &p.strategies {
        let d = PyDict::new(py);
        d.set_item("name", s.name())?;
        d.set_item("feasible", s.feasible)?;
        d.set_item("reason", s.reason.clone())?;
        d.set_item("peak_force", s.peak_force)?;
        d.set_item("peak_acceleration", s.peak_acceleration)?;
        d.set_item("segment_times", s.segment_times.clone())?;
        match &s.switch {
            Some(sw) => {
                let w = PyDict::new(py);
                w.set_item("boundary", sw.boundary.name())?;
                w.set_item("time", sw.time)?;
                w.set_item("point", sw.point.to_vec())?;
                w.set_item("tangent_speed", sw.tangent_speed)?;
                if let Some([before, after]) = s.crossing_joint_velocities {
                    w.set_item("qd_before", before.to_vec())?;
                    w.set_item("qd_after", after.to_vec())?;
                }
                d.set_item("switch", w)?;
            }
            None => d.set_item("switch", py.None())?,
        }
        let vias = PyList::empty(py);
        for v in &s.via_points {
            let w = PyDict::new(py);
            w.set_item("time", v.time)?;
            w.set_item("position", v.position.to_vec())?;
            w.set_item("velocity", v.velocity.to_vec())?;
            vias.append(w)?;
        }
        d.set_item("via_points", vias)?;
        d.set_item("min_clearance", s.min_clearance)?;
        d.set_item("free_variables", s.free_variables.clone())?;
        match &s.search {
            Some(r) => {
                let w = PyDict::new(py);
                w.set_item("variables", r.variables.to_vec())?;
                w.set_item("values", r.values.to_vec())?;
                w.set_item("steps", r.steps.to_vec())?;
                w.set_item("candidates", r.candidates)?;
                w.set_item("checked", r.checked)?;
                w.set_item("grid_peak_force", r.grid_peak_force)?;
                w.set_item("refined", r.refined)?;
                d.set_item("search", w)?;
            }
            None => d.set_item("search", py.None())?,
        }
        let sm = &s.samples;
        d.set_item("t", PyArray1::from_slice(py, &sm.t))?;
        d.set_item("cm", pairs(py, &sm.cm))?;
        d.set_item("cm_velocity", pairs(py, &sm.cm_velocity))?;
        d.set_item("cm_acceleration", pairs(py, &sm.cm_acceleration))?;
        d.set_item("q", pairs(py, &sm.q))?;
        d.set_item("qd", pairs(py, &sm.qd))?;
        d.set_item("qdd", pairs(py, &sm.qdd))?;
        d.set_item("tau", pairs(py, &sm.tau))?;
        let up: Vec<bool> = sm.parity.iter().map(|p| *p == Parity::ElbowUp).collect();
        d.set_item("elbow_up", up.into_pyarray(py))?;
        d.set_item("clearance", PyArray1::from_slice(py, &sm.clearance))?;
        strategies.append(d)?;
    }
    out.set_item("strategies", strategies)?;
    out.set_item("best", p.best)?;
    Ok(out)
}

/// Plans a CM-space task; see `adjconf.cmspace.plan`.
#[pyfunction]
#[pyo3(signature = (lengths, masses, com, obstacles, start, goal_point, goal_parity, duration, inertias=None, link_radius=0.0, options=None))]
fn _cm_plan<'py>(
    py: Python<'py>,
    lengths: &Bound<'py, PyAny>,
    masses: &Bound<'py, PyAny>,
    com: &Bound<'py, PyAny>,
    obstacles: Vec<Vec<[f64; 2]>>,
    start: &Bound<'py, PyAny>,
    goal_point: &Bound<'py, PyAny>,
    goal_parity: &str,
    duration: f64,
    inertias: Option<&Bound<'py, PyAny>>,
    link_radius: f64,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let need = |what: &str, v: &Bound<'py, PyAny>| -> PyResult<[f64; 2]> {
        Ok(read_pair(what, Some(v))?.expect("given"))
    };
    let obstacles = obstacles
        .iter()
        .enumerate()
        .map(|(i, v)| Polygon::new(&format!("obstacles[{i}]"), v))
        .collect::<adjconf::Result<Vec<_>>>()
        .py()?;
    let problem = CmProblem {
        params: Planar2rParams {
            lengths: need("lengths", lengths)?,
            masses: need("masses", masses)?,
            com: need("com", com)?,
            inertias: read_pair("inertias", inertias)?,
            link_radius,
        },
        obstacles,
        start: need("start", start)?,
        goal_point: need("goal_point", goal_point)?,
        goal_parity: GoalParity::from_name("goal_parity", goal_parity).py()?,
        duration,
    };
    let options = options_from(options)?;
    let plan = run_cancellable(py, "cmspace.plan", |cancel| {
        cmspace::plan_cancellable(&problem, &options, cancel)
    })?;
    plan_to_dict(py, &plan)
}

/// Adds the CM-space functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(_cm_plan, m)?)?;
    Ok(())
}
