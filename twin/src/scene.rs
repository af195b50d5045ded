//! Scene assembly: floor, lights, the robot, one articulated object and the depth camera, merged
//! into one self-contained MJCF text.

use std::path::{Path, PathBuf};

use flowbot_objects::{JointType, ObjectModel, PartSpec};
use roxmltree::Document;

use crate::config::{MjcfObjectConfig, ObjectConfig, SceneConfig, UrdfObjectConfig};
use crate::error::{Result, TwinError};
use crate::xml::{escape, section_children};

/// The assembled scene.
#[derive(Debug, Clone)]
pub struct AssembledScene {
    /// Self-contained MJCF text of the whole scene.
    pub xml: String,
    /// The object's description (parts, root body). For MJCF objects, part joint types and ranges
    /// are filled in after compilation.
    pub object: ObjectModel,
}

fn no_rewrite(_: roxmltree::Node<'_, '_>, _: &str, _: &str) -> Option<String> {
    None
}

/// Camera axes for MJCF `xyaxes` (x right, y up; the camera looks along −z).
pub fn camera_axes(position: [f64; 3], look_at: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let f = nalgebra::Vector3::from(look_at) - nalgebra::Vector3::from(position);
    let f = f.normalize();
    let right = f.cross(&nalgebra::Vector3::z()).normalize();
    let up = right.cross(&f);
    ([right.x, right.y, right.z], [up.x, up.y, up.z])
}

/// Load an object from a user's MJCF file: its sections, with asset paths made absolute.
fn load_mjcf_object(cfg: &MjcfObjectConfig) -> Result<(ObjectModel, String)> {
    let path_s = cfg.path.display().to_string();
    let text = std::fs::read_to_string(&cfg.path).map_err(|e| TwinError::Mjcf {
        source_name: path_s.clone(),
        message: format!("cannot read: {e}"),
    })?;
    let doc = Document::parse(&text).map_err(|e| TwinError::Mjcf {
        source_name: path_s.clone(),
        message: format!("XML parse error: {e}"),
    })?;
    let root = doc.root_element();
    if !root.has_tag_name("mujoco") {
        return Err(TwinError::Mjcf {
            source_name: path_s,
            message: format!(
                "root element is <{}>, expected <mujoco>",
                root.tag_name().name()
            ),
        });
    }
    let compiler = root.children().find(|n| n.has_tag_name("compiler"));
    let angle = compiler
        .and_then(|c| c.attribute("angle"))
        .unwrap_or("degree");
    if angle != "radian" {
        return Err(TwinError::Mjcf {
            source_name: path_s,
            message: "the scene is assembled in radians: declare <compiler angle=\"radian\"/> in the object file (angles found in degrees)".into(),
        });
    }
    let base_dir = cfg
        .path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    let dir_attr = |a: &str| {
        compiler
            .and_then(|c| c.attribute(a))
            .map(|d| base_dir.join(d))
    };
    let assetdir = dir_attr("assetdir").unwrap_or_else(|| base_dir.clone());
    let meshdir = dir_attr("meshdir").unwrap_or_else(|| assetdir.clone());
    let texturedir = dir_attr("texturedir").unwrap_or_else(|| assetdir.clone());
    let rewrite = |node: roxmltree::Node<'_, '_>, attr: &str, value: &str| -> Option<String> {
        if attr != "file" {
            return None;
        }
        let dir = match node.tag_name().name() {
            "mesh" | "skin" => &meshdir,
            "texture" | "hfield" => &texturedir,
            _ => &assetdir,
        };
        let p = Path::new(value);
        Some(if p.is_absolute() {
            value.to_string()
        } else {
            dir.join(p).display().to_string()
        })
    };
    if root.children().any(|n| n.has_tag_name("keyframe")) {
        return Err(TwinError::Mjcf { source_name: path_s, message: "<keyframe> sections cannot be merged into a scene (its qpos size changes); remove it".into() });
    }
    let model = ObjectModel {
        name: cfg.root_body.clone(),
        root_body: cfg.root_body.clone(),
        worldbody_xml: section_children(root, "worldbody", &rewrite),
        asset_xml: section_children(root, "asset", &rewrite),
        contact_xml: section_children(root, "contact", &rewrite),
        default_xml: section_children(root, "default", &rewrite),
        parts: cfg
            .parts
            .iter()
            .map(|p| PartSpec {
                name: p.name.clone(),
                body: p.body.clone(),
                joint: p.joint.clone(),
                // Filled in from the compiled model by the twin.
                joint_type: JointType::Revolute,
                closed: 0.0,
                open: 0.0,
            })
            .collect(),
    };
    let extra = ["equality", "tendon", "actuator", "sensor"]
        .iter()
        .map(|s| (s, section_children(root, s, &rewrite)))
        .filter(|(_, b)| !b.trim().is_empty())
        .map(|(s, b)| format!("<{s}>\n{b}</{s}>\n"))
        .collect::<String>();
    Ok((model, extra))
}

