//! The controller: lifecycle (configure → activate → fault), the FlowBot++ state machine, and the
//! allocation-free tick in the `read → update → write` shape.
//!
//! Work that allocates (perception, inference, IK over a path, ruckig) happens outside the tick in
//! [`Controller::service`], which the harness calls when [`Controller::pending`] asks for it. While
//! that work runs (its latency is modelled by the harness) the tick keeps holding the last
//! reference.

use nalgebra::{Isometry3, Matrix6xX, SMatrix, SVector, Translation3, UnitQuaternion, Vector3};
use serde::Serialize;

use crate::articulation::{
    ArticulationEstimate, ArticulationType, InferenceConfig, InferenceError, InferenceMode,
    check_type, infer,
};
use crate::ik::{DOF, IkSolver, pose_error};
use crate::motion::{
    MotionError, Track, append_cartesian_path, append_joint_motion, line_path, solve_sample,
};
use crate::perception::{Perception, PerceptionError, PerceptionInput, Prediction};
use crate::planning::{
    ArmModel, GraspCandidate, GraspFeature, SAWYER_ARM, SAWYER_GRIPPER, Waypoint, as_push,
    clear_prefix, guided_step_direction, prismatic_trajectory, revolute_trajectory,
    select_contact_with_hint,
};
use crate::plant::{CommandMode, JointCommand, JointState};
use crate::robot::RobotDescription;
use crate::runtime::config::{ControllerConfig, MAX_REGRASPS, Policy};
use crate::runtime::history::{CycleRecord, History};
use crate::runtime::reflex::Reflex;
use crate::runtime::rest_move::RestMove;
use crate::runtime::validation::CommandValidator;

/// Lifecycle of the controller (ros2_control style).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Lifecycle {
    /// Configured, not driving the plant.
    Inactive,
    /// Driving the plant.
    Active,
    /// Stopped by a reflex; re-activate to continue.
    Faulted,
}

/// Phase of the manipulation state machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// Waiting for the first observation (contact selection and classification).
    Observe,
    /// Free motion to the pre-grasp, then the straight approach.
    Approach,
    /// Closing the gripper on the contact.
    Grasp,
    /// Executing an articulation segment (H steps) under compliance.
    Articulate,
    /// Waiting for a re-observation and replan between segments.
    Replan,
    /// Opening the gripper.
    Release,
    /// Backing away from the part.
    Retreat,
    /// Finished.
    Done,
    /// Stopped by a reflex.
    Fault,
}

impl Phase {
    /// Compact code for the history ring.
    pub fn code(&self) -> u8 {
        *self as u8
    }
}

/// What the tick reports.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum TickStatus {
    /// Keep going.
    Running,
    /// The controller waits for [`Controller::service`].
    NeedsService,
    /// The episode finished.
    Done,
    /// A reflex stopped the arm.
    Fault(Reflex),
}

/// Work the controller needs done outside the tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Pending {
    /// Nothing.
    None,
    /// An observation and a prediction (for contact selection, or for a replan).
    Observation,
    /// A retreat plan after the release.
    Retreat,
}

/// One replan, for the per-episode JSON log.
#[derive(Debug, Clone, Serialize)]
pub struct ReplanRecord {
    /// Time of the observation [s].
    pub time_s: f64,
    /// Phase that asked for it.
    pub phase: Phase,
    /// Articulation estimate, if one was made.
    pub estimate: Option<ArticulationEstimate>,
    /// Predicted type.
    pub kind: Option<ArticulationType>,
    /// Selected grasp (first observation only).
    pub grasp: Option<GraspCandidate>,
    /// Masked points seen.
    pub masked_points: usize,
    /// Steps executed so far.
    pub steps_done: usize,
    /// Duration of the planned segment [s].
    pub segment_s: f64,
}

/// A fault with the last cycles of state and command.
#[derive(Debug, Clone, Serialize)]
pub struct FaultReport {
    /// The reflex.
    pub reflex: Reflex,
    /// Phase at the fault.
    pub phase: Phase,
    /// Time [s].
    pub time_s: f64,
    /// Human-readable context.
    pub detail: String,
    /// The last cycles, oldest first.
    pub history: Vec<CycleRecord>,
}

/// How the tick drives the arm while following the track.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Drive {
    /// Joint position servo on the reference (free motion).
    Position,
    /// Cartesian impedance in torque mode (holding the part).
    Impedance,
}

/// A grasp option scored by (fresh and tracking, feasible articulation steps, joint-limit
/// margin), with its pre-grasp and grasp configurations.
type GraspChoice = ((bool, usize, f64), GraspCandidate, [f64; DOF], [f64; DOF]);

/// The FlowBot++ controller.
pub struct Controller {
    cfg: ControllerConfig,
    robot: RobotDescription,
    ik: IkSolver,
    validator: CommandValidator,
    history: History,
    lifecycle: Lifecycle,
    phase: Phase,
    pending: Pending,
    track: Track,
    /// Fractional sample index into the track.
    cursor: f64,
    /// Playback rate (1 = as planned; ramps to 0 for a smooth stop).
    rate: f64,
    /// Start of a smooth stop [s].
    stop_t0: Option<f64>,
    drive: Drive,
    jac: Matrix6xX<f64>,
    gripper_m: f64,
    phase_start_s: f64,
    start_s: f64,
    /// Joint configuration at activation: the detour of a free motion that would run through
    /// the object [rad].
    home_q: [f64; DOF],
    last_cmd: JointCommand<DOF>,
    ref_q: [f64; DOF],
    ref_qd: [f64; DOF],
    ref_pose: Isometry3<f64>,
    kind: Option<ArticulationType>,
    estimate: Option<ArticulationEstimate>,
    grasp: Option<GraspCandidate>,
    steps_done: usize,
    segment_steps: usize,
    /// Shortened segments executed at the end of reach.
    creeps_done: usize,
    off_track_since: Option<f64>,
    force_high_since: Option<f64>,
    release_requested: bool,
    /// A lost grasp is being recovered: stop, release, back off, observe and grasp again.
    regrasp_pending: bool,
    /// Lost grasps recovered so far.
    regrasps_done: usize,
    /// The pending regrasp was spent at the edge of reach (the part released where it is, not
    /// lost).
    reach_end_regrasp: bool,
    /// Gripper opening measured when the grasp closed [m].
    held_opening_m: f64,
    /// A stall is being recovered: the motion stops smoothly, the held reference yields to the
    /// measured pose, and a new observation follows (`ControllerConfig::max_stall_recoveries`).
    yielding: bool,
    /// When the held reference began to yield [s] (none while the motion is still stopping).
    yield_since_s: Option<f64>,
    /// Largest gap between the yielding reference and the measured joints [rad].
    yield_gap_rad: f64,
    /// The yield's move of the held reference in progress, onto the measured joints.
    yield_move: Option<RestMove<DOF>>,
    /// Stalls recovered so far.
    stall_recoveries_done: usize,
    /// This regrasp's observation was already retaken from the activation configuration.
    viewed_from_home: bool,
    /// The estimate inferred from the observation the last grasp was planned from, and when [s]:
    /// a replan that finds the held part hidden follows it when no segment's estimate is newer.
    grasp_view_estimate: Option<(f64, ArticulationEstimate)>,
    /// Tracking error of the last impedance tick [m].
    last_tracking_error_m: f64,
    /// The plan failed (a stall or a lost grasp) since the type was last checked.
    failed_since_type_check: bool,
    /// FlowBot++ or AP-only with `follow_flow_after_failure`: a plan failed, so every later
    /// segment is one step along the flow at the grasp.
    following_flow: bool,
    /// Where a release stands (`unload_before_release`).
    release_stage: ReleaseStage,
    /// The current contact became a push ([`GraspFeature::Push`]: the last pinch at an edge
    /// closed on nothing): the jaws closed, nothing held, no grasp check.
    pushing: bool,
    /// The last segment was a step along the flow: the gripper's measured position when it was
    /// planned and the step's target [m].
    flow_step_from_to: Option<(Vector3<f64>, Vector3<f64>)>,
    /// How the gripper moved during the last step along the flow, when by at least
    /// [`MIN_STEP_MOTION_M`] (`flow_step_motion_weight`) [m].
    last_step_motion_m: Option<Vector3<f64>>,
    /// Measured tool position when the first segment of the current grasp was planned [m].
    grasp_start_m: Option<Vector3<f64>>,
    /// How the held tool has moved since then, when by more than [`MIN_DIRECTION_MOTION_M`]
    /// (`keep_opening_direction`) [m].
    last_motion_m: Option<Vector3<f64>>,
    /// Steps along the flow in a row that moved the gripper less than a quarter of the way.
    flow_steps_stuck: usize,
    /// Grasps of this episode whose jaws closed on nothing: grasp point and approach, in order
    /// (`avoid_missed_grasps`; a fixed array, so recording one allocates nothing).
    missed_grasps: [Option<(Vector3<f64>, Vector3<f64>)>; MAX_REGRASPS + 1],
    /// Duration of the smooth stop under way, or of the last one ([`Controller::begin_stop`]) [s].
    stop_s: f64,
    /// Per-replan log (appended outside the tick).
    pub replans: Vec<ReplanRecord>,
    fault: Option<FaultReport>,
    peak_force_n: f64,
}

/// The stages of a release with `unload_before_release` (`Open` also for a release without it).
#[derive(Debug, Clone, Copy, PartialEq)]
enum ReleaseStage {
    /// The jaws are commanded open (or about to be: no unloading).
    Open,
    /// Jaws closed, the held reference moving onto the measured arm: the rest-to-rest move from
    /// the reference joints to the measured (limit-clamped) joints; none before its first tick.
    Unload(Option<RestMove<DOF>>),
    /// The jaw command opening along its ramp to a little wider than the held opening.
    Ramp,
}

const FINGER_OPEN_M: f64 = 0.020833;
/// Least motion of the gripper during a step along the flow that gives that motion's direction
/// (`flow_step_motion_weight`) [m].
const MIN_STEP_MOTION_M: f64 = 0.005;
/// Shortest smooth stop along the current segment [s].
const STOP_TIME_S: f64 = 0.8;
/// Longest smooth stop [s].
const MAX_STOP_TIME_S: f64 = 3.0;
/// Least share of a joint's acceleration and jerk limits left to a smooth stop's own terms.
const MIN_STOP_MARGIN: f64 = 0.05;
/// Share of each joint's velocity, acceleration and jerk limits a move of the held reference
/// may use (the yield after a stall, the unload before the final release; [`RestMove`]).
const HELD_MOVE_LIMIT_SHARE: f64 = 0.5;
/// Shortest move of the yielding reference onto the measured joints [s].
const YIELD_MIN_MOVE_S: f64 = 0.1;
/// Joint gap below which the yielding reference starts no further move [rad].
const YIELD_MIN_GAP_RAD: f64 = 1e-6;
/// Longest wait for the yielding reference to settle before the next observation is taken [s].
const YIELD_SETTLE_MAX_S: f64 = 1.0;
/// Steps along the flow in a row that each move the gripper less than a quarter of the way
/// before they count as a stall.
const STUCK_FLOW_STEPS: usize = 3;
/// Shortest time the held reference takes to move onto the measured arm before the final
/// release [s].
const UNLOAD_TIME_S: f64 = 0.3;
/// Least motion of the held tool since the grasp that sets the direction of the next segment
/// (`keep_opening_direction`) [m].
const MIN_DIRECTION_MOTION_M: f64 = 0.02;
/// A planned step runs back against the held tool's motion when the cosine between them is
/// below this (`keep_opening_direction`). At 0 the step kept is always the one of the two signs
/// nearer the motion. Reversing only steps that run clearly back (−0.5) left more estimates that
/// were far off as they were: 529 of 552 against 531 (README, "The controller").
const RUNS_BACK_COS: f64 = 0.0;

