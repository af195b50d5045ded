//! The release at the end of the task (`unload_before_release`): the jaws stay closed while the
//! held reference moves onto where the part holds the arm, then open gradually, only far enough
//! to let go, and open fully once the arm has backed off.

mod common;

use flowbot_controller::perception::PerceptionInput;
use flowbot_controller::runtime::{ControllerConfig, Phase, TickStatus};

/// Joint 0's deflection that the part holds against the compliance when the task is done [rad].
const HELD_OFF_RAD: f64 = 0.02;

/// The jaw command and the gap between the commanded and the measured joints at one tick of the
/// final release [m, rad], with the time since the release began [s].
struct Sample {
    since_s: f64,
    jaw_m: f64,
    gap_rad: f64,
    /// The commanded joints [rad].
    q_rad: [f64; 7],
    /// The commanded joint velocities [rad/s].
    qd_rad_s: [f64; 7],
}

struct Outcome {
    status: TickStatus,
    release: Vec<Sample>,
    /// Jaw command at the first tick of the retreat, and at the end [m].
    jaw_at_retreat_m: f64,
    jaw_at_done_m: f64,
    /// Opening measured while the part was held [m].
    held_opening_m: f64,
    /// New grasps the controller started.
    regrasps: usize,
}

/// Pull a drawer along −x; 1 s into the articulation the task counts as done (the benchmark's
/// judge asks for the release), and from then on the part holds the arm still, joint 0 off the
/// command by [`HELD_OFF_RAD`], until the jaws open.
fn run(cfg: ControllerConfig) -> Outcome {
    run_held(cfg, |q| q[0] += HELD_OFF_RAD, 0.0)
}

/// As [`run`], with the held arm's joints made by `hold` from the command at the request, and
/// the jaws measured `jaw_drift_m` wider than they held the part from then on (a part twisted
/// in the grasp at its stop pushes them apart).
fn run_held(cfg: ControllerConfig, hold: impl Fn(&mut [f64; 7]), jaw_drift_m: f64) -> Outcome {
    let (mut ctrl, mut state) = common::started(cfg);
    let (pts, mask) = common::panel_with_handle();
    let mut perception = common::UniformSlide([-1.0, 0.0, 0.0]);
    let mut phases = Vec::new();
    let mut articulating_since = None;
    let mut held: Option<[f64; 7]> = None;
    let mut release_start = None;
    let mut out = Outcome {
        status: TickStatus::Running,
        release: Vec::new(),
        jaw_at_retreat_m: f64::NAN,
        jaw_at_done_m: f64::NAN,
        held_opening_m: f64::NAN,
        regrasps: 0,
    };
    for _ in 0..200_000 {
        let (cmd, status, phase) = common::tick_recording(&mut ctrl, &state, &mut phases);
        out.status = status;
        match status {
            TickStatus::Fault(_) => break,
            TickStatus::Done => {
                out.jaw_at_done_m = cmd.gripper_opening_m;
                break;
            }
            TickStatus::NeedsService => {
                let input = PerceptionInput {
                    points: &pts,
                    mask: &mask,
                    camera_position: common::CAMERA_M,
                };
                let _ = ctrl.service(&state, &mut perception, Some(input));
            }
            TickStatus::Running => {}
        }
        if phase == Phase::Articulate && held.is_none() {
            out.held_opening_m = state.gripper_opening_m;
            let t0 = *articulating_since.get_or_insert(state.time_s);
            if state.time_s - t0 > 1.0 && held.is_none() {
                ctrl.request_release();
                let mut q = cmd.position_rad;
                hold(&mut q);
                held = Some(q);
            }
        }
        if phase == Phase::Release {
            let t0 = *release_start.get_or_insert(state.time_s);
            out.release.push(Sample {
                since_s: state.time_s - t0,
                jaw_m: cmd.gripper_opening_m,
                gap_rad: common::max_joint_gap(&cmd.position_rad, &state.position_rad),
                q_rad: cmd.position_rad,
                qd_rad_s: cmd.velocity_rad_s,
            });
        }
        if phase == Phase::Retreat && out.jaw_at_retreat_m.is_nan() {
            out.jaw_at_retreat_m = cmd.gripper_opening_m;
        }
        match held {
            // The part holds the arm until the jaws let go of it.
            Some(q) if phase != Phase::Retreat && phase != Phase::Done => {
                state.time_s += 1e-3;
                state.position_rad = q;
                state.velocity_rad_s = [0.0; 7];
                state.gripper_opening_m =
                    cmd.gripper_opening_m.max(out.held_opening_m + jaw_drift_m);
            }
            _ => common::track_perfectly(&mut state, &cmd),
        }
    }
    out.regrasps = ctrl.regrasps_done();
    out
}

