//! The MuJoCo twin: compiled scene, firmware-style drives, parts, and the plant interface.

use flowbot_controller::{
    CommandMode, JointCommand, JointState, Plant, PlantStatus, RobotDescription,
};
use flowbot_objects::{JointType, ObjectModel};
use mujoco_rs::mujoco_c::{mjtDisableBit, mjtJoint, mjtWarning};
use mujoco_rs::prelude::*;
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::config::{ObjectConfig, SceneConfig};
use crate::drive::{ARM_DOF, DriveGains, servo_torque};
use crate::error::{Result, TwinError};
use crate::scene::{AssembledScene, assemble};
pub use crate::start_checks::START_PENETRATION_TOLERANCE_M;
use crate::start_checks::{body_label, check_model_finite, check_start_overlap, in_subtree};

/// MuJoCo warning names, index-aligned with `mjtWarning`.
pub const WARNING_NAMES: [&str; 7] = [
    "mjWARN_INERTIA",
    "mjWARN_CONTACTFULL",
    "mjWARN_CNSTRFULL",
    "mjWARN_BADQPOS",
    "mjWARN_BADQVEL",
    "mjWARN_BADQACC",
    "mjWARN_BADCTRL",
];

/// Segmentation label of a geom (and of the points that hit it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
pub enum Segment {
    /// Floor, pedestal-free scene geometry, anything else.
    Background,
    /// The robot (arm, gripper, pedestal).
    Robot,
    /// The object's base (everything of the object that is not a movable part).
    ObjectBase,
    /// Movable part `k` of the object (index into the object's parts).
    Part(usize),
}

impl Segment {
    /// Compact id written to point clouds: 0 background, 1 robot, 2 object base, 3 + k part k.
    pub fn id(self) -> u8 {
        match self {
            Segment::Background => 0,
            Segment::Robot => 1,
            Segment::ObjectBase => 2,
            Segment::Part(k) => 3 + k as u8,
        }
    }
}

/// A movable part resolved against the compiled model.
#[derive(Debug, Clone)]
pub struct PartRuntime {
    /// Short name.
    pub name: String,
    /// Body id of the part's root body.
    pub body_id: usize,
    /// Joint id.
    pub joint_id: usize,
    /// Address in qpos.
    pub qpos_adr: usize,
    /// Revolute or prismatic.
    pub joint_type: JointType,
    /// Closed value [rad] / [m].
    pub closed: f64,
    /// Open value [rad] / [m].
    pub open: f64,
}

/// The digital twin.
pub struct Twin {
    data: MjData<Box<MjModel>>,
    scene: AssembledScene,
    config: SceneConfig,
    robot: RobotDescription,
    arm_qpos: [usize; ARM_DOF],
    arm_dof: [usize; ARM_DOF],
    arm_act: [usize; ARM_DOF],
    effort_nm: [f64; ARM_DOF],
    gripper_act: usize,
    finger_qpos: usize,
    parts: Vec<PartRuntime>,
    target: usize,
    object_root: usize,
    robot_root: usize,
    geom_segment: Vec<Segment>,
    camera_id: usize,
    command: JointCommand<ARM_DOF>,
    gains: DriveGains,
    warnings_seen: [i32; 7],
    fault: Option<String>,
    torque: [f64; ARM_DOF],
    /// Velocity-mode position reference (None outside velocity mode).
    velocity_ref: Option<[f64; ARM_DOF]>,
    /// Fault-injection hooks (simulated hardware faults).
    pub faults: FaultInjection,
    /// The target joint's own (friction loss, damping) while a fault injection locks it.
    unlocked_joint: Option<(f64, f64)>,
    /// Copies of the simulation state for the extra ray-casting threads (their positions are
    /// synchronised before every render).
    ray_scratch: Vec<MjData<Box<MjModel>>>,
}

/// Fault-injection hooks of the simulated hardware, all off by default.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FaultInjection {
    /// From this simulated time on, observations are dropped (the sensor returns nothing) [s].
    pub drop_observations_after_s: Option<f64>,
    /// From this simulated time on, the gripper opens regardless of its command (grasp slip) [s].
    pub gripper_slip_after_s: Option<f64>,
    /// How long the forced opening lasts [s] (none: to the end of the episode).
    pub gripper_slip_for_s: Option<f64>,
    /// From this simulated time on, the target part's joint is locked (huge friction) [s].
    pub lock_part_after_s: Option<f64>,
    /// How long the lock lasts [s] (none: to the end of the episode); then the joint's own
    /// friction is restored.
    pub lock_part_for_s: Option<f64>,
    /// From this simulated time on, observations carry no point of the target part (as if
    /// something hid it from the camera) [s].
    pub hide_part_after_s: Option<f64>,
}

