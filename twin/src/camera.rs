//! Pinhole depth camera model (MuJoCo camera convention: x right, y up, looking along −z).

use crate::config::CameraConfig;

/// Per-pixel ray directions in the camera frame, computed once per intrinsics.
#[derive(Debug, Clone)]
pub struct CameraRays {
    /// Image width [px].
    pub width: usize,
    /// Image height [px].
    pub height: usize,
    /// Unit ray direction per pixel (row-major, v down), camera frame.
    pub dirs_cam: Vec<[f64; 3]>,
    /// Largest ray distance that can still be within `max_depth_m` [m].
    pub cutoff_m: f64,
}

impl CameraRays {
    /// Rays through every pixel centre: d = ((u − cx)/fx, −(v − cy)/fy, −1), normalised.
    pub fn new(c: &CameraConfig) -> Self {
        let (w, h) = (c.width_px as usize, c.height_px as usize);
        let mut dirs = Vec::with_capacity(w * h);
        let mut max_inv = 1.0f64;
        for v in 0..h {
            for u in 0..w {
                let x = (u as f64 - c.cx_px) / c.fx_px;
                let y = -(v as f64 - c.cy_px) / c.fy_px;
                let n = (x * x + y * y + 1.0).sqrt();
                max_inv = max_inv.max(n);
                dirs.push([x / n, y / n, -1.0 / n]);
            }
        }
        CameraRays {
            width: w,
            height: h,
            dirs_cam: dirs,
            cutoff_m: c.max_depth_m * max_inv * 1.001,
        }
    }

    /// Depth along the optical axis for a hit at ray distance `dist` on pixel `i`.
    pub fn depth_of(&self, i: usize, dist: f64) -> f64 {
        dist * -self.dirs_cam[i][2]
    }
}
