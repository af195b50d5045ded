//! [`Perception`] backed by FlowProjNet, run by the plain forward pass ([`crate::plain`]).
//!
//! The controller's cloud may have any size: more points than the network takes are reduced with
//! farthest point sampling and every input point takes the outputs of its nearest sampled point;
//! fewer are padded by repetition.

use std::path::Path;

use burn::tensor::Device;
use flowbot_controller::articulation::ArticulationType;
use flowbot_controller::perception::{Perception, PerceptionError, PerceptionInput, Prediction};
use flowbot_controller::sampling::farthest_point_sampling;
use rayon::prelude::*;

use crate::config::ModelConfig;
use crate::inference::{CloudPrediction, InferenceError};
use crate::input::CloudInput;
use crate::model::FlowProjNet;
use crate::model_ensemble::{EnsembleError, MAX_MEMBERS, mean_prediction};
use crate::plain::PlainFlowProjNet;
use crate::view_ensemble::{ViewRollError, predict_view_ensemble, validate_rolls};
use crate::weights::{self, WeightsError};

/// FlowProjNet perception.
pub struct FlowProjNetPerception {
    net: PlainFlowProjNet,
    pool: Option<rayon::ThreadPool>,
    name: String,
    view_rolls_rad: Vec<f32>,
    /// Further networks whose predictions are averaged with the first one's
    /// ([`crate::model_ensemble`]).
    members: Vec<PlainFlowProjNet>,
}

impl std::fmt::Debug for FlowProjNetPerception {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FlowProjNetPerception")
            .field("cfg", self.net.config())
            .field(
                "threads",
                &self.pool.as_ref().map(|p| p.current_num_threads()),
            )
            .field("view_rolls_rad", &self.view_rolls_rad)
            .field("ensemble_size", &self.ensemble_size())
            .finish()
    }
}

impl FlowProjNetPerception {
    /// Wrap a network (on a device without autodiff): its weights are copied for the plain
    /// forward pass.
    pub fn new(model: &FlowProjNet, cfg: &ModelConfig) -> Result<Self, InferenceError> {
        Ok(FlowProjNetPerception {
            net: PlainFlowProjNet::from_model(model, cfg)?,
            pool: None,
            name: "flowprojnet".to_string(),
            view_rolls_rad: vec![0.0],
            members: Vec::new(),
        })
    }

    /// Average every prediction with `other`'s network (and its own members): a model ensemble
    /// ([`crate::model_ensemble`]). The member must take clouds of the same size. Each member
    /// costs one more forward pass per observation; the view rolls apply to every member.
    pub fn with_member(mut self, other: FlowProjNetPerception) -> Result<Self, EnsembleError> {
        let index = self.ensemble_size();
        let (expected, got) = (self.cfg().num_points, other.cfg().num_points);
        if got != expected {
            return Err(EnsembleError::NumPoints {
                index,
                expected,
                got,
            });
        }
        let total = index + other.ensemble_size();
        if total > MAX_MEMBERS {
            return Err(EnsembleError::TooMany(total));
        }
        self.members.push(other.net);
        self.members.extend(other.members);
        Ok(self)
    }

    /// Networks whose predictions are averaged (1: a single network).
    pub fn ensemble_size(&self) -> usize {
        1 + self.members.len()
    }

    /// Average every prediction over copies of the cloud rolled about the camera's line of sight
    /// by these angles [rad] ([`crate::view_ensemble`]); `[0.0]`, the default, is one plain
    /// prediction. Each angle costs one more cloud in the forward pass.
    pub fn with_view_rolls(mut self, rolls_rad: &[f32]) -> Result<Self, ViewRollError> {
        validate_rolls(rolls_rad)?;
        self.view_rolls_rad = rolls_rad.to_vec();
        Ok(self)
    }

    /// The roll angles of the view ensemble [rad].
    pub fn view_rolls_rad(&self) -> &[f32] {
        &self.view_rolls_rad
    }

    /// Load weights written by [`weights::save`].
    pub fn load(file: &Path) -> Result<Self, WeightsError> {
        let device = Device::flex();
        let (model, cfg) = weights::load(file, &device)?;
        Self::new(&model, &cfg).map_err(|e| WeightsError::Plain {
            file: file.to_path_buf(),
            reason: e.to_string(),
        })
    }

