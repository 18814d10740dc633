//! A clamped cubic B-spline path in joint space, `q(s)` for `s ∈ [0, 1]`:
//! the smooth parameterisation of the fastest trajectory (SPEC §4 c).
//!
//! With `K ≥ 4` control points `P_0 … P_{K−1}` and `L = K − 3` spans, the
//! knot vector is `[0, 0, 0, 0, 1/L, 2/L, …, (L−1)/L, 1, 1, 1, 1]`, so the
//! curve starts at `P_0`, ends at `P_{K−1}` and on span `i` (`s ∈ [i/L,
//! (i+1)/L]`) is a cubic polynomial that depends on `P_i … P_{i+3}` only,
//! inside their convex hull. Two properties the planner relies on:
//!
//! - **Rest at the ends** when `P_1 = P_0` and `P_{K−2} = P_{K−1}`
//!   (`q'(0) = 3L (P_1 − P_0)`), with the end accelerations free;
//! - **Joint limits from the control points**: each span lies in the hull of
//!   its four control points, so control points within the limits keep the
//!   whole curve within them (exact extrema come from each span as a [`SplinePiece`]).
//!
//! Each span converts exactly to a Hermite [`SplinePiece`] (its end points
//! and end derivatives in `s`), so the dense collision check of spline
//! pieces applies to it unchanged.

use super::spline::SplinePiece;
use super::topp::JointPath;
use crate::error::{check_finite, Error, Result};

/// Degree of the B-spline.
const DEGREE: usize = 3;

/// The basis functions of one parameter value: the first control point
/// they weight and, for derivative order `d ∈ {0, 1, 2}`, the weights
/// `weights[d][r]` of control points `first + r`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Basis {
    /// Index of the first of the four control points weighted.
    pub first: usize,
    /// `∂ᵈ N_{first+r}(s) / ∂sᵈ` for `d = 0, 1, 2` and `r = 0 … 3`.
    pub weights: [[f64; 4]; 3],
}

/// A clamped cubic B-spline `q(s)`, `s ∈ [0, 1]`, with uniform interior
/// knots (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq)]
pub struct BSplinePath {
    dof: usize,
    /// Control points, row-major `K × dof`.
    points: Vec<f64>,
    /// The knot vector (`K + 4` values).
    knots: Vec<f64>,
}

impl BSplinePath {
    /// The curve with `control_points` (row-major `K × dof`, `K ≥ 4`, all
    /// finite).
    pub fn new(dof: usize, control_points: Vec<f64>) -> Result<Self> {
        if dof == 0 {
            return Err(Error::invalid("dof", "must be > 0"));
        }
        if control_points.len() % dof != 0 || control_points.len() / dof < DEGREE + 1 {
            return Err(Error::invalid(
                "control_points",
                format!(
                    "must hold K ≥ 4 rows of {dof} values, got {} values",
                    control_points.len()
                ),
            ));
        }
        check_finite("control_points", &control_points)?;
        let k = control_points.len() / dof;
        let spans = k - DEGREE;
        let mut knots = vec![0.0; DEGREE + 1];
        knots.extend((1..spans).map(|i| i as f64 / spans as f64));
        knots.extend([1.0; DEGREE + 1]);
        Ok(BSplinePath {
            dof,
            points: control_points,
            knots,
        })
    }

    /// Number of control points `K`.
    pub fn control_point_count(&self) -> usize {
        self.points.len() / self.dof
    }

    /// Number of spans `L = K − 3`.
    pub fn spans(&self) -> usize {
        self.control_point_count() - DEGREE
    }

    /// Control point `i` (`dof` values).
    pub fn control_point(&self, i: usize) -> &[f64] {
        &self.points[i * self.dof..(i + 1) * self.dof]
    }

    /// All control points, row-major `K × dof`.
    pub fn control_points(&self) -> &[f64] {
        &self.points
    }

    /// Mutable control points, row-major `K × dof` (the optimiser writes
    /// them in place; the caller keeps them finite).
    pub fn control_points_mut(&mut self) -> &mut [f64] {
        &mut self.points
    }

    /// The span holding `s` (clamped to `[0, 1]`; `s = 1` is in the last).
    pub fn span_of(&self, s: f64) -> usize {
        let spans = self.spans();
        ((s.clamp(0.0, 1.0) * spans as f64).floor() as usize).min(spans - 1)
    }

