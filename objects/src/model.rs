//! The description of one articulated object, as the twin consumes it.

use serde::{Deserialize, Serialize};

/// Joint type of a movable part.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointType {
    /// Hinge [rad].
    Revolute,
    /// Slide [m].
    Prismatic,
}

/// Largest |x| and |y| of an object's placement (base origin or handle) [m]: the robot stands at
/// the world origin and reaches about 1.3 m; 4 m leaves room for scenes that put an object out of
/// reach on purpose.
pub const MAX_PLACEMENT_XY_M: f64 = 4.0;
/// Height range of an object's placement (base origin or handle) [m]: on or above the floor, at
/// most 3 m up.
pub const PLACEMENT_Z_RANGE_M: (f64, f64) = (0.0, 3.0);
/// Largest |yaw| of a placement [rad] (2π: one full turn either way).
pub const MAX_YAW_RAD: f64 = std::f64::consts::TAU;

/// Largest |joint value| of a prismatic part's range ends [m]: no articulated object the arm can
/// open slides further than this.
pub const MAX_PRISMATIC_M: f64 = 5.0;
/// Largest |joint value| of a revolute part's range ends [rad] (2π).
pub const MAX_REVOLUTE_RAD: f64 = std::f64::consts::TAU;

/// Why the range `[closed, open]` of a part is implausible, or `None` when both ends are finite and
/// within ±[`MAX_PRISMATIC_M`] (prismatic) or ±[`MAX_REVOLUTE_RAD`] (revolute).
pub fn implausible_range(joint_type: JointType, a: f64, b: f64) -> Option<&'static str> {
    let (max, reason) = match joint_type {
        JointType::Prismatic => (
            MAX_PRISMATIC_M,
            "a prismatic range must be finite and within [-5, 5] m",
        ),
        JointType::Revolute => (
            MAX_REVOLUTE_RAD,
            "a revolute range must be finite and within [-2π, 2π] rad (±6.2832)",
        ),
    };
    let ok = |v: f64| v.is_finite() && v.abs() <= max;
    if ok(a) && ok(b) { None } else { Some(reason) }
}

/// A placement value outside its domain.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("'{field}' = {value}: {reason}")]
pub struct PoseError {
    /// Field path, e.g. `pose.position_m[2]`.
    pub field: &'static str,
    /// Offending value.
    pub value: f64,
    /// Why it is invalid, with the allowed range and unit.
    pub reason: &'static str,
}

/// Check a placement: each of x and y finite and within ±[`MAX_PLACEMENT_XY_M`], z within
/// [`PLACEMENT_Z_RANGE_M`], yaw finite and within ±[`MAX_YAW_RAD`]. `fields` names position
/// components 0, 1, 2 and the yaw in errors.
pub fn check_placement(
    position_m: [f64; 3],
    yaw_rad: f64,
    fields: [&'static str; 4],
) -> Result<(), PoseError> {
    for i in 0..2 {
        let v = position_m[i];
        if !(v.is_finite() && v.abs() <= MAX_PLACEMENT_XY_M) {
            return Err(PoseError {
                field: fields[i],
                value: v,
                reason: "must be finite and within [-4, 4] m of the robot's base",
            });
        }
    }
    let (lo, hi) = PLACEMENT_Z_RANGE_M;
    if !(lo..=hi).contains(&position_m[2]) {
        return Err(PoseError {
            field: fields[2],
            value: position_m[2],
            reason: "must be finite and within [0, 3] m (on or above the floor)",
        });
    }
    if !(yaw_rad.is_finite() && yaw_rad.abs() <= MAX_YAW_RAD) {
        return Err(PoseError {
            field: fields[3],
            value: yaw_rad,
            reason: "must be finite and within [-2π, 2π] rad (±6.2832); negative turns clockwise",
        });
    }
    Ok(())
}

/// Placement of an object's base in the world: position [m] and rotation about world z [rad].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pose {
    /// Position of the base frame origin [m]: x and y within ±4 m of the robot's base
    /// ([`MAX_PLACEMENT_XY_M`]), z within 0 … 3 m ([`PLACEMENT_Z_RANGE_M`]).
    pub position_m: [f64; 3],
    /// Rotation about the world z axis [rad], within ±2π ([`MAX_YAW_RAD`]).
    pub yaw_rad: f64,
}

impl Pose {
    /// Check the bounds documented on the fields; errors name `pose.position_m[i]` or
    /// `pose.yaw_rad`.
    pub fn validate(&self) -> Result<(), PoseError> {
        check_placement(
            self.position_m,
            self.yaw_rad,
            [
                "pose.position_m[0]",
                "pose.position_m[1]",
                "pose.position_m[2]",
                "pose.yaw_rad",
            ],
        )
    }

    /// MuJoCo `quat` attribute text for the yaw rotation.
    pub fn quat_attr(&self) -> String {
        let (s, c) = (self.yaw_rad / 2.0).sin_cos();
        format!("{c:.17} 0 0 {s:.17}")
    }

    /// MuJoCo `pos` attribute text.
    pub fn pos_attr(&self) -> String {
        format!(
            "{:.17} {:.17} {:.17}",
            self.position_m[0], self.position_m[1], self.position_m[2]
        )
    }
}

/// One movable part of an object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PartSpec {
    /// Short name, unique within the object (e.g. "door").
    pub name: String,
    /// MJCF body name of the part (its subtree is the part).
    pub body: String,
    /// MJCF joint name that moves the part.
    pub joint: String,
    /// Revolute or prismatic.
    pub joint_type: JointType,
    /// Joint value of the "closed" state (start of an episode) [rad] or [m].
    pub closed: f64,
    /// Joint value of the "open" state (goal) [rad] or [m].
    pub open: f64,
}

/// An articulated object ready to be merged into a scene.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectModel {
    /// Object instance name; prefixes every MJCF name it defines.
    pub name: String,
    /// Name of the object's root body (base).
    pub root_body: String,
    /// `<worldbody>` children (the root body and its subtree), base pose already applied.
    pub worldbody_xml: String,
    /// `<asset>` children, if any.
    pub asset_xml: String,
    /// `<contact>` children, if any.
    pub contact_xml: String,
    /// `<default>` children, if any.
    pub default_xml: String,
    /// Movable parts.
    pub parts: Vec<PartSpec>,
}

impl ObjectModel {
    /// Look a part up by its short name.
    pub fn part(&self, name: &str) -> Option<&PartSpec> {
        self.parts.iter().find(|p| p.name == name)
    }
}

impl ObjectModel {
    /// A standalone MJCF document holding only this object (no robot, no floor): for viewers,
    /// `dm_control.mjcf`, and MuJoCo's `simulate`.
    ///
    /// Names are written without the `{name}/` prefix that the twin's scenes use (dm_control
    /// reserves `/` for its namespaces and adds `{name}/` back when the model is attached).
    pub fn to_mjcf(&self) -> String {
        let prefix = format!("\"{}/", self.name);
        let local = |xml: &str| xml.replace(&prefix, "\"");
        let mut x = String::new();
        x += &format!("<mujoco model=\"{}\">\n", self.name);
        x += "  <compiler angle=\"radian\" autolimits=\"true\"/>\n";
        let section = |tag: &str, body: &str| {
            if body.trim().is_empty() {
                String::new()
            } else {
                format!("  <{tag}>\n{body}  </{tag}>\n")
            }
        };
        x += &section("default", &local(&self.default_xml));
        x += &section("asset", &local(&self.asset_xml));
        x += &section("worldbody", &local(&self.worldbody_xml));
        x += &section("contact", &local(&self.contact_xml));
        x += "</mujoco>\n";
        x
    }
}
