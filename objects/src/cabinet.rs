//! A cabinet with one revolute door (lower compartment) and one prismatic drawer (top).
//!
//! Local frame: origin on the floor below the centre of the carcass, +z up, the front faces −x
//! (toward a robot standing at the world origin when the cabinet is placed on +x with zero yaw).
//! Dimensions follow a kitchen base cabinet (850 mm high, 600 mm wide) with a 450 mm carcass depth.

use serde::{Deserialize, Serialize};

use crate::model::{JointType, ObjectModel, PartSpec, Pose};

/// Parameters of the cabinet. All lengths [m], angles [rad], masses via density [kg/m³].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CabinetParams {
    /// Instance name (prefix of every MJCF name).
    pub name: String,
    /// Carcass width along local y [m], within 0.01 … 5 m.
    pub width_m: f64,
    /// Carcass depth along local x [m], within 0.01 … 5 m.
    pub depth_m: f64,
    /// Carcass height [m], within 0.01 … 5 m (and tall enough for the drawer and a 0.15 m door
    /// compartment).
    pub height_m: f64,
    /// Panel thickness (carcass, door, drawer) [m], within 0.001 … 0.2 m.
    pub panel_m: f64,
    /// Height of the drawer front [m], within 0.01 … 5 m.
    pub drawer_height_m: f64,
    /// Drawer travel (prismatic range upper value) [m], within 0.01 … 5 m and at most the drawer
    /// box's depth.
    pub drawer_travel_m: f64,
    /// Door opening range upper value [rad], within 0.01 … 2 rad.
    pub door_range_rad: f64,
    /// Handle bar radius [m], within 0.002 … 0.0207 m (the bar must fit the gripper's 41.7 mm
    /// stroke).
    pub handle_radius_m: f64,
    /// Handle stand-off from the front panel (bar axis to panel surface) [m], within 0.005 … 0.3 m.
    pub handle_standoff_m: f64,
    /// Height of the plinth the carcass stands on [m], within 0 … 1 m (brings the handles to the
    /// arm's height).
    pub plinth_m: f64,
    /// Density of the panels [kg/m³], within 10 … 20000 kg/m³.
    pub density_kg_m3: f64,
    /// Door hinge damping [N·m·s/rad], within 0 … 1000.
    pub door_damping: f64,
    /// Door hinge friction loss [N·m], within 0 … 1000.
    pub door_frictionloss: f64,
    /// Drawer slide damping [N·s/m], within 0 … 1000.
    pub drawer_damping: f64,
    /// Drawer slide friction loss [N], within 0 … 1000.
    pub drawer_frictionloss: f64,
    /// Hinge the door on the +y edge (opening about −z) instead of the −y edge.
    pub door_hinge_positive_y: bool,
    /// Free-standing base (a free joint) instead of fixed to the world.
    pub free_base: bool,
    /// Base placement in the world: x and y within ±4 m, z within 0 … 3 m, yaw within ±2π rad
    /// ([`Pose`]).
    pub pose: Pose,
}

impl Default for CabinetParams {
    fn default() -> Self {
        CabinetParams {
            name: "cabinet".into(),
            width_m: 0.6,
            depth_m: 0.45,
            height_m: 0.85,
            panel_m: 0.018,
            drawer_height_m: 0.17,
            drawer_travel_m: 0.30,
            door_range_rad: std::f64::consts::FRAC_PI_2,
            handle_radius_m: 0.011,
            handle_standoff_m: 0.035,
            plinth_m: 0.45,
            density_kg_m3: 600.0,
            door_damping: 0.5,
            door_frictionloss: 0.2,
            drawer_damping: 2.0,
            drawer_frictionloss: 1.0,
            door_hinge_positive_y: false,
            free_base: false,
            pose: Pose {
                position_m: [1.02, -0.61, 0.0],
                yaw_rad: -0.6,
            },
        }
    }
}

/// A parameter value outside its valid domain.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("cabinet parameter '{field}' = {value}: {reason}")]
pub struct ParamError {
    /// Field name.
    pub field: &'static str,
    /// Offending value.
    pub value: f64,
    /// Why it is invalid.
    pub reason: &'static str,
}

fn fmt3(v: [f64; 3]) -> String {
    format!("{} {} {}", v[0], v[1], v[2])
}

