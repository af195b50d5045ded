//! Network input for a batch: centred clouds, the mask channel and the neighbourhood structure as
//! flat Int index tensors (`b · n + j` into the flattened `[B · n, C]` features) and constant
//! Float weights.

use burn::tensor::{Device, Int, Tensor, TensorData};
use rayon::prelude::*;

use crate::config::{InputCentre, ModelConfig};
use crate::geometry::{CloudGeometry, INTERPOLATION_NEIGHBOURS};

/// One cloud as the network takes it: exactly `num_points` world-frame points, the first
/// `num_valid` real.
#[derive(Debug, Clone, PartialEq)]
pub struct CloudInput {
    /// Points [m].
    pub points: Vec<[f32; 3]>,
    /// Part mask per point.
    pub mask: Vec<bool>,
    /// Real points (the rest repeat them).
    pub num_valid: usize,
}

/// Why a batch cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InputError {
    /// The batch is empty.
    #[error("input: empty batch")]
    Empty,
    /// A cloud has the wrong number of points or mask entries.
    #[error("input: cloud {cloud} has {got} {field}, the network takes {expected}")]
    Size {
        /// Cloud in the batch.
        cloud: usize,
        /// `points` or `mask`.
        field: &'static str,
        /// Its length.
        got: usize,
        /// Expected length.
        expected: usize,
    },
    /// A point coordinate is NaN or infinite.
    #[error("input: cloud {cloud} point {index} is not finite")]
    NotFinite {
        /// Cloud in the batch.
        cloud: usize,
        /// Point index.
        index: usize,
    },
}

/// Per-cloud sizes of the levels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InputDims {
    /// Points per cloud.
    pub n: usize,
    /// Level-1 centroids per cloud.
    pub m1: usize,
    /// Level-2 centroids per cloud.
    pub m2: usize,
    /// Level-1 ball size.
    pub k1: usize,
    /// Level-2 ball size.
    pub k2: usize,
}

/// Tensors for one forward pass of [`crate::model::FlowProjNet`].
#[derive(Debug, Clone)]
pub struct NetInput {
    /// Clouds in the batch.
    pub batch: usize,
    /// Level sizes.
    pub dims: InputDims,
    /// Mask channel per point, `[B · n, 1]`.
    pub mask: Tensor<2>,
    /// Centred xyz and mask per point, `[B · n, 4]` (the skip features of the last propagation).
    pub skip0: Tensor<2>,
    /// Level-1 ball members into `B · n`, `[B · m1 · k1]`.
    pub sa1_group: Tensor<1, Int>,
    /// Member minus centroid, `[B · m1 · k1, 3]` [m].
    pub sa1_rel: Tensor<2>,
    /// Level-2 ball members into `B · m1`, `[B · m2 · k2]`.
    pub sa2_group: Tensor<1, Int>,
    /// Member minus centroid, `[B · m2 · k2, 3]` [m].
    pub sa2_rel: Tensor<2>,
    /// Centred level-2 centroid positions, `[B · m2, 3]` [m].
    pub level2_xyz: Tensor<2>,
    /// Cloud of every level-2 centroid (broadcast of the global feature), `[B · m2]`.
    pub fp3_index: Tensor<1, Int>,
    /// 3 nearest level-2 centroids of every level-1 centroid into `B · m2`, `[B · m1 · 3]`.
    pub fp2_index: Tensor<1, Int>,
    /// Matching weights, `[B · m1 · 3, 1]`.
    pub fp2_weight: Tensor<2>,
    /// 3 nearest level-1 centroids of every point into `B · m1`, `[B · n · 3]`.
    pub fp1_index: Tensor<1, Int>,
    /// Matching weights, `[B · n · 3, 1]`.
    pub fp1_weight: Tensor<2>,
    /// Centre of each cloud (`ModelConfig::centre`), subtracted from its xyz [m].
    pub centres_m: Vec<[f32; 3]>,
}

/// Check one cloud against the configuration.
pub fn check_cloud(cloud: usize, c: &CloudInput, cfg: &ModelConfig) -> Result<(), InputError> {
    for (field, got) in [("points", c.points.len()), ("mask", c.mask.len())] {
        if got != cfg.num_points {
            return Err(InputError::Size {
                cloud,
                field,
                got,
                expected: cfg.num_points,
            });
        }
    }
    if let Some(index) = c
        .points
        .iter()
        .position(|p| p.iter().any(|x| !x.is_finite()))
    {
        return Err(InputError::NotFinite { cloud, index });
    }
    Ok(())
}

/// Mean of the valid points, or of the valid part points with [`InputCentre::Part`] when there
/// are any.
fn centre_of(c: &CloudInput, centre: InputCentre) -> [f32; 3] {
    let valid = c.num_valid.clamp(1, c.points.len());
    let mean = |only_part: bool| {
        let mut s = [0f64; 3];
        let mut count = 0usize;
        for (p, &m) in c.points[..valid].iter().zip(&c.mask[..valid]) {
            if only_part && !m {
                continue;
            }
            for k in 0..3 {
                s[k] += p[k] as f64;
            }
            count += 1;
        }
        (count > 0).then(|| {
            [
                (s[0] / count as f64) as f32,
                (s[1] / count as f64) as f32,
                (s[2] / count as f64) as f32,
            ]
        })
    };
    let part = match centre {
        InputCentre::Cloud => None,
        InputCentre::Part => mean(true),
    };
    part.or_else(|| mean(false)).unwrap_or([0.0; 3])
}

