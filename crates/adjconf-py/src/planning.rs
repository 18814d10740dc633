//! Adjacent-configuration planning from Python: `Scenario.adjacent`,
//! `Scenario.plan` and the `Plan` result.

use crate::arrays::{as_array, read_vector};
use crate::cancel::run_cancellable;
use crate::errors::{to_py_err, IntoPyResult};
use crate::scenario::Scenario;
use adjconf::model::Model;
use adjconf::planning::{
    self, solve_adjacent, EdgeKind, Neighbourhood, PlanTask, StepContext, StepResult,
    TrajectoryKind,
};
use adjconf::Error;
use nalgebra::Vector3;
use numpy::ndarray::{Array1, Array2};
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::io::Write;
use std::sync::Arc;

/// The scenario's task with `options` applied: every option but
/// `progress` is a key of the TOML `[task]` or `[solver]` section (or
/// `fastest`), parsed and checked by the scenario file's own code, so an
/// option is accepted or rejected exactly as the same key in a file and
/// errors name it as the file does (`task.margin`, `solver.tolerance`).
/// Returns the task and whether to draw a progress bar.
fn task_with_options(
    scenario: &Scenario,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<(PlanTask, bool)> {
    let mut progress = false;
    let mut table = adjconf::scenario::values::Table::new();
    if let Some(options) = options {
        let options = options.copy()?;
        // The one option that is not the scenario's: how the call reports.
        if let Some(value) = options.get_item("progress")? {
            progress = value
                .extract()
                .map_err(|_| pyo3::exceptions::PyTypeError::new_err("progress: must be a bool"))?;
            options.del_item("progress")?;
        }
        table = table_of(&options)?;
    }
    let task = scenario.inner.plan_task_with(table).py()?;
    Ok((task, progress))
}

/// The options as a scenario table, an option named by its TOML key path.
fn table_of(options: &Bound<'_, PyDict>) -> PyResult<adjconf::scenario::values::Table> {
    let mut table = adjconf::scenario::values::Table::new();
    for (key, value) in options.iter() {
        let key: String = key.extract()?;
        let section = if key == adjconf::scenario::values::FASTEST_KEY {
            ""
        } else if adjconf::scenario::values::SOLVER_KEYS.contains(&key.as_str()) {
            "solver."
        } else {
            "task."
        };
        let value = crate::values::to_value(&format!("{section}{key}"), &value)?;
        table.insert(key, value);
    }
    Ok(table)
}

/// Draws `[#####.....] level k of about K, N attempts` on stderr. `K` is
/// the number of levels of the same grid without obstacles: blocked nodes
/// can end the expansion earlier or make it take detours (more levels), so
/// the bar is an estimate and the counts are what was done. It is redrawn
/// inside large levels too (every 64 attempts).
fn progress_bar(levels: usize) -> impl Fn(usize, usize) + Sync {
    move |level: usize, attempts: usize| {
        let done = (level + 1).min(levels);
        let width = 30;
        let filled = width * done / levels.max(1);
        let mut err = std::io::stderr().lock();
        let _ = write!(
            err,
            "\r[{}{}] level {} of about {}, {} attempts",
            "#".repeat(filled),
            ".".repeat(width - filled),
            level + 1,
            levels,
            attempts
        );
        let _ = err.flush();
    }
}

fn step_dict<'py>(py: Python<'py>, r: &StepResult) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("q", r.q.clone().into_pyarray(py))?;
    d.set_item("t", r.time)?;
    d.set_item("objective", r.objective)?;
    d.set_item("status", r.status.to_string())?;
    d.set_item("converged", r.converged())?;
    d.set_item("failure", (!r.converged()).then(|| r.status.kind()))?;
    d.set_item("iterations", r.iterations)?;
    d.set_item("seconds", r.seconds)?;
    d.set_item("torque_ratio", r.torque_ratio)?;
    d.set_item("clearance", r.clearance)?;
    Ok(d)
}

