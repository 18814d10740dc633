//! Problems of W. Hock and K. Schittkowski, *Test Examples for Nonlinear
//! Programming Codes* (Lecture Notes in Economics and Mathematical Systems
//! 187, Springer, 1981), with their published starting points, optimal
//! values and optimal points. Inequalities are written `c(x) ≥ 0` as in the
//! collection. Derivatives come from dual numbers ([`super::dual`]).

use adjconf::optim::Problem;
use nalgebra::DMatrix;

use super::dual::D;

type Scalar = fn(&[D]) -> D;
type Vector = fn(&[D]) -> Vec<D>;

/// One test problem.
pub struct Hs {
    pub name: &'static str,
    pub n: usize,
    pub f: Scalar,
    pub eq: Vector,
    pub ineq: Vector,
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
    pub x0: Vec<f64>,
    pub f_star: f64,
    /// The published optimal point, when it is unique.
    pub x_star: Option<Vec<f64>>,
}

fn none(_: &[D]) -> Vec<D> {
    Vec::new()
}

impl Hs {
    fn duals(&self, x: &[f64]) -> Vec<D> {
        x.iter().enumerate().map(|(i, &v)| D::var(v, i)).collect()
    }
    pub fn m_e(&self) -> usize {
        (self.eq)(&self.duals(&self.x0)).len()
    }
    pub fn m_i(&self) -> usize {
        (self.ineq)(&self.duals(&self.x0)).len()
    }
    /// `f` at a plain point.
    pub fn value(&self, x: &[f64]) -> f64 {
        (self.f)(&self.duals(x)).v
    }
}

fn write_jac(rows: &[D], jac: &mut DMatrix<f64>, n: usize) {
    for (i, r) in rows.iter().enumerate() {
        for j in 0..n {
            jac[(i, j)] = r.g[j];
        }
    }
}

impl Problem for Hs {
    fn num_variables(&self) -> usize {
        self.n
    }
    fn num_equalities(&self) -> usize {
        self.m_e()
    }
    fn num_inequalities(&self) -> usize {
        self.m_i()
    }
    fn bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
        if !self.lo.is_empty() {
            lo.copy_from_slice(&self.lo);
        }
        if !self.hi.is_empty() {
            hi.copy_from_slice(&self.hi);
        }
    }
    fn objective(&self, x: &[f64]) -> adjconf::Result<f64> {
        Ok(self.value(x))
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> adjconf::Result<()> {
        let f = (self.f)(&self.duals(x));
        g.copy_from_slice(&f.g[..self.n]);
        Ok(())
    }
    fn equalities(&self, x: &[f64], c: &mut [f64]) -> adjconf::Result<()> {
        for (ci, v) in c.iter_mut().zip((self.eq)(&self.duals(x))) {
            *ci = v.v;
        }
        Ok(())
    }
    fn equality_jacobian(&self, x: &[f64], jac: &mut DMatrix<f64>) -> adjconf::Result<()> {
        write_jac(&(self.eq)(&self.duals(x)), jac, self.n);
        Ok(())
    }
    fn inequalities(&self, x: &[f64], c: &mut [f64]) -> adjconf::Result<()> {
        for (ci, v) in c.iter_mut().zip((self.ineq)(&self.duals(x))) {
            *ci = v.v;
        }
        Ok(())
    }
    fn inequality_jacobian(&self, x: &[f64], jac: &mut DMatrix<f64>) -> adjconf::Result<()> {
        write_jac(&(self.ineq)(&self.duals(x)), jac, self.n);
        Ok(())
    }
}

const INF: f64 = f64::INFINITY;

fn rosenbrock(x: &[D]) -> D {
    100.0 * (x[1] - x[0].powi(2)).powi(2) + (1.0 - x[0]).powi(2)
}

/// Builds a problem with the defaults (no constraints, no bounds) filled in.
#[allow(clippy::too_many_arguments)]
fn hs(
    name: &'static str,
    n: usize,
    f: Scalar,
    eq: Vector,
    ineq: Vector,
    lo: Vec<f64>,
    hi: Vec<f64>,
    x0: Vec<f64>,
    f_star: f64,
    x_star: Option<Vec<f64>>,
) -> Hs {
    Hs {
        name,
        n,
        f,
        eq,
        ineq,
        lo,
        hi,
        x0,
        f_star,
        x_star,
    }
}

