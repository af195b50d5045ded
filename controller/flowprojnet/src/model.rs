//! FlowProjNet: a segmentation PointNet++ (two set-abstraction levels, a global one, feature
//! propagation back to every point) with a per-point head (Articulation Flow 3 + Articulation
//! Projection 3 [m]) and an articulation-type head on the global feature.
//!
//! No normalisation layers; ReLU MLPs with He-uniform initialisation and zero biases. The first
//! layer of every set abstraction and feature propagation is split into a part applied to the
//! source features before the gather (or interpolation) and a part applied to the relative
//! position (or skip features) after it: both are linear, so the result equals the layer on the
//! concatenation while the wide product runs on the smaller point set.

use burn::module::{Initializer, Module};
use burn::nn::Linear;
use burn::tensor::activation::relu;
use burn::tensor::{Device, Int, Tensor};

use crate::config::{ConfigError, ModelConfig};
use crate::input::NetInput;

/// Per-point outputs: flow (3) then projection (3).
pub const POINT_OUTPUTS: usize = 6;
/// Articulation-type logits: revolute, prismatic.
pub const CLASS_OUTPUTS: usize = 2;
/// Channels of the skip features at the input points (centred xyz, mask).
const SKIP0_CHANNELS: usize = 4;

fn dense(
    d_in: usize,
    d_out: usize,
    fan_in: usize,
    bias: bool,
    gain: f64,
    device: &Device,
) -> Linear {
    let weight = Initializer::KaimingUniform {
        gain,
        fan_out_only: false,
    }
    .init_with([d_in, d_out], Some(fan_in), Some(d_out), device);
    let bias =
        bias.then(|| Initializer::Zeros.init_with([d_out], Some(fan_in), Some(d_out), device));
    Linear { weight, bias }
}

const RELU_GAIN: f64 = std::f64::consts::SQRT_2;
/// Gain of the output layers: small, so training starts near zero outputs.
const OUTPUT_GAIN: f64 = 0.1;

fn mlp(d_in: usize, widths: &[usize], device: &Device) -> Vec<Linear> {
    let mut d = d_in;
    widths
        .iter()
        .map(|&w| {
            let l = dense(d, w, d, true, RELU_GAIN, device);
            d = w;
            l
        })
        .collect()
}

fn relu_chain(mut x: Tensor<2>, layers: &[Linear]) -> Tensor<2> {
    for l in layers {
        x = relu(l.forward(x));
    }
    x
}

/// One set abstraction: split first layer, then the rest of the MLP, max over the ball.
#[derive(Module, Debug)]
pub struct SetAbstraction {
    /// First layer, relative-position part (with the bias).
    pub rel: Linear,
    /// First layer, source-feature part.
    pub feat: Linear,
    /// Remaining layers.
    pub mlp: Vec<Linear>,
}

impl SetAbstraction {
    fn new(c_in: usize, widths: &[usize], device: &Device) -> Self {
        let fan_in = 3 + c_in;
        SetAbstraction {
            rel: dense(3, widths[0], fan_in, true, RELU_GAIN, device),
            feat: dense(c_in, widths[0], fan_in, false, RELU_GAIN, device),
            mlp: mlp(widths[0], &widths[1..], device),
        }
    }

    /// Grouped: `src [S, C]`, `group [R · k]` into S, `rel [R · k, 3]` → `[R, C_out]`.
    pub fn forward_grouped(
        &self,
        src: Tensor<2>,
        group: Tensor<1, Int>,
        rel: Tensor<2>,
        rows: usize,
        k: usize,
    ) -> Tensor<2> {
        let h = self.feat.forward(src).select(0, group) + self.rel.forward(rel);
        let x = relu_chain(relu(h), &self.mlp);
        let c = x.dims()[1];
        x.reshape([rows, k, c]).max_dim(1).reshape([rows, c])
    }

    /// Over all points of each cloud: `src [B · m, C]`, `xyz [B · m, 3]` → `[B, C_out]`.
    pub fn forward_all(&self, src: Tensor<2>, xyz: Tensor<2>, batch: usize, m: usize) -> Tensor<2> {
        let h = self.feat.forward(src) + self.rel.forward(xyz);
        let x = relu_chain(relu(h), &self.mlp);
        let c = x.dims()[1];
        x.reshape([batch, m, c]).max_dim(1).reshape([batch, c])
    }
}

/// One feature propagation: coarse features interpolated to the fine points, plus skip features.
#[derive(Module, Debug)]
pub struct FeaturePropagation {
    /// First layer, coarse-feature part (with the bias), applied before interpolation.
    pub coarse: Linear,
    /// First layer, skip-feature part.
    pub skip: Linear,
    /// Remaining layers.
    pub mlp: Vec<Linear>,
}

impl FeaturePropagation {
    fn new(c_coarse: usize, c_skip: usize, widths: &[usize], device: &Device) -> Self {
        let fan_in = c_coarse + c_skip;
        FeaturePropagation {
            coarse: dense(c_coarse, widths[0], fan_in, true, RELU_GAIN, device),
            skip: dense(c_skip, widths[0], fan_in, false, RELU_GAIN, device),
            mlp: mlp(widths[0], &widths[1..], device),
        }
    }

