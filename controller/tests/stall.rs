//! A stall is recovered (`max_stall_recoveries`): when the part stops the arm, the controller
//! stops its motion smoothly, lets the held reference yield to where the arm is, observes again
//! and replans from there, every command still passing validation; without recoveries left it
//! faults with `no_progress`.

mod common;

use flowbot_controller::articulation::ArticulationType;
use flowbot_controller::perception::{Perception, PerceptionError, PerceptionInput, Prediction};
use flowbot_controller::runtime::{ControllerConfig, Phase, Policy, Reflex, TickStatus};

/// How long the part holds the arm still.
#[derive(Clone, Copy, PartialEq)]
enum Block {
    /// Until the controller has recovered this many stalls (then the part moves freely again).
    UntilRecovered(usize),
    /// To the end of the episode.
    Forever,
    /// Not at all.
    Never,
}

struct Outcome {
    status: TickStatus,
    recoveries: usize,
    phases: Vec<Phase>,
    /// Observations served while the arm was held up or just after, with the distance between
    /// the commanded and the measured joint positions at that moment [rad].
    observations_after_stall: Vec<f64>,
    steps_done: usize,
    /// Largest change of the commanded joint positions from one tick to the next [rad].
    largest_command_step_rad: f64,
    /// Held still (not along a track): the largest difference between a tick's change of the
    /// commanded positions over the period and the mean of its two commanded velocities [rad/s].
    held_velocity_mismatch_rad_s: f64,
    /// Held still: the largest acceleration of the commanded positions (second differences)
    /// as a share of the joint's acceleration limit.
    held_acceleration_share: f64,
    /// The type each plan was made with, in order.
    kinds: Vec<Option<ArticulationType>>,
    /// Every articulation segment planned: the stalls recovered before it, whether it followed
    /// an articulation estimate (an arc or a line; none: a step along the flow) and the
    /// reference position it started from [m].
    segments: Vec<(usize, bool, [f64; 3])>,
}

/// Run with `cfg` until the controller finishes or faults. 0.2 s into the first articulation
/// segment the part stops moving and holds the arm where it is (the arm's joints stay put while
/// the reference runs on), as `block` says; otherwise the arm tracks perfectly.
fn run(cfg: ControllerConfig, block: Block) -> Outcome {
    run_with(cfg, block, &mut common::UniformSlide([-1.0, 0.0, 0.0]))
}

