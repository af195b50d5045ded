//! Observations: depth image → segmented world-frame point cloud → farthest point sampling → part
//! mask and ground-truth labels.
//!
//! Depth comes from `mj_multiRay` through every pixel centre (no GL context needed): the ray's geom
//! id gives the segmentation, so robot occlusion is exact. Geom groups 0–2 are visible to the
//! camera, as in MuJoCo's default rendering.

use std::time::Instant;

use mujoco_rs::mujoco_c::mjNGROUP;
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::camera::CameraRays;
use crate::config::DepthNoiseConfig;
use crate::error::Result;
use crate::labels::{ArticulationAxis, Labels, compute_labels};
use crate::twin::{Segment, Twin};

/// A depth image with per-pixel segmentation.
#[derive(Debug, Clone)]
pub struct DepthImage {
    /// Width [px].
    pub width: usize,
    /// Height [px].
    pub height: usize,
    /// Depth along the optical axis [m], row-major; 0 where there is no valid return.
    pub depth_m: Vec<f64>,
    /// Segment id per pixel (see [`Segment::id`]); 255 where there is no return.
    pub segment: Vec<u8>,
    /// Geom hit per pixel (None: no return).
    pub geom: Vec<Option<usize>>,
}

/// Wall-clock time spent in each stage [s].
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct ObservationTimings {
    /// Ray casting (the "render").
    pub raycast_s: f64,
    /// Noise, back-projection and filtering.
    pub backproject_s: f64,
    /// Farthest point sampling.
    pub sample_s: f64,
    /// Ground-truth labels.
    pub label_s: f64,
}

/// One observation of the scene.
#[derive(Debug, Clone)]
pub struct Observation {
    /// Simulated time of the observation [s].
    pub time_s: f64,
    /// The depth image.
    pub depth: DepthImage,
    /// Sampled points in the world frame [m].
    pub points: Vec<[f64; 3]>,
    /// Segment of each point.
    pub segments: Vec<Segment>,
    /// True on points of the target part.
    pub mask: Vec<bool>,
    /// Ground-truth labels of the points.
    pub labels: Labels,
    /// The target part's articulation (ground truth).
    pub axis: ArticulationAxis,
    /// Name of the target part.
    pub target_part: String,
    /// Points that passed the segment filter before sampling.
    pub candidates: usize,
    /// Camera position in the world [m].
    pub camera_position: [f64; 3],
    /// Stage timings.
    pub timings: ObservationTimings,
}

/// Farthest point sampling: `n` indices into `points`, starting at `start`. Returns all indices
/// when there are at most `n` points. O(n · len) time, no allocation besides the output and one
/// distance buffer.
pub fn farthest_point_sampling(points: &[[f64; 3]], n: usize, start: usize) -> Vec<usize> {
    let len = points.len();
    if len <= n {
        return (0..len).collect();
    }
    // Structure-of-arrays in f32: the inner loop vectorises; distances are only compared.
    let xs: Vec<f32> = points.iter().map(|p| p[0] as f32).collect();
    let ys: Vec<f32> = points.iter().map(|p| p[1] as f32).collect();
    let zs: Vec<f32> = points.iter().map(|p| p[2] as f32).collect();
    let mut dist = vec![f32::INFINITY; len];
    let mut chosen = Vec::with_capacity(n);
    let mut cur = start.min(len - 1);
    for _ in 0..n {
        chosen.push(cur);
        let (cx, cy, cz) = (xs[cur], ys[cur], zs[cur]);
        for i in 0..len {
            let d = (xs[i] - cx) * (xs[i] - cx)
                + (ys[i] - cy) * (ys[i] - cy)
                + (zs[i] - cz) * (zs[i] - cz);
            dist[i] = dist[i].min(d);
        }
        let mut best = 0usize;
        let mut best_d = f32::NEG_INFINITY;
        for (i, d) in dist.iter().enumerate() {
            if *d > best_d {
                best_d = *d;
                best = i;
            }
        }
        cur = best;
    }
    chosen
}

fn apply_noise(depth: &mut [f64], noise: &DepthNoiseConfig, rng: &mut ChaCha8Rng) {
    let std_normal = Normal::new(0.0, 1.0).expect("unit normal");
    for z in depth.iter_mut() {
        if *z <= 0.0 {
            continue;
        }
        if rng.random::<f64>() < noise.dropout_probability {
            *z = 0.0;
            continue;
        }
        let sigma = noise.sigma_base_m + noise.sigma_quadratic_per_m * *z * *z;
        *z = (*z + sigma * std_normal.sample(rng)).max(0.0);
    }
}

impl Twin {
    /// The target part's (or part `k`'s) articulation in the world frame, from the simulator's
    /// joint axis and anchor at the current state.
    pub fn articulation_axis(&self, k: usize) -> ArticulationAxis {
        let p = &self.parts()[k];
        let a = self.data().xaxis()[p.joint_id];
        let o = self.data().xanchor()[p.joint_id];
        ArticulationAxis {
            joint_type: p.joint_type,
            axis: a,
            origin: o,
            opening_sign: if p.open >= p.closed { 1.0 } else { -1.0 },
        }
    }

