//! Scene configuration: serde + TOML, every field validated with a message that names it.
//!
//! `SceneConfig::default()` is the embedded default scene: the Sawyer on its pedestal, the cabinet
//! 1 m in front of it, and a RealSense-D435-like depth camera beside the robot.

use std::path::{Path, PathBuf};

use flowbot_objects::CabinetParams;
use serde::{Deserialize, Serialize};

use crate::error::{Result, TwinError};

/// Top-level scene configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct SceneConfig {
    /// Physics timestep and solver.
    pub physics: PhysicsConfig,
    /// Depth camera intrinsics and pose.
    pub camera: CameraConfig,
    /// The articulated object.
    pub object: ObjectConfig,
    /// Which part of the object is to be moved (its mask and labels).
    pub task: TaskConfig,
    /// Point-cloud post-processing.
    pub observation: ObservationConfig,
    /// Robot start state.
    pub robot: RobotConfig,
}

/// Physics settings. Defaults: 1 ms step (the controller's 1 kHz rate: one physics step per tick),
/// `implicitfast` (implicit in joint damping and actuator velocity terms, stable with stiff drives),
/// Newton solver with elliptic friction cones and impratio 10 (the combination MuJoCo recommends for
/// grasping: it suppresses slip of pinched objects).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhysicsConfig {
    /// Physics timestep [s], within 1e-5 … 0.01 s.
    pub timestep_s: f64,
    /// MuJoCo integrator: "implicitfast", "implicit", "euler" or "rk4".
    pub integrator: String,
    /// Maximum constraint-solver iterations per step, within 1 … 1000.
    pub solver_iterations: u32,
    /// Solver tolerance, within (0, 0.01].
    pub solver_tolerance: f64,
    /// Friction cone: "elliptic" or "pyramidal".
    pub cone: String,
    /// Ratio of frictional to normal constraint impedance, within 1 … 1000.
    pub impratio: f64,
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        PhysicsConfig {
            timestep_s: 0.001,
            integrator: "implicitfast".into(),
            solver_iterations: 50,
            solver_tolerance: 1e-8,
            cone: "elliptic".into(),
            impratio: 10.0,
        }
    }
}

/// Pinhole depth camera. Default: Intel RealSense D435 depth stream at 424 × 240 (one of its
/// native depth modes), horizontal FOV 87° → fx = 212 / tan(43.5°) = 223.4 px, square pixels,
/// principal point at the image centre; range 0.2 – 3.0 m.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraConfig {
    /// MJCF camera name.
    pub name: String,
    /// Image width [px], within 1 … 4096.
    pub width_px: u32,
    /// Image height [px], within 1 … 4096.
    pub height_px: u32,
    /// Focal length x [px], within 1 … 100000 px.
    pub fx_px: f64,
    /// Focal length y [px], within 1 … 100000 px.
    pub fy_px: f64,
    /// Principal point x [px], within 0 … width_px.
    pub cx_px: f64,
    /// Principal point y [px], within 0 … height_px.
    pub cy_px: f64,
    /// Camera position in the world [m], each component within ±10 m.
    pub position_m: [f64; 3],
    /// Point the optical axis passes through [m], each component within ±10 m.
    pub look_at_m: [f64; 3],
    /// Nearest valid depth [m] (closer returns are dropped, as on the sensor), within
    /// 0.001 … 20 m and below `max_depth_m`.
    pub min_depth_m: f64,
    /// Farthest valid depth [m], within 0.001 … 20 m.
    pub max_depth_m: f64,
}

impl Default for CameraConfig {
    fn default() -> Self {
        CameraConfig {
            name: "depth_cam".into(),
            width_px: 424,
            height_px: 240,
            fx_px: 223.4,
            fy_px: 223.4,
            cx_px: 211.5,
            cy_px: 119.5,
            // Beside the robot (to its right, slightly behind), looking at the cabinet front: the
            // arm passes between the camera and the object when it reaches.
            position_m: [0.35, 0.65, 1.6],
            look_at_m: [0.85, -0.55, 0.95],
            min_depth_m: 0.2,
            max_depth_m: 3.0,
        }
    }
}

