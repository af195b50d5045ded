//! "Bring your own object": articulated objects from URDF files, PartNet-Mobility's
//! `mobility.urdf` (next to its `textured_objs/*.obj`) included, converted into an
//! [`ObjectModel`] (MJCF fragments).
//!
//! Conversion rules:
//!
//! * every link becomes a body nested in its parent link's body; the joint origin (`xyz`, and `rpy`
//!   as fixed-axis roll-pitch-yaw, R = Rz(y)·Ry(p)·Rx(r)) is the body's `pos` / `quat`;
//! * `revolute` → hinge with its `<limit>` as range, `continuous` → hinge without range,
//!   `prismatic` → slide with range, `fixed` → a rigid child body (no joint); `floating` and
//!   `planar` joints are refused. `<dynamics damping friction>` become `damping` / `frictionloss`;
//!   without them, hinges get [`DEFAULT_HINGE_DAMPING`] / [`DEFAULT_HINGE_FRICTIONLOSS`] and slides
//!   [`DEFAULT_SLIDE_DAMPING`] / [`DEFAULT_SLIDE_FRICTIONLOSS`] (the built-in cabinet's values), so
//!   parts stay where they are put;
//! * `<box>`, `<cylinder>`, `<sphere>` become primitive geoms, `<mesh>` (OBJ, STL or MSH) a
//!   `<mesh>` asset with an absolute file path and its `scale`. A collision element identical to a
//!   visual one (PartNet's layout) becomes one visible, colliding geom; other collision elements are
//!   hidden colliding geoms (group 3), other visual elements visible, massless, non-colliding geoms
//!   (group 2);
//! * `<inertial>` becomes `<inertial>`; without it MuJoCo computes mass and inertia from the
//!   collision geoms: primitives with a volume density, meshes as shells with a surface density
//!   (robust for PartNet's open, non-watertight meshes). A link with neither gets a tiny inertial
//!   ([`FALLBACK_MASS_KG`]) so MuJoCo accepts it as a moving body;
//! * contacts between the object's own bodies are excluded by the geoms' bit masks (contype 0,
//!   conaffinity 3: parts resting on the base do not jitter); the object collides with the robot
//!   (contype 2) and the floor (contype 1);
//! * every MJCF name is prefixed with `{name}/`: link `L` → body `{name}/L`, joint `J` → joint
//!   `{name}/J`; the object's root body `{name}` carries the base pose.
//!
//! Mesh file names are resolved against the URDF's folder; `package://pkg/rest` is looked up as
//! `pkg/rest` in the URDF's folder and its ancestors, `file://` is stripped.

// The error names file, line, element, attribute, value and link or joint as typed fields; it is
// built only on the (cold) failure path of a one-off file conversion, so its size does not matter.
#![allow(clippy::result_large_err)]

use std::collections::{HashMap, HashSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use roxmltree::{Document, Node};

use crate::model::{JointType, ObjectModel, PartSpec, Pose};

/// Hinge damping when the URDF gives no `<dynamics>` [N·m·s/rad].
pub const DEFAULT_HINGE_DAMPING: f64 = 0.5;
/// Hinge friction loss when the URDF gives no `<dynamics>` [N·m].
pub const DEFAULT_HINGE_FRICTIONLOSS: f64 = 0.2;
/// Slide damping when the URDF gives no `<dynamics>` [N·s/m].
pub const DEFAULT_SLIDE_DAMPING: f64 = 2.0;
/// Slide friction loss when the URDF gives no `<dynamics>` [N].
pub const DEFAULT_SLIDE_FRICTIONLOSS: f64 = 1.0;
/// Mass given to a link with neither `<inertial>` nor collision geometry [kg].
pub const FALLBACK_MASS_KG: f64 = 1e-3;
/// Most `<link>` elements a URDF file may hold (PartNet-Mobility objects have at most a few dozen);
/// a larger file is refused before its links are read.
pub const MAX_LINKS: usize = 1000;
/// Most `<joint>` elements a URDF file may hold (a tree of [`MAX_LINKS`] links has one fewer).
pub const MAX_JOINTS: usize = 1000;
/// Most links on one path from the root link (the depth of the body tree): MuJoCo's XML reader
/// nests at most 500 elements, and the scene puts the object's root three levels deep (a chain of
/// 495 links compiles, one of 497 does not).
pub const MAX_DEPTH: usize = 490;
/// Most levels of nested XML elements in a URDF file (`<robot>`, `<link>`, `<visual>`,
/// `<geometry>`, `<mesh>` is 5).
pub const MAX_NESTING: usize = 64;
/// Smallest and largest uniform scale of the conversion ([`UrdfOptions::scale`]): below 0.05 the
/// inertias of PartNet's shell meshes underflow MuJoCo's minimum, above 20 an object is tens of
/// metres large.
pub const SCALE_RANGE: (f64, f64) = (0.05, 20.0);

/// What can go wrong reading or converting a URDF. Every variant names the file and, where it
/// applies, the line, the link or joint, and the attribute.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UrdfError {
    /// The file could not be read.
    #[error("URDF {}: cannot read: {message}", .path.display())]
    Read {
        /// URDF file.
        path: PathBuf,
        /// Operating-system message.
        message: String,
    },
    /// The file is not well-formed XML.
    #[error("URDF {}:{line}:{column}: malformed XML: {message}", .path.display())]
    Xml {
        /// URDF file.
        path: PathBuf,
        /// Line (1-based).
        line: u32,
        /// Column (1-based).
        column: u32,
        /// Parser message.
        message: String,
    },
    /// The root element is not `<robot>`.
    #[error("URDF {}: root element is <{found}>, expected <robot>", .path.display())]
    NotUrdf {
        /// URDF file.
        path: PathBuf,
        /// The root element's tag.
        found: String,
    },
    /// A required attribute or child element is absent.
    #[error("URDF {}:{line}: <{element}> in {context} lacks '{attribute}'", .path.display())]
    Missing {
        /// URDF file.
        path: PathBuf,
        /// Line of the element.
        line: u32,
        /// Element tag.
        element: String,
        /// Missing attribute (or `<child>` element).
        attribute: String,
        /// Enclosing link or joint (or "robot").
        context: String,
    },
    /// An attribute value cannot be used (not a number, wrong count, unknown keyword).
    #[error("URDF {}:{line}: <{element} {attribute}=\"{value}\"> in {context}: {reason}", .path.display())]
    BadValue {
        /// URDF file.
        path: PathBuf,
        /// Line of the element.
        line: u32,
        /// Element tag.
        element: String,
        /// Attribute name.
        attribute: String,
        /// The value as written.
        value: String,
        /// Enclosing link or joint.
        context: String,
        /// What is wrong.
        reason: String,
    },
    /// A number is NaN or infinite.
    #[error("URDF {}:{line}: <{element} {attribute}=\"{value}\"> in {context}: not a finite number", .path.display())]
    NotFinite {
        /// URDF file.
        path: PathBuf,
        /// Line of the element.
        line: u32,
        /// Element tag.
        element: String,
        /// Attribute name.
        attribute: String,
        /// The value as written.
        value: String,
        /// Enclosing link or joint.
        context: String,
    },
    /// A mesh file referenced by a link does not exist.
    #[error("URDF {}:{line}: link '{link}' references the mesh '{filename}', but {} does not exist", .path.display(), .resolved.display())]
    MissingMesh {
        /// URDF file.
        path: PathBuf,
        /// Line of the `<mesh>` element.
        line: u32,
        /// The link that references it.
        link: String,
        /// The `filename` attribute as written.
        filename: String,
        /// The path it was resolved to.
        resolved: PathBuf,
    },
    /// A geometry the converter (or MuJoCo) cannot represent.
    #[error("URDF {}:{line}: link '{link}': unsupported geometry <{kind}>: {reason}", .path.display())]
    UnsupportedGeometry {
        /// URDF file.
        path: PathBuf,
        /// Line of the geometry element.
        line: u32,
        /// The link.
        link: String,
        /// Geometry tag (or mesh file extension).
        kind: String,
        /// What is supported instead.
        reason: String,
    },
    /// A joint type the converter does not support (`floating`, `planar`).
    #[error("URDF {}:{line}: joint '{joint}' has type '{kind}'; supported: revolute, continuous, prismatic, fixed", .path.display())]
    UnsupportedJoint {
        /// URDF file.
        path: PathBuf,
        /// Line of the joint.
        line: u32,
        /// Joint name.
        joint: String,
        /// Its type.
        kind: String,
    },
    /// A joint names a parent or child link that is not defined.
    #[error("URDF {}:{line}: joint '{joint}' names the {role} link '{link}', which is not defined", .path.display())]
    UnknownLink {
        /// URDF file.
        path: PathBuf,
        /// Line of the joint.
        line: u32,
        /// Joint name.
        joint: String,
        /// "parent" or "child".
        role: &'static str,
        /// The missing link.
        link: String,
    },
    /// The links do not form one tree (duplicate names, several roots, two parents, cycles).
    #[error("URDF {}: {message}", .path.display())]
    Tree {
        /// URDF file.
        path: PathBuf,
        /// What is wrong, naming the links or joints.
        message: String,
    },
    /// The joint to actuate is not in the file.
    #[error("URDF {}: unknown joint '{name}'; movable joints: {}", .path.display(), list(.known))]
    UnknownJoint {
        /// URDF file.
        path: PathBuf,
        /// The requested name.
        name: String,
        /// The file's movable joints.
        known: Vec<String>,
    },
    /// The joint to actuate is fixed.
    #[error("URDF {}: joint '{name}' is fixed and cannot be actuated; movable joints: {}", .path.display(), list(.known))]
    FixedJoint {
        /// URDF file.
        path: PathBuf,
        /// Joint name.
        name: String,
        /// The file's movable joints.
        known: Vec<String>,
    },
    /// The joint to actuate has no range (continuous, or no `<limit>`), so it has no closed and
    /// open state.
    #[error("URDF {}: joint '{name}' is {kind} without a range, so it has no closed and open state; actuate a revolute or prismatic joint with a <limit>", .path.display())]
    NoRange {
        /// URDF file.
        path: PathBuf,
        /// Joint name.
        name: String,
        /// Its type.
        kind: UrdfJointType,
    },
    /// The joint to actuate has `lower == upper`.
    #[error("URDF {}: joint '{name}' has an empty range [{lower}, {upper}]; closed and open would coincide", .path.display())]
    EmptyRange {
        /// URDF file.
        path: PathBuf,
        /// Joint name.
        name: String,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// The file holds more links or joints than the converter accepts, or its tree is too deep.
    #[error("URDF {}: {count} {what}; at most {max} are supported", .path.display())]
    TooLarge {
        /// URDF file.
        path: PathBuf,
        /// What was counted: `<link> elements`, `<joint> elements`, or `links on one path from the root`.
        what: &'static str,
        /// How many the file holds.
        count: usize,
        /// The limit ([`MAX_LINKS`], [`MAX_JOINTS`], [`MAX_DEPTH`]).
        max: usize,
    },
    /// The joint to actuate has a range no articulated object has ([`crate::model::implausible_range`]).
    #[error("URDF {}: joint '{name}' has the range [{lower}, {upper}] (after scaling): {reason}", .path.display())]
    ImplausibleRange {
        /// URDF file.
        path: PathBuf,
        /// Joint name.
        name: String,
        /// Lower limit, scaled [rad] or [m].
        lower: f64,
        /// Upper limit, scaled [rad] or [m].
        upper: f64,
        /// The allowed range.
        reason: &'static str,
    },
    /// A conversion option is outside its domain.
    #[error("URDF options: '{field}' = {value}: {reason}")]
    InvalidOption {
        /// Option name (`scale`, `pose.yaw_rad`, …).
        field: String,
        /// The value, printed.
        value: String,
        /// Why it is invalid.
        reason: String,
    },
}

fn list(v: &[String]) -> String {
    if v.is_empty() {
        "(none)".into()
    } else {
        v.join(", ")
    }
}

/// Joint types of a URDF file that the converter reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UrdfJointType {
    /// Hinge with a range.
    Revolute,
    /// Hinge without a range.
    Continuous,
    /// Slide with a range.
    Prismatic,
    /// Rigid connection.
    Fixed,
}