/// Whether `step` runs back against `motion` ([`RUNS_BACK_COS`]).
fn runs_back(step: &Vector3<f64>, motion: &Vector3<f64>) -> bool {
    match (step.try_normalize(1e-12), motion.try_normalize(1e-12)) {
        (Some(a), Some(b)) => a.dot(&b) < RUNS_BACK_COS,
        _ => false,
    }
}
/// Joint gap below which the yielding reference counts as settled [rad].
const YIELD_SETTLED_RAD: f64 = 0.01;
/// Fewest part points a regrasp's observation needs before it is retaken from the activation
/// configuration (the dataset's fewest part points per sample).
const MIN_REGRASP_VIEW_POINTS: usize = 20;

fn pose_of(w: &Waypoint) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(w.position),
        UnitQuaternion::from_rotation_matrix(&w.rotation),
    )
}

impl Controller {
    /// Configure a controller for `robot`. The track holds up to `max_track_s` seconds.
    pub fn configure(
        robot: RobotDescription,
        cfg: ControllerConfig,
        max_track_s: f64,
    ) -> Result<Self, super::config::ConfigError> {
        cfg.validate()?;
        let dt = 1.0 / cfg.rate_hz;
        let nominal: [f64; DOF] = robot
            .pose("neutral")
            .map(|p| std::array::from_fn(|i| p[i]))
            .unwrap_or([0.0; DOF]);
        let ik = IkSolver::new(robot.chain.clone(), &robot.limits, nominal, cfg.ik);
        let validator = CommandValidator::new(&robot.limits, dt);
        let cap = (max_track_s * cfg.rate_hz).ceil() as usize + 16;
        Ok(Controller {
            ik,
            validator,
            history: History::default(),
            lifecycle: Lifecycle::Inactive,
            phase: Phase::Observe,
            pending: Pending::None,
            track: Track::with_capacity(dt, cap),
            cursor: 0.0,
            rate: 1.0,
            stop_t0: None,
            drive: Drive::Position,
            jac: Matrix6xX::zeros(DOF),
            gripper_m: FINGER_OPEN_M,
            phase_start_s: 0.0,
            start_s: 0.0,
            home_q: [0.0; DOF],
            last_cmd: JointCommand::hold([0.0; DOF], FINGER_OPEN_M),
            ref_q: [0.0; DOF],
            ref_qd: [0.0; DOF],
            ref_pose: Isometry3::identity(),
            kind: None,
            estimate: None,
            grasp: None,
            steps_done: 0,
            segment_steps: 0,
            creeps_done: 0,
            off_track_since: None,
            force_high_since: None,
            release_requested: false,
            regrasp_pending: false,
            regrasps_done: 0,
            missed_grasps: [None; MAX_REGRASPS + 1],
            stop_s: STOP_TIME_S,
            reach_end_regrasp: false,
            held_opening_m: 0.0,
            yielding: false,
            yield_since_s: None,
            yield_gap_rad: 0.0,
            yield_move: None,
            stall_recoveries_done: 0,
            viewed_from_home: false,
            grasp_view_estimate: None,
            last_tracking_error_m: 0.0,
            failed_since_type_check: false,
            following_flow: false,
            release_stage: ReleaseStage::Open,
            pushing: false,
            flow_step_from_to: None,
            last_step_motion_m: None,
            grasp_start_m: None,
            last_motion_m: None,
            flow_steps_stuck: 0,
            replans: Vec::new(),
            fault: None,
            peak_force_n: 0.0,
            robot,
            cfg,
        })
    }

    /// Start driving from the measured state: hold it and ask for the first observation.
    pub fn activate(&mut self, state: &JointState<DOF>) {
        self.lifecycle = Lifecycle::Active;
        self.phase = Phase::Observe;
        self.pending = Pending::Observation;
        self.ref_q = state.position_rad;
        self.ref_qd = [0.0; DOF];
        self.ref_pose = self
            .robot
            .chain
            .forward(&state.position_rad)
            .unwrap_or_else(|_| Isometry3::identity());
        self.gripper_m = state.gripper_opening_m;
        self.last_cmd = JointCommand::hold(state.position_rad, state.gripper_opening_m);
        self.validator.reset(&state.position_rad);
        self.start_s = state.time_s;
        self.home_q = state.position_rad;
        self.phase_start_s = state.time_s;
        self.track.clear();
        self.restart_track();
        self.drive = Drive::Position;
    }

    /// Open the gripper and hold compliantly; the retreat follows once it is open.
    fn begin_release(&mut self, now: f64) {
        self.phase = Phase::Release;
        self.pending = Pending::None;
        self.phase_start_s = now;
        self.drive = Drive::Impedance;
        // Holding the part at the end of the task with `unload_before_release`: the jaws stay
        // closed while the held reference moves to where the arm is, so that the compliance's
        // stored force does not push the part back as they let go.
        // A release requested while a regrasp was pending still ends the task (the retreat is
        // followed by `Done`), so it unloads too.
        let ends_task = !self.regrasp_pending || self.release_requested;
        if self.cfg.unload_before_release && ends_task && self.gripper_m < FINGER_OPEN_M {
            self.release_stage = ReleaseStage::Unload(None);
        } else {
            self.release_stage = ReleaseStage::Open;
            self.gripper_m = FINGER_OPEN_M;
        }
    }

    /// A new track starts: full playback rate, no stop, and a stall recovery (if any) is over.
    fn restart_track(&mut self) {
        self.cursor = 0.0;
        self.rate = 1.0;
        self.stop_t0 = None;
        self.yielding = false;
        self.yield_move = None;
    }

    /// Reference at the fractional track position `c`: (q, qd scaled by the playback rate, pose).
    fn sample(&self, c: f64) -> ([f64; DOF], [f64; DOF], Isometry3<f64>) {
        let last = self.track.len() - 1;
        let k = (c.floor() as usize).min(last);
        let k1 = (k + 1).min(last);
        let u = (c - k as f64).clamp(0.0, 1.0);
        let (a, b) = (&self.track.q[k], &self.track.q[k1]);
        let (va, vb) = (&self.track.qd[k], &self.track.qd[k1]);
        let q = std::array::from_fn(|i| a[i] + (b[i] - a[i]) * u);
        let qd = std::array::from_fn(|i| (va[i] + (vb[i] - va[i]) * u) * self.rate);
        let pose = self.track.pose[k].lerp_slerp(&self.track.pose[k1], u);
        (q, qd, pose)
    }

    /// Configuration.
    pub fn config(&self) -> &ControllerConfig {
        &self.cfg
    }

    /// Lifecycle state.
    pub fn lifecycle(&self) -> Lifecycle {
        self.lifecycle
    }

    /// Current phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Work the controller waits for.
    pub fn pending(&self) -> Pending {
        self.pending
    }

    /// The fault, if the controller faulted.
    pub fn fault(&self) -> Option<&FaultReport> {
        self.fault.as_ref()
    }

    /// Latest articulation estimate.
    pub fn estimate(&self) -> Option<&ArticulationEstimate> {
        self.estimate.as_ref()
    }

    /// Articulation steps executed.
    pub fn steps_done(&self) -> usize {
        self.steps_done
    }

    /// Lost grasps recovered so far (see `ControllerConfig::max_regrasps`).
    pub fn regrasps_done(&self) -> usize {
        self.regrasps_done
    }

    /// Stalls recovered so far (see `ControllerConfig::max_stall_recoveries`).
    pub fn stall_recoveries_done(&self) -> usize {
        self.stall_recoveries_done
    }

    /// Largest unclamped compliance force seen [N].
    pub fn peak_force_n(&self) -> f64 {
        self.peak_force_n
    }

    /// The current reference pose of the end effector.
    pub fn reference_pose(&self) -> &Isometry3<f64> {
        &self.ref_pose
    }

    /// Ask the controller to finish: release the part at the end of the current tick.
    pub fn request_release(&mut self) {
        self.release_requested = true;
    }

    /// Record a failure (a stall, or the part lost) of the plan being executed, if the part was
    /// being moved: the type is checked again at the next observation, and with
    /// `follow_flow_after_failure` a failed FlowBot++ (or AP-only) plan turns every later
    /// segment into a step along the flow at the grasp.
    fn note_failure_while_articulating(&mut self) {
        if !matches!(self.phase, Phase::Articulate | Phase::Replan) {
            return;
        }
        self.failed_since_type_check = true;
        if self.cfg.follow_flow_after_failure
            && matches!(self.cfg.policy, Policy::FlowbotPp | Policy::ApOnly)
        {
            self.following_flow = true;
        }
    }

    /// The first segment of the estimate cannot be executed (out of reach, or not
    /// time-parameterisable within the joint limits): with `follow_flow_after_failure`, FlowBot++
    /// (or AP-only) counts it as a failed plan and steps along the flow at the grasp from then on
    /// (true; the caller plans again from the same observation). False when the flow is already
    /// followed, the option is off, another policy runs, or the part is not in view.
    fn fall_back_to_flow(&mut self, input: &PerceptionInput<'_>) -> bool {
        if self.following_flow
            || !self.cfg.follow_flow_after_failure
            || !matches!(self.cfg.policy, Policy::FlowbotPp | Policy::ApOnly)
            || !input.mask.iter().any(|m| *m)
        {
            return false;
        }
        self.following_flow = true;
        true
    }

    /// The jaws of the current grasp closed on nothing: remember where, so that a new grasp
    /// from a similar view does not repeat it (`avoid_missed_grasps`). Allocation-free.
    fn note_missed_grasp(&mut self) {
        if let Some(g) = &self.grasp
            && let Some(slot) = self.missed_grasps.iter_mut().find(|m| m.is_none())
        {
            *slot = Some((g.grasp_point, g.approach));
        }
    }

    /// Whether a grasp candidate repeats one that closed on nothing in this episode: its grasp
    /// point within `missed_grasp_radius_m` of the missed one's and its approach within
    /// `missed_grasp_angle_deg` (false with `avoid_missed_grasps` off).
    fn repeats_missed_grasp(&self, g: &GraspCandidate) -> bool {
        let cos_max = self.cfg.missed_grasp_angle_deg.to_radians().cos();
        self.cfg.avoid_missed_grasps
            && self.missed_grasps.iter().flatten().any(|(p, a)| {
                (g.grasp_point - p).norm() <= self.cfg.missed_grasp_radius_m
                    && g.approach.dot(a) >= cos_max * g.approach.norm() * a.norm()
            })
    }