fn lookup(
    model: &MjModel,
    kind: MjtObjBase,
    kind_name: &'static str,
    name: &str,
    context: &str,
) -> Result<usize> {
    model.name_to_id(kind, name).ok_or_else(|| {
        let n = match kind_name {
            "joint" => model.ffi().njnt as usize,
            "body" => model.ffi().nbody as usize,
            "camera" => model.ffi().ncam as usize,
            "site" => model.ffi().nsite as usize,
            "actuator" => model.ffi().nu as usize,
            _ => 0,
        };
        let mut known: Vec<&str> = (0..n)
            .filter_map(|i| model.id_to_name(kind, i))
            .filter(|s| !s.is_empty())
            .collect();
        known.truncate(40);
        TwinError::UnknownName {
            kind: kind_name,
            name: name.to_string(),
            context: context.to_string(),
            known: known.join(", "),
        }
    })
}

/// Names of the hinge and slide joints in the subtree of body `root`.
fn movable_joints_under(model: &MjModel, root: usize) -> Vec<String> {
    let parent = model.body_parentid();
    (0..model.ffi().njnt as usize)
        .filter(|&j| {
            matches!(
                model.jnt_type()[j],
                mjtJoint::mjJNT_HINGE | mjtJoint::mjJNT_SLIDE
            )
        })
        .filter(|&j| {
            let mut b = model.jnt_bodyid()[j] as usize;
            while b != root && b != 0 {
                b = parent[b] as usize;
            }
            b == root
        })
        .filter_map(|j| {
            model
                .id_to_name(MjtObjBase::mjOBJ_JOINT, j)
                .map(str::to_string)
        })
        .collect()
}