impl std::fmt::Display for UrdfJointType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            UrdfJointType::Revolute => "revolute",
            UrdfJointType::Continuous => "continuous",
            UrdfJointType::Prismatic => "prismatic",
            UrdfJointType::Fixed => "fixed",
        })
    }
}

/// A joint that can move (revolute, continuous or prismatic), as a CLI lists it.
#[derive(Debug, Clone, PartialEq)]
pub struct MovableJoint {
    /// URDF joint name.
    pub name: String,
    /// Its type.
    pub joint_type: UrdfJointType,
    /// `(lower, upper)` of its `<limit>` in the file's units ([rad] or [m], unscaled); `None` for
    /// continuous joints and joints without `<limit>`.
    pub range: Option<(f64, f64)>,
    /// Parent link.
    pub parent: String,
    /// Child link (the part that moves).
    pub child: String,
}

impl std::fmt::Display for MovableJoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} ({}", self.name, self.joint_type)?;
        match self.range {
            Some((lo, hi)) => write!(f, ", range [{lo}, {hi}]")?,
            None => write!(f, ", no range")?,
        }
        write!(f, "): {} -> {}", self.parent, self.child)
    }
}

/// One joint to actuate: a part of the object.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfPart {
    /// Short part name, unique within the object (what a task names).
    pub name: String,
    /// URDF joint that moves it (revolute or prismatic with a `<limit>`).
    pub joint: String,
}

/// Options of the URDF → MJCF conversion.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfOptions {
    /// Instance name: every MJCF name is prefixed with `{name}/`; the root body is `{name}`.
    pub name: String,
    /// Uniform scale of the geometry: positions, primitive sizes, mesh scales and prismatic ranges,
    /// within [`SCALE_RANGE`] (0.05 … 20, no unit). Masses of given `<inertial>`s scale with
    /// scale³, their inertia with scale⁵.
    pub scale: f64,
    /// Placement of the URDF's root link in the world.
    pub pose: Pose,
    /// Joints to actuate, each a part.
    pub parts: Vec<UrdfPart>,
    /// Volume density of primitive collision geoms without `<inertial>` [kg/m³].
    pub density_kg_m3: f64,
    /// Surface density of mesh collision geoms without `<inertial>` [kg/m²] (meshes are weighed as
    /// shells: 5 kg/m² is an 18 mm panel of 550 kg/m³ counted on both faces).
    pub mesh_surface_density_kg_m2: f64,
}