/// As [`run`], with the perception given.
fn run_with(cfg: ControllerConfig, block: Block, perception: &mut dyn Perception) -> Outcome {
    let (mut ctrl, mut state) = common::started(cfg);
    let (pts, mask) = common::panel_with_handle();
    let mut phases: Vec<Phase> = Vec::new();
    let mut articulating_since = None;
    let mut blocked = false;
    let mut observations_after_stall = Vec::new();
    let mut last_cmd_q: Option<[f64; 7]> = None;
    let mut largest_command_step_rad: f64 = 0.0;
    let acceleration_limit = common::sawyer().limits.acceleration_rad_s2;
    // The last two commands and whether they were made held still.
    let mut held_history: Vec<([f64; 7], [f64; 7], bool)> = Vec::new();
    let mut held_velocity_mismatch_rad_s: f64 = 0.0;
    let mut held_acceleration_share: f64 = 0.0;
    let mut status = TickStatus::Running;
    let mut segments = Vec::new();
    for _ in 0..300_000 {
        let (cmd, s, phase) = common::tick_recording(&mut ctrl, &state, &mut phases);
        status = s;
        if let Some(prev) = last_cmd_q {
            for (a, b) in prev.iter().zip(&cmd.position_rad) {
                largest_command_step_rad = largest_command_step_rad.max((a - b).abs());
            }
        }
        last_cmd_q = Some(cmd.position_rad);
        let held = !matches!(phase, Phase::Approach | Phase::Articulate | Phase::Retreat);
        held_history.push((cmd.position_rad, cmd.velocity_rad_s, held));
        if held_history.len() > 3 {
            held_history.remove(0);
        }
        const DT_S: f64 = 1e-3;
        if let [.., (q0, v0, h0), (q1, v1, true)] = held_history[..]
            && h0
        {
            for i in 0..7 {
                let mismatch = ((q1[i] - q0[i]) / DT_S - 0.5 * (v0[i] + v1[i])).abs();
                held_velocity_mismatch_rad_s = held_velocity_mismatch_rad_s.max(mismatch);
            }
        }
        if let [(qa, _, true), (qb, _, true), (qc, _, true)] = held_history[..] {
            for i in 0..7 {
                let a = (qc[i] - 2.0 * qb[i] + qa[i]) / (DT_S * DT_S);
                held_acceleration_share =
                    held_acceleration_share.max(a.abs() / acceleration_limit[i]);
            }
        }
        match status {
            TickStatus::Fault(_) | TickStatus::Done => break,
            TickStatus::NeedsService => {
                if ctrl.stall_recoveries_done() > 0 && observations_after_stall.len() < 4 {
                    let gap = cmd
                        .position_rad
                        .iter()
                        .zip(&state.position_rad)
                        .map(|(a, b)| (a - b).abs())
                        .fold(0.0, f64::max);
                    observations_after_stall.push(gap);
                }
                let input = PerceptionInput {
                    points: &pts,
                    mask: &mask,
                    camera_position: common::CAMERA_M,
                };
                let before = ctrl.replans.len();
                let _ = ctrl.service(&state, perception, Some(input));
                if let Some(r) = ctrl.replans.get(before)
                    && r.phase == Phase::Replan
                {
                    let at = ctrl.reference_pose().translation.vector;
                    segments.push((
                        ctrl.stall_recoveries_done(),
                        r.estimate.is_some(),
                        [at.x, at.y, at.z],
                    ));
                }
            }
            TickStatus::Running => {}
        }
        if phase == Phase::Articulate {
            let t0 = *articulating_since.get_or_insert(state.time_s);
            if state.time_s - t0 > 0.2 && ctrl.stall_recoveries_done() == 0 && block != Block::Never
            {
                blocked = true;
            }
        }
        if let Block::UntilRecovered(n) = block
            && blocked
            && ctrl.stall_recoveries_done() >= n
            && phase != Phase::Articulate
        {
            blocked = false;
        }
        if blocked {
            // The part holds the arm: time passes, the joints stay where they are.
            state.time_s += 1e-3;
            state.velocity_rad_s = [0.0; 7];
        } else {
            common::track_perfectly(&mut state, &cmd);
        }
    }
    Outcome {
        status,
        recoveries: ctrl.stall_recoveries_done(),
        phases,
        observations_after_stall,
        steps_done: ctrl.steps_done(),
        largest_command_step_rad,
        held_velocity_mismatch_rad_s,
        held_acceleration_share,
        kinds: ctrl.replans.iter().map(|r| r.kind).collect(),
        segments,
    }
}

/// The classifier always says prismatic. The first observation's flow is a uniform pull along
/// −x; every later one turns about a vertical hinge at the panel's edge (x = 0.75, y = −0.2), so
/// the flow's rotation check calls it revolute.
struct HingeSeenLater {
    calls: usize,
}

impl Perception for HingeSeenLater {
    fn predict(&mut self, input: &PerceptionInput<'_>) -> Result<Prediction, PerceptionError> {
        self.calls += 1;
        let n = input.points.len();
        if self.calls == 1 {
            return Ok(Prediction {
                flow: vec![[-1.0, 0.0, 0.0]; n],
                projection: vec![[0.0; 3]; n],
                kind: Some(ArticulationType::Prismatic),
            });
        }
        let (cx, cy) = (0.75, -0.2);
        // ω = +z: f = ω × (p − c) = (−(y − cy), x − cx, 0), scaled so the largest is 1.
        let raw: Vec<[f64; 3]> = input
            .points
            .iter()
            .map(|p| [-(p[1] - cy), p[0] - cx, 0.0])
            .collect();
        let max = raw
            .iter()
            .map(|f| (f[0] * f[0] + f[1] * f[1]).sqrt())
            .fold(0.0, f64::max);
        Ok(Prediction {
            flow: raw.iter().map(|f| [f[0] / max, f[1] / max, 0.0]).collect(),
            projection: input
                .points
                .iter()
                .map(|p| [cx - p[0], cy - p[1], 0.0])
                .collect(),
            kind: Some(ArticulationType::Prismatic),
        })
    }
    fn name(&self) -> &str {
        "hinge_seen_later"
    }
}

