//! Batched forward pass without gradients, read back into per-point arrays.

use burn::tensor::Device;

use crate::config::ModelConfig;
use crate::input::{CloudInput, InputError, NetInput};
use crate::model::{CLASS_OUTPUTS, FlowProjNet, POINT_OUTPUTS};

/// Outputs for one cloud.
#[derive(Debug, Clone, PartialEq)]
pub struct CloudPrediction {
    /// Articulation Flow per network point.
    pub flow: Vec<[f32; 3]>,
    /// Articulation Projection per network point [m].
    pub projection: Vec<[f32; 3]>,
    /// Type logits (revolute, prismatic).
    pub logits: [f32; 2],
}

impl CloudPrediction {
    /// One cloud's prediction from its per-point output rows (`n · 6`: flow xyz, projection
    /// xyz) and its type logits.
    pub fn from_outputs(point: &[f32], logits: [f32; 2]) -> Self {
        CloudPrediction {
            flow: point
                .chunks_exact(POINT_OUTPUTS)
                .map(|r| [r[0], r[1], r[2]])
                .collect(),
            projection: point
                .chunks_exact(POINT_OUTPUTS)
                .map(|r| [r[3], r[4], r[5]])
                .collect(),
            logits,
        }
    }

    /// True when the prismatic logit is larger.
    pub fn is_prismatic(&self) -> bool {
        self.logits[1] > self.logits[0]
    }
}

/// Why inference failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InferenceError {
    /// Bad input.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The output could not be read back.
    #[error("inference: reading {tensor} back failed: {reason}")]
    Readback {
        /// Which output.
        tensor: &'static str,
        /// Backend message.
        reason: String,
    },
}

/// A forward pass over a batch of clouds: burn's ([`BurnForward`], the one training runs) or the
/// plain one the robot runs ([`crate::plain::PlainFlowProjNet`]).
pub trait BatchForward: Sync {
    /// The network configuration.
    fn config(&self) -> &ModelConfig;
    /// One prediction per cloud, in order.
    fn predict_batch(&self, clouds: &[CloudInput]) -> Result<Vec<CloudPrediction>, InferenceError>;
}

/// burn's forward pass of a network on `device` as a [`BatchForward`].
#[derive(Debug, Clone, Copy)]
pub struct BurnForward<'a> {
    /// The network (on a device without autodiff, or `model.valid()`).
    pub model: &'a FlowProjNet,
    /// Its configuration.
    pub cfg: &'a ModelConfig,
    /// The device it is on.
    pub device: &'a Device,
}

impl BatchForward for BurnForward<'_> {
    fn config(&self) -> &ModelConfig {
        self.cfg
    }

    fn predict_batch(&self, clouds: &[CloudInput]) -> Result<Vec<CloudPrediction>, InferenceError> {
        predict_batch(self.model, self.cfg, clouds, self.device)
    }
}

/// Run `model` (on a device without autodiff, or `model.valid()`) over `clouds`.
pub fn predict_batch(
    model: &FlowProjNet,
    cfg: &ModelConfig,
    clouds: &[CloudInput],
    device: &Device,
) -> Result<Vec<CloudPrediction>, InferenceError> {
    let input = NetInput::build(clouds, cfg, device)?;
    let out = model.forward(&input);
    let point =
        out.point
            .into_data()
            .try_to_vec::<f32>()
            .map_err(|e| InferenceError::Readback {
                tensor: "point",
                reason: format!("{e:?}"),
            })?;
    let logits =
        out.logits
            .into_data()
            .try_to_vec::<f32>()
            .map_err(|e| InferenceError::Readback {
                tensor: "logits",
                reason: format!("{e:?}"),
            })?;
    let n = cfg.num_points;
    Ok((0..clouds.len())
        .map(|b| {
            CloudPrediction::from_outputs(
                &point[b * n * POINT_OUTPUTS..(b + 1) * n * POINT_OUTPUTS],
                [logits[b * CLASS_OUTPUTS], logits[b * CLASS_OUTPUTS + 1]],
            )
        })
        .collect())
}
