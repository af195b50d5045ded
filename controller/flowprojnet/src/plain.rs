//! The gradient-free forward pass of [`FlowProjNet`] in plain Rust, the one the robot runs.
//!
//! The weights are copied out of a burn network once ([`PlainFlowProjNet::from_model`]). Every
//! cloud is then run through the same layers as [`FlowProjNet::forward`], with the matrix products
//! in the `gemm` crate (single-threaded: rayon runs the clouds of a batch in parallel instead)
//! and the gathers, the max over each ball and the interpolation fused into loops over small row
//! blocks that stay in cache. burn's backend builds a tensor for every intermediate value, which
//! for this small network costs more than the products themselves.
//!
//! The result equals burn's forward pass up to the order of floating-point sums (tested against
//! it: `tests/plain.rs`); it is deterministic and the same on every run.

use burn::module::Param;
use burn::nn::Linear;
use burn::tensor::Tensor;
use rayon::prelude::*;

use crate::config::ModelConfig;
use crate::geometry::INTERPOLATION_NEIGHBOURS;
use crate::inference::{BatchForward, CloudPrediction, InferenceError};
use crate::input::{CloudInput, check_cloud, prepare};
use crate::model::{CLASS_OUTPUTS, FeaturePropagation, FlowProjNet, POINT_OUTPUTS, SetAbstraction};

/// Rows of a set abstraction's grouped MLP computed at a time (whole balls only).
const BLOCK_ROWS: usize = 256;

/// One dense layer `y = x W + b`, `W` row-major `[d_in, d_out]`.
#[derive(Debug, Clone, PartialEq)]
struct Dense {
    w: Vec<f32>,
    b: Option<Vec<f32>>,
    d_in: usize,
    d_out: usize,
}

fn read_param<const D: usize>(
    p: &Param<Tensor<D>>,
    tensor: &str,
) -> Result<(Vec<f32>, Vec<usize>), InferenceError> {
    let t = p.val();
    let shape = t.dims().to_vec();
    let v = t
        .into_data()
        .convert::<f32>()
        .try_to_vec::<f32>()
        .map_err(|e| InferenceError::Readback {
            tensor: "weights",
            reason: format!("{tensor}: {e:?}"),
        })?;
    Ok((v, shape))
}

impl Dense {
    fn from_linear(l: &Linear, name: &str) -> Result<Self, InferenceError> {
        let (w, shape) = read_param(&l.weight, name)?;
        let (d_in, d_out) = (shape[0], shape[1]);
        let b = match &l.bias {
            Some(b) => Some(read_param(b, name)?.0),
            None => None,
        };
        Ok(Dense { w, b, d_in, d_out })
    }

    /// `y[rows, d_out] (+)= x[rows, d_in] W (+ b)`: with `accumulate` the product is added to
    /// `y`, otherwise `y` is overwritten. The bias is added in both cases when there is one.
    #[inline(always)]
    fn apply(&self, x: &[f32], rows: usize, y: &mut [f32], accumulate: bool) {
        let (k, n) = (self.d_in, self.d_out);
        debug_assert!(x.len() >= rows * k && y.len() >= rows * n);
        let y = &mut y[..rows * n];
        if !accumulate {
            match &self.b {
                Some(b) => y.chunks_exact_mut(n).for_each(|r| r.copy_from_slice(b)),
                None => y.fill(0.0),
            }
        } else if let Some(b) = &self.b {
            y.chunks_exact_mut(n)
                .for_each(|r| r.iter_mut().zip(b).for_each(|(v, bi)| *v += bi));
        }
        if k <= 4 {
            // Too thin for a blocked product.
            for (xr, yr) in x[..rows * k].chunks_exact(k).zip(y.chunks_exact_mut(n)) {
                for (j, &xv) in xr.iter().enumerate() {
                    let wr = &self.w[j * n..(j + 1) * n];
                    yr.iter_mut().zip(wr).for_each(|(v, w)| *v += xv * w);
                }
            }
            return;
        }
        // SAFETY: the three matrices are row-major with the shapes checked above; `y` does not
        // alias `x` or the weights (distinct borrows).
        unsafe {
            gemm::gemm(
                rows,
                n,
                k,
                y.as_mut_ptr(),
                1,
                n as isize,
                true,
                x.as_ptr(),
                1,
                k as isize,
                self.w.as_ptr(),
                1,
                n as isize,
                1.0f32,
                1.0f32,
                false,
                false,
                false,
                gemm::Parallelism::None,
            );
        }
    }
}

