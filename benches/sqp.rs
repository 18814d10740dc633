//! SQP solve times on HS071 and on a 7-variable, 59-constraint problem of the
//! size of the adjacent-configuration step (a redundant planar 6R arm: end
//! pose equality, torque limits at 4 samples of a rest-to-rest cubic, and
//! obstacle clearance). `benches/bench_sqp.py` poses the same two problems
//! to scipy's SLSQP.
//!
//! Run: `cargo bench -p adjconf --bench sqp`.

// `criterion_group!` expands to an undocumented `pub fn`.
#![allow(missing_docs)]

// Process CPU time: the bench machine is shared, and CPU time is far less
// disturbed by other processes than wall time, so it is reported beside
// criterion's.
#[path = "support/cpu.rs"]
mod cpu;
use adjconf::optim::{Problem, Sqp, SqpSettings, SqpStatus};
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nalgebra::DMatrix;

/// HS071 with hand-written derivatives.
struct Hs071;

impl Problem for Hs071 {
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
        lo.fill(1.0);
        hi.fill(5.0);
    }
    fn objective(&self, x: &[f64]) -> adjconf::Result<f64> {
        Ok(x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2])
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> adjconf::Result<()> {
        g[0] = x[3] * (2.0 * x[0] + x[1] + x[2]);
        g[1] = x[0] * x[3];
        g[2] = x[0] * x[3] + 1.0;
        g[3] = x[0] * (x[0] + x[1] + x[2]);
        Ok(())
    }
    fn equalities(&self, x: &[f64], c: &mut [f64]) -> adjconf::Result<()> {
        c[0] = x.iter().map(|v| v * v).sum::<f64>() - 40.0;
        Ok(())
    }
    fn equality_jacobian(&self, x: &[f64], j: &mut DMatrix<f64>) -> adjconf::Result<()> {
        for k in 0..4 {
            j[(0, k)] = 2.0 * x[k];
        }
        Ok(())
    }
    fn inequalities(&self, x: &[f64], c: &mut [f64]) -> adjconf::Result<()> {
        c[0] = x[0] * x[1] * x[2] * x[3] - 25.0;
        Ok(())
    }
    fn inequality_jacobian(&self, x: &[f64], j: &mut DMatrix<f64>) -> adjconf::Result<()> {
        j[(0, 0)] = x[1] * x[2] * x[3];
        j[(0, 1)] = x[0] * x[2] * x[3];
        j[(0, 2)] = x[0] * x[1] * x[3];
        j[(0, 3)] = x[0] * x[1] * x[2];
        Ok(())
    }
}

const L: [f64; 6] = [1.0, 0.9, 0.8, 0.7, 0.6, 0.5];
/// Gravity-torque weights of the links (mass × lever, times g below).
const W: [f64; 6] = [0.8, 0.6, 0.5, 0.4, 0.3, 0.2];
/// Diagonal inertia of the joints.
const M: [f64; 6] = [3.0, 2.5, 2.0, 1.5, 1.0, 0.5];
const TAU_MAX: [f64; 6] = [40.0, 30.0, 22.0, 15.0, 10.0, 6.0];
const G0: f64 = 9.81;
const QK: [f64; 6] = [0.3, 0.4, 0.3, 0.2, 0.1, 0.1];
const DQ_TARGET: [f64; 6] = [0.2, -0.1, 0.15, 0.1, -0.2, 0.1];
const DQ_GOAL: [f64; 6] = [0.5, -0.4, 0.3, -0.3, 0.4, 0.2];
const SAMPLES: [f64; 4] = [0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0];
const OBSTACLE: [f64; 2] = [2.2, 2.0];
const RADIUS: f64 = 0.45;

/// Cumulative angles and joint positions of the planar 6R arm.
fn kinematics(q: &[f64]) -> ([f64; 6], [[f64; 2]; 7]) {
    let mut theta = [0.0; 6];
    let mut p = [[0.0; 2]; 7];
    let mut acc = 0.0;
    for i in 0..6 {
        acc += q[i];
        theta[i] = acc;
        p[i + 1] = [p[i][0] + L[i] * acc.cos(), p[i][1] + L[i] * acc.sin()];
    }
    (theta, p)
}

/// minimise 1/u + ½‖q − q_f‖² + 0.2 Σ (1 − cos(q_i − q_k,i))
/// s.t. end-effector pose (x, y, φ) = target; |τ_ik| ≤ τ_max,i at 4 samples;
/// 8 points of the arm outside a disc; bounds on q and u = 1/t².
struct Arm {
    target: [f64; 3],
    goal: [f64; 6],
}