#[pymethods]
impl Scenario {
    /// One adjacent-configuration solve from `q_from` towards the
    /// workspace point `target` (SPEC §3). Returns a dict: `q`, `t`,
    /// `objective`, `status`, `converged`, `iterations`, `seconds`,
    /// `torque_ratio`, `clearance`. Options as in the TOML `[task]` and
    /// `[solver]` sections.
    #[pyo3(signature = (q_from, target, **options))]
    fn adjacent<'py>(
        &self,
        py: Python<'py>,
        q_from: &Bound<'py, PyAny>,
        target: &Bound<'py, PyAny>,
        options: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (task, _) = task_with_options(self, options)?;
        let q_from = self.configuration("q_from", q_from)?;
        let target =
            Vector3::from_column_slice(&read_vector("target", &as_array("target", target)?, 3)?);
        let model = &self.inner.model;
        let scene = (!self.inner.obstacles.is_empty()).then_some(&self.scene);
        let result = run_cancellable(py, "adjacent", |_| {
            let ctx = StepContext::new(model, scene, task.step.clone())?;
            solve_adjacent(&ctx, &q_from, &target, &task.goal)
        })?;
        step_dict(py, &result)
    }

    /// The `[cm_task]` section as a dict (`start`, `goal_point`,
    /// `goal_parity`, `duration`), or `None`.
    #[getter]
    fn cm_task<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(t) = &self.inner.cm_task else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("start", t.start.to_vec())?;
        d.set_item("goal_point", t.goal_point.to_vec())?;
        d.set_item("goal_parity", t.goal_parity.name())?;
        d.set_item("duration", t.duration)?;
        Ok(Some(d))
    }

    /// The planar 2R robot's parameters (`lengths`, `masses`, `com`,
    /// `inertias`, `link_radius`, and `tau_max` when `[robot]` gives
    /// torque limits) when the robot is one, else `None`.
    #[getter]
    fn planar2r<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let m = &self.inner.model;
        if m.dof() != 2 || m.name != "planar2r" {
            return Ok(None);
        }
        // Standard DH frames {1}, {2} sit at the links' distal ends: `a` is the
        // length and the centre of mass lies at x = lc − l in that frame.
        let lengths: Vec<f64> = m.joints.iter().map(|j| j.after.translation.x).collect();
        let masses: Vec<f64> = m.bodies[1..].iter().map(|b| b.inertia.mass).collect();
        let com: Vec<f64> = m.bodies[1..]
            .iter()
            .zip(&lengths)
            .map(|(b, l)| l + b.inertia.com.x)
            .collect();
        let inertias: Vec<f64> = m.bodies[1..]
            .iter()
            .map(|b| b.inertia.rotational[(2, 2)])
            .collect();
        let radius = m
            .capsules
            .iter()
            .chain(&self.inner.link_segments)
            .map(|c| c.radius)
            .fold(0.0, f64::max);
        let d = PyDict::new(py);
        d.set_item("lengths", lengths)?;
        d.set_item("masses", masses)?;
        d.set_item("com", com)?;
        d.set_item("inertias", inertias)?;
        d.set_item("link_radius", radius)?;
        // `tau_max` of `[robot]`, when every joint has a finite limit.
        let tau_max: Vec<f64> = m.joints.iter().map(|j| j.torque_limits[1]).collect();
        if tau_max.iter().all(|t| t.is_finite()) {
            d.set_item("tau_max", tau_max)?;
        }
        Ok(Some(d))
    }

    /// Plans the scenario's task (SPEC §3–4) with the GIL released and
    /// returns a `Plan`. Options as in the TOML `[task]` and `[solver]`
    /// sections, plus `progress=True` for a progress bar on stderr.
    #[pyo3(signature = (**options))]
    fn plan(&self, py: Python<'_>, options: Option<&Bound<'_, PyDict>>) -> PyResult<Plan> {
        let (task, progress) = task_with_options(self, options)?;
        let model = &self.inner.model;
        let scene = (!self.inner.obstacles.is_empty()).then_some(&self.scene);
        // BFS levels of the free grid: the lattice distance to the far corner.
        let levels: usize = match task.neighbourhood {
            Neighbourhood::Six => task.cells.iter().sum::<usize>(),
            Neighbourhood::TwentySix => task.cells.iter().copied().max().unwrap_or(0),
        } + 1;
        let bar = progress_bar(levels);
        let quiet = |_: usize, _: usize| {};
        let report: &(dyn Fn(usize, usize) + Sync) = if progress { &bar } else { &quiet };
        let result = run_cancellable(py, "plan", |cancel| {
            planning::plan_cancellable(model, scene, &task, report, cancel)
        });
        if progress {
            eprintln!();
        }
        Ok(Plan {
            inner: result?,
            model: Arc::new(model.clone()),
            name: self.inner.name.clone(),
        })
    }
}

/// The result of `Scenario.plan`: the configured nodes, the graph, the
/// minimum-time path and the report (the seed's Table 2 and more).
#[pyclass(name = "Plan", module = "adjconf", frozen)]
pub struct Plan {
    inner: planning::Plan,
    model: Arc<Model>,
    name: String,
}