#[inline(always)]
fn relu_in_place(v: &mut [f32]) {
    v.iter_mut().for_each(|x| *x = x.max(0.0));
}

/// `layers` with ReLU after each, from `x` (`rows · d_in`); returns the last output.
#[inline(always)]
fn relu_chain(layers: &[Dense], x: Vec<f32>, rows: usize, scratch: &mut Vec<f32>) -> Vec<f32> {
    let mut cur = x;
    for l in layers {
        scratch.resize(rows * l.d_out, 0.0);
        l.apply(&cur, rows, scratch, false);
        relu_in_place(scratch);
        std::mem::swap(&mut cur, scratch);
    }
    cur
}

/// A head: ReLU between layers, none after the last.
#[inline(always)]
fn head_chain(layers: &[Dense], x: Vec<f32>, rows: usize) -> Vec<f32> {
    let mut cur = x;
    let last = layers.len().saturating_sub(1);
    for (i, l) in layers.iter().enumerate() {
        let mut y = vec![0.0; rows * l.d_out];
        l.apply(&cur, rows, &mut y, false);
        if i < last {
            relu_in_place(&mut y);
        }
        cur = y;
    }
    cur
}

fn out_width(first: &Dense, rest: &[Dense]) -> usize {
    rest.last().map_or(first.d_out, |l| l.d_out)
}

#[derive(Debug, Clone, PartialEq)]
struct PlainSa {
    rel: Dense,
    feat: Dense,
    mlp: Vec<Dense>,
}

impl PlainSa {
    fn from_module(m: &SetAbstraction, name: &str) -> Result<Self, InferenceError> {
        Ok(PlainSa {
            rel: Dense::from_linear(&m.rel, name)?,
            feat: Dense::from_linear(&m.feat, name)?,
            mlp: m
                .mlp
                .iter()
                .map(|l| Dense::from_linear(l, name))
                .collect::<Result<_, _>>()?,
        })
    }

    fn width(&self) -> usize {
        out_width(&self.rel, &self.mlp)
    }

    /// `src [S, C]`, `group [R · k]` into S, `rel [R · k]` → `[R, C_out]` (max over each ball).
    #[inline(always)]
    fn forward_grouped(
        &self,
        src: &[f32],
        s: usize,
        group: &[usize],
        rel: &[[f32; 3]],
        k: usize,
    ) -> Vec<f32> {
        let c0 = self.feat.d_out;
        let mut a = vec![0.0; s * c0];
        self.feat.apply(src, s, &mut a, false);
        let rows_total = group.len();
        let r = rows_total / k;
        let c_out = self.width();
        let mut out = vec![0.0; r * c_out];
        let balls_per_block = (BLOCK_ROWS / k).max(1);
        let mut h = Vec::new();
        let mut scratch = Vec::new();
        let mut rel_flat = Vec::new();
        for first in (0..r).step_by(balls_per_block) {
            let balls = balls_per_block.min(r - first);
            let rows = balls * k;
            let span = first * k..first * k + rows;
            rel_flat.clear();
            rel_flat.extend(rel[span.clone()].iter().flatten());
            h.resize(rows * c0, 0.0);
            self.rel.apply(&rel_flat, rows, &mut h, false);
            for (hr, &g) in h.chunks_exact_mut(c0).zip(&group[span]) {
                hr.iter_mut()
                    .zip(&a[g * c0..(g + 1) * c0])
                    .for_each(|(v, av)| *v = (*v + av).max(0.0));
            }
            let x = relu_chain(&self.mlp, std::mem::take(&mut h), rows, &mut scratch);
            for (ball, xs) in x.chunks_exact(k * c_out).enumerate() {
                let o = &mut out[(first + ball) * c_out..(first + ball + 1) * c_out];
                o.copy_from_slice(&xs[..c_out]);
                for xr in xs.chunks_exact(c_out).skip(1) {
                    o.iter_mut().zip(xr).for_each(|(v, xv)| *v = v.max(*xv));
                }
            }
            h = x;
        }
        out
    }

