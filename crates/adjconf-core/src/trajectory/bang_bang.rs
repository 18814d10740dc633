//! Bang-bang acceleration profiles of one axis (seed 000, §2).
//!
//! A profile moves from `(x0, v0)` to `(x1, v1)` in exactly `T` seconds with
//! an acceleration `a` on `[0, Ts)` and `−a` on `[Ts, T]`:
//!
//! - **case 1** (seed eq. 3): the boundary conditions are met by one constant
//!   acceleration, `2(x1 − x0 − v0·T)/T = v1 − v0`; then `a = (v1 − v0)/T`
//!   and `Ts = T`;
//! - **case 2**: one switch. With `τ = T − Ts` the seed's eqs. (10)–(11)
//!   give `(v1 − v0)·τ² − 2D·τ + D·T − (v1 − v0)·T²/2 = 0`, `D = x1 − x0 − v0·T`.
//!   Exactly one root lies in `[0, T]`; we solve the quadratic in the
//!   cancellation-free form `a = 2(E + sgn(E)·R)/T²`, `Ts = T/2 + (v1 − v0)/(2a)`
//!   with `E = D − (v1 − v0)·T/2` (zero in case 1) and
//!   `R = √(E² + (v1 − v0)²·T²/4)`.
//!
//! For a fixed duration this is the profile of smallest peak `|a|`; its peak
//! is `2(|E| + R)/T²`.

use crate::error::{check_finite, check_positive, Result};

/// Which of the seed's two cases a profile is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BangBangCase {
    /// One constant acceleration (possibly zero) over the whole duration.
    Constant,
    /// Acceleration `a`, then `−a` after the switch.
    OneSwitch,
}

/// A one-axis bang-bang profile over `[0, duration]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BangBang {
    x0: f64,
    v0: f64,
    accel: f64,
    switch: f64,
    duration: f64,
    case: BangBangCase,
}

impl BangBang {
    /// The profile from `(x0, v0)` to `(x1, v1)` in `duration` seconds.
    /// Errors name the argument when a value is not finite or the duration
    /// is not positive.
    pub fn new(x0: f64, v0: f64, x1: f64, v1: f64, duration: f64) -> Result<BangBang> {
        check_finite("bang_bang.boundary", &[x0, v0, x1, v1])?;
        check_positive("bang_bang.duration", duration)?;
        Ok(Self::new_unchecked(x0, v0, x1, v1, duration))
    }

    /// [`BangBang::new`] without validation, for inner loops whose inputs
    /// are finite by construction (`duration > 0`).
    pub(crate) fn new_unchecked(x0: f64, v0: f64, x1: f64, v1: f64, t: f64) -> BangBang {
        let dv = v1 - v0;
        let d = x1 - x0 - v0 * t;
        let e = d - dv * t / 2.0;
        let scale = d.abs() + dv.abs() * t + x0.abs().max(x1.abs()) + f64::MIN_POSITIVE;
        if e.abs() <= 1e-13 * scale {
            return BangBang {
                x0,
                v0,
                accel: dv / t,
                switch: t,
                duration: t,
                case: BangBangCase::Constant,
            };
        }
        let r = (e * e + dv * dv * t * t / 4.0).sqrt();
        let accel = 2.0 * (e + e.signum() * r) / (t * t);
        let switch = (t / 2.0 + dv / (2.0 * accel)).clamp(0.0, t);
        BangBang {
            x0,
            v0,
            accel,
            switch,
            duration: t,
            case: BangBangCase::OneSwitch,
        }
    }

    /// The case of the seed this profile falls in.
    pub fn case(&self) -> BangBangCase {
        self.case
    }

    /// The signed acceleration of the first phase (`−a` follows the switch).
    pub fn accel(&self) -> f64 {
        self.accel
    }

    /// The peak acceleration magnitude `|a|`.
    pub fn peak(&self) -> f64 {
        self.accel.abs()
    }

    /// The switch time `Ts` (equal to the duration in case 1).
    pub fn switch_time(&self) -> f64 {
        self.switch
    }

    /// The duration `T`.
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// Position and velocity at the switch.
    fn at_switch(&self) -> (f64, f64) {
        let ts = self.switch;
        (
            self.x0 + self.v0 * ts + 0.5 * self.accel * ts * ts,
            self.v0 + self.accel * ts,
        )
    }