impl Plan {
    fn configured(&self) -> Vec<usize> {
        (0..self.inner.space.configurations.len())
            .filter(|&i| self.inner.space.configurations[i].is_some())
            .collect()
    }
}

#[pymethods]
impl Plan {
    /// The scenario's name.
    #[getter]
    fn name(&self) -> String {
        self.name.clone()
    }

    /// The report: a dict with `attempts`, `converged`,
    /// `convergence_percent`, `mean_motion_time`, `mean_solve_seconds`,
    /// `nodes_configured`, `goal_reached`, `connections`,
    /// `planning_seconds`, `solves_per_second`, `path_time` (the chain of
    /// rest-to-rest cubics), `smoothed_path_time`, `smoothing_used`,
    /// `smoothing_status`, `smoothing_seconds` and more.
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = serde_json::to_string(&self.inner.report).map_err(|e| {
            to_py_err(Error::Solver {
                reason: e.to_string(),
            })
        })?;
        py.import("json")?.call_method1("loads", (text,))
    }

    /// Node numbers of the configured nodes, shape (K,).
    #[getter]
    fn node_numbers<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<usize>> {
        Array1::from(self.configured()).into_pyarray(py)
    }

    /// Grid indices `(i, j, k)` of the configured nodes, shape (K, 3).
    #[getter]
    fn nodes<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<usize>> {
        let nodes = self.configured();
        Array2::from_shape_fn((nodes.len(), 3), |(r, c)| {
            self.inner.space.grid.indices(nodes[r])[c]
        })
        .into_pyarray(py)
    }

    /// Workspace points of the configured nodes, shape (K, 3).
    #[getter]
    fn node_points<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<f64>> {
        let nodes = self.configured();
        Array2::from_shape_fn((nodes.len(), 3), |(r, c)| {
            self.inner.space.grid.point(nodes[r])[c]
        })
        .into_pyarray(py)
    }

    /// Every lattice point, shape (nodes, 3), in node-number order.
    #[getter]
    fn grid_points<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<f64>> {
        let g = &self.inner.space.grid;
        Array2::from_shape_fn((g.node_count(), 3), |(r, c)| g.point(r)[c]).into_pyarray(py)
    }

    /// Configurations of the configured nodes, shape (K, n), rows as `nodes`.
    #[getter]
    fn configurations<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<f64>> {
        let nodes = self.configured();
        let n = self.model.dof();
        Array2::from_shape_fn((nodes.len(), n), |(r, c)| {
            self.inner.space.configurations[nodes[r]]
                .as_ref()
                .map_or(f64::NAN, |q| q[c])
        })
        .into_pyarray(py)
    }

    /// Edges as tuples `(source, target, t, kind)` with node numbers and
    /// kind `"attempt"` or `"connection"`.
    #[getter]
    fn edges(&self) -> Vec<(usize, usize, f64, &'static str)> {
        self.inner
            .space
            .edges
            .iter()
            .map(|e| {
                (
                    e.from,
                    e.to,
                    e.time,
                    if e.kind == EdgeKind::Attempt {
                        "attempt"
                    } else {
                        "connection"
                    },
                )
            })
            .collect()
    }

    /// Every attempt: dicts with `from`, `to`, `level`, and the step result.
    #[getter]
    fn attempts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for a in &self.inner.space.attempts {
            let d = step_dict(py, &a.result)?;
            d.set_item("from", a.from)?;
            d.set_item("to", a.to)?;
            d.set_item("level", a.level)?;
            list.append(d)?;
        }
        Ok(list)
    }

    /// The minimum-time path as node numbers (empty when the goal was not reached).
    #[getter]
    fn path(&self) -> Vec<usize> {
        self.inner.path.clone().unwrap_or_default()
    }

    /// The path's configurations, shape (L, n).
    #[getter]
    fn path_configurations<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<f64>> {
        let configs = self.inner.path_configurations();
        let n = self.model.dof();
        Array2::from_shape_fn((configs.len(), n), |(r, c)| configs[r][c]).into_pyarray(py)
    }

    /// The time of each path edge, shape (L − 1,).
    #[getter]
    fn path_edge_times<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        self.inner.path_edge_times.clone().into_pyarray(py)
    }

    /// One of the path's trajectories sampled at `t = 0, dt, 2·dt, …` and
    /// at its end: a dict of arrays `t` (N,), `q`, `qd`, `qdd`, `tau`
    /// (N, n). `kind="chain"` (the default): the chain of rest-to-rest
    /// cubics (SPEC §4 a); `"smoothed"`: the smoothed trajectory (§4 b), the
    /// C² spline when `report["smoothing_used"]`, else the chain itself
    /// (`report["smoothing_status"]` says why); `"fastest"`: the fastest
    /// trajectory (§4 c) when `report["fastest_used"]`, else the smoothed
    /// one (`report["fastest_status"]` says why). `smoothed=True` is kept
    /// as an alias of `kind="smoothed"`.
    #[pyo3(signature = (dt=0.005, kind=None, smoothed=None))]
    fn trajectory<'py>(
        &self,
        py: Python<'py>,
        dt: f64,
        kind: Option<&str>,
        smoothed: Option<bool>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let kind = match (kind, smoothed) {
            (Some(k), None) => k.parse::<TrajectoryKind>().py()?,
            (None, Some(true)) => TrajectoryKind::Smoothed,
            (None, Some(false) | None) => TrajectoryKind::Chain,
            (Some(_), Some(_)) => {
                return Err(to_py_err(Error::invalid(
                    "smoothed",
                    "give either kind= or its alias smoothed=, not both",
                )))
            }
        };
        let model = &*self.model;
        let plan = &self.inner;
        let traj = run_cancellable(py, "trajectory", |cancel| {
            plan.sampled_cancellable(model, kind, dt, cancel)
        })?;
        let n = model.dof();
        let rows = traj.t.len();
        let d = PyDict::new(py);
        d.set_item("t", traj.t.into_pyarray(py))?;
        for (key, v) in [
            ("q", traj.q),
            ("qd", traj.qd),
            ("qdd", traj.qdd),
            ("tau", traj.tau),
        ] {
            let a = Array2::from_shape_vec((rows, n), v).map_err(|e| {
                to_py_err(Error::Solver {
                    reason: e.to_string(),
                })
            })?;
            d.set_item(key, a.into_pyarray(py))?;
        }
        Ok(d)
    }

    /// The times at which the smoothed trajectory passes the path's
    /// configurations, shape (L,): the spline's knots, or the edge
    /// boundaries of the chain when the spline is not used.
    #[getter]
    fn smoothed_knot_times<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        self.inner.smoothed_knot_times().into_pyarray(py)
    }

    /// The smoothing of the path: a dict with `used`, `status`,
    /// `candidate_time` (the spline's time even when it is not used; NaN when
    /// it could not be timed), `torque_ratio` (its largest, on its check
    /// grid), `clearance` (its smallest along its whole length) and `seconds`.
    #[getter]
    fn smoothing<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.inner.smoothing;
        let d = PyDict::new(py);
        d.set_item("used", s.used())?;
        d.set_item("status", &s.status)?;
        d.set_item("candidate_time", s.candidate_time)?;
        d.set_item("torque_ratio", s.torque_ratio)?;
        d.set_item("clearance", s.clearance)?;
        d.set_item("seconds", s.seconds)?;
        Ok(d)
    }

    /// The fastest trajectory's stage: a dict with `used`, `status`,
    /// `candidate_time` (the best verified candidate's time even when it is
    /// not used; NaN when there was none), `shortcut` (indices of the path
    /// configurations the shortcut kept), `iterations` (SQP),
    /// `torque_ratio` and `clearance` (of the used trajectory, on its dense
    /// check) and `seconds`.
    #[getter]
    fn fastest<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let f = &self.inner.fastest;
        let d = PyDict::new(py);
        d.set_item("used", f.used())?;
        d.set_item("status", &f.status)?;
        d.set_item("candidate_time", f.candidate_time)?;
        d.set_item("shortcut", f.shortcut.clone())?;
        d.set_item("iterations", f.iterations)?;
        d.set_item("torque_ratio", f.torque_ratio)?;
        d.set_item("clearance", f.clearance)?;
        d.set_item("seconds", f.seconds)?;
        Ok(d)
    }

    /// Plots the path (joint positions, velocities, accelerations, torques)
    /// and the grid in 3D; see `adjconf.plot.plan_figures`.
    #[pyo3(signature = (**kwargs))]
    fn plot<'py>(
        slf: &Bound<'py, Self>,
        kwargs: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let py = slf.py();
        py.import("adjconf.plot")?
            .getattr("plan_figures")?
            .call((slf,), kwargs)
    }

    fn __repr__(&self) -> String {
        let r = &self.inner.report;
        format!(
            "Plan({:?}: {}/{} attempts converged, goal reached: {}, path time {:.4} s, smoothed {:.4} s, fastest {:.4} s)",
            self.name,
            r.converged,
            r.attempts,
            r.goal_reached,
            r.path_time,
            r.smoothed_path_time,
            r.fastest_time
        )
    }
}

/// Adds the `Plan` class.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Plan>()
}