impl CabinetParams {
    /// Check every field's domain: the bounds in the fields' documentation, then that the parts
    /// fit the carcass.
    pub fn validate(&self) -> Result<(), ParamError> {
        // (field, value, lower, upper, message): value must be finite and within [lower, upper].
        let bounded: [(&'static str, f64, f64, f64, &'static str); 15] = [
            (
                "width_m",
                self.width_m,
                0.01,
                5.0,
                "must be within [0.01, 5] m",
            ),
            (
                "depth_m",
                self.depth_m,
                0.01,
                5.0,
                "must be within [0.01, 5] m",
            ),
            (
                "height_m",
                self.height_m,
                0.01,
                5.0,
                "must be within [0.01, 5] m",
            ),
            (
                "panel_m",
                self.panel_m,
                0.001,
                0.2,
                "must be within [0.001, 0.2] m",
            ),
            (
                "drawer_height_m",
                self.drawer_height_m,
                0.01,
                5.0,
                "must be within [0.01, 5] m",
            ),
            (
                "drawer_travel_m",
                self.drawer_travel_m,
                0.01,
                5.0,
                "must be within [0.01, 5] m",
            ),
            (
                "door_range_rad",
                self.door_range_rad,
                0.01,
                2.0,
                "must be within [0.01, 2] rad (beyond 2 rad the door would hit the carcass side)",
            ),
            (
                "handle_radius_m",
                self.handle_radius_m,
                0.002,
                0.0207,
                "must be within [0.002, 0.0207] m (the bar must fit the gripper's 41.7 mm stroke)",
            ),
            (
                "handle_standoff_m",
                self.handle_standoff_m,
                0.005,
                0.3,
                "must be within [0.005, 0.3] m",
            ),
            (
                "plinth_m",
                self.plinth_m,
                0.0,
                1.0,
                "must be within [0, 1] m",
            ),
            (
                "density_kg_m3",
                self.density_kg_m3,
                10.0,
                20000.0,
                "must be within [10, 20000] kg/m³",
            ),
            (
                "door_damping",
                self.door_damping,
                0.0,
                1000.0,
                "must be within [0, 1000] N·m·s/rad",
            ),
            (
                "door_frictionloss",
                self.door_frictionloss,
                0.0,
                1000.0,
                "must be within [0, 1000] N·m",
            ),
            (
                "drawer_damping",
                self.drawer_damping,
                0.0,
                1000.0,
                "must be within [0, 1000] N·s/m",
            ),
            (
                "drawer_frictionloss",
                self.drawer_frictionloss,
                0.0,
                1000.0,
                "must be within [0, 1000] N",
            ),
        ];
        for (field, value, lo, hi, reason) in bounded {
            // NaN fails `contains`.
            if !(lo..=hi).contains(&value) {
                return Err(ParamError {
                    field,
                    value,
                    reason,
                });
            }
        }
        self.pose.validate().map_err(|e| ParamError {
            field: e.field,
            value: e.value,
            reason: e.reason,
        })?;
        if self.drawer_height_m + 4.0 * self.panel_m + 0.15 > self.height_m {
            return Err(ParamError {
                field: "drawer_height_m",
                value: self.drawer_height_m,
                reason: "leaves less than 0.15 m for the door compartment",
            });
        }
        if self.drawer_travel_m > self.depth_m - 2.0 * self.panel_m {
            return Err(ParamError {
                field: "drawer_travel_m",
                value: self.drawer_travel_m,
                reason: "longer than the drawer box",
            });
        }
        Ok(())
    }

