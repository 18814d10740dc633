//! Two `f64` computations side by side: a lane type whose every operation
//! is the IEEE-754 operation of each lane alone (correctly rounded add,
//! subtract, multiply; no fused multiply-add), so a pass written once over
//! it gives each lane the bits the scalar pass gives that lane's inputs,
//! at the cost of about one pass. The batch RNEA of `rnea.rs` runs two
//! poses of a batch through it.
//!
//! The lanes are a pair of scalars, each operation written lane by lane
//! (the crate has no `unsafe`, so no intrinsics): the arithmetic is that
//! of the scalars whatever the compiler makes of it, and on x86-64 it
//! turns each into one packed SSE2 instruction.

use std::ops::{Add, Mul, Neg, Sub};

mod imp {
    /// Two lanes of `f64` (aligned as one 128-bit register, which the
    /// compiler's vectoriser fills with one packed instruction per
    /// operation on x86-64's SSE2 and aarch64's NEON).
    #[derive(Clone, Copy, Debug)]
    #[repr(C, align(16))]
    pub(crate) struct F2([f64; 2]);

    impl F2 {
        /// Both lanes +0.
        pub(crate) const ZERO: F2 = F2([0.0, 0.0]);
        /// Lanes `(a, b)`.
        #[inline(always)]
        pub(crate) fn new(a: f64, b: f64) -> F2 {
            F2([a, b])
        }
        /// `x` in both lanes.
        #[inline(always)]
        pub(crate) fn splat(x: f64) -> F2 {
            F2([x, x])
        }
        /// The two lanes.
        #[inline(always)]
        pub(crate) fn lanes(self) -> (f64, f64) {
            (self.0[0], self.0[1])
        }
        #[inline(always)]
        pub(super) fn add(self, o: F2) -> F2 {
            F2([self.0[0] + o.0[0], self.0[1] + o.0[1]])
        }
        #[inline(always)]
        pub(super) fn sub(self, o: F2) -> F2 {
            F2([self.0[0] - o.0[0], self.0[1] - o.0[1]])
        }
        #[inline(always)]
        pub(super) fn mul(self, o: F2) -> F2 {
            F2([self.0[0] * o.0[0], self.0[1] * o.0[1]])
        }
        #[inline(always)]
        pub(super) fn neg(self) -> F2 {
            F2([-self.0[0], -self.0[1]])
        }
    }
}

pub(crate) use imp::F2;

impl Add for F2 {
    type Output = F2;
    #[inline(always)]
    fn add(self, o: F2) -> F2 {
        F2::add(self, o)
    }
}

impl Sub for F2 {
    type Output = F2;
    #[inline(always)]
    fn sub(self, o: F2) -> F2 {
        F2::sub(self, o)
    }
}

impl Mul for F2 {
    type Output = F2;
    #[inline(always)]
    fn mul(self, o: F2) -> F2 {
        F2::mul(self, o)
    }
}

impl Neg for F2 {
    type Output = F2;
    #[inline(always)]
    fn neg(self) -> F2 {
        F2::neg(self)
    }
}

/// A 3-vector of lanes.
pub(crate) type V2 = [F2; 3];

/// Lanes of two 3-vectors.
#[inline(always)]
pub(crate) fn v2(a: &nalgebra::Vector3<f64>, b: &nalgebra::Vector3<f64>) -> V2 {
    [F2::new(a.x, b.x), F2::new(a.y, b.y), F2::new(a.z, b.z)]
}

/// A constant 3-vector in both lanes.
#[inline(always)]
pub(crate) fn v2_splat(a: &nalgebra::Vector3<f64>) -> V2 {
    [F2::splat(a.x), F2::splat(a.y), F2::splat(a.z)]
}