impl Default for UrdfOptions {
    /// Name "object", scale 1, placed where the built-in cabinet stands, no parts, wood-like
    /// densities.
    fn default() -> Self {
        UrdfOptions {
            name: "object".into(),
            scale: 1.0,
            pose: crate::CabinetParams::default().pose,
            parts: Vec::new(),
            density_kg_m3: 600.0,
            mesh_surface_density_kg_m2: 5.0,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Origin {
    xyz: [f64; 3],
    rpy: [f64; 3],
}

const IDENTITY: Origin = Origin {
    xyz: [0.0; 3],
    rpy: [0.0; 3],
};

#[derive(Debug, Clone, PartialEq)]
enum Geometry {
    Box([f64; 3]),
    Cylinder { radius: f64, length: f64 },
    Sphere(f64),
    Mesh { filename: String, scale: [f64; 3] },
}

#[derive(Debug, Clone, PartialEq)]
struct Shape {
    origin: Origin,
    geometry: Geometry,
    rgba: Option<[f64; 4]>,
    line: u32,
}

#[derive(Debug, Clone, PartialEq)]
struct Inertial {
    origin: Origin,
    mass: f64,
    /// ixx, iyy, izz, ixy, ixz, iyz (MuJoCo's `fullinertia` order).
    inertia: [f64; 6],
}

#[derive(Debug, Clone, PartialEq)]
struct Link {
    name: String,
    inertial: Option<Inertial>,
    visuals: Vec<Shape>,
    collisions: Vec<Shape>,
}

#[derive(Debug, Clone, PartialEq)]
struct Joint {
    name: String,
    kind: UrdfJointType,
    parent: usize,
    child: usize,
    origin: Origin,
    axis: [f64; 3],
    limit: Option<(f64, f64)>,
    damping: Option<f64>,
    friction: Option<f64>,
}

/// A parsed URDF file: links, joints and where its meshes are looked up.
#[derive(Debug, Clone, PartialEq)]
pub struct Urdf {
    /// The `<robot name>`.
    pub name: String,
    /// The file (absolute), named in errors.
    pub path: PathBuf,
    /// Folder mesh file names are resolved against.
    pub base_dir: PathBuf,
    links: Vec<Link>,
    joints: Vec<Joint>,
    root: usize,
}

/// Read and parse a URDF file.
pub fn load_urdf(path: &Path) -> Result<Urdf, UrdfError> {
    let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let text = std::fs::read_to_string(&abs).map_err(|e| UrdfError::Read {
        path: abs.clone(),
        message: e.to_string(),
    })?;
    parse_urdf(&text, &abs)
}

/// Parse URDF text; `path` names the file in errors and its folder resolves mesh file names.
pub fn parse_urdf(text: &str, path: &Path) -> Result<Urdf, UrdfError> {
    // The XML parser recurses per nested element: measure first (a URDF nests about 5 deep).
    let nesting = crate::xml_depth::nesting_bound(text);
    if nesting > MAX_NESTING {
        return Err(UrdfError::TooLarge {
            path: path.to_path_buf(),
            what: "levels of nested XML elements",
            count: nesting,
            max: MAX_NESTING,
        });
    }
    let doc = Document::parse(text).map_err(|e| {
        let p = e.pos();
        UrdfError::Xml {
            path: path.to_path_buf(),
            line: p.row,
            column: p.col,
            message: e.to_string(),
        }
    })?;
    // Line numbers for errors and shapes come from one index of the line breaks: roxmltree's
    // `text_pos_at` scans the text from its start, which made reading a file quadratic.
    let newlines = text
        .bytes()
        .enumerate()
        .filter(|(_, b)| *b == b'\n')
        .map(|(i, _)| i)
        .collect();
    Parser {
        path,
        doc: &doc,
        newlines,
    }
    .robot()
}

/// Read a URDF file and convert it: [`load_urdf`] then [`Urdf::to_object`].
pub fn urdf_object(path: &Path, options: &UrdfOptions) -> Result<ObjectModel, UrdfError> {
    load_urdf(path)?.to_object(options)
}

/// The movable joints of a URDF file, in file order (for a CLI to print).
pub fn list_movable_joints(path: &Path) -> Result<Vec<MovableJoint>, UrdfError> {
    Ok(load_urdf(path)?.movable_joints())
}

struct Parser<'a, 'i> {
    path: &'a Path,
    doc: &'a Document<'i>,
    /// Byte offsets of the text's line breaks, ascending.
    newlines: Vec<usize>,
}

impl<'a, 'i> Parser<'a, 'i> {
    /// Line (1-based) of a node's start: one binary search in the line-break index.
    fn line(&self, n: Node<'_, '_>) -> u32 {
        let start = n.range().start;
        let row = self.newlines.partition_point(|&p| p < start) + 1;
        u32::try_from(row).unwrap_or(u32::MAX)
    }

    fn missing(&self, n: Node<'_, '_>, attribute: &str, context: &str) -> UrdfError {
        UrdfError::Missing {
            path: self.path.to_path_buf(),
            line: self.line(n),
            element: n.tag_name().name().to_string(),
            attribute: attribute.to_string(),
            context: context.to_string(),
        }
    }

    fn bad(&self, n: Node<'_, '_>, attribute: &str, context: &str, reason: &str) -> UrdfError {
        UrdfError::BadValue {
            path: self.path.to_path_buf(),
            line: self.line(n),
            element: n.tag_name().name().to_string(),
            attribute: attribute.to_string(),
            value: n.attribute(attribute).unwrap_or("").to_string(),
            context: context.to_string(),
            reason: reason.to_string(),
        }
    }

    fn required<'n, 'x>(
        &self,
        n: Node<'n, 'x>,
        attribute: &str,
        context: &str,
    ) -> Result<&'n str, UrdfError> {
        n.attribute(attribute)
            .ok_or_else(|| self.missing(n, attribute, context))
    }

    /// `N` whitespace-separated finite numbers, or `None` when the attribute is absent.
    fn numbers<const N: usize>(
        &self,
        n: Node<'_, '_>,
        attribute: &str,
        context: &str,
    ) -> Result<Option<[f64; N]>, UrdfError> {
        let Some(text) = n.attribute(attribute) else {
            return Ok(None);
        };
        let mut out = [0.0; N];
        let mut count = 0;
        for tok in text.split_whitespace() {
            let v: f64 = tok.parse().map_err(|_| {
                self.bad(n, attribute, context, &format!("'{tok}' is not a number"))
            })?;
            if !v.is_finite() {
                return Err(UrdfError::NotFinite {
                    path: self.path.to_path_buf(),
                    line: self.line(n),
                    element: n.tag_name().name().to_string(),
                    attribute: attribute.to_string(),
                    value: text.to_string(),
                    context: context.to_string(),
                });
            }
            if count < N {
                out[count] = v;
            }
            count += 1;
        }
        if count != N {
            let reason = if N == 1 {
                "expected one number".to_string()
            } else {
                format!("expected {N} numbers, found {count}")
            };
            return Err(self.bad(n, attribute, context, &reason));
        }
        Ok(Some(out))
    }

    fn number(
        &self,
        n: Node<'_, '_>,
        attribute: &str,
        context: &str,
    ) -> Result<Option<f64>, UrdfError> {
        Ok(self.numbers::<1>(n, attribute, context)?.map(|v| v[0]))
    }

    fn child<'n, 'x>(n: Node<'n, 'x>, tag: &str) -> Option<Node<'n, 'x>> {
        n.children().find(|c| c.has_tag_name(tag))
    }

    fn origin(&self, parent: Node<'_, '_>, context: &str) -> Result<Origin, UrdfError> {
        let Some(o) = Self::child(parent, "origin") else {
            return Ok(IDENTITY);
        };
        Ok(Origin {
            xyz: self.numbers(o, "xyz", context)?.unwrap_or([0.0; 3]),
            rpy: self.numbers(o, "rpy", context)?.unwrap_or([0.0; 3]),
        })
    }

    fn rgba(&self, color: Node<'_, '_>, context: &str) -> Result<Option<[f64; 4]>, UrdfError> {
        self.numbers::<4>(color, "rgba", context)
    }

    fn robot(&self) -> Result<Urdf, UrdfError> {
        let root = self.doc.root_element();
        if !root.has_tag_name("robot") {
            return Err(UrdfError::NotUrdf {
                path: self.path.to_path_buf(),
                found: root.tag_name().name().to_string(),
            });
        }
        let name = root.attribute("name").unwrap_or("robot").to_string();
        // Named materials at the top level.
        let mut materials: HashMap<String, [f64; 4]> = HashMap::new();
        for m in root.children().filter(|c| c.has_tag_name("material")) {
            if let (Some(n), Some(c)) = (m.attribute("name"), Self::child(m, "color"))
                && let Some(rgba) = self.rgba(c, &format!("material '{n}'"))?
            {
                materials.insert(n.to_string(), rgba);
            }
        }
        // Bounded before anything is read: the conversion and MuJoCo's compile grow with the
        // number of bodies, and a deep chain nests as deep in the MJCF.
        for (tag, what, max) in [
            ("link", "<link> elements", MAX_LINKS),
            ("joint", "<joint> elements", MAX_JOINTS),
        ] {
            let count = root.children().filter(|c| c.has_tag_name(tag)).count();
            if count > max {
                return Err(UrdfError::TooLarge {
                    path: self.path.to_path_buf(),
                    what,
                    count,
                    max,
                });
            }
        }
        let mut links = Vec::new();
        let mut link_index: HashMap<String, (usize, u32)> = HashMap::new();
        for l in root.children().filter(|c| c.has_tag_name("link")) {
            let lname = self.required(l, "name", "robot")?.to_string();
            if let Some((_, first)) = link_index.get(&lname) {
                return Err(UrdfError::Tree {
                    path: self.path.to_path_buf(),
                    message: format!(
                        "link '{lname}' is defined twice (lines {first} and {})",
                        self.line(l)
                    ),
                });
            }
            link_index.insert(lname.clone(), (links.len(), self.line(l)));
            links.push(self.link(l, lname, &materials)?);
        }
        let mut joints = Vec::new();
        let mut joint_names: HashMap<String, u32> = HashMap::new();
        let mut parent_of: HashMap<usize, String> = HashMap::new();
        for j in root.children().filter(|c| c.has_tag_name("joint")) {
            let jname = self.required(j, "name", "robot")?.to_string();
            let ctx = format!("joint '{jname}'");
            if let Some(first) = joint_names.get(&jname) {
                return Err(UrdfError::Tree {
                    path: self.path.to_path_buf(),
                    message: format!(
                        "joint '{jname}' is defined twice (lines {first} and {})",
                        self.line(j)
                    ),
                });
            }
            joint_names.insert(jname.clone(), self.line(j));
            let kind = match self.required(j, "type", &ctx)? {
                "revolute" => UrdfJointType::Revolute,
                "continuous" => UrdfJointType::Continuous,
                "prismatic" => UrdfJointType::Prismatic,
                "fixed" => UrdfJointType::Fixed,
                k @ ("floating" | "planar") => {
                    return Err(UrdfError::UnsupportedJoint {
                        path: self.path.to_path_buf(),
                        line: self.line(j),
                        joint: jname,
                        kind: k.to_string(),
                    });
                }
                _ => {
                    return Err(self.bad(
                        j,
                        "type",
                        &ctx,
                        "expected revolute, continuous, prismatic, fixed, floating or planar",
                    ));
                }
            };
            let end = |role: &'static str| -> Result<usize, UrdfError> {
                let e = Self::child(j, role).ok_or_else(|| self.missing(j, role, &ctx))?;
                let lname = self.required(e, "link", &ctx)?;
                link_index
                    .get(lname)
                    .map(|(i, _)| *i)
                    .ok_or_else(|| UrdfError::UnknownLink {
                        path: self.path.to_path_buf(),
                        line: self.line(j),
                        joint: jname.clone(),
                        role,
                        link: lname.to_string(),
                    })
            };
            let parent = end("parent")?;
            let child = end("child")?;
            if let Some(other) = parent_of.insert(child, jname.clone()) {
                return Err(UrdfError::Tree {
                    path: self.path.to_path_buf(),
                    message: format!(
                        "link '{}' is the child of two joints ('{other}' and '{jname}')",
                        links[child].name
                    ),
                });
            }
            let origin = self.origin(j, &ctx)?;
            let mut axis = [1.0, 0.0, 0.0];
            if let Some(a) = Self::child(j, "axis")
                && let Some(v) = self.numbers::<3>(a, "xyz", &ctx)?
            {
                let norm = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                if kind != UrdfJointType::Fixed && norm < 1e-9 {
                    return Err(self.bad(a, "xyz", &ctx, "the axis has zero length"));
                }
                if norm >= 1e-9 {
                    axis = [v[0] / norm, v[1] / norm, v[2] / norm];
                }
            }
            let mut limit = None;
            if let Some(l) = Self::child(j, "limit")
                && matches!(kind, UrdfJointType::Revolute | UrdfJointType::Prismatic)
            {
                let lower = self.number(l, "lower", &ctx)?.unwrap_or(0.0);
                let upper = self.number(l, "upper", &ctx)?.unwrap_or(0.0);
                if lower > upper {
                    return Err(self.bad(
                        l,
                        "upper",
                        &ctx,
                        &format!("below the lower limit {lower}"),
                    ));
                }
                limit = Some((lower, upper));
            }
            let (mut damping, mut friction) = (None, None);
            if let Some(d) = Self::child(j, "dynamics") {
                damping = self.number(d, "damping", &ctx)?;
                friction = self.number(d, "friction", &ctx)?;
                for (attr, v) in [("damping", damping), ("friction", friction)] {
                    if v.is_some_and(|v| v < 0.0) {
                        return Err(self.bad(d, attr, &ctx, "must not be negative"));
                    }
                }
            }
            joints.push(Joint {
                name: jname,
                kind,
                parent,
                child,
                origin,
                axis,
                limit,
                damping,
                friction,
            });
        }
        let roots: Vec<usize> = (0..links.len())
            .filter(|i| !parent_of.contains_key(i))
            .collect();
        if roots.len() != 1 {
            let names: Vec<String> = roots.iter().map(|&i| links[i].name.clone()).collect();
            return Err(UrdfError::Tree {
                path: self.path.to_path_buf(),
                message: if links.is_empty() {
                    "no <link> elements".into()
                } else if roots.is_empty() {
                    "every link is some joint's child: the joints form a cycle".into()
                } else {
                    format!(
                        "the links form {} trees, not one (roots: {}); connect them with fixed joints",
                        roots.len(),
                        names.join(", ")
                    )
                },
            });
        }
        let urdf = Urdf {
            name,
            path: self.path.to_path_buf(),
            base_dir: self
                .path
                .parent()
                .map(Path::to_path_buf)
                .unwrap_or_else(|| PathBuf::from(".")),
            links,
            joints,
            root: roots[0],
        };
        let reached = urdf.subtree_order().len();
        if reached != urdf.links.len() {
            let order: HashSet<usize> = urdf.subtree_order().into_iter().collect();
            let stray: Vec<&str> = (0..urdf.links.len())
                .filter(|i| !order.contains(i))
                .map(|i| urdf.links[i].name.as_str())
                .collect();
            return Err(UrdfError::Tree {
                path: self.path.to_path_buf(),
                message: format!(
                    "links {} are not connected to the root link '{}' (their joints form a cycle)",
                    stray.join(", "),
                    urdf.links[urdf.root].name
                ),
            });
        }
        let depth = urdf.depth();
        if depth > MAX_DEPTH {
            return Err(UrdfError::TooLarge {
                path: self.path.to_path_buf(),
                what: "links on one path from the root link",
                count: depth,
                max: MAX_DEPTH,
            });
        }
        Ok(urdf)
    }

    fn link(
        &self,
        l: Node<'_, '_>,
        name: String,
        materials: &HashMap<String, [f64; 4]>,
    ) -> Result<Link, UrdfError> {
        let ctx = format!("link '{name}'");
        let mut inertial = None;
        if let Some(i) = Self::child(l, "inertial") {
            let mass_el = Self::child(i, "mass").ok_or_else(|| self.missing(i, "mass", &ctx))?;
            let mass = self
                .number(mass_el, "value", &ctx)?
                .ok_or_else(|| self.missing(mass_el, "value", &ctx))?;
            if mass < 0.0 {
                return Err(self.bad(mass_el, "value", &ctx, "must not be negative"));
            }
            let mut inertia = [0.0; 6];
            if let Some(t) = Self::child(i, "inertia") {
                for (k, a) in ["ixx", "iyy", "izz", "ixy", "ixz", "iyz"]
                    .iter()
                    .enumerate()
                {
                    inertia[k] = self.number(t, a, &ctx)?.unwrap_or(0.0);
                }
            }
            // A zero mass (common on root links) means "not given": MuJoCo weighs the geoms.
            if mass > 0.0 {
                inertial = Some(Inertial {
                    origin: self.origin(i, &ctx)?,
                    mass,
                    inertia,
                });
            }
        }
        let mut visuals = Vec::new();
        let mut collisions = Vec::new();
        for (tag, out) in [("visual", &mut visuals), ("collision", &mut collisions)] {
            for v in l.children().filter(|c| c.has_tag_name(tag)) {
                out.push(self.shape(v, &name, &ctx, materials)?);
            }
        }
        Ok(Link {
            name,
            inertial,
            visuals,
            collisions,
        })
    }

    fn shape(
        &self,
        v: Node<'_, '_>,
        link: &str,
        ctx: &str,
        materials: &HashMap<String, [f64; 4]>,
    ) -> Result<Shape, UrdfError> {
        let unsupported =
            |n: Node<'_, '_>, kind: &str, reason: &str| UrdfError::UnsupportedGeometry {
                path: self.path.to_path_buf(),
                line: self.line(n),
                link: link.to_string(),
                kind: kind.to_string(),
                reason: reason.to_string(),
            };
        let g = Self::child(v, "geometry").ok_or_else(|| self.missing(v, "geometry", ctx))?;
        let Some(e) = g.children().find(|c| c.is_element()) else {
            return Err(unsupported(
                g,
                "(empty)",
                "<geometry> holds no shape; expected <box>, <cylinder>, <sphere> or <mesh>",
            ));
        };
        let positive = |n: Node<'_, '_>, attr: &str, v: f64| {
            if v > 0.0 {
                Ok(v)
            } else {
                Err(self.bad(n, attr, ctx, "must be positive"))
            }
        };
        let geometry = match e.tag_name().name() {
            "box" => {
                let s: [f64; 3] = self
                    .numbers(e, "size", ctx)?
                    .ok_or_else(|| self.missing(e, "size", ctx))?;
                for v in s {
                    positive(e, "size", v)?;
                }
                Geometry::Box(s)
            }
            "cylinder" => {
                let r = self
                    .number(e, "radius", ctx)?
                    .ok_or_else(|| self.missing(e, "radius", ctx))?;
                let len = self
                    .number(e, "length", ctx)?
                    .ok_or_else(|| self.missing(e, "length", ctx))?;
                Geometry::Cylinder {
                    radius: positive(e, "radius", r)?,
                    length: positive(e, "length", len)?,
                }
            }
            "sphere" => {
                let r = self
                    .number(e, "radius", ctx)?
                    .ok_or_else(|| self.missing(e, "radius", ctx))?;
                Geometry::Sphere(positive(e, "radius", r)?)
            }
            "mesh" => {
                let filename = self.required(e, "filename", ctx)?.to_string();
                let ext = Path::new(&filename)
                    .extension()
                    .map(|x| x.to_string_lossy().to_ascii_lowercase())
                    .unwrap_or_default();
                if !["obj", "stl", "msh"].contains(&ext.as_str()) {
                    return Err(unsupported(
                        e,
                        &format!("mesh .{ext}"),
                        &format!(
                            "'{filename}': MuJoCo reads OBJ, STL and MSH meshes; convert it to OBJ or STL"
                        ),
                    ));
                }
                let scale: [f64; 3] = self.numbers(e, "scale", ctx)?.unwrap_or([1.0; 3]);
                if scale.contains(&0.0) {
                    return Err(self.bad(e, "scale", ctx, "a zero scale flattens the mesh"));
                }
                Geometry::Mesh { filename, scale }
            }
            other => {
                return Err(unsupported(
                    e,
                    other,
                    "expected <box>, <cylinder>, <sphere> or <mesh>",
                ));
            }
        };
        let mut rgba = None;
        if let Some(m) = Self::child(v, "material") {
            rgba = match Self::child(m, "color") {
                Some(c) => self.rgba(c, ctx)?,
                None => m.attribute("name").and_then(|n| materials.get(n).copied()),
            };
        }
        Ok(Shape {
            origin: self.origin(v, ctx)?,
            geometry,
            rgba,
            line: self.line(e),
        })
    }
}

/// Unit quaternion (w, x, y, z) of URDF's fixed-axis roll-pitch-yaw: R = Rz(yaw)·Ry(pitch)·Rx(roll).
pub fn rpy_to_quat(rpy: [f64; 3]) -> [f64; 4] {
    let (sr, cr) = (rpy[0] / 2.0).sin_cos();
    let (sp, cp) = (rpy[1] / 2.0).sin_cos();
    let (sy, cy) = (rpy[2] / 2.0).sin_cos();
    [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]
}

/// Rotation matrix (row-major) of URDF's roll-pitch-yaw: R = Rz(yaw)·Ry(pitch)·Rx(roll).
fn rpy_to_matrix(rpy: [f64; 3]) -> [[f64; 3]; 3] {
    let (sr, cr) = rpy[0].sin_cos();
    let (sp, cp) = rpy[1].sin_cos();
    let (sy, cy) = rpy[2].sin_cos();
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

/// R·I·Rᵀ of an inertia tensor given as (ixx, iyy, izz, ixy, ixz, iyz), same order out.
fn rotate_inertia(i: [f64; 6], rpy: [f64; 3]) -> [f64; 6] {
    if rpy == [0.0; 3] {
        return i;
    }
    let t = [[i[0], i[3], i[4]], [i[3], i[1], i[5]], [i[4], i[5], i[2]]];
    let r = rpy_to_matrix(rpy);
    let mut out = [[0.0; 3]; 3];
    for a in 0..3 {
        for b in 0..3 {
            out[a][b] = (0..3)
                .flat_map(|k| (0..3).map(move |l| (k, l)))
                .map(|(k, l)| r[a][k] * t[k][l] * r[b][l])
                .sum();
        }
    }
    [
        out[0][0], out[1][1], out[2][2], out[0][1], out[0][2], out[1][2],
    ]
}

fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            _ => out.push(ch),
        }
    }
    out
}