/// The articulated object in the scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ObjectConfig {
    /// The built-in parametric cabinet (one door, one drawer).
    Cabinet(CabinetParams),
    /// An articulated object from a user's MJCF file.
    Mjcf(MjcfObjectConfig),
    /// An articulated object from a user's URDF file (a PartNet-Mobility `mobility.urdf` next to its
    /// `textured_objs/` included), converted to MJCF by `flowbot_objects::urdf`.
    Urdf(UrdfObjectConfig),
    /// An instance of the procedural benchmark (`flowbot objects list`), by id.
    Benchmark(BenchmarkObjectConfig),
}

/// A benchmark instance: the object, its placement and its target part come from the id.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BenchmarkObjectConfig {
    /// Instance id, e.g. `microwave-0007`.
    pub id: String,
    /// Place it elsewhere than its category's default (handle position and yaw): handle x and y
    /// within ±4 m, z within 0 … 3 m, yaw within ±2π rad
    /// ([`flowbot_objects::benchmark::Placement`]).
    #[serde(default)]
    pub placement: Option<flowbot_objects::benchmark::Placement>,
}

impl SceneConfig {
    /// The default scene with benchmark instance `id` as its object and the instance's target
    /// part as the task.
    pub fn for_instance(id: &str) -> Result<SceneConfig> {
        let inst = flowbot_objects::benchmark::instance(id)
            .map_err(|e| TwinError::config("object.id", id, e.to_string()))?;
        let mut cfg = SceneConfig {
            object: ObjectConfig::Benchmark(BenchmarkObjectConfig {
                id: id.into(),
                placement: None,
            }),
            ..SceneConfig::default()
        };
        cfg.task.part = inst.entry.part;
        Ok(cfg)
    }
}

impl Default for ObjectConfig {
    fn default() -> Self {
        ObjectConfig::Cabinet(CabinetParams::default())
    }
}

/// An object loaded from an MJCF file: its `<worldbody>` children, assets, defaults and contact
/// sections are merged into the scene; mesh and texture paths are resolved against the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MjcfObjectConfig {
    /// Path of the MJCF file. Relative paths are resolved against the scene TOML's folder when
    /// the scene is read with [`SceneConfig::from_toml_file`], else against the working
    /// directory. Top-level and nested `<include file=…>` elements are inlined (their paths
    /// relative to the including file).
    pub path: PathBuf,
    /// Name of the object's root body (not `world`); every part's body and joint must lie in its
    /// subtree.
    pub root_body: String,
    /// Movable parts: (part name, body, joint), 1 … 64 of them ([`MAX_MJCF_PARTS`]), with unique
    /// names and joints. Joint type and range come from the compiled model.
    pub parts: Vec<MjcfPart>,
}

/// A movable part of a user MJCF object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MjcfPart {
    /// Short name.
    pub name: String,
    /// Body whose subtree is the part: the body `joint` moves.
    pub body: String,
    /// Joint that moves it; closed = lower range end, open = upper.
    pub joint: String,
}

/// An object loaded from a URDF file. Mesh file names are resolved against the file's folder; the
/// named joint is the one part the task can move. TOML:
///
/// ```toml
/// [object]
/// kind = "urdf"
/// path = "partnet/7310/mobility.urdf"
/// joint = "joint_0"        # revolute or prismatic, with a <limit>
/// part = "door"            # what task.part names (default "part")
/// name = "object"          # MJCF name prefix (default "object")
/// scale = 1.0              # uniform scale (default 1)
/// [object.pose]            # default: the built-in cabinet's place, [1.02, -0.61, 0], yaw -0.6;
///                          # PartNet meshes are centred on the origin: lift by half the height
/// position_m = [1.02, -0.61, 0.35]
/// yaw_rad = -0.6
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfObjectConfig {
    /// Path of the URDF file (resolved like [`MjcfObjectConfig::path`]); at most
    /// [`flowbot_objects::urdf::MAX_LINKS`] links.
    pub path: PathBuf,
    /// URDF joint that moves the part: closed = its lower limit, open = its upper limit.
    pub joint: String,
    /// Short name of the part (what `task.part` names).
    #[serde(default = "default_urdf_part")]
    pub part: String,
    /// Instance name; prefixes every MJCF name (`{name}/link`, `{name}/joint`).
    #[serde(default = "default_urdf_name")]
    pub name: String,
    /// Uniform scale of the geometry (and of prismatic ranges), within 0.05 … 20 (no unit;
    /// [`flowbot_objects::urdf::SCALE_RANGE`]).
    #[serde(default = "default_urdf_scale")]
    pub scale: f64,
    /// Placement of the URDF's root link in the world: x and y within ±4 m, z within 0 … 3 m,
    /// yaw within ±2π rad ([`flowbot_objects::Pose`]).
    #[serde(default = "default_urdf_pose")]
    pub pose: flowbot_objects::Pose,
}

