//! The SQP solver on the Hock–Schittkowski collection, on infeasible
//! problems, on random convex QPs against Clarabel, and on bad input.

use adjconf::optim::{ConstraintRef, HessianCorrection, Problem, Sqp, SqpSettings, SqpStatus};
use adjconf::Error;
use nalgebra::DMatrix;

#[path = "dual.rs"]
mod dual;
#[path = "hock_schittkowski.rs"]
mod hock_schittkowski;

use hock_schittkowski::{self as hsc, Hs};

fn solve(p: &Hs) -> adjconf::optim::SqpResult {
    Sqp::new(SqpSettings::default())
        .unwrap()
        .solve(p, &p.x0)
        .unwrap()
}

/// Solves from the published start and checks the published optimum:
/// `|f − f*| ≤ 1e-6 · max(1, |f*|)`, and the point where it is unique.
fn check_hs(p: Hs) {
    // the published optimum must be consistent with the problem as written
    if let Some(xs) = &p.x_star {
        let fx = p.value(xs);
        assert!(
            (fx - p.f_star).abs() <= 1e-5 * p.f_star.abs().max(1.0),
            "{}: f(x*) = {fx} vs f* = {}",
            p.name,
            p.f_star
        );
    }
    let r = solve(&p);
    assert_eq!(
        r.status,
        SqpStatus::Converged,
        "{}: {:?} after {} iterations, f = {}",
        p.name,
        r.status,
        r.iterations,
        r.objective
    );
    let tol = 1e-6 * p.f_star.abs().max(1.0);
    assert!(
        (r.objective - p.f_star).abs() <= tol,
        "{}: f = {} vs f* = {}",
        p.name,
        r.objective,
        p.f_star
    );
    assert!(
        r.max_violation <= 1e-7,
        "{}: violation {}",
        p.name,
        r.max_violation
    );
    if let Some(xs) = &p.x_star {
        let x_tol = x_tolerance(p.name);
        for (j, (a, b)) in r.x.iter().zip(xs).enumerate() {
            assert!(
                (a - b).abs() <= x_tol * b.abs().max(1.0),
                "{}: x[{j}] = {a} vs x*[{j}] = {b}",
                p.name
            );
        }
    }
}

/// How closely the point is checked. The published points have about 7
/// digits; where the objective is flat to high order at the solution the
/// point is determined only to about `(tolerance on f)^(1/order)`.
fn x_tolerance(name: &str) -> f64 {
    match name {
        // quartic / sextic terms such as (x2 − x3)⁴, (x5 − 1)⁶: f within 1e-12
        // of f* still leaves x off by up to ~1e-3
        "hs026" | "hs046" | "hs047" | "hs049" => 1e-2,
        _ => 1e-4,
    }
}

macro_rules! hs_tests {
    ($($name:ident),* $(,)?) => {$(
        #[test]
        fn $name() {
            check_hs(hsc::$name());
        }
    )*};
}

hs_tests!(
    hs001, hs002, hs003, hs004, hs005, hs006, hs007, hs008, hs009, hs010, hs011, hs012, hs014,
    hs015, hs021, hs022, hs023, hs026, hs027, hs028, hs029, hs032, hs035, hs038, hs039, hs040,
    hs042, hs043, hs044, hs046, hs047, hs048, hs049, hs050, hs051, hs052, hs060, hs065, hs071,
    hs076, hs077, hs078, hs079, hs100, hs110,
);

/// Prints the results table of docs/optim.md (`cargo test … -- --nocapture hs_table`).
#[test]
fn hs_table() {
    for p in hsc::all() {
        let r = solve(&p);
        println!(
            "| {} | {} | {} | {} | {:.10} | {:.10} | {:.1e} | {:?} | {} |",
            p.name,
            p.n,
            p.m_e(),
            p.m_i(),
            p.f_star,
            r.objective,
            (r.objective - p.f_star).abs(),
            r.status,
            r.iterations
        );
    }
}

// ── a degenerate problem that fails the objective test ───────────────────

/// HS013's solution (1, 0) sits on the cusp of `(1 − x1)³ − x2 ≥ 0` where
/// the constraint qualification fails: no KKT multipliers exist there. The
/// iterates creep along the cusp with multipliers growing without bound
/// (~2e6 after 200 iterations) and the solve ends at the iteration limit at
/// x1 ≈ 1.0005, where the cubic constraint is violated by only ~1e-10
/// (inside the 1e-8 feasibility tolerance) and f = 0.99890 lies 1.1e-3 below
/// f* = 1. The cusp makes f* ill-conditioned with respect to any feasibility
/// tolerance. Kept, ignored, so that the failure stays visible.
#[test]
#[ignore = "HS013: no KKT point at the cusp; iteration limit, f 1.1e-3 below f* inside the feasibility tolerance"]
fn hs013_no_kkt_point_at_the_cusp() {
    check_hs(hsc::hs013());
}

// ── infeasible problems ──────────────────────────────────────────────────

/// A small NLP written with closures, for the infeasibility and input tests.
struct Closures {
    n: usize,
    lo: Vec<f64>,
    hi: Vec<f64>,
    f: fn(&[f64]) -> f64,
    g: fn(&[f64], &mut [f64]),
    /// Inequalities `c(x) ≥ 0` and their Jacobian rows.
    ci: fn(&[f64]) -> Vec<f64>,
    ji: fn(&[f64]) -> Vec<Vec<f64>>,
    ce: fn(&[f64]) -> Vec<f64>,
    je: fn(&[f64]) -> Vec<Vec<f64>>,
}

fn no_rows(_: &[f64]) -> Vec<f64> {
    Vec::new()
}
fn no_jac(_: &[f64]) -> Vec<Vec<f64>> {
    Vec::new()
}

/// Writes a Jacobian given as rows into the solver's matrix.
fn copy_rows(rows: &[Vec<f64>], jac: &mut DMatrix<f64>) {
    for (i, row) in rows.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            jac[(i, j)] = *v;
        }
    }
}

