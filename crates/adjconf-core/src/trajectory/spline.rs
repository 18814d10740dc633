//! A clamped C² cubic spline through joint-space waypoints (SPEC §4 b).
//!
//! The spline passes through `L ≥ 2` waypoints `q_0 … q_{L−1}` at knot times
//! `t_0 = 0 < t_1 < … < t_{L−1} = T` (knot intervals `h_i = t_{i+1} − t_i`),
//! starts and ends at rest (`q̇(0) = q̇(T) = 0`, "clamped") and is twice
//! continuously differentiable. Each piece is stored in Hermite form, by its
//! end points and end velocities; C² continuity at the interior knots is the
//! tridiagonal system
//!
//! ```text
//! h_i v_{i−1} + 2(h_{i−1} + h_i) v_i + h_{i−1} v_{i+1}
//!     = 3 (h_i (q_i − q_{i−1}) / h_{i−1} + h_{i−1} (q_{i+1} − q_i) / h_i)
//! ```
//!
//! for the knot velocities `v_i`, with `v_0 = v_{L−1} = 0`. It is strictly
//! diagonally dominant, so the Thomas algorithm solves it stably without
//! pivoting. Its matrix depends on the intervals only, so it is factored
//! once for all joints. With two waypoints the spline is the rest-to-rest
//! cubic of seed 001.
//!
//! A spline owns every buffer it needs: [`CubicSpline::set_intervals`]
//! (re-timing) and [`CubicSpline::evaluate`] allocate nothing, so a timing
//! loop can re-solve and sample one spline many times.

use crate::error::{check_each_positive, check_finite, check_len, check_positive, Error, Result};

/// A clamped C² cubic spline through waypoints in `ℝⁿ` (see the
/// [module docs](self)).
#[derive(Debug, Clone, PartialEq)]
pub struct CubicSpline {
    dof: usize,
    /// Waypoints, row-major `L × n`.
    points: Vec<f64>,
    /// Knot intervals `h_i` (`L − 1`).
    intervals: Vec<f64>,
    /// Knot times `t_i` (`L`), `t_0 = 0`.
    knots: Vec<f64>,
    /// Knot velocities `v_i`, row-major `L × n`.
    velocities: Vec<f64>,
    /// The Thomas algorithm's modified super-diagonal and pivots (`L` each),
    /// kept so that re-timing allocates nothing.
    upper: Vec<f64>,
    pivot: Vec<f64>,
}

impl CubicSpline {
    /// The spline through `points` (each of the same length `n ≥ 1`, at least
    /// two of them) with knot intervals `intervals` (`points.len() − 1` of
    /// them, each finite and > 0).
    pub fn new<P: AsRef<[f64]>>(points: &[P], intervals: &[f64]) -> Result<Self> {
        if points.len() < 2 {
            return Err(Error::invalid(
                "points",
                format!("a spline needs at least 2 waypoints, got {}", points.len()),
            ));
        }
        let dof = points[0].as_ref().len();
        if dof == 0 {
            return Err(Error::invalid(
                "points[0]",
                "a waypoint needs at least one coordinate",
            ));
        }
        let mut flat = Vec::with_capacity(points.len() * dof);
        for (i, p) in points.iter().enumerate() {
            let p = p.as_ref();
            let what = format!("points[{i}]");
            check_len(&what, dof, p.len())?;
            check_finite(&what, p)?;
            flat.extend_from_slice(p);
        }
        let count = points.len();
        let mut spline = CubicSpline {
            dof,
            points: flat,
            intervals: vec![0.0; count - 1],
            knots: vec![0.0; count],
            velocities: vec![0.0; count * dof],
            upper: vec![0.0; count],
            pivot: vec![0.0; count],
        };
        spline.set_intervals(intervals)?;
        Ok(spline)
    }

    /// Re-times the spline with new knot intervals (same rules as
    /// [`CubicSpline::new`]) and solves for the knot velocities; allocates
    /// nothing. On error the spline is left unchanged.
    pub fn set_intervals(&mut self, intervals: &[f64]) -> Result<()> {
        check_len("intervals", self.intervals.len(), intervals.len())?;
        check_each_positive("intervals", intervals)?;
        let total: f64 = intervals.iter().sum();
        if !total.is_finite() {
            return Err(Error::invalid("intervals", "their sum overflows"));
        }
        self.intervals.copy_from_slice(intervals);
        let mut t = 0.0;
        for (k, h) in self
            .knots
            .iter_mut()
            .zip(std::iter::once(0.0).chain(intervals.iter().copied()))
        {
            t += h;
            *k = t;
        }
        self.solve_velocities();
        Ok(())
    }

