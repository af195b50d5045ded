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
    /// Physics timestep [s].
    pub timestep_s: f64,
    /// MuJoCo integrator: "implicitfast", "implicit", "euler" or "rk4".
    pub integrator: String,
    /// Maximum constraint-solver iterations per step.
    pub solver_iterations: u32,
    /// Solver tolerance.
    pub solver_tolerance: f64,
    /// Friction cone: "elliptic" or "pyramidal".
    pub cone: String,
    /// Ratio of frictional to normal constraint impedance.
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
    /// Image width [px].
    pub width_px: u32,
    /// Image height [px].
    pub height_px: u32,
    /// Focal length x [px].
    pub fx_px: f64,
    /// Focal length y [px].
    pub fy_px: f64,
    /// Principal point x [px].
    pub cx_px: f64,
    /// Principal point y [px].
    pub cy_px: f64,
    /// Camera position in the world [m].
    pub position_m: [f64; 3],
    /// Point the optical axis passes through [m].
    pub look_at_m: [f64; 3],
    /// Nearest valid depth [m] (closer returns are dropped, as on the sensor).
    pub min_depth_m: f64,
    /// Farthest valid depth [m].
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
    /// Place it elsewhere than its category's default (handle position and yaw).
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
    /// Path of the MJCF file.
    pub path: PathBuf,
    /// Name of the object's root body.
    pub root_body: String,
    /// Movable parts: (part name, body, joint). Joint type and range come from the compiled model.
    pub parts: Vec<MjcfPart>,
}

/// A movable part of a user MJCF object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MjcfPart {
    /// Short name.
    pub name: String,
    /// Body whose subtree is the part.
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
    /// Path of the URDF file.
    pub path: PathBuf,
    /// URDF joint that moves the part: closed = its lower limit, open = its upper limit.
    pub joint: String,
    /// Short name of the part (what `task.part` names).
    #[serde(default = "default_urdf_part")]
    pub part: String,
    /// Instance name; prefixes every MJCF name (`{name}/link`, `{name}/joint`).
    #[serde(default = "default_urdf_name")]
    pub name: String,
    /// Uniform scale of the geometry (and of prismatic ranges).
    #[serde(default = "default_urdf_scale")]
    pub scale: f64,
    /// Placement of the URDF's root link in the world.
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
    /// Joint value of every part at the start, as a fraction of its range (0 = closed, 1 = open).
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
    /// Number of points after farthest point sampling (fewer if fewer are visible).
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
    /// Range-independent part of σ [m].
    pub sigma_base_m: f64,
    /// Coefficient of z² in σ [1/m].
    pub sigma_quadratic_per_m: f64,
    /// Probability that a pixel returns no depth.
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
    /// Initial gripper opening per finger [m].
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

fn positive(field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(TwinError::config(
            field,
            v,
            "must be a positive finite number",
        ))
    }
}

fn finite3(field: &str, v: [f64; 3]) -> Result<()> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => Err(TwinError::config(
            format!("{field}[{i}]"),
            v[i],
            "must be finite",
        )),
    }
}

