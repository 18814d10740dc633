//! The fastest trajectory as a curve and a time law: the optimisation's
//! own blend law `s = σ(t/T)` or the time-optimal parameterisation, and
//! the times at which each is checked densely.

use crate::trajectory::{BSplinePath, JointPath, PathTiming};

/// The time law `σ(τ) = 3τ² − 2τ³` of the optimisation, on the unit time
/// `τ = t/T`, with its first two derivatives: at rest at both ends, with
/// the largest acceleration there.
pub(crate) fn blend_law(tau: f64) -> (f64, f64, f64) {
    let tau = tau.clamp(0.0, 1.0);
    (
        tau * tau * (3.0 - 2.0 * tau),
        6.0 * tau * (1.0 - tau),
        6.0 - 12.0 * tau,
    )
}

/// The unit times `τ ∈ [0, 1]` of a dense check of the blend law along a
/// curve of `spans` spans: `count + 1` even steps, and the times at which
/// the curve passes its knots. Between knots the torque is smooth, so a
/// grid of even steps misses its maximum by second-order terms only; at a
/// knot the curve's third derivative jumps and the torque can have a
/// corner, which a grid must hit exactly.
pub(super) fn blend_times(spans: usize, count: usize) -> Vec<f64> {
    let mut times: Vec<f64> = (0..=count).map(|k| k as f64 / count as f64).collect();
    // σ(τ) = s has the closed-form root τ = ½ − sin(asin(1 − 2s)/3).
    times.extend((1..spans).map(|i| {
        let s = i as f64 / spans as f64;
        0.5 - ((1.0 - 2.0 * s).asin() / 3.0).sin()
    }));
    times.sort_by(f64::total_cmp);
    times
}

/// How a fastest trajectory runs along its curve.
#[derive(Debug, Clone, PartialEq)]
pub enum FastestTiming {
    /// The optimisation's own time law: `s = σ(t/T)` (continuous torques).
    Blend {
        /// `T` (s).
        duration: f64,
    },
    /// The time-optimal parameterisation of the curve (piecewise-constant
    /// path acceleration: the torques may switch abruptly).
    TimeOptimal(PathTiming),
}

/// A fastest trajectory: a B-spline curve and its time law.
#[derive(Debug, Clone, PartialEq)]
pub struct FastestTrajectory {
    /// The geometric path `q(s)`, `s ∈ [0, 1]`.
    pub path: BSplinePath,
    /// Its time law `s(t)`.
    pub timing: FastestTiming,
}

/// Evenly spaced times of the dense check of a [`FastestTiming::Blend`]
/// trajectory.
pub(super) const BLEND_CHECK_TIMES: usize = 4000;

impl FastestTrajectory {
    /// Duration (s).
    pub fn duration(&self) -> f64 {
        match &self.timing {
            FastestTiming::Blend { duration } => *duration,
            FastestTiming::TimeOptimal(timing) => timing.duration(),
        }
    }

    /// Position, velocity and acceleration at time `t` (clamped to the
    /// duration).
    pub fn state(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        match &self.timing {
            FastestTiming::Blend { duration } => {
                let (sigma, d1, d2) = blend_law(t / duration);
                self.path.evaluate(sigma, q, qd, qdd);
                let (i1, i2) = (1.0 / duration, 1.0 / (duration * duration));
                for k in 0..q.len() {
                    let (c1, c2) = (qd[k], qdd[k]);
                    qd[k] = c1 * d1 * i1;
                    qdd[k] = (c2 * d1 * d1 + c1 * d2) * i2;
                }
            }
            FastestTiming::TimeOptimal(timing) => timing.state(&self.path, t, q, qd, qdd),
        }
    }

    /// The times of the dense check: for the time-optimal law,
    /// `per_interval` even steps in every interval of its grid, both ends
    /// included (the torque may jump at a grid point, so each side is
    /// sampled; the grid holds the curve's knots, see [`Retimer`]); for the
    /// blend, [`BLEND_CHECK_TIMES`] even steps and the knots
    /// ([`blend_times`]).
    pub(super) fn check_times(&self, per_interval: usize) -> Vec<f64> {
        let FastestTiming::TimeOptimal(timing) = &self.timing else {
            let d = self.duration();
            return blend_times(self.path.spans(), BLEND_CHECK_TIMES)
                .into_iter()
                .map(|tau| d * tau)
                .collect();
        };
        let t = &timing.t;
        let mut times = Vec::with_capacity(t.len().saturating_sub(1) * (per_interval + 1));
        for w in t.windows(2) {
            for k in 0..=per_interval {
                let tk = w[0] + (w[1] - w[0]) * k as f64 / per_interval as f64;
                // The far end of an interval belongs to it, not the next one.
                times.push(tk.min(w[1] - (w[1] - w[0]) * 1e-9));
            }
        }
        times
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_blend_law_starts_and_ends_at_rest() {
        assert_eq!(blend_law(0.0), (0.0, 0.0, 6.0));
        let (s, d1, d2) = blend_law(1.0);
        assert_eq!((s, d1, d2), (1.0, 0.0, -6.0));
        let h = 1e-6;
        for k in 1..10 {
            let t = k as f64 / 10.0;
            let (a, b) = (blend_law(t + h), blend_law(t - h));
            assert!(((a.0 - b.0) / (2.0 * h) - blend_law(t).1).abs() < 1e-8);
            assert!(((a.1 - b.1) / (2.0 * h) - blend_law(t).2).abs() < 1e-6);
        }
    }
}