    /// The Thomas algorithm on the C² system of the module docs.
    fn solve_velocities(&mut self) {
        let (n, last) = (self.dof, self.knots.len() - 1);
        let h = &self.intervals;
        // Forward elimination of the matrix (shared by all joints).
        self.upper[0] = 0.0;
        for i in 1..last {
            let (a, b) = (h[i - 1], h[i]);
            let pivot = 2.0 * (a + b) - b * self.upper[i - 1];
            self.pivot[i] = pivot;
            self.upper[i] = a / pivot;
        }
        for j in 0..n {
            let p = |i: usize| self.points[i * n + j];
            // Forward substitution into the velocity column, then back substitution.
            self.velocities[j] = 0.0;
            for i in 1..last {
                let (a, b) = (h[i - 1], h[i]);
                let rhs = 3.0 * (b * (p(i) - p(i - 1)) / a + a * (p(i + 1) - p(i)) / b);
                self.velocities[i * n + j] =
                    (rhs - b * self.velocities[(i - 1) * n + j]) / self.pivot[i];
            }
            self.velocities[last * n + j] = 0.0;
            for i in (1..last).rev() {
                self.velocities[i * n + j] -= self.upper[i] * self.velocities[(i + 1) * n + j];
            }
        }
    }

    /// Degrees of freedom `n`.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Number of waypoints `L`.
    pub fn waypoints(&self) -> usize {
        self.knots.len()
    }

    /// Total time `T` (s).
    pub fn duration(&self) -> f64 {
        self.knots[self.knots.len() - 1]
    }

    /// Knot times `t_0 = 0, …, t_{L−1} = T`.
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// Knot intervals `h_i`.
    pub fn intervals(&self) -> &[f64] {
        &self.intervals
    }

    /// Piece `i` (between waypoints `i` and `i + 1`), `None` past the last.
    pub fn piece(&self, i: usize) -> Option<SplinePiece<'_>> {
        (i < self.intervals.len()).then(|| self.piece_at(i))
    }

    /// The pieces in order.
    pub fn pieces(&self) -> impl Iterator<Item = SplinePiece<'_>> + '_ {
        (0..self.intervals.len()).map(|i| self.piece_at(i))
    }

    /// Piece `i < L − 1`.
    fn piece_at(&self, i: usize) -> SplinePiece<'_> {
        let n = self.dof;
        SplinePiece {
            q0: &self.points[i * n..(i + 1) * n],
            v0: &self.velocities[i * n..(i + 1) * n],
            q1: &self.points[(i + 1) * n..(i + 2) * n],
            v1: &self.velocities[(i + 1) * n..(i + 2) * n],
            duration: self.intervals[i],
        }
    }

    /// Position, velocity and acceleration at time `t` (clamped to
    /// `[0, T]`); allocates nothing. At an interior knot the later piece is
    /// used (both sides agree: the spline is C²).
    pub fn evaluate(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) -> Result<()> {
        if t.is_nan() {
            return Err(Error::NonFinite {
                what: "t".into(),
                value: t,
            });
        }
        let t = t.clamp(0.0, self.duration());
        let i = self
            .knots
            .partition_point(|&k| k <= t)
            .saturating_sub(1)
            .min(self.intervals.len() - 1);
        let piece = self.piece_at(i);
        // At (or past) the piece's end knot, its end exactly: the knot times
        // are running sums of the intervals, so (t − t_i)/h_i can round to
        // just below 1 there.
        let s = if t >= self.knots[i + 1] {
            1.0
        } else {
            ((t - self.knots[i]) / piece.duration).clamp(0.0, 1.0)
        };
        piece.sample(s, q, qd, qdd)
    }

    /// For each joint, the smallest and largest value the spline takes over
    /// its whole length (exact: the ends of each piece and the roots of its
    /// derivative). A spline can overshoot its waypoints between knots.
    pub fn ranges(&self) -> Vec<[f64; 2]> {
        (0..self.dof)
            .map(|j| {
                self.pieces()
                    .map(|p| p.range(j))
                    .fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], [a, b]| {
                        [lo.min(a), hi.max(b)]
                    })
            })
            .collect()
    }
}

