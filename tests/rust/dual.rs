//! Forward-mode dual numbers, so the test problems are written once and
//! their gradients and Jacobians are exact (no hand-derived derivatives to
//! get wrong).

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Largest number of variables of a test problem.
pub const MAX_N: usize = 10;

/// A value with its gradient.
#[derive(Clone, Copy, Debug)]
pub struct D {
    pub v: f64,
    pub g: [f64; MAX_N],
}

impl D {
    pub fn c(v: f64) -> D {
        D { v, g: [0.0; MAX_N] }
    }
    pub fn var(v: f64, i: usize) -> D {
        let mut g = [0.0; MAX_N];
        g[i] = 1.0;
        D { v, g }
    }
    fn chain(self, v: f64, dv: f64) -> D {
        let mut g = self.g;
        for gi in g.iter_mut() {
            *gi *= dv;
        }
        D { v, g }
    }
    pub fn powi(self, k: i32) -> D {
        self.chain(self.v.powi(k), k as f64 * self.v.powi(k - 1))
    }
    pub fn powf(self, p: f64) -> D {
        self.chain(self.v.powf(p), p * self.v.powf(p - 1.0))
    }
    pub fn sin(self) -> D {
        self.chain(self.v.sin(), self.v.cos())
    }
    pub fn cos(self) -> D {
        self.chain(self.v.cos(), -self.v.sin())
    }
    pub fn ln(self) -> D {
        self.chain(self.v.ln(), 1.0 / self.v)
    }
    pub fn exp(self) -> D {
        self.chain(self.v.exp(), self.v.exp())
    }
    pub fn sqrt(self) -> D {
        self.chain(self.v.sqrt(), 0.5 / self.v.sqrt())
    }
}

impl Add for D {
    type Output = D;
    fn add(self, o: D) -> D {
        let mut g = self.g;
        for i in 0..MAX_N {
            g[i] += o.g[i];
        }
        D { v: self.v + o.v, g }
    }
}
impl Sub for D {
    type Output = D;
    fn sub(self, o: D) -> D {
        self + (-o)
    }
}
impl Neg for D {
    type Output = D;
    fn neg(self) -> D {
        self.chain(-self.v, -1.0)
    }
}
impl Mul for D {
    type Output = D;
    fn mul(self, o: D) -> D {
        let mut g = [0.0; MAX_N];
        for i in 0..MAX_N {
            g[i] = self.g[i] * o.v + o.g[i] * self.v;
        }
        D { v: self.v * o.v, g }
    }
}
impl Div for D {
    type Output = D;
    fn div(self, o: D) -> D {
        self * o.chain(1.0 / o.v, -1.0 / (o.v * o.v))
    }
}
macro_rules! scalar_ops {
    ($($tr:ident $f:ident),*) => {$(
        impl $tr<f64> for D {
            type Output = D;
            fn $f(self, o: f64) -> D { $tr::$f(self, D::c(o)) }
        }
        impl $tr<D> for f64 {
            type Output = D;
            fn $f(self, o: D) -> D { $tr::$f(D::c(self), o) }
        }
    )*};
}
scalar_ops!(Add add, Sub sub, Mul mul, Div div);
