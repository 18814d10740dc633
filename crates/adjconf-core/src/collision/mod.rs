//! Obstacles, robot collision parts and signed clearance (SPEC §2).
//!
//! The robot's links are capsules ("cylispheres", seed 001 §3.3) and, from
//! URDF files, boxes and the convex hulls of collision meshes; obstacles are spheres, cylinders (treated as capsules,
//! as the seed does), capsules, plates, boxes and, in planar scenes,
//! polygons ([`Obstacle`]). A [`Scene`] builds every shape once; then
//!
//! - [`clearance`] is the one query: the signed distance of every part ×
//!   obstacle pair and every self-collision pair (parts of the robot on
//!   bodies neither equal nor adjacent, minus an SRDF's disabled pairs;
//!   negative = penetration depth), witness points, the
//!   normal (from robot to obstacle) and the gradient `−nᵀ·J_p(q)`;
//! - [`min_clearance`] and [`in_collision`] answer feasibility, stopping at
//!   the first pair below a threshold;
//! - [`motion_clearance`] checks a whole joint-space motion densely by
//!   conservative advancement, [`piece_clearance`] a cubic spline piece;
//! - [`dense_clearance`] is the planner's motion-check policy (SPEC §3),
//!   with its tolerances.
//!
//! A link capsule's segment has a closed-form kernel against every obstacle
//! core but the polygon prism; link boxes, mesh hulls and self-collision
//! pairs (but capsule–capsule) go through the project's GJK
//! (`kernel/gjk.rs`) and, overlapping, the exact depth by separating axes
//! (a box, segment or point in a hull or box) or by a large box's faces,
//! else parry's EPA; segments against prisms through parry's GJK / EPA. This
//! module is the only one that uses parry. The tests check the kernels
//! against the seed's closed forms, parry's GJK and EPA, and brute force. See
//! `docs/collision.md`.

mod clearance;
mod hull;
pub(crate) use clearance::{pair_clearance, pair_gradient_entry, PairStarts};
mod kernel;
mod motion;
mod motion_check;
mod obstacle;
pub mod polygon;
mod scene;
mod shape;

pub use clearance::{
    clearance, clearance_within, in_collision, min_clearance, Clearances, PairClearance,
    COLLISION_TOLERANCE,
};
pub(crate) use motion::envelope_row;
pub use motion::{
    motion_clearance, piece_clearance, MotionClearance, MotionOptions, MotionProfile,
};
pub(crate) use motion_check::{dense_advancement_with_envelope, pair_distance_at};
pub use motion_check::{
    dense_clearance, ADVANCEMENT_RELATIVE, ADVANCEMENT_TOLERANCE, CLEARANCE_TOLERANCE, DENSE_POSES,
};
pub use obstacle::Obstacle;
pub use polygon::Polygon;
pub use scene::{PartShape, RobotPart, Scene};