impl Twin {
    /// Assemble, compile and initialise the scene.
    ///
    /// Besides MuJoCo's own checks, the compiled scene is refused when a body, geom, joint or site
    /// holds a non-finite number; when the object's root body is the world or the robot's, or a
    /// part's body or joint is not the object's (a part's body must be the body its joint moves,
    /// inside the object's root body); when a part's joint has no range, a reversed range or an
    /// implausible one ([`flowbot_objects::model::implausible_range`]); and when, at the start
    /// state, an object geom penetrates a robot geom or the floor deeper than
    /// [`START_PENETRATION_TOLERANCE_M`].
    pub fn new(config: &SceneConfig) -> Result<Self> {
        let mut scene = assemble(config)?;
        let context = match &config.object {
            ObjectConfig::Cabinet(p) => format!("robot + cabinet '{}'", p.name),
            ObjectConfig::Mjcf(m) => format!("robot + object from {}", m.path.display()),
            ObjectConfig::Urdf(u) => format!("robot + object from URDF {}", u.path.display()),
            ObjectConfig::Benchmark(b) => format!("robot + benchmark instance '{}'", b.id),
        };
        let mut model = MjModel::from_xml_string(&scene.xml).map_err(|e| TwinError::Compile {
            context: context.clone(),
            message: e.to_string(),
        })?;
        check_model_finite(&model, &context)?;
        // Never let MuJoCo silently reset a diverged state: warnings become errors in `step`.
        model.opt_mut().disableflags |= mjtDisableBit::mjDSBL_AUTORESET as i32;
        let robot = RobotDescription::from_mjcf(
            flowbot_robots::sawyer::MJCF,
            "robots/sawyer/sawyer.xml",
            "sawyer",
        )?;

        let ctx = "the assembled scene";
        let mut arm_qpos = [0; ARM_DOF];
        let mut arm_dof = [0; ARM_DOF];
        let mut arm_act = [0; ARM_DOF];
        for (i, name) in robot.chain.joint_names().iter().enumerate() {
            let j = lookup(&model, MjtObjBase::mjOBJ_JOINT, "joint", name, ctx)?;
            arm_qpos[i] = model.jnt_qposadr()[j] as usize;
            arm_dof[i] = model.jnt_dofadr()[j] as usize;
            arm_act[i] = lookup(
                &model,
                MjtObjBase::mjOBJ_ACTUATOR,
                "actuator",
                &format!("{name}_motor"),
                ctx,
            )?;
        }
        let gripper_act = lookup(
            &model,
            MjtObjBase::mjOBJ_ACTUATOR,
            "actuator",
            flowbot_robots::sawyer::GRIPPER_ACTUATOR,
            ctx,
        )?;
        let lf = lookup(
            &model,
            MjtObjBase::mjOBJ_JOINT,
            "joint",
            flowbot_robots::sawyer::FINGER_JOINTS[0],
            ctx,
        )?;
        let finger_qpos = model.jnt_qposadr()[lf] as usize;
        let robot_root = lookup(
            &model,
            MjtObjBase::mjOBJ_BODY,
            "body",
            flowbot_robots::sawyer::ROOT_BODY,
            ctx,
        )?;
        let object_ctx = format!("object '{}'", scene.object.name);
        let is_mjcf = matches!(config.object, ObjectConfig::Mjcf(_));
        // Field names of the user's MJCF object; the generated objects name their parts.
        let part_field = |k: usize, name: &str, what: &str| {
            if is_mjcf {
                format!("object.parts[{k}].{what}")
            } else {
                format!("object part '{name}' {what}")
            }
        };
        let object_root = lookup(
            &model,
            MjtObjBase::mjOBJ_BODY,
            "body",
            &scene.object.root_body,
            &object_ctx,
        )?;
        let parent = model.body_parentid().to_vec();
        let root_field = if is_mjcf {
            "object.root_body"
        } else {
            "object root body"
        };
        if object_root == 0 {
            return Err(TwinError::config(
                root_field,
                &scene.object.root_body,
                "is the world body, which holds the floor and the robot; name the object's own top body",
            ));
        }
        if in_subtree(&parent, object_root, robot_root)
            || in_subtree(&parent, robot_root, object_root)
        {
            return Err(TwinError::config(
                root_field,
                &scene.object.root_body,
                format!(
                    "is part of the robot (its body tree contains or lies inside the robot's root body '{}'); name the object's own top body",
                    flowbot_robots::sawyer::ROOT_BODY
                ),
            ));
        }
        let mut parts = Vec::new();
        for (k, spec) in scene.object.parts.iter_mut().enumerate() {
            let body_id = lookup(
                &model,
                MjtObjBase::mjOBJ_BODY,
                "body",
                &spec.body,
                &object_ctx,
            )?;
            if !in_subtree(&parent, body_id, object_root) {
                return Err(TwinError::config(
                    part_field(k, &spec.name, "body"),
                    &spec.body,
                    format!(
                        "part '{}': the body is not inside the object's root body '{}'{}",
                        spec.name,
                        scene.object.root_body,
                        if in_subtree(&parent, body_id, robot_root) {
                            " (it is the robot's)"
                        } else {
                            ""
                        }
                    ),
                ));
            }
            // An unknown name lists the object's hinge and slide joints: a body without a joint
            // (a fixed one) cannot be a part.
            let joint_id = model
                .name_to_id(MjtObjBase::mjOBJ_JOINT, &spec.joint)
                .ok_or_else(|| TwinError::UnknownName {
                    kind: "joint",
                    name: spec.joint.clone(),
                    context: format!(
                        "part '{}' of {object_ctx} (a body without a hinge or slide joint is fixed and cannot be a part)",
                        spec.name
                    ),
                    known: movable_joints_under(&model, object_root).join(", "),
                })?;
            let joint_body = model.jnt_bodyid()[joint_id] as usize;
            if !in_subtree(&parent, joint_body, object_root) {
                return Err(TwinError::config(
                    part_field(k, &spec.name, "joint"),
                    &spec.joint,
                    format!(
                        "part '{}': the joint moves body '{}', which is not inside the object's root body '{}'{}; the object's movable joints: {}",
                        spec.name,
                        body_label(&model, joint_body),
                        scene.object.root_body,
                        if in_subtree(&parent, joint_body, robot_root) {
                            " (it is the robot's)"
                        } else {
                            ""
                        },
                        movable_joints_under(&model, object_root).join(", ")
                    ),
                ));
            }
            if joint_body != body_id {
                return Err(TwinError::config(
                    part_field(k, &spec.name, "body"),
                    &spec.body,
                    format!(
                        "part '{}': joint '{}' moves body '{}', not '{}'; the part's body must be the body its joint moves (set body = \"{}\")",
                        spec.name,
                        spec.joint,
                        body_label(&model, joint_body),
                        spec.body,
                        body_label(&model, joint_body)
                    ),
                ));
            }
            let jt = model.jnt_type()[joint_id];
            let joint_type = match jt {
                mjtJoint::mjJNT_HINGE => JointType::Revolute,
                mjtJoint::mjJNT_SLIDE => JointType::Prismatic,
                other => {
                    return Err(TwinError::config(
                        part_field(k, &spec.name, "joint"),
                        &spec.joint,
                        format!(
                            "is a {other:?} joint; only hinge and slide joints can be articulated"
                        ),
                    ));
                }
            };
            let r = model.jnt_range()[joint_id];
            if !model.jnt_limited()[joint_id] {
                let reason = if r[0] > r[1] {
                    format!(
                        "its range is reversed: lower {} > upper {}; write range=\"{} {}\" (closed = lower end, open = upper end)",
                        r[0], r[1], r[1], r[0]
                    )
                } else {
                    "has no range; closed and open states are the ends of the joint range".into()
                };
                return Err(TwinError::config(
                    part_field(k, &spec.name, "joint"),
                    &spec.joint,
                    reason,
                ));
            }
            if is_mjcf {
                spec.joint_type = joint_type;
                spec.closed = r[0];
                spec.open = r[1];
            }
            if let Some(reason) =
                flowbot_objects::model::implausible_range(joint_type, spec.closed, spec.open)
            {
                return Err(TwinError::config(
                    part_field(k, &spec.name, "joint"),
                    &spec.joint,
                    format!(
                        "closed {} and open {} {}: {reason}",
                        spec.closed,
                        spec.open,
                        match joint_type {
                            JointType::Revolute => "rad",
                            JointType::Prismatic => "m",
                        }
                    ),
                ));
            }
            parts.push(PartRuntime {
                name: spec.name.clone(),
                body_id,
                joint_id,
                qpos_adr: model.jnt_qposadr()[joint_id] as usize,
                joint_type,
                closed: spec.closed,
                open: spec.open,
            });
        }
        for (k, p) in parts.iter().enumerate() {
            if let Some(first) = parts[..k].iter().position(|q| q.name == p.name) {
                return Err(TwinError::config(
                    part_field(k, &p.name, "name"),
                    &p.name,
                    format!("is also the name of part {first}; part names must be unique"),
                ));
            }
            if let Some(first) = parts[..k].iter().position(|q| q.joint_id == p.joint_id) {
                return Err(TwinError::config(
                    part_field(k, &p.name, "joint"),
                    &scene.object.parts[k].joint,
                    format!(
                        "also moves part '{}'; each part needs its own joint",
                        parts[first].name
                    ),
                ));
            }
        }
        let target = parts
            .iter()
            .position(|p| p.name == config.task.part)
            .ok_or_else(|| TwinError::UnknownName {
                kind: "part",
                name: config.task.part.clone(),
                context: format!("task.part of {object_ctx}"),
                known: parts
                    .iter()
                    .map(|p| p.name.clone())
                    .collect::<Vec<_>>()
                    .join(", "),
            })?;
        let camera_id = lookup(
            &model,
            MjtObjBase::mjOBJ_CAMERA,
            "camera",
            &config.camera.name,
            "camera.name",
        )?;

        // Segmentation per geom: walk up the body tree.
        let mut geom_segment = Vec::with_capacity(model.ffi().ngeom as usize);
        for &b0 in model.geom_bodyid() {
            let mut b = b0 as usize;
            let seg = loop {
                if b == robot_root {
                    break Segment::Robot;
                }
                if let Some(k) = parts.iter().position(|p| p.body_id == b) {
                    break Segment::Part(k);
                }
                if b == object_root {
                    break Segment::ObjectBase;
                }
                if b == 0 {
                    break Segment::Background;
                }
                b = parent[b] as usize;
            };
            geom_segment.push(seg);
        }

        let mut data = MjData::new(Box::new(model));
        let pose = robot
            .pose(&config.robot.initial_pose)
            .map_err(|_| TwinError::UnknownName {
                kind: "pose",
                name: config.robot.initial_pose.clone(),
                context: "robot.initial_pose".into(),
                known: robot.poses.keys().cloned().collect::<Vec<_>>().join(", "),
            })?;
        let mut q0 = [0.0; ARM_DOF];
        q0.copy_from_slice(pose);
        {
            let qpos = data.qpos_mut();
            for i in 0..ARM_DOF {
                qpos[arm_qpos[i]] = q0[i];
            }
            qpos[finger_qpos] = config.robot.initial_gripper_opening_m;
            let rf = finger_qpos + 1;
            qpos[rf] = config.robot.initial_gripper_opening_m;
            for p in &parts {
                qpos[p.qpos_adr] = p.closed + config.task.initial_opening * (p.open - p.closed);
            }
        }
        let command = JointCommand::hold(q0, config.robot.initial_gripper_opening_m);
        let mut twin = Twin {
            data,
            scene,
            config: config.clone(),
            robot,
            arm_qpos,
            arm_dof,
            arm_act,
            effort_nm: [80.0, 80.0, 40.0, 40.0, 9.0, 9.0, 9.0],
            gripper_act,
            finger_qpos,
            parts,
            target,
            object_root,
            robot_root,
            geom_segment,
            camera_id,
            command,
            gains: DriveGains::default(),
            warnings_seen: [0; 7],
            fault: None,
            torque: [0.0; ARM_DOF],
            velocity_ref: None,
            faults: FaultInjection::default(),
            unlocked_joint: None,
            ray_scratch: Vec::new(),
        };
        twin.effort_nm.copy_from_slice(&twin.robot.limits.effort_nm);
        twin.apply_command();
        twin.data.forward();
        twin.check_warnings()?;
        check_start_overlap(&mut twin.data, &twin.geom_segment)?;
        Ok(twin)
    }

