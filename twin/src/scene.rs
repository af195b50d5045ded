//! Scene assembly: floor, lights, the robot, one articulated object and the depth camera, merged
//! into one self-contained MJCF text.

use std::collections::HashMap;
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

/// Most levels of nested `<include>` files.
pub const MAX_INCLUDE_DEPTH: usize = 16;
/// Largest MJCF text after inlining the includes [bytes] (64 MiB): a file that includes another
/// many times, which includes another many times, grows exponentially.
pub const MAX_EXPANDED_BYTES: usize = 64 << 20;
/// Most nested elements of a user's MJCF object file, `<mujoco>` counted as 1 (MuJoCo's XML
/// reader stops at 500 levels, and the object's bodies keep their depth in the scene).
pub const MAX_MJCF_NESTING: usize = 495;

/// `text` (the MJCF file `path`) with every `<include file="…"/>` replaced by the children of the
/// included file's `<mujoco>` root, recursively; with `body_only`, only the children of `text`'s
/// own `<mujoco>` root (an included file). Included paths are relative to the including file's
/// folder. Every file is parsed once as written (never the expanded text). A missing or
/// unreadable file, a malformed one, a cycle, more than [`MAX_INCLUDE_DEPTH`] levels or more than
/// [`MAX_EXPANDED_BYTES`] of text is an error naming the including file, the line of the include
/// and the resolved path.
fn expand_includes(
    text: &str,
    path: &Path,
    stack: &mut Vec<PathBuf>,
    cache: &mut HashMap<PathBuf, String>,
    body_only: bool,
) -> Result<String> {
    let path_s = path.display().to_string();
    let doc = parse_mjcf(text, &path_s)?;
    let root = doc.root_element();
    let (lo, hi) = if body_only {
        if !root.has_tag_name("mujoco") {
            return Err(TwinError::Mjcf {
                source_name: path_s,
                message: format!(
                    "root element is <{}>; an included file's root must be <mujoco>",
                    root.tag_name().name()
                ),
            });
        }
        match (root.first_child(), root.last_child()) {
            (Some(a), Some(b)) => (a.range().start, b.range().end),
            _ => return Ok(String::new()),
        }
    } else {
        (0, text.len())
    };
    let includes: Vec<roxmltree::Node<'_, '_>> = root
        .descendants()
        .filter(|n| n.has_tag_name("include"))
        .collect();
    if includes.is_empty() {
        return Ok(text[lo..hi].to_string());
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    // Line numbers from one index of the line breaks (`text_pos_at` scans from the start).
    let newlines: Vec<usize> = text
        .bytes()
        .enumerate()
        .filter(|(_, b)| *b == b'\n')
        .map(|(i, _)| i)
        .collect();
    let mut out = String::with_capacity(hi - lo);
    let mut at = lo;
    for inc in includes {
        let start = inc.range().start;
        let line = newlines.partition_point(|&p| p < start) + 1;
        let err = |message: String| TwinError::Mjcf {
            source_name: format!("{path_s}:{line}"),
            message,
        };
        let file = inc
            .attribute("file")
            .ok_or_else(|| err("<include> lacks its 'file' attribute".into()))?;
        let resolved = std::path::absolute(dir.join(file)).unwrap_or_else(|_| dir.join(file));
        if stack.len() >= MAX_INCLUDE_DEPTH {
            return Err(err(format!(
                "<include file=\"{file}\">: more than {MAX_INCLUDE_DEPTH} levels of nested includes"
            )));
        }
        if stack.contains(&resolved) {
            return Err(err(format!(
                "<include file=\"{file}\">: {} includes itself (through {})",
                resolved.display(),
                stack
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(" → ")
            )));
        }
        // A file expanded once expands the same everywhere (its includes are relative to it, and
        // a cycle through it would have been found then).
        if !cache.contains_key(&resolved) {
            let inner_text = std::fs::read_to_string(&resolved).map_err(|e| {
                err(format!(
                    "<include file=\"{file}\">: cannot read {}: {e}",
                    resolved.display()
                ))
            })?;
            stack.push(resolved.clone());
            let body = expand_includes(&inner_text, &resolved, stack, cache, true)?;
            stack.pop();
            cache.insert(resolved.clone(), body);
        }
        let body = cache.get(&resolved).map(String::as_str).unwrap_or("");
        let r = inc.range();
        out.push_str(&text[at..r.start]);
        out.push_str(body);
        at = r.end;
        if out.len() > MAX_EXPANDED_BYTES {
            return Err(err(format!(
                "<include file=\"{file}\">: the includes expand to more than {} MiB of MJCF",
                MAX_EXPANDED_BYTES >> 20
            )));
        }
    }
    out.push_str(&text[at..hi]);
    Ok(out)
}

/// Parse MJCF text from `source_name`, refusing more than [`MAX_MJCF_NESTING`] levels of nested
/// elements before the (recursive) XML parser sees them.
fn parse_mjcf<'t>(text: &'t str, source_name: &str) -> Result<Document<'t>> {
    let depth = flowbot_objects::xml_depth::nesting_bound(text);
    if depth > MAX_MJCF_NESTING {
        return Err(TwinError::Mjcf {
            source_name: source_name.to_string(),
            message: format!(
                "elements nest {depth} levels deep; at most {MAX_MJCF_NESTING} are supported"
            ),
        });
    }
    Document::parse(text).map_err(|e| TwinError::Mjcf {
        source_name: source_name.to_string(),
        message: format!("XML parse error: {e}"),
    })
}

/// Load an object from a user's MJCF file: its sections, with asset paths made absolute and
/// `<include>`s inlined.
fn load_mjcf_object(cfg: &MjcfObjectConfig) -> Result<(ObjectModel, String)> {
    let abs = std::path::absolute(&cfg.path).unwrap_or_else(|_| cfg.path.clone());
    let path_s = abs.display().to_string();
    let raw = std::fs::read_to_string(&abs).map_err(|e| {
        TwinError::config(
            "object.path",
            &path_s,
            format!("cannot read the MJCF file: {e}"),
        )
    })?;
    let text = expand_includes(
        &raw,
        &abs,
        &mut vec![abs.clone()],
        &mut HashMap::new(),
        false,
    )?;
    let doc = parse_mjcf(&text, &path_s)?;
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
    let base_dir = abs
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
    let abs = std::path::absolute(&cfg.path).unwrap_or_else(|_| cfg.path.clone());
    urdf_object(&abs, &options).map_err(|e| match e {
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
        | UrdfError::EmptyRange { .. }
        | UrdfError::ImplausibleRange { .. }) => {
            TwinError::config("object.joint", &cfg.joint, e.to_string())
        }
        UrdfError::InvalidOption {
            field,
            value,
            reason,
        } => TwinError::config(format!("object.{field}"), value, reason),
        e => TwinError::config("object.path", abs.display(), e.to_string()),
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
