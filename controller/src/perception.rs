//! The perception interface: a point cloud with the part mask in, per-point Articulation Flow and
//! Articulation Projection plus the articulation type out.

use crate::articulation::ArticulationType;

/// What perception sees.
#[derive(Debug, Clone, Copy)]
pub struct PerceptionInput<'a> {
    /// Points in the world frame [m].
    pub points: &'a [[f64; 3]],
    /// Mask of the part to move.
    pub mask: &'a [bool],
    /// Camera position (orients normals toward the sensor) [m].
    pub camera_position: [f64; 3],
}

/// What perception predicts.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Prediction {
    /// Articulation Flow per point.
    pub flow: Vec<[f64; 3]>,
    /// Articulation Projection per point [m].
    pub projection: Vec<[f64; 3]>,
    /// Articulation type of the masked part.
    pub kind: Option<ArticulationType>,
}

/// Why perception produced nothing usable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PerceptionError {
    /// No observation arrived (sensor dropout).
    #[error("perception: no observation")]
    NoObservation,
    /// The model output is NaN or infinite.
    #[error("perception: output {field}[{index}] is not finite")]
    NotFinite {
        /// Output array.
        field: &'static str,
        /// Point index.
        index: usize,
    },
    /// The model could not run (bad input, missing weights, …).
    #[error("perception: {0}")]
    Failed(String),
}

/// A perception module.
pub trait Perception {
    /// Predict flow, projection and type for the cloud.
    fn predict(&mut self, input: &PerceptionInput<'_>) -> Result<Prediction, PerceptionError>;
    /// Name for logs and tables.
    fn name(&self) -> &str;
}

impl Prediction {
    /// First non-finite output, as a typed error.
    pub fn check_finite(&self) -> Result<(), PerceptionError> {
        for (field, v) in [("flow", &self.flow), ("projection", &self.projection)] {
            if let Some(i) = v.iter().position(|p| p.iter().any(|x| !x.is_finite())) {
                return Err(PerceptionError::NotFinite { field, index: i });
            }
        }
        Ok(())
    }
}