fn default_urdf_part() -> String {
    "part".into()
}

fn default_urdf_name() -> String {
    "object".into()
}

fn default_urdf_scale() -> f64 {
    1.0
}

fn default_urdf_pose() -> flowbot_objects::Pose {
    CabinetParams::default().pose
}

/// What the robot is asked to do.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TaskConfig {
    /// Part to move (its short name, e.g. "door" or "drawer").
    pub part: String,
    /// Joint value of every part at the start, as a fraction of its range (0 = closed, 1 = open),
    /// within 0 … 1.
    pub initial_opening: f64,
}

impl Default for TaskConfig {
    fn default() -> Self {
        TaskConfig {
            part: "door".into(),
            initial_opening: 0.0,
        }
    }
}

/// Point-cloud post-processing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ObservationConfig {
    /// Number of points after farthest point sampling (fewer if fewer are visible), within
    /// 1 … 4096² ([`MAX_POINTS`]).
    pub num_points: usize,
    /// Keep points on the robot.
    pub include_robot: bool,
    /// Keep points on the floor and other scene geometry.
    pub include_background: bool,
    /// Seed for the sampling start point and the noise models.
    pub seed: u64,
    /// Depth noise and dropout (off by default).
    pub noise: DepthNoiseConfig,
    /// Cast rays only inside the image rectangle that can see the object (when neither robot nor
    /// background points are kept). The kept points are the same; pixels outside read as empty.
    pub crop_to_object: bool,
    /// Threads that cast the depth rays (0: one per available core). The image is the same for
    /// every value; only the wall time changes.
    pub raycast_threads: usize,
}

impl Default for ObservationConfig {
    fn default() -> Self {
        ObservationConfig {
            num_points: 2048,
            include_robot: false,
            include_background: false,
            seed: 0,
            noise: DepthNoiseConfig::default(),
            crop_to_object: true,
            raycast_threads: 0,
        }
    }
}

/// Depth noise model: z' = z + N(0, σ(z)), σ(z) = sigma_base_m + sigma_quadratic_per_m · z²
/// (stereo depth error grows with the square of range); each pixel is dropped with probability
/// `dropout_probability`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DepthNoiseConfig {
    /// Apply the model.
    pub enabled: bool,
    /// Range-independent part of σ [m], within 0 … 0.1 m.
    pub sigma_base_m: f64,
    /// Coefficient of z² in σ [1/m], within 0 … 0.1 1/m.
    pub sigma_quadratic_per_m: f64,
    /// Probability that a pixel returns no depth, within [0, 1).
    pub dropout_probability: f64,
}

impl Default for DepthNoiseConfig {
    fn default() -> Self {
        // D435: RMS error under 2 % at 2 m (datasheet); σ(2 m) = 0.001 + 0.0025·4 = 11 mm ≈ 0.55 %.
        DepthNoiseConfig {
            enabled: false,
            sigma_base_m: 0.001,
            sigma_quadratic_per_m: 0.0025,
            dropout_probability: 0.02,
        }
    }
}

/// Robot start state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotConfig {
    /// Named pose from the robot description.
    pub initial_pose: String,
    /// Initial gripper opening per finger [m], within 0 … 0.020833 m.
    pub initial_gripper_opening_m: f64,
}

impl Default for RobotConfig {
    fn default() -> Self {
        RobotConfig {
            // Out of the default camera's view of the workspace (robots/sawyer/README.md).
            initial_pose: "observe".into(),
            initial_gripper_opening_m: 0.020833,
        }
    }
}

/// A number for a message: scientific notation when very large or very small (`1e300`, not 301
/// digits).
fn num(v: f64) -> String {
    if v.is_finite() && v != 0.0 && (v.abs() >= 1e6 || v.abs() < 1e-4) {
        format!("{v:e}")
    } else {
        v.to_string()
    }
}