    /// The basis functions and their first two derivatives at `s` (the
    /// Cox–de Boor recursion with derivatives, *The NURBS Book* A2.3,
    /// specialised to degree 3); allocates nothing.
    pub fn basis(&self, s: f64) -> Basis {
        let s = s.clamp(0.0, 1.0);
        let span = self.span_of(s);
        let k = span + DEGREE; // knots[k] ≤ s < knots[k + 1]
        let u = &self.knots;
        let mut ndu = [[0.0f64; 4]; 4];
        let mut left = [0.0f64; 4];
        let mut right = [0.0f64; 4];
        ndu[0][0] = 1.0;
        for j in 1..=DEGREE {
            left[j] = s - u[k + 1 - j];
            right[j] = u[k + j] - s;
            let mut saved = 0.0;
            for r in 0..j {
                ndu[j][r] = right[r + 1] + left[j - r];
                let temp = ndu[r][j - 1] / ndu[j][r];
                ndu[r][j] = saved + right[r + 1] * temp;
                saved = left[j - r] * temp;
            }
            ndu[j][j] = saved;
        }
        let mut weights = [[0.0f64; 4]; 3];
        for j in 0..=DEGREE {
            weights[0][j] = ndu[j][DEGREE];
        }
        for r in 0..=DEGREE {
            let mut a = [[0.0f64; 4]; 2];
            let (mut s1, mut s2) = (0usize, 1usize);
            a[0][0] = 1.0;
            for d in 1..=2usize {
                let mut value = 0.0;
                let rk = r as isize - d as isize;
                let pk = DEGREE - d;
                if r >= d {
                    let rk = rk as usize;
                    a[s2][0] = a[s1][0] / ndu[pk + 1][rk];
                    value = a[s2][0] * ndu[rk][pk];
                }
                let j1 = if rk >= -1 { 1 } else { (-rk) as usize };
                let j2 = if r as isize - 1 <= pk as isize {
                    d - 1
                } else {
                    DEGREE - r
                };
                for j in j1..=j2 {
                    let idx = (rk + j as isize) as usize;
                    a[s2][j] = (a[s1][j] - a[s1][j - 1]) / ndu[pk + 1][idx];
                    value += a[s2][j] * ndu[idx][pk];
                }
                if r <= pk {
                    a[s2][d] = -a[s1][d - 1] / ndu[pk + 1][r];
                    value += a[s2][d] * ndu[r][pk];
                }
                weights[d][r] = value;
                std::mem::swap(&mut s1, &mut s2);
            }
        }
        // Multiply by p and p(p − 1).
        for r in 0..=DEGREE {
            weights[1][r] *= DEGREE as f64;
            weights[2][r] *= (DEGREE * (DEGREE - 1)) as f64;
        }
        Basis {
            first: span,
            weights,
        }
    }

    /// Writes `q`, `q'` and `q''` at `s` from a precomputed [`Basis`].
    pub fn evaluate_with(&self, basis: &Basis, q: &mut [f64], dq: &mut [f64], ddq: &mut [f64]) {
        let n = self.dof;
        for j in 0..n {
            let (mut v0, mut v1, mut v2) = (0.0, 0.0, 0.0);
            for r in 0..4 {
                let p = self.points[(basis.first + r) * n + j];
                v0 += basis.weights[0][r] * p;
                v1 += basis.weights[1][r] * p;
                v2 += basis.weights[2][r] * p;
            }
            q[j] = v0;
            dq[j] = v1;
            ddq[j] = v2;
        }
    }

    /// The Hermite data of span `i < spans`: `(q0, v0, q1, v1, h)` with the
    /// derivatives taken in `s` and `h = 1/L` the span's length in `s`, so
    /// that `SplinePiece::new(&q0, &v0, &q1, &v1, h)` is the span exactly.
    pub fn span_hermite(&self, i: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>, f64) {
        let n = self.dof;
        let spans = self.spans();
        let (s0, s1) = (i as f64 / spans as f64, (i + 1) as f64 / spans as f64);
        let (mut q0, mut v0, mut q1, mut v1, mut scratch) = (
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
        );
        // Simple interior knots make the curve C², so evaluating a span's
        // right end with the next span's basis gives the same values.
        self.evaluate(s0, &mut q0, &mut v0, &mut scratch);
        self.evaluate(s1, &mut q1, &mut v1, &mut scratch);
        (q0, v0, q1, v1, 1.0 / spans as f64)
    }

