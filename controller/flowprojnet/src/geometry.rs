//! Neighbourhood structure of a cloud, computed in plain Rust outside the autodiff graph:
//! farthest-point-sampled centroids, ball queries and 3-nearest-neighbour interpolation weights.
//!
//! All indices here are local to one cloud; [`crate::input`] offsets them into the flattened
//! batch (`b · n + j`).

use flowbot_controller::sampling::farthest_point_sampling;

use crate::config::ModelConfig;

/// Neighbours used by feature propagation.
pub const INTERPOLATION_NEIGHBOURS: usize = 3;

/// Farthest point sampling of exactly `m` indices among the first `valid` points: the
/// controller's exact FPS starting at index 0, padded by cycling when fewer than `m` points exist.
pub fn sample_centroids(points: &[[f32; 3]], valid: usize, m: usize) -> Vec<usize> {
    let valid = valid.clamp(1, points.len().max(1));
    let pts: Vec<[f64; 3]> = points[..valid.min(points.len())]
        .iter()
        .map(|p| [p[0] as f64, p[1] as f64, p[2] as f64])
        .collect();
    let mut idx = farthest_point_sampling(&pts, m, 0);
    let found = idx.len().max(1);
    if idx.is_empty() {
        idx.push(0);
    }
    while idx.len() < m {
        idx.push(idx[idx.len() % found]);
    }
    idx
}

fn dist2(a: &[f32; 3], b: &[f32; 3]) -> f32 {
    let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
}

/// Coordinates split by axis, so that the distance loops below vectorise.
struct Columns {
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
}

impl Columns {
    fn new(points: &[[f32; 3]]) -> Self {
        Columns {
            x: points.iter().map(|p| p[0]).collect(),
            y: points.iter().map(|p| p[1]).collect(),
            z: points.iter().map(|p| p[2]).collect(),
        }
    }

    /// `out[i] = dist2(points[start + i], c)` for `i < out.len()`, with [`dist2`]'s arithmetic.
    #[inline(always)]
    fn dist2_into(&self, c: &[f32; 3], start: usize, out: &mut [f32]) {
        let end = start + out.len();
        let (x, y, z) = (
            &self.x[start..end],
            &self.y[start..end],
            &self.z[start..end],
        );
        for (((o, &px), &py), &pz) in out.iter_mut().zip(x).zip(y).zip(z) {
            let d = [px - c[0], py - c[1], pz - c[2]];
            *o = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        }
    }
}

/// Points whose distances are computed at once by the ball query.
const BALL_CHUNK: usize = 64;

/// Lanes of [`lane_minima`].
const LANES: usize = 8;

/// `out[l]` = the smallest of `ds[l], ds[l + LANES], …` (+∞ for an empty lane; NaN is skipped).
#[inline(always)]
fn lane_minima(ds: &[f32]) -> [f32; LANES] {
    let mut lanes = [f32::INFINITY; LANES];
    let mut chunks = ds.chunks_exact(LANES);
    for ch in &mut chunks {
        for (m, &d) in lanes.iter_mut().zip(ch) {
            *m = if d < *m { d } else { *m };
        }
    }
    for (m, &d) in lanes.iter_mut().zip(chunks.remainder()) {
        *m = if d < *m { d } else { *m };
    }
    lanes
}

/// Bit `i` set where `ds[i] ≤ bar` (at most 64 values; NaN never is), without branches so
/// that it vectorises.
#[inline(always)]
fn at_most_bits(ds: &[f32], bar: f32) -> u64 {
    ds.iter()
        .enumerate()
        .fold(0u64, |bits, (i, &d)| bits | (u64::from(d <= bar) << i))
}

/// The third smallest of `v` (+∞ when fewer than three are finite).
#[inline(always)]
fn third_smallest(v: &[f32; LANES]) -> f32 {
    let mut s = *v;
    s.sort_unstable_by(|a, b| a.total_cmp(b));
    s[INTERPOLATION_NEIGHBOURS - 1]
}

/// Ball query: for every centre, the first `k` of the first `valid` `points` (in index order)
/// within `radius_m`, padded to `k` by repeating the first one found (PointNet++ semantics). A
/// centre with no point in the ball gets its nearest point. Returns `centres.len() · k` indices.
pub fn ball_query(
    points: &[[f32; 3]],
    valid: usize,
    centres: &[[f32; 3]],
    radius_m: f32,
    k: usize,
) -> Vec<usize> {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2 (checked just above).
        return unsafe { ball_query_avx2(points, valid, centres, radius_m, k) };
    }
    ball_query_portable(points, valid, centres, radius_m, k)
}