    /// A lost grasp: recover it if attempts are left (true), else the caller faults (false).
    /// Moving along a segment, the reference first stops smoothly; the release, the back-off
    /// (the retreat) and a new observation follow.
    fn try_regrasp(&mut self, now: f64) -> bool {
        if self.regrasps_done >= self.cfg.max_regrasps {
            return false;
        }
        self.regrasps_done += 1;
        self.regrasp_pending = true;
        // Losing the part while pulling it (not missing it at the grasp) is a failed plan.
        self.note_failure_while_articulating();
        self.off_track_since = None;
        self.force_high_since = None;
        match self.phase {
            Phase::Articulate => self.begin_stop(now),
            _ => self.begin_release(now),
        }
        true
    }

    /// Begin a smooth stop along the current track (none if one is under way). The playback
    /// rate r = 1 − smoothstep(t / T) adds r̈·q̇ (at most 6/T²·|q̇|) to each joint's jerk and
    /// ṙ·q̇ (at most 1.5/T·|q̇|) to its acceleration, on top of the track's own, which keeps
    /// within `path_limit_fraction` of the limits. T is at least [`STOP_TIME_S`], long enough
    /// that both added terms stay within the rest of each joint's limits (at least
    /// [`MIN_STOP_MARGIN`] of them), and at most [`MAX_STOP_TIME_S`]. Allocation-free.
    fn begin_stop(&mut self, now: f64) {
        if self.stop_t0.is_some() {
            return;
        }
        let margin = (1.0 - self.cfg.path_limit_fraction).max(MIN_STOP_MARGIN);
        let lim = &self.robot.limits;
        self.stop_s = (0..DOF)
            .map(|i| {
                let v_rad_s = self.ref_qd[i].abs();
                (6.0 * v_rad_s / (margin * lim.jerk_rad_s3[i]))
                    .sqrt()
                    .max(1.5 * v_rad_s / (margin * lim.acceleration_rad_s2[i]))
            })
            .fold(STOP_TIME_S, f64::max)
            .min(MAX_STOP_TIME_S);
        self.stop_t0 = Some(now);
    }

    /// The held part cannot be moved further from this grasp (the next step is out of reach or
    /// cannot be time-scaled): grasp it anew if `regrasp_at_reach_end` and attempts are left,
    /// else release it where it is and finish.
    fn finish_at_reach_end(&mut self, now: f64) {
        if self.cfg.regrasp_at_reach_end && self.regrasps_done < self.cfg.max_regrasps {
            self.regrasps_done += 1;
            self.regrasp_pending = true;
            self.reach_end_regrasp = true;
        }
        self.begin_release(now);
    }

    /// A stall (the end effector far from its reference for too long): recover it if attempts
    /// are left (true), else the caller faults with `no_progress` (false). Moving along a track,
    /// the reference first stops smoothly; held, it yields to the measured pose at once. The
    /// phase then goes on as after any stop: a new observation, or the release and retreat.
    fn try_yield(&mut self, now: f64) -> bool {
        if self.stall_recoveries_done >= self.cfg.max_stall_recoveries {
            return false;
        }
        self.stall_recoveries_done += 1;
        self.note_failure_while_articulating();
        self.yielding = true;
        self.yield_since_s = None;
        self.off_track_since = None;
        if matches!(self.phase, Phase::Articulate | Phase::Retreat) {
            self.begin_stop(now);
        }
        true
    }

    /// Whether the held reference is still settling onto the measured pose after a stall (its
    /// motion still stopping, or the tip more than a quarter of `no_progress_error_m` or a
    /// joint more than [`YIELD_SETTLED_RAD`] away): the next observation waits for it, at most
    /// [`YIELD_SETTLE_MAX_S`] from when the reference began to yield.
    fn settling(&self, now: f64) -> bool {
        if !self.yielding {
            return false;
        }
        if self.yield_move.is_some() {
            // A move of the reference always ends at rest before anything new starts.
            return true;
        }
        match self.yield_since_s {
            None => true,
            Some(t0) => {
                now - t0 < YIELD_SETTLE_MAX_S
                    && (self.last_tracking_error_m > 0.25 * self.cfg.no_progress_error_m
                        || self.yield_gap_rad > YIELD_SETTLED_RAD)
            }
        }
    }

    /// One tick of the held reference yielding to the measured arm. The reference moves onto
    /// the measured joints (each kept within its position limits) in rest-to-rest moves
    /// ([`RestMove`], within [`HELD_MOVE_LIMIT_SHARE`] of the velocity, acceleration and jerk
    /// limits, at least [`YIELD_MIN_MOVE_S`] each), their velocity commanded. Each move aims at
    /// the joints measured when it starts; while the reference has not settled ([`Self::settling`])
    /// and `may_start`, a further move follows the last. The reference pose is the reference
    /// joints'. Allocation-free.
    fn yield_reference(&mut self, state: &JointState<DOF>, may_start: bool) {
        let now = state.time_s;
        let t0 = *self.yield_since_s.get_or_insert(now);
        if let Some(m) = self.yield_move {
            let (q, qd) = m.sample(now);
            self.ref_q = q;
            self.ref_qd = qd;
            if m.finished(now) {
                self.yield_move = None;
                self.ref_qd = [0.0; DOF];
            }
        }
        let lim = &self.robot.limits;
        // A joint pushed past its limit (the plant's limits are soft) is followed only up to the
        // limit: the command stays within what validation accepts.
        let measured: [f64; DOF] = std::array::from_fn(|i| {
            state.position_rad[i].clamp(lim.position_min_rad[i], lim.position_max_rad[i])
        });
        let gap_rad = (0..DOF)
            .map(|i| (state.position_rad[i] - self.ref_q[i]).abs())
            .fold(0.0, f64::max);
        let move_gap_rad = (0..DOF)
            .map(|i| (measured[i] - self.ref_q[i]).abs())
            .fold(0.0, f64::max);
        self.yield_gap_rad = gap_rad;
        let unsettled = self.last_tracking_error_m > 0.25 * self.cfg.no_progress_error_m
            || gap_rad > YIELD_SETTLED_RAD;
        if may_start
            && self.yield_move.is_none()
            && now - t0 < YIELD_SETTLE_MAX_S
            && unsettled
            && move_gap_rad > YIELD_MIN_GAP_RAD
        {
            self.yield_move = Some(RestMove::new(
                self.ref_q,
                measured,
                now,
                lim,
                HELD_MOVE_LIMIT_SHARE,
                YIELD_MIN_MOVE_S,
            ));
        }
        // The reference pose stays the one of the reference joints: a track planned from here
        // starts where the command is.
        if let Ok(pose) = self.robot.chain.forward(&self.ref_q) {
            self.ref_pose = pose;
        }
    }

    fn fault_now(&mut self, reflex: Reflex, time_s: f64, detail: String) {
        self.lifecycle = Lifecycle::Faulted;
        let phase = self.phase;
        self.phase = Phase::Fault;
        self.pending = Pending::None;
        self.fault = Some(FaultReport {
            reflex,
            phase,
            time_s,
            detail,
            history: self.history.to_vec(),
        });
    }

    /// Raise a reflex from outside the tick (e.g. perception failed, plant fault).
    pub fn raise(&mut self, reflex: Reflex, time_s: f64, detail: String) {
        if self.lifecycle != Lifecycle::Faulted {
            self.fault_now(reflex, time_s, detail);
        }
    }

    // ----------------------------------------------------------------------------------------
    // The tick (time-critical, allocation-free).
    // ----------------------------------------------------------------------------------------

