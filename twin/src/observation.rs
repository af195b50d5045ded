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

pub use flowbot_controller::sampling::farthest_point_sampling;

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

    /// Pixel rectangle `(u0, u1, v0, v1)` (inclusive) that contains the image of every object
    /// geom's bounding box, or `None` when a box corner is behind the camera or a geom has no
    /// finite bound (then the whole image is needed).
    pub fn object_pixel_bounds(&self) -> Option<(usize, usize, usize, usize)> {
        let (pos, rot) = self.camera_pose();
        let c = &self.config().camera;
        let aabb = self.model().geom_aabb();
        let rbound = self.model().geom_rbound();
        let (mut u0, mut u1, mut v0, mut v1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        let mut any = false;
        for (g, seg) in self.geom_segments().iter().enumerate() {
            if !matches!(seg, Segment::ObjectBase | Segment::Part(_)) {
                continue;
            }
            // Planes have rbound 0 (unbounded).
            if !(rbound[g] > 0.0 && rbound[g].is_finite()) {
                return None;
            }
            let b = aabb[g];
            let gp = self.data().geom_xpos()[g];
            let gm = self.data().geom_xmat()[g];
            let gr = nalgebra::Matrix3::new(
                gm[0], gm[1], gm[2], gm[3], gm[4], gm[5], gm[6], gm[7], gm[8],
            );
            // A convex box projects inside the hull of its projected corners.
            for k in 0..8 {
                let sgn = |bit: usize| if k & bit != 0 { 1.0 } else { -1.0 };
                let local = Vector3::new(
                    b[0] + sgn(1) * b[3],
                    b[1] + sgn(2) * b[4],
                    b[2] + sgn(4) * b[5],
                );
                let w = Vector3::new(gp[0], gp[1], gp[2]) + gr * local;
                let pc = rot.transpose() * (w - pos);
                // The camera looks along −z: depth is −z.
                let z = -pc.z;
                if z <= 1e-3 {
                    return None;
                }
                let u = c.cx_px + c.fx_px * pc.x / z;
                let v = c.cy_px - c.fy_px * pc.y / z;
                u0 = u0.min(u);
                u1 = u1.max(u);
                v0 = v0.min(v);
                v1 = v1.max(v);
            }
            any = true;
        }
        if !any {
            return None;
        }
        let (w, h) = (c.width_px as f64, c.height_px as f64);
        // One pixel of margin; clamp to the image.
        let clamp = |x: f64, n: f64| x.clamp(0.0, n - 1.0) as usize;
        Some((
            clamp((u0 - 1.0).floor(), w),
            clamp((u1 + 1.0).ceil(), w),
            clamp((v0 - 1.0).floor(), h),
            clamp((v1 + 1.0).ceil(), h),
        ))
    }

    /// Cast one ray per pixel and return depth and segmentation (no noise). With
    /// `observation.crop_to_object` (and neither robot nor background points requested), only the
    /// pixels inside [`Twin::object_pixel_bounds`] are cast: no other pixel can see the object, and
    /// the robot still occludes it there. Pixels outside read as "no return".
    pub fn render_depth(&mut self, rays: &CameraRays) -> DepthImage {
        let (pos, rot) = self.camera_pose();
        let o = &self.config().observation;
        let crop = if o.crop_to_object && !o.include_robot && !o.include_background {
            self.object_pixel_bounds()
        } else {
            None
        };
        let (u0, u1, v0, v1) = crop.unwrap_or((0, rays.width - 1, 0, rays.height - 1));
        let mut pixels = Vec::with_capacity((u1 + 1 - u0) * (v1 + 1 - v0));
        for v in v0..=v1 {
            pixels.extend((u0..=u1).map(|u| v * rays.width + u));
        }
        let dirs: Vec<[f64; 3]> = pixels
            .iter()
            .map(|&i| {
                let d = rays.dirs_cam[i];
                let w = rot * Vector3::new(d[0], d[1], d[2]);
                [w.x, w.y, w.z]
            })
            .collect();
        let mut groups = [0u8; mjNGROUP as usize];
        groups[..3].fill(1);
        let pnt = [pos.x, pos.y, pos.z];
        let threads = match self.config().observation.raycast_threads {
            0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
            n => n,
        }
        .clamp(1, dirs.len().max(1));
        let cutoff = rays.cutoff_m;
        let chunk = dirs.len().div_ceil(threads).max(1);
        let mut geoms: Vec<Option<usize>> = Vec::with_capacity(dirs.len());
        let mut dists: Vec<f64> = Vec::with_capacity(dirs.len());
        let (main, scratch) = self.ray_states(threads);
        let mut chunks = dirs.chunks(chunk);
        let first = chunks.next().unwrap_or(&[]);
        let results: Vec<(Vec<Option<usize>>, Vec<f64>)> = std::thread::scope(|s| {
            let handles: Vec<_> = scratch
                .iter_mut()
                .zip(chunks)
                .map(|(data, part)| {
                    s.spawn(move || {
                        data.multi_ray(&pnt, part, Some(&groups), true, None, cutoff, None)
                    })
                })
                .collect();
            let mut out =
                vec![main.multi_ray(&pnt, first, Some(&groups), true, None, cutoff, None)];
            out.extend(
                handles
                    .into_iter()
                    .map(|h| h.join().expect("ray-casting thread panicked")),
            );
            out
        });
        for (g, d) in results {
            geoms.extend(g);
            dists.extend(d);
        }
        let cfg = &self.config().camera;
        let (zmin, zmax) = (cfg.min_depth_m, cfg.max_depth_m);
        let n = rays.width * rays.height;
        let mut depth_m = vec![0.0f64; n];
        let mut segment = vec![255u8; n];
        let mut geom = vec![None; n];
        for (k, &i) in pixels.iter().enumerate() {
            if let Some(g) = geoms[k]
                && dists[k] >= 0.0
            {
                let z = rays.depth_of(i, dists[k]);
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
