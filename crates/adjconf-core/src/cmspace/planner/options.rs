//! The planner's options and their checks.

use crate::error::{check_count, check_each_positive, check_nonnegative, Error, Result};

/// Most grid nodes per axis of the CM maps: each map holds `grid²`
/// clearances, one collision query each.
const MAX_GRID: usize = 2001;
/// Most output samples of a strategy (each a row of nine arrays).
const MAX_SAMPLES: usize = 100_001;
/// Most samples of the dense re-check (each an inverse-kinematics and
/// collision query per strategy).
const MAX_CHECK_SAMPLES: usize = 1_000_001;
/// Most path samples inside the optimisation: each SQP iteration
/// evaluates all of them with their derivatives.
const MAX_OPT_SAMPLES: usize = 1_000;
/// Most SQP starts per strategy and iterations per start.
const MAX_STARTS: usize = 100;
/// Most SQP iterations per start.
const MAX_BUDGET: usize = 10_000;
/// Most points of a strategy's scan grid (the product of `scan`).
const MAX_SCAN_POINTS: usize = 10_000_000;

/// Options of [`super::plan`].
#[derive(Debug, Clone, PartialEq)]
pub struct CmOptions {
    /// Grid nodes per axis of the CM maps.
    pub grid: usize,
    /// Output samples over the motion (the junctions are added).
    pub samples: usize,
    /// Samples of the dense collision re-check on the robot.
    pub check_samples: usize,
    /// Path samples per sub-path inside the optimisation (and of the
    /// scan's feasibility test).
    pub opt_samples: usize,
    /// Distinct grid points of the scan refined by the SQP, per strategy.
    pub starts: usize,
    /// Iteration limit of each SQP solve of the refinement.
    pub budget: usize,
    /// The scan grid of a boundary strategy: values of the time to `C`,
    /// of `C`'s polar angle over the whole circle (only the collision-free
    /// ones are scanned) and of the signed tangent speed.
    pub scan: [usize; 3],
    /// Keep a single CM map: the planner never changes parity, so only the
    /// strategy that stays in the start's parity is tried and a goal of the
    /// other parity is reported infeasible (the planner the seed warns of).
    pub single_map: bool,
    /// Clearance accepted as contact (m): the goal may touch an obstacle.
    pub contact_tolerance: f64,
    /// Smallest radial CM acceleration `|r̈|` (m/s²) away from the boundary
    /// at the crossing point `C`. The path must curve away from the
    /// boundary; at `r̈ = 0` the joint accelerations would be unbounded.
    pub crossing_radial_acceleration: f64,
    /// Make the joint velocities continuous through the boundary point `C`:
    /// the radial CM acceleration must be continuous there (and not switch
    /// next to it), since the joint velocities at `C` follow from it. The
    /// bang-bang paths of the seed leave it free, so by default `q̇` jumps
    /// by a finite amount at `C`; asking for continuity costs peak force
    /// (docs/cmspace.md).
    pub continuous_crossing: bool,
    /// Distance (m) the path keeps from both singular circles away from
    /// the crossing point `C`: the CM may come closer than this only on
    /// the one approach that ends at `C` (and leaves from it). Near a
    /// singular circle `J_c` is nearly singular, and a path passing close
    /// to it asks for joint velocities and accelerations no motor gives.
    /// Capped at half the start's and the goal's own distance to the
    /// circles; 0 switches it off.
    pub singular_margin: f64,
    /// Symmetric joint torque limits `|τ_j| ≤ torque_limits[j]` (N·m),
    /// imposed on the robot's inverse dynamics along the path; `None`: no
    /// limit.
    pub torque_limits: Option<[f64; 2]>,
}

impl Default for CmOptions {
    fn default() -> Self {
        CmOptions {
            grid: 121,
            samples: 401,
            check_samples: 4001,
            opt_samples: 24,
            starts: 3,
            budget: 50,
            scan: [40, 180, 48],
            single_map: false,
            contact_tolerance: 1e-9,
            crossing_radial_acceleration: 0.5,
            continuous_crossing: false,
            singular_margin: 0.02,
            torque_limits: None,
        }
    }
}

impl CmOptions {
    /// Checks the options; errors name the field.
    pub fn validate(&self) -> Result<()> {
        self.validate_counts()?;
        self.validate_values()
    }

    /// Both ends of every count, before the planner allocates anything
    /// from them.
    fn validate_counts(&self) -> Result<()> {
        let work = "the planner's memory and run time grow with it";
        check_count(
            "options.grid",
            self.grid,
            8,
            MAX_GRID,
            "the maps hold grid² clearances each",
        )?;
        for (what, v, min, max) in [
            ("options.samples", self.samples, 2, MAX_SAMPLES),
            (
                "options.check_samples",
                self.check_samples,
                2,
                MAX_CHECK_SAMPLES,
            ),
            ("options.opt_samples", self.opt_samples, 4, MAX_OPT_SAMPLES),
            ("options.starts", self.starts, 1, MAX_STARTS),
            ("options.budget", self.budget, 1, MAX_BUDGET),
        ] {
            check_count(what, v, min, max, work)?;
        }
        for (k, min) in [2, 8, 2].into_iter().enumerate() {
            check_count(
                &format!("options.scan[{k}]"),
                self.scan[k],
                min,
                usize::MAX,
                work,
            )?;
        }
        let points = self
            .scan
            .iter()
            .try_fold(1usize, |acc, &v| acc.checked_mul(v))
            .unwrap_or(usize::MAX);
        if points > MAX_SCAN_POINTS {
            return Err(Error::invalid(
                "options.scan",
                format!(
                    "{:?} is {points} scan points, more than {MAX_SCAN_POINTS} (each is a path evaluation)",
                    self.scan
                ),
            ));
        }
        Ok(())
    }

    /// The real-valued options: finite, and not negative (torque limits
    /// positive).
    fn validate_values(&self) -> Result<()> {
        for (what, v) in [
            (
                "options.crossing_radial_acceleration",
                self.crossing_radial_acceleration,
            ),
            ("options.contact_tolerance", self.contact_tolerance),
            ("options.singular_margin", self.singular_margin),
        ] {
            check_nonnegative(what, v)?;
        }
        if let Some(limits) = self.torque_limits {
            check_each_positive("options.torque_limits", &limits)?;
        }
        Ok(())
    }
}