    /// Run every prediction in a private pool of `threads` threads (1: single-threaded, as on
    /// board); without it the global rayon pool is used.
    pub fn with_threads(mut self, threads: usize) -> Result<Self, PerceptionError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.max(1))
            .build()
            .map_err(|e| PerceptionError::Failed(format!("thread pool: {e}")))?;
        self.pool = Some(pool);
        Ok(self)
    }

    /// The network configuration.
    pub fn config(&self) -> &ModelConfig {
        self.net.config()
    }

    fn cfg(&self) -> &ModelConfig {
        self.net.config()
    }

    /// Load the weights that ship with the project ([`crate::weights::EMBEDDED`]).
    pub fn embedded() -> Result<Self, WeightsError> {
        let device = Device::flex();
        let (model, cfg) = weights::load_embedded(&device)?;
        Self::new(&model, &cfg).map_err(|e| WeightsError::Plain {
            file: weights::EMBEDDED_NAME.into(),
            reason: e.to_string(),
        })
    }

    /// Predict through a shared reference (the network is read-only), e.g. from several
    /// evaluation threads at once; [`Perception::predict`] calls this.
    pub fn predict_shared(
        &self,
        input: &PerceptionInput<'_>,
    ) -> Result<Prediction, PerceptionError> {
        match &self.pool {
            Some(pool) => pool.install(|| self.run(input)),
            None => self.run(input),
        }
    }

    fn run(&self, input: &PerceptionInput<'_>) -> Result<Prediction, PerceptionError> {
        let pts = input.points;
        if pts.is_empty() {
            return Err(PerceptionError::NoObservation);
        }
        if input.mask.len() != pts.len() {
            return Err(PerceptionError::Failed(format!(
                "mask has {} entries, points have {}",
                input.mask.len(),
                pts.len()
            )));
        }
        if let Some(i) = pts.iter().position(|p| p.iter().any(|x| !x.is_finite())) {
            return Err(PerceptionError::Failed(format!(
                "input point {i} is not finite"
            )));
        }
        let n = self.cfg().num_points;
        let len = pts.len();
        let sampled: Vec<usize> = if len > n {
            farthest_point_sampling(pts, n, 0)
        } else {
            (0..n).map(|j| j % len).collect()
        };
        let cloud = CloudInput {
            points: sampled
                .iter()
                .map(|&i| [pts[i][0] as f32, pts[i][1] as f32, pts[i][2] as f32])
                .collect(),
            mask: sampled.iter().map(|&i| input.mask[i]).collect(),
            num_valid: len.min(n),
        };
        let camera = input.camera_position.map(|v| v as f32);
        let predict = |net: &PlainFlowProjNet| {
            predict_view_ensemble(net, &cloud, camera, &self.view_rolls_rad)
                .map_err(|e| PerceptionError::Failed(e.to_string()))
        };
        let mut pred: CloudPrediction = predict(&self.net)?;
        if !self.members.is_empty() {
            let mut all = vec![pred];
            for net in &self.members {
                all.push(predict(net)?);
            }
            pred = mean_prediction(&all).ok_or_else(|| {
                PerceptionError::Failed(
                    "ensemble members predicted clouds of different sizes".into(),
                )
            })?;
        }
        let source: Vec<usize> = if len > n {
            nearest_sampled(pts, &sampled)
        } else {
            (0..len).collect()
        };
        let to64 = |v: &[f32; 3]| [v[0] as f64, v[1] as f64, v[2] as f64];
        let prediction = Prediction {
            flow: source.iter().map(|&j| to64(&pred.flow[j])).collect(),
            projection: source.iter().map(|&j| to64(&pred.projection[j])).collect(),
            kind: Some(if pred.is_prismatic() {
                ArticulationType::Prismatic
            } else {
                ArticulationType::Revolute
            }),
        };
        prediction.check_finite()?;
        Ok(prediction)
    }
}

/// For every point, the position in `sampled` of its nearest sampled point (a sampled point maps
/// to itself).
fn nearest_sampled(points: &[[f64; 3]], sampled: &[usize]) -> Vec<usize> {
    let s: Vec<[f64; 3]> = sampled.iter().map(|&i| points[i]).collect();
    points
        .par_iter()
        .map(|p| {
            let mut best = (f64::INFINITY, 0);
            for (j, q) in s.iter().enumerate() {
                let d = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2);
                if d < best.0 {
                    best = (d, j);
                }
            }
            best.1
        })
        .collect()
}

impl Perception for FlowProjNetPerception {
    fn predict(&mut self, input: &PerceptionInput<'_>) -> Result<Prediction, PerceptionError> {
        self.predict_shared(input)
    }

    fn name(&self) -> &str {
        &self.name
    }
}

/// One network shared by many users (evaluation threads): each holds a clone of the `Arc`.
#[derive(Debug, Clone)]
pub struct SharedFlowProjNet(pub std::sync::Arc<FlowProjNetPerception>);

impl Perception for SharedFlowProjNet {
    fn predict(&mut self, input: &PerceptionInput<'_>) -> Result<Prediction, PerceptionError> {
        self.0.predict_shared(input)
    }

    fn name(&self) -> &str {
        &self.0.name
    }
}