fn fmt3(v: [f64; 3]) -> String {
    format!("{} {} {}", v[0], v[1], v[2])
}

/// ` pos=".." quat=".."` of an origin, lengths scaled; empty for the identity.
fn frame_attrs(o: &Origin, scale: f64) -> String {
    let mut s = String::new();
    if o.xyz != [0.0; 3] {
        let p = o.xyz.map(|v| v * scale);
        let _ = write!(s, " pos=\"{}\"", fmt3(p));
    }
    if o.rpy != [0.0; 3] {
        let q = rpy_to_quat(o.rpy);
        let _ = write!(s, " quat=\"{} {} {} {}\"", q[0], q[1], q[2], q[3]);
    }
    s
}

/// Resolve a URDF mesh file name against the URDF's folder.
fn resolve_mesh(base: &Path, filename: &str) -> PathBuf {
    if let Some(rest) = filename.strip_prefix("file://") {
        let p = Path::new(rest);
        return if p.is_absolute() {
            p.to_path_buf()
        } else {
            base.join(p)
        };
    }
    if let Some(rest) = filename.strip_prefix("package://") {
        let (pkg, sub) = rest.split_once('/').unwrap_or((rest, ""));
        for dir in base.ancestors() {
            if dir.file_name().is_some_and(|n| n == pkg) && dir.join(sub).exists() {
                return dir.join(sub);
            }
            let cand = dir.join(pkg).join(sub);
            if cand.exists() {
                return cand;
            }
        }
        return base.join(sub);
    }
    let p = Path::new(filename);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        base.join(p)
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Role {
    /// Visible and colliding (a collision element identical to a visual one).
    Both,
    /// Hidden, colliding.
    Collision,
    /// Visible, massless, not colliding.
    Visual,
}

struct Emitter<'a> {
    urdf: &'a Urdf,
    opts: &'a UrdfOptions,
    body: String,
    assets: String,
    /// (absolute file, scale bits) → mesh asset name.
    meshes: HashMap<(PathBuf, [u64; 3]), String>,
    mesh_names: HashSet<String>,
    children: Vec<Vec<usize>>,
}