    /// `coarse [S, Cc]`, `skip [R, Cs]`, `index [R · k]` into S, `weight [R · k, 1]` (None: k = 1,
    /// plain copy) → `[R, C_out]`.
    pub fn forward(
        &self,
        coarse: Tensor<2>,
        skip: Tensor<2>,
        index: Tensor<1, Int>,
        weight: Option<Tensor<2>>,
    ) -> Tensor<2> {
        let a = self.coarse.forward(coarse).select(0, index);
        let rows = skip.dims()[0];
        let a = match weight {
            Some(w) => {
                let [rk, h] = a.dims();
                (a * w)
                    .reshape([rows, rk / rows, h])
                    .sum_dim(1)
                    .reshape([rows, h])
            }
            None => a,
        };
        relu_chain(relu(a + self.skip.forward(skip)), &self.mlp)
    }
}

/// Network outputs.
#[derive(Debug, Clone)]
pub struct NetOutput {
    /// Per point `[B · n, 6]`: flow xyz, projection xyz [m].
    pub point: Tensor<2>,
    /// Articulation-type logits `[B, 2]` (revolute, prismatic).
    pub logits: Tensor<2>,
}

/// FlowProjNet.
#[derive(Module, Debug)]
pub struct FlowProjNet {
    /// Set abstraction from the input points (features: mask).
    pub sa1: SetAbstraction,
    /// Set abstraction from the level-1 centroids.
    pub sa2: SetAbstraction,
    /// Global set abstraction over the level-2 centroids (centred absolute xyz).
    pub global: SetAbstraction,
    /// Propagation global → level 2.
    pub fp3: FeaturePropagation,
    /// Propagation level 2 → level 1.
    pub fp2: FeaturePropagation,
    /// Propagation level 1 → input points (skip: centred xyz, mask).
    pub fp1: FeaturePropagation,
    /// Per-point head (ReLU between layers, linear output).
    pub head: Vec<Linear>,
    /// Articulation-type head on the global feature.
    pub class_head: Vec<Linear>,
}

fn head(d_in: usize, hidden: &[usize], d_out: usize, device: &Device) -> Vec<Linear> {
    let mut layers = mlp(d_in, hidden, device);
    let d = hidden.last().copied().unwrap_or(d_in);
    layers.push(dense(d, d_out, d, true, OUTPUT_GAIN, device));
    layers
}

fn apply_head(mut x: Tensor<2>, layers: &[Linear]) -> Tensor<2> {
    let last = layers.len().saturating_sub(1);
    for (i, l) in layers.iter().enumerate() {
        x = l.forward(x);
        if i < last {
            x = relu(x);
        }
    }
    x
}

fn last(w: &[usize]) -> usize {
    w.last().copied().unwrap_or(0)
}

impl FlowProjNet {
    /// A freshly initialised network (seed the device first for reproducible weights).
    pub fn new(cfg: &ModelConfig, device: &Device) -> Result<Self, ConfigError> {
        cfg.validate()?;
        let c1 = last(&cfg.sa1.widths);
        let c2 = last(&cfg.sa2.widths);
        let c3 = last(&cfg.global_widths);
        let f3 = last(&cfg.fp3_widths);
        let f2 = last(&cfg.fp2_widths);
        let f1 = last(&cfg.fp1_widths);
        Ok(FlowProjNet {
            sa1: SetAbstraction::new(1, &cfg.sa1.widths, device),
            sa2: SetAbstraction::new(c1, &cfg.sa2.widths, device),
            global: SetAbstraction::new(c2, &cfg.global_widths, device),
            fp3: FeaturePropagation::new(c3, c2, &cfg.fp3_widths, device),
            fp2: FeaturePropagation::new(f3, c1, &cfg.fp2_widths, device),
            fp1: FeaturePropagation::new(f2, SKIP0_CHANNELS, &cfg.fp1_widths, device),
            head: head(f1, &cfg.head_widths, POINT_OUTPUTS, device),
            class_head: head(c3, &cfg.class_widths, CLASS_OUTPUTS, device),
        })
    }

    /// Forward pass.
    pub fn forward(&self, x: &NetInput) -> NetOutput {
        let (b, d) = (x.batch, x.dims);
        let f1 = self.sa1.forward_grouped(
            x.mask.clone(),
            x.sa1_group.clone(),
            x.sa1_rel.clone(),
            b * d.m1,
            d.k1,
        );
        let f2 = self.sa2.forward_grouped(
            f1.clone(),
            x.sa2_group.clone(),
            x.sa2_rel.clone(),
            b * d.m2,
            d.k2,
        );
        let g = self
            .global
            .forward_all(f2.clone(), x.level2_xyz.clone(), b, d.m2);
        let l2 = self.fp3.forward(g.clone(), f2, x.fp3_index.clone(), None);
        let l1 = self
            .fp2
            .forward(l2, f1, x.fp2_index.clone(), Some(x.fp2_weight.clone()));
        let l0 = self.fp1.forward(
            l1,
            x.skip0.clone(),
            x.fp1_index.clone(),
            Some(x.fp1_weight.clone()),
        );
        NetOutput {
            point: apply_head(l0, &self.head),
            logits: apply_head(g, &self.class_head),
        }
    }
}