    /// The configuration the twin was built from.
    pub fn config(&self) -> &SceneConfig {
        &self.config
    }

    /// The assembled MJCF text.
    pub fn scene_xml(&self) -> &str {
        &self.scene.xml
    }

    /// The object description.
    pub fn object(&self) -> &ObjectModel {
        &self.scene.object
    }

    /// The robot description (parsed from the same MJCF the scene compiled).
    pub fn robot(&self) -> &RobotDescription {
        &self.robot
    }

    /// Movable parts.
    pub fn parts(&self) -> &[PartRuntime] {
        &self.parts
    }

    /// Index of the task's target part.
    pub fn target_part(&self) -> usize {
        self.target
    }

    /// Body id of the object's root.
    pub fn object_root_body(&self) -> usize {
        self.object_root
    }

    /// Body id of the robot's root.
    pub fn robot_root_body(&self) -> usize {
        self.robot_root
    }

    /// Segmentation label of every geom.
    pub fn geom_segments(&self) -> &[Segment] {
        &self.geom_segment
    }

    /// Render observations from another MJCF camera of the scene (its pose; the intrinsics stay
    /// those of `camera` in the config).
    pub fn use_camera(&mut self, name: &str) -> Result<()> {
        self.camera_id = lookup(
            self.data.model(),
            MjtObjBase::mjOBJ_CAMERA,
            "camera",
            name,
            "the scene",
        )?;
        Ok(())
    }

