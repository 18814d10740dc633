//! Scenario inputs given as values rather than as a file: the DH rows of
//! `Robot.from_dh` and the keyword options of `Scenario.plan` in the Python
//! API. They go through the same serde types ([`super::schema`]) and the
//! same checks (`load.rs`) as a TOML file, so both front doors accept and
//! reject the same inputs with the same key names.
//!
//! Naming rule: an error names the key path below the place the caller gave
//! the value. A file's DH row is `robot.joint[0]`; a value's is the
//! caller's `what` (`rows[0]`), and the part after it is the same
//! (`rows[0].mass` ↔ `robot.joint[0].mass`). A plan option is a key of
//! `[task]` or `[solver]` and is named as in the file (`task.margin`,
//! `solver.tolerance`).

use super::load::{self, dh_row, parse_value};
use super::schema::{JointEntry, SolverSection, TaskSection};
use super::{Scenario, TaskSpec};
use crate::error::{Error, Result};
use crate::model::DhRow;
use crate::planning::{Neighbourhood, PlanTask};

/// A value of the scenario schema, as a TOML file holds it (a number,
/// string, bool, array or table), and a table of them: what callers other
/// than a file build.
pub use toml::{Table, Value};

/// The keys of `[solver]` that a plan option may set; every other option
/// except [`FASTEST_KEY`] is a key of `[task]`.
pub const SOLVER_KEYS: [&str; 4] = ["max_iterations", "tolerance", "threads", "time_limit"];

/// The plan option that switches the fastest trajectory (SPEC §4 c) on or off.
pub const FASTEST_KEY: &str = "fastest";

/// DH rows given as an array of tables with the keys of `[[robot.joint]]`;
/// errors name `what[i].key`.
pub fn dh_rows(what: &str, rows: Value) -> Result<Vec<DhRow>> {
    let entries: Vec<JointEntry> = parse_value(what, what, rows)?;
    entries
        .iter()
        .enumerate()
        .map(|(i, j)| dh_row(&format!("{what}[{i}]"), j))
        .collect()
}

/// The `[task]` of a loaded scenario as the table a file would give.
fn task_table(t: &TaskSpec) -> Table {
    let floats = |v: &[f64]| Value::Array(v.iter().map(|x| Value::Float(*x)).collect());
    let mut table = Table::new();
    table.insert("start".into(), floats(&t.start));
    table.insert("goal".into(), floats(&t.goal));
    table.insert(
        "cells".into(),
        Value::Array(t.cells.iter().map(|c| Value::Integer(*c as i64)).collect()),
    );
    let neighbourhood = match t.neighbourhood {
        Neighbourhood::Six => 6,
        Neighbourhood::TwentySix => 26,
    };
    table.insert("neighbourhood".into(), Value::Integer(neighbourhood));
    let mut weights = Table::new();
    for (key, w) in [("a", t.weights.a), ("b", t.weights.b), ("c", t.weights.c)] {
        weights.insert(key.into(), Value::Float(w));
    }
    table.insert("weights".into(), Value::Table(weights));
    table.insert(
        "torque_samples".into(),
        Value::Integer(t.torque_samples as i64),
    );
    table.insert("margin".into(), Value::Float(t.margin));
    table.insert("r_min".into(), Value::Float(t.r_min));
    table
}

/// The scenario's `[solver]` as the table a file would give.
fn solver_table(scenario: &Scenario) -> Table {
    let s = &scenario.solver;
    let mut table = Table::new();
    table.insert(
        "max_iterations".into(),
        Value::Integer(s.max_iterations as i64),
    );
    table.insert("tolerance".into(), Value::Float(s.tolerance));
    table.insert("threads".into(), Value::Integer(s.threads as i64));
    if s.time_limit.is_finite() {
        table.insert("time_limit".into(), Value::Float(s.time_limit));
    }
    table
}

impl Scenario {
    /// The planner's task with `options` applied: a table whose keys are
    /// those of `[task]` and `[solver]` (each replacing the scenario's
    /// value; `weights` replaces only the weights it gives) plus
    /// [`FASTEST_KEY`]. The merged sections are parsed and checked exactly
    /// as a file's, start and goal poses and `r_min` included; an unknown
    /// key is an unknown key of `[task]`.
    pub fn plan_task_with(&self, options: Table) -> Result<PlanTask> {
        let spec = self
            .task
            .as_ref()
            .ok_or_else(|| Error::invalid("task", "the scenario has no [task] section"))?;
        if options.is_empty() {
            // The loaded task, checked when the file was.
            let plan = spec.plan_task(&self.solver);
            plan.validate()?;
            return Ok(plan);
        }
        let mut task_keys = task_table(spec);
        let mut solver_keys = solver_table(self);
        let mut fastest = None;
        for (key, value) in options {
            if key == FASTEST_KEY {
                fastest = Some(parse_value::<bool>("", FASTEST_KEY, value)?);
            } else if SOLVER_KEYS.contains(&key.as_str()) {
                solver_keys.insert(key, value);
            } else if let (Some(Value::Table(old)), Value::Table(new)) =
                (task_keys.get_mut("weights"), &value)
            {
                // Only the tables merge: any other value of `weights` is
                // left for the parser to reject.
                old.extend(new.clone());
            } else {
                task_keys.insert(key, value);
            }
        }
        let task: TaskSection = parse_value("task", "task", Value::Table(task_keys))?;
        let solver: SolverSection = parse_value("solver", "solver", Value::Table(solver_keys))?;
        let solver = load::solver(Some(&solver))?;
        let spec = load::task(&task, &self.model, &self.scene()?)?;
        let mut plan = spec.plan_task(&solver);
        if let Some(enabled) = fastest {
            plan.fastest.enabled = enabled;
        }
        plan.validate()?;
        Ok(plan)
    }
}