impl Problem for Closures {
    fn num_variables(&self) -> usize {
        self.n
    }
    fn num_equalities(&self) -> usize {
        (self.ce)(&vec![0.5; self.n]).len()
    }
    fn num_inequalities(&self) -> usize {
        (self.ci)(&vec![0.5; self.n]).len()
    }
    fn bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
        if !self.lo.is_empty() {
            lo.copy_from_slice(&self.lo);
            hi.copy_from_slice(&self.hi);
        }
    }
    fn objective(&self, x: &[f64]) -> adjconf::Result<f64> {
        Ok((self.f)(x))
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> adjconf::Result<()> {
        (self.g)(x, g);
        Ok(())
    }
    fn equalities(&self, x: &[f64], c: &mut [f64]) -> adjconf::Result<()> {
        c.copy_from_slice(&(self.ce)(x));
        Ok(())
    }
    fn equality_jacobian(&self, x: &[f64], jac: &mut DMatrix<f64>) -> adjconf::Result<()> {
        copy_rows(&(self.je)(x), jac);
        Ok(())
    }
    fn inequalities(&self, x: &[f64], c: &mut [f64]) -> adjconf::Result<()> {
        c.copy_from_slice(&(self.ci)(x));
        Ok(())
    }
    fn inequality_jacobian(&self, x: &[f64], jac: &mut DMatrix<f64>) -> adjconf::Result<()> {
        copy_rows(&(self.ji)(x), jac);
        Ok(())
    }
}

fn assert_infeasible(p: &Closures, x0: &[f64], expect_violated: &[ConstraintRef]) {
    let r = Sqp::new(SqpSettings::default())
        .unwrap()
        .solve(p, x0)
        .unwrap();
    match &r.status {
        SqpStatus::LocallyInfeasible { worst } => {
            assert!(!worst.is_empty());
            for c in expect_violated {
                assert!(
                    worst.iter().any(|(w, v)| w == c && *v > 0.0),
                    "{c:?} not reported in {worst:?}"
                );
            }
        }
        other => panic!(
            "expected LocallyInfeasible, got {other:?} at x = {:?} after {} iterations",
            r.x, r.iterations
        ),
    }
}

#[test]
fn infeasible_x_squared_plus_one_nonpositive() {
    // −(x² + 1) ≥ 0 has no solution; its violation is stationary at x = 0.
    let p = Closures {
        n: 1,
        lo: vec![],
        hi: vec![],
        f: |x| x[0],
        g: |_, g| g[0] = 1.0,
        ci: |x| vec![-(x[0] * x[0]) - 1.0],
        ji: |x| vec![vec![-2.0 * x[0]]],
        ce: no_rows,
        je: no_jac,
    };
    assert_infeasible(&p, &[3.0], &[ConstraintRef::Inequality(0)]);
    let r = Sqp::new(SqpSettings::default())
        .unwrap()
        .solve(&p, &[3.0])
        .unwrap();
    assert!(
        r.x[0].abs() < 1e-3,
        "should stop where the violation is least, x = {:?}",
        r.x
    );
}

/// `min x² + y²` subject to x + y ≥ 2 and x + y ≤ 1: infeasible, the
/// least ℓ1 violation 1 anywhere on the band 1 ≤ x + y ≤ 2.
fn contradicting_linear_constraints() -> Closures {
    Closures {
        n: 2,
        lo: vec![],
        hi: vec![],
        f: |x| x[0] * x[0] + x[1] * x[1],
        g: |x, g| {
            g[0] = 2.0 * x[0];
            g[1] = 2.0 * x[1];
        },
        ci: |x| vec![x[0] + x[1] - 2.0, 1.0 - x[0] - x[1]],
        ji: |_| vec![vec![1.0, 1.0], vec![-1.0, -1.0]],
        ce: no_rows,
        je: no_jac,
    }
}

#[test]
fn infeasible_contradicting_linear_constraints() {
    let p = contradicting_linear_constraints();
    let r = Sqp::new(SqpSettings::default())
        .unwrap()
        .solve(&p, &[5.0, -3.0])
        .unwrap();
    assert!(
        matches!(r.status, SqpStatus::LocallyInfeasible { .. }),
        "{:?}",
        r.status
    );
    // the least ℓ1 violation is 1, split between the two constraints
    let h: f64 = match &r.status {
        SqpStatus::LocallyInfeasible { worst } => worst.iter().map(|(_, v)| v).sum(),
        _ => unreachable!(),
    };
    assert!((h - 1.0).abs() < 1e-6, "total violation {h}");
}

#[test]
fn infeasible_disjoint_discs() {
    // x² + y² ≤ 1 and (x − 3)² + y² ≤ 1: two discs 1 apart
    let p = Closures {
        n: 2,
        lo: vec![],
        hi: vec![],
        f: |x| x[0] + x[1],
        g: |_, g| {
            g[0] = 1.0;
            g[1] = 1.0;
        },
        ci: |x| {
            vec![
                1.0 - x[0] * x[0] - x[1] * x[1],
                1.0 - (x[0] - 3.0).powi(2) - x[1] * x[1],
            ]
        },
        ji: |x| {
            vec![
                vec![-2.0 * x[0], -2.0 * x[1]],
                vec![-2.0 * (x[0] - 3.0), -2.0 * x[1]],
            ]
        },
        ce: no_rows,
        je: no_jac,
    };
    assert_infeasible(&p, &[0.5, 2.0], &[]);
}

#[test]
fn infeasible_constraint_against_bounds() {
    // 0 ≤ x ≤ 1 but x ≥ 2 (linearisation infeasible at every point)
    let p = Closures {
        n: 1,
        lo: vec![0.0],
        hi: vec![1.0],
        f: |x| x[0] * x[0],
        g: |x, g| g[0] = 2.0 * x[0],
        ci: |x| vec![x[0] - 2.0],
        ji: |_| vec![vec![1.0]],
        ce: no_rows,
        je: no_jac,
    };
    assert_infeasible(&p, &[0.5], &[ConstraintRef::Inequality(0)]);
}