impl Emitter<'_> {
    fn n(&self) -> &str {
        &self.opts.name
    }

    fn mesh_asset(
        &mut self,
        link: &Link,
        shape: &Shape,
        filename: &str,
        scale: [f64; 3],
    ) -> Result<String, UrdfError> {
        let file = resolve_mesh(&self.urdf.base_dir, filename);
        if !file.is_file() {
            return Err(UrdfError::MissingMesh {
                path: self.urdf.path.clone(),
                line: shape.line,
                link: link.name.clone(),
                filename: filename.to_string(),
                resolved: file,
            });
        }
        let file = std::path::absolute(&file).unwrap_or(file);
        let s = scale.map(|v| v * self.opts.scale);
        let key = (file.clone(), s.map(f64::to_bits));
        if let Some(name) = self.meshes.get(&key) {
            return Ok(name.clone());
        }
        let stem = file
            .file_stem()
            .map(|x| x.to_string_lossy().into_owned())
            .unwrap_or_else(|| "mesh".into());
        let mut name = format!("{}/{stem}", self.n());
        let mut k = 1;
        while self.mesh_names.contains(&name) {
            name = format!("{}/{stem}_{k}", self.n());
            k += 1;
        }
        let _ = writeln!(
            self.assets,
            "<mesh name=\"{}\" file=\"{}\" scale=\"{}\" inertia=\"shell\"/>",
            escape(&name),
            escape(&file.display().to_string()),
            fmt3(s)
        );
        self.mesh_names.insert(name.clone());
        self.meshes.insert(key, name.clone());
        Ok(name)
    }

    fn geom(
        &mut self,
        link: &Link,
        shape: &Shape,
        role: Role,
        index: usize,
        pad: &str,
    ) -> Result<(), UrdfError> {
        let s = self.opts.scale;
        let tag = match role {
            Role::Visual => "visual",
            _ => "collision",
        };
        let mut g = format!(
            "{pad}<geom name=\"{}\"",
            escape(&format!("{}/{}/{tag}{index}", self.n(), link.name))
        );
        match role {
            Role::Both => {}
            Role::Collision => {
                let _ = write!(
                    g,
                    " class=\"{}\"",
                    escape(&format!("{}/collision", self.n()))
                );
            }
            Role::Visual => {
                let _ = write!(g, " class=\"{}\"", escape(&format!("{}/visual", self.n())));
            }
        }
        match &shape.geometry {
            Geometry::Box(size) => {
                let _ = write!(
                    g,
                    " type=\"box\" size=\"{}\"",
                    fmt3(size.map(|v| v * s / 2.0))
                );
            }
            Geometry::Cylinder { radius, length } => {
                let _ = write!(
                    g,
                    " type=\"cylinder\" size=\"{} {}\"",
                    radius * s,
                    length * s / 2.0
                );
            }
            Geometry::Sphere(r) => {
                let _ = write!(g, " type=\"sphere\" size=\"{}\"", r * s);
            }
            Geometry::Mesh { filename, scale } => {
                let name = self.mesh_asset(link, shape, filename, *scale)?;
                let _ = write!(g, " type=\"mesh\" mesh=\"{}\"", escape(&name));
                if role != Role::Visual {
                    let _ = write!(g, " density=\"{}\"", self.opts.mesh_surface_density_kg_m2);
                }
            }
        }
        g += &frame_attrs(&shape.origin, s);
        if let Some(c) = shape.rgba {
            let _ = write!(g, " rgba=\"{} {} {} {}\"", c[0], c[1], c[2], c[3]);
        }
        g += "/>\n";
        self.body += &g;
        Ok(())
    }

    /// The link tree as nested bodies, depth first, with an explicit stack (a deep chain does not
    /// grow the call stack).
    fn tree(&mut self) -> Result<(), UrdfError> {
        enum Step {
            Open(usize, Option<usize>, usize),
            Close(usize),
        }
        let urdf = self.urdf;
        let mut stack = vec![Step::Open(urdf.root, None, 1)];
        while let Some(step) = stack.pop() {
            match step {
                Step::Open(li, joint, depth) => {
                    self.link(li, joint.map(|ji| &urdf.joints[ji]), depth)?;
                    stack.push(Step::Close(depth));
                    for &ji in self.children[li].iter().rev() {
                        stack.push(Step::Open(urdf.joints[ji].child, Some(ji), depth + 1));
                    }
                }
                Step::Close(depth) => {
                    let _ = writeln!(self.body, "{}</body>", indent(depth));
                }
            }
        }
        Ok(())
    }

    /// One link's `<body>` start tag, joint, inertial and geoms (its children and end tag are
    /// written by [`Emitter::tree`]).
    fn link(&mut self, li: usize, joint: Option<&Joint>, depth: usize) -> Result<(), UrdfError> {
        let urdf = self.urdf;
        let link = &urdf.links[li];
        let s = self.opts.scale;
        let pad = indent(depth);
        let body_name = format!("{}/{}", self.n(), link.name);
        let frame = joint.map(|j| frame_attrs(&j.origin, s)).unwrap_or_default();
        let _ = writeln!(
            self.body,
            "{pad}<body name=\"{}\"{frame}>",
            escape(&body_name)
        );
        let inner = format!("{pad}  ");
        if let Some(j) = joint {
            let (kind, hinge) = match j.kind {
                UrdfJointType::Revolute | UrdfJointType::Continuous => ("hinge", true),
                UrdfJointType::Prismatic => ("slide", false),
                UrdfJointType::Fixed => ("", false),
            };
            if !kind.is_empty() {
                let mut x = format!(
                    "{inner}<joint name=\"{}\" type=\"{kind}\" axis=\"{}\"",
                    escape(&format!("{}/{}", self.n(), j.name)),
                    fmt3(j.axis)
                );
                if let (Some((lo, hi)), false) = (j.limit, j.kind == UrdfJointType::Continuous) {
                    let k = if hinge { 1.0 } else { s };
                    let _ = write!(x, " range=\"{} {}\"", lo * k, hi * k);
                }
                let (d, f) = if hinge {
                    (DEFAULT_HINGE_DAMPING, DEFAULT_HINGE_FRICTIONLOSS)
                } else {
                    (DEFAULT_SLIDE_DAMPING, DEFAULT_SLIDE_FRICTIONLOSS)
                };
                let _ = writeln!(
                    x,
                    " damping=\"{}\" frictionloss=\"{}\"/>",
                    j.damping.unwrap_or(d),
                    j.friction.unwrap_or(f)
                );
                self.body += &x;
            }
        }
        if let Some(i) = &link.inertial {
            let m = i.mass * s.powi(3);
            // MuJoCo's `fullinertia` is in the link frame: rotate the tensor by the origin's rpy.
            let t = rotate_inertia(i.inertia, i.origin.rpy).map(|v| v * s.powi(5));
            let _ = writeln!(
                self.body,
                "{inner}<inertial pos=\"{}\" mass=\"{m}\" fullinertia=\"{} {} {} {} {} {}\"/>",
                fmt3(i.origin.xyz.map(|v| v * s)),
                t[0],
                t[1],
                t[2],
                t[3],
                t[4],
                t[5]
            );
        } else if link.collisions.is_empty() {
            let _ = writeln!(
                self.body,
                "{inner}<inertial pos=\"0 0 0\" mass=\"{FALLBACK_MASS_KG}\" diaginertia=\"1e-7 1e-7 1e-7\"/>"
            );
        }
        let mut merged = vec![false; link.visuals.len()];
        for (k, c) in link.collisions.iter().enumerate() {
            let twin =
                link.visuals.iter().enumerate().position(|(i, v)| {
                    !merged[i] && v.origin == c.origin && v.geometry == c.geometry
                });
            let role = match twin {
                Some(i) => {
                    merged[i] = true;
                    Role::Both
                }
                None => Role::Collision,
            };
            let mut shape = c.clone();
            if let Some(i) = twin {
                shape.rgba = link.visuals[i].rgba;
            }
            self.geom(link, &shape, role, k, &inner)?;
        }
        for (k, v) in link.visuals.iter().enumerate() {
            if !merged[k] {
                self.geom(link, v, Role::Visual, k, &inner)?;
            }
        }
        Ok(())
    }
}

