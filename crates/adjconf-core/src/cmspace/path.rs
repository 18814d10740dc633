//! Piecewise bang-bang CM paths (seed §2–3): sub-paths `A → C → E` with
//! continuous position and velocity at the junctions, each axis a
//! [`BangBang`] profile, the y-motion optionally split at an obstacle peak
//! `B` whose time is set by the x-motion.

use super::motion::{joint_rates, singular_joint_velocity};
use super::space::{wrap, Boundary, CmSpace, Parity};
use crate::trajectory::bang_bang::BangBang;
use std::f64::consts::PI;

/// The point where the y-motion of a sub-path splits (the seed's obstacle
/// peak `B`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViaPoint {
    /// Absolute time at `B` (s), set by the x-motion reaching `position[0]`.
    pub time: f64,
    /// CM position at `B` (m).
    pub position: [f64; 2],
    /// CM velocity at `B` (m/s).
    pub velocity: [f64; 2],
}

/// One sub-path: both axes bang-bang over `[start_time, start_time + duration]`.
#[derive(Debug, Clone, PartialEq)]
pub struct CmSegment {
    /// Absolute start time (s).
    pub start_time: f64,
    /// Duration (s).
    pub duration: f64,
    /// The CM map (parity) the sub-path runs in.
    pub parity: Parity,
    /// The x profile over the whole sub-path.
    pub x: BangBang,
    /// The y profiles: `(start offset within the sub-path, profile)`, one
    /// piece, or two split at the via point.
    pub y: Vec<(f64, BangBang)>,
    /// The via point of a split y-motion.
    pub via: Option<ViaPoint>,
}

/// A boundary conditions of one end of a sub-path: position and velocity.
pub type EndState = ([f64; 2], [f64; 2]);

/// CM position, velocity and acceleration at one instant.
pub type CmState = ([f64; 2], [f64; 2], [f64; 2]);

impl CmSegment {
    /// The sub-path from `from` to `to` in `duration` seconds, the y-motion
    /// split at the x-position `via.0` with `(y, v_y) = (via.1, via.2)`
    /// there. `None` when the x-motion never reaches `via.0` strictly inside
    /// the sub-path.
    pub fn new(
        from: EndState,
        to: EndState,
        start_time: f64,
        duration: f64,
        parity: Parity,
        via: Option<(f64, f64, f64)>,
    ) -> Option<CmSegment> {
        let ((a, va), (c, vc)) = (from, to);
        let x = BangBang::new_unchecked(a[0], va[0], c[0], vc[0], duration);
        let (y, via) = match via {
            None => (
                vec![(
                    0.0,
                    BangBang::new_unchecked(a[1], va[1], c[1], vc[1], duration),
                )],
                None,
            ),
            Some((xb, yb, vyb)) => {
                let tb = x.time_at_position(xb)?;
                let margin = 1e-3 * duration;
                if tb < margin || tb > duration - margin {
                    return None;
                }
                let first = BangBang::new_unchecked(a[1], va[1], yb, vyb, tb);
                let second = BangBang::new_unchecked(yb, vyb, c[1], vc[1], duration - tb);
                (
                    vec![(0.0, first), (tb, second)],
                    Some(ViaPoint {
                        time: start_time + tb,
                        position: [xb, yb],
                        velocity: [x.velocity(tb), vyb],
                    }),
                )
            }
        };
        Some(CmSegment {
            start_time,
            duration,
            parity,
            x,
            y,
            via,
        })
    }

    /// CM position, velocity and acceleration at the local time `t`.
    pub fn state(&self, t: f64) -> CmState {
        let (x, vx, ax) = self.x.state(t);
        let piece = self
            .y
            .iter()
            .rev()
            .find(|(t0, _)| t >= *t0)
            .unwrap_or(&self.y[0]);
        let (y, vy, ay) = piece.1.state(t - piece.0);
        ([x, y], [vx, vy], [ax, ay])
    }

    /// The squared acceleration magnitude `a_x² + a_y²` of each y-piece
    /// (`|a_x|` is constant over the sub-path, so these are all the phases'
    /// peaks).
    pub fn phase_peaks_squared(&self, out: &mut Vec<f64>) {
        let ax = self.x.peak();
        out.extend(self.y.iter().map(|(_, p)| ax * ax + p.peak() * p.peak()));
    }

    /// The largest `‖(a_x, a_y)‖` over the sub-path.
    pub fn peak_acceleration(&self) -> f64 {
        let ax = self.x.peak();
        self.y
            .iter()
            .map(|(_, p)| ax.hypot(p.peak()))
            .fold(0.0, f64::max)
    }
}

/// Where a path changes map: on a boundary, tangent to it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Switch {
    /// Which boundary.
    pub boundary: Boundary,
    /// Absolute time at `C` (s).
    pub time: f64,
    /// The CM point `C` on the boundary (m).
    pub point: [f64; 2],
    /// The signed tangent speed at `C` (m/s; positive = counter-clockwise).
    pub tangent_speed: f64,
}

/// A whole CM path: consecutive sub-paths and an optional map change.
#[derive(Debug, Clone, PartialEq)]
pub struct CmPath {
    /// The sub-paths, in time order.
    pub segments: Vec<CmSegment>,
    /// The map change between the first and second sub-path, if any.
    pub switch: Option<Switch>,
}

/// One sample of a path in CM and joint space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathSample {
    /// Time (s).
    pub t: f64,
    /// CM position, velocity, acceleration.
    pub cm: [[f64; 2]; 3],
    /// Joint position, velocity, acceleration (angles unwrapped, continuous).
    pub joints: [[f64; 2]; 3],
    /// The map the sample lies in.
    pub parity: Parity,
    /// Whether the configuration is singular (on a boundary).
    pub singular: bool,
}