#[test]
fn infeasible_equality_circle_and_line() {
    // x² + y² = 1 and x + y = 3 do not meet
    let p = Closures {
        n: 2,
        lo: vec![],
        hi: vec![],
        f: |x| x[0] * x[0],
        g: |x, g| {
            g[0] = 2.0 * x[0];
            g[1] = 0.0;
        },
        ci: no_rows,
        ji: no_jac,
        ce: |x| vec![x[0] * x[0] + x[1] * x[1] - 1.0, x[0] + x[1] - 3.0],
        je: |x| vec![vec![2.0 * x[0], 2.0 * x[1]], vec![1.0, 1.0]],
    };
    assert_infeasible(&p, &[0.3, 0.1], &[]);
}

// ── bad input ────────────────────────────────────────────────────────────

fn quadratic() -> Closures {
    Closures {
        n: 2,
        lo: vec![],
        hi: vec![],
        f: |x| x[0] * x[0] + x[1] * x[1],
        g: |x, g| {
            g[0] = 2.0 * x[0];
            g[1] = 2.0 * x[1];
        },
        ci: |x| vec![x[0] - 1.0],
        ji: |_| vec![vec![1.0, 0.0]],
        ce: no_rows,
        je: no_jac,
    }
}

fn solve_err(p: &dyn Problem, x0: &[f64]) -> Error {
    Sqp::new(SqpSettings::default())
        .unwrap()
        .solve(p, x0)
        .unwrap_err()
}

#[test]
fn bad_x0_length_is_named() {
    let e = solve_err(&quadratic(), &[1.0]);
    assert_eq!(
        e,
        Error::SizeMismatch {
            what: "x0".into(),
            expected: 2,
            got: 1
        }
    );
}

#[test]
fn non_finite_x0_is_named() {
    let e = solve_err(&quadratic(), &[1.0, f64::NAN]);
    assert!(
        matches!(&e, Error::NonFinite { what, .. } if what == "x0[1]"),
        "{e}"
    );
}

#[test]
fn crossed_bounds_are_named() {
    let mut p = quadratic();
    p.lo = vec![0.0, 2.0];
    p.hi = vec![1.0, 1.0];
    let e = solve_err(&p, &[0.5, 0.5]);
    assert!(
        matches!(&e, Error::InvalidValue { what, .. } if what == "problem.bounds[1]"),
        "{e}"
    );
}

#[test]
fn nan_from_each_user_function_is_named() {
    let mut p = quadratic();
    p.f = |_| f64::NAN;
    assert!(
        matches!(solve_err(&p, &[2.0, 2.0]), Error::NonFinite { what, .. } if what == "problem.objective")
    );
    let mut p = quadratic();
    p.g = |_, g| {
        g[0] = 0.0;
        g[1] = f64::NAN;
    };
    assert!(
        matches!(solve_err(&p, &[2.0, 2.0]), Error::NonFinite { what, .. } if what == "problem.gradient[1]")
    );
    let mut p = quadratic();
    p.ci = |_| vec![f64::INFINITY];
    assert!(
        matches!(solve_err(&p, &[2.0, 2.0]), Error::NonFinite { what, .. } if what == "problem.inequalities[0]")
    );
    let mut p = quadratic();
    p.ji = |_| vec![vec![1.0, f64::NAN]];
    assert!(
        matches!(solve_err(&p, &[2.0, 2.0]), Error::NonFinite { what, .. } if what == "problem.inequality_jacobian[(0, 1)]")
    );
}

#[test]
fn nan_only_at_trial_points_backtracks() {
    // f is NaN for x > 3: a full step from 2.9 towards 5 lands there and must be shortened.
    let p = Closures {
        n: 1,
        lo: vec![],
        hi: vec![],
        f: |x| {
            if x[0] > 3.0 {
                f64::NAN
            } else {
                (x[0] - 5.0).powi(2)
            }
        },
        g: |x, g| g[0] = 2.0 * (x[0] - 5.0),
        ci: |x| vec![3.0 - x[0]],
        ji: |_| vec![vec![-1.0]],
        ce: no_rows,
        je: no_jac,
    };
    let r = Sqp::new(SqpSettings::default())
        .unwrap()
        .solve(&p, &[0.0])
        .unwrap();
    assert_eq!(r.status, SqpStatus::Converged);
    assert!((r.x[0] - 3.0).abs() < 1e-7);
}

#[test]
fn errors_raised_by_the_problem_propagate_unchanged() {
    struct Failing;
    impl Problem for Failing {
        fn num_variables(&self) -> usize {
            1
        }
        fn objective(&self, x: &[f64]) -> adjconf::Result<f64> {
            if x[0] < 1.0 {
                Err(Error::Solver {
                    reason: "callback failed".into(),
                })
            } else {
                Ok(x[0] * x[0])
            }
        }
        fn gradient(&self, x: &[f64], g: &mut [f64]) -> adjconf::Result<()> {
            g[0] = 2.0 * x[0];
            Ok(())
        }
    }
    let e = solve_err(&Failing, &[3.0]);
    assert_eq!(
        e,
        Error::Solver {
            reason: "callback failed".into()
        }
    );
}

#[test]
fn bad_settings_name_the_field() {
    let cases: Vec<(SqpSettings, &str)> = vec![
        (
            SqpSettings {
                max_iterations: 0,
                ..Default::default()
            },
            "settings.max_iterations",
        ),
        (
            SqpSettings {
                tol_stationarity: -1.0,
                ..Default::default()
            },
            "settings.tol_stationarity",
        ),
        (
            SqpSettings {
                tol_feasibility: f64::NAN,
                ..Default::default()
            },
            "settings.tol_feasibility",
        ),
        (
            SqpSettings {
                time_limit: 0.0,
                ..Default::default()
            },
            "settings.time_limit",
        ),
        (
            SqpSettings {
                backtrack: 1.5,
                ..Default::default()
            },
            "settings.backtrack",
        ),
        (
            SqpSettings {
                armijo: 0.0,
                ..Default::default()
            },
            "settings.armijo",
        ),
        (
            SqpSettings {
                rho_initial: 100.0,
                rho_max: 10.0,
                ..Default::default()
            },
            "settings.rho_max",
        ),
    ];
    for (s, field) in cases {
        match Sqp::new(s) {
            Err(Error::InvalidValue { what, .. }) => assert_eq!(what, field),
            other => panic!("{field}: expected InvalidValue, got {other:?}"),
        }
    }
}