/// `v` finite and within [lo, hi]; the message gives the range and its unit.
fn within(field: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<()> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(TwinError::config(
            field,
            num(v),
            format!(
                "must be finite and within [{lo}, {hi}]{}{unit}",
                if unit.is_empty() { "" } else { " " }
            ),
        ))
    }
}

/// Each component of `v` finite and within ±`max` (a position [m]).
fn within3(field: &str, v: [f64; 3], max: f64) -> Result<()> {
    for (i, x) in v.iter().enumerate() {
        within(&format!("{field}[{i}]"), *x, -max, max, "m")?;
    }
    Ok(())
}

fn not_empty(field: &str, v: &str) -> Result<()> {
    if v.is_empty() {
        Err(TwinError::config(field, "\"\"", "must not be empty"))
    } else {
        Ok(())
    }
}

/// Most movable parts of a user's MJCF object.
pub const MAX_MJCF_PARTS: usize = 64;
/// Most points an observation keeps: the pixels of the largest image (4096 × 4096).
pub const MAX_POINTS: usize = 4096 * 4096;
/// Largest |component| of the camera's position and look-at point [m].
pub const MAX_CAMERA_DISTANCE_M: f64 = 10.0;

impl SceneConfig {
    /// Read a TOML file; unknown keys and bad values are errors naming the field. A relative
    /// `object.path` (MJCF and URDF objects) is resolved against the folder of the TOML file, so a
    /// scene file and its object can move together; absolute paths are kept. Errors name the
    /// file by its absolute path.
    pub fn from_toml_file(path: &Path) -> Result<Self> {
        let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
        let text = std::fs::read_to_string(&abs).map_err(|e| TwinError::ConfigFile {
            path: abs.display().to_string(),
            message: e.to_string(),
        })?;
        let mut cfg = Self::parse(&text, &abs.display().to_string())?;
        if let Some(dir) = abs.parent() {
            cfg.resolve_paths_against(dir);
        }
        cfg.validate()?;
        Ok(cfg)
    }

    /// Parse TOML text (`source` names it in errors) and validate. A relative `object.path`
    /// stays as written (resolved against the working directory when the object is loaded); see
    /// [`SceneConfig::from_toml_file`] and [`SceneConfig::resolve_paths_against`].
    pub fn from_toml_str(text: &str, source: &str) -> Result<Self> {
        let cfg = Self::parse(text, source)?;
        cfg.validate()?;
        Ok(cfg)
    }

    fn parse(text: &str, source: &str) -> Result<Self> {
        toml::from_str(text).map_err(|e| TwinError::ConfigFile {
            path: source.to_string(),
            message: e.to_string(),
        })
    }

    /// Make a relative `object.path` (MJCF and URDF objects) relative to `dir` instead of the
    /// working directory, as an absolute path when `dir` is one. Absolute and empty paths are
    /// kept.
    pub fn resolve_paths_against(&mut self, dir: &Path) {
        let path = match &mut self.object {
            ObjectConfig::Mjcf(m) => &mut m.path,
            ObjectConfig::Urdf(u) => &mut u.path,
            ObjectConfig::Cabinet(_) | ObjectConfig::Benchmark(_) => return,
        };
        if !path.as_os_str().is_empty() && path.is_relative() {
            *path = dir.join(&*path);
        }
    }

