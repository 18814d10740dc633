//! Kinematics and dynamics: free functions over `(&Model, &mut Data)`.
//!
//! Everything is computed in the base ("world") frame with spatial vectors
//! taken at the world origin (Featherstone's formulation in fixed
//! coordinates): a joint's motion subspace is `S = [z; o × z]` (revolute) or
//! `[0; z]` (prismatic), where `z` is the joint axis and `o` a point on it;
//! velocities, accelerations and forces then add up along the chain with no
//! frame transforms between bodies. One forward-kinematics pass gives every
//! `S`, and RNEA, CRBA, Jacobians and the centre of mass all reuse it.
//!
//! Functions that take `q` run forward kinematics themselves; functions
//! documented as "after [`forward_kinematics`]" use the poses already in
//! [`Data`]. None of them allocates.

mod com;
mod crba;
mod data;
mod derivatives;
mod jacobian;
mod kinematics;
mod lanes;
mod rnea;
mod spatial;

pub use com::{center_of_mass, com_jacobian};
pub use crba::mass_matrix;
pub use data::Data;
pub use derivatives::{rnea_partials, RneaTangent};
pub(crate) use jacobian::point_jacobian_column;
pub use jacobian::{frame_jacobian, point_jacobian, point_position};
#[cfg(test)]
pub(crate) use kinematics::forward_kinematics_through_with_trig;
pub use kinematics::{forward_kinematics, frame_pose};
pub(crate) use kinematics::{
    forward_kinematics_kept_trig, forward_kinematics_kept_trig_unturned,
    forward_kinematics_resumed_with_trig, joint_origins_at_zero, last_joint_turns_in_place,
    KeptTrig,
};
pub use rnea::{gravity_torque, rnea, rnea_along_cubic, rnea_with_gravity};
pub(crate) use rnea::{rnea_split, rnea_split_x2, rnea_torques, rnea_torques_x2};
pub use spatial::Motion;