    /// One control cycle: read `state`, update, return the command to write and the status.
    pub fn tick(&mut self, state: &JointState<DOF>) -> (JointCommand<DOF>, TickStatus) {
        let now = state.time_s;
        if self.lifecycle != Lifecycle::Active {
            // Inactive or faulted: hold the measured position, gripper unchanged.
            let hold = JointCommand::hold(state.position_rad, self.gripper_m);
            let status = match &self.fault {
                Some(f) => TickStatus::Fault(f.reflex),
                None => TickStatus::Done,
            };
            return (hold, status);
        }
        if now - self.start_s > self.cfg.timeout_s && self.phase != Phase::Done {
            self.fault_now(
                Reflex::Timeout {
                    elapsed_s: now - self.start_s,
                },
                now,
                "episode time limit".into(),
            );
            return (
                JointCommand::hold(state.position_rad, self.gripper_m),
                TickStatus::Fault(Reflex::Timeout {
                    elapsed_s: now - self.start_s,
                }),
            );
        }
        let mut status = TickStatus::Running;
        // Phase logic: advance along the track, switch phases that need no planning.
        match self.phase {
            Phase::Approach | Phase::Articulate | Phase::Retreat => {
                if let Some(t0) = self.stop_t0 {
                    let u = ((now - t0) / self.stop_s).clamp(0.0, 1.0);
                    self.rate = 1.0 - u * u * (3.0 - 2.0 * u);
                }
                let mut finished = self.track.is_empty();
                if !finished {
                    let (q, qd, pose) = self.sample(self.cursor);
                    self.ref_q = q;
                    self.ref_qd = qd;
                    self.ref_pose = pose;
                    // The track ends on its last sample, at rest. A slowed playback (a smooth
                    // stop) whose next position would pass the end is put on that sample, so the
                    // velocity this tick sampled is commanded and the next tick's is the end's:
                    // dropping it a tick early would leave a residual acceleration that the
                    // jerk check sees (the end of a track is then as smooth as at full rate).
                    let end = (self.track.len() - 1) as f64;
                    finished = self.cursor >= end || (self.stop_t0.is_some() && self.rate <= 1e-9);
                    self.cursor = (self.cursor + self.rate).min(end);
                }
                if finished {
                    self.ref_qd = [0.0; DOF];
                    match self.phase {
                        Phase::Approach
                            if self.release_requested && self.cfg.stop_approach_at_goal =>
                        {
                            // The part reached the goal while the arm was on its way to a new
                            // grasp (pushed there by the approach): nothing left to grasp.
                            self.stop_t0 = None;
                            self.rate = 1.0;
                            self.phase = Phase::Done;
                        }
                        Phase::Approach => {
                            self.phase = Phase::Grasp;
                            self.phase_start_s = now;
                            self.drive = Drive::Impedance;
                            self.gripper_m = 0.0;
                        }
                        Phase::Articulate => {
                            self.steps_done += self.segment_steps;
                            self.segment_steps = 0;
                            if self.release_requested
                                || self.regrasp_pending
                                || self.steps_done >= self.cfg.max_steps
                            {
                                self.begin_release(now);
                            } else {
                                self.phase = Phase::Replan;
                                self.pending = Pending::Observation;
                                self.phase_start_s = now;
                            }
                        }
                        Phase::Retreat if self.regrasp_pending && !self.release_requested => {
                            // Backed off from a lost grasp: observe again and grasp anew.
                            self.gripper_m = FINGER_OPEN_M;
                            self.phase = Phase::Observe;
                            self.pending = Pending::Observation;
                            self.phase_start_s = now;
                        }
                        Phase::Retreat => {
                            self.gripper_m = FINGER_OPEN_M;
                            self.phase = Phase::Done;
                        }
                        _ => {}
                    }
                }
            }
            Phase::Grasp => {
                if now - self.phase_start_s >= self.cfg.gripper_time_s {
                    // The jaws closed on nothing at an edge whose flow runs into the seen face,
                    // and no new grasp is left (`contact.push_into_surface`): the approach has
                    // pressed the face, which moves away from the fingers, so the closed
                    // fingertips go on pushing it instead of faulting.
                    if state.gripper_opening_m < self.cfg.grasp_min_opening_m
                        && self.regrasps_done >= self.cfg.max_regrasps
                        && let Some(g) = self.grasp.as_mut()
                    {
                        let pushed = as_push(g, &self.cfg.contact);
                        if pushed.feature == GraspFeature::Push {
                            *g = pushed;
                            self.pushing = true;
                            // The grasp's record in `replans` says so (no allocation: the
                            // record is changed in place).
                            if let Some(r) =
                                self.replans.iter_mut().rev().find(|r| r.grasp.is_some())
                            {
                                r.grasp = Some(pushed);
                            }
                        }
                    }
                    if self.pushing || state.gripper_opening_m >= self.cfg.grasp_min_opening_m {
                        self.held_opening_m = state.gripper_opening_m;
                        self.phase = Phase::Replan;
                        self.pending = Pending::Observation;
                        self.phase_start_s = now;
                    } else {
                        self.note_missed_grasp();
                        if !self.try_regrasp(now) {
                            let r = Reflex::GraspLost {
                                opening_m: state.gripper_opening_m,
                            };
                            self.fault_now(r, now, "the gripper closed on nothing".into());
                            return (
                                JointCommand::hold(state.position_rad, FINGER_OPEN_M),
                                TickStatus::Fault(r),
                            );
                        }
                    }
                }
            }
            Phase::Release => {
                if self.yield_move.is_some() {
                    // A yield's move of the reference still under way ends first (at rest); the
                    // unload starts from where it ends.
                } else if let ReleaseStage::Unload(unload) = &mut self.release_stage {
                    // The reference moves from where it was to the arm's joints as measured at
                    // the first tick of the unload (a fixed goal: chasing the measured arm would
                    // let it drift) in a rest-to-rest move of at least `UNLOAD_TIME_S`, its
                    // velocity commanded; then the jaws begin to open. A joint pushed past its
                    // limit (the plant's limits are soft) is followed only up to the limit.
                    let (lim, ref_q) = (&self.robot.limits, self.ref_q);
                    let m = *unload.get_or_insert_with(|| {
                        let measured: [f64; DOF] = std::array::from_fn(|i| {
                            state.position_rad[i]
                                .clamp(lim.position_min_rad[i], lim.position_max_rad[i])
                        });
                        RestMove::new(
                            ref_q,
                            measured,
                            now,
                            lim,
                            HELD_MOVE_LIMIT_SHARE,
                            UNLOAD_TIME_S,
                        )
                    });
                    let (q, qd) = m.sample(now);
                    self.ref_q = q;
                    self.ref_qd = qd;
                    if let Ok(pose) = self.robot.chain.forward(&self.ref_q) {
                        self.ref_pose = pose;
                    }
                    if m.finished(now) {
                        self.release_stage = ReleaseStage::Ramp;
                        self.phase_start_s = now;
                    }
                } else if self.release_stage == ReleaseStage::Ramp {
                    // The jaw command opens linearly over half the gripper's time: the squeeze
                    // on the part eases off before the fingers move.
                    let u = ((now - self.phase_start_s) / (0.5 * self.cfg.gripper_time_s))
                        .clamp(0.0, 1.0);
                    let to = (self.held_opening_m + 0.004).min(FINGER_OPEN_M);
                    self.gripper_m = to * u;
                    if now - self.phase_start_s >= 1.5 * self.cfg.gripper_time_s {
                        self.release_stage = ReleaseStage::Open;
                        self.pending = Pending::Retreat;
                    }
                } else if now - self.phase_start_s >= self.cfg.gripper_time_s {
                    self.pending = Pending::Retreat;
                }
            }
            Phase::Observe | Phase::Replan | Phase::Done | Phase::Fault => {}
        }
        if self.yielding
            && !matches!(
                self.phase,
                Phase::Approach | Phase::Articulate | Phase::Retreat | Phase::Done | Phase::Fault
            )
        {
            // In the release only a move under way ends: the unload takes the reference on.
            self.yield_reference(state, self.phase != Phase::Release);
        }
        if self.release_requested && self.phase == Phase::Observe && self.regrasp_pending {
            // The part reached the goal while the grasp was being recovered: nothing left to do.
            self.pending = Pending::None;
            self.phase = Phase::Done;
        }
        if self.release_requested && self.phase == Phase::Replan {
            self.release_requested = false;
            self.begin_release(now);
        }
        if self.release_requested && self.cfg.stop_approach_at_goal && self.phase == Phase::Approach
        {
            // A new grasp's approach that has moved the part to the goal stops smoothly along
            // its track instead of going on into the part.
            self.begin_stop(now);
        }
        if self.release_requested && self.phase == Phase::Articulate {
            // Decelerate smoothly along the current segment; the release follows when it stops.
            self.begin_stop(now);
        }
        // Grasp monitoring while holding.
        // The jaws close further when the part slips out, and open when the gripper lets go.
        // Once the release is requested the part is where the task wants it: a change of the
        // jaws' opening (a part twisted in the grasp at its stop) no longer starts a regrasp,
        // and the release that follows unloads the arm before the jaws open.
        if matches!(self.phase, Phase::Articulate | Phase::Replan)
            && !self.regrasp_pending
            && !self.release_requested
            && !self.pushing
            && (state.gripper_opening_m < self.cfg.grasp_min_opening_m
                || (state.gripper_opening_m - self.held_opening_m).abs() > self.cfg.grasp_slip_m)
            && !self.try_regrasp(now)
        {
            let r = Reflex::GraspLost {
                opening_m: state.gripper_opening_m,
            };
            self.fault_now(r, now, "the part slipped out of the gripper".into());
            return (
                JointCommand::hold(state.position_rad, self.gripper_m),
                TickStatus::Fault(r),
            );
        }
        if self.pending != Pending::None && !self.settling(now) {
            status = TickStatus::NeedsService;
        }
        if self.phase == Phase::Done {
            status = TickStatus::Done;
        }
        // Command.
        // Along a track, and in a move of the held reference (the yield, the unload), the
        // reference's velocity; held still, zero.
        let held_move = self.yield_move.is_some()
            || (self.phase == Phase::Release
                && matches!(self.release_stage, ReleaseStage::Unload(Some(_))));
        let ref_qd = if held_move
            || matches!(
                self.phase,
                Phase::Approach | Phase::Articulate | Phase::Retreat
            ) {
            self.ref_qd
        } else {
            [0.0; DOF]
        };
        let mut cmd = JointCommand {
            mode: CommandMode::Position,
            position_rad: self.ref_q,
            velocity_rad_s: ref_qd,
            effort_nm: [0.0; DOF],
            gripper_opening_m: self.gripper_m,
        };
        if self.drive == Drive::Impedance {
            let tracking_error_m;
            match self.impedance(state, &ref_qd) {
                Ok((tau, force, error_m)) => {
                    tracking_error_m = error_m;
                    cmd.mode = CommandMode::Torque;
                    cmd.effort_nm = tau;
                    if force > self.peak_force_n {
                        self.peak_force_n = force;
                    }
                    if force > self.cfg.impedance.force_reflex_n {
                        let since = *self.force_high_since.get_or_insert(now);
                        if now - since > self.cfg.impedance.force_reflex_time_s {
                            let r = Reflex::ForceTooHigh { force_n: force };
                            self.fault_now(
                                r,
                                now,
                                "compliance force above the reflex level".into(),
                            );
                            return (
                                JointCommand::hold(state.position_rad, self.gripper_m),
                                TickStatus::Fault(r),
                            );
                        }
                    } else {
                        self.force_high_since = None;
                    }
                }
                Err(r) => {
                    self.fault_now(r, now, "compliance law failed".into());
                    return (
                        JointCommand::hold(state.position_rad, self.gripper_m),
                        TickStatus::Fault(r),
                    );
                }
            }
            // No progress: the end effector is far from its reference for too long. A stall
            // being recovered is not counted again while its motion stops and its reference
            // yields.
            let err = tracking_error_m;
            self.last_tracking_error_m = err;
            let recovering = self.settling(now);
            if err > self.cfg.no_progress_error_m && !recovering {
                let since = *self.off_track_since.get_or_insert(now);
                if now - since > self.cfg.no_progress_time_s && !self.try_yield(now) {
                    let r = Reflex::NoProgress { error_m: err };
                    self.fault_now(r, now, "the end effector stopped following the plan".into());
                    return (
                        JointCommand::hold(state.position_rad, self.gripper_m),
                        TickStatus::Fault(r),
                    );
                }
            } else {
                self.off_track_since = None;
            }
        }
        if let Err(r) = self.validator.validate(now, &cmd) {
            // The rejected command is the last cycle of the fault report.
            self.history.push(self.record(state, &cmd));
            self.fault_now(r, now, "command validation".into());
            return (
                JointCommand::hold(state.position_rad, self.gripper_m),
                TickStatus::Fault(r),
            );
        }
        self.last_cmd = cmd;
        self.history.push(self.record(state, &cmd));
        (cmd, status)
    }

    fn record(&self, state: &JointState<DOF>, cmd: &JointCommand<DOF>) -> CycleRecord {
        CycleRecord {
            time_s: state.time_s,
            phase: self.phase.code(),
            q: state.position_rad,
            qd: state.velocity_rad_s,
            effort: state.effort_nm,
            cmd_q: cmd.position_rad,
            cmd_qd: cmd.velocity_rad_s,
            cmd_effort: cmd.effort_nm,
            cmd_gripper_m: cmd.gripper_opening_m,
        }
    }

