//! The training objective (eq. 10 of the paper plus the classifier):
//!
//! `L = L_flow + w_r · L_proj + λ · L_class`, where, per cloud, `L_flow` is the mean over the
//! masked real points of ‖f̂ − f‖² plus `β` times the mean over the unmasked real points of the
//! same, and likewise `L_proj` with r [m²]; both are then averaged over the clouds. Normalising
//! per cloud keeps small parts from being drowned by large ones, and the small off-part term (β)
//! still pulls the off-part outputs to the zero labels. Padding points (index ≥ `num_valid`,
//! repeats of real points) carry no weight. `L_class` is the cross-entropy of the type logits.

use burn::tensor::activation::log_softmax;
use burn::tensor::{Device, Tensor, TensorData};
use serde::{Deserialize, Serialize};

use crate::cloud::{LabelledCloud, PRISMATIC};
use crate::model::{CLASS_OUTPUTS, NetOutput, POINT_OUTPUTS};

/// How the per-point squared errors are weighted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PointWeighting {
    /// Per cloud: mean over the part + β · mean over the rest (the module docs; default).
    #[default]
    PartNormalised,
    /// Every real point of the batch equally (plain MSE over all points, β unused).
    Uniform,
}

/// Loss weights.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LossConfig {
    /// Per-point weighting.
    #[serde(default)]
    pub weighting: PointWeighting,
    /// `w_r`: weight of the projection term relative to the flow term [1/m²].
    pub projection_weight: f32,
    /// `β`: weight of the off-part points relative to the masked points.
    pub off_part_weight: f32,
    /// `λ`: weight of the classifier cross-entropy.
    pub class_weight: f32,
}

impl Default for LossConfig {
    fn default() -> Self {
        LossConfig {
            weighting: PointWeighting::PartNormalised,
            projection_weight: 1.0,
            off_part_weight: 0.1,
            class_weight: 0.1,
        }
    }
}

/// `E‖f‖² / E‖r‖²` over the masked real points: the projection weight that gives both terms the
/// same magnitude at the zero prediction. 1 when there is no projection label.
pub fn balanced_projection_weight(clouds: &[LabelledCloud]) -> f32 {
    let (mut f2, mut r2) = (0f64, 0f64);
    for c in clouds {
        for i in c.masked_indices() {
            f2 += c.flow[i].iter().map(|x| (*x as f64).powi(2)).sum::<f64>();
            r2 += c.projection[i]
                .iter()
                .map(|x| (*x as f64).powi(2))
                .sum::<f64>();
        }
    }
    if r2 > 0.0 && f2 > 0.0 {
        (f2 / r2) as f32
    } else {
        1.0
    }
}

/// Label tensors of a batch.
#[derive(Debug, Clone)]
pub struct Targets {
    /// Clouds.
    pub batch: usize,
    /// `[B · n, 6]`: flow, projection [m].
    pub point: Tensor<2>,
    /// `[B · n, 1]`: per-point weight (see the module docs; sums to 1 + β over a cloud, / B).
    pub point_weight: Tensor<2>,
    /// `[B, 2]` one-hot type.
    pub class_onehot: Tensor<2>,
}

impl Targets {
    /// Pack the labels of `clouds` (all of the network's size) on `device`.
    pub fn build(clouds: &[&LabelledCloud], cfg: &LossConfig, device: &Device) -> Self {
        let b = clouds.len();
        let mut point = Vec::new();
        let mut weight = Vec::new();
        let mut onehot = Vec::with_capacity(b * CLASS_OUTPUTS);
        for c in clouds {
            let n = c.input.points.len();
            let valid = c.input.num_valid.min(n);
            let on = (0..valid).filter(|&i| c.input.mask[i]).count();
            let off = valid - on;
            let (w_on, w_off) = match cfg.weighting {
                PointWeighting::PartNormalised => (
                    if on > 0 { 1.0 / (on * b) as f32 } else { 0.0 },
                    if off > 0 {
                        cfg.off_part_weight / (off * b) as f32
                    } else {
                        0.0
                    },
                ),
                PointWeighting::Uniform => {
                    let w = 1.0 / (valid.max(1) * b) as f32;
                    (w, w)
                }
            };
            for i in 0..n {
                point.extend_from_slice(&c.flow[i]);
                point.extend_from_slice(&c.projection[i]);
                weight.push(if i >= valid {
                    0.0
                } else if c.input.mask[i] {
                    w_on
                } else {
                    w_off
                });
            }
            let prismatic = c.joint_type == PRISMATIC;
            onehot.extend_from_slice(&[
                if prismatic { 0.0 } else { 1.0 },
                if prismatic { 1.0 } else { 0.0 },
            ]);
        }
        let rows = weight.len();
        Targets {
            batch: b,
            point: Tensor::from_data(TensorData::new(point, [rows, POINT_OUTPUTS]), device),
            point_weight: Tensor::from_data(TensorData::new(weight, [rows, 1]), device),
            class_onehot: Tensor::from_data(TensorData::new(onehot, [b, CLASS_OUTPUTS]), device),
        }
    }
}

/// Loss terms as tensors (scalars of shape `[1]`).
#[derive(Debug, Clone)]
pub struct LossTensors {
    /// Total objective.
    pub total: Tensor<1>,
    /// Weighted flow MSE term.
    pub flow: Tensor<1>,
    /// Projection MSE term (before `w_r`) [m²].
    pub projection: Tensor<1>,
    /// Cross-entropy.
    pub class: Tensor<1>,
}

/// Loss terms read back.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct LossValues {
    /// Total objective.
    pub total: f32,
    /// Flow term.
    pub flow: f32,
    /// Projection term (before `w_r`) [m²].
    pub projection: f32,
    /// Cross-entropy.
    pub class: f32,
}

fn scalar(t: &Tensor<1>) -> f32 {
    t.to_data()
        .try_to_vec::<f32>()
        .ok()
        .and_then(|v| v.first().copied())
        .unwrap_or(f32::NAN)
}

impl LossTensors {
    /// Read the terms back.
    pub fn values(&self) -> LossValues {
        LossValues {
            total: scalar(&self.total),
            flow: scalar(&self.flow),
            projection: scalar(&self.projection),
            class: scalar(&self.class),
        }
    }
}

/// The objective of the module docs.
pub fn loss(out: &NetOutput, t: &Targets, cfg: &LossConfig) -> LossTensors {
    let d2 = (out.point.clone() - t.point.clone()).square() * t.point_weight.clone();
    let flow = d2.clone().narrow(1, 0, 3).sum();
    let projection = d2.narrow(1, 3, 3).sum();
    let logp = log_softmax(out.logits.clone(), 1);
    let class = (logp * t.class_onehot.clone())
        .sum()
        .mul_scalar(-1.0 / t.batch as f32);
    let total = flow.clone()
        + projection.clone().mul_scalar(cfg.projection_weight)
        + class.clone().mul_scalar(cfg.class_weight);
    LossTensors {
        total,
        flow,
        projection,
        class,
    }
}