impl CmPath {
    /// Total duration.
    pub fn duration(&self) -> f64 {
        self.segments
            .last()
            .map_or(0.0, |s| s.start_time + s.duration)
    }

    /// The index of the sub-path active at `t` (right-continuous: a junction
    /// time belongs to the later sub-path, the final time to the last).
    pub fn segment_at(&self, t: f64) -> usize {
        self.segments
            .iter()
            .rposition(|s| t >= s.start_time)
            .unwrap_or(0)
    }

    /// CM position, velocity and acceleration at `t`.
    pub fn state(&self, t: f64) -> CmState {
        let s = &self.segments[self.segment_at(t)];
        s.state(t - s.start_time)
    }

    /// The CM position, velocity and acceleration at the boundary point `C`
    /// seen from each side, `[C⁻, C⁺]` (the end of the first sub-path and
    /// the start of the second); `None` without a map change. Position and
    /// velocity agree on both sides, the acceleration in general does not.
    pub fn crossing_states(&self) -> Option<[CmState; 2]> {
        self.switch?;
        let (before, after) = (self.segments.first()?, self.segments.get(1)?);
        Some([before.state(before.duration), after.state(0.0)])
    }

    /// The joint velocities on each side of the boundary point `C`,
    /// `[q̇(C⁻), q̇(C⁺)]`, from the closed-form limit of
    /// [`singular_joint_velocity`]: `θ̇2(C±)² = ‖c‖·r̈(C±)/(L1·L2)` with the
    /// radial CM acceleration `r̈` of that side. They agree only when `r̈`
    /// is continuous at `C`; a jump of the CM acceleration's radial part at
    /// the singular point is a jump of the joint velocities (the inverse
    /// kinematics has a square-root branch point there). `None` without a
    /// map change.
    pub fn crossing_joint_velocities(&self, space: &CmSpace) -> Option<[[f64; 2]; 2]> {
        let sw = self.switch?;
        let states = self.crossing_states()?;
        // θ2 passes through its singular value in one direction: from
        // sin θ2 > 0 (elbow-down) to sin θ2 < 0 it increases through π and
        // decreases through 0.
        let (theta2, through) = match sw.boundary {
            Boundary::Inner => (PI, 1.0),
            Boundary::Outer => (0.0, -1.0),
        };
        let sign = through * self.segments[0].parity.sign();
        Some(states.map(|(c, cd, cdd)| singular_joint_velocity(space, theta2, c, cd, cdd, sign)))
    }

    /// The largest `‖c̈‖` of the profiles (analytic: the largest phase peak).
    pub fn peak_acceleration(&self) -> f64 {
        self.segments
            .iter()
            .map(CmSegment::peak_acceleration)
            .fold(0.0, f64::max)
    }

    /// CM and joint samples at `times` (sorted), joint angles continuous and
    /// starting at `start` (equal to `start` modulo 2π at `t = 0`). On a
    /// singular sample the joint velocity is the tangent-velocity limit with
    /// the sign of the nearest regular instant of the same sub-path, and the
    /// acceleration that of that instant (a one-sided limit).
    pub fn sample(&self, space: &CmSpace, times: &[f64], start: [f64; 2]) -> Vec<PathSample> {
        let mut out: Vec<PathSample> = Vec::with_capacity(times.len());
        let mut prev: Option<[f64; 2]> = None;
        for &t in times {
            let k = self.segment_at(t);
            let seg = &self.segments[k];
            let local = t - seg.start_time;
            let (c, cd, cdd) = seg.state(local);
            let q = space.inverse_clamped(c, seg.parity);
            let (rates, singular) = match joint_rates(space, q, cd, cdd) {
                Some(r) => (r, false),
                None => (self.singular_rates(space, seg, local, q, c, cd, cdd), true),
            };
            // Unwrap against the previous sample so angles are continuous
            // (θ2 passes ±π on the inner boundary).
            let q = match prev {
                None => [
                    start[0] + wrap(q[0] - start[0]),
                    start[1] + wrap(q[1] - start[1]),
                ],
                Some(p) => [p[0] + wrap(q[0] - p[0]), p[1] + wrap(q[1] - p[1])],
            };
            prev = Some(q);
            out.push(PathSample {
                t,
                cm: [c, cd, cdd],
                joints: [q, rates.0, rates.1],
                parity: seg.parity,
                singular,
            });
        }
        out
    }

    /// Joint rates at a singular instant of `seg` (see [`CmPath::sample`]).
    fn singular_rates(
        &self,
        space: &CmSpace,
        seg: &CmSegment,
        local: f64,
        q: [f64; 2],
        c: [f64; 2],
        cd: [f64; 2],
        cdd: [f64; 2],
    ) -> ([f64; 2], [f64; 2]) {
        // Look into the sub-path, away from its nearer end.
        let dir = if local < seg.duration / 2.0 {
            1.0
        } else {
            -1.0
        };
        let mut h = 1e-7 * seg.duration;
        let mut regular = None;
        while h < 0.25 * seg.duration {
            let tl = local + dir * h;
            let (c2, cd2, cdd2) = seg.state(tl);
            let q2 = space.inverse_clamped(c2, seg.parity);
            if let Some(r) = joint_rates(space, q2, cd2, cdd2) {
                regular = Some(r);
                break;
            }
            h *= 2.0;
        }
        let (qd_near, qdd_near) = regular.unwrap_or(([0.0; 2], [0.0; 2]));
        let sign = if qd_near[1] < 0.0 { -1.0 } else { 1.0 };
        // The limit formula needs θ2 exactly 0 or π.
        let theta2 = if q[1].cos() < 0.0 { PI } else { 0.0 };
        let qd = singular_joint_velocity(space, theta2, c, cd, cdd, sign);
        (qd, qdd_near)
    }
}
