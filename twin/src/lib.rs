//! FlowBot++ digital twin on MuJoCo.
//!
//! * [`scene`] assembles the floor, lights, the Sawyer, one articulated object and a depth camera
//!   into one MJCF text;
//! * [`twin::Twin`] compiles it, runs the physics at a fixed step with firmware-style joint drives,
//!   turns every MuJoCo warning into an error (never a silent reset), and implements the
//!   controller's [`flowbot_controller::Plant`] interface;
//! * [`observation`] casts depth rays (GL-free, `mj_multiRay`), back-projects them to a segmented
//!   world-frame point cloud and downsamples it by farthest point sampling;
//! * [`labels`] computes ground-truth Articulation Flow and Articulation Projection per point;
//! * [`dataset`] generates FlowProjNet training data from benchmark instances.

pub mod camera;
pub mod config;
pub mod dataset;
pub mod drive;
pub mod episode;
pub mod error;
pub mod labels;
pub mod observation;
pub mod output;
pub mod perception;
pub mod scene;
mod start_checks;
pub mod twin;
pub mod variation;
mod xml;

pub use config::SceneConfig;
pub use error::{Result, TwinError};
pub use observation::Observation;
pub use twin::{FaultInjection, Segment, Twin};