    /// Generate the object.
    pub fn build(&self) -> Result<ObjectModel, ParamError> {
        self.validate()?;
        let n = &self.name;
        let (w, d, h, t) = (self.width_m, self.depth_m, self.height_m, self.panel_m);
        let (hw, hd) = (w / 2.0, d / 2.0);
        let front_x = -hd; // carcass front plane
        let dh = self.drawer_height_m;
        // Vertical layout: bottom panel, door compartment, divider, drawer compartment, top panel.
        let divider_z = h - t - dh - 0.004 - t / 2.0; // centre of the divider panel
        let door_bottom = 0.004;
        // Full-overlay fronts: door and drawer front sit in front of the carcass edges, with a 4 mm
        // reveal between them at the divider, so there is no line of sight into the carcass.
        let door_top = divider_z - 0.002;
        let door_h = door_top - door_bottom;
        let door_w = w - 0.004;
        let r = self.handle_radius_m;
        let so = self.handle_standoff_m;
        let mut b = String::new();
        let base_joint = if self.free_base {
            format!("<freejoint name=\"{n}/base_free\"/>")
        } else {
            String::new()
        };
        b += &format!(
            "<body name=\"{n}\" pos=\"{}\" quat=\"{}\" childclass=\"{n}/obj\">\n  {base_joint}\n",
            self.pose.pos_attr(),
            self.pose.quat_attr()
        );
        let z0p = self.plinth_m;
        let panel = |name: &str, pos: [f64; 3], half: [f64; 3]| {
            format!(
                "  <geom name=\"{n}/{name}\" type=\"box\" pos=\"{}\" size=\"{}\"/>\n",
                fmt3([pos[0], pos[1], pos[2] + z0p]),
                fmt3(half)
            )
        };
        if z0p > 0.0 {
            // Recessed plinth under the carcass.
            b += &format!(
                "  <geom name=\"{n}/plinth\" type=\"box\" pos=\"0.03 0 {}\" size=\"{} {} {}\"/>\n",
                z0p / 2.0,
                hd - 0.03,
                hw - 0.01,
                z0p / 2.0
            );
        }
        b += &panel("back", [hd - t / 2.0, 0.0, h / 2.0], [t / 2.0, hw, h / 2.0]);
        b += &panel(
            "side_left",
            [0.0, -hw + t / 2.0, h / 2.0],
            [hd, t / 2.0, h / 2.0],
        );
        b += &panel(
            "side_right",
            [0.0, hw - t / 2.0, h / 2.0],
            [hd, t / 2.0, h / 2.0],
        );
        b += &panel("top", [0.0, 0.0, h - t / 2.0], [hd, hw, t / 2.0]);
        b += &panel("bottom", [0.0, 0.0, t / 2.0], [hd, hw - t, t / 2.0]);
        b += &panel("divider", [0.0, 0.0, divider_z], [hd - t, hw - t, t / 2.0]);

        // Door: hinge on one front edge (−y side, axis +z; or +y side, axis −z), opens toward −x
        // (out of the front). Fronts stand 1 mm proud of the carcass edges, so they never rub.
        let side = if self.door_hinge_positive_y {
            -1.0
        } else {
            1.0
        };
        let hinge = [front_x - t / 2.0 - 0.001, -hw * side, door_bottom + z0p];
        b += &format!("  <body name=\"{n}/door\" pos=\"{}\">\n", fmt3(hinge));
        b += &format!(
            "    <joint name=\"{n}/door_hinge\" type=\"hinge\" axis=\"0 0 {side}\" range=\"0 {}\" damping=\"{}\" frictionloss=\"{}\"/>\n",
            self.door_range_rad, self.door_damping, self.door_frictionloss
        );
        b += &format!(
            "    <geom name=\"{n}/door_panel\" type=\"box\" pos=\"0 {} {}\" size=\"{} {} {}\" class=\"{n}/front\"/>\n",
            side * door_w / 2.0,
            door_h / 2.0,
            t / 2.0,
            door_w / 2.0,
            door_h / 2.0
        );
        // Vertical bar handle near the free edge.
        let hy = side * (door_w - 0.06);
        // Upper part of the door: the Sawyer on its pedestal reaches a horizontal grasp from about
        // 0.5 m above the floor up.
        let hz = (door_h * 0.85).min(door_h - 0.08);
        let hx = -(t / 2.0 + so);
        let half_len = 0.07;
        b += &format!(
            "    <geom name=\"{n}/door_handle\" type=\"capsule\" fromto=\"{hx} {hy} {} {hx} {hy} {}\" size=\"{r}\" class=\"{n}/handle\"/>\n",
            hz - half_len,
            hz + half_len
        );
        for (i, dz) in [-half_len + 0.01, half_len - 0.01].iter().enumerate() {
            b += &format!(
                "    <geom name=\"{n}/door_handle_post{i}\" type=\"box\" pos=\"{} {hy} {}\" size=\"{} 0.006 0.006\" class=\"{n}/handle\"/>\n",
                -(t / 2.0 + so / 2.0),
                hz + dz,
                so / 2.0
            );
        }
        b += "  </body>\n";

        // Drawer: slide along −x; joint anchored at the drawer box centroid (CAD convention).
        let box_w = w - 2.0 * t - 0.01;
        let box_d = d - t - 0.02;
        let box_h = dh - 0.02;
        let z0 = divider_z + t / 2.0 + 0.002; // drawer box bottom
        let centre = [front_x + box_d / 2.0, 0.0, z0 + box_h / 2.0 + z0p];
        b += &format!("  <body name=\"{n}/drawer\" pos=\"{}\">\n", fmt3(centre));
        b += &format!(
            "    <joint name=\"{n}/drawer_slide\" type=\"slide\" axis=\"-1 0 0\" range=\"0 {}\" damping=\"{}\" frictionloss=\"{}\"/>\n",
            self.drawer_travel_m, self.drawer_damping, self.drawer_frictionloss
        );
        let (bx, bz) = (box_d / 2.0, box_h / 2.0);
        let inner = |name: &str, pos: [f64; 3], half: [f64; 3]| {
            format!(
                "    <geom name=\"{n}/{name}\" type=\"box\" pos=\"{}\" size=\"{}\"/>\n",
                fmt3(pos),
                fmt3(half)
            )
        };
        b += &inner(
            "drawer_bottom",
            [0.0, 0.0, -bz + t / 4.0],
            [bx, box_w / 2.0, t / 4.0],
        );
        b += &inner(
            "drawer_side_left",
            [0.0, -box_w / 2.0 + t / 4.0, 0.0],
            [bx, t / 4.0, bz],
        );
        b += &inner(
            "drawer_side_right",
            [0.0, box_w / 2.0 - t / 4.0, 0.0],
            [bx, t / 4.0, bz],
        );
        b += &inner(
            "drawer_back",
            [bx - t / 4.0, 0.0, 0.0],
            [t / 4.0, box_w / 2.0, bz],
        );
        // Front panel flush with the door, covering the compartment opening.
        let (front_lo, front_hi) = (divider_z + 0.002, h - 0.002);
        let fz = (front_lo + front_hi) / 2.0 + z0p - centre[2];
        let fh = front_hi - front_lo;
        let fx = -bx - t / 2.0 - 0.001;
        b += &format!(
            "    <geom name=\"{n}/drawer_front\" type=\"box\" pos=\"{fx} 0 {fz}\" size=\"{} {} {}\" class=\"{n}/front\"/>\n",
            t / 2.0,
            hw - 0.002,
            fh / 2.0
        );
        let hx = fx - t / 2.0 - so;
        let half_len = 0.09;
        b += &format!(
            "    <geom name=\"{n}/drawer_handle\" type=\"capsule\" fromto=\"{hx} {} {fz} {hx} {} {fz}\" size=\"{r}\" class=\"{n}/handle\"/>\n",
            -half_len, half_len
        );
        for (i, dy) in [-half_len + 0.01, half_len - 0.01].iter().enumerate() {
            b += &format!(
                "    <geom name=\"{n}/drawer_handle_post{i}\" type=\"box\" pos=\"{} {dy} {fz}\" size=\"{} 0.006 0.006\" class=\"{n}/handle\"/>\n",
                fx - t / 2.0 - so / 2.0,
                so / 2.0
            );
        }
        b += "  </body>\n</body>\n";

        let default_xml = format!(
            "<default class=\"{n}/obj\">\n  <geom contype=\"1\" conaffinity=\"3\" density=\"{}\" rgba=\"0.78 0.66 0.5 1\" friction=\"0.8 0.005 0.0001\"/>\n  <default class=\"{n}/front\"><geom rgba=\"0.86 0.8 0.7 1\"/></default>\n  <default class=\"{n}/handle\"><geom rgba=\"0.6 0.6 0.62 1\" density=\"2700\"/></default>\n</default>\n",
            self.density_kg_m3
        );
        let contact_xml = format!(
            "<exclude body1=\"{n}/door\" body2=\"{n}/drawer\"/>\n<exclude body1=\"{n}\" body2=\"{n}/door\"/>\n<exclude body1=\"{n}\" body2=\"{n}/drawer\"/>\n"
        );
        Ok(ObjectModel {
            name: n.clone(),
            root_body: n.clone(),
            worldbody_xml: b,
            asset_xml: String::new(),
            contact_xml,
            default_xml,
            parts: vec![
                PartSpec {
                    name: "door".into(),
                    body: format!("{n}/door"),
                    joint: format!("{n}/door_hinge"),
                    joint_type: JointType::Revolute,
                    closed: 0.0,
                    open: self.door_range_rad,
                },
                PartSpec {
                    name: "drawer".into(),
                    body: format!("{n}/drawer"),
                    joint: format!("{n}/drawer_slide"),
                    joint_type: JointType::Prismatic,
                    closed: 0.0,
                    open: self.drawer_travel_m,
                },
            ],
        })
    }
}
