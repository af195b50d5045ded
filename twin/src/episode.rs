//! Closed-loop episodes: the controller drives the twin through the plant interface in lockstep,
//! observations are rendered depth point clouds (robot occlusion included), perception latency is
//! modelled in simulated time, and the episode's metrics are computed from the per-tick trace.

use std::time::Instant;

use flowbot_controller::perception::{Perception, PerceptionInput};
use flowbot_controller::runtime::{
    Controller, ControllerConfig, FaultReport, Pending, Reflex, ReplanRecord, TickStatus,
};
use flowbot_controller::{JointCommand, JointState, Plant, PlantStatus};
use flowbot_objects::JointType;
use serde::{Deserialize, Serialize};

use crate::camera::CameraRays;
use crate::config::SceneConfig;
use crate::error::Result;
use crate::observation::Observation;
use crate::perception::{OracleNoise, OraclePerception};
use crate::twin::{FaultInjection, Twin};

/// Settings of one episode besides the scene and the controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EpisodeConfig {
    /// Perception latency in simulated time: the arm holds while perception runs [s].
    pub perception_latency_s: f64,
    /// Success threshold on the normalized distance (paper: 0.1).
    pub success_threshold: f64,
    /// The part counts as fully open (the policy's termination condition) below this normalized
    /// distance.
    pub open_threshold: f64,
    /// Keep the per-tick trace.
    pub keep_trace: bool,
    /// Noisy-oracle degradations (all zero: exact oracle).
    pub oracle_noise: OracleNoise,
    /// Simulated hardware faults.
    pub faults: FaultInjection,
    /// Keep every command sent to the plant (for [`replay_commands`]).
    pub record_commands: bool,
}

impl Default for EpisodeConfig {
    fn default() -> Self {
        EpisodeConfig {
            perception_latency_s: 0.1,
            success_threshold: 0.1,
            open_threshold: 0.03,
            keep_trace: true,
            oracle_noise: OracleNoise::default(),
            faults: FaultInjection::default(),
            record_commands: false,
        }
    }
}

/// One control tick of the trace.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct TraceRow {
    /// Simulated time [s].
    pub time_s: f64,
    /// Phase code.
    pub phase: u8,
    /// Measured joint positions [rad].
    pub q: [f64; 7],
    /// Commanded joint positions [rad].
    pub cmd_q: [f64; 7],
    /// Commanded torques [N·m].
    pub cmd_effort: [f64; 7],
    /// Grasp-site position [m].
    pub ee: [f64; 3],
    /// Target part joint value [rad] or [m].
    pub part_q: f64,
    /// Target part joint velocity.
    pub part_qd: f64,
    /// Gripper opening per finger [m].
    pub gripper_m: f64,
}

/// Metrics of one episode.
#[derive(Debug, Clone, Serialize, Default)]
pub struct EpisodeMetrics {
    /// ‖j_end − j_goal‖ / ‖j_goal − j_init‖.
    pub normalized_distance: f64,
    /// normalized_distance ≤ success threshold.
    pub success: bool,
    /// Simulated time [s].
    pub sim_time_s: f64,
    /// Wall-clock time [s].
    pub wall_time_s: f64,
    /// Observations that led to a plan (first grasp plan included).
    pub replans: usize,
    /// Lost grasps recovered by a new grasp (`ControllerConfig::max_regrasps`).
    pub regrasps: usize,
    /// Stalls recovered by stopping, yielding and observing again
    /// (`ControllerConfig::max_stall_recoveries`).
    pub stall_recoveries: usize,
    /// Articulation steps executed.
    pub steps: usize,
    /// Grasp-site path length [m].
    pub ee_path_length_m: f64,
    /// RMS jerk of the grasp-site position while articulating [m/s³].
    pub ee_rms_jerk_m_s3: f64,
    /// Peak |velocity| of the part [rad/s] or [m/s].
    pub part_peak_velocity: f64,
    /// Peak |acceleration| of the part [rad/s²] or [m/s²].
    pub part_peak_acceleration: f64,
    /// Sign changes of the part velocity above a dead band (back-and-forth motion).
    pub part_velocity_sign_changes: usize,
    /// Displacement of the object's base [m] (unwanted motion; 0 for a fixed base).
    pub base_displacement_m: f64,
    /// Peak unclamped compliance force [N].
    pub peak_force_n: f64,
    /// Limit violations (validation reflexes).
    pub limit_violations: usize,
    /// The reflex that ended the episode, if any.
    pub fault: Option<String>,
    /// Wall time spent rendering observations [s].
    pub observe_wall_s: f64,
    /// Wall time spent building the twin and the controller [s].
    pub setup_wall_s: f64,
    /// Wall time spent in perception and planning (`Controller::service`) [s].
    pub plan_wall_s: f64,
    /// Wall time spent stepping the physics [s].
    pub physics_wall_s: f64,
}