// ── limits, history, multipliers ─────────────────────────────────────────

#[test]
fn iteration_and_time_limits_are_reported() {
    let p = hsc::hs001();
    let r = Sqp::new(SqpSettings {
        max_iterations: 2,
        ..Default::default()
    })
    .unwrap()
    .solve(&p, &p.x0)
    .unwrap();
    assert_eq!((r.status, r.iterations), (SqpStatus::IterationLimit, 2));
    let r = Sqp::new(SqpSettings {
        time_limit: 1e-12,
        ..Default::default()
    })
    .unwrap()
    .solve(&p, &p.x0)
    .unwrap();
    assert_eq!(r.status, SqpStatus::TimeLimit);
}

#[test]
fn history_has_one_row_per_iterate() {
    let p = hsc::hs071();
    let r = Sqp::new(SqpSettings {
        record_history: true,
        ..Default::default()
    })
    .unwrap()
    .solve(&p, &p.x0)
    .unwrap();
    assert_eq!(r.history.len(), r.iterations + 1);
    assert_eq!(r.history[0].iteration, 0);
    let last = r.history.last().unwrap();
    assert!(last.stationarity <= 1e-7 && last.infeasibility <= 1e-7);
    assert!(solve(&p).history.is_empty());
}

#[test]
fn hs071_multipliers_satisfy_kkt_independently() {
    // Recompute ∇f − J_Eᵀλ_E − J_Iᵀλ_I − μ at the solution from the problem itself.
    let p = hsc::hs071();
    let r = solve(&p);
    let n = 4;
    let mut g = vec![0.0; n];
    p.gradient(&r.x, &mut g).unwrap();
    let mut je = DMatrix::zeros(1, n);
    let mut ji = DMatrix::zeros(1, n);
    p.equality_jacobian(&r.x, &mut je).unwrap();
    p.inequality_jacobian(&r.x, &mut ji).unwrap();
    let m = &r.multipliers;
    for j in 0..n {
        let res =
            g[j] - je[(0, j)] * m.equalities[0] - ji[(0, j)] * m.inequalities[0] - m.bounds[j];
        assert!(res.abs() < 1e-6, "stationarity[{j}] = {res}");
    }
    assert!(
        m.inequalities[0] > 0.0,
        "x1x2x3x4 ≥ 25 is active with a positive multiplier"
    );
    assert!(
        m.bounds[0] > 0.0,
        "x1 ≥ 1 is active: positive bound multiplier"
    );
    assert!(m.bounds[1].abs() < 1e-8 && m.bounds[2].abs() < 1e-8);
}

/// HS071 with its exact Hessian of the Lagrangian (derived by hand).
struct Hs071Exact(Hs);

impl Problem for Hs071Exact {
    fn num_variables(&self) -> usize {
        4
    }
    fn num_equalities(&self) -> usize {
        1
    }
    fn num_inequalities(&self) -> usize {
        1
    }
    fn bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
        self.0.bounds(lo, hi)
    }
    fn objective(&self, x: &[f64]) -> adjconf::Result<f64> {
        self.0.objective(x)
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> adjconf::Result<()> {
        self.0.gradient(x, g)
    }
    fn equalities(&self, x: &[f64], c: &mut [f64]) -> adjconf::Result<()> {
        self.0.equalities(x, c)
    }
    fn equality_jacobian(&self, x: &[f64], j: &mut DMatrix<f64>) -> adjconf::Result<()> {
        self.0.equality_jacobian(x, j)
    }
    fn inequalities(&self, x: &[f64], c: &mut [f64]) -> adjconf::Result<()> {
        self.0.inequalities(x, c)
    }
    fn inequality_jacobian(&self, x: &[f64], j: &mut DMatrix<f64>) -> adjconf::Result<()> {
        self.0.inequality_jacobian(x, j)
    }
    fn lagrangian_hessian(
        &self,
        x: &[f64],
        le: &[f64],
        li: &[f64],
        h: &mut DMatrix<f64>,
    ) -> Option<adjconf::Result<()>> {
        let (x1, x2, x3, x4) = (x[0], x[1], x[2], x[3]);
        let f = [
            [2.0 * x4, x4, x4, 2.0 * x1 + x2 + x3],
            [x4, 0.0, 0.0, x1],
            [x4, 0.0, 0.0, x1],
            [2.0 * x1 + x2 + x3, x1, x1, 0.0],
        ];
        let ci = [
            [0.0, x3 * x4, x2 * x4, x2 * x3],
            [x3 * x4, 0.0, x1 * x4, x1 * x3],
            [x2 * x4, x1 * x4, 0.0, x1 * x2],
            [x2 * x3, x1 * x3, x1 * x2, 0.0],
        ];
        for i in 0..4 {
            for j in 0..4 {
                let ce = if i == j { 2.0 } else { 0.0 };
                h[(i, j)] = f[i][j] - le[0] * ce - li[0] * ci[i][j];
            }
        }
        Some(Ok(()))
    }
}

#[test]
fn hs071_with_exact_hessian() {
    let p = Hs071Exact(hsc::hs071());
    let r = Sqp::new(SqpSettings::default())
        .unwrap()
        .solve(&p, &[1.0, 5.0, 5.0, 1.0])
        .unwrap();
    assert_eq!(r.status, SqpStatus::Converged);
    assert!((r.objective - 17.0140173).abs() < 1e-6 * 17.0140173);
    assert!(r.evaluations.hessian >= r.iterations);
}

/// HS041 with its exact Hessian: min 2 − x₁x₂x₃ s.t. x₁ + 2x₂ + 2x₃ − x₄ = 0,
/// 0 ≤ x₁,x₂,x₃ ≤ 1, 0 ≤ x₄ ≤ 2; f* = 52/27 at (2/3, 1/3, 1/3, 2). The
/// Hessian (off-diagonal −x_k) is indefinite everywhere, but positive
/// definite on the constraints' null space at the solution.
struct Hs041Exact {
    calls: std::cell::Cell<usize>,
}

