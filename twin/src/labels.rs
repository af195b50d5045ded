//! Ground-truth Articulation Flow (paper eq. 1) and Articulation Projection (eq. 3).
//!
//! For the target part's joint with unit axis ω through origin v (the simulator's joint axis and
//! anchor, in the world frame) and opening sign s (+1 when "open" is the upper end of the range):
//!
//! * flow, prismatic: f_p = s ω
//! * flow, revolute:  f_p = s ω × (p − v) / max_q ‖ω × (q − v)‖, the maximum taken over the labelled
//!   points of the part (so the largest flow on the observed part has unit length)
//! * projection:      r_p = (ωωᵀ − I)(p − v), the vector from p to its foot on the axis
//!
//! Both are zero on points outside the part mask.

use flowbot_objects::JointType;
use nalgebra::{Matrix3, Vector3};

use crate::error::{Result, TwinError};

/// The articulation of one part, in the world frame.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ArticulationAxis {
    /// Revolute or prismatic.
    pub joint_type: JointType,
    /// Unit joint axis ω (as defined in the model).
    pub axis: [f64; 3],
    /// A point v on the axis (the joint anchor) [m].
    pub origin: [f64; 3],
    /// +1 if opening increases the joint value, −1 otherwise.
    pub opening_sign: f64,
}

/// Per-point labels, index-aligned with the point cloud.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Labels {
    /// Articulation Flow f_p.
    pub flow: Vec<[f64; 3]>,
    /// Articulation Projection r_p [m].
    pub projection: Vec<[f64; 3]>,
}

/// Check that every coordinate is finite.
pub fn check_finite(what: &str, points: &[[f64; 3]]) -> Result<()> {
    for (i, p) in points.iter().enumerate() {
        if let Some(c) = p.iter().position(|x| !x.is_finite()) {
            return Err(TwinError::NotFinite {
                what: format!("{what} (point {i}, coordinate {c})"),
                index: i,
                value: p[c],
            });
        }
    }
    Ok(())
}

/// Compute the labels of `points`; `mask[i]` marks points on the part.
pub fn compute_labels(
    axis: &ArticulationAxis,
    points: &[[f64; 3]],
    mask: &[bool],
) -> Result<Labels> {
    check_finite("point cloud", points)?;
    if mask.len() != points.len() {
        return Err(TwinError::config(
            "mask",
            mask.len(),
            format!("must have one entry per point ({})", points.len()),
        ));
    }
    let w = Vector3::from(axis.axis).normalize();
    let v = Vector3::from(axis.origin);
    let proj_op = w * w.transpose() - Matrix3::identity();
    let mut flow = vec![[0.0; 3]; points.len()];
    let mut projection = vec![[0.0; 3]; points.len()];
    let mut max_speed = 0.0f64;
    if axis.joint_type == JointType::Revolute {
        for (p, _) in points.iter().zip(mask).filter(|(_, m)| **m) {
            max_speed = max_speed.max(w.cross(&(Vector3::from(*p) - v)).norm());
        }
    }
    for (i, p) in points.iter().enumerate() {
        if !mask[i] {
            continue;
        }
        let d = Vector3::from(*p) - v;
        let f = match axis.joint_type {
            JointType::Prismatic => w * axis.opening_sign,
            JointType::Revolute if max_speed > 0.0 => w.cross(&d) * (axis.opening_sign / max_speed),
            JointType::Revolute => Vector3::zeros(),
        };
        let r = proj_op * d;
        flow[i] = [f.x, f.y, f.z];
        projection[i] = [r.x, r.y, r.z];
    }
    Ok(Labels { flow, projection })
}