impl SceneConfig {
    /// Read a TOML file; unknown keys and bad values are errors naming the field.
    pub fn from_toml_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| TwinError::ConfigFile {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// Parse TOML text (`source` names it in errors) and validate.
    pub fn from_toml_str(text: &str, source: &str) -> Result<Self> {
        let cfg: SceneConfig = toml::from_str(text).map_err(|e| TwinError::ConfigFile {
            path: source.to_string(),
            message: e.to_string(),
        })?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// The configuration as TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("SceneConfig always serialises")
    }

    /// Check every field's domain.
    pub fn validate(&self) -> Result<()> {
        let p = &self.physics;
        positive("physics.timestep_s", p.timestep_s)?;
        if p.timestep_s > 0.01 {
            return Err(TwinError::config(
                "physics.timestep_s",
                p.timestep_s,
                "above 0.01 s the gripper contacts are not resolved",
            ));
        }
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
        if p.solver_iterations == 0 {
            return Err(TwinError::config(
                "physics.solver_iterations",
                0,
                "must be at least 1",
            ));
        }
        positive("physics.solver_tolerance", p.solver_tolerance)?;
        if !(p.impratio.is_finite() && p.impratio >= 1.0) {
            return Err(TwinError::config(
                "physics.impratio",
                p.impratio,
                "must be finite and at least 1",
            ));
        }
        let c = &self.camera;
        if c.name.is_empty() {
            return Err(TwinError::config(
                "camera.name",
                "\"\"",
                "must not be empty",
            ));
        }
        for (f, v) in [
            ("camera.width_px", c.width_px),
            ("camera.height_px", c.height_px),
        ] {
            if v == 0 || v > 4096 {
                return Err(TwinError::config(f, v, "must be between 1 and 4096"));
            }
        }
        positive("camera.fx_px", c.fx_px)?;
        positive("camera.fy_px", c.fy_px)?;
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
        finite3("camera.position_m", c.position_m)?;
        finite3("camera.look_at_m", c.look_at_m)?;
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
        positive("camera.min_depth_m", c.min_depth_m)?;
        positive("camera.max_depth_m", c.max_depth_m)?;
        if c.min_depth_m >= c.max_depth_m {
            return Err(TwinError::config(
                "camera.min_depth_m",
                c.min_depth_m,
                "must be below camera.max_depth_m",
            ));
        }
        if let ObjectConfig::Cabinet(params) = &self.object {
            params
                .validate()
                .map_err(|e| TwinError::config(format!("object.{}", e.field), e.value, e.reason))?;
        }
        if let ObjectConfig::Urdf(u) = &self.object {
            for (field, v) in [
                ("object.joint", &u.joint),
                ("object.part", &u.part),
                ("object.name", &u.name),
            ] {
                if v.is_empty() {
                    return Err(TwinError::config(field, "\"\"", "must not be empty"));
                }
            }
            if u.path.as_os_str().is_empty() {
                return Err(TwinError::config(
                    "object.path",
                    "\"\"",
                    "must not be empty",
                ));
            }
            positive("object.scale", u.scale)?;
            finite3("object.pose.position_m", u.pose.position_m)?;
            if !u.pose.yaw_rad.is_finite() {
                return Err(TwinError::config(
                    "object.pose.yaw_rad",
                    u.pose.yaw_rad,
                    "must be finite",
                ));
            }
        }
        if !(0.0..=1.0).contains(&self.task.initial_opening) {
            return Err(TwinError::config(
                "task.initial_opening",
                self.task.initial_opening,
                "must be within 0 … 1",
            ));
        }
        let o = &self.observation;
        if o.raycast_threads > 256 {
            return Err(TwinError::config(
                "observation.raycast_threads",
                o.raycast_threads,
                "must be at most 256 (0 means one per core)",
            ));
        }
        if o.num_points == 0 {
            return Err(TwinError::config(
                "observation.num_points",
                0,
                "must be at least 1",
            ));
        }
        let n = &o.noise;
        for (f, v) in [
            ("observation.noise.sigma_base_m", n.sigma_base_m),
            (
                "observation.noise.sigma_quadratic_per_m",
                n.sigma_quadratic_per_m,
            ),
        ] {
            if !v.is_finite() || v < 0.0 {
                return Err(TwinError::config(f, v, "must be finite and not negative"));
            }
        }
        if !(0.0..1.0).contains(&n.dropout_probability) {
            return Err(TwinError::config(
                "observation.noise.dropout_probability",
                n.dropout_probability,
                "must be within [0, 1)",
            ));
        }
        if !(0.0..=0.020833).contains(&self.robot.initial_gripper_opening_m) {
            return Err(TwinError::config(
                "robot.initial_gripper_opening_m",
                self.robot.initial_gripper_opening_m,
                "must be within 0 … 0.020833 m",
            ));
        }
        Ok(())
    }
}
