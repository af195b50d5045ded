//! A labelled training cloud: network input plus Articulation Flow / Projection labels and the
//! true joint.

use crate::input::CloudInput;

/// Joint type code of a revolute joint (dataset convention).
pub const REVOLUTE: u8 = 0;
/// Joint type code of a prismatic joint (dataset convention).
pub const PRISMATIC: u8 = 1;

/// One labelled cloud.
#[derive(Debug, Clone, PartialEq)]
pub struct LabelledCloud {
    /// Points, mask, valid count.
    pub input: CloudInput,
    /// Articulation Flow per point (zero off the part).
    pub flow: Vec<[f32; 3]>,
    /// Articulation Projection per point (zero off the part) [m].
    pub projection: Vec<[f32; 3]>,
    /// 0 revolute, 1 prismatic.
    pub joint_type: u8,
    /// Unit joint axis (world frame).
    pub axis: [f32; 3],
    /// A point on the joint axis (world frame) [m].
    pub origin_m: [f32; 3],
    /// Centre of the camera that saw the cloud (world frame) [m]; the view-roll augmentation
    /// turns the cloud about the line from here to the cloud's centre.
    pub camera_m: [f32; 3],
}

impl LabelledCloud {
    /// Indices of the masked real points.
    pub fn masked_indices(&self) -> impl Iterator<Item = usize> + '_ {
        let valid = self.input.num_valid.min(self.input.points.len());
        (0..valid).filter(|&i| self.input.mask[i])
    }
}

impl From<&crate::dataset::Sample> for LabelledCloud {
    fn from(s: &crate::dataset::Sample) -> Self {
        LabelledCloud {
            input: CloudInput {
                points: s.points.clone(),
                mask: s.mask.iter().map(|&m| m != 0).collect(),
                num_valid: (s.num_valid as usize).clamp(1, s.points.len().max(1)),
            },
            flow: s.flow.clone(),
            projection: s.projection.clone(),
            joint_type: s.joint_type,
            axis: s.axis,
            origin_m: s.origin,
            camera_m: s.camera_position,
        }
    }
}
