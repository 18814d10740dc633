//! The rest-to-rest cubic of seed 001 (eqs. 6–9) and its minimum time.
//!
//! `q(s) = q0 + (q1 − q0)(3s² − 2s³)` with `s = τ/t ∈ [0, 1]`. Along it
//! `q̇ ∝ 1/t` and `q̈ ∝ 1/t²`, so the torque at each sample is
//! `τ_j = a_j/t² + g_j` with `a_j` the gravity-free torque of the unit-time
//! motion: every torque limit is linear in `u = 1/t²` and the minimum time
//! for given end points is closed-form.

use super::scaling::{largest_u, ratio_of, split_torque_row, split_torque_rows_x2};
use crate::algorithm::Data;
use crate::error::{check_count, check_len, Error, Result};
use crate::model::Model;

/// The blend `h(s) = 3s² − 2s³` and its first two derivatives in `s`.
#[inline]
pub fn blend(s: f64) -> (f64, f64, f64) {
    (s * s * (3.0 - 2.0 * s), 6.0 * s * (1.0 - s), 6.0 - 12.0 * s)
}

/// A rest-to-rest cubic between two configurations.
#[derive(Debug, Clone, Copy)]
pub struct RestToRestCubic<'a> {
    /// Start configuration.
    pub from: &'a [f64],
    /// End configuration.
    pub to: &'a [f64],
}

impl RestToRestCubic<'_> {
    /// Position, velocity and acceleration at `s` for the motion lasting
    /// `duration` (use 1 for the unit-time motion).
    pub fn sample(&self, s: f64, duration: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let (h, h1, h2) = blend(s);
        let (i1, i2) = (1.0 / duration, 1.0 / (duration * duration));
        for k in 0..self.from.len() {
            let d = self.to[k] - self.from[k];
            q[k] = self.from[k] + d * h;
            qd[k] = d * h1 * i1;
            qdd[k] = d * h2 * i2;
        }
    }
}

/// The torque split `τ_j = a_j·u + g_j` at `N_s` evenly spaced samples
/// `s_j = j / (N_s − 1)`, with buffers for reuse.
#[derive(Debug, Clone)]
pub struct TorqueSamples {
    /// Number of samples `N_s` (≥ 2).
    pub samples: usize,
    /// Degrees of freedom.
    pub dof: usize,
    /// `a_j`, row-major `N_s × n`: gravity-free torque of the unit-time motion.
    pub inertial: Vec<f64>,
    /// `g_j`, row-major `N_s × n`: gravity torque at the sample pose.
    pub gravity: Vec<f64>,
    /// `|to − from|` per joint of the last [`TorqueSamples::compute`]: the
    /// cubic's peak velocity is `1.5·|Δq|/t`, so velocity limits bound `u`
    /// in closed form.
    span: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    /// The state of a second sample, computed in pairs with the first.
    q2: Vec<f64>,
    qd2: Vec<f64>,
    qdd2: Vec<f64>,
}

/// Most torque samples per motion: far beyond the point where more samples
/// change the verified time, and every step evaluates them all in each SQP
/// iteration.
pub const MAX_TORQUE_SAMPLES: usize = 10_000;

impl TorqueSamples {
    /// Buffers for `samples` samples of a robot with `dof` joints.
    pub fn new(samples: usize, dof: usize) -> Result<Self> {
        check_count(
            "torque_samples",
            samples,
            2,
            MAX_TORQUE_SAMPLES,
            "each sample is an inverse-dynamics evaluation in every iteration of every step",
        )?;
        Ok(TorqueSamples {
            samples,
            dof,
            inertial: vec![0.0; samples * dof],
            gravity: vec![0.0; samples * dof],
            span: vec![0.0; dof],
            q: vec![0.0; dof],
            qd: vec![0.0; dof],
            qdd: vec![0.0; dof],
            q2: vec![0.0; dof],
            qd2: vec![0.0; dof],
            qdd2: vec![0.0; dof],
        })
    }

    /// The path parameter of sample `j`.
    pub fn s(&self, j: usize) -> f64 {
        j as f64 / (self.samples - 1) as f64
    }