    /// Cast one ray per pixel and return depth and segmentation (no noise).
    pub fn render_depth(&mut self, rays: &CameraRays) -> DepthImage {
        let (pos, rot) = self.camera_pose();
        let dirs: Vec<[f64; 3]> = rays
            .dirs_cam
            .iter()
            .map(|d| {
                let w = rot * Vector3::new(d[0], d[1], d[2]);
                [w.x, w.y, w.z]
            })
            .collect();
        let mut groups = [0u8; mjNGROUP as usize];
        groups[..3].fill(1);
        let pnt = [pos.x, pos.y, pos.z];
        let (geoms, dists) =
            self.data_mut()
                .multi_ray(&pnt, &dirs, Some(&groups), true, None, rays.cutoff_m, None);
        let cfg = &self.config().camera;
        let (zmin, zmax) = (cfg.min_depth_m, cfg.max_depth_m);
        let mut depth_m = vec![0.0f64; dirs.len()];
        let mut segment = vec![255u8; dirs.len()];
        let mut geom = vec![None; dirs.len()];
        for i in 0..dirs.len() {
            if let Some(g) = geoms[i]
                && dists[i] >= 0.0
            {
                let z = rays.depth_of(i, dists[i]);
                if z >= zmin && z <= zmax {
                    depth_m[i] = z;
                    segment[i] = self.geom_segments()[g].id();
                    geom[i] = Some(g);
                }
            }
        }
        DepthImage {
            width: rays.width,
            height: rays.height,
            depth_m,
            segment,
            geom,
        }
    }

    /// Render, back-project, filter, sample and label one observation.
    pub fn observe(&mut self) -> Result<Observation> {
        let rays = CameraRays::new(&self.config().camera);
        self.observe_with(&rays)
    }

    /// [`Twin::observe`] with precomputed camera rays (reuse them across observations).
    pub fn observe_with(&mut self, rays: &CameraRays) -> Result<Observation> {
        self.forward()?;
        let t0 = Instant::now();
        let mut depth = self.render_depth(rays);
        let t1 = Instant::now();
        let cfg = self.config().observation.clone();
        let mut rng =
            ChaCha8Rng::seed_from_u64(cfg.seed ^ (self.data().time().to_bits().rotate_left(17)));
        if cfg.noise.enabled {
            apply_noise(&mut depth.depth_m, &cfg.noise, &mut rng);
            for i in 0..depth.depth_m.len() {
                if depth.depth_m[i] <= 0.0 {
                    depth.segment[i] = 255;
                    depth.geom[i] = None;
                }
            }
        }
        let (cam_pos, rot) = self.camera_pose();
        let mut points = Vec::new();
        let mut segments = Vec::new();
        for (i, g) in depth.geom.iter().enumerate() {
            let Some(g) = *g else { continue };
            let seg = self.geom_segments()[g];
            let keep = match seg {
                Segment::Robot => cfg.include_robot,
                Segment::Background => cfg.include_background,
                Segment::ObjectBase | Segment::Part(_) => true,
            };
            if !keep {
                continue;
            }
            let d = rays.dirs_cam[i];
            // Distance along the unit ray from the (possibly noisy) axial depth.
            let dist = depth.depth_m[i] / -d[2];
            let w = rot * Vector3::new(d[0], d[1], d[2]);
            let p = cam_pos + w * dist;
            points.push([p.x, p.y, p.z]);
            segments.push(seg);
        }
        let t2 = Instant::now();
        let candidates = points.len();
        let start = if candidates > 0 {
            rng.random_range(0..candidates)
        } else {
            0
        };
        let idx = farthest_point_sampling(&points, cfg.num_points, start);
        let points: Vec<[f64; 3]> = idx.iter().map(|&i| points[i]).collect();
        let segments: Vec<Segment> = idx.iter().map(|&i| segments[i]).collect();
        let t3 = Instant::now();
        let target = self.target_part();
        let mask: Vec<bool> = segments
            .iter()
            .map(|s| *s == Segment::Part(target))
            .collect();
        let axis = self.articulation_axis(target);
        let labels = compute_labels(&axis, &points, &mask)?;
        let t4 = Instant::now();
        Ok(Observation {
            time_s: self.data().time(),
            depth,
            points,
            segments,
            mask,
            labels,
            axis,
            target_part: self.parts()[target].name.clone(),
            candidates,
            camera_position: [cam_pos.x, cam_pos.y, cam_pos.z],
            timings: ObservationTimings {
                raycast_s: (t1 - t0).as_secs_f64(),
                backproject_s: (t2 - t1).as_secs_f64(),
                sample_s: (t3 - t2).as_secs_f64(),
                label_s: (t4 - t3).as_secs_f64(),
            },
        })
    }
}