impl Problem for Hs041Exact {
    fn num_variables(&self) -> usize {
        4
    }
    fn num_equalities(&self) -> usize {
        1
    }
    fn bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
        lo.fill(0.0);
        hi.copy_from_slice(&[1.0, 1.0, 1.0, 2.0]);
    }
    fn objective(&self, x: &[f64]) -> adjconf::Result<f64> {
        Ok(2.0 - x[0] * x[1] * x[2])
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> adjconf::Result<()> {
        g.copy_from_slice(&[-x[1] * x[2], -x[0] * x[2], -x[0] * x[1], 0.0]);
        Ok(())
    }
    fn equalities(&self, x: &[f64], c: &mut [f64]) -> adjconf::Result<()> {
        c[0] = x[0] + 2.0 * x[1] + 2.0 * x[2] - x[3];
        Ok(())
    }
    fn equality_jacobian(&self, _x: &[f64], j: &mut DMatrix<f64>) -> adjconf::Result<()> {
        j.copy_from_slice(&[1.0, 2.0, 2.0, -1.0]);
        Ok(())
    }
    fn lagrangian_hessian(
        &self,
        x: &[f64],
        _le: &[f64],
        _li: &[f64],
        h: &mut DMatrix<f64>,
    ) -> Option<adjconf::Result<()>> {
        h.fill(0.0);
        for (i, j, k) in [(0, 1, 2), (0, 2, 1), (1, 2, 0)] {
            h[(i, j)] = -x[k];
            h[(j, i)] = -x[k];
        }
        Some(Ok(()))
    }
    fn iteration_done(&self, iteration: usize, _x: &[f64], _f: f64) -> adjconf::Result<()> {
        assert_eq!(iteration, self.calls.get() + 1);
        self.calls.set(iteration);
        Ok(())
    }
}

#[test]
fn hs041_exact_indefinite_hessian_with_inertia_correction() {
    let p = Hs041Exact {
        calls: std::cell::Cell::new(0),
    };
    let settings = SqpSettings {
        hessian_correction: HessianCorrection::InertiaCorrecting,
        ..SqpSettings::default()
    };
    let r = Sqp::new(settings).unwrap().solve(&p, &[2.0; 4]).unwrap();
    assert_eq!(r.status, SqpStatus::Converged);
    assert!((r.objective - 52.0 / 27.0).abs() < 1e-8, "{}", r.objective);
    let x_star = [2.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0, 2.0];
    for (a, b) in r.x.iter().zip(x_star) {
        assert!((a - b).abs() < 1e-6, "{:?}", r.x);
    }
    // IPOPT with the same Hessian needs 7–15 iterations on such problems
    assert!(r.iterations <= 15, "{} iterations", r.iterations);
    assert_eq!(
        p.calls.get(),
        r.iterations,
        "iteration_done once per iteration"
    );
}

#[test]
fn min_iterations_and_relative_termination() {
    // x0 is optimal: by default the solve ends at once, with min_iterations
    // = 1 after one (zero) step, as scipy's SLSQP reports it.
    let p = Closures {
        n: 2,
        lo: vec![],
        hi: vec![],
        f: |x| (x[0] - 0.5).powi(2) + (x[1] - 0.5).powi(2),
        g: |x, g| {
            g[0] = 2.0 * (x[0] - 0.5);
            g[1] = 2.0 * (x[1] - 0.5);
        },
        ci: no_rows,
        ji: no_jac,
        ce: no_rows,
        je: no_jac,
    };
    let x_star = [0.5, 0.5];
    let at_once = Sqp::new(SqpSettings::default())
        .unwrap()
        .solve(&p, &x_star)
        .unwrap();
    assert_eq!(
        (at_once.status.clone(), at_once.iterations),
        (SqpStatus::Converged, 0)
    );
    for relative_termination in [false, true] {
        let settings = SqpSettings {
            min_iterations: 1,
            relative_termination,
            ..SqpSettings::default()
        };
        let r = Sqp::new(settings).unwrap().solve(&p, &x_star).unwrap();
        assert_eq!((r.status, r.iterations), (SqpStatus::Converged, 1));
        assert_eq!(r.x, x_star.to_vec());
    }
    let bad = SqpSettings {
        min_iterations: 300,
        ..SqpSettings::default()
    };
    match Sqp::new(bad) {
        Err(Error::InvalidValue { what, .. }) => assert_eq!(what, "settings.min_iterations"),
        other => panic!("{other:?}"),
    }
}

// ── random convex QPs against Clarabel ───────────────────────────────────

mod random_qp {
    use super::*;
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{
        DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
    };
    use proptest::prelude::*;

    /// minimise ½xᵀPx + qᵀx  s.t.  A_E x = b_E,  G x ≤ h,  lo ≤ x ≤ hi
    #[derive(Debug, Clone)]
    pub struct Qp {
        n: usize,
        p: DMatrix<f64>,
        q: Vec<f64>,
        ae: DMatrix<f64>,
        be: Vec<f64>,
        gi: DMatrix<f64>,
        hi_: Vec<f64>,
        lo: Vec<f64>,
        hi: Vec<f64>,
    }

