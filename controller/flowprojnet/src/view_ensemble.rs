//! Prediction averaged over copies of a cloud rolled about the camera's line of sight.
//!
//! A roll about the line from the camera to the cloud's centre keeps the cloud a view the camera
//! could have taken (training rolls clouds the same way, `augment`). The network is not exactly
//! equivariant to it, so the flow and projection predicted for each rolled copy, turned back by
//! the inverse roll, differ a little; their mean per point, and the mean of the type logits, is
//! the ensemble's prediction. Points keep their order, so the outputs line up with the input.

use crate::augment::{apply, rotation};
use crate::inference::{BatchForward, CloudPrediction, InferenceError};
use crate::input::CloudInput;

/// Largest number of rolled copies in one ensemble.
pub const MAX_VIEW_ROLLS: usize = 16;

/// Why a roll list is refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ViewRollError {
    /// No angle, or more than [`MAX_VIEW_ROLLS`].
    #[error("view rolls: {0} angles given, 1 … 16 allowed")]
    Count(usize),
    /// An angle is NaN, infinite or beyond a full turn.
    #[error("view rolls: angle {index} ({value_rad} rad) is not a finite angle within ±2π")]
    Angle {
        /// Position in the list.
        index: usize,
        /// The value [rad].
        value_rad: f32,
    },
}

/// Check a list of roll angles [rad].
pub fn validate_rolls(rolls_rad: &[f32]) -> Result<(), ViewRollError> {
    if rolls_rad.is_empty() || rolls_rad.len() > MAX_VIEW_ROLLS {
        return Err(ViewRollError::Count(rolls_rad.len()));
    }
    if let Some((index, &value_rad)) = rolls_rad
        .iter()
        .enumerate()
        .find(|(_, a)| !(a.is_finite() && a.abs() <= std::f32::consts::TAU))
    {
        return Err(ViewRollError::Angle { index, value_rad });
    }
    Ok(())
}

fn centre_of(c: &CloudInput) -> [f32; 3] {
    let valid = c.num_valid.clamp(1, c.points.len().max(1));
    let mut s = [0f64; 3];
    for p in c.points.iter().take(valid) {
        for k in 0..3 {
            s[k] += p[k] as f64;
        }
    }
    s.map(|v| (v / valid as f64) as f32)
}

/// Predict `cloud` once per roll angle in `rolls_rad` (one batch) about the line from `camera_m`
/// to the cloud's centre, turn each output back and average. `[0.0]` is the plain prediction.
/// A camera at the centre itself leaves no line of sight: then every copy is the plain cloud.
pub fn predict_view_ensemble(
    net: &impl BatchForward,
    cloud: &CloudInput,
    camera_m: [f32; 3],
    rolls_rad: &[f32],
) -> Result<CloudPrediction, InferenceError> {
    let c = centre_of(cloud);
    let d = [c[0] - camera_m[0], c[1] - camera_m[1], c[2] - camera_m[2]];
    let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let (sight, angles): ([f32; 3], Vec<f32>) = if len.is_finite() && len > 1e-6 {
        ([d[0] / len, d[1] / len, d[2] / len], rolls_rad.to_vec())
    } else {
        ([0.0, 0.0, 1.0], vec![0.0; rolls_rad.len().max(1)])
    };
    let copies: Vec<CloudInput> = angles
        .iter()
        .map(|&a| {
            let r = rotation(sight, a);
            let mut out = cloud.clone();
            for p in &mut out.points {
                let q = apply(&r, &[p[0] - c[0], p[1] - c[1], p[2] - c[2]]);
                *p = [q[0] + c[0], q[1] + c[1], q[2] + c[2]];
            }
            out
        })
        .collect();
    let preds = net.predict_batch(&copies)?;
    let n = cloud.points.len();
    let k = preds.len().max(1) as f32;
    let mut mean = CloudPrediction {
        flow: vec![[0.0; 3]; n],
        projection: vec![[0.0; 3]; n],
        logits: [0.0; 2],
    };
    for (p, &a) in preds.iter().zip(&angles) {
        let back = rotation(sight, -a);
        for i in 0..n {
            let f = apply(&back, &p.flow[i]);
            let r = apply(&back, &p.projection[i]);
            for j in 0..3 {
                mean.flow[i][j] += f[j] / k;
                mean.projection[i][j] += r[j] / k;
            }
        }
        mean.logits[0] += p.logits[0] / k;
        mean.logits[1] += p.logits[1] / k;
    }
    Ok(mean)
}
