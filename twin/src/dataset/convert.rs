//! One observation → one fixed-size [`Sample`] of the FlowProjNet training format.

use flowbot_flowprojnet::dataset::{JOINT_PRISMATIC, JOINT_REVOLUTE, Sample};
use flowbot_objects::JointType;

use crate::observation::Observation;

/// Why an observation gives no sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SkipReason {
    /// The target part shows fewer points than required (among the distinct sampled points).
    FewPartPoints {
        /// Points on the target part.
        seen: usize,
    },
}

fn f32x3(v: &[f64; 3]) -> [f32; 3] {
    [v[0] as f32, v[1] as f32, v[2] as f32]
}

/// Convert an observation to a sample of exactly `num_points` points: the observed points first,
/// then cyclic repeats of them (`num_valid` counts the observed ones). The stored axis is the
/// joint axis times the opening sign, so that opening is positive motion about / along it (the
/// flow labels use the same orientation). Observations whose target part shows fewer than
/// `min_part_points` points are skipped.
pub fn observation_to_sample(
    obs: &Observation,
    num_points: usize,
    joint_fraction: f64,
    instance: u32,
    min_part_points: usize,
) -> Result<Sample, SkipReason> {
    let valid = obs.points.len().min(num_points);
    let seen = obs.mask[..valid].iter().filter(|m| **m).count();
    if valid == 0 || seen < min_part_points.max(1) {
        return Err(SkipReason::FewPartPoints { seen });
    }
    let s = obs.axis.opening_sign;
    let a = obs.axis.axis;
    let norm = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    let axis = [a[0] * s / norm, a[1] * s / norm, a[2] * s / norm];
    let mut sample = Sample {
        points: Vec::with_capacity(num_points),
        mask: Vec::with_capacity(num_points),
        flow: Vec::with_capacity(num_points),
        projection: Vec::with_capacity(num_points),
        joint_type: match obs.axis.joint_type {
            JointType::Revolute => JOINT_REVOLUTE,
            JointType::Prismatic => JOINT_PRISMATIC,
        },
        axis: f32x3(&axis),
        origin: f32x3(&obs.axis.origin),
        joint_fraction: joint_fraction.clamp(0.0, 1.0) as f32,
        instance,
        camera_position: f32x3(&obs.camera_position),
        num_valid: valid as u32,
    };
    for i in 0..num_points {
        let j = i % valid;
        let on = obs.mask[j];
        sample.points.push(f32x3(&obs.points[j]));
        sample.mask.push(on as u8);
        // Labels are zero off the part by construction; keep them exactly zero after rounding.
        let (f, r) = if on {
            (f32x3(&obs.labels.flow[j]), f32x3(&obs.labels.projection[j]))
        } else {
            ([0.0; 3], [0.0; 3])
        };
        sample.flow.push(f);
        sample.projection.push(r);
    }
    Ok(sample)
}