    /// Camera id of the configured depth camera.
    pub fn camera_id(&self) -> usize {
        self.camera_id
    }

    /// The compiled model.
    pub fn model(&self) -> &MjModel {
        self.data.model()
    }

    /// The simulation data.
    pub fn data(&self) -> &MjData<Box<MjModel>> {
        &self.data
    }

    /// The main simulation state and the scratch states for `threads − 1` extra ray-casting
    /// threads, each with the main state's positions and the poses computed from them.
    pub(crate) fn ray_states(
        &mut self,
        threads: usize,
    ) -> (&mut MjData<Box<MjModel>>, &mut [MjData<Box<MjModel>>]) {
        let extra = threads.saturating_sub(1);
        while self.ray_scratch.len() < extra {
            self.ray_scratch.push(self.data.clone());
        }
        for s in &mut self.ray_scratch[..extra] {
            // Positions (joints and mocap bodies) fully determine the poses the ray caster reads.
            s.qpos_mut().copy_from_slice(self.data.qpos());
            s.mocap_pos_mut().copy_from_slice(self.data.mocap_pos());
            s.mocap_quat_mut().copy_from_slice(self.data.mocap_quat());
            s.kinematics();
        }
        (&mut self.data, &mut self.ray_scratch[..extra])
    }

    /// Mutable simulation data (for tests and tools; call [`Twin::forward`] after editing state).
    pub fn data_mut(&mut self) -> &mut MjData<Box<MjModel>> {
        &mut self.data
    }