/// The classifier says revolute with a hinge flow at the first two observations (the grasp's and
/// the one before the first segment; about a vertical hinge at x = 0.75, y = −0.2, as
/// [`HingeSeenLater`] later); every later observation says prismatic with a uniform pull along −x.
struct SlideSeenLater {
    calls: usize,
}

impl Perception for SlideSeenLater {
    fn predict(&mut self, input: &PerceptionInput<'_>) -> Result<Prediction, PerceptionError> {
        self.calls += 1;
        let n = input.points.len();
        if self.calls > 2 {
            return Ok(Prediction {
                flow: vec![[-1.0, 0.0, 0.0]; n],
                projection: vec![[0.0; 3]; n],
                kind: Some(ArticulationType::Prismatic),
            });
        }
        let mut hinge = HingeSeenLater { calls: 1 };
        let mut p = hinge.predict(input)?;
        p.kind = Some(ArticulationType::Revolute);
        Ok(p)
    }
    fn name(&self) -> &str {
        "slide_seen_later"
    }
}

#[test]
fn when_a_revolute_plan_stalls_and_the_next_view_shows_a_slide_expect_a_prismatic_plan_only_if_enabled()
 {
    let revising = ControllerConfig {
        revise_revolute_type_after_failure: true,
        ..Default::default()
    };
    let o = run_with(
        revising.clone(),
        Block::UntilRecovered(1),
        &mut SlideSeenLater { calls: 0 },
    );
    assert_eq!(
        o.recoveries, 1,
        "status {:?}, kinds {:?}, phases {:?}",
        o.status, o.kinds, o.phases
    );
    assert_eq!(
        o.kinds[0],
        Some(ArticulationType::Revolute),
        "kinds {:?}",
        o.kinds
    );
    let first_prismatic = o
        .kinds
        .iter()
        .position(|k| *k == Some(ArticulationType::Prismatic))
        .unwrap_or_else(|| panic!("never revised: kinds {:?}", o.kinds));
    assert!(
        all(&o.kinds[first_prismatic..], ArticulationType::Prismatic),
        "kinds {:?}",
        o.kinds
    );
    // Without a failure the revolute type stays, whatever later views show.
    let o = run_with(revising, Block::Never, &mut SlideSeenLater { calls: 0 });
    assert_eq!(o.recoveries, 0);
    assert!(o.kinds.len() > 1, "kinds {:?}", o.kinds);
    assert!(
        all(&o.kinds, ArticulationType::Revolute),
        "kinds {:?}",
        o.kinds
    );
    // Off: the stalled arc keeps its type.
    assert!(ControllerConfig::default().revise_revolute_type_after_failure);
    let o = run_with(
        ControllerConfig {
            revise_revolute_type_after_failure: false,
            ..Default::default()
        },
        Block::UntilRecovered(1),
        &mut SlideSeenLater { calls: 0 },
    );
    assert_eq!(o.recoveries, 1);
    assert!(
        all(&o.kinds, ArticulationType::Revolute),
        "kinds {:?}",
        o.kinds
    );
}

/// The classifier says revolute at every observation. The first two show a hinge flow (as
/// [`SlideSeenLater`]); every later one a uniform pull along −x, with the hinge's projection (so
/// an arc can still be inferred from it).
struct PullSeenLater {
    calls: usize,
}

impl Perception for PullSeenLater {
    fn predict(&mut self, input: &PerceptionInput<'_>) -> Result<Prediction, PerceptionError> {
        self.calls += 1;
        let mut hinge = HingeSeenLater { calls: 1 };
        let mut p = hinge.predict(input)?;
        p.kind = Some(ArticulationType::Revolute);
        if self.calls > 2 {
            p.flow = vec![[-1.0, 0.0, 0.0]; input.points.len()];
        }
        Ok(p)
    }
    fn name(&self) -> &str {
        "pull_seen_later"
    }
}

