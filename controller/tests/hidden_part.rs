//! The arm can hide the part from the camera. While it holds the part, a replan whose cloud is
//! empty, or shows none of the part, follows the last estimate: the last segment's, or the one
//! from the view the grasp was planned from. Backed off for a new grasp, an observation with too few
//! part points is taken again from the configuration the arm was activated in.

mod common;

use flowbot_controller::perception::{Perception, PerceptionError, PerceptionInput, Prediction};
use flowbot_controller::runtime::{ControllerConfig, Phase, TickStatus};

/// The uniform slide, refusing an empty cloud as the learned perception does.
struct Refusing(common::UniformSlide);

impl Perception for Refusing {
    fn predict(&mut self, input: &PerceptionInput<'_>) -> Result<Prediction, PerceptionError> {
        if input.points.is_empty() {
            return Err(PerceptionError::NoObservation);
        }
        self.0.predict(input)
    }
    fn name(&self) -> &str {
        "refusing"
    }
}

/// When the camera sees nothing.
#[derive(Clone, Copy, PartialEq)]
enum Hide {
    /// The replan observations from the `n`-th on (0-based) are empty clouds.
    ReplansFrom(usize),
    /// The replan observations from the `n`-th on show the object with the part's mask cleared.
    PartFromReplan(usize),
    /// The first observation after the back-off of a regrasp shows the part with its mask
    /// cleared (the arm hides it); the jaws close on nothing at the first grasp.
    AfterTheBackOff,
}

struct Outcome {
    status: TickStatus,
    phases: Vec<Phase>,
    /// Joint positions at each observation taken in the observe phase [rad].
    observed_at: Vec<[f64; 7]>,
    /// Articulation segments planned, and those planned from an empty cloud or a hidden part.
    segments: usize,
    segments_from_nothing: usize,
    steps_done: usize,
}

fn run(hide: Hide) -> Outcome {
    let cfg = ControllerConfig {
        // The pull ends at the edge of reach: no attempt is spent there.
        regrasp_at_reach_end: false,
        ..Default::default()
    };
    let (mut ctrl, mut state) = common::started(cfg);
    let (pts, mask) = common::panel_with_handle();
    let hidden_mask = vec![false; mask.len()];
    let mut perception = Refusing(common::UniformSlide([-1.0, 0.0, 0.0]));
    let mut phases: Vec<Phase> = Vec::new();
    let mut observed_at = Vec::new();
    let (mut replans_seen, mut segments_from_nothing) = (0, 0);
    let (mut missed, mut backoff_views) = (false, 0);
    let mut status = TickStatus::Running;
    for _ in 0..300_000 {
        let (cmd, s, phase) = common::tick_recording(&mut ctrl, &state, &mut phases);
        status = s;
        match status {
            TickStatus::Fault(_) | TickStatus::Done => break,
            TickStatus::NeedsService => {
                let observing = phase == Phase::Observe;
                let replanning = phase == Phase::Replan;
                let empty = matches!(hide, Hide::ReplansFrom(n) if replanning && replans_seen >= n);
                let part_hidden =
                    matches!(hide, Hide::PartFromReplan(n) if replanning && replans_seen >= n);
                let after_backoff = hide == Hide::AfterTheBackOff && observing && missed;
                let (p, m): (&[[f64; 3]], &[bool]) = if empty {
                    (&[], &[])
                } else if part_hidden || (after_backoff && backoff_views == 0) {
                    (&pts, &hidden_mask)
                } else {
                    (&pts, &mask)
                };
                if observing {
                    observed_at.push(state.position_rad);
                    if after_backoff {
                        backoff_views += 1;
                    }
                }
                let segments_before = ctrl.replans.iter().filter(|r| r.estimate.is_some()).count();
                let input = PerceptionInput {
                    points: p,
                    mask: m,
                    camera_position: common::CAMERA_M,
                };
                let _ = ctrl.service(&state, &mut perception, Some(input));
                let segments_after = ctrl.replans.iter().filter(|r| r.estimate.is_some()).count();
                if replanning {
                    replans_seen += 1;
                    if (empty || part_hidden) && segments_after > segments_before {
                        segments_from_nothing += 1;
                    }
                }
            }
            TickStatus::Running => {}
        }
        common::track_perfectly(&mut state, &cmd);
        // The jaws close on nothing at the first grasp.
        if hide == Hide::AfterTheBackOff && phase == Phase::Grasp && !missed {
            state.gripper_opening_m = cmd.gripper_opening_m;
        }
        if hide == Hide::AfterTheBackOff && phase == Phase::Release {
            missed = true;
        }
    }
    Outcome {
        status,
        phases,
        observed_at,
        segments: ctrl.replans.iter().filter(|r| r.estimate.is_some()).count(),
        segments_from_nothing,
        steps_done: ctrl.steps_done(),
    }
}

#[test]
fn when_the_held_part_is_hidden_at_a_replan_expect_the_last_estimate_followed() {
    let o = run(Hide::ReplansFrom(1));
    assert_eq!(o.status, TickStatus::Done, "phases {:?}", o.phases);
    assert!(
        o.segments_from_nothing >= 1,
        "no segment was planned from an empty cloud ({} segments)",
        o.segments
    );
    let seen = run(Hide::ReplansFrom(usize::MAX));
    assert_eq!(seen.status, TickStatus::Done);
    assert_eq!(
        o.steps_done, seen.steps_done,
        "the hidden replans go as far as the seen ones"
    );
}

#[test]
fn when_the_held_part_is_hidden_from_the_first_replan_expect_the_grasp_views_estimate_followed() {
    let seen = run(Hide::ReplansFrom(usize::MAX));
    assert_eq!(seen.status, TickStatus::Done);
    for hide in [Hide::ReplansFrom(0), Hide::PartFromReplan(0)] {
        let o = run(hide);
        assert_eq!(o.status, TickStatus::Done, "phases {:?}", o.phases);
        assert_eq!(
            o.segments_from_nothing, o.segments,
            "every segment is planned without the part in view"
        );
        assert_eq!(
            o.steps_done, seen.steps_done,
            "the grasp view's estimate goes as far as the seen replans"
        );
    }
}

#[test]
fn when_a_regrasps_view_shows_too_few_part_points_expect_a_look_from_the_start_configuration() {
    let o = run(Hide::AfterTheBackOff);
    assert_eq!(o.status, TickStatus::Done, "phases {:?}", o.phases);
    // Miss, release, back off, observe (hidden), move to the start configuration, observe.
    let after_miss = common::phases_from(&o.phases, Phase::Release, 7);
    assert_eq!(
        after_miss,
        [
            Phase::Release,
            Phase::Retreat,
            Phase::Observe,
            Phase::Retreat,
            Phase::Observe,
            Phase::Approach,
            Phase::Grasp
        ],
        "phases {:?}",
        o.phases
    );
    assert_eq!(
        o.observed_at.len(),
        3,
        "observations: the first, hidden, from the start"
    );
    let gap = common::max_joint_gap;
    let (start, hidden, again) = (&o.observed_at[0], &o.observed_at[1], &o.observed_at[2]);
    assert!(
        gap(start, again) < 1e-3,
        "the second look is from the start configuration ({:.4} rad away)",
        gap(start, again)
    );
    assert!(
        gap(start, hidden) > 0.05,
        "the hidden view was taken beside the part"
    );
}
