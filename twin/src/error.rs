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