/// `a + b`, entry by entry.
#[inline(always)]
pub(crate) fn vadd(a: &V2, b: &V2) -> V2 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `a · s`, entry by entry (nalgebra's `Vector3 * f64`).
#[inline(always)]
pub(crate) fn vscale(a: &V2, s: F2) -> V2 {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// `a × b` as nalgebra forms it: `(a_y b_z − a_z b_y, a_z b_x − a_x b_z,
/// a_x b_y − a_y b_x)`.
#[inline(always)]
pub(crate) fn vcross(a: &V2, b: &V2) -> V2 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `a · b` as nalgebra forms a 3-vector's dot product: `(a_x b_x + a_y b_y)
/// + a_z b_z`.
#[inline(always)]
pub(crate) fn vdot(a: &V2, b: &V2) -> F2 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// A 3 × 3 matrix of lanes, by columns.
pub(crate) type M2 = [V2; 3];

/// Lanes of two 3 × 3 matrices.
#[inline(always)]
pub(crate) fn m2(a: &nalgebra::Matrix3<f64>, b: &nalgebra::Matrix3<f64>) -> M2 {
    let col = |j: usize| {
        [
            F2::new(a[(0, j)], b[(0, j)]),
            F2::new(a[(1, j)], b[(1, j)]),
            F2::new(a[(2, j)], b[(2, j)]),
        ]
    };
    [col(0), col(1), col(2)]
}

/// A constant 3 × 3 matrix in both lanes.
#[inline(always)]
pub(crate) fn m2_splat(a: &nalgebra::Matrix3<f64>) -> M2 {
    let col = |j: usize| {
        [
            F2::splat(a[(0, j)]),
            F2::splat(a[(1, j)]),
            F2::splat(a[(2, j)]),
        ]
    };
    [col(0), col(1), col(2)]
}

/// `m · x` as nalgebra's matrix-vector product forms it, column by column:
/// `(m_0 x_0 + m_1 x_1) + m_2 x_2`.
#[inline(always)]
pub(crate) fn mvmul(m: &M2, x: &V2) -> V2 {
    let y = vscale(&m[0], x[0]);
    let y = vadd(&vscale(&m[1], x[1]), &y);
    vadd(&vscale(&m[2], x[2]), &y)
}

/// `mᵀ · x` as nalgebra's `tr_mul` forms it: one dot product per column.
#[inline(always)]
pub(crate) fn mtvmul(m: &M2, x: &V2) -> V2 {
    [vdot(&m[0], x), vdot(&m[1], x), vdot(&m[2], x)]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each lane of every operation has the scalar operation's bits, on
    /// ordinary numbers, signed zeros, subnormals, infinities and NaNs.
    #[test]
    fn each_lane_is_the_scalar_operation() {
        let specials = [
            0.0,
            -0.0,
            1.0,
            -1.5,
            1e-310,
            -1e-310,
            1e308,
            -1e308,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            std::f64::consts::PI,
            0.1,
            -7.25e-5,
        ];
        let mut draw = crate::test_support::uniform(3);
        let mut values: Vec<f64> = specials.to_vec();
        values.extend((0..200).map(|_| (draw() - 0.5) * 10f64.powi((draw() * 40.0) as i32 - 20)));
        let same = |x: f64, y: f64| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan());
        for (i, &a) in values.iter().enumerate() {
            for &b in values.iter().skip(i % 7).step_by(7) {
                let (x, y) = (F2::new(a, b), F2::new(b, a));
                for (got, want) in [
                    ((x + y).lanes(), (a + b, b + a)),
                    ((x - y).lanes(), (a - b, b - a)),
                    ((x * y).lanes(), (a * b, b * a)),
                    ((-x).lanes(), (-a, -b)),
                    (F2::splat(a).lanes(), (a, a)),
                ] {
                    assert!(same(got.0, want.0) && same(got.1, want.1), "{a} {b}");
                }
            }
        }
    }

    /// The vector and matrix helpers give nalgebra's bits in each lane.
    #[test]
    fn helpers_give_nalgebras_bits() {
        use nalgebra::{Matrix3, Vector3};
        let mut draw = crate::test_support::uniform(4);
        let mut vector = || Vector3::new(draw() - 0.5, -0.0, 3.0 * draw() - 1.0);
        for _ in 0..500 {
            let (a, b, c, d) = (vector(), vector(), vector(), vector());
            let m = Matrix3::from_columns(&[a, b, c]);
            let k = Matrix3::from_columns(&[d, c, a]);
            let bits = |x: &Vector3<f64>| x.map(f64::to_bits);
            let lane = |x: &V2, l: usize| {
                Vector3::from_fn(|i, _| {
                    if l == 0 {
                        x[i].lanes().0
                    } else {
                        x[i].lanes().1
                    }
                })
            };
            let (x2, y2, m22) = (v2(&a, &d), v2(&b, &c), m2(&m, &k));
            assert_eq!(bits(&lane(&vcross(&x2, &y2), 0)), bits(&a.cross(&b)));
            assert_eq!(bits(&lane(&vcross(&x2, &y2), 1)), bits(&d.cross(&c)));
            assert_eq!(vdot(&x2, &y2).lanes().0.to_bits(), a.dot(&b).to_bits());
            assert_eq!(bits(&lane(&mvmul(&m22, &x2), 0)), bits(&(m * a)));
            assert_eq!(bits(&lane(&mvmul(&m22, &x2), 1)), bits(&(k * d)));
            assert_eq!(bits(&lane(&mtvmul(&m22, &x2), 0)), bits(&m.tr_mul(&a)));
            assert_eq!(bits(&lane(&mtvmul(&m22, &x2), 1)), bits(&k.tr_mul(&d)));
        }
    }
}
