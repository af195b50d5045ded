//! The robot as the controller sees it: kinematic chain, limits and named poses, all read from
//! the robot's MJCF description (the same file the twin loads into MuJoCo).

use std::collections::BTreeMap;

use crate::error::DescriptionError;
use crate::kinematics::KinematicChain;
use crate::mjcf::{Mjcf, parse_document};

/// Per-joint limits, index-aligned with the chain's joints.
#[derive(Debug, Clone, serde::Serialize)]
pub struct JointLimits {
    /// Lower position limit [rad].
    pub position_min_rad: Vec<f64>,
    /// Upper position limit [rad].
    pub position_max_rad: Vec<f64>,
    /// Velocity limit [rad/s].
    pub velocity_rad_s: Vec<f64>,
    /// Acceleration limit [rad/s²].
    pub acceleration_rad_s2: Vec<f64>,
    /// Jerk limit [rad/s³].
    pub jerk_rad_s3: Vec<f64>,
    /// Effort limit [N·m].
    pub effort_nm: Vec<f64>,
}

/// Kinematic chain, limits and named poses of one robot.
#[derive(Debug, Clone)]
pub struct RobotDescription {
    /// Robot prefix used for its `<custom>` entries (e.g. "sawyer").
    pub name: String,
    /// Chain from the world to the end-effector site.
    pub chain: KinematicChain,
    /// Joint limits in chain order.
    pub limits: JointLimits,
    /// Named joint configurations [rad], e.g. "neutral".
    pub poses: BTreeMap<String, Vec<f64>>,
}

impl RobotDescription {
    /// Read a robot description from MJCF text.
    ///
    /// The file must declare `<custom><text name="{name}/joints">` (arm joint names in order),
    /// `{name}/ee_site`, and numerics `{name}/velocity_limit_rad_s`, `…/acceleration_limit_rad_s2`,
    /// `…/jerk_limit_rad_s3`, `…/effort_limit_nm`, plus any number of `{name}/pose/<pose>`.
    pub fn from_mjcf(text: &str, source_name: &str, name: &str) -> Result<Self, DescriptionError> {
        let doc = parse_document(text, source_name)?;
        let mjcf = Mjcf::new(&doc, source_name)?;
        let declared: Vec<String> = mjcf
            .custom_text(&format!("{name}/joints"))?
            .split_whitespace()
            .map(str::to_string)
            .collect();
        let site = mjcf
            .custom_text(&format!("{name}/ee_site"))?
            .trim()
            .to_string();
        let chain = KinematicChain::from_mjcf(&mjcf, &site)?;
        let bad = |attribute: &'static str, message: String| DescriptionError::BadAttribute {
            source_name: source_name.to_string(),
            element: "custom".into(),
            name: format!("{name}/joints"),
            attribute,
            message,
        };
        if chain.joint_names() != declared.as_slice() {
            return Err(bad(
                "data",
                format!(
                    "declared joints {:?} differ from the joints on the path to site '{site}': {:?}",
                    declared,
                    chain.joint_names()
                ),
            ));
        }
        let n = chain.dof();
        let per_joint = |key: &str| -> Result<Vec<f64>, DescriptionError> {
            let full = format!("{name}/{key}");
            let v = mjcf.custom_numeric(&full)?;
            if v.len() != n {
                return Err(DescriptionError::BadAttribute {
                    source_name: source_name.to_string(),
                    element: "numeric".into(),
                    name: full,
                    attribute: "data",
                    message: format!("expected {n} values (one per joint), found {}", v.len()),
                });
            }
            if let Some(x) = v.iter().find(|x| **x <= 0.0) {
                return Err(DescriptionError::BadAttribute {
                    source_name: source_name.to_string(),
                    element: "numeric".into(),
                    name: full,
                    attribute: "data",
                    message: format!("limits must be positive, found {x}"),
                });
            }
            Ok(v)
        };
        let limits = JointLimits {
            position_min_rad: chain.joints().map(|j| j.range.0).collect(),
            position_max_rad: chain.joints().map(|j| j.range.1).collect(),
            velocity_rad_s: per_joint("velocity_limit_rad_s")?,
            acceleration_rad_s2: per_joint("acceleration_limit_rad_s2")?,
            jerk_rad_s3: per_joint("jerk_limit_rad_s3")?,
            effort_nm: per_joint("effort_limit_nm")?,
        };
        let mut poses = BTreeMap::new();
        for (pose, q) in mjcf.custom_numerics_with_prefix(&format!("{name}/pose/"))? {
            if q.len() != n {
                return Err(DescriptionError::BadAttribute {
                    source_name: source_name.to_string(),
                    element: "numeric".into(),
                    name: format!("{name}/pose/{pose}"),
                    attribute: "data",
                    message: format!("expected {n} joint values, found {}", q.len()),
                });
            }
            for (i, v) in q.iter().enumerate() {
                if *v < limits.position_min_rad[i] || *v > limits.position_max_rad[i] {
                    return Err(DescriptionError::BadAttribute {
                        source_name: source_name.to_string(),
                        element: "numeric".into(),
                        name: format!("{name}/pose/{pose}"),
                        attribute: "data",
                        message: format!(
                            "{} = {v} is outside its range [{}, {}]",
                            chain.joint_names()[i],
                            limits.position_min_rad[i],
                            limits.position_max_rad[i]
                        ),
                    });
                }
            }
            poses.insert(pose, q);
        }
        Ok(RobotDescription {
            name: name.to_string(),
            chain,
            limits,
            poses,
        })
    }

    /// A named pose, or an error listing the known names.
    pub fn pose(&self, name: &str) -> Result<&[f64], DescriptionError> {
        self.poses
            .get(name)
            .map(Vec::as_slice)
            .ok_or_else(|| DescriptionError::UnknownName {
                source_name: self.name.clone(),
                kind: "pose",
                name: format!(
                    "{name} (known: {})",
                    self.poses.keys().cloned().collect::<Vec<_>>().join(", ")
                ),
            })
    }
}
