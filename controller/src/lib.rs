//! FlowBot++ controller.
//!
//! This crate has no MuJoCo dependency. It reads the robot description (MJCF text) to build the
//! kinematic chain and limits, and talks to a plant — the MuJoCo twin, or real hardware — through the
//! small [`plant::Plant`] interface.

pub mod articulation;
pub mod error;
pub mod flow_twist;
pub mod ik;
pub mod kinematics;
pub mod mjcf;
pub mod motion;
pub mod perception;
pub mod planning;
pub mod plant;
pub mod robot;
pub mod runtime;
pub mod sampling;

pub use error::DescriptionError;
pub use kinematics::{JointKind, KinematicChain};
pub use plant::{CommandMode, JointCommand, JointState, Plant, PlantStatus};
pub use robot::{JointLimits, RobotDescription};