    /// The configuration as TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("SceneConfig always serialises")
    }

    /// Check every field's domain; each bound is documented on its field (with its unit), and
    /// every error names the field.
    pub fn validate(&self) -> Result<()> {
        let p = &self.physics;
        if !(p.timestep_s.is_finite() && p.timestep_s > 0.0) {
            return Err(TwinError::config(
                "physics.timestep_s",
                p.timestep_s,
                "must be a positive finite number",
            ));
        }
        if p.timestep_s > 0.01 {
            return Err(TwinError::config(
                "physics.timestep_s",
                p.timestep_s,
                "above 0.01 s the gripper contacts are not resolved",
            ));
        }
        within("physics.timestep_s", p.timestep_s, 1e-5, 0.01, "s")?;
        if !["implicitfast", "implicit", "euler", "rk4"].contains(&p.integrator.as_str()) {
            return Err(TwinError::config(
                "physics.integrator",
                &p.integrator,
                "expected implicitfast, implicit, euler or rk4",
            ));
        }
        if !["elliptic", "pyramidal"].contains(&p.cone.as_str()) {
            return Err(TwinError::config(
                "physics.cone",
                &p.cone,
                "expected elliptic or pyramidal",
            ));
        }
        if !(1..=1000).contains(&p.solver_iterations) {
            return Err(TwinError::config(
                "physics.solver_iterations",
                p.solver_iterations,
                "must be within [1, 1000]",
            ));
        }
        if !(p.solver_tolerance.is_finite() && p.solver_tolerance > 0.0) {
            return Err(TwinError::config(
                "physics.solver_tolerance",
                p.solver_tolerance,
                "must be a positive finite number",
            ));
        }
        within(
            "physics.solver_tolerance",
            p.solver_tolerance,
            0.0,
            0.01,
            "",
        )?;
        if !(p.impratio.is_finite() && p.impratio >= 1.0) {
            return Err(TwinError::config(
                "physics.impratio",
                p.impratio,
                "must be finite and at least 1",
            ));
        }
        within("physics.impratio", p.impratio, 1.0, 1000.0, "")?;
        let c = &self.camera;
        not_empty("camera.name", &c.name)?;
        for (f, v) in [
            ("camera.width_px", c.width_px),
            ("camera.height_px", c.height_px),
        ] {
            if v == 0 || v > 4096 {
                return Err(TwinError::config(f, v, "must be between 1 and 4096"));
            }
        }
        within("camera.fx_px", c.fx_px, 1.0, 100_000.0, "px")?;
        within("camera.fy_px", c.fy_px, 1.0, 100_000.0, "px")?;
        for (f, v, lim) in [
            ("camera.cx_px", c.cx_px, c.width_px),
            ("camera.cy_px", c.cy_px, c.height_px),
        ] {
            if !v.is_finite() || v < 0.0 || v > lim as f64 {
                return Err(TwinError::config(
                    f,
                    v,
                    format!("must lie inside the image (0 … {lim})"),
                ));
            }
        }
        within3("camera.position_m", c.position_m, MAX_CAMERA_DISTANCE_M)?;
        within3("camera.look_at_m", c.look_at_m, MAX_CAMERA_DISTANCE_M)?;
        let d: f64 = (0..3)
            .map(|i| (c.look_at_m[i] - c.position_m[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        if d < 1e-6 {
            return Err(TwinError::config(
                "camera.look_at_m",
                format!("{:?}", c.look_at_m),
                "coincides with camera.position_m",
            ));
        }
        let horiz = ((c.look_at_m[0] - c.position_m[0]).powi(2)
            + (c.look_at_m[1] - c.position_m[1]).powi(2))
        .sqrt();
        if horiz < 1e-6 * d {
            return Err(TwinError::config(
                "camera.look_at_m",
                format!("{:?}", c.look_at_m),
                "optical axis is vertical; the camera's up direction is undefined",
            ));
        }
        within("camera.min_depth_m", c.min_depth_m, 1e-3, 20.0, "m")?;
        within("camera.max_depth_m", c.max_depth_m, 1e-3, 20.0, "m")?;
        if c.min_depth_m >= c.max_depth_m {
            return Err(TwinError::config(
                "camera.min_depth_m",
                c.min_depth_m,
                "must be below camera.max_depth_m",
            ));
        }
        self.validate_object()?;
        if !(0.0..=1.0).contains(&self.task.initial_opening) {
            return Err(TwinError::config(
                "task.initial_opening",
                self.task.initial_opening,
                "must be finite and within [0, 1] (a fraction of the part's range)",
            ));
        }
        not_empty("task.part", &self.task.part)?;
        let o = &self.observation;
        if o.raycast_threads > 256 {
            return Err(TwinError::config(
                "observation.raycast_threads",
                o.raycast_threads,
                "must be at most 256 (0 means one per core)",
            ));
        }
        if o.num_points == 0 || o.num_points > MAX_POINTS {
            return Err(TwinError::config(
                "observation.num_points",
                o.num_points,
                format!("must be within [1, {MAX_POINTS}] (the pixels of a 4096 × 4096 image)"),
            ));
        }
        let n = &o.noise;
        within(
            "observation.noise.sigma_base_m",
            n.sigma_base_m,
            0.0,
            0.1,
            "m",
        )?;
        within(
            "observation.noise.sigma_quadratic_per_m",
            n.sigma_quadratic_per_m,
            0.0,
            0.1,
            "1/m",
        )?;
        if !(0.0..1.0).contains(&n.dropout_probability) {
            return Err(TwinError::config(
                "observation.noise.dropout_probability",
                n.dropout_probability,
                "must be within [0, 1)",
            ));
        }
        not_empty("robot.initial_pose", &self.robot.initial_pose)?;
        if !(0.0..=0.020833).contains(&self.robot.initial_gripper_opening_m) {
            return Err(TwinError::config(
                "robot.initial_gripper_opening_m",
                self.robot.initial_gripper_opening_m,
                "must be within 0 … 0.020833 m",
            ));
        }
        Ok(())
    }

    /// The `[object]` table's checks (see [`SceneConfig::validate`]).
    fn validate_object(&self) -> Result<()> {
        let pose_err = |e: flowbot_objects::PoseError| {
            TwinError::config(format!("object.{}", e.field), num(e.value), e.reason)
        };
        match &self.object {
            ObjectConfig::Cabinet(params) => params.validate().map_err(|e| {
                TwinError::config(format!("object.{}", e.field), num(e.value), e.reason)
            }),
            ObjectConfig::Mjcf(m) => {
                if m.path.as_os_str().is_empty() {
                    return Err(TwinError::config(
                        "object.path",
                        "\"\"",
                        "must not be empty",
                    ));
                }
                not_empty("object.root_body", &m.root_body)?;
                if m.root_body == "world" {
                    return Err(TwinError::config(
                        "object.root_body",
                        "world",
                        "is the world body, which holds the floor and the robot; name the object's own top body",
                    ));
                }
                if m.parts.is_empty() || m.parts.len() > MAX_MJCF_PARTS {
                    return Err(TwinError::config(
                        "object.parts",
                        format!("{} parts", m.parts.len()),
                        format!("must list between 1 and {MAX_MJCF_PARTS} parts"),
                    ));
                }
                for (k, part) in m.parts.iter().enumerate() {
                    not_empty(&format!("object.parts[{k}].name"), &part.name)?;
                    not_empty(&format!("object.parts[{k}].body"), &part.body)?;
                    not_empty(&format!("object.parts[{k}].joint"), &part.joint)?;
                    if let Some(first) = m.parts[..k].iter().position(|q| q.name == part.name) {
                        return Err(TwinError::config(
                            format!("object.parts[{k}].name"),
                            &part.name,
                            format!(
                                "is also the name of object.parts[{first}]; part names must be unique"
                            ),
                        ));
                    }
                    if let Some(first) = m.parts[..k].iter().position(|q| q.joint == part.joint) {
                        return Err(TwinError::config(
                            format!("object.parts[{k}].joint"),
                            &part.joint,
                            format!(
                                "also moves object.parts[{first}] ('{}'); each part needs its own joint",
                                m.parts[first].name
                            ),
                        ));
                    }
                }
                Ok(())
            }
            ObjectConfig::Urdf(u) => {
                for (field, v) in [
                    ("object.joint", &u.joint),
                    ("object.part", &u.part),
                    ("object.name", &u.name),
                ] {
                    not_empty(field, v)?;
                }
                if u.path.as_os_str().is_empty() {
                    return Err(TwinError::config(
                        "object.path",
                        "\"\"",
                        "must not be empty",
                    ));
                }
                let (lo, hi) = flowbot_objects::urdf::SCALE_RANGE;
                if !(lo..=hi).contains(&u.scale) {
                    return Err(TwinError::config(
                        "object.scale",
                        num(u.scale),
                        format!(
                            "must be within [{lo}, {hi}] (a uniform factor, no unit; 1 keeps the file's metres)"
                        ),
                    ));
                }
                u.pose.validate().map_err(pose_err)
            }
            ObjectConfig::Benchmark(b) => {
                not_empty("object.id", &b.id)?;
                match &b.placement {
                    Some(p) => p.validate().map_err(pose_err),
                    None => Ok(()),
                }
            }
        }
    }
}