    /// Calls `visit(piece)` on every span as a Hermite [`SplinePiece`].
    pub fn for_each_piece(
        &self,
        mut visit: impl FnMut(usize, &SplinePiece<'_>) -> Result<bool>,
    ) -> Result<()> {
        for i in 0..self.spans() {
            let (q0, v0, q1, v1, h) = self.span_hermite(i);
            let piece = SplinePiece::new(&q0, &v0, &q1, &v1, h)?;
            if !visit(i, &piece)? {
                break;
            }
        }
        Ok(())
    }

    /// The exact range `[lo, hi]` of every joint over the whole curve.
    pub fn ranges(&self) -> Result<Vec<[f64; 2]>> {
        let mut ranges = vec![[f64::INFINITY, f64::NEG_INFINITY]; self.dof];
        self.for_each_piece(|_, piece| {
            for (j, r) in ranges.iter_mut().enumerate() {
                let [lo, hi] = piece.range(j);
                r[0] = r[0].min(lo);
                r[1] = r[1].max(hi);
            }
            Ok(true)
        })?;
        Ok(ranges)
    }
}

impl JointPath for BSplinePath {
    fn dof(&self) -> usize {
        self.dof
    }
    fn length(&self) -> f64 {
        1.0
    }
    fn evaluate(&self, s: f64, q: &mut [f64], dq: &mut [f64], ddq: &mut [f64]) {
        let basis = self.basis(s);
        self.evaluate_with(&basis, q, dq, ddq);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curve() -> BSplinePath {
        // 7 control points in 2D: 4 spans.
        let pts = vec![
            0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 2.0, -1.0, 3.0, 0.5, 4.0, 1.0, 4.0, 1.0,
        ];
        BSplinePath::new(2, pts).unwrap()
    }

    #[test]
    fn basis_is_a_partition_of_unity_and_interpolates_the_ends() {
        let c = curve();
        for k in 0..=100 {
            let b = c.basis(k as f64 / 100.0);
            let sum: f64 = b.weights[0].iter().sum();
            assert!((sum - 1.0).abs() < 1e-14);
            assert!(b.weights[1].iter().sum::<f64>().abs() < 1e-12);
            assert!(b.weights[2].iter().sum::<f64>().abs() < 1e-10);
        }
        let (mut q, mut dq, mut ddq) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        c.evaluate(0.0, &mut q, &mut dq, &mut ddq);
        assert_eq!(q, [0.0, 0.0]);
        assert!(dq.iter().all(|v| v.abs() < 1e-14), "rest at the start");
        c.evaluate(1.0, &mut q, &mut dq, &mut ddq);
        assert!((q[0] - 4.0).abs() < 1e-14 && (q[1] - 1.0).abs() < 1e-14);
        assert!(dq.iter().all(|v| v.abs() < 1e-12), "rest at the end");
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let c = curve();
        let h = 1e-6;
        for k in 1..50 {
            let s = k as f64 / 50.0 + 0.003;
            let (mut q, mut dq, mut ddq) = ([0.0; 2], [0.0; 2], [0.0; 2]);
            let (mut qp, mut dqp, mut qm, mut dqm, mut x) =
                ([0.0; 2], [0.0; 2], [0.0; 2], [0.0; 2], [0.0; 2]);
            c.evaluate(s, &mut q, &mut dq, &mut ddq);
            c.evaluate(s + h, &mut qp, &mut dqp, &mut x);
            c.evaluate(s - h, &mut qm, &mut dqm, &mut x);
            for j in 0..2 {
                assert!(((qp[j] - qm[j]) / (2.0 * h) - dq[j]).abs() < 1e-6);
                assert!(((dqp[j] - dqm[j]) / (2.0 * h) - ddq[j]).abs() < 1e-4);
            }
        }
    }

    #[test]
    fn hermite_spans_reproduce_the_curve() {
        let c = curve();
        let spans = c.spans();
        c.for_each_piece(|i, piece| {
            let (mut a, mut b, mut d) = ([0.0; 2], [0.0; 2], [0.0; 2]);
            let (mut q, mut dq, mut ddq) = ([0.0; 2], [0.0; 2], [0.0; 2]);
            for k in 0..=10 {
                let local = k as f64 / 10.0;
                let s = (i as f64 + local) / spans as f64;
                piece.sample(local, &mut a, &mut b, &mut d)?;
                c.evaluate(s, &mut q, &mut dq, &mut ddq);
                for j in 0..2 {
                    assert!((a[j] - q[j]).abs() < 1e-12);
                    assert!((b[j] - dq[j]).abs() < 1e-9);
                }
            }
            Ok(true)
        })
        .unwrap();
    }

    #[test]
    fn bad_control_points_are_named_errors() {
        assert!(BSplinePath::new(2, vec![0.0; 6]).is_err());
        assert!(BSplinePath::new(2, vec![0.0; 9]).is_err());
        assert!(BSplinePath::new(0, vec![]).is_err());
        assert!(BSplinePath::new(1, vec![0.0, f64::NAN, 0.0, 0.0]).is_err());
    }
}