/// [`ball_query_portable`] compiled for AVX2: the same operations on wider vectors, so the
/// same results bit for bit (no fused multiply-add: Rust does not contract `a * b + c`).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn ball_query_avx2(
    points: &[[f32; 3]],
    valid: usize,
    centres: &[[f32; 3]],
    radius_m: f32,
    k: usize,
) -> Vec<usize> {
    ball_query_portable(points, valid, centres, radius_m, k)
}

#[inline(always)]
fn ball_query_portable(
    points: &[[f32; 3]],
    valid: usize,
    centres: &[[f32; 3]],
    radius_m: f32,
    k: usize,
) -> Vec<usize> {
    let valid = valid.min(points.len());
    let cols = Columns::new(&points[..valid]);
    let r2 = radius_m * radius_m;
    let mut out = Vec::with_capacity(centres.len() * k);
    let mut d2 = [0f32; BALL_CHUNK];
    for c in centres {
        let start = out.len();
        let mut first = 0;
        'scan: while first < valid {
            let len = BALL_CHUNK.min(valid - first);
            cols.dist2_into(c, first, &mut d2[..len]);
            let mut within = at_most_bits(&d2[..len], r2);
            while within != 0 {
                let i = within.trailing_zeros() as usize;
                within &= within - 1;
                out.push(first + i);
                if out.len() - start == k {
                    break 'scan;
                }
            }
            first += len;
        }
        if out.len() == start {
            let nearest = (0..valid)
                .min_by(|&a, &b| dist2(&points[a], c).total_cmp(&dist2(&points[b], c)))
                .unwrap_or(0);
            out.push(nearest);
        }
        let first = out[start];
        while out.len() - start < k {
            out.push(first);
        }
    }
    out
}

/// Three nearest `sources` of every target with normalised inverse-distance weights
/// `w_i = (1/(d_i + ε)) / Σ_j 1/(d_j + ε)`. Fewer than three sources repeat the nearest.
/// Returns `(indices, weights)`, each `targets.len() · 3`.
pub fn three_nn(targets: &[[f32; 3]], sources: &[[f32; 3]]) -> (Vec<usize>, Vec<f32>) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2 (checked just above).
        return unsafe { three_nn_avx2(targets, sources) };
    }
    three_nn_portable(targets, sources)
}

/// [`three_nn_portable`] compiled for AVX2 (same results bit for bit, as [`ball_query_avx2`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn three_nn_avx2(targets: &[[f32; 3]], sources: &[[f32; 3]]) -> (Vec<usize>, Vec<f32>) {
    three_nn_portable(targets, sources)
}

#[inline(always)]
fn three_nn_portable(targets: &[[f32; 3]], sources: &[[f32; 3]]) -> (Vec<usize>, Vec<f32>) {
    const EPS_M: f32 = 1e-8;
    let cols = Columns::new(sources);
    let mut d2 = vec![0f32; sources.len()];
    let mut idx = Vec::with_capacity(targets.len() * INTERPOLATION_NEIGHBOURS);
    let mut w = Vec::with_capacity(targets.len() * INTERPOLATION_NEIGHBOURS);
    for t in targets {
        cols.dist2_into(t, 0, &mut d2);
        // (squared distance, index), kept sorted ascending; ties keep the lower index.
        // Any three sources bound the third-nearest distance from above; the lane minima below
        // are the nearest of eight disjoint subsets, so the third smallest of them is such a
        // bound, found in one vectorised pass. Only sources within it can be among the three
        // nearest, and taking those in index order by the rule of a full scan (a later source
        // replaces only a strictly farther one) gives a full scan's result bit for bit.
        let bar = third_smallest(&lane_minima(&d2));
        let mut best = [(f32::INFINITY, 0usize); INTERPOLATION_NEIGHBOURS];
        for (chunk, ds) in d2.chunks(LANES).enumerate() {
            let mut within = at_most_bits(ds, bar);
            while within != 0 {
                let lane = within.trailing_zeros() as usize;
                within &= within - 1;
                let d = ds[lane];
                if d < best[INTERPOLATION_NEIGHBOURS - 1].0 {
                    let mut pos = INTERPOLATION_NEIGHBOURS - 1;
                    while pos > 0 && d < best[pos - 1].0 {
                        best[pos] = best[pos - 1];
                        pos -= 1;
                    }
                    best[pos] = (d, chunk * LANES + lane);
                }
            }
        }
        for i in 1..INTERPOLATION_NEIGHBOURS {
            if !best[i].0.is_finite() {
                best[i] = best[0];
            }
        }
        let recip = best.map(|(d, _)| 1.0 / (d.sqrt() + EPS_M));
        let total: f32 = recip.iter().sum();
        for (i, (_, j)) in best.iter().enumerate() {
            idx.push(*j);
            w.push(recip[i] / total);
        }
    }
    (idx, w)
}