    impl Problem for Qp {
        fn num_variables(&self) -> usize {
            self.n
        }
        fn num_equalities(&self) -> usize {
            self.be.len()
        }
        fn num_inequalities(&self) -> usize {
            self.hi_.len()
        }
        fn bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
            lo.copy_from_slice(&self.lo);
            hi.copy_from_slice(&self.hi);
        }
        fn objective(&self, x: &[f64]) -> adjconf::Result<f64> {
            let xv = nalgebra::DVector::from_column_slice(x);
            Ok(0.5 * xv.dot(&(&self.p * &xv))
                + self.q.iter().zip(x).map(|(a, b)| a * b).sum::<f64>())
        }
        fn gradient(&self, x: &[f64], g: &mut [f64]) -> adjconf::Result<()> {
            let xv = nalgebra::DVector::from_column_slice(x);
            let px = &self.p * &xv;
            for j in 0..self.n {
                g[j] = px[j] + self.q[j];
            }
            Ok(())
        }
        fn equalities(&self, x: &[f64], c: &mut [f64]) -> adjconf::Result<()> {
            for i in 0..c.len() {
                c[i] = (0..self.n).map(|j| self.ae[(i, j)] * x[j]).sum::<f64>() - self.be[i];
            }
            Ok(())
        }
        fn equality_jacobian(&self, _: &[f64], j: &mut DMatrix<f64>) -> adjconf::Result<()> {
            j.copy_from(&self.ae);
            Ok(())
        }
        fn inequalities(&self, x: &[f64], c: &mut [f64]) -> adjconf::Result<()> {
            for i in 0..c.len() {
                c[i] = self.hi_[i] - (0..self.n).map(|j| self.gi[(i, j)] * x[j]).sum::<f64>();
            }
            Ok(())
        }
        fn inequality_jacobian(&self, _: &[f64], j: &mut DMatrix<f64>) -> adjconf::Result<()> {
            j.copy_from(&(-&self.gi));
            Ok(())
        }
        fn lagrangian_hessian(
            &self,
            _: &[f64],
            _: &[f64],
            _: &[f64],
            h: &mut DMatrix<f64>,
        ) -> Option<adjconf::Result<()>> {
            h.copy_from(&self.p);
            Some(Ok(()))
        }
    }

    /// The same QP handed to Clarabel directly: (x, objective).
    fn clarabel_answer(qp: &Qp) -> (Vec<f64>, f64) {
        let n = qp.n;
        let (me, mi) = (qp.be.len(), qp.hi_.len());
        let mut rows = Vec::new();
        let mut cols = Vec::new();
        let mut vals = Vec::new();
        let mut b = Vec::new();
        let mut r = 0;
        for i in 0..me {
            for j in 0..n {
                rows.push(r);
                cols.push(j);
                vals.push(qp.ae[(i, j)]);
            }
            b.push(qp.be[i]);
            r += 1;
        }
        for i in 0..mi {
            for j in 0..n {
                rows.push(r);
                cols.push(j);
                vals.push(qp.gi[(i, j)]);
            }
            b.push(qp.hi_[i]);
            r += 1;
        }
        for j in 0..n {
            rows.extend([r, r + 1]);
            cols.extend([j, j]);
            vals.extend([-1.0, 1.0]);
            b.extend([-qp.lo[j], qp.hi[j]]);
            r += 2;
        }
        let a = CscMatrix::new_from_triplets(r, n, rows, cols, vals);
        let (mut pr, mut pc, mut pv) = (Vec::new(), Vec::new(), Vec::new());
        for j in 0..n {
            for i in 0..=j {
                pr.push(i);
                pc.push(j);
                pv.push(qp.p[(i, j)]);
            }
        }
        let p = CscMatrix::new_from_triplets(n, n, pr, pc, pv);
        let mut cones = Vec::new();
        if me > 0 {
            cones.push(SupportedConeT::ZeroConeT(me));
        }
        cones.push(SupportedConeT::NonnegativeConeT(r - me));
        let settings = DefaultSettings {
            verbose: false,
            tol_gap_abs: 1e-10,
            tol_gap_rel: 1e-10,
            tol_feas: 1e-10,
            ..Default::default()
        };
        let mut s = DefaultSolver::new(&p, &qp.q, &a, &b, &cones, settings).unwrap();
        s.solve();
        assert_eq!(s.solution.status, SolverStatus::Solved);
        (s.solution.x.clone(), s.solution.obj_val)
    }

    fn qp_strategy() -> impl Strategy<Value = Qp> {
        (2usize..=6, 0usize..=2, 0usize..=6).prop_flat_map(|(n, me, mi)| {
            let me = me.min(n - 1);
            (
                proptest::collection::vec(-1.0f64..1.0, n * n),
                proptest::collection::vec(-5.0f64..5.0, n),
                proptest::collection::vec(-1.0f64..1.0, me * n),
                proptest::collection::vec(-1.0f64..1.0, mi * n),
                proptest::collection::vec(-1.0f64..1.0, n),
                proptest::collection::vec(0.0f64..1.0, mi),
                proptest::collection::vec(0.5f64..3.0, n),
            )
                .prop_map(move |(l, q, ae, gi, xf, slack, width)| {
                    let l = DMatrix::from_vec(n, n, l);
                    let p = &l * l.transpose() + DMatrix::identity(n, n) * 0.1;
                    let ae = DMatrix::from_row_slice(me, n, &ae);
                    let gi = DMatrix::from_row_slice(mi, n, &gi);
                    let xfv = nalgebra::DVector::from_vec(xf.clone());
                    // constraints built around a known feasible point x_f
                    let be = (&ae * &xfv).iter().copied().collect();
                    let hi_ = (&gi * &xfv)
                        .iter()
                        .zip(&slack)
                        .map(|(g, s)| g + s)
                        .collect();
                    Qp {
                        n,
                        p,
                        q,
                        ae,
                        be,
                        gi,
                        hi_,
                        lo: xf.iter().zip(&width).map(|(x, w)| x - w).collect(),
                        hi: xf.iter().zip(&width).map(|(x, w)| x + w).collect(),
                    }
                })
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 64, .. ProptestConfig::default() })]
        #[test]
        fn sqp_with_exact_hessian_solves_a_convex_qp_in_at_most_two_iterations(qp in qp_strategy()) {
            let (x_ref, f_ref) = clarabel_answer(&qp);
            let r = Sqp::new(SqpSettings::default()).unwrap().solve(&qp, &vec![0.0; qp.n]).unwrap();
            prop_assert_eq!(&r.status, &SqpStatus::Converged);
            prop_assert!(r.iterations <= 2, "{} iterations", r.iterations);
            prop_assert!((r.objective - f_ref).abs() <= 1e-6 * f_ref.abs().max(1.0), "f = {} vs Clarabel {}", r.objective, f_ref);
            for j in 0..qp.n {
                prop_assert!((r.x[j] - x_ref[j]).abs() <= 1e-4 * x_ref[j].abs().max(1.0), "x = {:?} vs Clarabel {:?}", r.x, x_ref);
            }
        }
    }
}

