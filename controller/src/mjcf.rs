//! A small reader for the subset of MJCF that defines a robot's kinematic tree.
//!
//! It resolves default classes (`<default class=…>`, `childclass`, `class`) the way MuJoCo does for
//! the attributes the controller needs, and refuses features it does not interpret (alternative
//! orientation attributes, `<frame>`, `<include>`) with an error that names the element, instead of
//! silently building a different chain from the one MuJoCo compiles.

use std::collections::HashMap;

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use roxmltree::{Document, Node};

use crate::error::DescriptionError;

/// Orientation attributes MuJoCo accepts that this reader does not convert.
const ALT_ORIENTATIONS: [&str; 4] = ["euler", "axisangle", "xyaxes", "zaxis"];

/// A parsed MJCF document with its default classes indexed.
pub struct Mjcf<'a> {
    doc: &'a Document<'a>,
    source_name: String,
    /// class name -> (parent class, `<default>` node)
    defaults: HashMap<String, (Option<String>, Node<'a, 'a>)>,
}

/// Parse MJCF text; the returned document must outlive the [`Mjcf`] view.
pub fn parse_document<'a>(
    text: &'a str,
    source_name: &str,
) -> Result<Document<'a>, DescriptionError> {
    Document::parse(text).map_err(|e| DescriptionError::Xml {
        source_name: source_name.to_string(),
        message: e.to_string(),
    })
}

impl<'a> Mjcf<'a> {
    /// Index a parsed document.
    pub fn new(doc: &'a Document<'a>, source_name: &str) -> Result<Self, DescriptionError> {
        let root = doc.root_element();
        if root.tag_name().name() != "mujoco" {
            return Err(DescriptionError::Xml {
                source_name: source_name.to_string(),
                message: format!(
                    "root element is <{}>, expected <mujoco>",
                    root.tag_name().name()
                ),
            });
        }
        let mut me = Mjcf {
            doc,
            source_name: source_name.to_string(),
            defaults: HashMap::new(),
        };
        if let Some(node) = root.descendants().find(|n| n.has_tag_name("include")) {
            return Err(me.unsupported(node, "<include>", "inline the included file"));
        }
        for top in root.children().filter(|n| n.has_tag_name("default")) {
            me.index_default(top, None);
        }
        Ok(me)
    }

    fn index_default(&mut self, node: Node<'a, 'a>, parent: Option<String>) {
        let name = node.attribute("class").unwrap_or("main").to_string();
        self.defaults.insert(name.clone(), (parent, node));
        for child in node.children().filter(|n| n.has_tag_name("default")) {
            self.index_default(child, Some(name.clone()));
        }
    }

    /// Name used in error messages.
    pub fn source_name(&self) -> &str {
        &self.source_name
    }

    /// The root `<mujoco>` element.
    pub fn root(&self) -> Node<'a, 'a> {
        self.doc.root_element()
    }

    /// The default class that applies to `node` (own `class`, else the nearest `childclass`).
    fn class_of(&self, node: Node<'a, 'a>) -> String {
        if let Some(c) = node.attribute("class") {
            return c.to_string();
        }
        let mut cur = node.parent_element();
        while let Some(n) = cur {
            if let Some(c) = n.attribute("childclass") {
                return c.to_string();
            }
            cur = n.parent_element();
        }
        "main".to_string()
    }

