//! Controller configuration (serde + TOML), validated field by field.

use serde::{Deserialize, Serialize};

use crate::articulation::InferenceConfig;
use crate::ik::IkConfig;
use crate::motion::{JointScaling, PathLimits};
use crate::planning::ContactConfig;

/// Manipulation policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Policy {
    /// FlowBot++: combined (Gram-Schmidt) inference, execute H steps, re-observe, replan.
    FlowbotPp,
    /// FlowBot++ without the Gram-Schmidt correction.
    ApOnly,
    /// FlowBot3D: re-observe every step and move the grasp along the predicted flow.
    Flowbot3d,
    /// FlowBot++ without MPC: one plan from the first observation, executed to the end.
    OpenLoop,
    /// Normal Direction baseline: move along the surface normal at the contact, toward the camera.
    NormalDirection,
}

impl Policy {
    /// Every policy, in table order.
    pub const ALL: [Policy; 5] = [
        Policy::FlowbotPp,
        Policy::ApOnly,
        Policy::Flowbot3d,
        Policy::OpenLoop,
        Policy::NormalDirection,
    ];

    /// Name used on the command line and in tables.
    pub fn name(&self) -> &'static str {
        match self {
            Policy::FlowbotPp => "flowbot_pp",
            Policy::ApOnly => "ap_only",
            Policy::Flowbot3d => "flowbot3d",
            Policy::OpenLoop => "open_loop",
            Policy::NormalDirection => "normal_direction",
        }
    }
}

/// Cartesian impedance used while the gripper holds the part.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ImpedanceConfig {
    /// Translational stiffness [N/m].
    pub stiffness_n_m: f64,
    /// Translational damping [N·s/m].
    pub damping_n_s_m: f64,
    /// Rotational stiffness [N·m/rad].
    pub rotational_stiffness_nm_rad: f64,
    /// Rotational damping [N·m·s/rad].
    pub rotational_damping_nm_s_rad: f64,
    /// Force clamp [N]: an axis error gives at most this force.
    pub max_force_n: f64,
    /// Moment clamp [N·m].
    pub max_moment_nm: f64,
    /// Null-space joint stiffness toward the reference [N·m/rad].
    pub null_stiffness_nm_rad: f64,
    /// Null-space joint damping [N·m·s/rad].
    pub null_damping_nm_s_rad: f64,
    /// Unclamped force above which, sustained, the force reflex fires [N].
    pub force_reflex_n: f64,
    /// How long the force may stay above `force_reflex_n` [s].
    pub force_reflex_time_s: f64,
}

impl Default for ImpedanceConfig {
    fn default() -> Self {
        ImpedanceConfig {
            // Soft enough that a wrong axis costs little force while the part's own kinematics
            // guides the grasp (learned perception, cabinet door over 20 seeds with measured-pose
            // replanning: 800 N/m 50 %, 400 N/m 90 %); about critically damped for the arm's
            // 2–4 kg effective mass at the gripper.
            stiffness_n_m: 400.0,
            damping_n_s_m: 60.0,
            rotational_stiffness_nm_rad: 40.0,
            rotational_damping_nm_s_rad: 3.0,
            // Well below the pads' friction capacity (2 pads × μ 1.5 × 20 N = 60 N), so a blocked part
            // stops the arm (no-progress reflex) instead of pulling out of the grasp.
            max_force_n: 25.0,
            max_moment_nm: 6.0,
            null_stiffness_nm_rad: 20.0,
            null_damping_nm_s_rad: 2.0,
            force_reflex_n: 150.0,
            force_reflex_time_s: 0.5,
        }
    }
}

/// Largest accepted `max_regrasps`.
pub const MAX_REGRASPS: usize = 5;

/// Largest accepted `max_stall_recoveries`.
pub const MAX_STALL_RECOVERIES: usize = 5;

/// The most steps of a horizon or of one episode ([`ControllerConfig::horizon_steps`],
/// [`ControllerConfig::max_steps`]).
pub const MAX_PLAN_STEPS: usize = 1000;
/// The smallest revolute step size [rad] (0.1°).
pub const MIN_REVOLUTE_STEP_RAD: f64 = 0.1 * (std::f64::consts::PI / 180.0);
/// The largest revolute step size [rad] (45°).
pub const MAX_REVOLUTE_STEP_RAD: f64 = std::f64::consts::FRAC_PI_4;