/// One cubic piece in Hermite form: from `q0` with velocity `v0` to `q1`
/// with velocity `v1` in `duration` seconds. In the normalised time
/// `s = τ/duration ∈ [0, 1]`, joint `j` follows
/// `q(s) = c0 + c1·s + c2·s² + c3·s³` with `c0 = q0`, `c1 = h·v0`,
/// `c2 = 3Δ − h(2v0 + v1)`, `c3 = h(v0 + v1) − 2Δ` (`Δ = q1 − q0`, `h` the
/// duration).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SplinePiece<'a> {
    q0: &'a [f64],
    v0: &'a [f64],
    q1: &'a [f64],
    v1: &'a [f64],
    duration: f64,
}

impl<'a> SplinePiece<'a> {
    /// A piece from its end points and end velocities (all of one length,
    /// finite) and its duration (finite, > 0).
    pub fn new(
        q0: &'a [f64],
        v0: &'a [f64],
        q1: &'a [f64],
        v1: &'a [f64],
        duration: f64,
    ) -> Result<Self> {
        let n = q0.len();
        for (what, v) in [("q0", q0), ("v0", v0), ("q1", q1), ("v1", v1)] {
            check_len(what, n, v.len())?;
            check_finite(what, v)?;
        }
        check_positive("duration", duration)?;
        Ok(SplinePiece {
            q0,
            v0,
            q1,
            v1,
            duration,
        })
    }

    /// Degrees of freedom.
    pub fn dof(&self) -> usize {
        self.q0.len()
    }

    /// Duration (s).
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// `[c0, c1, c2, c3]` of joint `j < dof` (see the type's docs).
    pub(crate) fn coefficients(&self, j: usize) -> [f64; 4] {
        let (h, d) = (self.duration, self.q1[j] - self.q0[j]);
        let (v0, v1) = (h * self.v0[j], h * self.v1[j]);
        [self.q0[j], v0, 3.0 * d - 2.0 * v0 - v1, v0 + v1 - 2.0 * d]
    }

    /// Position, velocity and acceleration (in time, not in `s`) at the
    /// normalised time `s` (not clamped: outside `[0, 1]` the cubic is
    /// extrapolated), into slices of [`SplinePiece::dof`] entries;
    /// allocates nothing.
    pub fn sample(&self, s: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) -> Result<()> {
        for (what, out) in [("q", &*q), ("qd", &*qd), ("qdd", &*qdd)] {
            check_len(what, self.dof(), out.len())?;
        }
        let (i1, i2) = (1.0 / self.duration, 1.0 / (self.duration * self.duration));
        for j in 0..self.dof() {
            let [c0, c1, c2, c3] = self.coefficients(j);
            q[j] = c0 + s * (c1 + s * (c2 + s * c3));
            // The velocity in Hermite form rather than from the coefficients:
            // the same cubic, but its weights are exactly (0, 1, 0) and
            // (0, 0, 1) at the ends, so a piece ending at rest returns exactly
            // zero there instead of a cancellation residue of ~1e-12.
            let d = self.q1[j] - self.q0[j];
            let (w_d, w_0, w_1) = (
                6.0 * s * (1.0 - s),
                1.0 - s * (4.0 - 3.0 * s),
                s * (3.0 * s - 2.0),
            );
            qd[j] = w_d * d * i1 + w_0 * self.v0[j] + w_1 * self.v1[j];
            qdd[j] = (2.0 * c2 + 6.0 * s * c3) * i2;
        }
        Ok(())
    }

    /// The smallest and largest value of joint `j < dof` over the piece
    /// (exact).
    pub(crate) fn range(&self, j: usize) -> [f64; 2] {
        let [c0, c1, c2, c3] = self.coefficients(j);
        let at = |s: f64| c0 + s * (c1 + s * (c2 + s * c3));
        let (mut lo, mut hi) = (at(0.0).min(at(1.0)), at(0.0).max(at(1.0)));
        // Roots of q'(s) = 3c3·s² + 2c2·s + c1 in (0, 1), by the
        // cancellation-free quadratic formula.
        let (a, b, c) = (3.0 * c3, 2.0 * c2, c1);
        let mut roots = [f64::NAN; 2];
        if a == 0.0 {
            if b != 0.0 {
                roots[0] = -c / b;
            }
        } else {
            let disc = b * b - 4.0 * a * c;
            if disc >= 0.0 {
                let q = -0.5 * (b + b.signum() * disc.sqrt());
                roots[0] = q / a;
                if q != 0.0 {
                    roots[1] = c / q;
                }
            }
        }
        for s in roots.into_iter().filter(|s| *s > 0.0 && *s < 1.0) {
            lo = lo.min(at(s));
            hi = hi.max(at(s));
        }
        [lo, hi]
    }
}