    /// Cartesian impedance toward the reference pose; returns joint torques, the unclamped force
    /// magnitude and the position tracking error [m]. Allocation-free.
    fn impedance(
        &mut self,
        state: &JointState<DOF>,
        ref_qd: &[f64; DOF],
    ) -> Result<([f64; DOF], f64, f64), Reflex> {
        let imp = self.cfg.impedance;
        let x = self
            .robot
            .chain
            .jacobian_into(&state.position_rad, &mut self.jac)
            .map_err(|_| Reflex::NotFinite { field: 0, joint: 0 })?;
        let mut j = SMatrix::<f64, 6, DOF>::zeros();
        for r in 0..6 {
            for c in 0..DOF {
                j[(r, c)] = self.jac[(r, c)];
            }
        }
        let qd = SVector::<f64, DOF>::from_column_slice(&state.velocity_rad_s);
        let qd_ref = SVector::<f64, DOF>::from_column_slice(ref_qd);
        let twist = j * qd;
        let twist_ref = j * qd_ref;
        let (dp, dr) = pose_error(&x, &self.ref_pose);
        let v: Vector3<f64> = twist.fixed_rows::<3>(0).into();
        let w: Vector3<f64> = twist.fixed_rows::<3>(3).into();
        let v_ref: Vector3<f64> = twist_ref.fixed_rows::<3>(0).into();
        let w_ref: Vector3<f64> = twist_ref.fixed_rows::<3>(3).into();
        let mut f = dp * imp.stiffness_n_m + (v_ref - v) * imp.damping_n_s_m;
        let force = f.norm();
        if force > imp.max_force_n {
            f *= imp.max_force_n / force;
        }
        let mut m =
            dr * imp.rotational_stiffness_nm_rad + (w_ref - w) * imp.rotational_damping_nm_s_rad;
        let mn = m.norm();
        if mn > imp.max_moment_nm {
            m *= imp.max_moment_nm / mn;
        }
        let mut wrench = SVector::<f64, 6>::zeros();
        wrench.fixed_rows_mut::<3>(0).copy_from(&f);
        wrench.fixed_rows_mut::<3>(3).copy_from(&m);
        let mut tau = j.transpose() * wrench;
        // Null-space joint PD toward the reference configuration.
        let jjt = j * j.transpose() + SMatrix::<f64, 6, 6>::identity() * 1e-4;
        if let Some(inv) = jjt.try_inverse() {
            let jpinv = j.transpose() * inv;
            let null = SMatrix::<f64, DOF, DOF>::identity() - jpinv * j;
            let q = SVector::<f64, DOF>::from_column_slice(&state.position_rad);
            let q_ref = SVector::<f64, DOF>::from_column_slice(&self.ref_q);
            tau +=
                null * ((q_ref - q) * imp.null_stiffness_nm_rad - qd * imp.null_damping_nm_s_rad);
        }
        let mut out = [0.0; DOF];
        for i in 0..DOF {
            let lim = self.robot.limits.effort_nm[i] * 0.9;
            out[i] = tau[i].clamp(-lim, lim);
        }
        Ok((out, force, dp.norm()))
    }

    // ----------------------------------------------------------------------------------------
    // Service (outside the tick; may allocate).
    // ----------------------------------------------------------------------------------------

    /// Do the pending work. `observe` renders an observation and runs perception; it is called
    /// only when an observation is pending. Returns the reflex if the work failed.
    pub fn service(
        &mut self,
        state: &JointState<DOF>,
        perception: &mut dyn Perception,
        input: Option<PerceptionInput<'_>>,
    ) -> Result<(), Reflex> {
        let now = state.time_s;
        match self.pending {
            Pending::None => Ok(()),
            Pending::Retreat => {
                self.pending = Pending::None;
                // From the reference (not the measurement): the compliant reference stays continuous.
                let x = self.ref_pose;
                // Backing off from a lost grasp, shorter back-offs are tried before none at all:
                // the new observation and grasp plan follow either way.
                let full = self.cfg.retreat_distance_m;
                let tries: &[f64] = if self.regrasp_pending {
                    &[1.0, 0.5, 0.25]
                } else {
                    &[1.0]
                };
                let q_ref = self.ref_q;
                for fraction in tries {
                    let back = x.rotation * Vector3::z() * -(full * fraction);
                    let to = Isometry3::from_parts(
                        Translation3::from(x.translation.vector + back),
                        x.rotation,
                    );
                    self.track.clear();
                    self.restart_track();
                    let path = line_path(&x, &to, 10);
                    if append_cartesian_path(
                        &mut self.track,
                        &mut self.ik,
                        &path,
                        &q_ref,
                        &self.cfg.path,
                        &self.robot.limits,
                        self.cfg.path_limit_fraction,
                    )
                    .is_ok()
                    {
                        self.phase = Phase::Retreat;
                        return Ok(());
                    }
                }
                self.track.clear();
                if self.regrasp_pending
                    && self.reach_end_regrasp
                    && !self.release_requested
                    && !self.viewed_from_home
                    && self.look_from_home(now)
                {
                    // At the edge of reach the released part is where it should stay: rather
                    // than a free motion to the next pre-grasp from beside it, which can push it
                    // back, the arm returns to its activation configuration and observes there.
                    return Ok(());
                }
                if self.regrasp_pending && !self.release_requested {
                    // No back-off tracks after a lost grasp: observe from here.
                    self.phase = Phase::Observe;
                    self.pending = Pending::Observation;
                    self.phase_start_s = now;
                } else {
                    // Retreat is best effort: stay where the part was released.
                    self.phase = Phase::Done;
                }
                Ok(())
            }
            Pending::Observation => {
                self.pending = Pending::None;
                // Backed off from the part for a new grasp, the arm may hide it from the camera
                // (a phone under the hand): look again from the configuration the arm was
                // activated in, once per regrasp.
                let hidden = input.as_ref().is_none_or(|i| {
                    i.mask.iter().filter(|m| **m).count() < MIN_REGRASP_VIEW_POINTS
                });
                if self.phase == Phase::Observe
                    && self.regrasp_pending
                    && !self.viewed_from_home
                    && hidden
                    && self.look_from_home(now)
                {
                    return Ok(());
                }
                let Some(input) = input else {
                    let r = Reflex::PerceptionFailed { code: 0 };
                    self.fault_now(r, now, PerceptionError::NoObservation.to_string());
                    return Err(r);
                };
                if self.phase == Phase::Replan && input.points.is_empty() {
                    // The arm holding the part hides all of the object: follow the last estimate
                    // (as with too few part points, `segment_path`).
                    let none = Prediction {
                        flow: Vec::new(),
                        projection: Vec::new(),
                        kind: None,
                    };
                    return self.plan_segment(state, &input, &none);
                }
                let pred = match perception
                    .predict(&input)
                    .and_then(|p| p.check_finite().map(|_| p))
                {
                    Ok(p) => p,
                    Err(e) => {
                        let code = if matches!(e, PerceptionError::NotFinite { .. }) {
                            1
                        } else {
                            0
                        };
                        let r = Reflex::PerceptionFailed { code };
                        self.fault_now(r, now, e.to_string());
                        return Err(r);
                    }
                };
                match self.phase {
                    Phase::Observe => self.plan_grasp(state, &input, &pred),
                    Phase::Replan => self.plan_segment(state, &input, &pred),
                    _ => Ok(()),
                }
            }
        }
    }

    /// Move to the activation configuration and observe again from there (true); false when that
    /// free motion cannot be planned.
    fn look_from_home(&mut self, now: f64) -> bool {
        let (q0, home) = (self.ref_q, self.home_q);
        if self.build_free_motion(&q0, &[0.0; DOF], &[&home]).is_err() {
            self.track.clear();
            return false;
        }
        self.viewed_from_home = true;
        self.phase = Phase::Retreat;
        self.phase_start_s = now;
        self.drive = Drive::Position;
        true
    }

    /// Pre-grasp and grasp poses of a grasp candidate (the pre-grasp backs off along the approach).
    fn grasp_poses(&self, g: &GraspCandidate) -> (Isometry3<f64>, Isometry3<f64>) {
        let rotation = UnitQuaternion::from_rotation_matrix(&g.rotation());
        let grasp = Isometry3::from_parts(Translation3::from(g.grasp_point), rotation);
        let pre = Isometry3::from_parts(
            Translation3::from(g.grasp_point - g.approach * self.cfg.pregrasp_distance_m),
            rotation,
        );
        (pre, grasp)
    }

    /// The inference settings of the policy: AP-only uses the projection as predicted and nothing
    /// of the flow's twist (the paper's ablation); the others use the configured settings.
    fn policy_inference(&self) -> InferenceConfig {
        let mut icfg = self.cfg.inference;
        if self.cfg.policy == Policy::ApOnly {
            icfg.mode = InferenceMode::ApOnly;
            icfg.twist_axis_weight = 0.0;
        }
        icfg
    }

    /// The joint type, fixed at the first observation: the perception's, checked against the
    /// flow's rotational share ([`check_type`]). A prismatic type may later become revolute
    /// (`revise_prismatic_type`, or `revise_prismatic_type_after_failure` at the first
    /// observation after a stall or a lost grasp while pulling), and with
    /// `revise_revolute_type_after_failure` a revolute type prismatic at the first observation
    /// after such a failure.
    fn kind_of(&mut self, input: &PerceptionInput<'_>, pred: &Prediction) -> ArticulationType {
        // Once fixed, the type changes from prismatic to revolute when revising (always, or
        // after the prismatic plan failed), and from revolute to prismatic only after the
        // revolute plan failed and only when that option is on.
        let failed = std::mem::take(&mut self.failed_since_type_check);
        let open = match self.kind {
            None => true,
            Some(ArticulationType::Prismatic) => {
                self.cfg.revise_prismatic_type
                    || (self.cfg.revise_prismatic_type_after_failure && failed)
            }
            Some(ArticulationType::Revolute) => {
                self.cfg.revise_revolute_type_after_failure && failed
            }
        };
        if open {
            let checked = pred
                .kind
                .map(|k| check_type(input.points, &pred.flow, input.mask, k, &self.cfg.inference));
            match (self.kind, checked) {
                (None, c) => self.kind = c,
                (Some(ArticulationType::Prismatic), Some(ArticulationType::Revolute))
                | (Some(ArticulationType::Revolute), Some(ArticulationType::Prismatic)) => {
                    self.kind = checked
                }
                _ => {}
            }
        }
        self.kind.unwrap_or(ArticulationType::Revolute)
    }