#[test]
fn when_a_plan_stalls_with_follow_flow_expect_steps_along_the_flow_at_the_grasp() {
    let following = ControllerConfig::default();
    let o = run_with(
        following.clone(),
        Block::UntilRecovered(1),
        &mut PullSeenLater { calls: 0 },
    );
    assert_eq!(o.status, TickStatus::Done, "phases {:?}", o.phases);
    assert_eq!(o.recoveries, 1);
    assert!(
        all(&o.kinds, ArticulationType::Revolute),
        "kinds {:?}",
        o.kinds
    );
    // The stalled segment followed the arc; every later one is a step along the flow.
    assert_eq!(o.segments.first().map(|s| (s.0, s.1)), Some((0, true)));
    let after: Vec<_> = o.segments.iter().filter(|s| s.0 == 1).collect();
    assert!(after.len() >= 3, "segments {:?}", o.segments);
    assert!(after.iter().all(|s| !s.1), "segments {:?}", o.segments);
    // Each step moved the grasp along the flow (−x) by FlowBot3D's revolute step, as planned
    // from the measured pose, or by a shorter creeping step at the edge of reach (3/4, 1/2 or
    // 1/4 of it); a new grasp at the end of reach starts over.
    let step_m = (ControllerConfig::default().revolute_step_rad * 0.5).max(0.02);
    for w in after.windows(2).filter(|w| w[1].2[0] < w[0].2[0]) {
        let d: Vec<f64> = (0..3).map(|i| w[1].2[i] - w[0].2[i]).collect();
        let along = [1.0, 0.75, 0.5, 0.25]
            .iter()
            .any(|f| (d[0] + f * step_m).abs() < 2e-3);
        assert!(
            along && d[1].abs() < 2e-3 && d[2].abs() < 2e-3,
            "step {d:?}, segments {:?}",
            o.segments
        );
    }
    // A stalled straight pull is followed by steps along the flow too.
    let o = run_with(
        following,
        Block::UntilRecovered(1),
        &mut common::UniformSlide([-1.0, 0.0, 0.0]),
    );
    assert_eq!(o.recoveries, 1);
    assert_eq!(o.segments.first().map(|s| (s.0, s.1)), Some((0, true)));
    let after: Vec<_> = o.segments.iter().filter(|s| s.0 == 1).collect();
    assert!(!after.is_empty(), "segments {:?}", o.segments);
    assert!(after.iter().all(|s| !s.1), "segments {:?}", o.segments);
    // Off (on by default): the plans after the stall are arcs again.
    assert!(ControllerConfig::default().follow_flow_after_failure);
    let o = run_with(
        ControllerConfig {
            follow_flow_after_failure: false,
            ..Default::default()
        },
        Block::UntilRecovered(1),
        &mut PullSeenLater { calls: 0 },
    );
    assert_eq!(o.recoveries, 1);
    let after: Vec<_> = o.segments.iter().filter(|s| s.0 == 1).collect();
    assert!(!after.is_empty(), "segments {:?}", o.segments);
    assert!(after.iter().all(|s| s.1), "segments {:?}", o.segments);
}

/// The run ended in the `no_progress` reflex after `recoveries` stalls recovered.
fn assert_no_progress_after(o: &Outcome, recoveries: usize) {
    assert!(
        matches!(o.status, TickStatus::Fault(Reflex::NoProgress { .. })),
        "status {:?}, phases {:?}",
        o.status,
        o.phases
    );
    assert_eq!(o.recoveries, recoveries);
}

/// Whether every plan in `kinds` was made with `kind`.
fn all(kinds: &[Option<ArticulationType>], kind: ArticulationType) -> bool {
    kinds.iter().all(|k| *k == Some(kind))
}