impl Arm {
    fn new() -> Self {
        let qt: Vec<f64> = (0..6).map(|i| QK[i] + DQ_TARGET[i]).collect();
        let (theta, p) = kinematics(&qt);
        Arm {
            target: [p[6][0], p[6][1], theta[5]],
            goal: std::array::from_fn(|i| qt[i] + DQ_GOAL[i]),
        }
    }
    fn x0() -> Vec<f64> {
        let mut x: Vec<f64> = QK.to_vec();
        x.push(1.0);
        x
    }
    /// Points checked against the obstacle: the 6 joint ends and the midpoints
    /// of links 5 and 6, as (link index, fraction along it).
    const POINTS: [(usize, f64); 8] = [
        (0, 1.0),
        (1, 1.0),
        (2, 1.0),
        (3, 1.0),
        (4, 1.0),
        (5, 1.0),
        (4, 0.5),
        (5, 0.5),
    ];
}

impl Problem for Arm {
    fn num_variables(&self) -> usize {
        7
    }
    fn num_equalities(&self) -> usize {
        3
    }
    fn num_inequalities(&self) -> usize {
        48 + 8
    }
    fn bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
        for i in 0..6 {
            lo[i] = -2.5;
            hi[i] = 2.5;
        }
        lo[6] = 0.01;
        hi[6] = 1000.0;
    }
    fn objective(&self, x: &[f64]) -> adjconf::Result<f64> {
        let mut f = 1.0 / x[6];
        for i in 0..6 {
            f += 0.5 * (x[i] - self.goal[i]).powi(2) + 0.2 * (1.0 - (x[i] - QK[i]).cos());
        }
        Ok(f)
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> adjconf::Result<()> {
        for i in 0..6 {
            g[i] = (x[i] - self.goal[i]) + 0.2 * (x[i] - QK[i]).sin();
        }
        g[6] = -1.0 / (x[6] * x[6]);
        Ok(())
    }
    fn equalities(&self, x: &[f64], c: &mut [f64]) -> adjconf::Result<()> {
        let (theta, p) = kinematics(x);
        c[0] = p[6][0] - self.target[0];
        c[1] = p[6][1] - self.target[1];
        c[2] = theta[5] - self.target[2];
        Ok(())
    }
    fn equality_jacobian(&self, x: &[f64], j: &mut DMatrix<f64>) -> adjconf::Result<()> {
        let (_, p) = kinematics(x);
        // ∂p_end/∂q_k = z × (p_end − p_k) for a revolute joint at p_k
        for k in 0..6 {
            j[(0, k)] = -(p[6][1] - p[k][1]);
            j[(1, k)] = p[6][0] - p[k][0];
            j[(2, k)] = 1.0;
        }
        j[(0, 6)] = 0.0;
        j[(1, 6)] = 0.0;
        j[(2, 6)] = 0.0;
        Ok(())
    }
    fn inequalities(&self, x: &[f64], c: &mut [f64]) -> adjconf::Result<()> {
        let u = x[6];
        let mut row = 0;
        for &s in &SAMPLES {
            let blend = 3.0 * s * s - 2.0 * s * s * s;
            let qs: Vec<f64> = (0..6).map(|i| QK[i] + (x[i] - QK[i]) * blend).collect();
            let (theta, _) = kinematics(&qs);
            for i in 0..6 {
                let gravity: f64 = (i..6).map(|m| G0 * W[m] * theta[m].cos()).sum();
                let tau = u * M[i] * (x[i] - QK[i]) * (6.0 - 12.0 * s) + gravity;
                c[row] = TAU_MAX[i] - tau;
                c[row + 1] = TAU_MAX[i] + tau;
                row += 2;
            }
        }
        let (theta, p) = kinematics(x);
        for &(link, frac) in &Self::POINTS {
            let px = p[link][0] + frac * L[link] * theta[link].cos();
            let py = p[link][1] + frac * L[link] * theta[link].sin();
            c[row] = (px - OBSTACLE[0]).powi(2) + (py - OBSTACLE[1]).powi(2) - RADIUS * RADIUS;
            row += 1;
        }
        Ok(())
    }
    fn inequality_jacobian(&self, x: &[f64], j: &mut DMatrix<f64>) -> adjconf::Result<()> {
        j.fill(0.0);
        let u = x[6];
        let mut row = 0;
        for &s in &SAMPLES {
            let blend = 3.0 * s * s - 2.0 * s * s * s;
            let qs: Vec<f64> = (0..6).map(|i| QK[i] + (x[i] - QK[i]) * blend).collect();
            let (theta, _) = kinematics(&qs);
            for i in 0..6 {
                let acc = M[i] * (x[i] - QK[i]) * (6.0 - 12.0 * s);
                // dτ_i/dq_k: inertial term (k = i) and gravity (θ_m depends on q_k for k ≤ m)
                for k in 0..6 {
                    let mut d = if k == i {
                        u * M[i] * (6.0 - 12.0 * s)
                    } else {
                        0.0
                    };
                    for m in i.max(k)..6 {
                        d -= G0 * W[m] * theta[m].sin() * blend;
                    }
                    j[(row, k)] = -d;
                    j[(row + 1, k)] = d;
                }
                j[(row, 6)] = -acc;
                j[(row + 1, 6)] = acc;
                row += 2;
            }
        }
        let (theta, p) = kinematics(x);
        for &(link, frac) in &Self::POINTS {
            let px = p[link][0] + frac * L[link] * theta[link].cos();
            let py = p[link][1] + frac * L[link] * theta[link].sin();
            let (ex, ey) = (2.0 * (px - OBSTACLE[0]), 2.0 * (py - OBSTACLE[1]));
            for k in 0..=link {
                // ∂(px, py)/∂q_k = z × ((px, py) − p_k)
                j[(row, k)] = ex * (-(py - p[k][1])) + ey * (px - p[k][0]);
            }
            row += 1;
        }
        Ok(())
    }
}