/// Everything the controller needs besides the robot description.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerConfig {
    /// Control rate [Hz].
    pub rate_hz: f64,
    /// Policy.
    pub policy: Policy,
    /// MPC horizon H: trajectory steps executed before re-observing (1 … 1000).
    pub horizon_steps: usize,
    /// Revolute step size φ_g / K [rad] (0.1° … 45°).
    pub revolute_step_rad: f64,
    /// Prismatic step size l_g / K [m] (0.001 … 0.2).
    pub prismatic_step_m: f64,
    /// Goal angle φ_g (large enough to reach the open state) [rad].
    pub goal_angle_rad: f64,
    /// Goal length l_g [m].
    pub goal_length_m: f64,
    /// Most articulation steps in one episode (all replans together; 1 … 1000).
    pub max_steps: usize,
    /// Pre-grasp stand-off along the approach [m].
    pub pregrasp_distance_m: f64,
    /// Retreat distance after release [m].
    pub retreat_distance_m: f64,
    /// Time allowed for the gripper to close or open [s].
    pub gripper_time_s: f64,
    /// A closed gripper narrower than this holds nothing [m].
    pub grasp_min_opening_m: f64,
    /// Change of the held gripper opening that counts as a lost grasp [m].
    pub grasp_slip_m: f64,
    /// How many times a lost grasp (the part slipped out, or the jaws closed on nothing) is
    /// recovered instead of faulting: stop, open, back off, observe again and grasp anew, keeping
    /// the steps done so far (0: every lost grasp is a `grasp_lost` fault, the paper's protocol of
    /// one grasp per episode).
    pub max_regrasps: usize,
    /// When the next articulation step is out of reach (after any creeping steps), use one of
    /// the `max_regrasps` attempts to grasp the part anew (release, back off, observe, grasp
    /// from a new arm configuration) instead of finishing there. Without attempts left, or
    /// false, the episode finishes at the edge of reach. When no back-off from the released part
    /// tracks, the arm returns to its activation configuration and observes from there: a free
    /// motion to the new pre-grasp from beside the part could push it back.
    pub regrasp_at_reach_end: bool,
    /// A part planned as prismatic becomes revolute when a later observation says so (the
    /// classifier, or the flow's rotation check): a closed door can look like a drawer front, and
    /// once it has turned a little its flow shows the hinge. The type never changes the other way.
    pub revise_prismatic_type: bool,
    /// As `revise_prismatic_type`, but only at the first observation after the prismatic plan
    /// failed (a stall recovered, or a lost grasp): a straight pull that the part does not
    /// follow is the evidence that the part turns. A pull that works keeps its type.
    pub revise_prismatic_type_after_failure: bool,
    /// A part planned as revolute becomes prismatic at the first observation after the revolute
    /// plan failed (a stall recovered, or a lost grasp) when that observation says prismatic
    /// (the classifier, with a flow the rotation check leaves prismatic): an arc that the part
    /// does not follow, seen then as a slide. On by default (crate README of
    /// `flowbot-flowprojnet`, "Training variants": a kitchen pot whose closed lid the network
    /// calls hinged).
    pub revise_revolute_type_after_failure: bool,
    /// FlowBot++ and its AP-only ablation (which differ only in the Gram-Schmidt correction):
    /// once a plan has failed (a stall recovered, or the part lost while pulling), every later
    /// segment is one step along the predicted flow at the grasp, re-observed after each step,
    /// as FlowBot3D moves (while the part is hidden, the last estimate's path). An arc about a
    /// wrong axis, or a straight pull on a part that turns, keeps failing; the flow at the grasp
    /// is the prediction's most local and most reliable part. On by default (top-level README,
    /// "The controller").
    pub follow_flow_after_failure: bool,
    /// Every segment after the first of a grasp starts in the direction the held part has
    /// moved: when the gripper has moved more than 2 cm since the grasp and the new plan's first
    /// step runs against that motion, the estimate's axis (or the step along the flow) is
    /// reversed. A flow predicted the wrong way round on an opened part would otherwise close it
    /// again. On by default.
    pub keep_opening_direction: bool,
    /// FlowBot++ and AP-only: each step along the flow after the first of a grasp goes along
    /// normalise((1 − w) f̂ + w m̂), with f̂ the predicted flow at the grasp and m̂ the direction
    /// the held gripper moved during the last step (when by at least 5 mm, and not against
    /// f̂): under the compliance the gripper moves the way the part lets it. 0 steps along the
    /// flow alone; within 0 … 1.
    pub flow_step_motion_weight: f64,
    /// When the part reaches the goal while the arm is on its way to a new grasp (its approach
    /// has pushed the part there), the approach stops smoothly along its track and the task ends
    /// without a grasp, instead of going on into the part. On by default.
    pub stop_approach_at_goal: bool,
    /// A new grasp avoids the grasps that closed on nothing in this episode: a candidate whose
    /// grasp point lies within `missed_grasp_radius_m` of a missed one with an approach within
    /// `missed_grasp_angle_deg` of its approach is taken only when no other candidate tracks.
    /// On by default.
    pub avoid_missed_grasps: bool,
    /// Radius about a missed grasp point within which a candidate counts as the same grasp [m].
    pub missed_grasp_radius_m: f64,
    /// Angle between approaches within which a candidate counts as the same grasp [deg].
    pub missed_grasp_angle_deg: f64,
    /// At the end of the task (not when letting go for a new grasp), before the jaws let go:
    /// the held reference moves smoothly (0.3 s) onto the arm's joints as measured then, so the
    /// compliance's spring, stretched by a path that the part did not follow exactly, does not
    /// push the part back as the jaws open; the jaws then open gradually, only 4 mm wider than
    /// they held the part, and fully once the arm has backed off (fingers swinging wide open
    /// beside a small part, such as a phone's lid, knock it back). On by default.
    pub unload_before_release: bool,
    /// How many times a stall (the end effector farther than `no_progress_error_m` from its
    /// reference for `no_progress_time_s`) is recovered instead of faulting: the motion stops
    /// smoothly, the held reference yields to the measured pose, and the controller observes
    /// again and replans from where the part holds the gripper (during a regrasp's back-off: from
    /// where the back-off got to). 0: every stall is a `no_progress` fault.
    pub max_stall_recoveries: usize,
    /// Tracking error that counts as "not following the plan" [m].
    pub no_progress_error_m: f64,
    /// How long the tracking error may exceed it [s].
    pub no_progress_time_s: f64,
    /// Episode time limit [s].
    pub timeout_s: f64,
    /// Fraction of the joint limits a planned Cartesian segment may use.
    pub path_limit_fraction: f64,
    /// Inference settings.
    pub inference: InferenceConfig,
    /// FlowBot++ only: align the revolute origin with the mean flow of this many masked points
    /// nearest the grasp (`articulation::align_origin_to_local_flow`; 0: the paper's origin as
    /// aggregated over the part).
    pub local_flow_origin_k: usize,
    /// At the end of reach, how many shorter final segments (3/4, 1/2 or 1/4 of the first
    /// step, whichever is reachable) the controller may still execute before it releases.
    pub reach_creep_segments: usize,
    /// Plan each articulation segment from the measured end-effector pose (where the part holds
    /// the gripper under compliance) instead of the reference pose; the segment's first step
    /// then blends from the reference to the replanned path.
    pub replan_from_measured_pose: bool,
    /// When choosing the grasp's arm configuration, end each candidate's articulation path where
    /// the upper arm or forearm would meet the object's points or the part's points carried
    /// along the path (`planning::clearance::SAWYER_ARM`).
    pub check_arm_links: bool,
    /// Check the free motion to a pre-grasp against the observed points (gripper and arm-link
    /// spheres every 10 ms); where it would run through them, go by the configuration the arm
    /// was activated in instead (a new grasp starts where the last one backed off, often
    /// beside the part).
    pub check_free_motion: bool,
    /// The part of a candidate's articulation path over which an arm-link contact ends it: a
    /// contact beyond this fraction of the path (a door nearly at its goal touching the forearm)
    /// does not count.
    pub arm_check_fraction: f64,
    /// Contact selection.
    pub contact: ContactConfig,
    /// IK.
    pub ik: IkConfig,
    /// Path parameter limits of Cartesian segments.
    pub path: PathLimits,
    /// Free-motion scaling of the joint limits.
    pub free_motion: JointScaling,
    /// Compliance while holding the part.
    pub impedance: ImpedanceConfig,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        ControllerConfig {
            rate_hz: 1000.0,
            policy: Policy::FlowbotPp,
            horizon_steps: 7,
            local_flow_origin_k: 0,
            reach_creep_segments: 3,
            replan_from_measured_pose: true,
            check_arm_links: true,
            check_free_motion: true,
            arm_check_fraction: 0.7,
            revolute_step_rad: 5f64.to_radians(),
            prismatic_step_m: 0.02,
            goal_angle_rad: 100f64.to_radians(),
            goal_length_m: 0.40,
            max_steps: 40,
            pregrasp_distance_m: 0.12,
            retreat_distance_m: 0.10,
            gripper_time_s: 0.6,
            grasp_min_opening_m: 0.002,
            grasp_slip_m: 0.003,
            max_regrasps: 4,
            regrasp_at_reach_end: true,
            revise_prismatic_type: false,
            revise_prismatic_type_after_failure: true,
            revise_revolute_type_after_failure: true,
            follow_flow_after_failure: true,
            keep_opening_direction: true,
            flow_step_motion_weight: 0.5,
            stop_approach_at_goal: true,
            avoid_missed_grasps: true,
            missed_grasp_radius_m: 0.02,
            missed_grasp_angle_deg: 20.0,
            unload_before_release: true,
            max_stall_recoveries: 2,
            no_progress_error_m: 0.08,
            no_progress_time_s: 1.0,
            timeout_s: 90.0,
            path_limit_fraction: 0.9,
            inference: InferenceConfig::default(),
            contact: ContactConfig::default(),
            ik: IkConfig::default(),
            path: PathLimits::default(),
            free_motion: JointScaling::default(),
            impedance: ImpedanceConfig::default(),
        }
    }
}

