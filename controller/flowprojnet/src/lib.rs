//! FlowProjNet: a PointNet++ over xyz plus the part-mask channel that predicts per point the
//! Articulation Flow f_p and the Articulation Projection r_p, with a classification head for the
//! articulation type (revolute or prismatic).

pub mod augment;
pub mod cloud;
pub mod config;
pub mod dataset;
pub mod geometry;
pub mod inference;
pub mod input;
pub mod loss;
pub mod metrics;
pub mod model;
pub mod model_ensemble;
pub mod perception;
pub mod plain;
pub mod synthetic;
#[cfg(feature = "train")]
pub mod trainer;
pub mod view_ensemble;
pub mod weights;

/// The tensor library, re-exported so that users build against the same version.
pub use burn;
pub use cloud::LabelledCloud;
pub use config::ModelConfig;
pub use model::FlowProjNet;
pub use perception::{FlowProjNetPerception, SharedFlowProjNet};