#[test]
fn elastic_step_from_an_inconsistent_linearisation_reaches_the_solution() {
    // x² ≥ 1 linearised at x = 0 reads −1 ≥ 0: the plain QP is infeasible and
    // only the elastic QP gives a step. min (x + 0.3)² then ends at x = −1.
    let p = Closures {
        n: 1,
        lo: vec![],
        hi: vec![],
        f: |x| (x[0] + 0.3).powi(2),
        g: |x, g| g[0] = 2.0 * (x[0] + 0.3),
        ci: |x| vec![x[0] * x[0] - 1.0],
        ji: |x| vec![vec![2.0 * x[0]]],
        ce: no_rows,
        je: no_jac,
    };
    let r = Sqp::new(SqpSettings::default())
        .unwrap()
        .solve(&p, &[0.0])
        .unwrap();
    assert_eq!(r.status, SqpStatus::Converged);
    assert!(
        (r.x[0] + 1.0).abs() < 1e-7 && (r.objective - 0.49).abs() < 1e-7,
        "{:?}",
        r.x
    );
    // the infeasible plain QP at x0 cost at least one extra QP solve
    assert!(r.evaluations.qp_solves + r.evaluations.qp_working_set > r.iterations);
    assert!(r.multipliers.inequalities[0] > 0.0);
}

// ── second-order check: leaving a saddle ─────────────────────────────────

/// HS033 with its exact Hessian: min (x₁−1)(x₁−2)(x₁−3) + x₃ s.t.
/// x₃² − x₁² − x₂² ≥ 0, x₁² + x₂² + x₃² ≥ 4, 0 ≤ x, x₃ ≤ 5, from
/// (0, 0, 3); f* = √2 − 6 at (0, √2, √2). The start keeps x₂ on its bound,
/// where ∇f and both constraint gradients vanish along x₂: the iterates
/// reach the KKT point (0, 0, 2), f = −4, whose bound multiplier on x₂ is
/// zero and along which ∇²L = −2λ₂ < 0 — a saddle.
struct Hs033Exact;

impl Problem for Hs033Exact {
    fn num_variables(&self) -> usize {
        3
    }
    fn num_inequalities(&self) -> usize {
        2
    }
    fn bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
        lo.fill(0.0);
        hi[2] = 5.0;
    }
    fn objective(&self, x: &[f64]) -> adjconf::Result<f64> {
        Ok((x[0] - 1.0) * (x[0] - 2.0) * (x[0] - 3.0) + x[2])
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> adjconf::Result<()> {
        g.copy_from_slice(&[3.0 * x[0] * x[0] - 12.0 * x[0] + 11.0, 0.0, 1.0]);
        Ok(())
    }
    fn inequalities(&self, x: &[f64], c: &mut [f64]) -> adjconf::Result<()> {
        c[0] = x[2] * x[2] - x[0] * x[0] - x[1] * x[1];
        c[1] = x[0] * x[0] + x[1] * x[1] + x[2] * x[2] - 4.0;
        Ok(())
    }
    fn inequality_jacobian(&self, x: &[f64], j: &mut DMatrix<f64>) -> adjconf::Result<()> {
        for k in 0..3 {
            let s = if k == 2 { 1.0 } else { -1.0 };
            j[(0, k)] = 2.0 * s * x[k];
            j[(1, k)] = 2.0 * x[k];
        }
        Ok(())
    }
    fn lagrangian_hessian(
        &self,
        x: &[f64],
        _le: &[f64],
        li: &[f64],
        h: &mut DMatrix<f64>,
    ) -> Option<adjconf::Result<()>> {
        h.fill(0.0);
        for k in 0..3 {
            let c0 = if k == 2 { 2.0 } else { -2.0 };
            h[(k, k)] = -li[0] * c0 - li[1] * 2.0;
        }
        h[(0, 0)] += 6.0 * x[0] - 12.0;
        Some(Ok(()))
    }
}

fn exact_hessian_settings(escape_saddles: bool) -> SqpSettings {
    SqpSettings {
        hessian_correction: HessianCorrection::InertiaCorrecting,
        escape_saddles,
        ..SqpSettings::default()
    }
}

#[test]
fn hs033_saddle_on_a_bound_is_left_along_negative_curvature() {
    let x0 = [0.0, 0.0, 3.0];
    // The first-order test alone accepts the saddle.
    let first_order = Sqp::new(exact_hessian_settings(false))
        .unwrap()
        .solve(&Hs033Exact, &x0)
        .unwrap();
    assert_eq!(first_order.status, SqpStatus::Converged);
    assert!(
        (first_order.objective + 4.0).abs() < 1e-8,
        "{}",
        first_order.objective
    );
    assert!(first_order.x[1].abs() < 1e-8, "{:?}", first_order.x);
    // With the second-order check the solve steps off it and reaches f*.
    let r = Sqp::new(exact_hessian_settings(true))
        .unwrap()
        .solve(&Hs033Exact, &x0)
        .unwrap();
    assert_eq!(r.status, SqpStatus::Converged);
    let r2 = 2f64.sqrt();
    assert!((r.objective - (r2 - 6.0)).abs() < 1e-8, "{}", r.objective);
    for (a, b) in r.x.iter().zip([0.0, r2, r2]) {
        assert!((a - b).abs() < 1e-6, "{:?}", r.x);
    }
    assert!(r.max_violation <= 1e-8);
}

#[test]
fn the_second_order_check_leaves_a_minimum_alone() {
    // HS041's solution satisfies the second-order condition: the check
    // changes nothing, iteration for iteration.
    let solve = |escape| {
        let p = Hs041Exact {
            calls: std::cell::Cell::new(0),
        };
        Sqp::new(exact_hessian_settings(escape))
            .unwrap()
            .solve(&p, &[2.0; 4])
            .unwrap()
    };
    let (plain, checked) = (solve(false), solve(true));
    assert_eq!(checked.status, SqpStatus::Converged);
    assert_eq!(checked.iterations, plain.iterations);
    assert_eq!(checked.x, plain.x);
    assert!(checked.evaluations.hessian > plain.evaluations.hessian);
}

// ── cancellation ─────────────────────────────────────────────────────────

/// An HS problem that cancels `cancel` after iteration `after`.
struct CancelAfter {
    inner: Hs,
    after: usize,
    cancel: adjconf::cancel::Cancel,
}

