//! Errors of the twin. Each names what and where.

use thiserror::Error;

/// Everything that can go wrong in the twin.
#[derive(Debug, Error)]
pub enum TwinError {
    /// A configuration value is outside its domain.
    #[error("config: '{field}' = {value}: {reason}")]
    Config {
        /// Dotted field path, e.g. `camera.width_px`.
        field: String,
        /// The offending value, printed.
        value: String,
        /// Why it is invalid.
        reason: String,
    },
    /// A configuration file could not be read or parsed.
    #[error("config file {path}: {message}")]
    ConfigFile {
        /// File path.
        path: String,
        /// Reader / parser message.
        message: String,
    },
    /// An MJCF file (robot or object) could not be read or is malformed.
    #[error("MJCF {source_name}: {message}")]
    Mjcf {
        /// File or description name.
        source_name: String,
        /// What is wrong.
        message: String,
    },
    /// MuJoCo refused to compile the assembled scene.
    #[error("MuJoCo could not compile the scene ({context}): {message}")]
    Compile {
        /// What was being compiled.
        context: String,
        /// MuJoCo's message (it names the element and file).
        message: String,
    },
    /// A name (joint, body, site, camera, part, pose) that the model does not contain.
    #[error("unknown {kind} '{name}' in {context}; known: {known}")]
    UnknownName {
        /// Element kind.
        kind: &'static str,
        /// The missing name.
        name: String,
        /// Where it was looked up.
        context: String,
        /// Names that do exist.
        known: String,
    },
    /// A command was refused before it reached the simulator.
    #[error("command rejected: {field} = {value}: {reason}")]
    InvalidCommand {
        /// Offending field, e.g. `position_rad[3]`.
        field: String,
        /// Its value.
        value: f64,
        /// Why.
        reason: String,
    },
    /// MuJoCo raised a warning (instability, full buffers, bad values). The simulation is stopped
    /// instead of silently reset.
    #[error(
        "simulation fault at t = {time_s:.4} s: MuJoCo warning {warning} (info {info}); state is no longer valid"
    )]
    Simulation {
        /// Simulated time.
        time_s: f64,
        /// Warning name (e.g. `mjWARN_BADQACC`).
        warning: &'static str,
        /// MuJoCo's info field (e.g. the offending dof index).
        info: i32,
    },
    /// An input array (e.g. a point cloud) contains a non-finite value.
    #[error("{what}: element {index} is not finite ({value})")]
    NotFinite {
        /// Which input.
        what: String,
        /// Element index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A compiled model holds a non-finite number (a `nan` or `inf` in the object's file, or a
    /// value that overflowed): the simulation would fault on its first step.
    #[error(
        "{context}: {element} has a non-finite {quantity} ({value}); check the object's file for nan or inf values"
    )]
    ModelNotFinite {
        /// What was compiled.
        context: String,
        /// The element, e.g. `body 'box/lid'` or `geom 'box/panel' of body 'box'`.
        element: String,
        /// The quantity, e.g. `position (pos)`.
        quantity: &'static str,
        /// The value.
        value: f64,
    },
    /// At the start state the object interpenetrates the robot (or the floor) deeper than
    /// [`crate::twin::START_PENETRATION_TOLERANCE_M`]: the contact forces of the first steps
    /// would move the object, and that motion would count as the robot's progress.
    #[error("{0}")]
    StartOverlap(Box<StartOverlap>),
    /// Writing an output file failed.
    #[error("writing {path}: {message}")]
    Output {
        /// File path.
        path: String,
        /// OS or encoder message.
        message: String,
    },
    /// The robot description could not be read by the controller's parser.
    #[error(transparent)]
    Description(#[from] flowbot_controller::DescriptionError),
}

/// Where the object overlaps the robot or the floor at the start ([`TwinError::StartOverlap`]).
#[derive(Debug, Clone, PartialEq, Error)]
#[error(
    "the object overlaps {other} at the start: object geom {object_geom} of body '{object_body}' penetrates {other_geom} of body '{other_body}' by {depth_mm:.1} mm (at most {tolerance_mm} mm is accepted); place the object elsewhere (object pose or placement) or start the robot in another pose (robot.initial_pose)"
)]
pub struct StartOverlap {
    /// "the robot" or "the floor".
    pub other: &'static str,
    /// The object's geom (`'name'`, or `#id` when unnamed).
    pub object_geom: String,
    /// The body it belongs to.
    pub object_body: String,
    /// The robot's or the floor's geom.
    pub other_geom: String,
    /// The body it belongs to.
    pub other_body: String,
    /// Penetration depth [mm].
    pub depth_mm: f64,
    /// The accepted depth [mm].
    pub tolerance_mm: f64,
}

/// Result alias for the twin.
pub type Result<T> = std::result::Result<T, TwinError>;

impl TwinError {
    /// Shorthand for a configuration error.
    pub fn config(
        field: impl Into<String>,
        value: impl ToString,
        reason: impl Into<String>,
    ) -> Self {
        TwinError::Config {
            field: field.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }
}
