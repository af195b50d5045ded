//! Fixtures shared by the controller's integration tests.

// Each test file compiles this module on its own and uses only some of it.
#![allow(dead_code)]

use flowbot_controller::articulation::ArticulationType;
use flowbot_controller::perception::{Perception, PerceptionError, PerceptionInput, Prediction};
use flowbot_controller::runtime::{Controller, ControllerConfig, Phase};
use flowbot_controller::{JointCommand, JointState, RobotDescription};
use nalgebra::Vector3;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Camera position handed to the controller with every observation [m].
pub const CAMERA_M: [f64; 3] = [0.1, -1.0, 1.4];

/// Gripper opening at the start [m] (fully open).
const GRIPPER_OPEN_M: f64 = 0.020833;

/// Opening at which the fingers stop on a handle bar [m].
const GRIPPER_ON_BAR_M: f64 = 0.011;

/// The Sawyer as the twin describes it.
pub fn sawyer() -> RobotDescription {
    RobotDescription::from_mjcf(flowbot_robots::sawyer::MJCF, "sawyer.xml", "sawyer").unwrap()
}

/// A Sawyer controller configured with `cfg` (a 60 s track) and activated at the neutral pose
/// with the gripper open, and that state.
pub fn started(cfg: ControllerConfig) -> (Controller, JointState<7>) {
    let robot = sawyer();
    let q0: [f64; 7] = robot.pose("neutral").unwrap().try_into().unwrap();
    let mut ctrl = Controller::configure(robot, cfg, 60.0).unwrap();
    let state = JointState {
        position_rad: q0,
        gripper_opening_m: GRIPPER_OPEN_M,
        ..Default::default()
    };
    ctrl.activate(&state);
    (ctrl, state)
}

/// Perfect tracking for one 1 ms tick: the arm is where it was commanded, and the fingers stop
/// on the handle bar.
pub fn track_perfectly(state: &mut JointState<7>, cmd: &JointCommand<7>) {
    state.time_s += 1e-3;
    state.position_rad = cmd.position_rad;
    state.velocity_rad_s = cmd.velocity_rad_s;
    state.gripper_opening_m = cmd.gripper_opening_m.max(GRIPPER_ON_BAR_M);
}

/// A flat panel 0.75 m ahead of the robot (the plane x = 0.75, 0.41 × 0.135 m) with a
/// horizontal handle bar 35 mm in front of it; every point is on the part.
pub fn panel_with_handle() -> (Vec<[f64; 3]>, Vec<bool>) {
    let mut pts = Vec::new();
    for iy in 0..30 {
        for iz in 0..10 {
            pts.push([0.75, -0.2 + iy as f64 * 0.0138, 0.95 + iz as f64 * 0.015]);
        }
    }
    for iy in 0..20 {
        pts.push([0.715, -0.09 + iy as f64 * 0.009, 1.02]);
    }
    let mask = vec![true; pts.len()];
    (pts, mask)
}

/// A prismatic part every point of which moves along the unit vector `.0` (no projection).
pub struct UniformSlide(pub [f64; 3]);

impl Perception for UniformSlide {
    fn predict(&mut self, input: &PerceptionInput<'_>) -> Result<Prediction, PerceptionError> {
        Ok(Prediction {
            flow: vec![self.0; input.points.len()],
            projection: vec![[0.0; 3]; input.points.len()],
            kind: Some(ArticulationType::Prismatic),
        })
    }
    fn name(&self) -> &str {
        "uniform_slide"
    }
}

/// A revolute part every point of which moves along −x, its hinge at the offset `.0` from
/// each point (the projection) [m].
pub struct UniformHinge(pub [f64; 3]);

impl Perception for UniformHinge {
    fn predict(&mut self, input: &PerceptionInput<'_>) -> Result<Prediction, PerceptionError> {
        Ok(Prediction {
            flow: vec![[-1.0, 0.0, 0.0]; input.points.len()],
            projection: vec![self.0; input.points.len()],
            kind: Some(ArticulationType::Revolute),
        })
    }
    fn name(&self) -> &str {
        "uniform_hinge"
    }
}

/// Serve one observation of `points` and `mask`, seen from [`CAMERA_M`], to the controller
/// when it asks for one (the service's own outcome shows in the controller's next tick).
pub fn serve(
    ctrl: &mut Controller,
    state: &JointState<7>,
    perception: &mut dyn Perception,
    points: &[[f64; 3]],
    mask: &[bool],
) {
    let input = PerceptionInput {
        points,
        mask,
        camera_position: CAMERA_M,
    };
    let _ = ctrl.service(state, perception, Some(input));
}

/// A random unit vector, uniform on the sphere (rejection sampling in the unit ball).
pub fn unit(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    loop {
        let v = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        if v.norm() > 0.1 && v.norm() < 1.0 {
            return v.normalize();
        }
    }
}

/// Up to `n` phases of `phases` from the first `from` on (all of them when `n` is `usize::MAX`).
pub fn phases_from(phases: &[Phase], from: Phase, n: usize) -> Vec<Phase> {
    phases
        .iter()
        .copied()
        .skip_while(|p| *p != from)
        .take(n)
        .collect()
}

/// One control tick: the command and status, and the phase after it, appended to `phases` when
/// it changed.
pub fn tick_recording(
    ctrl: &mut Controller,
    state: &JointState<7>,
    phases: &mut Vec<Phase>,
) -> (
    JointCommand<7>,
    flowbot_controller::runtime::TickStatus,
    Phase,
) {
    let (cmd, status) = ctrl.tick(state);
    let phase = ctrl.phase();
    if phases.last() != Some(&phase) {
        phases.push(phase);
    }
    (cmd, status, phase)
}

/// The phases of one new grasp: release, back off, observe, approach, grasp, and the observation
/// for its first segment.
pub const NEW_GRASP: [Phase; 6] = [
    Phase::Release,
    Phase::Retreat,
    Phase::Observe,
    Phase::Approach,
    Phase::Grasp,
    Phase::Replan,
];

/// How many times the run `pattern` occurs in `phases`.
pub fn occurrences(phases: &[Phase], pattern: &[Phase]) -> usize {
    phases
        .windows(pattern.len())
        .filter(|w| *w == pattern)
        .count()
}

/// Largest difference between two arm configurations over the joints [rad].
pub fn max_joint_gap(a: &[f64; 7], b: &[f64; 7]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0_f64, f64::max)
}