    /// Fills `a_j` and `g_j` for the cubic `from → to`.
    pub fn compute(
        &mut self,
        model: &Model,
        data: &mut Data,
        from: &[f64],
        to: &[f64],
    ) -> Result<()> {
        let n = self.dof;
        check_len("torque samples (robot dof)", model.dof(), n)?;
        model.check_configuration("from", from)?;
        model.check_configuration("to", to)?;
        for k in 0..n {
            self.span[k] = (to[k] - from[k]).abs();
        }
        let cubic = RestToRestCubic { from, to };
        // Two samples at a time through the batch RNEA (the same bits as
        // one at a time), an odd last one alone.
        let mut j = 0;
        while j + 1 < self.samples {
            cubic.sample(self.s(j), 1.0, &mut self.q, &mut self.qd, &mut self.qdd);
            cubic.sample(
                self.s(j + 1),
                1.0,
                &mut self.q2,
                &mut self.qd2,
                &mut self.qdd2,
            );
            let states = [
                [&self.q[..], &self.qd, &self.qdd],
                [&self.q2[..], &self.qd2, &self.qdd2],
            ];
            split_torque_rows_x2(
                model,
                data,
                states,
                &mut self.inertial,
                &mut self.gravity,
                j,
            )?;
            j += 2;
        }
        if j < self.samples {
            cubic.sample(self.s(j), 1.0, &mut self.q, &mut self.qd, &mut self.qdd);
            let state = [&self.q[..], &self.qd, &self.qdd];
            split_torque_row(model, data, state, &mut self.inertial, &mut self.gravity, j)?;
        }
        Ok(())
    }
}

/// The closed-form minimum time of a cubic under torque and velocity limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinimumTime {
    /// The motion time `t` (s); 0 when the end points coincide.
    pub time: f64,
    /// `u = 1/t²` (∞ for a motion of no length).
    pub u: f64,
    /// The binding torque (sample, joint), if a torque limit binds.
    pub binding: Option<(usize, usize)>,
    /// The joint whose velocity limit binds instead, if one does.
    pub velocity_binding: Option<usize>,
}

/// `u* = min_{j,k} (τ_hi − g)/a` for `a > 0` and `(τ_lo − g)/a` for `a < 0`,
/// and `(v_k / (1.5·|Δq_k|))²` for each joint with a velocity limit `v_k`
/// (the cubic's peak velocity); an error naming the sample and joint where gravity alone already exceeds
/// the limits (the robot cannot even hold that pose).
pub fn minimum_time(model: &Model, torques: &TorqueSamples) -> Result<MinimumTime> {
    check_len("torque samples (robot dof)", model.dof(), torques.dof)?;
    let bound = largest_u(model, &torques.inertial, &torques.gravity).map_err(|o| {
        let joint = &model.joints[o.joint];
        let [lo, hi] = joint.torque_limits;
        Error::Infeasible {
            what: format!(
                "torque of joint '{}' at s = {:.3}",
                joint.name,
                torques.s(o.sample)
            ),
            reason: format!(
                "gravity alone needs {:.4} N·m, outside the limits [{lo}, {hi}]",
                o.gravity
            ),
        }
    })?;
    // The cubic's peak velocity is 1.5·|Δq_k|/t (at s = ½), so
    // |q̇_k| ≤ v_k means u = 1/t² ≤ (v_k / (1.5·|Δq_k|))².
    let (mut u, mut binding, mut velocity_binding) = (bound.u, bound.binding, None);
    for (k, joint) in model.joints.iter().enumerate() {
        let (v, span) = (joint.velocity_limit, torques.span[k]);
        if v.is_finite() && span > 0.0 {
            let u_v = (v / (1.5 * span)).powi(2);
            if u_v < u {
                (u, binding, velocity_binding) = (u_v, None, Some(k));
            }
        }
    }
    let time = if u.is_infinite() { 0.0 } else { 1.0 / u.sqrt() };
    Ok(MinimumTime {
        time,
        u,
        binding,
        velocity_binding,
    })
}

/// The largest torque ratio (`τ/τ_hi` where `τ > 0`, `τ/τ_lo` where
/// `τ < 0`) along the cubic `from → to` of duration `time`, on `poses`
/// evenly spaced poses (SPEC §3 asks for `10(N_s − 1) + 1`), by the batch
/// RNEA along the cubic ([`crate::algorithm::rnea_along_cubic`]).
pub fn torque_ratio(
    model: &Model,
    data: &mut Data,
    from: &[f64],
    to: &[f64],
    time: f64,
    poses: usize,
) -> Result<f64> {
    let mut worst: f64 = 0.0;
    crate::algorithm::rnea_along_cubic(model, data, from, to, time, poses, |_, tau| {
        worst = worst.max(ratio_of(model, tau))
    })?;
    Ok(worst)
}
