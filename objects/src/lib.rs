//! Articulated objects for the twin.
//!
//! A generator emits an [`ObjectModel`]: MJCF fragments (bodies, contact exclusions) plus the list of
//! movable parts with their joints and their "closed" and "open" values. Names inside the fragment
//! are prefixed with the object's name, so several objects can share a scene.

pub mod benchmark;
pub mod builder;
pub mod cabinet;
pub mod families;
pub mod model;
pub mod partnet_fixture;
pub mod urdf;
pub mod xml_depth;

pub use cabinet::CabinetParams;
pub use model::{JointType, ObjectModel, PartSpec, Pose, PoseError};