/// Everything an episode produced.
#[derive(Debug, Clone, Serialize)]
pub struct EpisodeResult {
    /// Metrics.
    pub metrics: EpisodeMetrics,
    /// Per-tick trace (empty unless kept).
    #[serde(skip)]
    pub trace: Vec<TraceRow>,
    /// Per-replan estimates.
    pub replans: Vec<ReplanRecord>,
    /// Fault with the last cycles, if the controller faulted.
    pub fault: Option<FaultReport>,
    /// Wall-clock duration of every controller tick (no physics, no perception) [ns].
    #[serde(skip)]
    pub tick_ns: Vec<u64>,
    /// Every command written to the plant, one per tick (empty unless recorded).
    #[serde(skip)]
    pub commands: Vec<JointCommand<7>>,
}

/// Physics alone for an episode: a fresh twin of `scene` receives the recorded `commands`, one per
/// control period, with the plant's drive and the physics steps but no controller, perception or
/// metrics. Returns the wall time [s], model compilation included. The baseline for the loop's overhead: same simulated time,
/// same contacts.
pub fn replay_commands(
    scene: &SceneConfig,
    faults: FaultInjection,
    commands: &[JointCommand<7>],
    period_s: f64,
) -> Result<f64> {
    // Model compilation counts on both sides: the episode's wall time includes its own.
    let t = Instant::now();
    let mut twin = Twin::new(scene)?;
    twin.faults = faults;
    let steps = (period_s / twin.timestep_s()).round().max(1.0) as usize;
    for cmd in commands {
        twin.set_command(cmd)?;
        twin.step_n(steps)?;
    }
    Ok(t.elapsed().as_secs_f64())
}

/// Normalized distance of the paper's appendix.
pub fn normalized_distance(j_end: f64, j_init: f64, j_goal: f64) -> f64 {
    (j_end - j_goal).abs() / (j_goal - j_init).abs().max(1e-12)
}

/// Run one episode of `controller_cfg` on the scene with the (noisy) oracle as perception.
pub fn run_episode(
    scene: &SceneConfig,
    controller_cfg: &ControllerConfig,
    ep: &EpisodeConfig,
) -> Result<EpisodeResult> {
    run_episode_with(scene, controller_cfg, ep, None)
}