    /// Simulated time [s].
    pub fn time_s(&self) -> f64 {
        self.data.time()
    }

    /// Physics timestep [s].
    pub fn timestep_s(&self) -> f64 {
        self.data.model().opt().timestep
    }

    /// Recompute positions-dependent quantities (kinematics, camera poses) after editing state.
    pub fn forward(&mut self) -> Result<()> {
        self.data.forward();
        self.check_warnings()
    }

    /// Joint id by name, with an error listing known joints.
    pub fn joint_id(&self, name: &str) -> Result<usize> {
        lookup(
            self.data.model(),
            MjtObjBase::mjOBJ_JOINT,
            "joint",
            name,
            "the scene",
        )
    }

    /// Position of a one-dof joint by name [rad] or [m].
    pub fn joint_qpos(&self, name: &str) -> Result<f64> {
        let j = self.joint_id(name)?;
        Ok(self.data.qpos()[self.data.model().jnt_qposadr()[j] as usize])
    }

    /// Set a one-dof joint's position by name and recompute kinematics.
    pub fn set_joint_qpos(&mut self, name: &str, value: f64) -> Result<()> {
        if !value.is_finite() {
            return Err(TwinError::InvalidCommand {
                field: format!("joint '{name}' position"),
                value,
                reason: "not finite".into(),
            });
        }
        let j = self.joint_id(name)?;
        let adr = self.data.model().jnt_qposadr()[j] as usize;
        self.data.qpos_mut()[adr] = value;
        self.forward()
    }

    /// Set part `k` to a fraction of its range (0 closed, 1 open) and recompute kinematics.
    pub fn set_part_opening(&mut self, k: usize, fraction: f64) -> Result<()> {
        let p = self.parts.get(k).ok_or_else(|| TwinError::UnknownName {
            kind: "part index",
            name: k.to_string(),
            context: "set_part_opening".into(),
            known: format!("0 … {}", self.parts.len().saturating_sub(1)),
        })?;
        let v = p.closed + fraction * (p.open - p.closed);
        let adr = p.qpos_adr;
        self.data.qpos_mut()[adr] = v;
        self.forward()
    }

    /// Current joint value of part `k`.
    pub fn part_qpos(&self, k: usize) -> f64 {
        self.data.qpos()[self.parts[k].qpos_adr]
    }

    /// Arm joint positions [rad].
    pub fn arm_qpos(&self) -> [f64; ARM_DOF] {
        let q = self.data.qpos();
        std::array::from_fn(|i| q[self.arm_qpos[i]])
    }

    /// Set arm joint positions [rad] (teleport; zero velocity) and recompute kinematics.
    pub fn set_arm_qpos(&mut self, q: &[f64; ARM_DOF]) -> Result<()> {
        if let Some(i) = q.iter().position(|v| !v.is_finite()) {
            return Err(TwinError::InvalidCommand {
                field: format!("arm position[{i}]"),
                value: q[i],
                reason: "not finite".into(),
            });
        }
        for i in 0..ARM_DOF {
            let a = self.arm_qpos[i];
            let d = self.arm_dof[i];
            self.data.qpos_mut()[a] = q[i];
            self.data.qvel_mut()[d] = 0.0;
        }
        self.forward()
    }

    /// Index of a site by name (the error lists the known sites).
    pub fn site_id(&self, name: &str) -> Result<usize> {
        lookup(
            self.data.model(),
            MjtObjBase::mjOBJ_SITE,
            "site",
            name,
            "the scene",
        )
    }

    /// World position of site `id` (see [`Twin::site_id`]) after the last step [m].
    pub fn site_position(&self, id: usize) -> [f64; 3] {
        self.data.site_xpos()[id]
    }