    /// Position, velocity and acceleration at `t` (clamped to `[0, T]`).
    /// The acceleration is right-continuous: `−a` at the switch itself.
    pub fn state(&self, t: f64) -> (f64, f64, f64) {
        let t = t.clamp(0.0, self.duration);
        if t < self.switch || self.case == BangBangCase::Constant {
            (
                self.x0 + self.v0 * t + 0.5 * self.accel * t * t,
                self.v0 + self.accel * t,
                self.accel,
            )
        } else {
            let (xs, vs) = self.at_switch();
            let tau = t - self.switch;
            (
                xs + vs * tau - 0.5 * self.accel * tau * tau,
                vs - self.accel * tau,
                -self.accel,
            )
        }
    }

    /// Position at `t`.
    pub fn position(&self, t: f64) -> f64 {
        self.state(t).0
    }

    /// Velocity at `t`.
    pub fn velocity(&self, t: f64) -> f64 {
        self.state(t).1
    }

    /// Acceleration at `t` (right-continuous).
    pub fn acceleration(&self, t: f64) -> f64 {
        self.state(t).2
    }

    /// The first time in `[0, T]` at which the position equals `x`, if any:
    /// how the seed sets the time `T_obs` of an obstacle peak from the
    /// x-motion (a quadratic per phase).
    pub fn time_at_position(&self, x: f64) -> Option<f64> {
        let first = smallest_root_in(0.5 * self.accel, self.v0, self.x0 - x, self.switch);
        if first.is_some() || self.case == BangBangCase::Constant {
            return first;
        }
        let (xs, vs) = self.at_switch();
        smallest_root_in(-0.5 * self.accel, vs, xs - x, self.duration - self.switch)
            .map(|tau| self.switch + tau)
    }
}

/// The smallest root of `a·t² + b·t + c` in `[0, t_max]` (with a little
/// slack for round-off at the ends).
fn smallest_root_in(a: f64, b: f64, c: f64, t_max: f64) -> Option<f64> {
    let slack = 1e-12 * t_max.max(1.0);
    let accept = |t: f64| (t >= -slack && t <= t_max + slack).then(|| t.clamp(0.0, t_max));
    let scale = a.abs() * t_max * t_max + b.abs() * t_max;
    if a.abs() * t_max * t_max <= 1e-14 * scale.max(f64::MIN_POSITIVE) || a == 0.0 {
        if b == 0.0 {
            return (c == 0.0).then_some(0.0);
        }
        return accept(-c / b);
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        // A tangency lost to round-off still counts as reaching x.
        if disc > -1e-12 * (b * b + (4.0 * a * c).abs()) {
            return accept(-b / (2.0 * a));
        }
        return None;
    }
    let sq = disc.sqrt();
    let q = -0.5 * (b + b.signum() * sq);
    let (r1, r2) = if q == 0.0 { (0.0, 0.0) } else { (q / a, c / q) };
    let (lo, hi) = if r1 <= r2 { (r1, r2) } else { (r2, r1) };
    accept(lo).or_else(|| accept(hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rest_to_rest_switches_half_way() {
        let p = BangBang::new(0.0, 0.0, 1.0, 0.0, 2.0).unwrap();
        assert_eq!(p.case(), BangBangCase::OneSwitch);
        assert!((p.accel() - 1.0).abs() < 1e-15);
        assert!((p.switch_time() - 1.0).abs() < 1e-15);
        assert!((p.position(2.0) - 1.0).abs() < 1e-15);
        assert!((p.time_at_position(0.5).unwrap() - 1.0).abs() < 1e-9);
    }

    #[test]
    fn consistent_conditions_are_case_one() {
        // x = t² on [0, 1]: a = 2, v1 = 2.
        let p = BangBang::new(0.0, 0.0, 1.0, 2.0, 1.0).unwrap();
        assert_eq!(p.case(), BangBangCase::Constant);
        assert!((p.accel() - 2.0).abs() < 1e-12);
    }

    #[test]
    fn bad_duration_names_the_field() {
        let e = BangBang::new(0.0, 0.0, 1.0, 0.0, -1.0).unwrap_err();
        assert!(e.to_string().contains("bang_bang.duration"), "{e}");
    }
}