#[test]
fn when_a_prismatic_pull_stalls_and_the_next_view_shows_a_hinge_expect_a_revolute_plan() {
    let o = run_with(
        ControllerConfig::default(),
        Block::UntilRecovered(1),
        &mut HingeSeenLater { calls: 0 },
    );
    assert_eq!(o.recoveries, 1);
    // The grasp plan and the first segment are prismatic, although the first segment's view
    // already shows the hinge; the plans after the stall are revolute, to the end.
    let first_revolute = o
        .kinds
        .iter()
        .position(|k| *k == Some(ArticulationType::Revolute))
        .unwrap_or_else(|| panic!("never revised: kinds {:?}", o.kinds));
    assert!(first_revolute >= 2, "kinds {:?}", o.kinds);
    assert!(
        all(&o.kinds[..first_revolute], ArticulationType::Prismatic),
        "kinds {:?}",
        o.kinds
    );
    assert!(
        all(&o.kinds[first_revolute..], ArticulationType::Revolute),
        "kinds {:?}",
        o.kinds
    );
}

#[test]
fn when_a_prismatic_pull_works_expect_its_type_kept_whatever_later_views_show() {
    let o = run_with(
        ControllerConfig {
            max_stall_recoveries: 0,
            ..Default::default()
        },
        Block::Never,
        &mut HingeSeenLater { calls: 0 },
    );
    assert_eq!(o.recoveries, 0);
    assert!(o.kinds.len() > 2, "kinds {:?}", o.kinds);
    assert!(
        all(&o.kinds, ArticulationType::Prismatic),
        "kinds {:?}",
        o.kinds
    );
    // Revising only after a failure switched off: the stalled pull keeps its type too.
    let o = run_with(
        ControllerConfig {
            revise_prismatic_type_after_failure: false,
            ..Default::default()
        },
        Block::UntilRecovered(1),
        &mut HingeSeenLater { calls: 0 },
    );
    assert_eq!(o.recoveries, 1);
    assert!(
        all(&o.kinds, ArticulationType::Prismatic),
        "kinds {:?}",
        o.kinds
    );
}

/// The held reference's moves (the yield after a stall, the unload) are moves with their
/// velocity commanded: the commanded positions change as the commanded velocities say, within
/// half the acceleration limits (validation checks the commanded velocities' acceleration and
/// jerk, so they must be the move's).
fn assert_held_moves_smooth(o: &Outcome) {
    assert!(
        o.held_velocity_mismatch_rad_s < 1e-3,
        "held command moved {} rad/s apart from its commanded velocity",
        o.held_velocity_mismatch_rad_s
    );
    assert!(
        o.held_acceleration_share <= 0.5 + 1e-3,
        "held command accelerated at {} of the limit",
        o.held_acceleration_share
    );
}

#[test]
fn when_the_part_holds_the_arm_up_once_expect_a_stop_a_new_observation_and_the_task_finished() {
    let o = run(ControllerConfig::default(), Block::UntilRecovered(1));
    assert_eq!(o.status, TickStatus::Done, "phases {:?}", o.phases);
    assert_eq!(o.recoveries, 1);
    // Stop, observe again and go on articulating (no release: the grasp still holds).
    let after_first_articulation = common::phases_from(&o.phases, Phase::Articulate, 3);
    assert_eq!(
        after_first_articulation,
        [Phase::Articulate, Phase::Replan, Phase::Articulate],
        "phases {:?}",
        o.phases
    );
    // The reference yielded to the held arm before the new observation: the commanded joints
    // are within a few milliradians of the measured ones (they were apart by the whole
    // stalled motion, > 0.08 m at the tip).
    let first = *o
        .observations_after_stall
        .first()
        .expect("an observation after the stall");
    assert!(
        first < 0.02,
        "command {first} rad from the arm at the observation"
    );
    // Every command passed validation (no fault) and none jumped.
    assert!(
        o.largest_command_step_rad < 0.005,
        "command step {} rad",
        o.largest_command_step_rad
    );
    assert!(o.steps_done > 7, "{} steps", o.steps_done);
    assert_held_moves_smooth(&o);
}