/// Indentation of a body at `depth`, capped at 16 levels so that a deep chain's text stays
/// linear in its length.
fn indent(depth: usize) -> String {
    "  ".repeat(depth.min(16))
}

impl Urdf {
    /// The movable joints (revolute, continuous, prismatic), in file order.
    pub fn movable_joints(&self) -> Vec<MovableJoint> {
        self.joints
            .iter()
            .filter(|j| j.kind != UrdfJointType::Fixed)
            .map(|j| MovableJoint {
                name: j.name.clone(),
                joint_type: j.kind,
                range: j.limit,
                parent: self.links[j.parent].name.clone(),
                child: self.links[j.child].name.clone(),
            })
            .collect()
    }

    /// Names of the links, in file order.
    pub fn link_names(&self) -> Vec<&str> {
        self.links.iter().map(|l| l.name.as_str()).collect()
    }

    /// Most links on one path from the root link (the root alone: 1).
    fn depth(&self) -> usize {
        let mut children = vec![Vec::new(); self.links.len()];
        for j in &self.joints {
            children[j.parent].push(j.child);
        }
        let mut deepest = 0;
        let mut stack = vec![(self.root, 1)];
        let mut seen = vec![false; self.links.len()];
        while let Some((l, d)) = stack.pop() {
            if std::mem::replace(&mut seen[l], true) {
                continue;
            }
            deepest = deepest.max(d);
            stack.extend(children[l].iter().map(|&c| (c, d + 1)));
        }
        deepest
    }