    /// Over all `m` rows of one cloud: `src [m, C]`, `xyz [m]` → `[C_out]`.
    #[inline(always)]
    fn forward_all(&self, src: &[f32], xyz: &[[f32; 3]]) -> Vec<f32> {
        let m = xyz.len();
        let c0 = self.feat.d_out;
        let xyz_flat: Vec<f32> = xyz.iter().flatten().copied().collect();
        let mut h = vec![0.0; m * c0];
        self.rel.apply(&xyz_flat, m, &mut h, false);
        let mut a = vec![0.0; m * c0];
        self.feat.apply(src, m, &mut a, false);
        h.iter_mut()
            .zip(&a)
            .for_each(|(v, av)| *v = (av + *v).max(0.0));
        let mut scratch = Vec::new();
        let x = relu_chain(&self.mlp, h, m, &mut scratch);
        let c_out = self.width();
        let mut out = x[..c_out].to_vec();
        for xr in x.chunks_exact(c_out).skip(1) {
            out.iter_mut().zip(xr).for_each(|(v, xv)| *v = v.max(*xv));
        }
        out
    }
}

#[derive(Debug, Clone, PartialEq)]
struct PlainFp {
    coarse: Dense,
    skip: Dense,
    mlp: Vec<Dense>,
}

impl PlainFp {
    fn from_module(m: &FeaturePropagation, name: &str) -> Result<Self, InferenceError> {
        Ok(PlainFp {
            coarse: Dense::from_linear(&m.coarse, name)?,
            skip: Dense::from_linear(&m.skip, name)?,
            mlp: m
                .mlp
                .iter()
                .map(|l| Dense::from_linear(l, name))
                .collect::<Result<_, _>>()?,
        })
    }

    /// `coarse [S, Cc]`, `skip [R, Cs]`; `interp`: per row its 3 sources into S and their
    /// weights, or `None` when every row copies coarse row 0 (the global feature) → `[R, C_out]`.
    #[inline(always)]
    fn forward(
        &self,
        coarse: &[f32],
        s: usize,
        skip: &[f32],
        r: usize,
        interp: Option<(&[usize], &[f32])>,
    ) -> Vec<f32> {
        let c0 = self.coarse.d_out;
        let mut a = vec![0.0; s * c0];
        self.coarse.apply(coarse, s, &mut a, false);
        let mut h = vec![0.0; r * c0];
        match interp {
            Some((index, weight)) => {
                const K: usize = INTERPOLATION_NEIGHBOURS;
                for (row, hr) in h.chunks_exact_mut(c0).enumerate() {
                    let (idx, w) = (
                        &index[row * K..(row + 1) * K],
                        &weight[row * K..(row + 1) * K],
                    );
                    let (a0, a1, a2) = (
                        &a[idx[0] * c0..(idx[0] + 1) * c0],
                        &a[idx[1] * c0..(idx[1] + 1) * c0],
                        &a[idx[2] * c0..(idx[2] + 1) * c0],
                    );
                    for c in 0..c0 {
                        hr[c] = a0[c] * w[0] + a1[c] * w[1] + a2[c] * w[2];
                    }
                }
            }
            None => h
                .chunks_exact_mut(c0)
                .for_each(|hr| hr.copy_from_slice(&a[..c0])),
        }
        self.skip.apply(skip, r, &mut h, true);
        relu_in_place(&mut h);
        let mut scratch = Vec::new();
        relu_chain(&self.mlp, h, r, &mut scratch)
    }
}

/// FlowProjNet's weights for the plain forward pass.
#[derive(Debug, Clone, PartialEq)]
pub struct PlainFlowProjNet {
    cfg: ModelConfig,
    sa1: PlainSa,
    sa2: PlainSa,
    global: PlainSa,
    fp3: PlainFp,
    fp2: PlainFp,
    fp1: PlainFp,
    head: Vec<Dense>,
    class_head: Vec<Dense>,
}