/// One cloud centred as `cfg.centre` says, with its neighbourhood structure: (centre [m],
/// centred points [m], geometry).
pub(crate) fn prepare(
    c: &CloudInput,
    cfg: &ModelConfig,
) -> ([f32; 3], Vec<[f32; 3]>, CloudGeometry) {
    let centre = centre_of(c, cfg.centre);
    let pts: Vec<[f32; 3]> = c
        .points
        .iter()
        .map(|p| [p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]])
        .collect();
    let valid = c.num_valid.clamp(1, pts.len());
    let g = CloudGeometry::build(&pts, valid, cfg);
    (centre, pts, g)
}

fn index_tensor(v: Vec<i64>, device: &Device) -> Tensor<1, Int> {
    let n = v.len();
    Tensor::from_data(TensorData::new(v, [n]), device)
}

fn float_tensor(v: Vec<f32>, cols: usize, device: &Device) -> Tensor<2> {
    let rows = v.len() / cols;
    Tensor::from_data(TensorData::new(v, [rows, cols]), device)
}

fn flat3(v: &[[f32; 3]]) -> impl Iterator<Item = f32> + '_ {
    v.iter().flat_map(|p| p.iter().copied())
}

impl NetInput {
    /// Centre every cloud, build its neighbourhood structure (rayon over the batch) and pack the
    /// batch into tensors on `device`.
    pub fn build(
        clouds: &[CloudInput],
        cfg: &ModelConfig,
        device: &Device,
    ) -> Result<Self, InputError> {
        if clouds.is_empty() {
            return Err(InputError::Empty);
        }
        for (i, c) in clouds.iter().enumerate() {
            check_cloud(i, c, cfg)?;
        }
        let prepared: Vec<([f32; 3], Vec<[f32; 3]>, CloudGeometry)> =
            clouds.par_iter().map(|c| prepare(c, cfg)).collect();
        let b = clouds.len();
        let (n, m1, m2) = (cfg.num_points, cfg.level1_points(), cfg.level2_points());
        let mut mask = Vec::with_capacity(b * n);
        let mut skip0 = Vec::with_capacity(b * n * 4);
        let mut sa1_group = Vec::new();
        let mut sa1_rel = Vec::new();
        let mut sa2_group = Vec::new();
        let mut sa2_rel = Vec::new();
        let mut level2 = Vec::new();
        let mut fp3 = Vec::with_capacity(b * m2);
        let mut fp2_i = Vec::new();
        let mut fp2_w = Vec::new();
        let mut fp1_i = Vec::new();
        let mut fp1_w = Vec::new();
        let mut centres = Vec::with_capacity(b);
        for (ci, (c, (centre, pts, g))) in clouds.iter().zip(prepared).enumerate() {
            for (p, &m) in pts.iter().zip(&c.mask) {
                let mv = if m { 1.0 } else { 0.0 };
                mask.push(mv);
                skip0.extend_from_slice(&[p[0], p[1], p[2], mv]);
            }
            let (o0, o1, o2) = ((ci * n) as i64, (ci * m1) as i64, (ci * m2) as i64);
            sa1_group.extend(g.sa1_group.iter().map(|&j| o0 + j as i64));
            sa1_rel.extend(flat3(&g.sa1_rel_m));
            sa2_group.extend(g.sa2_group.iter().map(|&j| o1 + j as i64));
            sa2_rel.extend(flat3(&g.sa2_rel_m));
            level2.extend(flat3(&g.level2_xyz));
            fp3.extend(std::iter::repeat_n(ci as i64, m2));
            fp2_i.extend(g.fp2_index.iter().map(|&j| o2 + j as i64));
            fp2_w.extend_from_slice(&g.fp2_weight);
            fp1_i.extend(g.fp1_index.iter().map(|&j| o1 + j as i64));
            fp1_w.extend_from_slice(&g.fp1_weight);
            centres.push(centre);
        }
        debug_assert_eq!(fp1_w.len(), b * n * INTERPOLATION_NEIGHBOURS);
        Ok(NetInput {
            batch: b,
            dims: InputDims {
                n,
                m1,
                m2,
                k1: cfg.sa1.neighbours,
                k2: cfg.sa2.neighbours,
            },
            mask: float_tensor(mask, 1, device),
            skip0: float_tensor(skip0, 4, device),
            sa1_group: index_tensor(sa1_group, device),
            sa1_rel: float_tensor(sa1_rel, 3, device),
            sa2_group: index_tensor(sa2_group, device),
            sa2_rel: float_tensor(sa2_rel, 3, device),
            level2_xyz: float_tensor(level2, 3, device),
            fp3_index: index_tensor(fp3, device),
            fp2_index: index_tensor(fp2_i, device),
            fp2_weight: float_tensor(fp2_w, 1, device),
            fp1_index: index_tensor(fp1_i, device),
            fp1_weight: float_tensor(fp1_w, 1, device),
            centres_m: centres,
        })
    }
}