/// A configuration value outside its domain.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("controller config '{field}' = {value}: {reason}")]
pub struct ConfigError {
    /// Field path.
    pub field: &'static str,
    /// Value.
    pub value: f64,
    /// Why.
    pub reason: &'static str,
}

impl ControllerConfig {
    /// Check every numeric field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let pos = [
            ("rate_hz", self.rate_hz),
            ("revolute_step_rad", self.revolute_step_rad),
            ("prismatic_step_m", self.prismatic_step_m),
            ("goal_angle_rad", self.goal_angle_rad),
            ("goal_length_m", self.goal_length_m),
            ("pregrasp_distance_m", self.pregrasp_distance_m),
            ("retreat_distance_m", self.retreat_distance_m),
            ("gripper_time_s", self.gripper_time_s),
            ("no_progress_error_m", self.no_progress_error_m),
            ("no_progress_time_s", self.no_progress_time_s),
            ("timeout_s", self.timeout_s),
            ("path_limit_fraction", self.path_limit_fraction),
            ("path.speed_m_s", self.path.speed_m_s),
            ("path.acceleration_m_s2", self.path.acceleration_m_s2),
            ("path.jerk_m_s3", self.path.jerk_m_s3),
            ("free_motion.velocity", self.free_motion.velocity),
            ("free_motion.acceleration", self.free_motion.acceleration),
            ("free_motion.jerk", self.free_motion.jerk),
            ("impedance.stiffness_n_m", self.impedance.stiffness_n_m),
            ("impedance.max_force_n", self.impedance.max_force_n),
        ];
        for (field, value) in pos {
            if !(value.is_finite() && value > 0.0) {
                return Err(ConfigError {
                    field,
                    value,
                    reason: "must be a positive finite number",
                });
            }
        }
        if self.horizon_steps == 0 {
            return Err(ConfigError {
                field: "horizon_steps",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        if self.max_steps == 0 {
            return Err(ConfigError {
                field: "max_steps",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        if self.max_regrasps > MAX_REGRASPS {
            return Err(ConfigError {
                field: "max_regrasps",
                value: self.max_regrasps as f64,
                reason: "must be at most 5 (each attempt costs an observation and an approach)",
            });
        }
        if self.max_stall_recoveries > MAX_STALL_RECOVERIES {
            return Err(ConfigError {
                field: "max_stall_recoveries",
                value: self.max_stall_recoveries as f64,
                reason: "must be at most 5 (each recovery costs a stop and an observation)",
            });
        }
        if self.rate_hz < 50.0 || self.rate_hz > 10_000.0 {
            return Err(ConfigError {
                field: "rate_hz",
                value: self.rate_hz,
                reason: "must be within 50 … 10000 Hz",
            });
        }
        if !(self.arm_check_fraction.is_finite() && (0.0..=1.0).contains(&self.arm_check_fraction))
        {
            return Err(ConfigError {
                field: "arm_check_fraction",
                value: self.arm_check_fraction,
                reason: "must be a fraction within 0 … 1",
            });
        }
        if let Err((field, value, reason)) = self.inference.validate() {
            return Err(ConfigError {
                field,
                value,
                reason,
            });
        }
        let f = self.contact.strong_flow_fraction;
        if !(f.is_finite() && f > 0.0 && f <= 1.0) {
            return Err(ConfigError {
                field: "contact.strong_flow_fraction",
                value: f,
                reason: "must be a fraction within (0, 1]",
            });
        }
        for (field, value, most) in [
            ("horizon_steps", self.horizon_steps, MAX_PLAN_STEPS),
            ("max_steps", self.max_steps, MAX_PLAN_STEPS),
        ] {
            if value > most {
                return Err(ConfigError {
                    field,
                    value: value as f64,
                    reason: "must be at most 1000 steps",
                });
            }
        }
        // Closed ranges, in this order: (field, value, lowest, highest, reason). The step
        // sizes' lower bounds keep the K = goal / step waypoints of a plan bounded (at most
        // 3,600 for a full turn at 0.1°, 2,000 for 2 m at 1 mm).
        let ranges = [
            (
                "revolute_step_rad",
                self.revolute_step_rad,
                MIN_REVOLUTE_STEP_RAD,
                MAX_REVOLUTE_STEP_RAD,
                "must be within 0.1° … 45° (0.001745 … 0.7854 rad)",
            ),
            (
                "prismatic_step_m",
                self.prismatic_step_m,
                0.001,
                0.2,
                "must be within 0.001 … 0.2 m",
            ),
            (
                "goal_angle_rad",
                self.goal_angle_rad,
                0.0,
                std::f64::consts::TAU,
                "must be within 0 … 2π rad (one full turn)",
            ),
            (
                "goal_length_m",
                self.goal_length_m,
                0.0,
                2.0,
                "must be within 0 … 2 m",
            ),
            (
                "timeout_s",
                self.timeout_s,
                0.0,
                3600.0,
                "must be within 0 … 3600 s",
            ),
            (
                "contact.edge_overlap_m",
                self.contact.edge_overlap_m,
                0.0,
                0.05,
                "must be within 0 … 0.05 m",
            ),
            (
                "flow_step_motion_weight",
                self.flow_step_motion_weight,
                0.0,
                1.0,
                "must be a weight within 0 … 1",
            ),
            (
                "missed_grasp_radius_m",
                self.missed_grasp_radius_m,
                0.0,
                0.1,
                "must be within 0 … 0.1 m",
            ),
            (
                "missed_grasp_angle_deg",
                self.missed_grasp_angle_deg,
                0.0,
                90.0,
                "must be within 0 … 90°",
            ),
            (
                "contact.push_min_cos",
                self.contact.push_min_cos,
                0.0,
                1.0,
                "must be a cosine within 0 … 1",
            ),
        ];
        for (field, value, lo, hi, reason) in ranges {
            if !(value.is_finite() && (lo..=hi).contains(&value)) {
                return Err(ConfigError {
                    field,
                    value,
                    reason,
                });
            }
        }
        for (field, v) in [
            ("free_motion.velocity", self.free_motion.velocity),
            ("free_motion.acceleration", self.free_motion.acceleration),
            ("free_motion.jerk", self.free_motion.jerk),
            ("path_limit_fraction", self.path_limit_fraction),
        ] {
            if v > 1.0 {
                return Err(ConfigError {
                    field,
                    value: v,
                    reason: "is a fraction of the robot's limits: at most 1",
                });
            }
        }
        Ok(())
    }
}