impl PlainFlowProjNet {
    /// Copy the weights of `model` (built from `cfg`).
    pub fn from_model(model: &FlowProjNet, cfg: &ModelConfig) -> Result<Self, InferenceError> {
        let dense_all = |v: &[Linear], name: &str| -> Result<Vec<Dense>, InferenceError> {
            v.iter().map(|l| Dense::from_linear(l, name)).collect()
        };
        Ok(PlainFlowProjNet {
            cfg: cfg.clone(),
            sa1: PlainSa::from_module(&model.sa1, "sa1")?,
            sa2: PlainSa::from_module(&model.sa2, "sa2")?,
            global: PlainSa::from_module(&model.global, "global")?,
            fp3: PlainFp::from_module(&model.fp3, "fp3")?,
            fp2: PlainFp::from_module(&model.fp2, "fp2")?,
            fp1: PlainFp::from_module(&model.fp1, "fp1")?,
            head: dense_all(&model.head, "head")?,
            class_head: dense_all(&model.class_head, "class_head")?,
        })
    }

    /// The network configuration.
    pub fn config(&self) -> &ModelConfig {
        &self.cfg
    }

    /// Predict every cloud (rayon over the batch, each cloud on one thread). The clouds are
    /// checked as [`crate::input::NetInput::build`] checks them.
    pub fn predict_batch(
        &self,
        clouds: &[CloudInput],
    ) -> Result<Vec<CloudPrediction>, InferenceError> {
        if clouds.is_empty() {
            return Err(crate::input::InputError::Empty.into());
        }
        for (i, c) in clouds.iter().enumerate() {
            check_cloud(i, c, &self.cfg)?;
        }
        Ok(clouds.par_iter().map(|c| self.predict_cloud(c)).collect())
    }

    fn predict_cloud(&self, c: &CloudInput) -> CloudPrediction {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked just above).
            return unsafe { self.predict_cloud_avx2(c) };
        }
        self.predict_cloud_portable(c)
    }

    /// [`Self::predict_cloud_portable`] compiled for AVX2: the loops around the products (bias,
    /// ReLU, gathers, maxima, interpolation) on wider vectors, the same operations in the same
    /// order, so the same results bit for bit (Rust does not contract `a * b + c`; the products
    /// choose their kernel at run time either way).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn predict_cloud_avx2(&self, c: &CloudInput) -> CloudPrediction {
        self.predict_cloud_portable(c)
    }

    #[inline(always)]
    fn predict_cloud_portable(&self, c: &CloudInput) -> CloudPrediction {
        let cfg = &self.cfg;
        let n = cfg.num_points;
        let (_, pts, g) = prepare(c, cfg);
        let (m1, m2) = (cfg.level1_points(), cfg.level2_points());
        let mask: Vec<f32> = c.mask.iter().map(|&m| if m { 1.0 } else { 0.0 }).collect();
        let mut skip0 = Vec::with_capacity(n * 4);
        for (p, &m) in pts.iter().zip(&mask) {
            skip0.extend_from_slice(&[p[0], p[1], p[2], m]);
        }
        let f1 = self
            .sa1
            .forward_grouped(&mask, n, &g.sa1_group, &g.sa1_rel_m, cfg.sa1.neighbours);
        let f2 = self
            .sa2
            .forward_grouped(&f1, m1, &g.sa2_group, &g.sa2_rel_m, cfg.sa2.neighbours);
        let glob = self.global.forward_all(&f2, &g.level2_xyz);
        let l2 = self.fp3.forward(&glob, 1, &f2, m2, None);
        let l1 = self
            .fp2
            .forward(&l2, m2, &f1, m1, Some((&g.fp2_index, &g.fp2_weight)));
        let l0 = self
            .fp1
            .forward(&l1, m1, &skip0, n, Some((&g.fp1_index, &g.fp1_weight)));
        let point = head_chain(&self.head, l0, n);
        let logits = head_chain(&self.class_head, glob, 1);
        debug_assert_eq!(point.len(), n * POINT_OUTPUTS);
        debug_assert_eq!(logits.len(), CLASS_OUTPUTS);
        CloudPrediction::from_outputs(&point, [logits[0], logits[1]])
    }
}

impl BatchForward for PlainFlowProjNet {
    fn config(&self) -> &ModelConfig {
        &self.cfg
    }

    fn predict_batch(&self, clouds: &[CloudInput]) -> Result<Vec<CloudPrediction>, InferenceError> {
        PlainFlowProjNet::predict_batch(self, clouds)
    }
}