    /// World pose of a site by name.
    pub fn site_pose(&self, name: &str) -> Result<Isometry3<f64>> {
        let id = lookup(
            self.data.model(),
            MjtObjBase::mjOBJ_SITE,
            "site",
            name,
            "the scene",
        )?;
        let p = self.data.site_xpos()[id];
        let m = self.data.site_xmat()[id];
        let r = Matrix3::new(m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8]);
        let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
        Ok(Isometry3::from_parts(
            Translation3::new(p[0], p[1], p[2]),
            rot,
        ))
    }

    /// World pose (position, rotation matrix) of the depth camera; the camera looks along −z.
    pub fn camera_pose(&self) -> (Vector3<f64>, Matrix3<f64>) {
        let p = self.data.cam_xpos()[self.camera_id];
        let m = self.data.cam_xmat()[self.camera_id];
        (
            Vector3::new(p[0], p[1], p[2]),
            Matrix3::new(m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8]),
        )
    }

    /// Validate and latch a command; it is applied on every physics step until replaced.
    pub fn set_command(&mut self, cmd: &JointCommand<ARM_DOF>) -> Result<()> {
        if let Some((field, i, value)) = cmd.first_non_finite() {
            let f = if field == "gripper_opening_m" {
                field.to_string()
            } else {
                format!("{field}[{i}]")
            };
            return Err(TwinError::InvalidCommand {
                field: f,
                value,
                reason: "not finite".into(),
            });
        }
        if cmd.mode == CommandMode::Position {
            for i in 0..ARM_DOF {
                let (lo, hi) = (
                    self.robot.limits.position_min_rad[i],
                    self.robot.limits.position_max_rad[i],
                );
                if cmd.position_rad[i] < lo || cmd.position_rad[i] > hi {
                    return Err(TwinError::InvalidCommand {
                        field: format!("position_rad[{i}] ({})", self.robot.chain.joint_names()[i]),
                        value: cmd.position_rad[i],
                        reason: format!("outside the joint range [{lo}, {hi}]"),
                    });
                }
            }
        }
        self.command = *cmd;
        Ok(())
    }

    /// The latched command.
    pub fn command(&self) -> &JointCommand<ARM_DOF> {
        &self.command
    }

    /// Servo torque applied on the last step (before MuJoCo's gravity compensation) [N·m].
    pub fn servo_torque_nm(&self) -> [f64; ARM_DOF] {
        self.torque
    }

    fn apply_command(&mut self) {
        let q = self.data.qpos();
        let qd = self.data.qvel();
        let qa: [f64; ARM_DOF] = std::array::from_fn(|i| q[self.arm_qpos[i]]);
        let qda: [f64; ARM_DOF] = std::array::from_fn(|i| qd[self.arm_dof[i]]);
        let mut tau = [0.0; ARM_DOF];
        let mut cmd = self.command;
        if cmd.mode == CommandMode::Velocity {
            let dt = self.data.model().opt().timestep;
            let lim = &self.robot.limits;
            let r = self.velocity_ref.get_or_insert(qa);
            for i in 0..ARM_DOF {
                r[i] = (r[i] + cmd.velocity_rad_s[i] * dt)
                    .clamp(lim.position_min_rad[i], lim.position_max_rad[i]);
            }
            cmd.position_rad = *r;
        } else {
            self.velocity_ref = None;
        }
        servo_torque(&self.gains, &cmd, &qa, &qda, &mut tau);
        for (t, lim) in tau.iter_mut().zip(self.effort_nm) {
            *t = t.clamp(-lim, lim);
        }
        self.torque = tau;
        let mut g = self
            .command
            .gripper_opening_m
            .clamp(0.0, flowbot_robots::sawyer::FINGER_TRAVEL_M);
        let t = self.data.time();
        if self
            .faults
            .gripper_slip_after_s
            .is_some_and(|t0| t >= t0 && self.faults.gripper_slip_for_s.is_none_or(|d| t < t0 + d))
        {
            g = flowbot_robots::sawyer::FINGER_TRAVEL_M;
        }
        let locked = self
            .faults
            .lock_part_after_s
            .is_some_and(|t0| t >= t0 && self.faults.lock_part_for_s.is_none_or(|d| t < t0 + d));
        let dof = self.data.model().jnt_dofadr()[self.parts[self.target].joint_id] as usize;
        // Locked: a friction loss far above any force the arm can apply, and a damping that
        // keeps the soft friction constraint from creeping under a sustained push (the
        // implicitfast integrator treats damping implicitly).
        match (locked, self.unlocked_joint) {
            (true, None) => {
                let m = self.data.model();
                self.unlocked_joint = Some((m.dof_frictionloss()[dof], m.dof_damping()[dof]));
                // SAFETY: only scalar parameters of the model change; the layout stays the same.
                unsafe {
                    let m = self.data.model_mut();
                    m.dof_frictionloss_mut()[dof] = 1e4;
                    m.dof_damping_mut()[dof] = 1e5;
                }
            }
            (false, Some((frictionloss, damping))) => {
                self.unlocked_joint = None;
                // SAFETY: as above.
                unsafe {
                    let m = self.data.model_mut();
                    m.dof_frictionloss_mut()[dof] = frictionloss;
                    m.dof_damping_mut()[dof] = damping;
                }
            }
            _ => {}
        }
        let ctrl = self.data.ctrl_mut();
        for i in 0..ARM_DOF {
            ctrl[self.arm_act[i]] = tau[i];
        }
        ctrl[self.gripper_act] = g;
    }

    fn check_warnings(&mut self) -> Result<()> {
        let w = self.data.warning();
        for i in 0..mjtWarning::mjNWARNING as usize {
            if w[i].number > self.warnings_seen[i] {
                let err = TwinError::Simulation {
                    time_s: self.data.time(),
                    warning: WARNING_NAMES[i],
                    info: w[i].lastinfo,
                };
                self.warnings_seen[i] = w[i].number;
                self.fault = Some(err.to_string());
                return Err(err);
            }
        }
        Ok(())
    }

    /// The fault that stopped the simulation, if any.
    pub fn fault(&self) -> Option<&str> {
        self.fault.as_deref()
    }

    /// One physics step with the latched command. After a fault every call returns the fault.
    pub fn step(&mut self) -> Result<()> {
        if let Some(f) = &self.fault {
            return Err(TwinError::Mjcf {
                source_name: "twin".into(),
                message: format!("simulation is faulted: {f}"),
            });
        }
        self.apply_command();
        self.data.step();
        self.check_warnings()?;
        if let Some(i) = self.data.qpos().iter().position(|v| !v.is_finite()) {
            let err = TwinError::Simulation {
                time_s: self.data.time(),
                warning: "non-finite qpos",
                info: i as i32,
            };
            self.fault = Some(err.to_string());
            return Err(err);
        }
        Ok(())
    }

    /// `n` physics steps.
    pub fn step_n(&mut self, n: usize) -> Result<()> {
        for _ in 0..n {
            self.step()?;
        }
        Ok(())
    }

    /// Joint state of the arm and gripper.
    pub fn joint_state(&self) -> JointState<ARM_DOF> {
        let q = self.data.qpos();
        let qd = self.data.qvel();
        let f = self.data.qfrc_actuator();
        JointState {
            time_s: self.data.time(),
            position_rad: std::array::from_fn(|i| q[self.arm_qpos[i]]),
            velocity_rad_s: std::array::from_fn(|i| qd[self.arm_dof[i]]),
            effort_nm: std::array::from_fn(|i| f[self.arm_dof[i]]),
            gripper_opening_m: q[self.finger_qpos],
        }
    }
}

impl Plant<ARM_DOF> for Twin {
    fn read(&mut self, state: &mut JointState<ARM_DOF>) -> PlantStatus {
        if let Some(f) = &self.fault {
            return PlantStatus::Fault { reason: f.clone() };
        }
        *state = self.joint_state();
        PlantStatus::Ok
    }

    fn write(&mut self, command: &JointCommand<ARM_DOF>) -> PlantStatus {
        match self.set_command(command) {
            Ok(()) => PlantStatus::Ok,
            Err(TwinError::InvalidCommand {
                field,
                value,
                reason,
            }) => PlantStatus::CommandRejected {
                field,
                reason: format!("{value}: {reason}"),
            },
            Err(e) => PlantStatus::Fault {
                reason: e.to_string(),
            },
        }
    }

    fn advance(&mut self, period_s: f64) -> PlantStatus {
        let n = (period_s / self.timestep_s()).round().max(1.0) as usize;
        match self.step_n(n) {
            Ok(()) => PlantStatus::Ok,
            Err(e) => PlantStatus::Fault {
                reason: e.to_string(),
            },
        }
    }
}