#[test]
fn when_the_task_is_done_with_unloading_expect_closed_jaws_until_the_arm_is_unloaded_then_a_partial_opening()
 {
    assert!(ControllerConfig::default().unload_before_release);
    let o = run(ControllerConfig::default());
    assert_eq!(o.status, TickStatus::Done);
    assert!(!o.release.is_empty());
    // The release began with the compliance stretched by the held-off joint.
    assert!(o.release[0].gap_rad > 0.5 * HELD_OFF_RAD);
    // The jaws stay shut while the reference moves onto the arm (0.3 s), without a jump.
    let first_open = o
        .release
        .iter()
        .position(|s| s.jaw_m > 0.0)
        .expect("the jaws opened");
    let opened = &o.release[first_open];
    assert!(opened.since_s >= 0.3, "opened after {} s", opened.since_s);
    assert!(
        o.release[first_open - 1].gap_rad < 1e-9,
        "gap {} rad",
        o.release[first_open - 1].gap_rad
    );
    // A smooth move: no tick changes the gap by more than the quintic smoothstep's steepest
    // slope (15/8 × the gap over at least 0.3 s of 1 ms ticks), and the commanded positions
    // change as the commanded velocities say.
    let gap0 = o.release[0].gap_rad;
    let largest = o.release[..first_open]
        .windows(2)
        .map(|w| (w[1].gap_rad - w[0].gap_rad).abs())
        .fold(0.0, f64::max);
    assert!(
        largest <= 1.875 * gap0 / 300.0 * 1.01,
        "largest change {largest} rad a tick from a gap of {gap0} rad"
    );
    let mismatch = o.release[..first_open]
        .windows(2)
        .flat_map(|w| {
            (0..7).map(move |i| {
                ((w[1].q_rad[i] - w[0].q_rad[i]) / 1e-3
                    - 0.5 * (w[1].qd_rad_s[i] + w[0].qd_rad_s[i]))
                    .abs()
            })
        })
        .fold(0.0, f64::max);
    assert!(
        mismatch < 1e-3,
        "velocity {mismatch} rad/s off the positions"
    );
    assert!(
        o.release[..first_open]
            .iter()
            .any(|s| s.qd_rad_s.iter().any(|v| v.abs() > 1e-3)),
        "the unload commanded no velocity"
    );
    // Then they open gradually (no step larger than 0.1 mm a tick) and only 4 mm wider than
    // they held the bar.
    let steps = o.release[first_open..]
        .windows(2)
        .map(|w| w[1].jaw_m - w[0].jaw_m);
    assert!(steps.clone().all(|d| (0.0..1e-4).contains(&d)));
    let widest = o.release.iter().map(|s| s.jaw_m).fold(0.0, f64::max);
    assert!(
        (widest - (o.held_opening_m + 0.004)).abs() < 1e-9,
        "widest {widest} m, held {} m",
        o.held_opening_m
    );
    assert!((o.jaw_at_retreat_m - widest).abs() < 1e-9);
    // Backed off, the gripper opens fully.
    assert!(
        o.jaw_at_done_m > 0.02,
        "jaw at the end {} m",
        o.jaw_at_done_m
    );
}

#[test]
fn when_the_task_is_done_without_unloading_expect_the_jaws_opened_at_once() {
    let o = run(ControllerConfig {
        unload_before_release: false,
        ..Default::default()
    });
    assert_eq!(o.status, TickStatus::Done);
    let first = o.release.first().expect("a release");
    assert!(first.jaw_m > 0.02, "jaw {} m", first.jaw_m);
    assert!(first.gap_rad > 0.5 * HELD_OFF_RAD);
}

#[test]
fn when_the_part_holds_a_joint_past_its_limit_expect_the_unloaded_command_at_the_limit() {
    // The wrist's last joint (the roll about the tool axis: no lever arm for the compliance's
    // force), held 0.01 rad past its upper limit.
    let max_rad = common::sawyer().limits.position_max_rad[6];
    let o = run_held(ControllerConfig::default(), |q| q[6] = max_rad + 0.01, 0.0);
    // No position-limit reflex: the reference stops at the limit, where the jaws then open.
    assert_eq!(o.status, TickStatus::Done);
    assert!(o.release.iter().all(|s| s.q_rad[6] <= max_rad));
    let opened = o
        .release
        .iter()
        .find(|s| s.jaw_m > 0.0)
        .expect("the jaws opened");
    assert!(
        (opened.q_rad[6] - max_rad).abs() < 1e-12,
        "joint 6 at {}",
        opened.q_rad[6]
    );
}

#[test]
fn when_the_jaws_widen_after_the_release_is_requested_expect_no_regrasp_and_an_unloaded_release() {
    let cfg = ControllerConfig::default();
    // Wider than the slip that starts a new grasp while the part is still being moved.
    let drift_m = 1.5 * cfg.grasp_slip_m;
    let o = run_held(cfg, |q| q[0] += HELD_OFF_RAD, drift_m);
    assert_eq!(o.status, TickStatus::Done);
    assert_eq!(o.regrasps, 0, "a new grasp was started");
    // The release that ends the task unloads before the jaws open.
    assert!(o.release[0].gap_rad > 0.5 * HELD_OFF_RAD);
    let opened = o
        .release
        .iter()
        .find(|s| s.jaw_m > 0.0)
        .expect("the jaws opened");
    assert!(opened.since_s >= 0.3, "opened after {} s", opened.since_s);
    assert!(opened.gap_rad < 1e-9, "gap {} rad", opened.gap_rad);
}