pub fn hs001() -> Hs {
    hs(
        "hs001",
        2,
        rosenbrock,
        none,
        none,
        vec![-INF, -1.5],
        vec![],
        vec![-2.0, 1.0],
        0.0,
        Some(vec![1.0, 1.0]),
    )
}
pub fn hs002() -> Hs {
    hs(
        "hs002",
        2,
        rosenbrock,
        none,
        none,
        vec![-INF, 1.5],
        vec![],
        vec![-2.0, 1.0],
        0.0504261879,
        Some(vec![1.224370749, 1.5]),
    )
}
pub fn hs003() -> Hs {
    hs(
        "hs003",
        2,
        |x| x[1] + 1e-5 * (x[1] - x[0]).powi(2),
        none,
        none,
        vec![-INF, 0.0],
        vec![],
        vec![10.0, 1.0],
        0.0,
        Some(vec![0.0, 0.0]),
    )
}
pub fn hs004() -> Hs {
    hs(
        "hs004",
        2,
        |x| (x[0] + 1.0).powi(3) / 3.0 + x[1],
        none,
        none,
        vec![1.0, 0.0],
        vec![],
        vec![1.125, 0.125],
        8.0 / 3.0,
        Some(vec![1.0, 0.0]),
    )
}
pub fn hs005() -> Hs {
    let pi = std::f64::consts::PI;
    hs(
        "hs005",
        2,
        |x| (x[0] + x[1]).sin() + (x[0] - x[1]).powi(2) - 1.5 * x[0] + 2.5 * x[1] + 1.0,
        none,
        none,
        vec![-1.5, -3.0],
        vec![4.0, 3.0],
        vec![0.0, 0.0],
        -(3f64.sqrt()) / 2.0 - pi / 3.0,
        Some(vec![-pi / 3.0 + 0.5, -pi / 3.0 - 0.5]),
    )
}
pub fn hs006() -> Hs {
    hs(
        "hs006",
        2,
        |x| (1.0 - x[0]).powi(2),
        |x| vec![10.0 * (x[1] - x[0].powi(2))],
        none,
        vec![],
        vec![],
        vec![-1.2, 1.0],
        0.0,
        Some(vec![1.0, 1.0]),
    )
}
pub fn hs007() -> Hs {
    hs(
        "hs007",
        2,
        |x| (1.0 + x[0].powi(2)).ln() - x[1],
        |x| vec![(1.0 + x[0].powi(2)).powi(2) + x[1].powi(2) - 4.0],
        none,
        vec![],
        vec![],
        vec![2.0, 2.0],
        -(3f64.sqrt()),
        Some(vec![0.0, 3f64.sqrt()]),
    )
}
pub fn hs008() -> Hs {
    hs(
        "hs008",
        2,
        |x| 0.0 * x[0] - 1.0,
        |x| vec![x[0].powi(2) + x[1].powi(2) - 25.0, x[0] * x[1] - 9.0],
        none,
        vec![],
        vec![],
        vec![2.0, 1.0],
        -1.0,
        None,
    )
}
pub fn hs009() -> Hs {
    let pi = std::f64::consts::PI;
    let _ = pi;
    hs(
        "hs009",
        2,
        |x| (std::f64::consts::PI * x[0] / 12.0).sin() * (std::f64::consts::PI * x[1] / 16.0).cos(),
        |x| vec![4.0 * x[0] - 3.0 * x[1]],
        none,
        vec![],
        vec![],
        vec![0.0, 0.0],
        -0.5,
        None,
    )
}
pub fn hs010() -> Hs {
    hs(
        "hs010",
        2,
        |x| x[0] - x[1],
        none,
        |x| vec![-3.0 * x[0].powi(2) + 2.0 * x[0] * x[1] - x[1].powi(2) + 1.0],
        vec![],
        vec![],
        vec![-10.0, 10.0],
        -1.0,
        Some(vec![0.0, 1.0]),
    )
}
pub fn hs011() -> Hs {
    hs(
        "hs011",
        2,
        |x| (x[0] - 5.0).powi(2) + x[1].powi(2) - 25.0,
        none,
        |x| vec![-x[0].powi(2) + x[1]],
        vec![],
        vec![],
        vec![4.9, 0.1],
        -8.498464223,
        Some(vec![1.234779614, 1.524680718]),
    )
}
pub fn hs012() -> Hs {
    hs(
        "hs012",
        2,
        |x| 0.5 * x[0].powi(2) + x[1].powi(2) - x[0] * x[1] - 7.0 * x[0] - 7.0 * x[1],
        none,
        |x| vec![25.0 - 4.0 * x[0].powi(2) - x[1].powi(2)],
        vec![],
        vec![],
        vec![0.0, 0.0],
        -30.0,
        Some(vec![2.0, 3.0]),
    )
}
pub fn hs013() -> Hs {
    hs(
        "hs013",
        2,
        |x| (x[0] - 2.0).powi(2) + x[1].powi(2),
        none,
        |x| vec![(1.0 - x[0]).powi(3) - x[1]],
        vec![0.0, 0.0],
        vec![],
        vec![-2.0, -2.0],
        1.0,
        Some(vec![1.0, 0.0]),
    )
}
pub fn hs014() -> Hs {
    let s7 = 7f64.sqrt();
    hs(
        "hs014",
        2,
        |x| (x[0] - 2.0).powi(2) + (x[1] - 1.0).powi(2),
        |x| vec![x[0] - 2.0 * x[1] + 1.0],
        |x| vec![-x[0].powi(2) / 4.0 - x[1].powi(2) + 1.0],
        vec![],
        vec![],
        vec![2.0, 2.0],
        9.0 - 2.875 * s7,
        Some(vec![0.5 * (s7 - 1.0), 0.25 * (s7 + 1.0)]),
    )
}
pub fn hs015() -> Hs {
    hs(
        "hs015",
        2,
        rosenbrock,
        none,
        |x| vec![x[0] * x[1] - 1.0, x[0] + x[1].powi(2)],
        vec![],
        vec![0.5, INF],
        vec![-2.0, 1.0],
        306.5,
        Some(vec![0.5, 2.0]),
    )
}
pub fn hs021() -> Hs {
    hs(
        "hs021",
        2,
        |x| 0.01 * x[0].powi(2) + x[1].powi(2) - 100.0,
        none,
        |x| vec![10.0 * x[0] - x[1] - 10.0],
        vec![2.0, -50.0],
        vec![50.0, 50.0],
        vec![-1.0, -1.0],
        -99.96,
        Some(vec![2.0, 0.0]),
    )
}
pub fn hs022() -> Hs {
    hs(
        "hs022",
        2,
        |x| (x[0] - 2.0).powi(2) + (x[1] - 1.0).powi(2),
        none,
        |x| vec![-x[0] - x[1] + 2.0, -x[0].powi(2) + x[1]],
        vec![],
        vec![],
        vec![2.0, 2.0],
        1.0,
        Some(vec![1.0, 1.0]),
    )
}
pub fn hs023() -> Hs {
    hs(
        "hs023",
        2,
        |x| x[0].powi(2) + x[1].powi(2),
        none,
        |x| {
            vec![
                x[0] + x[1] - 1.0,
                x[0].powi(2) + x[1].powi(2) - 1.0,
                9.0 * x[0].powi(2) + x[1].powi(2) - 9.0,
                x[0].powi(2) - x[1],
                x[1].powi(2) - x[0],
            ]
        },
        vec![-50.0, -50.0],
        vec![50.0, 50.0],
        vec![3.0, 1.0],
        2.0,
        Some(vec![1.0, 1.0]),
    )
}
pub fn hs026() -> Hs {
    hs(
        "hs026",
        3,
        |x| (x[0] - x[1]).powi(2) + (x[1] - x[2]).powi(4),
        |x| vec![(1.0 + x[1].powi(2)) * x[0] + x[2].powi(4) - 3.0],
        none,
        vec![],
        vec![],
        vec![-2.6, 2.0, 2.0],
        0.0,
        Some(vec![1.0, 1.0, 1.0]),
    )
}
pub fn hs027() -> Hs {
    hs(
        "hs027",
        3,
        |x| 0.01 * (x[0] - 1.0).powi(2) + (x[1] - x[0].powi(2)).powi(2),
        |x| vec![x[0] + x[2].powi(2) + 1.0],
        none,
        vec![],
        vec![],
        vec![2.0, 2.0, 2.0],
        0.04,
        Some(vec![-1.0, 1.0, 0.0]),
    )
}
pub fn hs028() -> Hs {
    hs(
        "hs028",
        3,
        |x| (x[0] + x[1]).powi(2) + (x[1] + x[2]).powi(2),
        |x| vec![x[0] + 2.0 * x[1] + 3.0 * x[2] - 1.0],
        none,
        vec![],
        vec![],
        vec![-4.0, 1.0, 1.0],
        0.0,
        Some(vec![0.5, -0.5, 0.5]),
    )
}
pub fn hs029() -> Hs {
    hs(
        "hs029",
        3,
        |x| -x[0] * x[1] * x[2],
        none,
        |x| vec![-x[0].powi(2) - 2.0 * x[1].powi(2) - 4.0 * x[2].powi(2) + 48.0],
        vec![],
        vec![],
        vec![1.0, 1.0, 1.0],
        -16.0 * 2f64.sqrt(),
        Some(vec![4.0, 2.0 * 2f64.sqrt(), 2.0]),
    )
}
pub fn hs032() -> Hs {
    hs(
        "hs032",
        3,
        |x| (x[0] + 3.0 * x[1] + x[2]).powi(2) + 4.0 * (x[0] - x[1]).powi(2),
        |x| vec![1.0 - x[0] - x[1] - x[2]],
        |x| vec![6.0 * x[1] + 4.0 * x[2] - x[0].powi(3) - 3.0],
        vec![0.0; 3],
        vec![],
        vec![0.1, 0.7, 0.2],
        1.0,
        Some(vec![0.0, 0.0, 1.0]),
    )
}
pub fn hs035() -> Hs {
    hs(
        "hs035",
        3,
        |x| {
            9.0 - 8.0 * x[0] - 6.0 * x[1] - 4.0 * x[2]
                + 2.0 * x[0].powi(2)
                + 2.0 * x[1].powi(2)
                + x[2].powi(2)
                + 2.0 * x[0] * x[1]
                + 2.0 * x[0] * x[2]
        },
        none,
        |x| vec![3.0 - x[0] - x[1] - 2.0 * x[2]],
        vec![0.0; 3],
        vec![],
        vec![0.5, 0.5, 0.5],
        1.0 / 9.0,
        Some(vec![4.0 / 3.0, 7.0 / 9.0, 4.0 / 9.0]),
    )
}
pub fn hs038() -> Hs {
    hs(
        "hs038",
        4,
        |x| {
            100.0 * (x[1] - x[0].powi(2)).powi(2)
                + (1.0 - x[0]).powi(2)
                + 90.0 * (x[3] - x[2].powi(2)).powi(2)
                + (1.0 - x[2]).powi(2)
                + 10.1 * ((x[1] - 1.0).powi(2) + (x[3] - 1.0).powi(2))
                + 19.8 * (x[1] - 1.0) * (x[3] - 1.0)
        },
        none,
        none,
        vec![-10.0; 4],
        vec![10.0; 4],
        vec![-3.0, -1.0, -3.0, -1.0],
        0.0,
        Some(vec![1.0; 4]),
    )
}
pub fn hs039() -> Hs {
    hs(
        "hs039",
        4,
        |x| -x[0],
        |x| {
            vec![
                x[1] - x[0].powi(3) - x[2].powi(2),
                x[0].powi(2) - x[1] - x[3].powi(2),
            ]
        },
        none,
        vec![],
        vec![],
        vec![2.0; 4],
        -1.0,
        Some(vec![1.0, 1.0, 0.0, 0.0]),
    )
}
pub fn hs040() -> Hs {
    hs(
        "hs040",
        4,
        |x| -x[0] * x[1] * x[2] * x[3],
        |x| {
            vec![
                x[0].powi(3) + x[1].powi(2) - 1.0,
                x[0].powi(2) * x[3] - x[2],
                x[3].powi(2) - x[1],
            ]
        },
        none,
        vec![],
        vec![],
        vec![0.8; 4],
        -0.25,
        Some(vec![
            2f64.powf(-1.0 / 3.0),
            2f64.powf(-0.5),
            2f64.powf(-11.0 / 12.0),
            2f64.powf(-0.25),
        ]),
    )
}
pub fn hs042() -> Hs {
    hs(
        "hs042",
        4,
        |x| {
            (x[0] - 1.0).powi(2)
                + (x[1] - 2.0).powi(2)
                + (x[2] - 3.0).powi(2)
                + (x[3] - 4.0).powi(2)
        },
        |x| vec![x[0] - 2.0, x[2].powi(2) + x[3].powi(2) - 2.0],
        none,
        vec![],
        vec![],
        vec![1.0; 4],
        28.0 - 10.0 * 2f64.sqrt(),
        Some(vec![2.0, 2.0, 0.6 * 2f64.sqrt(), 0.8 * 2f64.sqrt()]),
    )
}
pub fn hs043() -> Hs {
    hs(
        "hs043",
        4,
        |x| {
            x[0].powi(2) + x[1].powi(2) + 2.0 * x[2].powi(2) + x[3].powi(2)
                - 5.0 * x[0]
                - 5.0 * x[1]
                - 21.0 * x[2]
                + 7.0 * x[3]
        },
        none,
        |x| {
            vec![
                8.0 - x[0].powi(2) - x[1].powi(2) - x[2].powi(2) - x[3].powi(2) - x[0] + x[1]
                    - x[2]
                    + x[3],
                10.0 - x[0].powi(2) - 2.0 * x[1].powi(2) - x[2].powi(2) - 2.0 * x[3].powi(2)
                    + x[0]
                    + x[3],
                5.0 - 2.0 * x[0].powi(2) - x[1].powi(2) - x[2].powi(2) - 2.0 * x[0] + x[1] + x[3],
            ]
        },
        vec![],
        vec![],
        vec![0.0; 4],
        -44.0,
        Some(vec![0.0, 1.0, 2.0, -1.0]),
    )
}
pub fn hs044() -> Hs {
    hs(
        "hs044",
        4,
        |x| x[0] - x[1] - x[2] - x[0] * x[2] + x[0] * x[3] + x[1] * x[2] - x[1] * x[3],
        none,
        |x| {
            vec![
                8.0 - x[0] - 2.0 * x[1],
                12.0 - 4.0 * x[0] - x[1],
                12.0 - 3.0 * x[0] - 4.0 * x[1],
                8.0 - 2.0 * x[2] - x[3],
                8.0 - x[2] - 2.0 * x[3],
                5.0 - x[2] - x[3],
            ]
        },
        vec![0.0; 4],
        vec![],
        vec![0.0; 4],
        -15.0,
        Some(vec![0.0, 3.0, 0.0, 4.0]),
    )
}
pub fn hs046() -> Hs {
    hs(
        "hs046",
        5,
        |x| {
            (x[0] - x[1]).powi(2)
                + (x[2] - 1.0).powi(2)
                + (x[3] - 1.0).powi(4)
                + (x[4] - 1.0).powi(6)
        },
        |x| {
            vec![
                x[0].powi(2) * x[3] + (x[3] - x[4]).sin() - 1.0,
                x[1] + x[2].powi(4) * x[3].powi(2) - 2.0,
            ]
        },
        none,
        vec![],
        vec![],
        vec![0.5 * 2f64.sqrt(), 1.75, 0.5, 2.0, 2.0],
        0.0,
        Some(vec![1.0; 5]),
    )
}
pub fn hs047() -> Hs {
    hs(
        "hs047",
        5,
        |x| {
            (x[0] - x[1]).powi(2)
                + (x[1] - x[2]).powi(3)
                + (x[2] - x[3]).powi(4)
                + (x[3] - x[4]).powi(4)
        },
        |x| {
            vec![
                x[0] + x[1].powi(2) + x[2].powi(3) - 3.0,
                x[1] - x[2].powi(2) + x[3] - 1.0,
                x[0] * x[4] - 1.0,
            ]
        },
        none,
        vec![],
        vec![],
        vec![2.0, 2f64.sqrt(), -1.0, 2.0 - 2f64.sqrt(), 0.5],
        0.0,
        Some(vec![1.0; 5]),
    )
}
pub fn hs048() -> Hs {
    hs(
        "hs048",
        5,
        |x| (x[0] - 1.0).powi(2) + (x[1] - x[2]).powi(2) + (x[3] - x[4]).powi(2),
        |x| {
            vec![
                x[0] + x[1] + x[2] + x[3] + x[4] - 5.0,
                x[2] - 2.0 * (x[3] + x[4]) + 3.0,
            ]
        },
        none,
        vec![],
        vec![],
        vec![3.0, 5.0, -3.0, 2.0, -2.0],
        0.0,
        Some(vec![1.0; 5]),
    )
}
pub fn hs049() -> Hs {
    hs(
        "hs049",
        5,
        |x| {
            (x[0] - x[1]).powi(2)
                + (x[2] - 1.0).powi(2)
                + (x[3] - 1.0).powi(4)
                + (x[4] - 1.0).powi(6)
        },
        |x| {
            vec![
                x[0] + x[1] + x[2] + 4.0 * x[3] - 7.0,
                x[2] + 5.0 * x[4] - 6.0,
            ]
        },
        none,
        vec![],
        vec![],
        vec![10.0, 7.0, 2.0, -3.0, 0.8],
        0.0,
        Some(vec![1.0; 5]),
    )
}
pub fn hs050() -> Hs {
    hs(
        "hs050",
        5,
        |x| {
            (x[0] - x[1]).powi(2)
                + (x[1] - x[2]).powi(2)
                + (x[2] - x[3]).powi(4)
                + (x[3] - x[4]).powi(2)
        },
        |x| {
            vec![
                x[0] + 2.0 * x[1] + 3.0 * x[2] - 6.0,
                x[1] + 2.0 * x[2] + 3.0 * x[3] - 6.0,
                x[2] + 2.0 * x[3] + 3.0 * x[4] - 6.0,
            ]
        },
        none,
        vec![],
        vec![],
        vec![35.0, -31.0, 11.0, 5.0, -5.0],
        0.0,
        Some(vec![1.0; 5]),
    )
}
pub fn hs051() -> Hs {
    hs(
        "hs051",
        5,
        |x| {
            (x[0] - x[1]).powi(2)
                + (x[1] + x[2] - 2.0).powi(2)
                + (x[3] - 1.0).powi(2)
                + (x[4] - 1.0).powi(2)
        },
        |x| {
            vec![
                x[0] + 3.0 * x[1] - 4.0,
                x[2] + x[3] - 2.0 * x[4],
                x[1] - x[4],
            ]
        },
        none,
        vec![],
        vec![],
        vec![2.5, 0.5, 2.0, -1.0, 0.5],
        0.0,
        Some(vec![1.0; 5]),
    )
}
pub fn hs052() -> Hs {
    hs(
        "hs052",
        5,
        |x| {
            (4.0 * x[0] - x[1]).powi(2)
                + (x[1] + x[2] - 2.0).powi(2)
                + (x[3] - 1.0).powi(2)
                + (x[4] - 1.0).powi(2)
        },
        |x| vec![x[0] + 3.0 * x[1], x[2] + x[3] - 2.0 * x[4], x[1] - x[4]],
        none,
        vec![],
        vec![],
        vec![2.0; 5],
        1859.0 / 349.0,
        Some(vec![
            -33.0 / 349.0,
            11.0 / 349.0,
            180.0 / 349.0,
            -158.0 / 349.0,
            11.0 / 349.0,
        ]),
    )
}
pub fn hs060() -> Hs {
    hs(
        "hs060",
        3,
        |x| (x[0] - 1.0).powi(2) + (x[0] - x[1]).powi(2) + (x[1] - x[2]).powi(4),
        |x| vec![x[0] * (1.0 + x[1].powi(2)) + x[2].powi(4) - 4.0 - 3.0 * 2f64.sqrt()],
        none,
        vec![-10.0; 3],
        vec![10.0; 3],
        vec![2.0; 3],
        0.0325682003,
        Some(vec![1.104859024, 1.196674194, 1.535262257]),
    )
}
pub fn hs065() -> Hs {
    hs(
        "hs065",
        3,
        |x| (x[0] - x[1]).powi(2) + (x[0] + x[1] - 10.0).powi(2) / 9.0 + (x[2] - 5.0).powi(2),
        none,
        |x| vec![48.0 - x[0].powi(2) - x[1].powi(2) - x[2].powi(2)],
        vec![-4.5, -4.5, -5.0],
        vec![4.5, 4.5, 5.0],
        vec![-5.0, 5.0, 0.0],
        0.9535288567,
        Some(vec![3.650461821, 3.650461821, 4.620417557]),
    )
}
pub fn hs071() -> Hs {
    hs(
        "hs071",
        4,
        |x| x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2],
        |x| vec![x[0].powi(2) + x[1].powi(2) + x[2].powi(2) + x[3].powi(2) - 40.0],
        |x| vec![x[0] * x[1] * x[2] * x[3] - 25.0],
        vec![1.0; 4],
        vec![5.0; 4],
        vec![1.0, 5.0, 5.0, 1.0],
        17.0140173,
        Some(vec![1.0, 4.7429994, 3.8211503, 1.3794082]),
    )
}
pub fn hs076() -> Hs {
    hs(
        "hs076",
        4,
        |x| {
            x[0].powi(2) + 0.5 * x[1].powi(2) + x[2].powi(2) + 0.5 * x[3].powi(2) - x[0] * x[2]
                + x[2] * x[3]
                - x[0]
                - 3.0 * x[1]
                + x[2]
                - x[3]
        },
        none,
        |x| {
            vec![
                5.0 - x[0] - 2.0 * x[1] - x[2] - x[3],
                4.0 - 3.0 * x[0] - x[1] - 2.0 * x[2] + x[3],
                x[1] + 4.0 * x[2] - 1.5,
            ]
        },
        vec![0.0; 4],
        vec![],
        vec![0.5; 4],
        -4.681818181,
        Some(vec![0.2727273, 2.090909, 0.0, 0.5454545]),
    )
}
pub fn hs077() -> Hs {
    hs(
        "hs077",
        5,
        |x| {
            (x[0] - 1.0).powi(2)
                + (x[0] - x[1]).powi(2)
                + (x[2] - 1.0).powi(2)
                + (x[3] - 1.0).powi(4)
                + (x[4] - 1.0).powi(6)
        },
        |x| {
            vec![
                x[0].powi(2) * x[3] + (x[3] - x[4]).sin() - 2.0 * 2f64.sqrt(),
                x[1] + x[2].powi(4) * x[3].powi(2) - 8.0 - 2f64.sqrt(),
            ]
        },
        none,
        vec![],
        vec![],
        vec![2.0; 5],
        0.24150513,
        Some(vec![1.166172, 1.182111, 1.380257, 1.506036, 0.6109203]),
    )
}
pub fn hs078() -> Hs {
    hs(
        "hs078",
        5,
        |x| x[0] * x[1] * x[2] * x[3] * x[4],
        |x| {
            vec![
                x[0].powi(2) + x[1].powi(2) + x[2].powi(2) + x[3].powi(2) + x[4].powi(2) - 10.0,
                x[1] * x[2] - 5.0 * x[3] * x[4],
                x[0].powi(3) + x[1].powi(3) + 1.0,
            ]
        },
        none,
        vec![],
        vec![],
        vec![-2.0, 1.5, 2.0, -1.0, -1.0],
        -2.91970041,
        Some(vec![-1.717143, 1.595709, 1.827247, -0.7636413, -0.7636450]),
    )
}
pub fn hs079() -> Hs {
    let s2 = 2f64.sqrt();
    let _ = s2;
    hs(
        "hs079",
        5,
        |x| {
            (x[0] - 1.0).powi(2)
                + (x[0] - x[1]).powi(2)
                + (x[1] - x[2]).powi(2)
                + (x[2] - x[3]).powi(4)
                + (x[3] - x[4]).powi(4)
        },
        |x| {
            let s2 = 2f64.sqrt();
            vec![
                x[0] + x[1].powi(2) + x[2].powi(3) - 2.0 - 3.0 * s2,
                x[1] - x[2].powi(2) + x[3] + 2.0 - 2.0 * s2,
                x[0] * x[4] - 2.0,
            ]
        },
        none,
        vec![],
        vec![],
        vec![2.0; 5],
        0.0787768209,
        Some(vec![1.191127, 1.362603, 1.472818, 1.635017, 1.679081]),
    )
}
pub fn hs100() -> Hs {
    hs(
        "hs100",
        7,
        |x| {
            (x[0] - 10.0).powi(2)
                + 5.0 * (x[1] - 12.0).powi(2)
                + x[2].powi(4)
                + 3.0 * (x[3] - 11.0).powi(2)
                + 10.0 * x[4].powi(6)
                + 7.0 * x[5].powi(2)
                + x[6].powi(4)
                - 4.0 * x[5] * x[6]
                - 10.0 * x[5]
                - 8.0 * x[6]
        },
        none,
        |x| {
            vec![
                127.0
                    - 2.0 * x[0].powi(2)
                    - 3.0 * x[1].powi(4)
                    - x[2]
                    - 4.0 * x[3].powi(2)
                    - 5.0 * x[4],
                282.0 - 7.0 * x[0] - 3.0 * x[1] - 10.0 * x[2].powi(2) - x[3] + x[4],
                196.0 - 23.0 * x[0] - x[1].powi(2) - 6.0 * x[5].powi(2) + 8.0 * x[6],
                -4.0 * x[0].powi(2) - x[1].powi(2) + 3.0 * x[0] * x[1]
                    - 2.0 * x[2].powi(2)
                    - 5.0 * x[5]
                    + 11.0 * x[6],
            ]
        },
        vec![],
        vec![],
        vec![1.0, 2.0, 0.0, 4.0, 0.0, 1.0, 1.0],
        680.6300573,
        Some(vec![
            2.330499, 1.951372, -0.4775414, 4.365726, -0.6244870, 1.038131, 1.594227,
        ]),
    )
}
pub fn hs110() -> Hs {
    hs(
        "hs110",
        10,
        |x| {
            let mut s = D::c(0.0);
            let mut p = D::c(1.0);
            for &xi in x {
                s = s + (xi - 2.0).ln().powi(2) + (10.0 - xi).ln().powi(2);
                p = p * xi;
            }
            s - p.powf(0.2)
        },
        none,
        none,
        vec![2.001; 10],
        vec![9.999; 10],
        vec![9.0; 10],
        -45.77846971,
        Some(vec![9.35025655; 10]),
    )
}

/// Every problem of the suite, in collection order.
pub fn all() -> Vec<Hs> {
    vec![
        hs001(),
        hs002(),
        hs003(),
        hs004(),
        hs005(),
        hs006(),
        hs007(),
        hs008(),
        hs009(),
        hs010(),
        hs011(),
        hs012(),
        hs013(),
        hs014(),
        hs015(),
        hs021(),
        hs022(),
        hs023(),
        hs026(),
        hs027(),
        hs028(),
        hs029(),
        hs032(),
        hs035(),
        hs038(),
        hs039(),
        hs040(),
        hs042(),
        hs043(),
        hs044(),
        hs046(),
        hs047(),
        hs048(),
        hs049(),
        hs050(),
        hs051(),
        hs052(),
        hs060(),
        hs065(),
        hs071(),
        hs076(),
        hs077(),
        hs078(),
        hs079(),
        hs100(),
        hs110(),
    ]
}
