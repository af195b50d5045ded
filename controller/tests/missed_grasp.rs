//! A new grasp after the jaws closed on nothing (`avoid_missed_grasps`), and a new grasp's
//! approach during which the part reaches the goal (`stop_approach_at_goal`).

mod common;

use flowbot_controller::perception::Perception;
use flowbot_controller::planning::GraspCandidate;
use flowbot_controller::runtime::{ControllerConfig, Phase, TickStatus};

/// A door on a vertical hinge 0.3 m to the +y side of every point, opening towards −x: the
/// same prediction from every view, so a new grasp sees what the missed one saw.
fn hinge() -> common::UniformHinge {
    common::UniformHinge([0.0, 0.3, 0.0])
}

struct Outcome {
    status: TickStatus,
    phases: Vec<Phase>,
    grasps: Vec<GraspCandidate>,
}

/// Run `cfg` with perfect tracking; the jaws close on nothing at the first grasp. With
/// `goal_during_second_approach`, the part reaches the goal 0.5 s into the second approach
/// (the episode asks for the release then, as the twin's does).
fn run(cfg: ControllerConfig, goal_during_second_approach: bool) -> Outcome {
    run_seeing(cfg, &mut hinge(), goal_during_second_approach)
}

/// As [`run`], with the predictions of `perception`.
fn run_seeing(
    cfg: ControllerConfig,
    perception: &mut dyn Perception,
    goal_during_second_approach: bool,
) -> Outcome {
    let (mut ctrl, mut state) = common::started(cfg);
    let (pts, mask) = common::panel_with_handle();
    let mut phases: Vec<Phase> = Vec::new();
    let (mut missed, mut approaches, mut approach_since) = (false, 0, None);
    let mut status = TickStatus::Running;
    for _ in 0..300_000 {
        let before = phases.len();
        let (cmd, s, phase) = common::tick_recording(&mut ctrl, &state, &mut phases);
        status = s;
        match status {
            TickStatus::Fault(_) | TickStatus::Done => break,
            TickStatus::NeedsService => common::serve(&mut ctrl, &state, perception, &pts, &mask),
            TickStatus::Running => {}
        }
        if phases.len() > before && phase == Phase::Approach {
            approaches += 1;
            approach_since = Some(state.time_s);
        }
        if goal_during_second_approach
            && approaches == 2
            && phase == Phase::Approach
            && approach_since.is_some_and(|t0| state.time_s - t0 > 0.5)
        {
            ctrl.request_release();
        }
        common::track_perfectly(&mut state, &cmd);
        // The fault injection: the first grasp's jaws close on nothing.
        if approaches == 1 && phase == Phase::Grasp {
            missed = true;
        }
        if missed && approaches == 1 {
            state.gripper_opening_m = cmd.gripper_opening_m;
        }
    }
    Outcome {
        status,
        phases,
        grasps: ctrl.replans.iter().filter_map(|r| r.grasp).collect(),
    }
}

fn config(avoid_missed_grasps: bool, stop_approach_at_goal: bool) -> ControllerConfig {
    ControllerConfig {
        avoid_missed_grasps,
        stop_approach_at_goal,
        ..Default::default()
    }
}

#[test]
fn when_the_jaws_closed_on_nothing_expect_the_new_grasp_from_another_approach() {
    let o = run(config(true, true), false);
    assert_eq!(o.status, TickStatus::Done, "phases {:?}", o.phases);
    assert!(o.grasps.len() >= 2, "grasps {}", o.grasps.len());
    let (a, b) = (&o.grasps[0], &o.grasps[1]);
    let angle_deg = a.approach.angle(&b.approach).to_degrees();
    let apart_m = (a.grasp_point - b.grasp_point).norm();
    assert!(
        angle_deg > 20.0 || apart_m > 0.02,
        "the new grasp repeats the missed one: approaches {angle_deg:.1}° apart, grasp points \
         {apart_m:.3} m apart"
    );

    // Without the option the same view gives the same grasp again.
    let o = run(config(false, true), false);
    assert!(o.grasps.len() >= 2, "grasps {}", o.grasps.len());
    let (a, b) = (&o.grasps[0], &o.grasps[1]);
    assert!(a.approach.angle(&b.approach) < 1e-6, "approaches differ");
    assert!((a.grasp_point - b.grasp_point).norm() < 1e-9);
}

#[test]
fn when_the_missed_grasp_was_the_only_candidate_expect_it_tried_again() {
    // A prismatic part's handle has one approach (either jaw orientation): the new grasp may
    // only repeat it, and does, rather than faulting.
    let mut slide = common::UniformSlide([-1.0, 0.0, 0.0]);
    let o = run_seeing(config(true, true), &mut slide, false);
    assert_eq!(o.status, TickStatus::Done, "phases {:?}", o.phases);
    assert!(o.grasps.len() >= 2);
    assert!((o.grasps[0].grasp_point - o.grasps[1].grasp_point).norm() < 1e-9);
    assert!(o.grasps[0].approach.angle(&o.grasps[1].approach) < 1e-6);
}

#[test]
fn when_the_part_reaches_the_goal_during_a_new_approach_expect_a_stop_and_no_grasp() {
    let o = run(config(true, true), true);
    assert_eq!(o.status, TickStatus::Done, "phases {:?}", o.phases);
    let second = common::phases_from(&o.phases, Phase::Retreat, usize::MAX);
    assert_eq!(
        second,
        [Phase::Retreat, Phase::Observe, Phase::Approach, Phase::Done],
        "phases {:?}",
        o.phases
    );

    // Without the option the approach goes on into the part, grasps it and releases it.
    let o = run(config(true, false), true);
    assert_eq!(o.status, TickStatus::Done, "phases {:?}", o.phases);
    let second = common::phases_from(&o.phases, Phase::Retreat, usize::MAX);
    assert_eq!(
        second,
        [
            Phase::Retreat,
            Phase::Observe,
            Phase::Approach,
            Phase::Grasp,
            Phase::Release,
            Phase::Retreat,
            Phase::Done
        ],
        "phases {:?}",
        o.phases
    );
}