    /// Links in depth-first order from the root.
    fn subtree_order(&self) -> Vec<usize> {
        let mut children = vec![Vec::new(); self.links.len()];
        for j in &self.joints {
            children[j.parent].push(j.child);
        }
        let mut order = Vec::new();
        let mut seen = vec![false; self.links.len()];
        let mut stack = vec![self.root];
        while let Some(l) = stack.pop() {
            if std::mem::replace(&mut seen[l], true) {
                continue;
            }
            order.push(l);
            stack.extend(children[l].iter().rev());
        }
        order
    }

    fn check_options(&self, o: &UrdfOptions) -> Result<(), UrdfError> {
        let bad = |field: &str, value: String, reason: &str| UrdfError::InvalidOption {
            field: field.to_string(),
            value,
            reason: reason.to_string(),
        };
        if o.name.is_empty() {
            return Err(bad("name", "\"\"".into(), "must not be empty"));
        }
        let (lo, hi) = SCALE_RANGE;
        if !(lo..=hi).contains(&o.scale) {
            return Err(bad(
                "scale",
                o.scale.to_string(),
                &format!("must be within [{lo}, {hi}] (a uniform factor, no unit)"),
            ));
        }
        for (field, v) in [
            ("density_kg_m3", o.density_kg_m3),
            ("mesh_surface_density_kg_m2", o.mesh_surface_density_kg_m2),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(
                    field,
                    v.to_string(),
                    "must be a positive finite number",
                ));
            }
        }
        o.pose
            .validate()
            .map_err(|e| bad(e.field, e.value.to_string(), e.reason))?;
        let mut names = HashSet::new();
        for p in &o.parts {
            if p.name.is_empty() {
                return Err(bad("parts.name", "\"\"".into(), "must not be empty"));
            }
            if !names.insert(p.name.as_str()) {
                return Err(bad(
                    "parts.name",
                    p.name.clone(),
                    "names two parts; part names must be unique",
                ));
            }
        }
        Ok(())
    }

    /// The part for one actuated joint: body = the joint's child link, closed = lower limit,
    /// open = upper limit (prismatic limits scaled).
    fn part_spec(&self, part: &UrdfPart, o: &UrdfOptions) -> Result<PartSpec, UrdfError> {
        let known =
            || -> Vec<String> { self.movable_joints().into_iter().map(|j| j.name).collect() };
        let j = self
            .joints
            .iter()
            .find(|j| j.name == part.joint)
            .ok_or_else(|| UrdfError::UnknownJoint {
                path: self.path.clone(),
                name: part.joint.clone(),
                known: known(),
            })?;
        let joint_type = match j.kind {
            UrdfJointType::Fixed => {
                return Err(UrdfError::FixedJoint {
                    path: self.path.clone(),
                    name: j.name.clone(),
                    known: known(),
                });
            }
            UrdfJointType::Continuous => {
                return Err(UrdfError::NoRange {
                    path: self.path.clone(),
                    name: j.name.clone(),
                    kind: j.kind,
                });
            }
            UrdfJointType::Revolute => JointType::Revolute,
            UrdfJointType::Prismatic => JointType::Prismatic,
        };
        let (lo, hi) = j.limit.ok_or_else(|| UrdfError::NoRange {
            path: self.path.clone(),
            name: j.name.clone(),
            kind: j.kind,
        })?;
        if lo == hi {
            return Err(UrdfError::EmptyRange {
                path: self.path.clone(),
                name: j.name.clone(),
                lower: lo,
                upper: hi,
            });
        }
        let k = if joint_type == JointType::Prismatic {
            o.scale
        } else {
            1.0
        };
        if let Some(reason) = crate::model::implausible_range(joint_type, lo * k, hi * k) {
            return Err(UrdfError::ImplausibleRange {
                path: self.path.clone(),
                name: j.name.clone(),
                lower: lo * k,
                upper: hi * k,
                reason,
            });
        }
        Ok(PartSpec {
            name: part.name.clone(),
            body: format!("{}/{}", o.name, self.links[j.child].name),
            joint: format!("{}/{}", o.name, j.name),
            joint_type,
            closed: lo * k,
            open: hi * k,
        })
    }

    /// Convert to an [`ObjectModel`]: the root body `{name}` at the base pose holding the link
    /// tree, mesh assets, default classes `{name}/obj` (geoms that collide with the robot and the
    /// floor, not with each other), `{name}/visual`, `{name}/collision`, and one part per
    /// [`UrdfOptions::parts`] entry.
    pub fn to_object(&self, options: &UrdfOptions) -> Result<ObjectModel, UrdfError> {
        self.check_options(options)?;
        let parts = options
            .parts
            .iter()
            .map(|p| self.part_spec(p, options))
            .collect::<Result<Vec<_>, _>>()?;
        let mut children = vec![Vec::new(); self.links.len()];
        for (ji, j) in self.joints.iter().enumerate() {
            children[j.parent].push(ji);
        }
        let n = &options.name;
        let mut e = Emitter {
            urdf: self,
            opts: options,
            body: String::new(),
            assets: String::new(),
            meshes: HashMap::new(),
            mesh_names: HashSet::new(),
            children,
        };
        e.body = format!(
            "<body name=\"{}\" pos=\"{}\" quat=\"{}\" childclass=\"{}\">\n",
            escape(n),
            options.pose.pos_attr(),
            options.pose.quat_attr(),
            escape(&format!("{n}/obj"))
        );
        e.tree()?;
        e.body += "</body>\n";
        // The object's geoms do not collide with each other by their bit masks (contype 0,
        // conaffinity 3: they meet the robot's contype 2 and the floor's contype 1, and nothing
        // of the object has a contype they accept) instead of an <exclude> per pair of bodies,
        // whose number grows with the square of the links.
        let contact_xml = String::new();
        let default_xml = format!(
            "<default class=\"{c}/obj\">\n  <geom contype=\"0\" conaffinity=\"3\" density=\"{}\" rgba=\"0.78 0.66 0.5 1\" friction=\"0.8 0.005 0.0001\"/>\n  <default class=\"{c}/visual\"><geom contype=\"0\" conaffinity=\"0\" group=\"2\" density=\"0\"/></default>\n  <default class=\"{c}/collision\"><geom group=\"3\"/></default>\n</default>\n",
            options.density_kg_m3,
            c = escape(n)
        );
        Ok(ObjectModel {
            name: n.clone(),
            root_body: n.clone(),
            worldbody_xml: e.body,
            asset_xml: e.assets,
            contact_xml,
            default_xml,
            parts,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    fn rot(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
        let [w, x, y, z] = q;
        let u = [x, y, z];
        let cross = |a: [f64; 3], b: [f64; 3]| {
            [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ]
        };
        let t = cross(u, v).map(|c| 2.0 * c);
        let c2 = cross(u, t);
        [
            v[0] + w * t[0] + c2[0],
            v[1] + w * t[1] + c2[1],
            v[2] + w * t[2] + c2[2],
        ]
    }

    #[test]
    fn when_rpy_is_converted_expect_fixed_axis_roll_then_pitch_then_yaw() {
        let (r, p, y) = (0.3_f64, -0.7_f64, 1.1_f64);
        let q = rpy_to_quat([r, p, y]);
        let v = [0.2, -0.5, 0.9];
        // R = Rz(y)·Ry(p)·Rx(r): rotate about x first, then y, then z (all fixed axes).
        let rx = |v: [f64; 3]| {
            let (s, c) = r.sin_cos();
            [v[0], c * v[1] - s * v[2], s * v[1] + c * v[2]]
        };
        let ry = |v: [f64; 3]| {
            let (s, c) = p.sin_cos();
            [c * v[0] + s * v[2], v[1], -s * v[0] + c * v[2]]
        };
        let rz = |v: [f64; 3]| {
            let (s, c) = y.sin_cos();
            [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]]
        };
        let want = rz(ry(rx(v)));
        let got = rot(q, v);
        for i in 0..3 {
            assert!((want[i] - got[i]).abs() < 1e-12, "{want:?} vs {got:?}");
        }
        let norm: f64 = q.iter().map(|c| c * c).sum();
        assert!((norm - 1.0).abs() < 1e-12);
    }

    #[test]
    fn when_partnet_base_rotation_is_applied_expect_mesh_y_up_to_world_z_up() {
        let q = rpy_to_quat([
            std::f64::consts::FRAC_PI_2,
            0.0,
            -std::f64::consts::FRAC_PI_2,
        ]);
        let up = rot(q, [0.0, 1.0, 0.0]);
        let front = rot(q, [0.0, 0.0, 1.0]);
        assert!((up[2] - 1.0).abs() < 1e-12, "{up:?}");
        assert!((front[0] + 1.0).abs() < 1e-12, "{front:?}");
    }

    #[test]
    fn when_an_inertia_is_rotated_a_quarter_turn_about_z_expect_ixx_and_iyy_swapped() {
        let i = rotate_inertia([1.0, 2.0, 3.0, 0.0, 0.0, 0.0], [0.0, 0.0, FRAC_PI_2]);
        let want = [2.0, 1.0, 3.0, 0.0, 0.0, 0.0];
        for k in 0..6 {
            assert!((i[k] - want[k]).abs() < 1e-12, "{i:?}");
        }
        let m = rpy_to_matrix([0.3, -0.7, 1.1]);
        let q = rpy_to_quat([0.3, -0.7, 1.1]);
        let v = rot(q, [1.0, 0.0, 0.0]);
        for a in 0..3 {
            assert!((m[a][0] - v[a]).abs() < 1e-12);
        }
    }

    const TWO_LINKS: &str = r#"<robot name="r">
  <link name="a"><visual><geometry><box size="0.2 0.2 0.2"/></geometry></visual>
    <collision><geometry><box size="0.2 0.2 0.2"/></geometry></collision></link>
  <link name="b"><inertial><mass value="2"/><inertia ixx="0.1" iyy="0.1" izz="0.1"/></inertial>
    <collision><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.05" length="0.2"/></geometry></collision></link>
  <joint name="j" type="prismatic"><parent link="a"/><child link="b"/><origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 2"/><limit lower="0" upper="0.3"/></joint>
</robot>"#;

    #[test]
    fn when_a_prismatic_joint_is_scaled_expect_range_and_sizes_scaled() {
        let u = parse_urdf(TWO_LINKS, Path::new("/tmp/x.urdf")).unwrap();
        let o = UrdfOptions {
            name: "o".into(),
            scale: 2.0,
            parts: vec![UrdfPart {
                name: "p".into(),
                joint: "j".into(),
            }],
            ..Default::default()
        };
        let m = u.to_object(&o).unwrap();
        let p = m.part("p").unwrap();
        assert_eq!((p.closed, p.open), (0.0, 0.6));
        assert_eq!((p.body.as_str(), p.joint.as_str()), ("o/b", "o/j"));
        assert!(
            m.worldbody_xml.contains("range=\"0 0.6\""),
            "{}",
            m.worldbody_xml
        );
        assert!(m.worldbody_xml.contains("axis=\"0 0 1\""));
        assert!(m.worldbody_xml.contains("size=\"0.2 0.2 0.2\""));
        assert!(m.worldbody_xml.contains("mass=\"16\""));
        assert!(m.contact_xml.is_empty(), "{}", m.contact_xml);
        assert!(m.default_xml.contains("contype=\"0\" conaffinity=\"3\""));
    }

    #[test]
    fn when_a_number_is_malformed_expect_bad_value_naming_element_and_line() {
        let text = TWO_LINKS.replace("upper=\"0.3\"", "upper=\"0.3m\"");
        let e = parse_urdf(&text, Path::new("/tmp/x.urdf")).unwrap_err();
        match &e {
            UrdfError::BadValue {
                line,
                element,
                attribute,
                context,
                ..
            } => {
                assert_eq!((element.as_str(), attribute.as_str()), ("limit", "upper"));
                assert_eq!(context, "joint 'j'");
                assert_eq!(*line, 7);
            }
            other => panic!("{other}"),
        }
    }
}