impl Problem for CancelAfter {
    fn num_variables(&self) -> usize {
        self.inner.num_variables()
    }
    fn num_equalities(&self) -> usize {
        self.inner.num_equalities()
    }
    fn num_inequalities(&self) -> usize {
        self.inner.num_inequalities()
    }
    fn bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
        self.inner.bounds(lo, hi)
    }
    fn objective(&self, x: &[f64]) -> adjconf::Result<f64> {
        self.inner.objective(x)
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> adjconf::Result<()> {
        self.inner.gradient(x, g)
    }
    fn equalities(&self, x: &[f64], c: &mut [f64]) -> adjconf::Result<()> {
        self.inner.equalities(x, c)
    }
    fn equality_jacobian(&self, x: &[f64], j: &mut DMatrix<f64>) -> adjconf::Result<()> {
        self.inner.equality_jacobian(x, j)
    }
    fn inequalities(&self, x: &[f64], c: &mut [f64]) -> adjconf::Result<()> {
        self.inner.inequalities(x, c)
    }
    fn inequality_jacobian(&self, x: &[f64], j: &mut DMatrix<f64>) -> adjconf::Result<()> {
        self.inner.inequality_jacobian(x, j)
    }
    fn iteration_done(&self, iteration: usize, _x: &[f64], _f: f64) -> adjconf::Result<()> {
        if iteration == self.after {
            self.cancel.cancel();
        }
        Ok(())
    }
}

#[test]
fn a_cancelled_token_stops_the_sqp_at_the_next_iteration() {
    let cancel = adjconf::cancel::Cancel::new();
    let settings = SqpSettings {
        cancel: Some(cancel.clone()),
        ..SqpSettings::default()
    };
    let sqp = Sqp::new(settings).unwrap();
    // Uncancelled, HS071 takes more than two iterations.
    let p = CancelAfter {
        inner: hsc::hs071(),
        after: usize::MAX,
        cancel: adjconf::cancel::Cancel::new(),
    };
    assert!(sqp.solve(&p, &p.inner.x0.clone()).unwrap().iterations > 2);
    let p = CancelAfter {
        inner: hsc::hs071(),
        after: 2,
        cancel: cancel.clone(),
    };
    let r = sqp.solve(&p, &p.inner.x0.clone());
    assert_eq!(r, Err(Error::Cancelled { what: "sqp".into() }));
    // An already cancelled token stops before the first iteration.
    let r = sqp.solve(&hsc::hs071(), &hsc::hs071().x0);
    assert_eq!(r, Err(Error::Cancelled { what: "sqp".into() }));
}

// ── the stall stop ───────────────────────────────────────────────────────

/// With the stall stop, an infeasible solve ends as `StalledInfeasibility`
/// exactly when the recorded ℓ1 violation (the history's) is above the
/// threshold and has not fallen by the share over the window; without it
/// the same problem ends by the first-order test; and a feasible problem
/// takes the same iterates either way (the stop never fires there).
#[test]
fn stall_stop_ends_a_stalled_infeasible_solve_and_leaves_feasible_ones_alone() {
    use adjconf::optim::StallStop;
    // From far away (the least ℓ1 violation is 1).
    let p = contradicting_linear_constraints();
    let stall = StallStop {
        iterations: 1,
        decrease: 0.01,
        above: 0.5,
    };
    let with = |stall_stop| SqpSettings {
        stall_stop,
        record_history: true,
        ..Default::default()
    };
    let r = Sqp::new(with(Some(stall)))
        .unwrap()
        .solve(&p, &[5.0, -3.0])
        .unwrap();
    let SqpStatus::StalledInfeasibility { worst } = &r.status else {
        panic!("expected StalledInfeasibility, got {:?}", r.status);
    };
    let h: Vec<f64> = r.history.iter().map(|i| i.infeasibility).collect();
    let k = h.len() - 1;
    assert!(k >= 1 && h[k] > 0.5 && h[k] > 0.99 * h[k - 1], "{h:?}");
    // It did not stall before.
    for i in 1..k {
        assert!(!(h[i] > 0.5 && h[i] > 0.99 * h[i - 1]), "{h:?}");
    }
    let total: f64 = worst.iter().map(|(_, v)| v).sum();
    assert!((total - h[k]).abs() < 1e-9, "{total} vs {h:?}");
    let r = Sqp::new(with(None))
        .unwrap()
        .solve(&p, &[5.0, -3.0])
        .unwrap();
    assert!(
        matches!(r.status, SqpStatus::LocallyInfeasible { .. }),
        "{:?}",
        r.status
    );
    // A feasible problem: the same solve, iterate for iterate.
    let hs = hsc::hs071();
    let a = Sqp::new(with(Some(StallStop {
        iterations: 1,
        decrease: 0.9,
        above: 1e3,
    })))
    .unwrap()
    .solve(&hs, &hs.x0)
    .unwrap();
    let b = Sqp::new(with(None)).unwrap().solve(&hs, &hs.x0).unwrap();
    assert_eq!(a.status, SqpStatus::Converged);
    assert_eq!((a.x, a.iterations), (b.x, b.iterations));
}

#[test]
fn bad_stall_stop_settings_name_the_field() {
    use adjconf::optim::StallStop;
    let good = StallStop {
        iterations: 5,
        decrease: 0.1,
        above: 1e-3,
    };
    for (stall, field) in [
        (
            StallStop {
                iterations: 0,
                ..good
            },
            "settings.stall_stop.iterations",
        ),
        (
            StallStop {
                decrease: 1.0,
                ..good
            },
            "settings.stall_stop.decrease",
        ),
        (
            StallStop {
                above: f64::INFINITY,
                ..good
            },
            "settings.stall_stop.above",
        ),
        (
            StallStop {
                above: f64::NAN,
                ..good
            },
            "settings.stall_stop.above",
        ),
    ] {
        match Sqp::new(SqpSettings {
            stall_stop: Some(stall),
            ..Default::default()
        }) {
            Err(Error::InvalidValue { what, .. }) => assert_eq!(what, field),
            other => panic!("{field}: expected InvalidValue, got {other:?}"),
        }
    }
}