fn report(name: &str, p: &dyn Problem, x0: &[f64]) {
    let r = Sqp::new(SqpSettings::default())
        .unwrap()
        .solve(p, x0)
        .unwrap();
    assert_eq!(r.status, SqpStatus::Converged, "{name}");
    let active = r
        .multipliers
        .inequalities
        .iter()
        .filter(|l| **l > 1e-8)
        .count();
    eprintln!(
        "{name}: f = {:.10}, {} iterations, {} QPs by Clarabel + {} by the working-set guess, \
         {} active inequalities, x = {:?}",
        r.objective,
        r.iterations,
        r.evaluations.qp_solves,
        r.evaluations.qp_working_set,
        active,
        r.x
    );
}

/// Mean CPU time per solve over enough solves for the 10 ms clock tick.
fn cpu_per_solve(name: &str, sqp: &Sqp, p: &dyn Problem, x0: &[f64], count: usize) {
    let Some(t0) = cpu::process_cpu_seconds() else {
        return;
    };
    for _ in 0..count {
        black_box(sqp.solve(black_box(p), black_box(x0)).unwrap());
    }
    if let Some(t1) = cpu::process_cpu_seconds() {
        eprintln!(
            "{name}: {:.1} µs CPU per solve (mean of {count})",
            (t1 - t0) / count as f64 * 1e6
        );
    }
}

fn bench(c: &mut Criterion) {
    let hs = Hs071;
    let arm = Arm::new();
    let x_hs = [1.0, 5.0, 5.0, 1.0];
    let x_arm = Arm::x0();
    report("hs071", &hs, &x_hs);
    report("arm7x59", &arm, &x_arm);
    // The default (working-set guess on, Clarabel solver reused), then the
    // guess switched off, then reuse switched off too.
    let variants = [
        ("default", true, true),
        ("no-guess", false, true),
        ("no-guess-rebuild", false, false),
    ];
    for (tag, guess, reuse) in variants {
        let sqp = Sqp::new(SqpSettings {
            working_set_guess: guess,
            reuse_qp_solver: reuse,
            ..Default::default()
        })
        .unwrap();
        cpu_per_solve(&format!("hs071/{tag}"), &sqp, &hs, &x_hs, 4000);
        cpu_per_solve(&format!("arm7x59/{tag}"), &sqp, &arm, &x_arm, 200);
        c.bench_function(&format!("sqp/hs071/{tag}"), |b| {
            b.iter(|| sqp.solve(black_box(&hs), black_box(&x_hs)).unwrap())
        });
        c.bench_function(&format!("sqp/arm7x59/{tag}"), |b| {
            b.iter(|| sqp.solve(black_box(&arm), black_box(&x_arm)).unwrap())
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