    fn plan_grasp(
        &mut self,
        state: &JointState<DOF>,
        input: &PerceptionInput<'_>,
        pred: &Prediction,
    ) -> Result<(), Reflex> {
        let now = state.time_s;
        let kind = self.kind_of(input, pred);
        let masked = input.mask.iter().filter(|m| **m).count();
        let x = self
            .robot
            .chain
            .forward(&state.position_rad)
            .map_err(|_| Reflex::NotFinite { field: 0, joint: 0 })?;
        let cam = Vector3::from(input.camera_position);
        // The same estimate scores every grasp candidate's articulation path below.
        let estimate = infer(
            input.points,
            &pred.flow,
            &pred.projection,
            input.mask,
            kind,
            &self.policy_inference(),
        )
        .ok();
        // A revolute part's handle runs along its hinge: the inferred axis is the fallback for
        // the bar direction when the handle points do not show it.
        let axis_hint = match kind {
            ArticulationType::Revolute => estimate.as_ref().map(|e| e.axis),
            ArticulationType::Prismatic => None,
        };
        let grasp = match select_contact_with_hint(
            input.points,
            &pred.flow,
            input.mask,
            &cam,
            &x.rotation.to_rotation_matrix(),
            &self.cfg.contact,
            axis_hint.as_ref(),
        ) {
            Ok(g) => g,
            Err(e) => {
                let r = Reflex::PerceptionFailed { code: 3 };
                self.fault_now(r, now, e.to_string());
                return Err(r);
            }
        };
        let estimate = estimate.map(|e| self.local_origin(&e, input, pred, &grasp.grasp_point));
        // Seeds for the pre-grasp IK: current, named poses, a spread over the ranges.
        let mut seeds: Vec<[f64; DOF]> = vec![state.position_rad];
        seeds.extend(
            self.robot
                .poses
                .values()
                .map(|p| std::array::from_fn(|i| p[i])),
        );
        let lim = self.robot.limits.clone();
        seeds.extend((0..24).map(|k| {
            std::array::from_fn(|i| {
                lim.position_min_rad[i]
                    + (lim.position_max_rad[i] - lim.position_min_rad[i])
                        * (((k * 7 + i * 13) % 17) as f64 + 0.5)
                        / 17.0
            })
        }));
        // Two equivalent jaw orientations and several arm configurations (the arm is redundant):
        // keep the combination whose articulation path tracks furthest within the joint limits,
        // then the one with the most joint-limit margin.
        let mut best: Option<GraspChoice> = None;
        let mut approach_error: Option<MotionError> = None;
        // The observed object, part included, thinned for the free motion's clearance check.
        let scene: Vec<Vector3<f64>> = {
            let stride = input.points.len().div_ceil(800).max(1);
            input
                .points
                .iter()
                .step_by(stride)
                .map(|p| Vector3::from(*p))
                .collect()
        };
        let mut track_is_best = false;
        // After a lost grasp the arm holds its reference compliantly: start from the reference,
        // at rest, so the first position command continues the last one.
        let (q0, qd0) = if self.regrasp_pending {
            (self.ref_q, [0.0; DOF])
        } else {
            (state.position_rad, state.velocity_rad_s)
        };
        // A round handle bar can be gripped from any direction around its axis: for revolute
        // parts, whose grasp turns with the part, try a few yaws about the bar so the turn stays
        // within reach (prismatic parts and edges: only the normal approach).
        // A handle on a horizontal surface (a lid) is also tried from the side, up to 1.5 rad
        // off the vertical approach: lifted from above, the wrist would have to follow the
        // handle up and over the hinge.
        let lid_like = grasp.approach.z.abs() > 0.7;
        let yaws: &[f64] =
            if grasp.feature == GraspFeature::Handle && kind == ArticulationType::Revolute {
                if lid_like {
                    &[0.0, 0.3, -0.3, 0.6, -0.6, 0.9, -0.9, 1.2, -1.2, 1.5, -1.5]
                } else {
                    &[0.0, 0.3, -0.3, 0.6, -0.6]
                }
            } else {
                &[0.0]
            };
        let candidates: Vec<(bool, f64)> = [false, true]
            .iter()
            .flat_map(|f| yaws.iter().map(move |y| (*f, *y)))
            .collect();
        let full = self.total_steps(kind) + 1;
        'search: for (flip, yaw) in candidates {
            let mut g = grasp;
            if flip {
                g.jaw = -g.jaw;
            }
            if yaw != 0.0 {
                let bar = g.jaw.cross(&g.approach);
                let r =
                    nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(bar), yaw);
                g.approach = r * g.approach;
                g.jaw = r * g.jaw;
            }
            let (pre_pose, grasp_pose) = self.grasp_poses(&g);
            // A candidate that repeats a grasp which closed on nothing ranks below every other
            // candidate that tracks (`avoid_missed_grasps`).
            let fresh = !self.repeats_missed_grasp(&g);
            let mut found: Vec<[f64; DOF]> = Vec::new();
            for seed in &seeds {
                let Ok(q_pre) = self.ik.solve(&pre_pose, seed) else {
                    continue;
                };
                if found
                    .iter()
                    .any(|f| f.iter().zip(&q_pre).all(|(a, b)| (a - b).abs() < 0.05))
                {
                    continue;
                }
                found.push(q_pre);
                // Where the straight approach actually ends: track the line from the pre-grasp.
                let mut q_grasp = q_pre;
                let mut reached = true;
                for w in line_path(&pre_pose, &grasp_pose, 12) {
                    let t = pose_of(&w);
                    let mut ok = false;
                    for _ in 0..200 {
                        match self.ik.track_step(&t, &mut q_grasp) {
                            Ok((dp, dr)) if dp < 1e-5 && dr < 1e-4 => {
                                ok = true;
                                break;
                            }
                            Ok(_) => {}
                            Err(_) => break,
                        }
                    }
                    reached &= ok;
                }
                if !reached {
                    continue;
                }
                let steps = self.feasible_steps(&g, &q_grasp, kind, estimate.as_ref(), input);
                let margin = (0..DOF)
                    .map(|i| {
                        (q_grasp[i] - lim.position_min_rad[i])
                            .min(lim.position_max_rad[i] - q_grasp[i])
                    })
                    .fold(f64::INFINITY, f64::min);
                let score = (fresh && steps > 0, steps, margin);
                let better = best.as_ref().is_none_or(|b| {
                    (score.0, score.1) > (b.0.0, b.0.1)
                        || (score.0 == b.0.0 && score.1 == b.0.1 && score.2 > b.0.2)
                });
                // A candidate counts only if its approach can be executed within the joint
                // limits: an IK branch change along the approach line cannot be time-scaled.
                if better {
                    match self.build_approach(&g, &q_pre, &q0, &qd0, &scene) {
                        Ok(()) => {
                            best = Some((score, g, q_pre, q_grasp));
                            track_is_best = true;
                        }
                        Err(e) => {
                            approach_error = Some(e);
                            track_is_best = false;
                            continue;
                        }
                    }
                    if score.0 && score.1 >= full {
                        break 'search;
                    }
                }
                if found.len() >= 4 {
                    break;
                }
            }
        }
        let Some((_, g, q_pre, _)) = best else {
            let (r, why) = match approach_error {
                Some(e) => (Reflex::Unreachable { stage: 1 }, e.to_string()),
                None => (
                    Reflex::Unreachable { stage: 0 },
                    "no IK solution for the pre-grasp of either jaw orientation".into(),
                ),
            };
            self.fault_now(r, now, why);
            return Err(r);
        };
        // A later candidate's failed build cleared the chosen one's track: build it again.
        if let Err(e) = (!track_is_best)
            .then(|| self.build_approach(&g, &q_pre, &q0, &qd0, &scene))
            .transpose()
        {
            let r = Reflex::Unreachable { stage: 1 };
            self.fault_now(r, now, e.to_string());
            return Err(r);
        }
        self.regrasp_pending = false;
        self.reach_end_regrasp = false;
        // A new grasp: no step along the flow to compare the next observation with.
        self.flow_step_from_to = None;
        self.last_step_motion_m = None;
        self.grasp_start_m = None;
        self.last_motion_m = None;
        self.flow_steps_stuck = 0;
        self.viewed_from_home = false;
        self.grasp_view_estimate = estimate.map(|e| (now, e));
        self.grasp = Some(g);
        self.pushing = false;
        self.replans.push(ReplanRecord {
            time_s: now,
            phase: Phase::Observe,
            estimate: None,
            kind: Some(kind),
            grasp: Some(g),
            masked_points: masked,
            steps_done: 0,
            segment_s: self.track.duration_s(),
        });
        self.phase = Phase::Approach;
        self.drive = Drive::Position;
        self.gripper_m = FINGER_OPEN_M;
        Ok(())
    }

    /// Build the approach to grasp `g` into the track: a free joint motion from `q0` (at
    /// velocity `qd0`) to the pre-grasp solved near `q_pre`, then the straight line to the grasp.
    /// With `check_free_motion`, a free motion that would run through `obstacles` goes by the
    /// activation configuration instead, if that way is clear.
    fn build_approach(
        &mut self,
        g: &GraspCandidate,
        q_pre: &[f64; DOF],
        q0: &[f64; DOF],
        qd0: &[f64; DOF],
        obstacles: &[Vector3<f64>],
    ) -> Result<(), MotionError> {
        let (pre_pose, grasp_pose) = self.grasp_poses(g);
        // The approach line's first sample is the pre-grasp solved as tightly as the line's
        // samples are: end the free motion there, or the command jumps by the IK tolerance's
        // worth of joint motion where the two meet (3.4 mrad in one tick seen near a singular
        // pre-grasp).
        let mut q_pre = *q_pre;
        let _ = solve_sample(&mut self.ik, &pre_pose, &mut q_pre);
        let home = self.home_q;
        let away_from_home = q0.iter().zip(&home).any(|(a, b)| (a - b).abs() > 0.05);
        let mut res = self.build_free_motion(q0, qd0, &[&q_pre]);
        if res.is_ok()
            && self.cfg.check_free_motion
            && away_from_home
            && self.free_motion_hits(obstacles)
        {
            let detour = self.build_free_motion(q0, qd0, &[&home, &q_pre]);
            if detour.is_err() || self.free_motion_hits(obstacles) {
                res = self.build_free_motion(q0, qd0, &[&q_pre]);
            }
        }
        let res = res.and_then(|_| {
            append_cartesian_path(
                &mut self.track,
                &mut self.ik,
                &line_path(&pre_pose, &grasp_pose, 12),
                &q_pre,
                &self.cfg.path,
                &self.robot.limits,
                self.cfg.path_limit_fraction,
            )
        });
        if res.is_err() {
            self.track.clear();
        }
        res
    }

    /// Clear the track and fill it with jerk-limited free motions from `q0` (at velocity `qd0`)
    /// through each of `via` in turn, at rest at each.
    fn build_free_motion(
        &mut self,
        q0: &[f64; DOF],
        qd0: &[f64; DOF],
        via: &[&[f64; DOF]],
    ) -> Result<(), MotionError> {
        self.track.clear();
        self.restart_track();
        let (mut from, mut v) = (*q0, *qd0);
        for q in via {
            append_joint_motion(
                &mut self.track,
                &self.ik,
                &from,
                &v,
                &[0.0; DOF],
                q,
                &self.robot.limits,
                &self.cfg.free_motion,
            )?;
            from = **q;
            v = [0.0; DOF];
        }
        Ok(())
    }

    /// Whether the free motion in the track, sampled every 10 ms, puts a gripper or arm-link
    /// sphere around one of `points` after it has first been clear of them (an arm that starts
    /// beside the part may leave it).
    fn free_motion_hits(&self, points: &[Vector3<f64>]) -> bool {
        if points.is_empty() {
            return false;
        }
        let arm = ArmModel::new(&self.robot.chain, &SAWYER_ARM);
        let mut frames = Vec::new();
        let mut left_start = false;
        for q in self.track.q.iter().step_by(10) {
            let Ok(ee) = self.robot.chain.forward(q) else {
                return true;
            };
            let w = Waypoint {
                position: ee.translation.vector,
                rotation: ee.rotation.to_rotation_matrix(),
            };
            let gripper = clear_prefix(std::slice::from_ref(&w), &SAWYER_GRIPPER, points) == 0;
            let links = match &arm {
                Some(arm) => {
                    self.robot.chain.body_frames_into(q, &mut frames).is_err()
                        || arm.hits(&frames, points)
                }
                None => false,
            };
            let hit = gripper || links;
            if hit && left_start {
                return true;
            }
            left_start |= !hit;
        }
        false
    }

    /// Rough count of articulation steps whose poses solve in IK from the grasp and keep the
    /// gripper clear of the observed points off the part (plan time).
    fn feasible_steps(
        &mut self,
        g: &GraspCandidate,
        q_grasp: &[f64; DOF],
        kind: ArticulationType,
        estimate: Option<&ArticulationEstimate>,
        input: &PerceptionInput<'_>,
    ) -> usize {
        let rot = g.rotation();
        let path = match estimate {
            Some(est) => self.articulation_path(est, &g.grasp_point, &rot, self.total_steps(kind)),
            None => return 0,
        };
        // Where the gripper would run into the rest of the object (a toilet's cistern behind a
        // lid, a cabinet's frame) the path ends there.
        let obstacles: Vec<Vector3<f64>> = input
            .points
            .iter()
            .zip(input.mask)
            .filter(|(_, m)| !**m)
            .map(|(p, _)| Vector3::from(*p))
            .collect();
        // At the grasp and the pre-grasp the part itself is an obstacle too (a gripper lying on a
        // lid); along the path it moves with the gripper.
        let everything: Vec<Vector3<f64>> =
            input.points.iter().map(|p| Vector3::from(*p)).collect();
        let grasp_and_pre = [
            Waypoint {
                position: g.grasp_point,
                rotation: rot,
            },
            Waypoint {
                position: g.grasp_point - g.approach * self.cfg.pregrasp_distance_m,
                rotation: rot,
            },
        ];
        if clear_prefix(&grasp_and_pre, &SAWYER_GRIPPER, &everything) < grasp_and_pre.len() {
            return 0;
        }
        let clear = clear_prefix(&path, &SAWYER_GRIPPER, &obstacles);
        let configurations = self.reachable_configurations(q_grasp, &path[..clear]);
        if !self.cfg.check_arm_links {
            return configurations.len();
        }
        let clear = self.arm_clear_prefix(&path, &configurations, &obstacles, input);
        if clear >= configurations.len()
            || clear as f64 >= self.cfg.arm_check_fraction * path.len() as f64
        {
            configurations.len()
        } else {
            clear
        }
    }

    /// Number of leading waypoints of `path`, at the joint solutions `configurations`, where the
    /// arm links are clear of the object's static points `obstacles` and of the part's points
    /// carried along the path rigidly with the grasp.
    fn arm_clear_prefix(
        &self,
        path: &[Waypoint],
        configurations: &[[f64; DOF]],
        obstacles: &[Vector3<f64>],
        input: &PerceptionInput<'_>,
    ) -> usize {
        let Some(arm) = ArmModel::new(&self.robot.chain, &SAWYER_ARM) else {
            return configurations.len();
        };
        // A few hundred points of each are enough for spheres of 55–70 mm.
        let thin = |v: Vec<Vector3<f64>>, max: usize| -> Vec<Vector3<f64>> {
            let stride = v.len().div_ceil(max).max(1);
            v.into_iter().step_by(stride).collect()
        };
        let part = thin(
            input
                .points
                .iter()
                .zip(input.mask)
                .filter(|(_, m)| **m)
                .map(|(p, _)| Vector3::from(*p))
                .collect(),
            300,
        );
        let statics = thin(obstacles.to_vec(), 600);
        let Some(first) = path.first() else {
            return 0;
        };
        let to_grasp = pose_of(first).inverse();
        let mut frames = Vec::new();
        let mut moved = Vec::with_capacity(part.len());
        for (i, q) in configurations.iter().enumerate() {
            if self.robot.chain.body_frames_into(q, &mut frames).is_err() {
                return i;
            }
            let carry = pose_of(&path[i]) * to_grasp;
            moved.clear();
            moved.extend(
                part.iter()
                    .map(|p| (carry * nalgebra::Point3::from(*p)).coords),
            );
            if arm.hits(&frames, &statics) || arm.hits(&frames, &moved) {
                return i;
            }
        }
        configurations.len()
    }

    /// Number of leading waypoints of `path` that can be tracked from `q_start` the way execution
    /// does (warm-started DLS steps without null-space motion), stopping at a singularity (a large
    /// joint jump between neighbouring waypoints).
    fn reachable_prefix(&mut self, q_start: &[f64; DOF], path: &[Waypoint]) -> usize {
        self.reachable_configurations(q_start, path).len()
    }

    /// The joint solutions of the leading waypoints of `path` that [`Self::reachable_prefix`]
    /// counts.
    fn reachable_configurations(
        &mut self,
        q_start: &[f64; DOF],
        path: &[Waypoint],
    ) -> Vec<[f64; DOF]> {
        let mut reached = Vec::with_capacity(path.len());
        // DLS is path-dependent in the null space: follow the path in small increments, as the
        // 1 ms samples of execution do, so the check ends in the configuration execution reaches.
        const SUBSTEPS: usize = 25;
        let mut q = *q_start;
        for i in 0..path.len() {
            let before = q;
            let to = pose_of(&path[i]);
            let from = if i == 0 { to } else { pose_of(&path[i - 1]) };
            let n = if i == 0 { 1 } else { SUBSTEPS };
            for k in 1..=n {
                let target = from.lerp_slerp(&to, k as f64 / n as f64);
                let mut ok = false;
                for _ in 0..100 {
                    match self.ik.track_step(&target, &mut q) {
                        Ok((dp, dr)) if dp < 1e-6 && dr < 1e-5 => {
                            ok = true;
                            break;
                        }
                        Ok(_) => {}
                        Err(_) => return reached,
                    }
                }
                if !ok {
                    // Accept what execution accepts: a small residual near a singularity.
                    let x = match self.robot.chain.forward(&q) {
                        Ok(x) => x,
                        Err(_) => return reached,
                    };
                    let (dp, dr) = pose_error(&x, &target);
                    if dp.norm() > crate::motion::MAX_RESIDUAL_M
                        || dr.norm() > crate::motion::MAX_RESIDUAL_RAD
                    {
                        return reached;
                    }
                }
            }
            if before.iter().zip(&q).any(|(a, b)| (a - b).abs() > 0.25) {
                return reached;
            }
            reached.push(q);
        }
        reached
    }

    /// The newest estimate: the last segment's, or the one from the last grasp's view when that
    /// came later (a part hidden at the first replan after a grasp).
    fn last_estimate(&self) -> Option<ArticulationEstimate> {
        let segment = self
            .replans
            .iter()
            .rev()
            .find_map(|r| r.estimate.map(|e| (r.time_s, e)));
        match (segment, self.grasp_view_estimate) {
            (Some((ts, a)), Some((tg, b))) => Some(if tg > ts { b } else { a }),
            (s, g) => s.or(g).map(|(_, e)| e),
        }
    }

    /// The next segment's waypoints planned from `start_pose` (the first one moved to the
    /// reference pose), the estimate they follow (FlowBot++ variants) and the number of steps to
    /// execute.
    fn segment_path(
        &mut self,
        now: f64,
        input: &PerceptionInput<'_>,
        pred: &Prediction,
        kind: ArticulationType,
        start_pose: &Isometry3<f64>,
    ) -> Result<(Vec<Waypoint>, Option<ArticulationEstimate>, usize), Reflex> {
        let p = start_pose.translation.vector;
        let rot = start_pose.rotation.to_rotation_matrix();
        let remaining = self.cfg.max_steps.saturating_sub(self.steps_done).max(1);
        // FlowBot++ (and its AP-only ablation) after a failed plan follows the flow at the
        // grasp while the part is in view; hidden, it keeps following the last estimate's path.
        let follow_flow = match self.cfg.policy {
            Policy::Flowbot3d | Policy::NormalDirection => true,
            Policy::FlowbotPp | Policy::ApOnly => {
                self.following_flow && input.mask.iter().any(|m| *m)
            }
            Policy::OpenLoop => false,
        };
        let mut out = if follow_flow {
            let normal = self.cfg.policy == Policy::NormalDirection;
            self.flow_step(now, input, pred, kind, &p, &rot, normal)?
        } else {
            let icfg = self.policy_inference();
            let inferred = infer(
                input.points,
                &pred.flow,
                &pred.projection,
                input.mask,
                kind,
                &icfg,
            )
            // The arm holding the part can hide it from the camera: with too few masked
            // points keep following the last estimate (open loop for this segment).
            .or_else(|e| match e {
                InferenceError::TooFewPoints { .. } => self.last_estimate().ok_or(e),
                e => Err(e),
            });
            let est = match inferred {
                Ok(e) => e,
                Err(e) => {
                    let r = Reflex::PerceptionFailed { code: 2 };
                    self.fault_now(r, now, e.to_string());
                    return Err(r);
                }
            };
            let est = self.local_origin(&est, input, pred, &p);
            let est = self.along_last_motion(est, &p, &rot);
            let k_total = self.total_steps(kind);
            let h = if self.cfg.policy == Policy::OpenLoop {
                k_total
            } else {
                self.cfg.horizon_steps
            };
            let h = h.min(remaining).max(1);
            let full = self.articulation_path(&est, &p, &rot, k_total.max(h));
            (full[..=h].to_vec(), Some(est), h)
        };
        // The segment starts at the reference, whatever pose it was planned from.
        if let Some(first) = out.0.first_mut() {
            first.position = self.ref_pose.translation.vector;
            first.rotation = self.ref_pose.rotation.to_rotation_matrix();
        }
        Ok(out)
    }

    /// One step along the predicted flow (`normal`: the surface normal) at the masked point
    /// nearest the grasp `p`, the orientation `rot` kept: FlowBot3D's (or Normal Direction's)
    /// segment, and FlowBot++'s (or AP-only's) after a failed plan.
    #[allow(clippy::too_many_arguments)]
    fn flow_step(
        &mut self,
        now: f64,
        input: &PerceptionInput<'_>,
        pred: &Prediction,
        kind: ArticulationType,
        p: &Vector3<f64>,
        rot: &nalgebra::Rotation3<f64>,
        normal: bool,
    ) -> Result<(Vec<Waypoint>, Option<ArticulationEstimate>, usize), Reflex> {
        // One step along the flow (or the surface normal) at the point nearest the grasp.
        let near = (0..input.points.len())
            .filter(|&i| input.mask[i])
            .min_by(|&a, &b| {
                (Vector3::from(input.points[a]) - *p)
                    .norm()
                    .total_cmp(&(Vector3::from(input.points[b]) - *p).norm())
            });
        let Some(i) = near else {
            let r = Reflex::PerceptionFailed { code: 4 };
            self.fault_now(r, now, "no masked point near the grasp".into());
            return Err(r);
        };
        let dir = if normal {
            crate::planning::contact::surface_normal(
                input.points,
                input.mask,
                i,
                &Vector3::from(input.camera_position),
            )
        } else {
            Vector3::from(pred.flow[i]).try_normalize(1e-9)
        };
        let Some(dir) = dir else {
            let r = Reflex::PerceptionFailed { code: 2 };
            self.fault_now(
                r,
                now,
                if normal {
                    "no surface normal at the grasp".into()
                } else {
                    "zero flow at the grasp".into()
                },
            );
            return Err(r);
        };
        // The held part keeps moving the way it last moved (`keep_opening_direction`).
        let dir = match self.last_motion_m {
            Some(m) if self.cfg.keep_opening_direction && runs_back(&dir, &m) => -dir,
            _ => dir,
        };
        // Under the compliance the held gripper moves the way the part lets it: the last
        // step's measured motion is the part's motion at the grasp (`flow_step_motion_weight`).
        let dir = if !normal && matches!(self.cfg.policy, Policy::FlowbotPp | Policy::ApOnly) {
            guided_step_direction(
                &dir,
                self.last_step_motion_m.as_ref(),
                self.cfg.flow_step_motion_weight,
            )
        } else {
            dir
        };
        let step = match kind {
            ArticulationType::Revolute => self.cfg.revolute_step_rad * 0.5,
            ArticulationType::Prismatic => self.cfg.prismatic_step_m,
        };
        let step_m = if kind == ArticulationType::Revolute {
            step.max(0.02)
        } else {
            step
        };
        Ok((
            vec![
                Waypoint {
                    position: *p,
                    rotation: *rot,
                },
                Waypoint {
                    position: p + dir * step_m,
                    rotation: *rot,
                },
            ],
            None,
            1,
        ))
    }

    /// The longest of 3/4, 1/2 and 1/4 of the first step of `path` that can be tracked from
    /// `q_start`, as a two-waypoint path.
    fn shortest_reachable_step(
        &mut self,
        q_start: &[f64; DOF],
        path: &[Waypoint],
    ) -> Option<Vec<Waypoint>> {
        let (a, b) = (path.first()?, path.get(1)?);
        let (pa, pb) = (pose_of(a), pose_of(b));
        for fraction in [0.75, 0.5, 0.25] {
            let to = pa.lerp_slerp(&pb, fraction);
            let short = vec![
                *a,
                Waypoint {
                    position: to.translation.vector,
                    rotation: to.rotation.to_rotation_matrix(),
                },
            ];
            if self.reachable_prefix(q_start, &short) == 2 {
                return Some(short);
            }
        }
        None
    }

    /// FlowBot++ with `local_flow_origin_k > 0`: the estimate with its origin aligned to the flow
    /// near `at`; otherwise the estimate as it is.
    fn local_origin(
        &self,
        est: &ArticulationEstimate,
        input: &PerceptionInput<'_>,
        pred: &Prediction,
        at: &Vector3<f64>,
    ) -> ArticulationEstimate {
        if self.cfg.policy != Policy::FlowbotPp {
            return *est;
        }
        crate::articulation::align_origin_to_local_flow(
            est,
            input.points,
            &pred.flow,
            input.mask,
            at,
            self.cfg.local_flow_origin_k,
        )
    }

    fn total_steps(&self, kind: ArticulationType) -> usize {
        match kind {
            ArticulationType::Revolute => {
                (self.cfg.goal_angle_rad / self.cfg.revolute_step_rad).ceil() as usize
            }
            ArticulationType::Prismatic => {
                (self.cfg.goal_length_m / self.cfg.prismatic_step_m).ceil() as usize
            }
        }
    }

    fn articulation_path(
        &self,
        est: &ArticulationEstimate,
        p: &Vector3<f64>,
        rot: &nalgebra::Rotation3<f64>,
        k: usize,
    ) -> Vec<Waypoint> {
        match est.kind {
            ArticulationType::Revolute => revolute_trajectory(
                p,
                rot,
                &est.axis,
                &est.origin,
                self.cfg.revolute_step_rad * k as f64,
                k,
            ),
            ArticulationType::Prismatic => {
                prismatic_trajectory(p, rot, &est.axis, self.cfg.prismatic_step_m * k as f64, k)
            }
        }
    }

    /// `est` with its axis reversed when, with `keep_opening_direction`, its first step from `p`
    /// runs against the held tool's motion since the grasp (a flow predicted the wrong way round
    /// would close the part again); else `est` as it is.
    fn along_last_motion(
        &self,
        est: ArticulationEstimate,
        p: &Vector3<f64>,
        rot: &nalgebra::Rotation3<f64>,
    ) -> ArticulationEstimate {
        let Some(m) = self
            .last_motion_m
            .filter(|_| self.cfg.keep_opening_direction)
        else {
            return est;
        };
        let first = self.articulation_path(&est, p, rot, 1);
        let step = match first.as_slice() {
            [a, b, ..] => b.position - a.position,
            _ => return est,
        };
        if runs_back(&step, &m) {
            ArticulationEstimate {
                axis: -est.axis,
                ..est
            }
        } else {
            est
        }
    }

    /// Count one step along the flow that moved the gripper `moved_m` of the `planned_m` to its
    /// target: after [`STUCK_FLOW_STEPS`] in a row that each moved less than a quarter of the
    /// way, a stall is recovered (the next step is planned from where the arm is, as every step
    /// is) or, without recoveries left, the `no_progress` reflex.
    fn count_flow_step(&mut self, now: f64, planned_m: f64, moved_m: f64) -> Result<(), Reflex> {
        self.flow_steps_stuck = if moved_m < 0.25 * planned_m {
            self.flow_steps_stuck + 1
        } else {
            0
        };
        if self.flow_steps_stuck < STUCK_FLOW_STEPS {
            return Ok(());
        }
        self.flow_steps_stuck = 0;
        if self.stall_recoveries_done < self.cfg.max_stall_recoveries {
            self.stall_recoveries_done += 1;
            return Ok(());
        }
        let r = Reflex::NoProgress {
            error_m: planned_m - moved_m,
        };
        self.fault_now(
            r,
            now,
            format!(
                "{STUCK_FLOW_STEPS} steps along the flow in a row each moved the gripper less \
                 than a quarter of the way"
            ),
        );
        Err(r)
    }

    fn plan_segment(
        &mut self,
        state: &JointState<DOF>,
        input: &PerceptionInput<'_>,
        pred: &Prediction,
    ) -> Result<(), Reflex> {
        let now = state.time_s;
        let at = self
            .robot
            .chain
            .forward(&state.position_rad)
            .ok()
            .map(|m| m.translation.vector);
        // Steps along the flow are shorter than `no_progress_error_m`, so a part that does not
        // move never trips the no-progress reflex while they are tracked: count the steps after
        // which the gripper got less than a quarter of the way to the step's target instead.
        // The held tool's motion since the grasp gives the direction the part opens in: the
        // chord of an arc turned by θ is θ/2 off its tangent, so it points the way the part
        // opens until it has turned by half a turn, even after a segment that closed it again.
        if self.grasp_start_m.is_none() {
            self.grasp_start_m = at;
        }
        self.last_motion_m = match (self.grasp_start_m, at) {
            (Some(from), Some(at)) => Some(at - from).filter(|d| d.norm() > MIN_DIRECTION_MOTION_M),
            _ => None,
        };
        self.last_step_motion_m = None;
        if let (Some((from, to)), Some(at)) = (self.flow_step_from_to.take(), at) {
            let (planned_m, moved_m) = ((to - from).norm(), (at - from).norm());
            self.last_step_motion_m = Some(at - from).filter(|_| moved_m >= MIN_STEP_MOTION_M);
            self.count_flow_step(now, planned_m, moved_m)?;
        }
        let kind = self.kind_of(input, pred);
        let masked = input.mask.iter().filter(|m| **m).count();
        // The grasp is rigidly attached: plan from where the part holds the gripper (measured) or
        // from the current reference pose. A measured start whose first step is out of reach falls
        // back to the reference.
        let measured = if self.cfg.replan_from_measured_pose {
            self.robot.chain.forward(&state.position_rad).ok()
        } else {
            None
        };
        let q_ref = self.ref_q;
        let mut from_measured = None;
        if let Some(start) = measured {
            let planned = self.segment_path(now, input, pred, kind, &start)?;
            let reach = self.reachable_prefix(&q_ref, &planned.0);
            if reach >= 2 {
                from_measured = Some((planned, reach));
            }
        }
        // The goal is set beyond the open state: execute the reachable part of the segment; at the
        // end of reach, finish instead of pushing on.
        let ((mut path, estimate, steps), mut reach) = match from_measured {
            Some(planned) => planned,
            None => {
                let start = self.ref_pose;
                let planned = self.segment_path(now, input, pred, kind, &start)?;
                let reach = self.reachable_prefix(&q_ref, &planned.0);
                (planned, reach)
            }
        };
        if estimate.is_none() && path.len() == 2 {
            let left_m = (path[1].position - path[0].position).norm();
            if left_m < 1e-3 {
                // The arm lags the reference by the whole step along the flow: there is nothing
                // to move toward. A stuck step; observe again.
                self.count_flow_step(now, 1.0, 0.0)?;
                self.pending = Pending::Observation;
                self.phase_start_s = now;
                return Ok(());
            }
        }
        if reach < 2 && self.steps_done > 0 && self.creeps_done < self.cfg.reach_creep_segments {
            // The full step is out of reach: creep toward the edge of reach with a shorter one
            // (a fraction of the first step; over one 5° step the chord is within 0.3 mm of the
            // arc).
            if let Some(short) = self.shortest_reachable_step(&q_ref, &path) {
                self.creeps_done += 1;
                path = short;
                reach = 2;
            }
        }
        if reach < 2 {
            if self.steps_done > 0 {
                self.finish_at_reach_end(now);
                return Ok(());
            }
            if self.fall_back_to_flow(input) {
                return self.plan_segment(state, input, pred);
            }
            let r = Reflex::Unreachable { stage: 2 };
            self.fault_now(r, now, "the first articulation step is out of reach".into());
            return Err(r);
        }
        let mut steps = steps.min(reach - 1);
        // A segment that cannot be time-parameterised within the joint limits (a singularity on
        // the way) is shortened; at the end of what can be executed, finish instead.
        loop {
            let sub = &path[..(steps + 1).min(path.len())];
            self.track.clear();
            self.restart_track();
            match append_cartesian_path(
                &mut self.track,
                &mut self.ik,
                sub,
                &q_ref,
                &self.cfg.path,
                &self.robot.limits,
                self.cfg.path_limit_fraction,
            ) {
                Ok(()) => break,
                Err(e) if steps > 1 => {
                    let _ = e;
                    steps /= 2;
                }
                Err(e) => {
                    self.track.clear();
                    if self.steps_done > 0 {
                        self.finish_at_reach_end(now);
                        return Ok(());
                    }
                    if self.fall_back_to_flow(input) {
                        return self.plan_segment(state, input, pred);
                    }
                    let r = Reflex::Unreachable { stage: 2 };
                    self.fault_now(r, now, e.to_string());
                    return Err(r);
                }
            }
        }
        self.estimate = estimate.or(self.estimate);
        self.segment_steps = steps;
        // A step along the flow (no estimate): where the gripper is and where the step goes.
        self.flow_step_from_to = match (estimate, at, path.last()) {
            (None, Some(at), Some(to)) => Some((at, to.position)),
            _ => None,
        };
        self.replans.push(ReplanRecord {
            time_s: now,
            phase: Phase::Replan,
            estimate,
            kind: Some(kind),
            grasp: None,
            masked_points: masked,
            steps_done: self.steps_done,
            segment_s: self.track.duration_s(),
        });
        self.phase = Phase::Articulate;
        self.drive = Drive::Impedance;
        Ok(())
    }
}
