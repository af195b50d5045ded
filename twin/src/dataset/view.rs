//! Randomised camera poses around the scene's default view.
//!
//! The camera orbits the default view's look-at point: its azimuth and elevation about that point
//! change by a uniform draw within ±`azimuth_deg` / ±`elevation_deg`, its distance by a factor
//! within 1 ± `distance_fraction`, and it then looks at the pivot moved by a uniform offset within
//! ±`look_at_m` per world axis. The intrinsics stay those of the configuration.

use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::config::CameraConfig;
use crate::scene::camera_axes;
use crate::twin::Twin;

/// Largest elevation of a drawn view [deg] (keeps the look direction away from vertical, where
/// the camera's "up" is undefined).
const MAX_ELEVATION_DEG: f64 = 80.0;

/// Extrinsic camera pose: where it is and what it looks at (world frame).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraPose {
    /// Camera centre [m].
    pub position_m: [f64; 3],
    /// Point the optical axis passes through [m].
    pub look_at_m: [f64; 3],
}

impl CameraPose {
    /// The pose of a camera configuration.
    pub fn of(camera: &CameraConfig) -> Self {
        CameraPose {
            position_m: camera.position_m,
            look_at_m: camera.look_at_m,
        }
    }

    /// Orientation as a MuJoCo quaternion (w, x, y, z): camera x right, y up, looking along −z,
    /// the same axes as the assembled scene's `xyaxes`.
    pub fn quaternion(&self) -> [f64; 4] {
        let (x, y) = camera_axes(self.position_m, self.look_at_m);
        let (x, y) = (Vector3::from(x), Vector3::from(y));
        let z = x.cross(&y);
        let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_basis_unchecked(&[x, y, z]));
        [q.w, q.i, q.j, q.k]
    }

    /// Move the twin's depth camera to this pose (takes effect at the next kinematics update, e.g.
    /// inside [`Twin::observe_with`]). The camera must be a fixed camera of the world body, as in
    /// every assembled scene.
    pub fn apply(&self, twin: &mut Twin) {
        let cam = twin.camera_id();
        let q = self.quaternion();
        // SAFETY: only the values of one camera's position and orientation change; no size,
        // index or address table of the model does.
        let model = unsafe { twin.data_mut().model_mut() };
        model.cam_pos_mut()[cam] = self.position_m;
        model.cam_quat_mut()[cam] = q;
    }
}

/// Ranges of the camera-pose randomisation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ViewJitter {
    /// Azimuth change about the vertical through the look-at point, uniform in ± [deg].
    pub azimuth_deg: f64,
    /// Elevation change, uniform in ± [deg].
    pub elevation_deg: f64,
    /// Relative change of the camera's distance to the look-at point, uniform in ± [1].
    pub distance_fraction: f64,
    /// Offset of the look-at point along each world axis, uniform in ± [m].
    pub look_at_m: f64,
}

impl Default for ViewJitter {
    fn default() -> Self {
        ViewJitter {
            azimuth_deg: 12.0,
            elevation_deg: 8.0,
            distance_fraction: 0.1,
            look_at_m: 0.04,
        }
    }
}

impl ViewJitter {
    /// No randomisation: every draw is the base pose.
    pub fn none() -> Self {
        ViewJitter {
            azimuth_deg: 0.0,
            elevation_deg: 0.0,
            distance_fraction: 0.0,
            look_at_m: 0.0,
        }
    }

    /// Draw a pose around `base` (always six draws from `rng`, whatever the ranges).
    pub fn draw(&self, base: &CameraPose, rng: &mut impl Rng) -> CameraPose {
        let mut sym = |half: f64| half * (2.0 * rng.random::<f64>() - 1.0);
        let d_az = sym(self.azimuth_deg).to_radians();
        let d_el = sym(self.elevation_deg).to_radians();
        let scale = 1.0 + sym(self.distance_fraction);
        let gaze = [
            sym(self.look_at_m),
            sym(self.look_at_m),
            sym(self.look_at_m),
        ];
        let pivot = Vector3::from(base.look_at_m);
        let off = Vector3::from(base.position_m) - pivot;
        let r = off.norm();
        let az = off.y.atan2(off.x) + d_az;
        let el = ((off.z / r).clamp(-1.0, 1.0).asin() + d_el).clamp(
            -MAX_ELEVATION_DEG.to_radians(),
            MAX_ELEVATION_DEG.to_radians(),
        );
        let dir = Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
        let p = pivot + dir * (r * scale);
        CameraPose {
            position_m: [p.x, p.y, p.z],
            look_at_m: [pivot.x + gaze[0], pivot.y + gaze[1], pivot.z + gaze[2]],
        }
    }
}
