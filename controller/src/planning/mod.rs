//! FlowBot++ planning: contact selection from the flow, K-step articulation trajectories with the
//! end-effector orientation carried along, and the grasp sequence around them.

pub mod clearance;
pub mod contact;
pub mod flow_step;
pub mod trajectory;

pub use clearance::{ArmModel, BodySphere, LinkSphere, SAWYER_ARM, SAWYER_GRIPPER, clear_prefix};
pub use contact::{
    ContactConfig, ContactError, FINGERTIP_BEYOND_SITE_M, GraspCandidate, GraspFeature, as_push,
    select_contact, select_contact_with_hint,
};
pub use flow_step::guided_step_direction;
pub use trajectory::{Waypoint, prismatic_trajectory, revolute_trajectory, rodrigues};
