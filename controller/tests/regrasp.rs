//! A lost grasp is recovered (`max_regrasps`): the controller stops, opens, backs off, observes
//! again and grasps anew, with every command still passing validation; without attempts left it
//! faults with `grasp_lost`.

mod common;

use flowbot_controller::perception::PerceptionInput;
use flowbot_controller::runtime::{ControllerConfig, Phase, Reflex, TickStatus};

/// Where the bar slips out of the jaws.
#[derive(Clone, Copy, PartialEq)]
enum Slip {
    /// 0.2 s into every articulation segment, as long as slips are left.
    WhileArticulating,
    /// The jaws close on nothing at the first grasp.
    AtTheGrasp,
}

struct Outcome {
    status: TickStatus,
    regrasps: usize,
    phases: Vec<Phase>,
    grasp_plans: usize,
    steps_done: usize,
}

/// Run with `max_regrasps` until the controller finishes or faults; the bar slips out `slips`
/// times (perfect tracking otherwise). The slide ends at the edge of reach, where no attempt
/// is spent (`regrasp_at_reach_end` off): every regrasp counted is a lost grasp's.
fn run(max_regrasps: usize, slip: Slip, slips: usize) -> Outcome {
    run_with(
        ControllerConfig {
            max_regrasps,
            regrasp_at_reach_end: false,
            ..Default::default()
        },
        slip,
        slips,
    )
}

/// As [`run`], with the whole configuration given.
fn run_with(cfg: ControllerConfig, slip: Slip, slips: usize) -> Outcome {
    let (mut ctrl, mut state) = common::started(cfg);
    let (pts, mask) = common::panel_with_handle();
    let mut perception = common::UniformSlide([-1.0, 0.0, 0.0]);
    let mut phases: Vec<Phase> = Vec::new();
    let (mut slips_left, mut slipping, mut articulating_since) = (slips, false, None);
    let mut status = TickStatus::Running;
    for _ in 0..300_000 {
        let (cmd, s, phase) = common::tick_recording(&mut ctrl, &state, &mut phases);
        status = s;
        match status {
            TickStatus::Fault(_) | TickStatus::Done => break,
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
        // The fault injection: the bar leaves the jaws, which then close on nothing.
        match (slip, phase) {
            (Slip::WhileArticulating, Phase::Articulate) if slips_left > 0 => {
                let t0 = *articulating_since.get_or_insert(state.time_s);
                if state.time_s - t0 > 0.2 && !slipping {
                    slipping = true;
                    slips_left -= 1;
                }
            }
            (Slip::AtTheGrasp, Phase::Grasp) if slips_left > 0 && !slipping => {
                slipping = true;
                slips_left -= 1;
            }
            // A new approach puts the bar between the jaws again.
            (_, Phase::Approach) => {
                slipping = false;
                articulating_since = None;
            }
            _ => {}
        }
        common::track_perfectly(&mut state, &cmd);
        if slipping {
            state.gripper_opening_m = cmd.gripper_opening_m;
        }
    }
    Outcome {
        status,
        regrasps: ctrl.regrasps_done(),
        phases,
        grasp_plans: ctrl.replans.iter().filter(|r| r.grasp.is_some()).count(),
        steps_done: ctrl.steps_done(),
    }
}

#[test]
fn when_the_part_slips_out_and_a_regrasp_is_allowed_expect_a_new_grasp_and_the_task_finished() {
    let o = run(1, Slip::WhileArticulating, 1);
    assert_eq!(o.status, TickStatus::Done, "phases {:?}", o.phases);
    assert_eq!(o.regrasps, 1);
    assert_eq!(o.grasp_plans, 2, "one grasp plan per grasp");
    // Stop, release, back off, observe, approach, grasp, and on with the articulation.
    let after_first_articulation = common::phases_from(&o.phases, Phase::Articulate, usize::MAX);
    let expected: Vec<Phase> = [Phase::Articulate]
        .into_iter()
        .chain(common::NEW_GRASP)
        .chain([Phase::Articulate])
        .collect();
    assert_eq!(
        &after_first_articulation[..8],
        &expected[..],
        "phases {:?}",
        o.phases
    );
    assert!(
        o.steps_done > 7,
        "the articulation went on: {} steps",
        o.steps_done
    );
}

#[test]
fn when_the_part_slips_out_and_no_regrasp_is_allowed_expect_a_grasp_lost_fault() {
    let o = run(0, Slip::WhileArticulating, 1);
    assert!(
        matches!(o.status, TickStatus::Fault(Reflex::GraspLost { .. })),
        "status {:?}",
        o.status
    );
    assert_eq!(o.regrasps, 0);
}

#[test]
fn when_the_part_slips_out_more_often_than_allowed_expect_a_fault_after_the_last_regrasp() {
    let o = run(1, Slip::WhileArticulating, 2);
    assert!(
        matches!(o.status, TickStatus::Fault(Reflex::GraspLost { .. })),
        "status {:?}, phases {:?}",
        o.status,
        o.phases
    );
    assert_eq!(o.regrasps, 1);
    assert_eq!(o.grasp_plans, 2);
}

#[test]
fn when_the_jaws_close_on_nothing_and_a_regrasp_is_allowed_expect_a_second_approach() {
    let o = run(2, Slip::AtTheGrasp, 1);
    assert_eq!(o.status, TickStatus::Done, "phases {:?}", o.phases);
    assert_eq!(o.regrasps, 1);
    assert_eq!(
        &o.phases[..8],
        &[
            Phase::Observe,
            Phase::Approach,
            Phase::Grasp,
            Phase::Release,
            Phase::Retreat,
            Phase::Observe,
            Phase::Approach,
            Phase::Grasp
        ],
        "phases {:?}",
        o.phases
    );
    let o = run(0, Slip::AtTheGrasp, 1);
    assert!(
        matches!(o.status, TickStatus::Fault(Reflex::GraspLost { .. })),
        "status {:?}",
        o.status
    );
}

#[test]
fn when_no_back_off_tracks_after_a_lost_grasp_expect_a_new_observation_from_where_the_arm_is() {
    // A 5 m back-off (and its halves, 2.5 and 1.25 m) runs through the robot: none tracks.
    let o = run_with(
        ControllerConfig {
            max_regrasps: 1,
            retreat_distance_m: 5.0,
            ..Default::default()
        },
        Slip::WhileArticulating,
        1,
    );
    assert_eq!(o.regrasps, 1);
    assert_eq!(o.grasp_plans, 2, "phases {:?}", o.phases);
    let after_release = common::phases_from(&o.phases, Phase::Release, 3);
    assert_eq!(
        after_release,
        [Phase::Release, Phase::Observe, Phase::Approach],
        "phases {:?}",
        o.phases
    );
}