/// The neighbourhood structure of one cloud for [`crate::model::FlowProjNet`].
#[derive(Debug, Clone, PartialEq)]
pub struct CloudGeometry {
    /// Level-1 centroid positions (`m1`) [m].
    pub level1_xyz: Vec<[f32; 3]>,
    /// Level-1 ball members, indices into the input points (`m1 · k1`).
    pub sa1_group: Vec<usize>,
    /// Member position minus centroid position (`m1 · k1`) [m].
    pub sa1_rel_m: Vec<[f32; 3]>,
    /// Level-2 centroid positions (`m2`) [m].
    pub level2_xyz: Vec<[f32; 3]>,
    /// Level-2 ball members, indices into the level-1 centroids (`m2 · k2`).
    pub sa2_group: Vec<usize>,
    /// Member position minus centroid position (`m2 · k2`) [m].
    pub sa2_rel_m: Vec<[f32; 3]>,
    /// For every level-1 centroid, its 3 nearest level-2 centroids (`m1 · 3`).
    pub fp2_index: Vec<usize>,
    /// Interpolation weights matching `fp2_index`.
    pub fp2_weight: Vec<f32>,
    /// For every input point, its 3 nearest level-1 centroids (`n · 3`).
    pub fp1_index: Vec<usize>,
    /// Interpolation weights matching `fp1_index`.
    pub fp1_weight: Vec<f32>,
}

impl CloudGeometry {
    /// Build the structure for one cloud of `cfg.num_points` centred points of which the first
    /// `valid` are real (the rest repeat them).
    pub fn build(points: &[[f32; 3]], valid: usize, cfg: &ModelConfig) -> Self {
        let (m1, m2) = (cfg.level1_points(), cfg.level2_points());
        let (k1, k2) = (cfg.sa1.neighbours, cfg.sa2.neighbours);
        let c1 = sample_centroids(points, valid, m1);
        let level1_xyz: Vec<[f32; 3]> = c1.iter().map(|&i| points[i]).collect();
        let sa1_group = ball_query(points, valid, &level1_xyz, cfg.sa1.radius_m, k1);
        let sa1_rel_m = relative(points, &sa1_group, &level1_xyz, k1);
        let c2 = sample_centroids(&level1_xyz, m1, m2);
        let level2_xyz: Vec<[f32; 3]> = c2.iter().map(|&i| level1_xyz[i]).collect();
        let sa2_group = ball_query(&level1_xyz, m1, &level2_xyz, cfg.sa2.radius_m, k2);
        let sa2_rel_m = relative(&level1_xyz, &sa2_group, &level2_xyz, k2);
        let (fp2_index, fp2_weight) = three_nn(&level1_xyz, &level2_xyz);
        let (fp1_index, fp1_weight) = three_nn(points, &level1_xyz);
        CloudGeometry {
            level1_xyz,
            sa1_group,
            sa1_rel_m,
            level2_xyz,
            sa2_group,
            sa2_rel_m,
            fp2_index,
            fp2_weight,
            fp1_index,
            fp1_weight,
        }
    }
}

fn relative(points: &[[f32; 3]], group: &[usize], centres: &[[f32; 3]], k: usize) -> Vec<[f32; 3]> {
    group
        .iter()
        .enumerate()
        .map(|(g, &j)| {
            let c = &centres[g / k];
            let p = &points[j];
            [p[0] - c[0], p[1] - c[1], p[2] - c[2]]
        })
        .collect()
}