    /// Attribute value on `node`, falling back to its default class chain.
    pub fn attr(&self, node: Node<'a, 'a>, attr: &str) -> Option<&'a str> {
        if let Some(v) = node.attribute(attr) {
            return Some(v);
        }
        let tag = node.tag_name().name();
        let mut class = Some(self.class_of(node));
        while let Some(c) = class {
            let Some((parent, dnode)) = self.defaults.get(&c) else {
                break;
            };
            if let Some(el) = dnode.children().find(|n| n.has_tag_name(tag))
                && let Some(v) = el.attribute(attr)
            {
                return Some(v);
            }
            class = parent.clone();
        }
        None
    }

    /// Element name for messages.
    pub fn name_of(node: Node<'_, '_>) -> String {
        node.attribute("name").unwrap_or("(unnamed)").to_string()
    }

    /// An "unsupported feature" error for `node`.
    pub fn unsupported(
        &self,
        node: Node<'_, '_>,
        feature: &str,
        hint: &'static str,
    ) -> DescriptionError {
        DescriptionError::Unsupported {
            source_name: self.source_name.clone(),
            element: node.tag_name().name().to_string(),
            name: Self::name_of(node),
            feature: feature.to_string(),
            hint,
        }
    }

    /// A "bad attribute" error for `node`.
    pub fn bad_attr(
        &self,
        node: Node<'_, '_>,
        attribute: &'static str,
        message: String,
    ) -> DescriptionError {
        DescriptionError::BadAttribute {
            source_name: self.source_name.clone(),
            element: node.tag_name().name().to_string(),
            name: Self::name_of(node),
            attribute,
            message,
        }
    }

    /// Parse a whitespace-separated list of exactly `N` finite numbers.
    pub fn parse_array<const N: usize>(
        &self,
        node: Node<'_, '_>,
        attribute: &'static str,
        text: &str,
    ) -> Result<[f64; N], DescriptionError> {
        let values = self.parse_list(node, attribute, text)?;
        values.as_slice().try_into().map_err(|_| {
            self.bad_attr(
                node,
                attribute,
                format!("expected {N} numbers, found {} in '{text}'", values.len()),
            )
        })
    }

    /// Parse a whitespace-separated list of finite numbers.
    pub fn parse_list(
        &self,
        node: Node<'_, '_>,
        attribute: &'static str,
        text: &str,
    ) -> Result<Vec<f64>, DescriptionError> {
        text.split_whitespace()
            .map(|tok| match tok.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(v) => Err(self.bad_attr(node, attribute, format!("value {v} is not finite"))),
                Err(_) => Err(self.bad_attr(node, attribute, format!("'{tok}' is not a number"))),
            })
            .collect()
    }

    /// Local frame (`pos`, `quat`) of a body or site relative to its parent body.
    pub fn local_frame(&self, node: Node<'a, 'a>) -> Result<Isometry3<f64>, DescriptionError> {
        for alt in ALT_ORIENTATIONS {
            if node.attribute(alt).is_some()
                || (node.has_tag_name("site") && self.attr(node, alt).is_some())
            {
                return Err(self.unsupported(
                    node,
                    alt,
                    "write the orientation as quat=\"w x y z\"",
                ));
            }
        }
        let pos = match self.attr(node, "pos") {
            Some(t) => self.parse_array::<3>(node, "pos", t)?,
            None => [0.0; 3],
        };
        let quat = match self.attr(node, "quat") {
            Some(t) => self.parse_array::<4>(node, "quat", t)?,
            None => [1.0, 0.0, 0.0, 0.0],
        };
        let q = Quaternion::new(quat[0], quat[1], quat[2], quat[3]);
        if q.norm() < 1e-10 {
            return Err(self.bad_attr(node, "quat", "quaternion has zero length".into()));
        }
        Ok(Isometry3::from_parts(
            Translation3::new(pos[0], pos[1], pos[2]),
            UnitQuaternion::from_quaternion(q),
        ))
    }

    /// Find an element by tag and name anywhere under `<mujoco>`.
    pub fn find(&self, tag: &str, name: &str) -> Option<Node<'a, 'a>> {
        self.root()
            .descendants()
            .find(|n| n.has_tag_name(tag) && n.attribute("name") == Some(name))
    }

    /// A `<custom><numeric>` entry's data.
    pub fn custom_numeric(&self, name: &str) -> Result<Vec<f64>, DescriptionError> {
        let node = self
            .root()
            .children()
            .filter(|n| n.has_tag_name("custom"))
            .flat_map(|c| c.children())
            .find(|n| n.has_tag_name("numeric") && n.attribute("name") == Some(name))
            .ok_or_else(|| DescriptionError::UnknownName {
                source_name: self.source_name.clone(),
                kind: "custom numeric",
                name: name.to_string(),
            })?;
        self.parse_list(node, "data", node.attribute("data").unwrap_or(""))
    }

    /// All `<custom><numeric>` names that start with `prefix`, with their data.
    pub fn custom_numerics_with_prefix(
        &self,
        prefix: &str,
    ) -> Result<Vec<(String, Vec<f64>)>, DescriptionError> {
        let mut out = Vec::new();
        for node in self
            .root()
            .children()
            .filter(|n| n.has_tag_name("custom"))
            .flat_map(|c| c.children())
            .filter(|n| n.has_tag_name("numeric"))
        {
            if let Some(name) = node.attribute("name")
                && let Some(rest) = name.strip_prefix(prefix)
            {
                out.push((
                    rest.to_string(),
                    self.parse_list(node, "data", node.attribute("data").unwrap_or(""))?,
                ));
            }
        }
        Ok(out)
    }

    /// A `<custom><text>` entry's data.
    pub fn custom_text(&self, name: &str) -> Result<&'a str, DescriptionError> {
        self.root()
            .children()
            .filter(|n| n.has_tag_name("custom"))
            .flat_map(|c| c.children())
            .find(|n| n.has_tag_name("text") && n.attribute("name") == Some(name))
            .and_then(|n| n.attribute("data"))
            .ok_or_else(|| DescriptionError::UnknownName {
                source_name: self.source_name.clone(),
                kind: "custom text",
                name: name.to_string(),
            })
    }

    /// Unit vector from an `axis` attribute (default z).
    pub fn axis(&self, node: Node<'a, 'a>) -> Result<Vector3<f64>, DescriptionError> {
        let a = match self.attr(node, "axis") {
            Some(t) => self.parse_array::<3>(node, "axis", t)?,
            None => [0.0, 0.0, 1.0],
        };
        let v = Vector3::new(a[0], a[1], a[2]);
        let n = v.norm();
        if n < 1e-10 {
            return Err(self.bad_attr(node, "axis", "axis has zero length".into()));
        }
        Ok(v / n)
    }
}
