//! Errors raised while reading a robot description.

use thiserror::Error;

/// A robot description (MJCF) that cannot be turned into a kinematic chain or limits.
#[derive(Debug, Error)]
pub enum DescriptionError {
    /// The text is not well-formed XML.
    #[error("robot description {source_name}: XML parse error: {message}")]
    Xml {
        /// Which description (file name or label).
        source_name: String,
        /// Parser message, including line and column.
        message: String,
    },
    /// A named element does not exist.
    #[error("robot description {source_name}: no {kind} named '{name}'")]
    UnknownName {
        /// Which description.
        source_name: String,
        /// Element kind ("site", "joint", "body", "custom numeric").
        kind: &'static str,
        /// The missing name.
        name: String,
    },
    /// An attribute has a value that cannot be parsed or is out of its domain.
    #[error(
        "robot description {source_name}: <{element} name='{name}'> attribute '{attribute}': {message}"
    )]
    BadAttribute {
        /// Which description.
        source_name: String,
        /// Element tag.
        element: String,
        /// Element name (or "(unnamed)").
        name: String,
        /// Attribute.
        attribute: &'static str,
        /// What is wrong.
        message: String,
    },
    /// The description uses an MJCF feature the controller's parser does not interpret.
    #[error(
        "robot description {source_name}: <{element} name='{name}'> uses '{feature}', which the controller's kinematics parser does not support; {hint}"
    )]
    Unsupported {
        /// Which description.
        source_name: String,
        /// Element tag.
        element: String,
        /// Element name.
        name: String,
        /// Unsupported attribute or element.
        feature: String,
        /// How to express it instead.
        hint: &'static str,
    },
}