/// Run one episode with `perception` (a learned model, for instance) in place of the oracle;
/// `None` uses the oracle configured by `ep.oracle_noise`.
pub fn run_episode_with(
    scene: &SceneConfig,
    controller_cfg: &ControllerConfig,
    ep: &EpisodeConfig,
    mut perception: Option<&mut dyn Perception>,
) -> Result<EpisodeResult> {
    let wall = Instant::now();
    let mut twin = Twin::new(scene)?;
    twin.faults = ep.faults;
    let robot = twin.robot().clone();
    let mut ctrl = Controller::configure(robot, controller_cfg.clone(), 60.0).map_err(|e| {
        crate::error::TwinError::config(format!("controller.{}", e.field), e.value, e.reason)
    })?;
    let mut oracle = OraclePerception::new(ep.oracle_noise);
    let rays = CameraRays::new(&scene.camera);
    let setup_wall = wall.elapsed().as_secs_f64();
    let period = 1.0 / controller_cfg.rate_hz;
    let k = twin.target_part();
    let part = twin.parts()[k].clone();
    let j_init = twin.part_qpos(k);
    let base0 = twin.data().xpos()[twin.object_root_body()];
    let mut state = JointState::default();
    let _ = Plant::read(&mut twin, &mut state);
    ctrl.activate(&state);
    let mut trace = Vec::new();
    let mut waiting: Option<(Option<Observation>, f64)> = None;
    let mut limit_violations = 0;
    let (mut path_len, mut last_ee): (f64, Option<[f64; 3]>) = (0.0, None);
    let mut ee_hist: Vec<[f64; 3]> = Vec::new();
    let mut jerk_sq = (0.0, 0usize);
    let (mut last_part_qd, mut peak_v, mut peak_a, mut sign_changes, mut last_sign) =
        (0.0, 0.0f64, 0.0f64, 0usize, 0i8);
    let dead_band = if part.joint_type == JointType::Revolute {
        0.02
    } else {
        0.005
    };
    let mut replans = 0usize;
    let grasp_site = twin.site_id(flowbot_robots::sawyer::GRASP_SITE)?;
    let mut tick_ns = Vec::with_capacity(64 * 1024);
    let mut commands = Vec::new();
    let (mut observe_wall, mut plan_wall, mut physics_wall) = (0.0, 0.0, 0.0);
    loop {
        if let PlantStatus::Fault { reason } = Plant::read(&mut twin, &mut state) {
            ctrl.raise(Reflex::PlantFault, state.time_s, reason);
        }
        let t_tick = Instant::now();
        let (cmd, status) = ctrl.tick(&state);
        tick_ns.push(t_tick.elapsed().as_nanos() as u64);
        if ep.record_commands {
            commands.push(cmd);
        }
        match Plant::write(&mut twin, &cmd) {
            PlantStatus::Ok => {}
            PlantStatus::CommandRejected { field, reason } => ctrl.raise(
                Reflex::PlantFault,
                state.time_s,
                format!("plant rejected {field}: {reason}"),
            ),
            PlantStatus::Fault { reason } => ctrl.raise(Reflex::PlantFault, state.time_s, reason),
        }
        if let TickStatus::Fault(r) = status {
            if r.is_limit_violation() {
                limit_violations += 1;
            }
            break;
        }
        if status == TickStatus::Done {
            break;
        }
        if ctrl.pending() != Pending::Observation {
            // An observation in flight is dropped once nobody waits for it (a grasp lost while
            // a replan was pending): the next request takes a fresh one.
            waiting = None;
        }
        if status == TickStatus::NeedsService && ctrl.pending() != Pending::None {
            match (ctrl.pending(), &waiting) {
                (Pending::Observation, None) => {
                    let dropped = ep
                        .faults
                        .drop_observations_after_s
                        .is_some_and(|t| state.time_s >= t);
                    let t_obs = Instant::now();
                    let obs = if dropped {
                        None
                    } else {
                        let mut o = twin.observe_with(&rays)?;
                        if ep
                            .faults
                            .hide_part_after_s
                            .is_some_and(|t| state.time_s >= t)
                        {
                            o.mask.iter_mut().for_each(|m| *m = false);
                        }
                        Some(o)
                    };
                    observe_wall += t_obs.elapsed().as_secs_f64();
                    waiting = Some((obs, state.time_s + ep.perception_latency_s));
                }
                (Pending::Observation, Some((_, ready))) if state.time_s >= *ready => {
                    let (obs, _) = waiting.take().expect("waiting");
                    let input = obs.as_ref().map(|o| {
                        oracle.set_observation(o);
                        PerceptionInput {
                            points: &o.points,
                            mask: &o.mask,
                            camera_position: o.camera_position,
                        }
                    });
                    let t_plan = Instant::now();
                    let p: &mut dyn Perception = match perception.as_deref_mut() {
                        Some(p) => p,
                        None => &mut oracle,
                    };
                    let _ = ctrl.service(&state, p, input);
                    plan_wall += t_plan.elapsed().as_secs_f64();
                    replans += 1;
                }
                (Pending::Retreat, _) => {
                    let p: &mut dyn Perception = match perception.as_deref_mut() {
                        Some(p) => p,
                        None => &mut oracle,
                    };
                    let _ = ctrl.service(&state, p, None);
                }
                _ => {}
            }
        }
        let t_phys = Instant::now();
        let advanced = Plant::advance(&mut twin, period);
        physics_wall += t_phys.elapsed().as_secs_f64();
        if let PlantStatus::Fault { reason } = advanced {
            ctrl.raise(Reflex::PlantFault, state.time_s, reason);
        }
        // Metrics from the new state.
        let pq = twin.part_qpos(k);
        let pqd = twin.data().qvel()[twin.model().jnt_dofadr()[part.joint_id] as usize];
        let ee = twin.site_position(grasp_site);
        if let Some(l) = last_ee {
            path_len +=
                ((ee[0] - l[0]).powi(2) + (ee[1] - l[1]).powi(2) + (ee[2] - l[2]).powi(2)).sqrt();
        }
        last_ee = Some(ee);
        if ctrl.phase() == flowbot_controller::runtime::Phase::Articulate {
            ee_hist.push(ee);
            let n = ee_hist.len();
            if n >= 4 {
                let j: f64 = (0..3)
                    .map(|c| {
                        (ee_hist[n - 1][c] - 3.0 * ee_hist[n - 2][c] + 3.0 * ee_hist[n - 3][c]
                            - ee_hist[n - 4][c])
                            / period.powi(3)
                    })
                    .map(|x| x * x)
                    .sum();
                jerk_sq.0 += j;
                jerk_sq.1 += 1;
            }
        } else {
            ee_hist.clear();
        }
        peak_v = peak_v.max(pqd.abs());
        peak_a = peak_a.max(((pqd - last_part_qd) / period).abs());
        last_part_qd = pqd;
        let sign = if pqd > dead_band {
            1
        } else if pqd < -dead_band {
            -1
        } else {
            0
        };
        if sign != 0 {
            if last_sign != 0 && sign != last_sign {
                sign_changes += 1;
            }
            last_sign = sign;
        }
        if ep.keep_trace {
            trace.push(TraceRow {
                time_s: state.time_s,
                phase: ctrl.phase().code(),
                q: state.position_rad,
                cmd_q: cmd.position_rad,
                cmd_effort: cmd.effort_nm,
                ee,
                part_q: pq,
                part_qd: pqd,
                gripper_m: state.gripper_opening_m,
            });
        }
        if normalized_distance(pq, j_init, part.open) <= ep.open_threshold {
            ctrl.request_release();
        }
    }
    let j_end = twin.part_qpos(k);
    let nd = normalized_distance(j_end, j_init, part.open);
    let base1 = twin.data().xpos()[twin.object_root_body()];
    let base_disp = ((base1[0] - base0[0]).powi(2)
        + (base1[1] - base0[1]).powi(2)
        + (base1[2] - base0[2]).powi(2))
    .sqrt();
    let fault = ctrl.fault().cloned();
    let metrics = EpisodeMetrics {
        normalized_distance: nd,
        success: nd <= ep.success_threshold,
        sim_time_s: twin.time_s(),
        wall_time_s: wall.elapsed().as_secs_f64(),
        replans,
        regrasps: ctrl.regrasps_done(),
        stall_recoveries: ctrl.stall_recoveries_done(),
        steps: ctrl.steps_done(),
        ee_path_length_m: path_len,
        ee_rms_jerk_m_s3: if jerk_sq.1 > 0 {
            (jerk_sq.0 / jerk_sq.1 as f64).sqrt()
        } else {
            0.0
        },
        part_peak_velocity: peak_v,
        part_peak_acceleration: peak_a,
        part_velocity_sign_changes: sign_changes,
        base_displacement_m: base_disp,
        peak_force_n: ctrl.peak_force_n(),
        limit_violations,
        fault: fault
            .as_ref()
            .map(|f| format!("{}: {}", f.reflex.name(), f.detail)),
        setup_wall_s: setup_wall,
        observe_wall_s: observe_wall,
        plan_wall_s: plan_wall,
        physics_wall_s: physics_wall,
    };
    Ok(EpisodeResult {
        metrics,
        trace,
        replans: ctrl.replans.clone(),
        fault,
        tick_ns,
        commands,
    })
}