/// Load an object from a URDF file (PartNet-Mobility's layout included), converted to MJCF by
/// `flowbot_objects::urdf`. Errors name the config field: `object.joint` (unknown, fixed, no range),
/// `object.path` (what is wrong in the file or its meshes).
fn load_urdf_object(cfg: &UrdfObjectConfig) -> Result<ObjectModel> {
    use flowbot_objects::urdf::{UrdfError, UrdfOptions, UrdfPart, urdf_object};
    let options = UrdfOptions {
        name: cfg.name.clone(),
        scale: cfg.scale,
        pose: cfg.pose,
        parts: vec![UrdfPart {
            name: cfg.part.clone(),
            joint: cfg.joint.clone(),
        }],
        ..UrdfOptions::default()
    };
    urdf_object(&cfg.path, &options).map_err(|e| match e {
        UrdfError::UnknownJoint { path, name, known } => TwinError::UnknownName {
            kind: "joint",
            name,
            context: format!("object.joint of URDF {}", path.display()),
            known: if known.is_empty() {
                "(no movable joints)".into()
            } else {
                known.join(", ")
            },
        },
        e @ (UrdfError::FixedJoint { .. }
        | UrdfError::NoRange { .. }
        | UrdfError::EmptyRange { .. }) => {
            TwinError::config("object.joint", &cfg.joint, e.to_string())
        }
        UrdfError::InvalidOption {
            field,
            value,
            reason,
        } => TwinError::config(format!("object.{field}"), value, reason),
        e => TwinError::config("object.path", cfg.path.display(), e.to_string()),
    })
}

/// Assemble the scene described by `cfg` into MJCF text.
pub fn assemble(cfg: &SceneConfig) -> Result<AssembledScene> {
    cfg.validate()?;
    let robot_text = flowbot_robots::sawyer::MJCF;
    let robot_doc = Document::parse(robot_text).map_err(|e| TwinError::Mjcf {
        source_name: "robots/sawyer/sawyer.xml".into(),
        message: format!("XML parse error: {e}"),
    })?;
    let rroot = robot_doc.root_element();
    let robot = |sec: &str| section_children(rroot, sec, &no_rewrite);

    let (object, object_extra) = match &cfg.object {
        ObjectConfig::Cabinet(p) => (
            p.build()
                .map_err(|e| TwinError::config(format!("object.{}", e.field), e.value, e.reason))?,
            String::new(),
        ),
        ObjectConfig::Mjcf(m) => load_mjcf_object(m)?,
        ObjectConfig::Urdf(u) => (load_urdf_object(u)?, String::new()),
        ObjectConfig::Benchmark(b) => (
            flowbot_objects::benchmark::instance_placed(&b.id, b.placement)
                .map_err(|e| TwinError::config("object.id", &b.id, e.to_string()))?
                .model,
            String::new(),
        ),
    };
    let p = &cfg.physics;
    let c = &cfg.camera;
    let (xa, ya) = camera_axes(c.position_m, c.look_at_m);
    let fovy_deg = 2.0 * (c.height_px as f64 / 2.0 / c.fy_px).atan().to_degrees();
    let v3 = |v: [f64; 3]| format!("{} {} {}", v[0], v[1], v[2]);

    let mut x = String::new();
    x += "<mujoco model=\"flowbot_scene\">\n";
    x += "  <!-- Assembled by flowbot-twin: robots/sawyer/sawyer.xml + the object + camera and lights. -->\n";
    x += "  <compiler angle=\"radian\" autolimits=\"true\"/>\n";
    x += &format!(
        "  <option timestep=\"{}\" integrator=\"{}\" solver=\"Newton\" iterations=\"{}\" tolerance=\"{}\" cone=\"{}\" impratio=\"{}\">\n    <flag autoreset=\"disable\"/>\n  </option>\n",
        p.timestep_s, p.integrator, p.solver_iterations, p.solver_tolerance, p.cone, p.impratio
    );
    x += "  <visual><headlight ambient=\"0.3 0.3 0.3\" diffuse=\"0.5 0.5 0.5\"/></visual>\n";
    x += "  <default>\n";
    x += &robot("default");
    x += &object.default_xml;
    x += "  </default>\n";
    x += "  <asset>\n    <texture name=\"grid\" type=\"2d\" builtin=\"checker\" width=\"256\" height=\"256\" rgb1=\"0.35 0.37 0.4\" rgb2=\"0.3 0.32 0.35\"/>\n    <material name=\"floor\" texture=\"grid\" texrepeat=\"8 8\"/>\n";
    x += &robot("asset");
    x += &object.asset_xml;
    x += "  </asset>\n";
    x += "  <worldbody>\n";
    x += "    <geom name=\"floor\" type=\"plane\" size=\"4 4 0.05\" material=\"floor\" contype=\"1\" conaffinity=\"3\"/>\n";
    x += "    <light name=\"key\" pos=\"0.5 -1 3\" dir=\"0 0.3 -1\" directional=\"true\" diffuse=\"0.7 0.7 0.7\"/>\n";
    x += "    <light name=\"fill\" pos=\"1 1.5 2.5\" dir=\"0 -0.5 -1\" directional=\"true\" diffuse=\"0.3 0.3 0.3\"/>\n";
    x += &format!(
        "    <camera name=\"{}\" pos=\"{}\" xyaxes=\"{} {}\" fovy=\"{}\"/>\n",
        escape(&c.name),
        v3(c.position_m),
        v3(xa),
        v3(ya),
        fovy_deg
    );
    x += &robot("worldbody");
    x += &object.worldbody_xml;
    x += "  </worldbody>\n";
    for sec in ["contact", "equality", "tendon", "actuator", "sensor"] {
        let r = robot(sec);
        let o = if sec == "contact" {
            object.contact_xml.clone()
        } else {
            String::new()
        };
        if !(r.trim().is_empty() && o.trim().is_empty()) {
            x += &format!("  <{sec}>\n{r}{o}  </{sec}>\n");
        }
    }
    x += &object_extra;
    x += "  <custom>\n";
    x += &robot("custom");
    x += "  </custom>\n";
    x += "</mujoco>\n";
    Ok(AssembledScene { xml: x, object })
}
