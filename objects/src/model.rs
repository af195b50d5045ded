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

/// Placement of an object's base in the world: position [m] and rotation about world z [rad].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pose {
    /// Position of the base frame origin [m].
    pub position_m: [f64; 3],
    /// Rotation about the world z axis [rad].
    pub yaw_rad: f64,
}

impl Pose {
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