#[test]
fn when_the_part_stays_blocked_expect_no_progress_after_the_last_recovery() {
    // Planned segments (no steps along the flow after the first stall: those are checked
    // below).
    let o = run(
        ControllerConfig {
            max_stall_recoveries: 2,
            follow_flow_after_failure: false,
            ..Default::default()
        },
        Block::Forever,
    );
    assert_no_progress_after(&o, 2);
    // The arm stays where the part holds it, so each yield moves the reference all the way
    // back onto it.
    assert!(
        o.held_acceleration_share > 0.1,
        "the reference hardly moved while held ({} of the acceleration limit)",
        o.held_acceleration_share
    );
    assert_held_moves_smooth(&o);
    // Each recovery observed again and planned a new segment.
    let replans = o.phases.iter().filter(|p| **p == Phase::Replan).count();
    assert!(replans >= 3, "phases {:?}", o.phases);
}

#[test]
fn when_steps_along_the_flow_do_not_move_the_part_expect_stalls_counted_then_no_progress() {
    // FlowBot3D moves one 2 cm step along the flow at a time: shorter than the no-progress
    // error, so only the steps that fail to move the gripper show the stall.
    let o = run(
        ControllerConfig {
            policy: Policy::Flowbot3d,
            max_stall_recoveries: 2,
            ..Default::default()
        },
        Block::Forever,
    );
    assert_no_progress_after(&o, 2);
    // Two steps are planned (the first blocked 0.2 s in); from then on the reference is a
    // whole step ahead of the held arm, so every observation counts as a stuck step: three for
    // each recovery and three for the fault, with no reach-end release on the way.
    assert_eq!(o.segments.len(), 2, "segments {:?}", o.segments);
    assert!(!o.phases.contains(&Phase::Release), "phases {:?}", o.phases);
}

#[test]
fn when_no_stall_recovery_is_allowed_expect_no_progress_at_the_first_stall() {
    let o = run(
        ControllerConfig {
            max_stall_recoveries: 0,
            ..Default::default()
        },
        Block::UntilRecovered(1),
    );
    assert!(
        matches!(o.status, TickStatus::Fault(Reflex::NoProgress { .. })),
        "status {:?}",
        o.status
    );
    assert_eq!(o.recoveries, 0);
}

/// A hinge 20 m to the side of the panel (a far-off projection; the flow along −x): the first
/// 5° arc would move the grasp by 1.7 m, out of the arm's reach.
fn far_hinge() -> common::UniformHinge {
    common::UniformHinge([0.0, 20.0, 0.0])
}

#[test]
fn when_the_first_segment_is_out_of_reach_with_follow_flow_expect_steps_along_the_flow() {
    let o = run_with(ControllerConfig::default(), Block::Never, &mut far_hinge());
    assert_eq!(o.status, TickStatus::Done, "phases {:?}", o.phases);
    // No segment followed the estimate: the first one, and every later one, is a step along
    // the flow at the grasp, and the steps moved the grasp along −x.
    assert!(o.segments.len() >= 2, "segments {:?}", o.segments);
    assert!(o.segments.iter().all(|s| !s.1), "segments {:?}", o.segments);
    assert!(
        o.segments[1].2[0] < o.segments[0].2[0] - 0.01,
        "segments {:?}",
        o.segments
    );
    // Off, and for FlowBot3D's policy unchanged: the first segment out of reach is a fault
    // without the option, and FlowBot3D steps along the flow from the start anyway.
    let o = run_with(
        ControllerConfig {
            follow_flow_after_failure: false,
            ..Default::default()
        },
        Block::Never,
        &mut far_hinge(),
    );
    assert!(
        matches!(o.status, TickStatus::Fault(Reflex::Unreachable { .. })),
        "status {:?}",
        o.status
    );
    assert!(o.segments.is_empty(), "segments {:?}", o.segments);
    let o = run_with(
        ControllerConfig {
            policy: Policy::Flowbot3d,
            ..Default::default()
        },
        Block::Never,
        &mut far_hinge(),
    );
    assert_eq!(o.status, TickStatus::Done, "phases {:?}", o.phases);
    assert!(o.segments.iter().all(|s| !s.1), "segments {:?}", o.segments);
}
