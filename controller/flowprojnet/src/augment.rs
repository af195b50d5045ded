//! Cheap training augmentation: a rotation about the vertical axis through the cloud's centre
//! (labels rotated with the points) and a small uniform jitter of the points.

use rand::Rng;

use crate::cloud::LabelledCloud;

fn rot_z(v: &[f32; 3], c: f32, s: f32) -> [f32; 3] {
    [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]]
}

/// Rotate the cloud by `angle_rad` about the z axis through `centre_m`: points and the axis
/// origin move; flow, projection and axis direction rotate.
pub fn rotate_z(cloud: &mut LabelledCloud, angle_rad: f32, centre_m: [f32; 3]) {
    let (s, c) = angle_rad.sin_cos();
    let about = |p: &[f32; 3]| {
        let q = rot_z(
            &[p[0] - centre_m[0], p[1] - centre_m[1], p[2] - centre_m[2]],
            c,
            s,
        );
        [q[0] + centre_m[0], q[1] + centre_m[1], q[2] + centre_m[2]]
    };
    for p in &mut cloud.input.points {
        *p = about(p);
    }
    cloud.origin_m = about(&cloud.origin_m);
    for f in cloud.flow.iter_mut().chain(cloud.projection.iter_mut()) {
        *f = rot_z(f, c, s);
    }
    cloud.axis = rot_z(&cloud.axis, c, s);
}

/// Augmentation settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AugmentConfig {
    /// Largest rotation about z either way [rad] (π: any heading).
    pub max_yaw_rad: f32,
    /// Half-width of the uniform per-coordinate jitter [m] (labels are left as they are).
    pub jitter_m: f32,
}

impl Default for AugmentConfig {
    fn default() -> Self {
        AugmentConfig {
            max_yaw_rad: std::f32::consts::PI,
            jitter_m: 0.002,
        }
    }
}

/// A randomly rotated and jittered copy.
pub fn augment<R: Rng>(cloud: &LabelledCloud, cfg: &AugmentConfig, rng: &mut R) -> LabelledCloud {
    let mut out = cloud.clone();
    if cfg.max_yaw_rad > 0.0 {
        let valid = out.input.num_valid.clamp(1, out.input.points.len().max(1));
        let mut c = [0f32; 3];
        for p in out.input.points.iter().take(valid) {
            for k in 0..3 {
                c[k] += p[k] / valid as f32;
            }
        }
        let yaw = rng.random_range(-cfg.max_yaw_rad..=cfg.max_yaw_rad);
        rotate_z(&mut out, yaw, c);
    }
    if cfg.jitter_m > 0.0 {
        for p in &mut out.input.points {
            for x in p.iter_mut() {
                *x += rng.random_range(-cfg.jitter_m..=cfg.jitter_m);
            }
        }
    }
    out
}
